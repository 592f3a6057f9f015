"""A sweep's plan, before any work: its size, the memory of a chunk, and what the preflight says of its points.

A sweep's chunks run their own compiled batch (:func:`peintre._kernels.sweep.sweep_batch`), which
:func:`peintre.simulate`'s preflight does not see; :func:`plan_sweep` applies the same limits and checks
(:mod:`peintre.simulation.plan`) to the sweep as a whole, in the driver, before the output folder is made:

* **size**: the integration steps of every point (and the robot-steps, control periods) against
  ``Limits.max_steps`` (``--max-steps``; default 1e9, about 15 minutes of one core): refused with
  :class:`~peintre.errors.RunTooLarge`;
* **memory**: a sweep stores no trajectories. A chunk holds, per numba thread, the logs of ONE run
  (``K x 3N`` doubles, reused for the next point) and, per point, its plant, gains and limits, its noise
  table (``K x 2N``) if noisy and its reference table (``K x 3N``) if the reference is a factor; the
  chunks in memory at once on this machine (one per local worker) against ``Limits.max_memory``
  (``--max-memory``): refused with :class:`~peintre.errors.RunTooLarge`;
* **feasibility**: each point's gains against the control rate and its torque limits against gravity
  (:func:`~peintre.simulation.plan.axis_finding`, :func:`~peintre.simulation.plan.torque_findings`), its
  reference against the joint limits (:func:`~peintre.simulation.plan.joint_findings`), exactly as
  ``peintre run`` would check that point. Points that ``peintre run`` would refuse are NOT refused by the
  sweep: they run and are rows to report (often ``diverged = true``); the plan counts them per check. A
  sweep whose every point is refused is refused (:class:`~peintre.errors.Infeasible`), unless allowed
  (``--allow-infeasible``, :func:`peintre.simulation.plan.allow`). Up to :data:`CHECK_POINTS` points are
  checked one by one; a larger design is checked on an even sample of that many points (the counts say so).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._kernels.planar_dynamics import mass_k
from .._kernels.sweep import METRICS
from ..control import ComputedTorque
from ..dynamics import mass_matrix
from ..errors import ConfigError, Infeasible, RunTooLarge, locate
from ..model_spatial import SpatialArm
from ..simulation import plan as rp
from .binding import STRUCTURAL, Batch, Binding, batch_arrays, binding, own_tables, start_in_range, time_grid
from .design import Design, design_points
from .spec import SweepSpec

__all__ = ["SweepPlan", "plan_sweep", "check_design_size", "one_point_plan", "point_verdicts", "probe", "CHECK_POINTS"]

#: Points whose feasibility the plan checks one by one (~0.1 ms each; a larger design: an even sample of this many).
CHECK_POINTS = 10_000
#: Points per batch of the feasibility pass (bounds its memory as a chunk's).
_PASS = 2048
_D = 8  # bytes per double


@dataclass(frozen=True)
class SweepPlan:
    """What a sweep will cost and what the preflight says of its points, before any work.

    Parameters
    ----------
    n_points, chunk_size, n_chunks : int
    robot_steps : int
        Control periods of all the points (the throughput unit of the sweep).
    steps : int
        Integration steps of all the points (what ``--max-steps`` limits, as for ``peintre run``).
    max_ticks : int
        Control periods of the longest point.
    chunk_bytes : int
        Memory of one chunk (bytes): its per-thread logs and per-point tables; no trajectory is kept.
    concurrent : int
        Chunks in memory at once on this machine (local worker processes; 1 inline).
    checked : int
        Points whose feasibility was checked (all of them, or an even sample of :data:`CHECK_POINTS`).
    refused, warned : dict of str to int
        Points that ``peintre run`` would refuse, or run with a warning, counted by check (a point may
        count under several checks).
    n_refused, n_warned : int
        Checked points refused (by any check), and warned but not refused.
    example : str
        The first refused point's reason (empty if none).
    """

    n_points: int
    chunk_size: int
    n_chunks: int
    robot_steps: int
    steps: int
    max_ticks: int
    chunk_bytes: int
    concurrent: int
    checked: int = 0
    refused: dict[str, int] = field(default_factory=dict)
    warned: dict[str, int] = field(default_factory=dict)
    n_refused: int = 0
    n_warned: int = 0
    example: str = ""

    @property
    def memory(self) -> int:
        """Bytes of the chunks in memory at once on this machine."""
        return self.chunk_bytes * self.concurrent

    @property
    def seconds(self) -> float:
        """Estimated compute time on one core (s) (:data:`peintre.simulation.plan.RATES`)."""
        return self.steps / rp.RATES["compiled-dynamic"]

    def describe(self) -> str:
        """One line: points, steps, chunks and their memory, estimated time."""
        pts = f"{self.n_points} point{'s' if self.n_points != 1 else ''}"
        return (f"sweep: {pts}, {self.robot_steps:.3g} robot-steps ({self.steps:.3g} integration "
                f"steps, up to {self.max_ticks:.3g} control periods a point), {self.n_chunks} chunks of "
                f"{self.chunk_size} points, {rp.format_bytes(self.chunk_bytes)} a chunk x {self.concurrent} at once "
                f"(no trajectory is stored: per thread the logs of one run, per point its tables), about "
                f"{_hours(self.seconds)} of one core")

    def feasibility(self) -> str:
        """The preflight's counts in one sentence (empty when every checked point passes)."""
        if not (self.n_refused or self.n_warned):
            return ""
        of = f"{self.checked}" + ("" if self.checked == self.n_points else f" (an even sample of the {self.n_points})")

        def counts(d: Mapping[str, int]) -> str:
            return ", ".join(f"{k} {v}" for k, v in sorted(d.items()))

        parts = []
        if self.n_refused:
            parts.append(f"{self.n_refused} of {of} points would be refused by `peintre run` ({counts(self.refused)}); "
                         f"they run here and are rows to report. First: {self.example}")
        if self.n_warned:
            parts.append(f"{self.n_warned} would run with a warning ({counts(self.warned)})")
        return "preflight: " + "; ".join(parts)

    def check(self, lim: rp.Limits | None = None) -> SweepPlan:
        """Refuse a sweep above the limits (:class:`~peintre.errors.RunTooLarge`); return the plan."""
        lim = rp.Limits.current() if lim is None else lim
        # the two refusals are alike in shape only: each names its own limit, estimate and what to change
        if self.steps > lim.max_steps:
            raise RunTooLarge(
                f"refused before starting: {self.describe()}; {self.steps:.3g} steps exceed the limit of "
                f"{lim.max_steps:.3g}. Change: fewer points (samples, fewer levels), a shorter duration, a larger "
                "dt (up to control_dt), or raise the limit with --max-steps (Python: "
                "peintre.simulation.plan.limits(max_steps=...))", key="steps", value=self.steps)
        if self.memory > lim.max_memory:
            raise RunTooLarge(
                f"refused before allocating: {self.describe()}; {rp.format_bytes(self.memory)} exceed the memory "
                f"limit of {rp.format_bytes(lim.max_memory)} ({lim.memory_source}). Change: a smaller chunk_size, "
                "fewer --workers, a shorter duration or a larger control_dt, or raise the limit with --max-memory "
                "(Python: peintre.simulation.plan.limits(max_memory=...))", key="chunk_size", value=self.chunk_size)
        return self

    def check_feasible(self) -> SweepPlan:
        """Refuse (:class:`~peintre.errors.Infeasible`) a sweep whose every checked point is refused."""
        if self.checked and self.n_refused == self.checked:
            first = max(self.refused, key=lambda k: self.refused[k])
            raise Infeasible(
                f"refused: every one of the {self.checked} points checked "
                f"{'' if self.checked == self.n_points else f'(an even sample of the {self.n_points}) '}"
                f"cannot succeed ({', '.join(f'{k} {v}' for k, v in sorted(self.refused.items()))}); the first: "
                f"{self.example}. Change the factors' ranges, or run it anyway on purpose: --allow-infeasible "
                f"(Python: peintre.simulation.plan.allow({first!r}))", key=first)
        return self


