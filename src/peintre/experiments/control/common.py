"""What every control experiment shares: the simulated plant (the robustness variants), the joint gains
in each of their forms and what is recorded of them, the run, and its notes.

See :mod:`peintre.experiments.control` for the gain forms and the robustness parameters.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...control import Gains, as_gains
from ...errors import ConfigError
from ...model import PlanarArm
from ...results import Result
from ...simulation.dynamic import simulate
from ..registry import Outcome

#: The forms of the joint gains and of the task gains: a user sets keys of one form of each only.
JOINT_GAIN_FORMS = (("omega", "zeta"), ("kp", "kd", "ki"), ("gains",))


def _plant(arm: PlanarArm, payload: float, tau_max: float) -> PlanarArm:
    """The simulated arm: the nominal one with the payload and torque limit of the robustness study."""
    plant = arm.with_payload(float(payload)) if payload else arm
    lim = float(tau_max)
    if not lim > 0:
        raise ConfigError(f"expected a positive torque limit (inf for none), got {tau_max!r}", key="tau_max")
    if math.isfinite(lim):
        plant = plant.replace(tau_max=np.minimum(plant.tau_max, lim))
    return plant


def _gains(model: PlanarArm, p: dict[str, Any], q_ref: Any, unit: bool) -> Gains:
    """The joint gains of the form the parameters ``p`` use (``q_ref()`` gives the reference pose)."""
    if any(p.get(k) is not None for k in ("kp", "kd", "ki")):
        missing = [k for k in ("kp", "kd") if p.get(k) is None]
        if missing:
            raise ConfigError(f"per-joint gains need both kp and kd; {missing[0]} is missing", key=missing[0])
        ki = 0.0 if p.get("ki") is None else p["ki"]
        return as_gains({"kp": p["kp"], "kd": p["kd"], "ki": ki}, model.n)
    if p.get("gains") is not None:
        return as_gains(p["gains"], model.n)
    if unit:
        return Gains.from_frequency(p["omega"], p["zeta"], inertia="unit").resized(model.n)
    return Gains.from_frequency(p["omega"], p["zeta"], arm=model, q=q_ref())


def _gain_record(p: dict[str, Any], g: Gains) -> dict[str, Any]:
    """``p`` with the gains that run, ``kp``, ``kd``, ``ki`` (lists), and the forms not used as None."""
    out = {**p, "kp": g.kp.tolist(), "kd": g.kd.tolist(), "ki": g.ki.tolist()}
    if any(p.get(k) is not None for k in ("kp", "kd", "ki")) or p.get("gains") is not None:
        out.update(omega=None, zeta=None)
    return out


def _robust_notes(p: dict[str, Any]) -> list[str]:
    payload, noise, noise_qd, tau_max = p["payload"], p["sensor_noise"], p["sensor_noise_qd"], p["tau_max"]
    notes = []
    if payload:
        notes.append(f"robustness: a {payload:g} kg payload at the tip that the controller's model does not know")
    if noise or noise_qd:
        notes.append(f"robustness: sensor noise sigma_q = {noise:g} rad, sigma_qd = {noise_qd:g} rad/s (seeded)")
    if math.isfinite(float(tau_max)):
        notes.append(f"robustness: torques limited to {float(tau_max):g} N m")
    return notes


def _run(plant: PlanarArm, q0: np.ndarray, controller: Any, name: str, p: dict[str, Any]) -> Result:
    res = simulate(plant, q0, None, p["duration"], dt=p["dt"], control_dt=p["control_dt"],
                   integrator=p["integrator"], controller=controller,
                   sensor_noise=(p["sensor_noise"], p["sensor_noise_qd"]), seed=p["seed"])
    return res.with_meta(experiment=name)


def _warnings(res: Result) -> list[str]:
    return [f"warning: {w}" for w in res.meta.get("warnings", [])]


def _ran_with(g: Gains) -> dict[str, Any]:
    """The gains a controller ran with, for :attr:`Outcome.params`."""
    return {"kp": g.kp.tolist(), "kd": g.kd.tolist(), "ki": g.ki.tolist()}


def _outcome(res: Result, metrics: dict[str, Any], notes: list[str], p: dict[str, Any],
             ran: dict[str, Any]) -> Outcome:
    """The Outcome of a control run: its notes followed by the robustness variants' and the run's warnings."""
    return Outcome(res, metrics, tuple(notes + _robust_notes(p) + _warnings(res)), ran)
