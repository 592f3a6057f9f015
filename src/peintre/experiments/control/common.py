"""What every control experiment shares: the simulated plant (the robustness variants), the joint gains
in each of their forms and what is recorded of them, the run, and its notes.

See :mod:`peintre.experiments.control` for the gain forms and the robustness parameters.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ...control import Gains, as_gains
from ...errors import ConfigError
from ...model import PlanarArm
from ...results import Result
from ...simulation.closed_loop import simulate
from ..parameters import Parameters, Seed
from ..registry import Outcome

#: The forms of the joint gains and of the task gains: a user sets keys of one form of each only.
JOINT_GAIN_FORMS = (("omega", "zeta"), ("kp", "kd", "ki"), ("gains",))

#: The type of a per-joint gain: one number for every joint, or one per joint.
JointGain = float | tuple[float, ...] | None


# -- the parameters every control run shares, by family -----------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ControlRun(Parameters):
    """A control run's time grid and the robustness variants (see :mod:`peintre.experiments.control`).

    ``duration`` (s), ``dt`` (s, the integration step), ``control_dt`` (s, the zero-order hold), the
    ``integrator``; ``payload`` (kg at the tip, unknown to the controller), ``sensor_noise`` (rad) and
    ``sensor_noise_qd`` (rad/s) seeded by ``seed``, ``tau_max`` (N m on every joint, inf for none).
    """

    duration: float = 5.0
    dt: float = 1e-3
    control_dt: float = 1e-3
    integrator: str = "rk4"
    payload: float = 0.0
    sensor_noise: float = 0.0
    sensor_noise_qd: float = 0.0
    seed: Seed = 0
    tau_max: float = math.inf


@dataclasses.dataclass(frozen=True)
class JointGains(Parameters):
    """The joint gains in one of their forms: ``omega`` (rad/s) and ``zeta``; ``kp``, ``kd`` (and ``ki``), one
    number or one per joint; or the preset ``gains``. Once resolved (what ran), ``kp``, ``kd``, ``ki`` hold one
    value per joint and the forms not used are None."""

    omega: float | None = 20.0
    zeta: float | None = 1.0
    kp: JointGain = None
    kd: JointGain = None
    ki: JointGain = None
    gains: str | None = None

    FORMS = (JOINT_GAIN_FORMS,)


def _plant(arm: PlanarArm, payload: float, tau_max: float) -> PlanarArm:
    """The simulated arm: the nominal one with the payload and torque limit of the robustness study."""
    plant = arm.with_payload(float(payload)) if payload else arm
    lim = float(tau_max)
    if not lim > 0:
        raise ConfigError(f"expected a positive torque limit (inf for none), got {tau_max!r}", key="tau_max")
    if math.isfinite(lim):
        plant = plant.replace(tau_max=np.minimum(plant.tau_max, lim))
    return plant


def _gains(model: PlanarArm, p: JointGains, q_ref: Any, unit: bool) -> Gains:
    """The joint gains of the form the parameters ``p`` use (``q_ref()`` gives the reference pose)."""
    if any(v is not None for v in (p.kp, p.kd, p.ki)):
        missing = [k for k in ("kp", "kd") if getattr(p, k) is None]
        if missing:
            raise ConfigError(f"per-joint gains need both kp and kd; {missing[0]} is missing", key=missing[0])
        return as_gains({"kp": p.kp, "kd": p.kd, "ki": 0.0 if p.ki is None else p.ki}, model.n)
    if p.gains is not None:
        return as_gains(p.gains, model.n)
    if unit:
        return Gains.from_frequency(p.omega, p.zeta, inertia="unit").resized(model.n)
    return Gains.from_frequency(p.omega, p.zeta, arm=model, q=q_ref())


def _gain_record(p: JointGains, g: Gains) -> JointGains:
    """``p`` with the gains that run, ``kp``, ``kd``, ``ki`` (one per joint), and the forms not used as None."""
    used_another = any(v is not None for v in (p.kp, p.kd, p.ki)) or p.gains is not None
    out = dataclasses.replace(p, kp=tuple(g.kp.tolist()), kd=tuple(g.kd.tolist()), ki=tuple(g.ki.tolist()))
    return dataclasses.replace(out, omega=None, zeta=None) if used_another else out


def _robust_notes(p: ControlRun) -> list[str]:
    notes = []
    if p.payload:
        notes.append(f"robustness: a {p.payload:g} kg payload at the tip that the controller's model does not know")
    if p.sensor_noise or p.sensor_noise_qd:
        notes.append(f"robustness: sensor noise sigma_q = {p.sensor_noise:g} rad, sigma_qd = {p.sensor_noise_qd:g} "
                     "rad/s (seeded)")
    if math.isfinite(p.tau_max):
        notes.append(f"robustness: torques limited to {p.tau_max:g} N m")
    return notes


def _run(plant: PlanarArm, q0: np.ndarray, controller: Any, name: str, p: ControlRun) -> Result:
    res = simulate(plant, q0, None, p.duration, dt=p.dt, control_dt=p.control_dt, integrator=p.integrator,
                   controller=controller, sensor_noise=(p.sensor_noise, p.sensor_noise_qd), seed=p.seed)
    return res.with_meta(experiment=name)


def _warnings(res: Result) -> list[str]:
    return [f"warning: {w}" for w in res.meta.get("warnings", [])]


def _ran_with(g: Gains) -> dict[str, Any]:
    """The gains a controller ran with, for :attr:`Outcome.params`."""
    return {"kp": g.kp.tolist(), "kd": g.kd.tolist(), "ki": g.ki.tolist()}


def _outcome(res: Result, metrics: dict[str, Any], notes: list[str], p: ControlRun,
             ran: dict[str, Any]) -> Outcome:
    """The Outcome of a control run: its notes followed by the robustness variants' and the run's warnings."""
    return Outcome(res, metrics, tuple(notes + _robust_notes(p) + _warnings(res)), ran)