def _hours(seconds: float) -> str:
    """``seconds`` as s, min, h or days, three digits."""
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def _structures(b: Binding, spec: SweepSpec, design: Design) -> dict[tuple, int]:
    """Points per distinct (duration, dt, control_dt, integrator)."""
    base = {**b.defaults, **spec.fixed}
    if not any(k in design.columns for k in STRUCTURAL):
        p = b.point(base)
        return {tuple(getattr(p, k) for k in STRUCTURAL): design.n}
    out: dict[tuple, int] = {}
    for i in range(design.n):
        p = b.point({**base, **design.point(i)})
        key = tuple(getattr(p, k) for k in STRUCTURAL)
        out[key] = out.get(key, 0) + 1
    return out


def _chunk_bytes(b: Binding, spec: SweepSpec, size: int, ticks: int, threads: int) -> int:
    """Bytes of one chunk of ``size`` points of ``ticks`` control periods on ``threads`` numba threads."""
    n, k = b.arm.n, ticks + 1
    noisy, own_reference = own_tables(b, spec.names, spec.fixed)
    logs = threads * (3 * k * n + 20 * n) * _D  # Q, QD, TAU of one run and the loop's work rows
    per_point = (8 * (n + 1) + 6 * n + 8 + len(METRICS) + 5) * _D + _D * k * n * (2 * noisy + 3 * own_reference)
    return int(logs + size * per_point + 3 * k * n * _D)  # and the shared reference table


