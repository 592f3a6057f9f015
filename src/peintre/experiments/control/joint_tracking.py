"""Joint tracking experiments (question 11): a quintic spline tracked by PD + gravity, PD + feedforward
and computed torque (also with a payload its model does not know)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ...control import ComputedTorque, JointController, PDFeedforward, PDGravity
from ...metrics.dynamic import tracking_metrics
from ...model import PlanarArm
from ...trajectory import JointSpline
from ..dynamics import Q_REPORT, joint_vector
from ..registry import Outcome, experiment
from .common import JOINT_GAIN_FORMS, _gain_record, _gains, _outcome, _plant, _ran_with, _run

__all__ = [
    "TRACK_Q_END",
    "track_pd_gravity",
    "track_pd_ffw",
    "track_computed_torque",
    "track_computed_torque_payload",
]

#: End of the tracking spline: q1 sweeps a quarter turn while the other joints hold (rad).
TRACK_Q_END = [math.pi / 2, -math.pi / 4, -math.pi / 4, -math.pi / 4]


def _resolve_tracking(cls: type[JointController]) -> Any:
    def resolve(arm: PlanarArm, p: dict[str, Any]) -> dict[str, Any]:
        q_ref = lambda: joint_vector(arm, p["q_start"], "q_start")  # noqa: E731
        return _gain_record(p, _gains(arm, p, q_ref, unit=cls is ComputedTorque))

    return resolve


def _tracking(name: str, cls: type[JointController], arm: PlanarArm, p: dict[str, Any], *,
              compare_exact: bool = False) -> Outcome:
    qs, qe = joint_vector(arm, p["q_start"], "q_start"), joint_vector(arm, p["q_end"], "q_end")
    spline = JointSpline(qs, qe, p["spline_duration"], p["profile"])
    plant = _plant(arm, p["payload"], p["tau_max"])
    g = _gains(arm, p, lambda: qs, unit=cls is ComputedTorque)
    ctrl = cls(spline, gains=g, model=arm)
    res = _run(plant, qs, ctrl, name, p)
    metrics = tracking_metrics(res)
    notes = [f"joint error up to {metrics['joint_error_max']:.3g} rad (RMS {metrics['joint_error_rms']:.3g}), "
             f"tip error up to {metrics['task_error_max']:.3g} m, torque peak {metrics['torque_peak']:.3g} N m"]
    if compare_exact:
        exact = _run(_plant(arm, 0.0, p["tau_max"]), qs, ctrl, name, p)
        metrics["joint_error_max_exact_model"] = tracking_metrics(exact)["joint_error_max"]
        metrics["degradation"] = metrics["joint_error_max"] / max(metrics["joint_error_max_exact_model"], 1e-300)
        notes.append(f"with the exact model the error is {metrics['joint_error_max_exact_model']:.3g} rad: the "
                     f"unknown payload multiplies it by {metrics['degradation']:.3g}")
    return _outcome(res, metrics, notes, p, _ran_with(g))


_TRACK_DOC = ("Track the spline ``q_start -> q_end`` (rad) in ``spline_duration`` s (q1 sweeps a quarter turn, "
              "the others hold), then hold until ``duration``; the gains as for regulation, at ``q_start``.")


def _track(cls: type[JointController]) -> dict[str, Any]:
    return dict(part="tracking", forms=(JOINT_GAIN_FORMS,), resolve=_resolve_tracking(cls))


# The signatures below repeat on purpose: an experiment's keyword-only parameters and their defaults ARE its
# parameter list (the registry reads them; `peintre list --json` and the study files use them), so each one
# is spelt out where a reader looks for it; the shared logic is in _tracking / _regulation / _task_space.


@experiment("track-pd-gravity", title="Tracking with PD + gravity compensation",
            equation="tau = Kp e + Kd edot + G(q)", **_track(PDGravity))
def track_pd_gravity(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT, q_end: Sequence[float] = TRACK_Q_END,
                     spline_duration: float = 5.0, profile: str = "quintic", duration: float = 6.0,
                     dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                     zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None, gains: str | None = None,
                     payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                     tau_max: float = math.inf) -> Outcome:
    """PD + gravity on the spline."""
    return _tracking("track-pd-gravity", PDGravity, arm, locals())


@experiment("track-pd-ffw", title="Tracking with PD + feedforward of the model along q_d",
            equation="tau = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d) + Kp e + Kd edot", **_track(PDFeedforward))
def track_pd_ffw(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT, q_end: Sequence[float] = TRACK_Q_END,
                 spline_duration: float = 5.0, profile: str = "quintic", duration: float = 6.0,
                 dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                 zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None, gains: str | None = None,
                 payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                 tau_max: float = math.inf) -> Outcome:
    """PD + feedforward on the spline."""
    return _tracking("track-pd-ffw", PDFeedforward, arm, locals())


@experiment("track-computed-torque", title="Tracking with computed torque (feedback linearisation)",
            equation="tau = M(q) (qdd_d + Kp e + Kd edot) + C(q, qd) qd + G(q)", **_track(ComputedTorque))
def track_computed_torque(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                          q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                          profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                          control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                          zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                          gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
                          sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """Computed torque on the spline (acceleration gains ``Kp = omega^2``, ``Kd = 2 zeta omega``)."""
    return _tracking("track-computed-torque", ComputedTorque, arm, locals())


@experiment("track-computed-torque-payload",
            title="Robustness: computed torque with a payload its model does not know",
            equation="tau = M^(q) (qdd_d + Kp e + Kd edot) + C^ qd + G^, plant with a tip payload",
            **_track(ComputedTorque))
def track_computed_torque_payload(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                                  q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                                  profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                                  control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                                  zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                                  gains: str | None = None, payload: float = 0.5, sensor_noise: float = 0.0,
                                  sensor_noise_qd: float = 0.0, seed: int = 0,
                                  tau_max: float = math.inf) -> Outcome:
    """Computed torque whose model misses a ``payload`` (kg) at the tip; compared with the exact model."""
    return _tracking("track-computed-torque-payload", ComputedTorque, arm, locals(), compare_exact=True)


for _fn in (track_pd_gravity, track_pd_ffw, track_computed_torque, track_computed_torque_payload):
    _fn.__doc__ = f"{_fn.__doc__} {_TRACK_DOC}"
