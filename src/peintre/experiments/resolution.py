"""The kinematic study (questions 4 to 7): six redundancy-resolution experiments on the circle.

Every experiment follows the study's circle (centre (0.5, 0.5) m, radius 0.5 m, one turn in 10 s) with
closed-loop inverse kinematics, integrated with RK4 at 1 kHz, and returns its Result and metrics.
``start="initial-error"`` starts at ``q0`` (the study's ``(pi/6,) * 4``, about 1.5 m from the circle);
``start="on-path"`` first solves the position IK for the circle's first point from the guess ``q0``.
Every experiment measures the time the joints ``band_joints`` (0-based; q1 and the last joint by default)
spend inside ``+-band_deg``, as the metric named after them (``band_fraction_q1_q4`` on the 4-joint arm).
The circle's centre is measured from the arm's base joint (``arm.base_position``, the origin on the
reference arm), so a robot imported with its base elsewhere draws the same circle relative to itself.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError, ExperimentFailed, OutOfRangeError, UnknownNameError
from ..ik import solve_ik
from ..metrics.resolution import MET_TOL, band_metric_name, kinematic_metrics
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..redundancy import (  # alike on purpose: redundancy/__init__'s import list (each resolver is used)
    Inverse,
    NullSpaceProjection,
    PseudoInverse,
    Resolver,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
)
from ..results import Result
from ..simulation.clik import simulate_kinematic
from ..simulation.plan import decide, reach_findings
from ..tasks import JointRange, JointTask
from ..trajectory import Circle
from .free_motion import joint_vector
from .parameters import Parameters
from .registry import Outcome, experiment
from .spatial_setup import spatial_start, tip_task

__all__ = ["STUDY_Q0", "BAND_JOINTS"]

#: The study's initial configuration for the initial-error case (rad).
STUDY_Q0 = [math.pi / 6] * 4
#: q1 and q4 (0-based), the joints of the +-10 degree band (q1 and the last joint on another arm).
BAND_JOINTS = [0, 3]
STARTS = ("initial-error", "on-path")


def _from_base(arm: PlanarArm, center: Any) -> list[float]:
    """The study's centre, given from the base joint, in the plane's coordinates (unchanged at the origin)."""
    c = [float(x) for x in center]
    if isinstance(arm, SpatialArm) or not arm.base_position.any():  # a spatial arm's circle: spatial_setup
        return c
    return [c[0] + float(arm.base_position[0]), c[1] + float(arm.base_position[1])] + c[2:]


def _circle(center: Any, radius: float, duration: float, timing: str) -> Circle:
    return Circle(center=center, radius=radius, duration=duration, timing=timing)


def _start(arm: PlanarArm, circle: Circle, start: str, q0: Any) -> np.ndarray:
    if start not in STARTS:
        raise UnknownNameError(f"expected one of {', '.join(STARTS)}, got {start!r}", key="start", value=start)
    q = joint_vector(arm, q0, "q0")
    if start == "initial-error":
        return q
    if isinstance(arm, SpatialArm):  # the pose of the path's start, reached by damped Newton steps
        return spatial_start(arm, circle, q)
    # the whole circle against the reachable annulus first: out of reach is a refusal (exit 2), not a failure
    decide(reach_findings(arm, circle, circle.duration, what="the circle"), what="kinematic run")
    ik = solve_ik(arm, circle.evaluate(0.0)[0], q, max_iter=500)
    if not ik.success:
        raise ExperimentFailed(f"on-path start: the IK for the circle's first point failed: {ik.message}")
    return np.array(ik.q)


def _joint_tasks(arm: PlanarArm, joints: Sequence[int], targets: Sequence[float], gain: float) -> list[JointTask]:
    if len(joints) != len(targets):
        raise ConfigError(f"target_joints has {len(joints)} entries but targets has {len(targets)}: expected one "
                          "target per joint", key="targets", value=list(targets))
    tasks = [JointTask(int(j), float(x), gain=gain) for j, x in zip(joints, targets, strict=True)]
    for task in tasks:
        task.check(arm)
    return tasks


def _band(arm: PlanarArm, band_joints: Sequence[int], band_deg: float) -> tuple[list[int], float]:
    """The watched joints (0-based, on the arm) and the band's half-width (degrees, positive)."""
    if not (isinstance(band_deg, (int, float)) and not isinstance(band_deg, bool) and band_deg > 0
            and math.isfinite(band_deg)):
        raise ConfigError(f"expected a positive angle in degrees, got {band_deg!r}", key="band_deg", value=band_deg)
    joints = [int(j) for j in band_joints]
    bad = [j for j in joints if not 0 <= j < arm.n]
    if bad or not joints:
        raise OutOfRangeError(f"expected joint indices 0..{arm.n - 1} of this {arm.n}-joint arm, got {joints}",
                              key="band_joints", value=list(band_joints))
    return joints, float(band_deg)