def plan_sweep(spec: SweepSpec, design: Design, size: int, *, concurrent: int = 1, threads: int = 1) -> SweepPlan:
    """The :class:`SweepPlan` of ``design`` in chunks of ``size`` points, checked against the limits and, if
    they pass, with the feasibility counts (refusing a sweep whose every point is refused).

    Raises
    ------
    RunTooLarge
        Above ``--max-steps`` or ``--max-memory`` (before anything is allocated).
    Infeasible
        When every checked point would be refused (and the checks are not allowed).

    Examples
    --------
    >>> from peintre.sweeps.design import make_design
    >>> from peintre.sweeps import parse_spec
    >>> s = parse_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"],
    ...                 "fixed": {"duration": 0.1, "spline_duration": 0.1}, "factors": {"omega": [20.0, 5000.0]}})
    >>> p = plan_sweep(s, make_design(s), 1)
    >>> p.robot_steps, p.n_refused, p.refused
    (200, 1, {'gains': 1})
    """
    b = binding(spec.experiment, spec.arm)
    steps = robot_steps = max_ticks = 0
    for key, count in _structures(b, spec, design).items():
        _h, nsub, n_ticks = time_grid(*key[:3])  # duration, dt, control_dt
        steps += count * n_ticks * nsub
        robot_steps += count * n_ticks
        max_ticks = max(max_ticks, n_ticks)
    n_chunks = math.ceil(design.n / size)
    plan = SweepPlan(design.n, size, n_chunks, robot_steps, steps, max_ticks,
                     _chunk_bytes(b, spec, min(size, design.n), max_ticks, threads), concurrent)
    plan.check()
    refused, warned, n_ref, n_warn, example = _feasibility(b, spec, design)
    checked = len(_sample(design.n))
    plan = SweepPlan(**{**plan.__dict__, "checked": checked, "refused": refused, "warned": warned, "n_refused": n_ref,
                        "n_warned": n_warn, "example": example})
    return plan.check_feasible()


def check_design_size(spec: SweepSpec) -> int:
    """Refuse (:class:`~peintre.errors.RunTooLarge`) a design too large to even list, before it is made: its
    points times the fewest control periods a point can have against ``--max-steps``, and the table of its
    points against ``--max-memory``. Returns the number of points.

    Examples
    --------
    >>> from peintre.sweeps import parse_spec
    >>> s = parse_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"], "design": "random",
    ...                 "samples": 10**12, "factors": {"omega": {"uniform": [10.0, 40.0]}}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    peintre.errors.RunTooLarge: <spec>: samples: refused before starting: 1e+12 points (samples), of at least 6000 ...
    """
    b = binding(spec.experiment, spec.arm)
    n = design_points(spec)
    base = {**b.defaults, **spec.fixed}
    ends = [b.point({**base, **_ends(spec, k)}) for k in (0, 1)]  # the structural factors at either end
    grids = [time_grid(p.duration, p.dt, p.control_dt) for p in ends]
    ticks = min(g[2] for g in grids)
    steps = n * min(g[1] * g[2] for g in grids)
    lim = rp.Limits.current()
    what = "samples" if spec.design != "grid" else "grid points: the product of the factors' levels"
    if steps > lim.max_steps:
        raise RunTooLarge(
            f"refused before starting: {n:.4g} points ({what}), of at least {ticks} control periods each: at "
            f"least {n * ticks:.3g} robot-steps, {steps:.3g} integration steps exceed the limit of "
            f"{lim.max_steps:.3g}. Change: fewer points, a shorter duration, or raise the limit with --max-steps",
            key="samples" if spec.design != "grid" else "factors",
            value=n)
    table = n * (len(spec.factors) + 3) * _D
    if table > lim.max_memory:
        raise RunTooLarge(
            f"refused before allocating: the {n:.4g} points ({what}) take {rp.format_bytes(table)} to list, beyond "
            f"the memory limit of {rp.format_bytes(lim.max_memory)} ({lim.memory_source}). Change: fewer points, or "
            "split the sweep", key="samples" if spec.design != "grid" else "factors", value=n)
    return n


