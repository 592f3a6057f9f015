"""What a run will cost, before it allocates: :class:`RunPlan` (steps, the bytes of every recorded series
and working table, the time estimate) and the plans of the dynamic and kinematic loops.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from ...errors import RunTooLarge
from ...model import PlanarArm
from ..recording import recorded_rows
from .budget import Limits, format_bytes

__all__ = [
    "RATES",
    "RunPlan",
    "observe",
    "plan_dynamic",
    "plan_kinematic",
]

RATES = {"compiled-dynamic": 1e6, "compiled-kinematic": 8e4, "python": 8e2}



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
    (10000, 10001, 384)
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
                   (f"working rows of the Result ({x} x N)", d * kr * n)]  # the loop's rows: no copies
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


# -- who is told when a run starts ---------------------------------------------------------------------------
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