def _band_words(joints: Sequence[int]) -> str:
    """``"q1 and q4"`` for ``[0, 3]``."""
    names = [f"q{j + 1}" for j in joints]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + f" and {names[-1]}"


def _run(name: str, arm: PlanarArm, tasks: list, q0: np.ndarray, resolver: Resolver, *, start: str, dt: float,
         integrator: str, band: tuple[list[int], float], objectives: Sequence = (), record_every: int = 1,
         **meta: Any) -> Result:
    res = simulate_kinematic(arm, tasks, q0, resolver=resolver, objectives=objectives, dt=dt,
                             integrator=integrator, record_every=record_every)
    return res.with_meta(experiment=name, start=start, q0=[float(x) for x in q0], band_deg=band[1],
                         band_joints=list(band[0]), **meta)


def _outcome(result: Result, notes: list[str], band: tuple[list[int], float]) -> Outcome:
    metrics = kinematic_metrics(result, band_joints=band[0], band_deg=band[1])
    notes = list(notes) + [f"warning: {w}" for w in result.meta.get("warnings", [])]
    return Outcome(result=result, metrics=metrics, notes=tuple(notes))


def _tracking_note(m: dict[str, float]) -> str:
    return (f"task error {m['task_error_max']:.3g} m at most, {m['task_error_max_tracking']:.3g} m over the second "
            f"half; joint speed up to {m['joint_speed_max']:.3g} rad/s")


# The signatures below repeat on purpose: an experiment's keyword-only parameters and their defaults ARE its
# parameter list (the registry reads them; `peintre list --json` and the study files use them), so each one
# is spelt out where a reader looks for it (the HQP experiments' too); the shared logic is in _run / _outcome.


@experiment("ik-pinv", part="redundancy", title="Pseudo-inverse CLIK on the circle",
            equation="qd = J# (rd_d + K e)")
def ik_pinv(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 10.0,
            center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
            start: str = "initial-error", q0: Sequence[float] = [math.pi / 6] * 4, integrator: str = "rk4",
            band_joints: Sequence[int] = BAND_JOINTS, band_deg: float = 10.0, record_every: int = 1) -> Outcome:
    """The minimum-norm solution: it tracks the circle, but nothing governs the self-motion.

    ``record_every`` thins the records of a long run (the metrics then come from the recorded samples).
    """
    circle = _circle(_from_base(arm, center), radius, duration, timing)
    qs = _start(arm, circle, start, q0)
    band = _band(arm, band_joints, band_deg)
    res = _run("ik-pinv", arm, [tip_task(arm, circle, gain)], qs, PseudoInverse(), start=start, dt=dt,
               integrator=integrator, band=band, record_every=record_every)
    out = _outcome(res, [], band)
    m = out.metrics
    notes = [_tracking_note(m),
             f"the joints wander: {_band_words(band[0])} spend {100 * m[band_metric_name(band[0])]:.1f} % of the "
             f"time in the +-{band[1]:g} deg band; after one closed turn ||q(T) - q(0)|| = {m['cyclicity']:.3g} rad"]
    return Outcome(out.result, out.metrics, tuple(notes) + out.notes)


@experiment("ik-nullspace", part="redundancy", title="Null-space projection: q1 and q4 kept in a +-10 deg band",
            equation="qd = J# (rd_d + K e) + (I - J# J) (-k0 grad H), H = 1/2 sum ((q_i - c_i) / h)^2")
def ik_nullspace(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 10.0,
                 center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
                 start: str = "initial-error", q0: Sequence[float] = [math.pi / 6] * 4, integrator: str = "rk4",
                 band_deg: float = 10.0, band_joints: Sequence[int] = BAND_JOINTS,
                 objective_gain: float = 1.0) -> Outcome:
    """Gradient projection of the joint-range cost on ``band_joints`` (q1 and q4; half-width ``band_deg``)."""
    circle = _circle(_from_base(arm, center), radius, duration, timing)
    qs = _start(arm, circle, start, q0)
    band = _band(arm, band_joints, band_deg)
    objective = JointRange(band[0], half_width=math.radians(band[1]), gain=objective_gain)
    res = _run("ik-nullspace", arm, [tip_task(arm, circle, gain)], qs, NullSpaceProjection(),
               objectives=[objective], start=start, dt=dt, integrator=integrator, band=band,
               objective_gain=float(objective_gain))
    out = _outcome(res, [], band)
    notes = [_tracking_note(out.metrics),
             f"{_band_words(band[0])} are inside the +-{band[1]:g} deg band on "
             f"{100 * out.metrics[band_metric_name(band[0])]:.1f} % of the samples (outside mostly during the "
             "initial transient)"]
    return Outcome(res, out.metrics, tuple(notes) + out.notes)


