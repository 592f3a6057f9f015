"""Regulation experiments (question 10): PD, PID with anti-windup, PD + gravity, from ``q0`` to ``q_d``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...control import PD, PID, JointController, PDGravity
from ...dynamics import gravity_vector
from ...metrics.control import regulation_metrics, settling_warning
from ...model import PlanarArm
from ..free_motion import Q_REPORT, joint_vector
from ..registry import Outcome, experiment
from .common import ControlRun, JointGains, _gain_record, _gains, _outcome, _plant, _ran_with, _run

__all__ = ["REG_Q_D", "Regulation", "PIDRegulation", "reg_pd", "reg_pid", "reg_pd_gravity"]

#: Regulation target (rad), from the report's q0 = (0, -pi/4, -pi/4, -pi/4).
REG_Q_D = [math.pi / 4, -math.pi / 4, math.pi / 4, math.pi / 4]


@dataclasses.dataclass(frozen=True)
class Regulation(JointGains, ControlRun):
    """Regulation from ``q0`` to ``q_d`` (rad) at rest; the gains from ``omega`` (rad/s) and ``zeta`` at ``q_d``,
    from ``kp``/``kd``/``ki`` or from the preset ``gains`` (see :mod:`peintre.experiments.control`)."""

    q0: tuple[float, ...] = tuple(Q_REPORT)
    q_d: tuple[float, ...] = tuple(REG_Q_D)


@dataclasses.dataclass(frozen=True)
class PIDRegulation(Regulation):
    """:class:`Regulation` over 10 s: the integral needs the time to remove the error."""

    duration: float = 10.0


def _resolve_regulation(arm: PlanarArm, p: Regulation) -> Regulation:
    return _gain_record(p, _gains(arm, p, lambda: joint_vector(arm, p.q_d, "q_d"), unit=False))


def _regulation(name: str, cls: type[JointController], arm: PlanarArm, p: Regulation) -> Outcome:
    qa, target = joint_vector(arm, p.q0, "q0"), joint_vector(arm, p.q_d, "q_d")
    plant = _plant(arm, p.payload, p.tau_max)
    g = _gains(arm, p, lambda: target, unit=False)
    res = _run(plant, qa, cls(target, gains=g, model=arm), name, p)
    metrics = regulation_metrics(res, target)
    if not math.isfinite(metrics["settling_time"]):  # what the notes say of a steady state was not seen
        res = res.with_meta(warnings=[*res.meta.get("warnings", []), settling_warning(res)])
    notes = []
    if cls is PD:
        # the static balance Kp (q_d - q) = G(q) of the plant, and its first-order solution Kp^-1 G(q_d)
        from scipy.optimize import fsolve  # imported when used (scipy.optimize is ~0.3 s at import)

        q_eq = fsolve(lambda q: g.kp * (target - q) - gravity_vector(plant, q), target, xtol=1e-13)
        metrics["steady_state_error_predicted"] = float(np.linalg.norm(target - q_eq))
        metrics["steady_state_error_first_order"] = float(np.linalg.norm(gravity_vector(plant, target) / g.kp))
        notes.append(
            f"PD leaves a steady-state error under gravity: {metrics['steady_state_error']:.3g} rad, as the "
            f"static balance Kp (q_d - q) = G(q) predicts ({metrics['steady_state_error_predicted']:.3g} rad; "
            f"first order Kp^-1 G(q_d): {metrics['steady_state_error_first_order']:.3g} rad)"
        )
    else:
        notes.append(f"final error {metrics['steady_state_error']:.2g} rad, settled (2 % band) after "
                     f"{metrics['settling_time']:.3g} s, overshoot {100 * metrics['overshoot']:.1f} %")
    return _outcome(res, metrics, notes, p, _ran_with(g))


@experiment("reg-pd", title="PD regulation: a steady-state error under gravity",
            equation="tau = Kp (q_d - q) - Kd qd", part="regulation", params=Regulation, resolve=_resolve_regulation)
def reg_pd(arm: PlanarArm, p: Regulation) -> Outcome:
    """PD regulation (parameters: :class:`Regulation`)."""
    return _regulation("reg-pd", PD, arm, p)


@experiment("reg-pid", title="PID regulation (anti-windup): the integral removes the error",
            equation="tau = Kp e - Kd qd + Ki int e dt, e = q_d - q", part="regulation", params=PIDRegulation,
            resolve=_resolve_regulation)
def reg_pid(arm: PlanarArm, p: PIDRegulation) -> Outcome:
    """PID regulation, conditional-integration anti-windup (parameters: :class:`PIDRegulation`)."""
    return _regulation("reg-pid", PID, arm, p)


@experiment("reg-pd-gravity", title="PD + gravity compensation: zero steady-state error",
            equation="tau = Kp (q_d - q) - Kd qd + G(q)", part="regulation", params=Regulation,
            resolve=_resolve_regulation)
def reg_pd_gravity(arm: PlanarArm, p: Regulation) -> Outcome:
    """PD plus gravity compensation (parameters: :class:`Regulation`)."""
    return _regulation("reg-pd-gravity", PDGravity, arm, p)
