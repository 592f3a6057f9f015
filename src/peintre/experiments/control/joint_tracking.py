"""Joint tracking experiments (question 11): a quintic spline tracked by PD + gravity, PD + feedforward
and computed torque (also with a payload its model does not know)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from ...control import ComputedTorque, JointController, PDFeedforward, PDGravity
from ...metrics.control import tracking_metrics
from ...model import PlanarArm
from ...trajectory import JointSpline
from ..free_motion import Q_REPORT, joint_vector
from ..registry import Outcome, experiment
from .common import ControlRun, JointGains, _gain_record, _gains, _outcome, _plant, _ran_with, _run

__all__ = [
    "TRACK_Q_END",
    "Tracking",
    "PayloadTracking",
    "track_pd_gravity",
    "track_pd_ffw",
    "track_computed_torque",
    "track_computed_torque_payload",
]

#: End of the tracking spline: q1 sweeps a quarter turn while the other joints hold (rad).
TRACK_Q_END = [math.pi / 2, -math.pi / 4, -math.pi / 4, -math.pi / 4]


@dataclasses.dataclass(frozen=True)
class Tracking(JointGains, ControlRun):
    """Track the spline ``q_start -> q_end`` (rad) in ``spline_duration`` s (q1 sweeps a quarter turn, the others
    hold; ``profile`` of the spline), then hold until ``duration``; the gains as for regulation, at ``q_start``."""

    q_start: tuple[float, ...] = tuple(Q_REPORT)
    q_end: tuple[float, ...] = tuple(TRACK_Q_END)
    spline_duration: float = 5.0
    profile: str = "quintic"
    duration: float = 6.0


@dataclasses.dataclass(frozen=True)
class PayloadTracking(Tracking):
    """:class:`Tracking` with a 0.5 kg payload the controller's model does not know."""

    payload: float = 0.5


def _resolve_tracking(cls: type[JointController]) -> Callable[[PlanarArm, Tracking], Tracking]:
    def resolve(arm: PlanarArm, p: Tracking) -> Tracking:
        return _gain_record(p, _gains(arm, p, lambda: joint_vector(arm, p.q_start, "q_start"),
                                      unit=cls is ComputedTorque))

    return resolve


def _tracking(name: str, cls: type[JointController], arm: PlanarArm, p: Tracking, *,
              compare_exact: bool = False) -> Outcome:
    qs, qe = joint_vector(arm, p.q_start, "q_start"), joint_vector(arm, p.q_end, "q_end")
    spline = JointSpline(qs, qe, p.spline_duration, p.profile)
    plant = _plant(arm, p.payload, p.tau_max)
    g = _gains(arm, p, lambda: qs, unit=cls is ComputedTorque)
    ctrl = cls(spline, gains=g, model=arm)
    res = _run(plant, qs, ctrl, name, p)
    metrics = tracking_metrics(res)
    notes = [f"joint error up to {metrics['joint_error_max']:.3g} rad (RMS {metrics['joint_error_rms']:.3g}), "
             f"tip error up to {metrics['task_error_max']:.3g} m, torque peak {metrics['torque_peak']:.3g} N m"]
    if compare_exact:
        exact = _run(_plant(arm, 0.0, p.tau_max), qs, ctrl, name, p)
        metrics["joint_error_max_exact_model"] = tracking_metrics(exact)["joint_error_max"]
        metrics["degradation"] = metrics["joint_error_max"] / max(metrics["joint_error_max_exact_model"], 1e-300)
        notes.append(f"with the exact model the error is {metrics['joint_error_max_exact_model']:.3g} rad: the "
                     f"unknown payload multiplies it by {metrics['degradation']:.3g}")
    return _outcome(res, metrics, notes, p, _ran_with(g))


@experiment("track-pd-gravity", title="Tracking with PD + gravity compensation",
            equation="tau = Kp e + Kd edot + G(q)", part="tracking", params=Tracking,
            resolve=_resolve_tracking(PDGravity))
def track_pd_gravity(arm: PlanarArm, p: Tracking) -> Outcome:
    """Joint tracking with PD + gravity compensation (parameters: :class:`Tracking`)."""
    return _tracking("track-pd-gravity", PDGravity, arm, p)


@experiment("track-pd-ffw", title="Tracking with PD + feedforward of the model along q_d",
            equation="tau = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d) + Kp e + Kd edot", part="tracking",
            params=Tracking, resolve=_resolve_tracking(PDFeedforward))
def track_pd_ffw(arm: PlanarArm, p: Tracking) -> Outcome:
    """Joint tracking with PD + feedforward (parameters: :class:`Tracking`)."""
    return _tracking("track-pd-ffw", PDFeedforward, arm, p)


@experiment("track-computed-torque", title="Tracking with computed torque (feedback linearisation)",
            equation="tau = M(q) (qdd_d + Kp e + Kd edot) + C(q, qd) qd + G(q)", part="tracking", params=Tracking,
            resolve=_resolve_tracking(ComputedTorque))
def track_computed_torque(arm: PlanarArm, p: Tracking) -> Outcome:
    """Joint tracking with computed torque (parameters: :class:`Tracking`)."""
    return _tracking("track-computed-torque", ComputedTorque, arm, p)


@experiment("track-computed-torque-payload",
            title="Robustness: computed torque with a payload its model does not know",
            equation="tau = M^(q) (qdd_d + Kp e + Kd edot) + C^ qd + G^, plant with a tip payload",
            part="tracking", params=PayloadTracking, resolve=_resolve_tracking(ComputedTorque))
def track_computed_torque_payload(arm: PlanarArm, p: PayloadTracking) -> Outcome:
    """Computed torque with an unknown payload, against the exact model (parameters: :class:`PayloadTracking`)."""
    return _tracking("track-computed-torque-payload", ComputedTorque, arm, p, compare_exact=True)
