"""Regulation experiments (question 10): PD, PID with anti-windup, PD + gravity, from ``q0`` to ``q_d``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...control import PD, PID, JointController, PDGravity
from ...dynamics import gravity_vector
from ...metrics.dynamic import regulation_metrics, settling_warning
from ...model import PlanarArm
from ..dynamics import Q_REPORT, joint_vector
from ..registry import Outcome, experiment
from .common import JOINT_GAIN_FORMS, _gain_record, _gains, _outcome, _plant, _ran_with, _run

__all__ = ["REG_Q_D", "reg_pd", "reg_pid", "reg_pd_gravity"]

#: Regulation target (rad), from the report's q0 = (0, -pi/4, -pi/4, -pi/4).
REG_Q_D = [math.pi / 4, -math.pi / 4, math.pi / 4, math.pi / 4]


def _resolve_regulation(arm: PlanarArm, p: dict[str, Any]) -> dict[str, Any]:
    return _gain_record(p, _gains(arm, p, lambda: joint_vector(arm, p["q_d"], "q_d"), unit=False))


def _regulation(name: str, cls: type[JointController], arm: PlanarArm, p: dict[str, Any]) -> Outcome:
    qa, target = joint_vector(arm, p["q0"], "q0"), joint_vector(arm, p["q_d"], "q_d")
    plant = _plant(arm, p["payload"], p["tau_max"])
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


_REG_DOC = ("Regulation from ``q0`` to ``q_d`` (rad) at rest; the gains from ``omega`` (rad/s) and ``zeta`` at "
            "``q_d``, from ``kp``/``kd``/``ki`` or from the preset ``gains`` (see :mod:`peintre.experiments.control`).")
_REG = dict(part="regulation", forms=(JOINT_GAIN_FORMS,), resolve=_resolve_regulation)


# The signatures below repeat on purpose: an experiment's keyword-only parameters and their defaults ARE its
# parameter list (the registry reads them; `peintre list --json` and the study files use them), so each one
# is spelt out where a reader looks for it; the shared logic is in _regulation.


@experiment("reg-pd", title="PD regulation: a steady-state error under gravity",
            equation="tau = Kp (q_d - q) - Kd qd", **_REG)
def reg_pd(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
           duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
           omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
           gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
           sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PD regulation."""
    return _regulation("reg-pd", PD, arm, locals())


@experiment("reg-pid", title="PID regulation (anti-windup): the integral removes the error",
            equation="tau = Kp e - Kd qd + Ki int e dt, e = q_d - q", **_REG)
def reg_pid(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
            duration: float = 10.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
            omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
            gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
            sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PID regulation (conditional-integration anti-windup)."""
    return _regulation("reg-pid", PID, arm, locals())


@experiment("reg-pd-gravity", title="PD + gravity compensation: zero steady-state error",
            equation="tau = Kp (q_d - q) - Kd qd + G(q)", **_REG)
def reg_pd_gravity(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
                   duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
                   omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                   gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
                   sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PD plus gravity compensation."""
    return _regulation("reg-pd-gravity", PDGravity, arm, locals())


for _fn in (reg_pd, reg_pid, reg_pd_gravity):
    _fn.__doc__ = f"{_fn.__doc__} {_REG_DOC}"