@dataclasses.dataclass(frozen=True)
class Augmented(Parameters):
    """The circle (``center``, ``radius`` m, ``duration`` s, ``timing``) stacked with joint targets (``targets``
    rad on ``target_joints``, gain ``joint_gain`` 1/s) in one extended Jacobian, from ``start`` (``q0`` rad);
    CLIK gain ``gain`` (1/s), step ``dt`` (s); above ``warn_cond`` the run warns and, with ``switch_to_dls``,
    switches to damped least squares; the band ``band_deg`` on ``band_joints`` is drawn for comparison."""

    duration: float = 10.0
    dt: float = 1e-3
    gain: float = 10.0
    center: tuple[float, ...] = (0.5, 0.5)
    radius: float = 0.5
    timing: str = "linear"
    start: str = "initial-error"
    q0: tuple[float, ...] = (math.pi / 6,) * 4
    integrator: str = "rk4"
    target_joints: tuple[int, ...] = (3, 0)
    targets: tuple[float, ...] = (math.pi / 2, math.pi / 3)
    joint_gain: float = 10.0
    warn_cond: float = 1e6
    switch_to_dls: bool = True
    band_joints: tuple[int, ...] = tuple(BAND_JOINTS)
    band_deg: float = 10.0


@dataclasses.dataclass(frozen=True)
class ConflictingAugmented(Augmented):
    """:class:`Augmented` with targets that conflict with the circle (q1 = 0), inverted as is (no fallback)."""

    targets: tuple[float, ...] = (math.pi / 2, 0.0)
    switch_to_dls: bool = False


def _augmented(name: str, arm: PlanarArm, p: Augmented) -> Outcome:
    circle = _circle(_from_base(arm, p.center), p.radius, p.duration, p.timing)
    qs = _start(arm, circle, p.start, p.q0)
    band = _band(arm, p.band_joints, p.band_deg)
    tasks = [tip_task(arm, circle, p.gain)] + _joint_tasks(arm, p.target_joints, p.targets, p.joint_gain)
    resolver = TaskAugmentation(warn_cond=p.warn_cond, switch_to_dls=p.switch_to_dls)
    res = _run(name, arm, tasks, qs, resolver, start=p.start, dt=p.dt, integrator=p.integrator, band=band,
               target_joints=[int(j) for j in p.target_joints], targets=[float(x) for x in p.targets])
    out = _outcome(res, [], band)
    m = out.metrics
    t = res.t
    i = int(np.argmax(res["cond"]))
    notes = [_tracking_note(m),
             f"cond(J_A) up to {m['jacobian_cond_max']:.3g} (at t = {t[i]:g} s); smallest sigma(J_A) "
             f"{res.meta['sigma_min_min']:.3g}"]
    lower = ", ".join(f"level {k} {m[f'level{k}_error_rms']:.3g} rad RMS" for k in range(2, 2 + len(p.targets)))
    notes.append(f"joint tasks: {lower}")
    return Outcome(out.result, out.metrics, tuple(notes) + out.notes)


@experiment("ik-augmented", part="redundancy", title="Task augmentation, compatible targets q4 = pi/2, q1 = pi/3",
            equation="[J; J_2; J_3] qd = [rd_d; 0; 0] + K [e; q4* - q4; q1* - q1]", params=Augmented)
def ik_augmented(arm: PlanarArm, p: Augmented) -> Outcome:
    """The report's extended Jacobian: the extra targets are compatible with the circle, so all are met."""
    return _augmented("ik-augmented", arm, p)


@experiment("ik-augmented-conflict", part="redundancy",
            title="Task augmentation, conflicting targets q4 = pi/2, q1 = 0: the method breaks down",
            equation="[J; J_2; J_3] qd = [rd_d; 0; 0] + K [e; q4* - q4; q1* - q1]", params=ConflictingAugmented)
def ik_augmented_conflict(arm: PlanarArm, p: ConflictingAugmented) -> Outcome:
    """The priority experiment's targets stacked with the circle and inverted as is (no fallback)."""
    return _augmented("ik-augmented-conflict", arm, p)


@experiment("ik-priority", part="redundancy",
            title="Task priority: the circle, then q4 = pi/2, then q1 = 0 (Siciliano-Slotine)",
            equation="qd_k = qd_{k-1} + (J_k P_{k-1})* (v_k - J_k qd_{k-1}), "
                     "P_k = P_{k-1} - (J_k P_{k-1})# J_k P_{k-1}")
