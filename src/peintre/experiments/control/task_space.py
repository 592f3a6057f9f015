"""Task-space experiments (questions 12 to 16): the circle tracked by the one-layer scheme (computed torque
on the resolved acceleration) and by the two-layer one (a joint reference tracked by a joint controller)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..._validate import positive_scalar
from ...control import (
    ComputedTorque,
    FrameOneLayer,
    FrameTwoLayer,
    JointController,
    PDFeedforward,
    PDGravity,
    TaskSpaceOneLayer,
    TaskSpaceTwoLayer,
)
from ...errors import ExperimentFailed, UnknownNameError
from ...ik import solve_ik
from ...metrics.control import task_space_metrics
from ...model import PlanarArm
from ...model_spatial import SpatialArm
from ...simulation.plan import decide, reach_findings
from ...tasks import FramePoseTask
from ...trajectory import Circle
from ..free_motion import joint_vector
from ..registry import Outcome, experiment
from ..resolution import _from_base
from ..spatial_setup import spatial_start, spatial_study
from .common import ControlRun, JointGains, _gain_record, _gains, _outcome, _plant, _ran_with, _run

__all__ = ["TASK_Q_GUESS", "INNER", "TASK_GAIN_FORMS", "OneLayer", "TwoLayer", "task_space_two_layer",
           "task_space_one_layer"]

#: Guess for the configuration on the circle's first point (rad).
TASK_Q_GUESS = [math.pi / 6] * 4
#: Inner joint controllers of the two-layer scheme, by name.
INNER = {"computed-torque": ComputedTorque, "pd-feedforward": PDFeedforward, "pd-gravity": PDGravity}
TASK_GAIN_FORMS = (("omega_task", "zeta_task"), ("kp_task", "kd_task"))
#: Default natural frequency (rad/s) and damping ratio of the task error, e'' + 2 zeta omega e' + omega^2 e = 0.
TASK_OMEGA, TASK_ZETA = 10.0, 1.0


@dataclasses.dataclass(frozen=True)
class OneLayer(ControlRun):
    """The circle (``center``, ``radius`` m, one turn in ``duration`` s, ``timing`` rest to rest by default as the
    robot starts at rest) from a configuration on its first point found by IK from ``q_guess`` (plus
    ``q0_offset`` rad on every joint for an initial error); task gains ``kp_task`` (1/s^2) and ``kd_task``
    (1/s), or ``omega_task`` (rad/s) and ``zeta_task``; null-space damping ``k_null`` (1/s)."""

    center: tuple[float, ...] = (0.5, 0.5)
    radius: float = 0.5
    duration: float = 10.0
    timing: str = "quintic"
    q_guess: tuple[float, ...] = tuple(TASK_Q_GUESS)
    q0_offset: float = 0.0
    kp_task: float = 100.0
    kd_task: float = 20.0
    omega_task: float | None = None
    zeta_task: float | None = None
    k_null: float = 10.0
    damping: float = 0.0

    FORMS = (TASK_GAIN_FORMS,)


@dataclasses.dataclass(frozen=True)
class TwoLayer(JointGains, OneLayer):
    """:class:`OneLayer`'s circle and task gains, and the ``inner`` joint controller tracking the joint reference,
    with its gains as for regulation."""

    inner: str = "computed-torque"

    FORMS = (TASK_GAIN_FORMS, *JointGains.FORMS)


def _task_gains(p: OneLayer) -> tuple[float, float]:
    """``(Kp_t, Kd_t)`` from ``kp_task``, ``kd_task`` or from ``omega_task``, ``zeta_task``."""
    if p.omega_task is None and p.zeta_task is None:
        return p.kp_task, p.kd_task
    w, z = _task_frequency(p)
    return w * w, 2.0 * z * w


def _task_frequency(p: OneLayer) -> tuple[float, float]:
    """``(omega_task, zeta_task)`` given (either may be None: 10 rad/s and 1 then)."""
    w = TASK_OMEGA if p.omega_task is None else positive_scalar(p.omega_task, "omega_task")
    z = TASK_ZETA if p.zeta_task is None else positive_scalar(p.zeta_task, "zeta_task", allow_zero=True)
    return w, z


def _resolve_task_space(arm: PlanarArm, p: OneLayer) -> OneLayer:
    kp_t, kd_t = _task_gains(p)
    out = dataclasses.replace(p, kp_task=float(kp_t), kd_task=float(kd_t))
    if p.omega_task is not None or p.zeta_task is not None:
        w, z = _task_frequency(p)
        out = dataclasses.replace(out, omega_task=w, zeta_task=z)
    if not isinstance(p, TwoLayer):  # the one-layer scheme has no joint gains
        return out
    cls = _inner(p.inner)
    q_ref = lambda: _task_start(arm, _task_circle(arm, p), p)  # noqa: E731
    return _gain_record(out, _gains(arm, p, q_ref, unit=cls is ComputedTorque))


def _start_on_circle(arm: PlanarArm, circle: Circle, q_guess: Any) -> np.ndarray:
    # the whole circle against the reachable annulus first: out of reach is a refusal (exit 2), not a failure
    decide(reach_findings(arm, circle, circle.duration, what="the task-space circle"), what="task-space run")
    r0 = circle.evaluate(np.zeros(1))[0][0]
    ik = solve_ik(arm, r0, joint_vector(arm, q_guess, "q_guess"), tol=1e-12, max_iter=500)
    if not ik.success:
        raise ExperimentFailed(f"no configuration found on the circle's first point {r0.tolist()}: {ik.message}")
    return np.array(ik.q, dtype=float)


def _task_circle(arm: PlanarArm, p: OneLayer) -> Circle:
    """The study's circle, its centre measured from the arm's base joint."""
    return Circle(center=_from_base(arm, p.center), radius=p.radius, duration=p.duration, timing=p.timing)


def _task_start(arm: PlanarArm, circle: Circle, p: OneLayer) -> np.ndarray:
    if isinstance(arm, SpatialArm):  # on the spatial study's pose path (spatial_setup), from the guess
        return spatial_start(arm, circle, joint_vector(arm, p.q_guess, "q_guess")) + float(p.q0_offset)
    return _start_on_circle(arm, circle, p.q_guess) + float(p.q0_offset)


def _schemes(arm: Any, circle: Circle) -> tuple[Any, Any, Any]:
    """``(two-layer class, one-layer class, the task they follow)``: the planar controllers on the circle, or on a
    spatial arm the frame controllers on the spatial study's pose task (the circle in a vertical plane, the
    orientation held)."""
    if isinstance(arm, SpatialArm):
        return FrameTwoLayer, FrameOneLayer, FramePoseTask(spatial_study(arm).path(circle.duration, circle.timing))
    return TaskSpaceTwoLayer, TaskSpaceOneLayer, circle


def _inner(name: Any) -> type[JointController]:
    if name not in INNER:
        raise UnknownNameError(f"expected one of {', '.join(INNER)}, got {name!r}", key="inner", value=name)
    return INNER[name]


def _task_space(name: str, arm: PlanarArm, p: OneLayer) -> Outcome:
    two_layer = isinstance(p, TwoLayer)
    circle = _task_circle(arm, p)
    q0 = _task_start(arm, circle, p)
    plant = _plant(arm, p.payload, p.tau_max)
    kp_t, kd_t = _task_gains(p)
    task = dict(kp=kp_t, kd=kd_t, k_null=p.k_null, damping=p.damping, model=arm)
    ran: dict[str, Any] = {"kp_task": float(kp_t), "kd_task": float(kd_t)}
    two, one, path = _schemes(arm, circle)
    if two_layer:
        cls = _inner(p.inner)
        g = _gains(arm, p, lambda: q0, unit=cls is ComputedTorque)
        ctrl: Any = two(path, inner=cls(gains=g, model=arm), **task)
        ran.update(_ran_with(g))
    else:
        ctrl = one(path, **task)
    res = _run(plant, q0, ctrl, name, p)
    if not two_layer:
        # compare the joints with the reference the two-layer scheme would generate from the same start
        ref = two(path, **task).reference(arm, res.t, q0)
        res = res.with_series(q_d=ref[:, 0], qd_d=ref[:, 1], qdd_d=ref[:, 2])
    metrics = task_space_metrics(res)
    notes = [f"one turn of the circle ({p.duration:g} s at {1 / p.control_dt:g} Hz) in "
             f"{1e3 * metrics['wall_time_s']:.3g} ms of wall time; tip error up to {metrics['task_error_max']:.3g} m "
             f"(RMS {metrics['task_error_rms']:.3g} m)"]
    if not two_layer:
        notes.append("joint_error_rms compares q with the joint reference of the two-layer scheme (same start)")
    return _outcome(res, metrics, notes, p, ran)


@experiment("task-space-two-layer", part="task-space",
            title="Two layers: acceleration-level resolution integrated to q_d, tracked by computed torque",
            equation="qdd_d = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd_d) + (I - J# J)(-K_N qd_d); joint control",
            params=TwoLayer, resolve=_resolve_task_space)
def task_space_two_layer(arm: PlanarArm, p: TwoLayer) -> Outcome:
    """Two-layer task-space control; ``inner`` names the joint controller (parameters: :class:`TwoLayer`)."""
    return _task_space("task-space-two-layer", arm, p)


@experiment("task-space-one-layer", part="task-space",
            title="One layer: computed torque on the acceleration resolved from the measured state",
            equation="tau = M(q) qdd* + C(q, qd) qd + G(q), qdd* = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd) "
                     "+ (I - J# J)(-K_N qd)", params=OneLayer, resolve=_resolve_task_space)
def task_space_one_layer(arm: PlanarArm, p: OneLayer) -> Outcome:
    """One-layer task-space control (parameters: :class:`OneLayer`)."""
    return _task_space("task-space-one-layer", arm, p)
