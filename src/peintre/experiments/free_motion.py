"""The forward-dynamics experiments (question 9): free fall under zero torque, and a constant torque.

``free-fall``: released at rest (default: stretched horizontally), tau = 0, the arm swings like a 4-link
pendulum and its total energy must stay constant. ``constant-torque``: tau = G(q*) with
q* = (-pi/4, ...): started at q* the arm stays at rest; started at the report's q0 = (0, -pi/4, -pi/4,
-pi/4) it moves (under a constant torque the conserved quantity is ``E - tau^T q``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..dynamics import gravity_vector
from ..errors import ShapeError
from ..metrics.control import energy_drift_rel, static_drift, wall_time_s
from ..model import PlanarArm
from ..simulation.closed_loop import simulate
from .registry import Outcome, experiment

__all__ = ["joint_vector", "Q_REPORT", "Q_STAR"]

#: The report's initial configuration of question 9 (rad).
Q_REPORT = [0.0, -math.pi / 4, -math.pi / 4, -math.pi / 4]
#: The configuration held by tau = G(q*) (rad).
Q_STAR = [-math.pi / 4] * 4


def joint_vector(arm: PlanarArm, value: Any, name: str) -> np.ndarray:
    """A joint vector (N,) from a number (broadcast) or a list of N numbers; a :class:`ShapeError` otherwise.

    Examples
    --------
    >>> joint_vector(PlanarArm.default(), 0.5, "q0").tolist()
    [0.5, 0.5, 0.5, 0.5]
    """
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"expected numbers, got {value!r}", key=name, value=value) from exc
    if a.ndim == 0:
        a = np.full(arm.n, float(a))
    if a.shape != (arm.n,) or not np.all(np.isfinite(a)):
        raise ShapeError(f"expected a number or {arm.n} finite numbers (one per joint), got {value!r}",
                          key=name, value=value)
    return a


def _run_meta(res: Any, **meta: Any) -> Any:
    return res.with_meta(**meta)


@experiment(
    "free-fall",
    part="dynamics",
    title="Zero torque from rest: the arm falls like a 4-link pendulum",
    equation="M(q) qdd + C(q, qd) qd + G(q) = 0, integrated with RK4",
)
def free_fall(
    arm: PlanarArm,
    *,
    q0: Sequence[float] | float = 0.0,
    duration: float = 10.0,
    dt: float = 1e-3,
    integrator: str = "rk4",
    record_every: int = 1,
) -> Outcome:
    """Release the arm at rest at ``q0`` (default: stretched horizontally) with no torque.

    ``record_every`` thins the records of a long run (the energy balance is then taken over the recorded
    samples: with no torque it needs no other).
    """
    q = joint_vector(arm, q0, "q0")
    res = simulate(arm, q, None, duration, dt=dt, integrator=integrator, record_every=record_every)
    drift = energy_drift_rel(res)
    tip = res["r"]
    metrics = {
        "energy_drift_rel": drift,
        "qd_max": float(np.max(np.abs(res.qd))),
        "tip_drop": float(tip[0, 1] - np.min(tip[:, 1])),
        "wall_time_s": wall_time_s(res),
    }
    if np.any(arm.viscous) or np.any(arm.coulomb):
        # with friction the energy is not conserved: the change is dissipation, not integration error
        metrics["energy_dissipated_rel"] = metrics.pop("energy_drift_rel")
        notes: tuple[str, ...] = (
            f"this arm has joint friction: the total energy changes by up to {drift:.2g} E_ref over {duration:g} s "
            f"(dissipated, not an integration error), while the joints reach {metrics['qd_max']:.3g} rad/s",
        )
    else:
        notes = (
            f"the total energy is conserved to {drift:.2g} E_ref (E_ref = sum m g sum l) over {duration:g} s "
            f"({integrator}, dt = {dt:g} s), while the joints reach {metrics['qd_max']:.3g} rad/s",
        )
    return Outcome(_run_meta(res, experiment="free-fall"), metrics, notes)


@experiment(
    "constant-torque",
    part="dynamics",
    title="Constant torque tau = G(q*): rest at q*, motion from q0",
    equation="tau = G(q*), q* = (-pi/4, -pi/4, -pi/4, -pi/4)",
)
def constant_torque(
    arm: PlanarArm,
    *,
    q_star: Sequence[float] | float = -math.pi / 4,
    q0: Sequence[float] | float = Q_REPORT,
    duration: float = 1.0,
    dt: float = 1e-3,
    integrator: str = "rk4",
) -> Outcome:
    """Apply ``tau = G(q*)``: from q* the arm must stay at rest; from q0 it moves.

    The Result is the run from ``q0``; the run from ``q*`` is its series ``q_from_q_star``. A constant
    torque is no controller: from q0 it spins the arm up without bound (about 60 rad/s after 1 s), hence
    the short default ``duration``.
    """
    qs = joint_vector(arm, q_star, "q_star")
    qa = joint_vector(arm, q0, "q0")
    tau = gravity_vector(arm, qs)
    rest = simulate(arm, qs, None, duration, dt=dt, integrator=integrator, controller=tau)
    moving = simulate(arm, qa, None, duration, dt=dt, integrator=integrator, controller=tau)
    still = static_drift(rest)
    metrics = {
        "static_drift": still,
        "motion_from_q0": static_drift(moving),
        "energy_drift_rel": energy_drift_rel(moving),
        "energy_drift_rel_at_q_star": energy_drift_rel(rest),
        "wall_time_s": wall_time_s(moving) + wall_time_s(rest),
    }
    notes = (
        f"started at q* the arm stays at rest: max |q - q*| = {still:.2g} rad over {duration:g} s",
        f"started at q0 = {np.round(qa, 4).tolist()} it moves (up to {metrics['motion_from_q0']:.3g} rad away); "
        f"E - tau^T q is conserved to {metrics['energy_drift_rel']:.2g} E_ref",
    )
    res = moving.with_series(q_from_q_star=rest.q).with_meta(
        experiment="constant-torque", tau=tau.tolist(), q_star=qs.tolist()
    )
    return Outcome(res, metrics, notes)