def ik_priority(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 10.0,
                center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
                start: str = "initial-error", q0: Sequence[float] = [math.pi / 6] * 4, integrator: str = "rk4",
                target_joints: Sequence[int] = [3, 0], targets: Sequence[float] = [math.pi / 2, 0.0],
                joint_gain: float = 10.0, method: str = "priority", lower_damping: float = 0.05,
                lower_epsilon: float = 0.05, band_joints: Sequence[int] = BAND_JOINTS,
                band_deg: float = 10.0) -> Outcome:
    """Lower levels inverted with variable damping (0 for the plain pseudo-inverse), which never disturbs the circle.

    ``method="priority-sr"`` runs Chiaverini's singularity-robust form instead.
    """
    circle = _circle(_from_base(arm, center), radius, duration, timing)
    qs = _start(arm, circle, start, q0)
    band = _band(arm, band_joints, band_deg)
    tasks = [tip_task(arm, circle, gain)] + _joint_tasks(arm, target_joints, targets, joint_gain)
    lower = Inverse() if lower_damping == 0 else Inverse.variable(lower_damping, lower_epsilon)
    if method == "priority":
        resolver: Resolver = TaskPriority(lower=lower)
    elif method == "priority-sr":
        resolver = SingularityRobustPriority(lower=lower)
    else:
        raise UnknownNameError(f"expected priority or priority-sr, got {method!r}", key="method", value=method)
    res = _run("ik-priority", arm, tasks, qs, resolver, start=start, dt=dt, integrator=integrator, band=band,
               target_joints=[int(j) for j in target_joints], targets=[float(x) for x in targets])
    out = _outcome(res, [], band)
    m = out.metrics
    half = res.t >= res.t[-1] / 2
    notes = [_tracking_note(m)]
    for k in range(2, 2 + len(targets)):
        e = res[f"level{k}_error"]
        notes.append(f"level {k} (q{tasks[k - 1].joint + 1} = {tasks[k - 1].target:.4g} rad): met to "
                     f"{MET_TOL:g} rad on {100 * m[f'level{k}_fraction_met']:.1f} % of the second half, "
                     f"error up to {e[half].max():.3g} rad there; sigma_min of its matrix down to "
                     f"{m[f'sigma_min_level{k}']:.3g}")
    return Outcome(out.result, out.metrics, tuple(notes) + out.notes)


@experiment("ik-dls", part="redundancy",
            title="Damped least squares from the stretched (singular) pose",
            equation="qd = J^T (J J^T + lambda^2 I)^-1 (rd_d + K e), lambda^2 = lambda_max^2 (1 - (sigma_min/eps)^2)")
def ik_dls(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 10.0,
           center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
           start: str = "initial-error", q0: Sequence[float] = [0.0, 0.0, 0.0, 0.0], integrator: str = "rk4",
           damping: float = 0.1, epsilon: float = 0.2, compare: bool = True,
           band_joints: Sequence[int] = BAND_JOINTS, band_deg: float = 10.0) -> Outcome:
    """Variable damping rises as sigma_min falls below ``epsilon``; the default start is the stretched pose.

    With ``compare`` the pseudo-inverse is run from the same start and summarised in the notes.
    """
    circle = _circle(_from_base(arm, center), radius, duration, timing)
    qs = _start(arm, circle, start, q0)
    band = _band(arm, band_joints, band_deg)
    task = tip_task(arm, circle, gain)
    res = _run("ik-dls", arm, [task], qs, PseudoInverse(Inverse.variable(damping, epsilon)), start=start, dt=dt,
               integrator=integrator, band=band, lambda_max=float(damping), epsilon=float(epsilon))
    out = _outcome(res, [], band)
    m = out.metrics
    damped = res["damping"] > 0
    notes = [_tracking_note(m),
             f"damping active on {100 * damped.mean():.2f} % of the samples (lambda up to {res['damping'].max():.3g}); "
             f"joint path length {m['joint_path_length']:.3g} rad"]
    if compare:
        ref = simulate_kinematic(arm, [task], qs, resolver=PseudoInverse(), dt=dt, integrator=integrator)
        jump = float(np.max(np.abs(np.diff(ref.q, axis=0)))) / dt if ref.n_samples > 1 else 0.0
        path = float(np.sum(np.linalg.norm(np.diff(ref.q, axis=0), axis=-1)))
        notes.append(f"pseudo-inverse from the same start: joint path length {path:.3g} rad, largest joint step "
                     f"over one dt {jump * dt:.3g} rad (a speed of {jump:.3g} rad/s), task error "
                     f"{float(ref['task_error'][ref.t >= ref.t[-1] / 2].max()):.3g} m over the second half")
    return Outcome(out.result, out.metrics, tuple(notes) + out.notes)
