"""Checks of the joint count and of the parameter sets, without sympy (internal)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError

#: Largest N accepted (the cost grows like N^5: N = 4 takes < 1 s, N = 8 about 13 s with the code).
MAX_N = 12


def check_n(n: Any) -> int:
    """Return ``n`` as an int in ``1 .. MAX_N`` or raise :class:`~peintre.errors.ConfigError`."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_N:
        raise ConfigError(f"expected an integer number of joints in 1..{MAX_N}, got {n!r}", key="n", value=n)
    return n


# -- parameters ----------------------------------------------------------------------------
PARAM_KEYS = ("lengths", "masses", "com", "inertia")
#: The extra parameters of the general chain, in the order of the symbols ``o, d, Jr, b``.
GENERAL_KEYS = ("offsets", "com_across", "rotor_inertia", "base_position")


def _general_arrays(params: Any, n: int) -> list[tuple[float, ...]]:
    """``offsets`` (the base angle folded into the first), ``com_across``, ``rotor_inertia``, ``base_position``."""
    out = []
    for key in GENERAL_KEYS:
        want = 2 if key == "base_position" else n
        raw = params.get(key, (0.0,) * want) if isinstance(params, Mapping) else getattr(params, key)
        try:
            vals = [float(v) for v in raw]
        except (TypeError, ValueError):
            raise ConfigError(f"expected {want} numbers, got {raw!r}", key=key, value=raw) from None
        if len(vals) != want or not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"expected {want} finite numbers for a {n}-joint arm, got {raw!r}", key=key, value=raw)
        if key == "offsets":
            base = params.get("base_angle", 0.0) if isinstance(params, Mapping) else params.base_angle
            vals[0] += float(base)
        out.append(tuple(vals))
    return out


def param_arrays(params: Any, n: int, general: bool = False) -> tuple[tuple[float, ...], ...]:
    """``(lengths, masses, com, inertia, gravity)`` as float tuples, from a PlanarArm or a mapping.

    A mapping needs the keys ``lengths, masses, com, inertia`` (N values each) and may give
    ``gravity`` (2 values, default ``(0, -9.81)``). With ``general``, also ``offsets, com_across,
    rotor_inertia, base_position`` (default zeros; the base angle is folded into the first offset);
    without it, an arm that has any of them non-zero is refused (the reference-form equations would
    silently ignore them).
    """
    if not general and not isinstance(params, Mapping) and not getattr(params, "is_reference_form", True):
        raise ConfigError(
            "the arm has a base pose, joint offsets, CoMs across its links or rotor inertias, which the "
            "reference-form equations leave out: expected derive(..., general=True)",
            key="params",
        )
    if not general and isinstance(params, Mapping):
        extra = [k for k in (*GENERAL_KEYS, "base_angle") if k in params]
        if extra:
            raise ConfigError(f"keys {', '.join(extra)} need general=True", key="params")
    out = []
    for key in (*PARAM_KEYS, "gravity"):
        if isinstance(params, Mapping):
            if key not in params and key != "gravity":
                raise ConfigError(f"missing parameter (expected keys {', '.join(PARAM_KEYS)})", key=key)
            raw = params.get(key, (0.0, -9.81))
        else:
            try:
                raw = getattr(params, key)
            except AttributeError:
                raise ConfigError(
                    f"expected a PlanarArm or a mapping of parameters, got {type(params).__name__}",
                    key="params",
                ) from None
        want = 2 if key == "gravity" else n
        try:
            vals = tuple(float(v) for v in raw)
        except (TypeError, ValueError):
            raise ConfigError(f"expected {want} numbers, got {raw!r}", key=key, value=raw) from None
        if len(vals) != want or not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"expected {want} finite numbers for a {n}-joint arm, got {raw!r}", key=key, value=raw)
        out.append(vals)
    if general:
        out += _general_arrays(params, n)
        signs = getattr(params, "axis_sign", None) if not isinstance(params, Mapping) else params.get("axis_sign")
        if signs is not None and any(float(s) != 1.0 for s in signs):
            raise ConfigError(
                "the derivation takes every joint about +z; the arm has axis_sign -1 at joints "
                f"{[i for i, s in enumerate(signs) if float(s) != 1.0]} (0-based): expected all +1",
                key="axis_sign",
            )
    return tuple(out)