def _ends(spec: SweepSpec, end: int) -> dict[str, Any]:
    """The structural factors at their first (``end = 0``) or last level (low or high end of a range)."""
    out: dict[str, Any] = {}
    for f in spec.factors:
        if f.name in STRUCTURAL and f.name != "integrator":
            vals = sorted(f.levels) if f.levels is not None else [f.low, f.high]
            out[f.name] = vals[-end]
    return out


def one_point_plan(spec: SweepSpec, b: Binding, p: Any) -> SweepPlan:
    """The plan of the one point ``p`` (its parameters, :meth:`Binding.point`): checked before its arrays are
    built."""
    _h, nsub, n_ticks = time_grid(p.duration, p.dt, p.control_dt)
    return SweepPlan(1, 1, 1, n_ticks, n_ticks * nsub, n_ticks, _chunk_bytes(b, spec, 1, n_ticks, 1), 1)


def _sample(n: int) -> range:
    return range(0, n, max(1, math.ceil(n / CHECK_POINTS)))


def _feasibility(b: Binding, spec: SweepSpec, design: Design) -> tuple[dict, dict, int, int, str]:
    refused: dict[str, int] = {}
    warned: dict[str, int] = {}
    n_ref = n_warn = 0
    example = ""
    base = {**b.defaults, **spec.fixed}
    idx = list(_sample(design.n))
    for s in range(0, len(idx), _PASS):
        groups: dict[tuple, list[Any]] = {}
        for i in idx[s:s + _PASS]:  # the noise does not enter the checks: no noise tables
            p = b.point({**base, **design.point(i), "sensor_noise": 0.0, "sensor_noise_qd": 0.0})
            groups.setdefault(tuple(getattr(p, k) for k in STRUCTURAL), []).append(p)
        for points in groups.values():
            for verdict in point_verdicts(b, batch_arrays(b, points), points):
                bad = [f for f in verdict if f.severity is rp.Severity.FAILED]
                for c in {f.check for f in bad}:  # points, not findings, per check
                    refused[c] = refused.get(c, 0) + 1
                for c in {f.check for f in verdict if f.severity is rp.Severity.WARNING}:
                    warned[c] = warned.get(c, 0) + 1
                n_ref += bool(bad)
                n_warn += bool(verdict) and not bad
                example = example or (bad[0].message if bad else "")
    return refused, warned, n_ref, n_warn, example


def point_verdicts(b: Binding, x: Batch, points: list[Any]) -> list[list[rp.Finding]]:
    """For each point of the batch ``x``, the findings ``peintre run`` would make before running it (checks
    allowed on purpose, :func:`peintre.simulation.plan.allow`, are warnings).

    The gains are checked at the point's start (tracking) or target (regulation) against the inertia of its
    own plant (1 for computed torque), as :func:`peintre.simulation.plan.preflight_dynamic` does.
    """
    n = b.arm.n
    unit = b.cls is ComputedTorque
    tracking = b.part == "tracking"
    ok = set(rp.allowed())
    times = np.arange(x.n_ticks + 1) * x.h
    refs: dict[int, list[rp.Finding]] = {}
    axes: dict[tuple, rp.Finding | None] = {}
    arms: dict[float, Any] = {}
    M = np.zeros((n, n))
    out = []
    for j, p in enumerate(points):
        k = int(x.jidx[j])
        q_chk = x.Q0[j] if tracking else x.jrefs[k, 0, 0]
        if k not in refs:
            qd = x.jrefs[k, :, 0]
            refs[k] = (rp.joint_findings(b.arm, qd, "the reference", rp.Severity.FAILED, times=times[: len(qd)])
                       if tracking else rp.joint_findings(b.arm, qd[0], "the target", rp.Severity.FAILED))
        found = list(refs[k])
        if unit:
            m = np.ones(n)
        elif isinstance(b.arm, SpatialArm):  # its point's plant, by the public function (the spatial kind)
            pay = float(p.payload)
            m = np.diag(mass_matrix(arms.setdefault(pay, b.arm.with_payload(pay) if pay else b.arm), q_chk))
        else:
            mass_k(x.Ps[j], q_chk, M)
            m = np.diag(M)
        for i in range(n):
            key = (float(x.G[j, 0, i]), float(x.G[j, 1, i]), float(m[i]), i, bool(math.isfinite(x.TL[j, i])))
            if key not in axes:
                axes[key] = rp.axis_finding(f"the {b.cls.__name__} controller on joint {i + 1}", key[0], key[1],
                                            key[2], x.h, x.n_ticks, limited=key[4])
            if axes[key] is not None:
                found.append(axes[key])
        if np.isfinite(x.TL[j]).any():
            pay = float(p.payload)
            arm = arms.setdefault(pay, b.arm.with_payload(pay) if pay else b.arm)
            found += rp.torque_findings(arm, x.TL[j], x.Q0[j], None if tracking else q_chk)
        out.append([rp.Finding(f.check, rp.Severity.WARNING, f.message)
                    if f.severity is rp.Severity.FAILED and f.check in ok else f for f in found])
    return out


