"""Before a run starts: what it will cost (a :class:`RunPlan`) and whether it can succeed (feasibility).

Every simulation entry point (:func:`~peintre.simulate`, :func:`~peintre.simulate_kinematic`,
:func:`~peintre.simulate_batch`, and through them every experiment, study and sweep) calls one
``preflight_*`` function right after checking its arguments and before allocating anything:

* **the plan**: integration steps and the bytes of every recorded series and working table. Above the
  limits (:class:`Limits`: memory ``min(2 GiB, MemAvailable / 2)``, steps ``1e9``; raised by
  ``--max-memory`` / ``--max-steps`` or :func:`limits`) the run is refused with :class:`~peintre.errors.RunTooLarge`,
  naming duration, dt, the series, the estimate and what to change;
* **feasibility**: a task path against the reachable annulus ``r_min <= |r - base| <= r_max``, joint
  targets and starts against the joint limits, gains against the control rate, torque limits against
  gravity. A run that cannot succeed is refused with :class:`~peintre.errors.Infeasible`; a known risk
  becomes a warning carried by the Result (``meta["warnings"]``).
"""

from __future__ import annotations

import contextlib
import enum
import math
import os
import re
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..dynamics import gravity_vector, mass_matrix
from ..errors import ConfigError, Infeasible, RunTooLarge
from ..ik import workspace_radii
from ..model import PlanarArm
from .recording import recorded_rows

__all__ = [
    "DEFAULT_MAX_MEMORY",
    "DEFAULT_MAX_STEPS",
    "Severity",
    "Finding",
    "Limits",
    "RunPlan",
    "limits",
    "observe",
    "parse_size",
    "format_bytes",
    "mem_available",
    "plan_dynamic",
    "plan_kinematic",
    "reach_findings",
    "joint_findings",
    "gain_findings",
    "axis_finding",
    "torque_findings",
    "decide",
    "allow",
    "allowed",
    "CHECKS",
    "preflight_dynamic",
    "preflight_kinematic",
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
PATH_SAMPLES = 1025
#: A path point farther than this outside the annulus (in units of the reach) is out of reach.
REACH_TOL = 1e-9
#: A path point within this share of the reach of a workspace boundary runs near a singularity.
NEAR_BOUNDARY = 1e-3
#: A sampled joint loop that amplifies an error more than this over the run cannot succeed.
MAX_GROWTH = 1e3
#: Steps per second assumed for the wall-time estimate (measured on the 4-joint arm, one shared core).
RATES = {"compiled-dynamic": 1e6, "compiled-kinematic": 8e4, "python": 8e2}


class Severity(enum.Enum):
    """How bad a finding is: a ``WARNING`` runs and is carried; ``FAILED`` refuses the run."""

    WARNING = "warning"
    FAILED = "failed"


@dataclass(frozen=True)
class Finding:
    """One result of a feasibility check: which check, how bad, what it found and what to change."""

    check: str
    severity: Severity
    message: str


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


def parse_size(text: Any, *, source: str = "--max-memory") -> int:
    """Bytes from ``"512M"``, ``"2G"``, ``"1.5GiB"``, ``"4e9"`` or a number (binary units).

    Examples
    --------
    >>> parse_size("2G"), parse_size("512MiB"), parse_size(1000)
    (2147483648, 536870912, 1000)
    """
    m = re.fullmatch(r"\s*([0-9.eE+]+)\s*([kKmMgGtT]?)(i?[bB])?\s*", str(text))
    try:
        value = float(m.group(1)) * _UNITS[m.group(2).lower()] if m else math.nan
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"expected a positive size such as 512M, 2G or 4e9 (bytes), got {text!r}",
                          source=source, value=text)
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
        steps = int(parse_size(env_s, source=ENV_STEPS)) if env_s else DEFAULT_MAX_STEPS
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
            os.environ[ENV_STEPS] = str(parse_size(max_steps, source="--max-steps"))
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


