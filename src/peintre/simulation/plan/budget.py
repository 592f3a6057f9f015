"""What a run may spend and what it may risk: the memory and step limits (:class:`Limits`), the
feasibility checks allowed on purpose (:func:`allow`).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from ...errors import ConfigError

__all__ = [
    "GIB",
    "DEFAULT_MAX_MEMORY",
    "DEFAULT_MAX_STEPS",
    "ENV_MEMORY",
    "ENV_STEPS",
    "ENV_ALLOW",
    "CHECKS",
    "Limits",
    "limits",
    "allow",
    "allowed",
    "parse_size",
    "format_bytes",
    "parse_count",
    "mem_available",
]

GIB = 1 << 30
#: Memory limit (bytes) unless the machine has less than twice as much available.
DEFAULT_MAX_MEMORY = 2 * GIB
#: Integration steps a run may take (about 15 min of the compiled loop of a 4-joint arm; a Python loop, a
#: controller callable or an adaptive solver, gets the same time: fewer steps, see :meth:`RunPlan.check`).
DEFAULT_MAX_STEPS = 10**9
ENV_MEMORY, ENV_STEPS, ENV_ALLOW = "PEINTRE_MAX_MEMORY", "PEINTRE_MAX_STEPS", "PEINTRE_ALLOW"
#: The feasibility checks; a refusal by one of them can be turned into a warning on purpose (:func:`allow`).
CHECKS = ("reach", "joint-limits", "gains", "torque")
#: Points at which a path is checked against the workspace (uniform in time, ends included).

# -- limits -----------------------------------------------------------------------------------------------
_MEM_CACHE: list = [-math.inf, None]  # (monotonic time of the read, bytes)


def _available_now() -> int | None:
    """:func:`mem_available`, read at most once a second (a run in a loop reads it once)."""
    now = time.monotonic()
    if now - _MEM_CACHE[0] > 1.0:
        _MEM_CACHE[:] = [now, mem_available()]
    return _MEM_CACHE[1]


def mem_available(path: str = "/proc/meminfo") -> int | None:
    """``MemAvailable`` of the machine (bytes), or None where ``/proc/meminfo`` does not say."""
    try:
        with open(path, encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


_UNITS = {"": 1, "b": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def _scaled(text: Any, units: dict, tail: str) -> float:
    """``"2G"`` as ``2 * units["g"]`` (a number, a unit letter, then ``tail``); NaN when it is not one."""
    m = re.fullmatch(rf"\s*([0-9.eE+]+)\s*([kKmMgGtT]?){tail}\s*", str(text))
    try:
        return float(m.group(1)) * units[m.group(2).lower()] if m else math.nan
    except ValueError:
        return math.nan


def parse_size(text: Any, *, source: str = "--max-memory") -> int:
    """Bytes from ``"512M"``, ``"2G"``, ``"1.5GiB"``, ``"4e9"`` or a number (binary units).

    Examples
    --------
    >>> parse_size("2G"), parse_size("512MiB"), parse_size(1000)
    (2147483648, 536870912, 1000)
    """
    value = _scaled(text, _UNITS, r"(i?[bB])?")
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"expected a positive size such as 512M, 2G or 4e9 (bytes), got {text!r}",
                          source=source, value=text)
    return int(value)


_DECIMAL = {"": 1.0, "k": 1e3, "m": 1e6, "g": 1e9, "t": 1e12}


def parse_count(text: Any, *, source: str = "--max-steps") -> int:
    """A number of integration steps from ``"1e9"``, ``"5000000"``, ``"2G"`` or a number (decimal units: k = 1e3,
    M = 1e6, G = 1e9, T = 1e12); a ConfigError naming ``source`` otherwise.

    Examples
    --------
    >>> parse_count("1e9"), parse_count("2G"), parse_count(500)
    (1000000000, 2000000000, 500)
    """
    value = _scaled(text, _DECIMAL, "")
    if not (math.isfinite(value) and value >= 1 and value == int(value)):
        raise ConfigError(f"expected a whole number of integration steps >= 1, such as 1e9, 5000000 or 2G, got "
                          f"{text!r}", source=source, value=text)
    return int(value)


def format_bytes(n: float) -> str:
    """``n`` bytes for a reader.

    Examples
    --------
    >>> format_bytes(3 * 2**30), format_bytes(1536), format_bytes(8e15)
    ('3.00 GiB', '1.50 KiB', '7.11 PiB')
    """
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024:
            return f"{n:.0f} B" if unit == "B" else f"{n:.2f} {unit}"
        n /= 1024
    return f"{n:.2f} PiB"


@dataclass(frozen=True)
class Limits:
    """The most a run may take: ``max_memory`` (bytes) and ``max_steps`` (integration steps)."""

    max_memory: int
    max_steps: int
    memory_source: str = "default"

    @classmethod
    def current(cls) -> Limits:
        """The limits in force: ``PEINTRE_MAX_MEMORY`` / ``PEINTRE_MAX_STEPS`` if set, else the defaults
        (memory ``min(2 GiB, MemAvailable / 2)``, steps 1e9)."""
        env_m, env_s = os.environ.get(ENV_MEMORY), os.environ.get(ENV_STEPS)
        if env_m:
            mem, src = parse_size(env_m, source=ENV_MEMORY), "--max-memory"
        else:
            avail = _available_now()
            mem = DEFAULT_MAX_MEMORY if avail is None else min(DEFAULT_MAX_MEMORY, avail // 2)
            src = "default: 2 GiB" if avail is None or mem == DEFAULT_MAX_MEMORY else (
                f"default: half of the {format_bytes(avail)} available")
        steps = parse_count(env_s, source=ENV_STEPS) if env_s else DEFAULT_MAX_STEPS
        return cls(mem, steps, src)


@contextlib.contextmanager
def limits(max_memory: Any = None, max_steps: Any = None) -> Iterator[Limits]:
    """Run the enclosed simulations under other limits (also in the worker processes of a study).

    Examples
    --------
    >>> with limits(max_memory="1G", max_steps=1e6) as lim:
    ...     lim.max_memory, lim.max_steps
    (1073741824, 1000000)
    """
    saved = {k: os.environ.get(k) for k in (ENV_MEMORY, ENV_STEPS)}
    try:
        if max_memory is not None:
            os.environ[ENV_MEMORY] = str(parse_size(max_memory))
        if max_steps is not None:
            os.environ[ENV_STEPS] = str(parse_count(max_steps, source="--max-steps"))
        yield Limits.current()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def allow(*checks: str) -> Iterator[None]:
    """Run what the named checks would refuse, on purpose (to study a failure): they only warn.

    ``checks`` among :data:`CHECKS`, or ``"all"``; the CLI's ``--allow-infeasible`` is ``allow("all")``.

    Examples
    --------
    >>> with allow("reach"):
    ...     allowed()
    ('reach',)
    """
    names = CHECKS if "all" in checks else checks
    for c in names:
        if c not in CHECKS:
            raise ConfigError(f"expected checks among {', '.join(CHECKS)} or 'all', got {c!r}", key="allow", value=c)
    saved = os.environ.get(ENV_ALLOW)
    os.environ[ENV_ALLOW] = ",".join(sorted(set(allowed()) | set(names)))
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop(ENV_ALLOW, None)
        else:
            os.environ[ENV_ALLOW] = saved


def allowed() -> tuple[str, ...]:
    """The checks whose refusals are only warnings now (see :func:`allow`)."""
    return tuple(c for c in os.environ.get(ENV_ALLOW, "").split(",") if c in CHECKS)