# -- the values of a spec, probed before any work ------------------------------------------------------------
def probe(spec: SweepSpec) -> SweepSpec:
    """``spec`` once its design's size fits the limits and every factor's levels (or a range's ends) build a
    batch: a value the experiment refuses (a negative noise, a duration off the control grid) is named by its
    key before any work (:class:`~peintre.errors.ConfigError`, :class:`~peintre.errors.RunTooLarge`).

    Examples
    --------
    >>> from peintre.sweeps.spec import read_spec
    >>> s = read_spec({"experiment": "track-computed-torque", "factors": {"omega": [10.0, 20.0]}})
    >>> probe(s) is s
    True
    """
    _size_first(spec)
    _probe(spec, binding(spec.experiment, spec.arm))
    return spec


def _size_first(spec: SweepSpec) -> None:
    """Refuse a design too large to list or run before probing its values (a probe builds a point's tables)."""
    try:
        check_design_size(spec)
    except RunTooLarge as exc:
        raise locate(exc, spec.source) from None
    except ConfigError:
        pass  # a bad value: the probe names it with its key


PROBE_LEVELS = 256


def _ends_of(levels: tuple[Any, ...]) -> tuple[Any, ...]:
    try:
        ends = [levels[0], levels[-1], min(levels), max(levels)]
    except TypeError:  # levels that do not compare (lists): the first and last
        ends = [levels[0], levels[-1]]
    out: list[Any] = []
    for v in ends:
        if not any(v is u or v == u for u in out):
            out.append(v)
    return tuple(out)


def _probe(spec: SweepSpec, b: Any) -> None:
    """Build the batch arrays of every level (of a factor with more than :data:`PROBE_LEVELS`: its first, last,
    smallest and largest) and both ends of every range (the other factors at their first level or low end), so
    that a value the experiment refuses (a negative noise, a duration off the control grid) is named before
    any work."""
    values: dict[str, tuple[Any, ...]] = {}
    for f in spec.factors:
        if f.levels is not None:
            values[f.name] = f.levels if len(f.levels) <= PROBE_LEVELS else _ends_of(f.levels)
        elif f.distribution == "integers":
            values[f.name] = (int(f.low), int(f.high) - 1)
        else:
            values[f.name] = (f.low, f.high)
    base = {**b.defaults, **spec.fixed, **{k: v[0] for k, v in values.items()}}  # a whole point
    probes: list[tuple[str, Any, dict[str, Any]]] = [("fixed", None, base)]
    for name, vals in values.items():
        probes += [(f"factors.{name}", v, {**base, name: v}) for v in vals]
    for key, v, p in probes:
        try:
            _probe_point(spec, b, p)
        except ConfigError as exc:
            if v is None:  # the first point: blame the first factor whose first value alone is refused
                key, v = _culprit(spec, b, values) or (key, v)
            what = f"the value {v!r} is refused" if v is not None else "refused"
            raise ConfigError(f"{what}: {exc}", source=spec.source, key=key, value=v) from exc


def _probe_point(spec: SweepSpec, b: Any, values: Mapping[str, Any]) -> None:
    p = b.point(values)
    _one_point_fits(spec, b, p)
    batch_arrays(b, [p])
    start_in_range(b, p)


def _culprit(spec: SweepSpec, b: Any, values: Mapping[str, tuple[Any, ...]]) -> tuple[str, Any] | None:
    """(key, value) of the first factor whose first value is refused with the others at their defaults."""
    fixed = {**b.defaults, **spec.fixed}
    try:
        _probe_point(spec, b, fixed)
    except ConfigError:
        return None  # the fixed values themselves
    for name, vals in values.items():
        try:
            _probe_point(spec, b, {**fixed, name: vals[0]})
        except ConfigError:
            return f"factors.{name}", vals[0]
    return None


def _one_point_fits(spec: SweepSpec, b: Any, p: Any) -> None:
    """Refuse (RunTooLarge) a probe point that alone exceeds the limits, before its arrays are allocated."""
    one_point_plan(spec, b, p).check()