_OBSERVERS: list[Callable[[RunPlan], None]] = []


@contextlib.contextmanager
def observe(fn: Callable[[RunPlan], None]) -> Iterator[None]:
    """Call ``fn(plan)`` for every run that starts inside the block (accepted by the plan and the checks; the
    CLI announces long runs)."""
    _OBSERVERS.append(fn)
    try:
        yield
    finally:
        _OBSERVERS.remove(fn)


# -- the plan ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunPlan:
    """What a run will cost, computed before it allocates anything.

    Parameters
    ----------
    what : str
        The entry point (``"simulate"``, ``"simulate_kinematic"``, ``"simulate_batch"``).
    duration, dt, control_dt : float
        Simulated time, plant step and control (sampling) period (s).
    steps : int
        Integration steps (plant steps times robots).
    samples : int
        Recorded samples per robot.
    series : tuple of (str, int)
        Each recorded series or working table and its bytes.
    engine : str
        A key of :data:`RATES` (for the wall-time estimate).
    record_every : int or None
        The recording stride, or None where the entry point records every sample.
    ticks : int
        Ticks (or steps) of the recorded grid, ``thinned``: the bytes that ``record_every`` thins (the
        others, such as the reference tables, are per tick whatever it is); they give the smallest
        ``record_every`` that fits the memory limit (0: unknown).
    transient : (str, int) or None
        A table built and freed before the records are allocated (the desired path's evaluation): the
        peak holds the larger of it and the thinned series, so it counts by its excess over them.
    """

    what: str
    duration: float
    dt: float
    control_dt: float
    steps: int
    samples: int
    series: tuple[tuple[str, int], ...]
    engine: str
    record_every: int | None = None
    ticks: int = 0
    thinned: int = 0
    transient: tuple[str, int] | None = None

    @property
    def bytes(self) -> int:
        """The peak: the series, and a transient table's excess over the thinned series."""
        return int(sum(b for _, b in self.series)) + self._excess()

    def _excess(self) -> int:
        return max(0, self.transient[1] - self.thinned) if self.transient is not None else 0

    @property
    def seconds(self) -> float:
        """Estimated wall time (s)."""
        return self.steps / RATES[self.engine]

    def describe(self) -> str:
        """One line: steps, samples, memory by series, estimated time."""
        extra = ((f"{self.transient[0]} (transient)", self.transient[1]),) if self._excess() else ()
        big = sorted(self.series + extra, key=lambda s: -s[1])
        parts = ", ".join(f"{name} {format_bytes(b)}" for name, b in big[:6])
        more = f" and {len(big) - 6} more" if len(big) > 6 else ""
        return (f"{self.what}: duration = {self.duration:g} s, dt = {self.dt:g} s, control_dt = {self.control_dt:g} s "
                f"-> {self.steps:.3g} steps, {self.samples:.3g} samples, {format_bytes(self.bytes)} ({parts}{more}), "
                f"about {_duration(self.seconds)}")

    def check(self, lim: Limits | None = None) -> RunPlan:
        """Refuse (:class:`~peintre.errors.RunTooLarge`) a plan above the limits; return it otherwise."""
        lim = Limits.current() if lim is None else lim
        max_steps, which = lim.max_steps, ""
        if self.engine == "python":  # the same budget of time: a Python loop is ~1000 times slower
            max_steps = max(1, int(lim.max_steps * RATES["python"] / RATES["compiled-dynamic"]))
            which = f" for a Python loop ({lim.max_steps:.3g} for the compiled loops, scaled by their speeds)"
        if self.steps > max_steps:
            raise RunTooLarge(
                f"refused before starting: {self.describe()}; {self.steps:.3g} steps exceed the limit of "
                f"{max_steps:.3g}{which}. Change: a shorter duration, a larger dt{self._fewer_ticks()}, or raise the "
                "limit with --max-steps (Python: peintre.simulation.plan.limits(max_steps=...))",
                plan=self)
        if self.bytes > lim.max_memory:
            raise RunTooLarge(
                f"refused before allocating: {self.describe()}; {format_bytes(self.bytes)} exceed the memory limit of "
                f"{format_bytes(lim.max_memory)} ({lim.memory_source}). Change: {self._record_hint(lim)}a shorter "
                "duration, a larger dt or control_dt, or raise the limit with --max-memory (Python: "
                "peintre.simulation.plan.limits(max_memory=...))",
                plan=self)
        return self

    def announce(self) -> RunPlan:
        """Tell the observers (:func:`observe`) that this run starts now."""
        for fn in list(_OBSERVERS):
            fn(self)
        return self

    def _fewer_ticks(self) -> str:
        return "" if self.what == "simulate_kinematic" else " (dt up to control_dt)"

    def _record_hint(self, lim: Limits) -> str:
        if self.record_every is None:
            return f"{self.what} records every sample, so choose "
        fits = self.record_every_within(lim.max_memory)
        if fits is None:
            return f"record_every > {self.record_every} (it thins the recorded series only), "
        if fits == 0:
            return (f"record_every cannot help (the tables kept per tick, {format_bytes(self.bytes - self.thinned)}, "
                    "are over the limit alone), so choose ")
        return f"record_every = {fits} or more (it thins the recorded series, not the tables per tick), "

    def record_every_within(self, max_memory: int) -> int | None:
        """The smallest ``record_every`` whose plan fits ``max_memory`` bytes (0: none; None: unknown).

        Examples
        --------
        >>> p = plan_dynamic(PlanarArm.default(), 100.0, 1e-3, 1e-3, 1, 100_000)
        >>> r = p.record_every_within(10 * 2**20)
        >>> plan_dynamic(PlanarArm.default(), 100.0, 1e-3, 1e-3, 1, 100_000, record_every=r).bytes <= 10 * 2**20
        True
        """
        if not self.ticks or not self.thinned or self.record_every is None:
            return None
        per_row = self.thinned / self.samples
        fixed = self.bytes - self._excess() - self.thinned
        if self.transient is not None and fixed + self.transient[1] > max_memory:
            return 0
        rows = int((max_memory - fixed) // per_row)
        if rows < 2:
            return 0
        return max(self.record_every, -(-self.ticks // (rows - 1)))


def _duration(s: float) -> str:
    if s < 60:
        return f"{s:.2g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    if s < 3 * 86400:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


def plan_dynamic(arm: PlanarArm, duration: float, dt: float, h: float, nsub: int, n_ticks: int, *,
                 what: str = "simulate", n_robots: int = 1, record_every: int | None = None,
                 noise: bool = False, reference: str = "none", compiled: bool = True) -> RunPlan:
    """The plan of a forward-dynamics run (:func:`~peintre.simulate` or :func:`~peintre.simulate_batch`).

    ``reference`` is ``"joint"`` (a joint reference table K x 3 x N), ``"task"`` (a half-tick task table
    (2K - 1) x 3 x 2, and a joint table for a two-layer scheme) or ``"none"``.

    Examples
    --------
    >>> p = plan_dynamic(PlanarArm.default(), 10.0, 1e-3, 1e-3, 1, 10_000)
    >>> p.steps, p.samples, p.bytes // 10_001
    (10000, 10001, 640)
    """
    n, k = arm.n, n_ticks + 1
    d = 8  # bytes per double
    rec = int(record_every or 1)
    series: list[tuple[str, int]] = [("t (K, and its integer index)", 2 * d * k)]
    if what == "simulate_batch":
        kr = n_ticks // rec + 1
        series.append((f"q, qd, tau ({n_robots} x {kr} x {n} each)", 3 * d * n_robots * kr * n))
    else:  # the recorded rows (peintre.simulation.recording): K, or ceil((K - 1) / record_every) + 1
        kr, x = recorded_rows(n_ticks, rec), "K" if rec == 1 else "Kr"
        series += [(f"q, qd, qdd, tau, tau_cmd, integral ({x} x N each)", 6 * d * kr * n),
                   (f"reference q_d, qd_d, qdd_d ({x} x 3 x N)", 3 * d * kr * n),
                   (f"energy, r, r_d, task_error ({x} x 6)", 6 * d * kr),
                   (f"working copies ({x} x 9N)", 9 * d * kr * n)]
    if noise:
        series.append(("sensor noise (K x 2N)", 2 * d * k * n))
    if reference == "joint":
        series.append(("joint reference table (K x 3 x N)", 3 * d * k * n))
    elif reference == "task":
        series.append(("task reference table (2K x 3 x 2)", 12 * d * k))
    single = what != "simulate_batch"
    return RunPlan(what, float(duration), float(dt), float(h), int(n_ticks) * int(nsub) * n_robots,
                   recorded_rows(n_ticks, rec) if single else k, tuple(series),
                   "compiled-dynamic" if compiled else "python", rec, int(n_ticks) if single else 0,
                   sum(b for _, b in series[1:5]) if single else 0)


def plan_kinematic(arm: PlanarArm, n_levels: int, nsteps: int, dt: float, *, compiled: bool = True,
                   record_every: int = 1) -> RunPlan:
    """The plan of a kinematic (CLIK) run of ``n_levels`` task levels (recorded every ``record_every`` steps).

    Examples
    --------
    >>> p = plan_kinematic(PlanarArm.default(), 1, 10_000, 1e-3)
    >>> p.samples, p.bytes // 10_001
    (10001, 432)
    """
    n, k, d, lv = arm.n, nsteps + 1, 8, n_levels
    kr, x = recorded_rows(nsteps, record_every), "K" if record_every == 1 else "Kr"
    # the compiled loop's tables: the half-step grid (2K, and its index) and the path's evaluation on it (16
    # doubles per half step beyond the r_d, rd_d it keeps; measured with tracemalloc on the circle) exist
    # before the records do; the Python loop evaluates the path at each step instead
    transient = ("the half-step grid and the desired path's evaluation", 4 * d * k + 32 * d * k * lv)
    series = (
        ("t (K, and its integer index)", 2 * d * k),
        (f"q, qd ({x} x N each)", 2 * d * kr * n),
        (f"diagnostics ({lv} level(s) x {x} x 7)", 7 * d * kr * lv),
        (f"desired path r_d, rd_d on the half steps ({lv} x 2K x 2 each)", 8 * d * k * lv if compiled else 0),
        (f"r, r_d, task_error, sigma_min, cond, damping, manipulability ({x} x 9)", 9 * d * kr),
        (f"working copies ({x} x 5N)", 5 * d * kr * n),
    )
    return RunPlan("simulate_kinematic", float(nsteps * dt), float(dt), float(dt), int(nsteps), kr, series,
                   "compiled-kinematic" if compiled else "python", int(record_every), int(nsteps),
                   sum(b for i, (_, b) in enumerate(series) if i in (1, 2, 4, 5)), transient if compiled else None)


# -- feasibility ------------------------------------------------------------------------------------------
def _times(duration: float, samples: int = PATH_SAMPLES) -> np.ndarray:
    return np.linspace(0.0, float(duration), samples)


def reach_findings(arm: PlanarArm, path: Any, duration: float, *, orientation: float | None = None,
                   what: str = "the task path") -> list[Finding]:
    """The path ``path.evaluate(t)[0]`` against the annulus the arm reaches (base at the origin).

    Refused when a point lies outside ``[r_min, r_max]`` (with the tip angle given, the wrist point against
    the annulus of the other links), naming the share of the path out of reach and the first time; a
    warning when it comes within ``NEAR_BOUNDARY`` of the reach of a boundary (a singular arm).

    Examples
    --------
    >>> from peintre import Circle
    >>> f = reach_findings(PlanarArm.default(), Circle((0.5, 0.5), 5.0, 10.0), 10.0)
    >>> f[0].severity.value, "100.0 %" in f[0].message
    ('failed', True)
    """
    if not hasattr(path, "evaluate"):
        return []
    t = _times(duration)
    r = np.asarray(path.evaluate(t)[0], dtype=float).reshape(t.shape[0], -1)[:, :2]
    if not np.all(np.isfinite(r)):
        return [Finding("reach", Severity.FAILED, f"{what} holds non-finite points")]
    r = r - np.asarray(getattr(arm, "base_position", (0.0, 0.0)), dtype=float)  # |r - base|
    lengths, label = arm.lengths, "the tip"
    if orientation is not None and arm.n > 1:
        r = r - arm.lengths[-1] * np.array([math.cos(orientation), math.sin(orientation)])
        lengths, label = arm.lengths[:-1], f"the wrist (tip angle {orientation:g} rad)"
    lo, hi = workspace_radii(lengths)
    d = np.hypot(r[:, 0], r[:, 1])
    tol = REACH_TOL * arm.reach
    out = (d > hi + tol) | (d < lo - tol)
    if out.any():
        i = int(np.argmax(out))
        side = f"beyond the reach {hi:.4g} m" if d[i] > hi else f"inside the unreachable disc of radius {lo:.4g} m"
        return [Finding("reach", Severity.FAILED,
                        f"{what} is out of reach of {label} on {100 * out.mean():.1f} % of the run, first at t = "
                        f"{t[i]:.4g} s ({d[i]:.4g} m from the base, {side}; the arm reaches {lo:.4g} m <= |r| <= "
                        f"{hi:.4g} m); change the path (centre, radius) or the robot")]
    near = (d > hi - NEAR_BOUNDARY * arm.reach) | ((lo > 0) & (d < lo + NEAR_BOUNDARY * arm.reach))
    if near.any():
        i = int(np.argmax(near))
        return [Finding("reach", Severity.WARNING,
                        f"{what} runs along the workspace boundary (within {NEAR_BOUNDARY * arm.reach:.3g} m of it on "
                        f"{100 * near.mean():.1f} % of the run, first at t = {t[i]:.4g} s): the arm is singular there")]
    return []


def joint_findings(arm: PlanarArm, q: Any, what: str, severity: Severity, times: Any = None) -> list[Finding]:
    """Joint values ``q`` (N,) or (K, N) against the joint limits ``[q_min, q_max]``.

    Examples
    --------
    >>> arm = PlanarArm.default().replace(q_min=[-1.0] * 4, q_max=[1.0] * 4)
    >>> joint_findings(arm, [0.0, 2.0, 0.0, 0.0], "the target", Severity.FAILED)[0].message[:36]
    'the target q2 = 2 rad is outside its'
    """
    qa = np.atleast_2d(np.asarray(q, dtype=float))
    lo, hi = arm.q_min, arm.q_max
    bad = (qa < lo) | (qa > hi)
    out = []
    for j in np.nonzero(bad.any(axis=0))[0][:3]:
        i = int(np.argmax(bad[:, j]))
        when = f" at t = {float(np.asarray(times)[i]):.4g} s" if times is not None and qa.shape[0] > 1 else ""
        robots = f" (robot {i})" if times is None and qa.shape[0] > 1 else ""
        out.append(Finding("joint-limits", severity,
                           f"{what} q{j + 1} = {qa[i, j]:.4g} rad{robots}{when} is outside its limits "
                           f"[{lo[j]:g}, {hi[j]:g}] rad"
                           + ("; choose a target inside the limits" if severity is Severity.FAILED else
                              " (the simulation does not enforce the limits)")))
    return out


def loop_growth(a: float, b: float) -> float:
    """Spectral radius of the sampled PD loop on a double integrator (zero-order hold).

    With ``a = Kp h^2 / m`` and ``b = Kd h / m`` the error obeys ``x+ = A x``, ``A = [[1 - a/2, 1 - b/2],
    [-a, 1 - b]]`` (in units of h): trace ``2 - a/2 - b``, determinant ``1 - b + a/2``; it is stable iff
    ``a / 2 < b < 2`` (Jury).

    Examples
    --------
    >>> loop_growth(1e-4, 0.02) < 1, loop_growth(1e-4, 2.5) > 1
    (True, True)
    """
    tr, det = 2.0 - a / 2.0 - b, 1.0 - b + a / 2.0
    disc = tr * tr - 4.0 * det
    if disc < 0.0:  # a complex pair: |lambda|^2 = det
        return math.sqrt(det)
    root = math.sqrt(disc)
    return max(abs(tr + root), abs(tr - root)) / 2.0


def gain_findings(arm: PlanarArm, kp: Any, kd: Any, h: float, n_ticks: int, q: Any, *, unit: bool = False,
                  label: str = "the controller", tau_lim: Any = np.inf) -> list[Finding]:
    """Joint gains against the control period ``h``: the stiffness rule of the sampled loop.

    Each joint is taken as a double integrator of inertia ``m_i = M_ii(q)`` (never less than the effective
    inertia ``1 / (M^-1)_ii`` it shows with the other joints free, so the most stable reading; 1 for
    computed torque, ``unit``) under a PD held over ``h``. Refused when
    an error grows more than ``MAX_GROWTH`` times over the run (``rho^K``); a warning when the loop is
    unstable but slower, or when ``Kd h / m >= 0.5`` (the design rule ``2 zeta omega h << 1`` broken), and
    on a joint with a finite torque limit (saturation bounds the growth the linear rule predicts).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> [f.severity.value for f in gain_findings(arm, [1e4, 5e3, 2500, 1250], [500, 250, 125, 62.5], 1e-3,
    ...                                          1000, [0.0] * 4)]
    ['failed']
    """
    n = arm.n
    lim, kp, kd = (np.resize(np.asarray(x, dtype=float), n).tolist() for x in (tau_lim, kp, kd))
    m = [1.0] * n if unit else np.diag(mass_matrix(arm, np.asarray(q, dtype=float))).tolist()
    return [f for j in range(n) if (f := axis_finding(f"{label} on joint {j + 1}", kp[j], kd[j], m[j], h, n_ticks,
                                                      limited=math.isfinite(lim[j]))) is not None]


def axis_finding(where: str, kp: float, kd: float, m: float, h: float, n_ticks: int, *,
                 limited: bool = False) -> Finding | None:
    """The stiffness rule for one axis ``m e'' + Kd e' + Kp e = 0`` under a PD held over ``h`` (see
    :func:`gain_findings`); None when the sampled loop is well inside its stable region.

    Examples
    --------
    >>> axis_finding("the law", 100.0, 20.0, 1.0, 1e-3, 1000) is None
    True
    """
    a, b = kp * h * h / m, kd * h / m
    rho = loop_growth(a, b)
    growth = n_ticks * math.log(rho) if rho > 0 else -math.inf
    inertia = "" if m == 1.0 else f" against the inertia {m:.3g} kg m^2"
    what = (f"{where}: Kp = {kp:.4g}, Kd = {kd:.4g}{inertia} at control_dt = {h:g} s gives Kd h / m = {b:.3g}, "
            f"Kp h^2 / m = {a:.3g}")
    if rho > 1 and growth > math.log(MAX_GROWTH) and not limited:
        return Finding("gains", Severity.FAILED,
                       f"{what}: the sampled loop is unstable (an error grows {rho:.3g} times per period; stable "
                       f"needs Kp h / 2 < Kd < 2 m / h); {_gain_remedy(kp, kd, m)}")
    if rho > 1 or b >= 0.5:
        return Finding("gains", Severity.WARNING,
                       f"{what}: the sampled loop is {'slowly unstable' if rho > 1 else 'near its limit'} (the "
                       "design rule wants 2 zeta omega h << 1): the response is not the continuous one")
    return None


def _gain_remedy(kp: float, kd: float, m: float) -> str:
    if kd <= 0:
        return "add damping (Kd > Kp h / 2) or lower Kp"
    hmax = min(2 * m / kd, 2 * kd / kp if kp > 0 else math.inf)
    return f"use control_dt < {hmax:.3g} s (and dt with it) or smaller gains"


def torque_findings(arm: PlanarArm, tau_lim: Any, q0: Any, q_target: Any = None) -> list[Finding]:
    """Torque limits against the gravity torque ``|G(q)|`` at the start (a warning: the arm sags first)
    and at a regulation target (refused: the target cannot be held)."""
    lim = np.broadcast_to(np.asarray(tau_lim, dtype=float), (arm.n,))
    if not np.isfinite(lim).any():
        return []
    out = []
    for q, what, sev in ((q0, "at the start", Severity.WARNING), (q_target, "at the target", Severity.FAILED)):
        if q is None:
            continue
        g = np.abs(gravity_vector(arm, np.asarray(q, dtype=float)))
        bad = np.nonzero(g > lim * (1 + 1e-9))[0]
        if bad.size:
            j = int(bad[np.argmax(g[bad] / lim[bad])])
            tail = ("; the target cannot be held: raise tau_max or choose another target" if sev is Severity.FAILED
                    else ": the arm sags before the controller can act (torque saturated from the start)")
            out.append(Finding("torque", sev, f"gravity {what} needs |G{j + 1}| = {g[j]:.4g} N m on joint {j + 1}, "
                                              f"beyond its limit {lim[j]:.4g} N m{tail}"))
    return out


def decide(findings: Sequence[Finding], *, what: str = "run") -> list[str]:
    """Raise :class:`~peintre.errors.Infeasible` naming every refusal; return the warnings' messages."""
    ok = allowed()
    findings = [Finding(f.check, Severity.WARNING, f"{f.message} (allowed on purpose: run anyway)")
                if f.severity is Severity.FAILED and f.check in ok else f for f in findings]
    failed = [f for f in findings if f.severity is Severity.FAILED]
    if failed:
        reasons = "; ".join(f.message for f in failed)
        raise Infeasible(f"refused: this {what} cannot succeed: {reasons}. To run it anyway on purpose: "
                         f"--allow-infeasible (Python: peintre.simulation.plan.allow({failed[0].check!r}))",
                         findings=tuple(failed) + tuple(f for f in findings if f not in failed), key=failed[0].check)
    return [f.message for f in findings]


# -- the hooks --------------------------------------------------------------------------------------------
def _controller_findings(arm: PlanarArm, controller: Any, q0: np.ndarray, h: float, n_ticks: int,
                         duration: float) -> list[Finding]:
    from ..control.joint_space import JointController, torque_limits
    from ..control.task_space import TaskSpaceTwoLayer, _TaskBase

    found: list[Finding] = []
    tau_lim = np.asarray(arm.tau_max, dtype=float)
    if isinstance(controller, _TaskBase):
        found += reach_findings(arm, controller.path, duration, what="the task path")
        tau_lim = torque_limits(arm, controller.tau_max)
        inner = controller.inner_controller() if isinstance(controller, TaskSpaceTwoLayer) else None
        if inner is None:  # the one-layer law is unit-inertia in task space: e'' + Kd_t e' + Kp_t e = 0, sampled
            f = axis_finding(f"the {controller.name} controller in task space", float(controller.kp),
                             float(controller.kd), 1.0, h, n_ticks, limited=bool(np.isfinite(tau_lim).any()))
            found += [f] if f is not None else []
        else:
            g = inner.resolved_gains(arm, q0)
            found += gain_findings(arm, g.kp, g.kd, h, n_ticks, q0, unit=inner.default_inertia == "unit",
                                   label=f"the inner {inner.name}", tau_lim=tau_lim)
    elif isinstance(controller, JointController) and controller.reference is not None:
        ref = controller.reference
        target = None
        if hasattr(ref, "evaluate"):
            t = _times(duration)
            found += joint_findings(arm, np.asarray(ref.evaluate(t)[0], dtype=float), "the reference",
                                    Severity.FAILED, times=t)
        else:
            target = np.asarray(ref, dtype=float)
            found += joint_findings(arm, target, "the target", Severity.FAILED)
        g = controller.resolved_gains(arm)
        tau_lim = torque_limits(arm, controller.tau_max)
        found += gain_findings(arm, g.kp, g.kd, h, n_ticks, q0 if target is None else target, tau_lim=tau_lim,
                               unit=controller.default_inertia == "unit", label=f"the {controller.name} controller")
        found += torque_findings(arm, tau_lim, None, target)
    return found + torque_findings(arm, tau_lim, q0)


def preflight_dynamic(arm: PlanarArm, controller: Any, q0s: Any, duration: float, dt: float, h: float, nsub: int,
                      n_ticks: int, *, what: str = "simulate", record_every: int | None = None, noise: Any = 0.0,
                      compiled: bool = True) -> list[str]:
    """Plan and check a forward-dynamics run before it allocates; return the warnings it carries.

    Raises :class:`~peintre.errors.RunTooLarge` above the :class:`Limits` and
    :class:`~peintre.errors.Infeasible` for a run that cannot succeed.
    """
    from ..control.joint_space import JointController
    from ..control.task_space import _TaskBase

    q0b = np.atleast_2d(np.asarray(q0s, dtype=float))
    reference = "task" if isinstance(controller, _TaskBase) else (
        "joint" if isinstance(controller, JointController) and hasattr(controller.reference, "evaluate") else "none")
    compiled = compiled and not callable_only(controller)
    plan = plan_dynamic(arm, duration, dt, h, nsub, n_ticks, what=what, n_robots=q0b.shape[0],
                        record_every=record_every, noise=_nonzero(noise), reference=reference, compiled=compiled)
    plan.check()
    found = _controller_findings(arm, controller, q0b[0], h, n_ticks, duration)
    warnings = decide(found, what=what.replace("_", " ") + " run")
    plan.announce()
    return warnings


def _nonzero(x: Any) -> bool:
    try:
        return bool(np.any(np.asarray(x, dtype=float)))
    except (TypeError, ValueError):
        return True  # refused later, by name, where it is used


def callable_only(controller: Any) -> bool:
    """True for a user's Python callable (runs in the Python loop)."""
    return callable(controller) and not hasattr(controller, "spec")


def preflight_kinematic(arm: PlanarArm, tasks: Sequence[Any], q0: Any, nsteps: int, dt: float, *,
                        compiled: bool = True, record_every: int = 1) -> list[str]:
    """Plan and check a kinematic run before it allocates; return the warnings it carries."""
    from ..tasks.end_effector import EndEffectorTask
    from ..tasks.joint import JointTask

    plan = plan_kinematic(arm, len(tasks), nsteps, dt, compiled=compiled, record_every=record_every).check()
    duration = nsteps * dt
    found: list[Finding] = []
    for k, task in enumerate(tasks):
        if isinstance(task, EndEffectorTask):
            found += reach_findings(arm, task.trajectory, duration, orientation=task.orientation,
                                    what=f"the path of level {k + 1}" if len(tasks) > 1 else "the task path")
        elif isinstance(task, JointTask) and task.joint < arm.n:
            j = task.joint
            if not arm.q_min[j] <= task.target <= arm.q_max[j]:
                found.append(Finding("joint-limits", Severity.FAILED,
                                     f"the level-{k + 1} target q{j + 1} = {task.target:.4g} rad is outside its limits "
                                     f"[{arm.q_min[j]:g}, {arm.q_max[j]:g}] rad; choose a target inside the limits"))
    warnings = decide(found, what="kinematic run")
    plan.announce()
    return warnings
