"""Numerical health of every Result (issue 8, part 3): integrator, step, control period, energy drift where
it applies, the smallest singular value met, and warnings, recorded in ``meta`` for the report.

The energy balance is recomputed here from the CoM Jacobians of peintre.kinematics (independent of the
compiled dynamics kernels that produce the ``energy`` series), and ``sigma_min`` from the eigenvalues of
``J J^T`` (not an SVD).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import peintre
from peintre import Circle, JointSpline, PlanarArm, simulate, simulate_batch, simulate_kinematic
from peintre.control import PD, PID, ComputedTorque, PDGravity, TaskSpaceOneLayer, TaskSpaceTwoLayer
from peintre.errors import SimulationDiverged
from peintre.metrics.control import energy_drift_rel
from peintre.redundancy import Inverse, PseudoInverse, SingularityRobustPriority, TaskAugmentation, TaskPriority
from peintre.tasks import EndEffectorTask, JointRange, JointTask

ARM = PlanarArm.default()
E_REF = float(ARM.masses.sum() * 9.81 * ARM.lengths.sum())
Q0 = np.array([0.3, 0.5, -0.4, 0.8])
Q_D = np.array([0.1, 0.6, 0.4, 0.2])
CIRCLE = Circle((0.5, 0.5), 0.5, 1.0)
Q_CIRCLE = peintre.solve_ik(ARM, CIRCLE.evaluate(0.0)[0], [0.3, 0.5, 0.5, 0.5]).q


def energy_np(arm: PlanarArm, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Total energy from CoM Jacobians: sum 1/2 m |Jc qd|^2 + 1/2 I omega^2 - m g . pc."""
    jc = peintre.com_jacobians(arm, q)
    vc = np.einsum("...ikj,...j->...ik", jc, qd)
    om = np.einsum("ij,...j->...i", np.tril(np.ones((arm.n, arm.n))), qd)
    kin = 0.5 * np.sum(arm.masses * np.sum(vc**2, -1) + arm.inertia * om**2, -1)
    return kin - np.sum(arm.masses * (peintre.com_positions(arm, q) @ arm.gravity), -1)


def balance_np(res: peintre.Result, scale: float = E_REF) -> float:
    """max |E - E(0) - W| / scale, W the work of the torques held over each control period."""
    e = energy_np(res.arm, res.q, res.qd)
    work = np.concatenate([[0.0], np.cumsum(np.sum(res.tau[:-1] * np.diff(res.q, axis=0), axis=1))])
    return float(np.max(np.abs(e - e[0] - work)) / scale)


def sigma_min_np(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    J = peintre.jacobian(arm, q)
    return np.sqrt(np.maximum(np.linalg.eigvalsh(J @ np.swapaxes(J, -1, -2))[..., 0], 0.0))


SPLINE = JointSpline(Q0, Q_D, 0.3)
# name -> (simulate kwargs, integrator, bound on energy_drift_rel over 0.3 s)
DYNAMIC_RUNS = {
    "zero": (dict(), "rk4", 1e-8),
    "constant": (dict(controller=[5.0, 2.0, 1.0, 0.5]), "rk4", 1e-8),
    "pd": (dict(controller=PD(Q_D)), "rk4", 1e-8),  # 1 s runs measured 2.4e-10
    "pid": (dict(controller=PID(Q_D)), "rk4", 1e-8),
    "pd-gravity-substeps": (dict(controller=PDGravity(Q_D), dt=2.5e-4), "rk4", 1e-8),
    "computed-torque-noise": (dict(controller=ComputedTorque(SPLINE), sensor_noise=(1e-3, 1e-2)), "rk4", 1e-8),
    "two-layer": (dict(controller=TaskSpaceTwoLayer(CIRCLE)), "rk4", 1e-8),
    "one-layer": (dict(controller=TaskSpaceOneLayer(CIRCLE)), "rk4", 1e-8),
    "python": (dict(controller=lambda t, q, qd: np.array([200, 50, 10, 2.0]) * (Q_D - q) - 0.1 * qd), "rk4", 1e-8),
    "python-dop853": (dict(controller=lambda t, q, qd: np.array([200, 50, 10, 2.0]) * (Q_D - q),
                           integrator="dop853"), "dop853", 1e-12),  # measured 4e-16
    "zero-dop853": (dict(integrator="dop853"), "dop853", 1e-8),  # TESTING F23; measured 8e-11 (one solve)
    "saturated": (dict(controller=PD(Q_D, tau_max=3.0)), "rk4", 1e-8),
}


@pytest.mark.allow_infeasible("torque", "gains")
@pytest.mark.parametrize("name", list(DYNAMIC_RUNS))
def test_every_dynamic_run_records_integrator_steps_drift_and_warnings(name):
    kwargs, integrator, bound = DYNAMIC_RUNS[name]
    q0 = Q_CIRCLE if "layer" in name else Q0
    res = simulate(ARM, q0, None, 0.3, **kwargs)
    meta = res.meta
    assert meta["integrator"] == integrator
    assert meta["dt"] == kwargs.get("dt", 1e-3) and meta["control_dt"] == 1e-3
    assert isinstance(meta["warnings"], list) and all(isinstance(w, str) for w in meta["warnings"])
    drift = meta["energy_drift_rel"]
    assert drift == pytest.approx(balance_np(res), rel=1e-6, abs=1e-13)  # the kernels agree with kinematics
    assert drift == energy_drift_rel(res)  # and with the metric
    assert drift <= bound
    if "layer" in name:  # the Jacobian the law inverts: at q_d (two layers) or at q (one layer)
        qs = res["q_d"] if name == "two-layer" else res.q
        assert meta["sigma_min_min"] == pytest.approx(sigma_min_np(ARM, qs).min(), rel=1e-12)
    else:
        assert "sigma_min_min" not in meta  # no Jacobian is inverted
    if name == "saturated":
        assert meta["saturated_fraction"] > 0 and meta["warnings"][0].startswith("torque saturated")


def test_energy_drift_orders_the_integrators():
    runs = {i: simulate(ARM, Q0, None, 0.3, controller=PD(Q_D), integrator=i).meta["energy_drift_rel"]
            for i in ("euler", "semi-implicit-euler", "rk4", "dop853")}
    assert runs["euler"] > 1e-4 and runs["semi-implicit-euler"] > 1e-4  # first order: measured ~5e-3 over 1 s
    assert runs["rk4"] < 1e-4 * runs["euler"] and runs["dop853"] < runs["rk4"]


def test_friction_runs_have_no_energy_drift_entry():
    """Friction dissipates an amount the logs cannot give exactly: the balance does not apply."""
    res = simulate(ARM.replace(viscous=[0.1] * 4), Q0, None, 0.05, controller=PD(Q_D))
    assert "energy_drift_rel" not in res.meta and res.meta["integrator"] == "rk4"


def test_zero_gravity_drift_is_relative_to_the_runs_energy_not_nan():
    arm = ARM.replace(gravity=[0.0, 0.0])
    res = simulate(arm, Q0, [1.0, -2.0, 0.5, 3.0], 0.3)
    e = energy_np(arm, res.q, res.qd)
    drift = res.meta["energy_drift_rel"]
    assert math.isfinite(drift) and drift <= 1e-8
    assert drift == pytest.approx(balance_np(res, scale=float(np.max(np.abs(e)))), rel=1e-6, abs=1e-14)
    assert energy_drift_rel(res) == drift


@pytest.mark.allow_infeasible("reach")
def test_task_space_run_through_a_singularity_warns():
    """Two layers on a line beyond the reach: the reference stretches the arm, sigma_min of J(q_d) -> 0."""
    line = peintre.Line((1.5, 0.0), (2.5, 0.0), 1.0)
    q0 = peintre.solve_ik(ARM, [1.5, 0.0], [0.3, 0.5, 0.5, 0.5]).q
    res = simulate(ARM, q0, None, 1.5, controller=TaskSpaceTwoLayer(line, damping=0.05), ignore_errors=True)
    assert res.meta["sigma_min_min"] < 1e-3
    assert any(w.startswith("singular: sigma_min of J fell to") for w in res.meta["warnings"])


@pytest.mark.allow_infeasible("gains")
def test_a_diverged_run_keeps_its_health_record():
    with pytest.raises(SimulationDiverged) as info:
        simulate(ARM, Q0, None, 1.0, dt=1e-2, integrator="euler", controller=PD(Q_D, gains=(3e3, 0.0)))
    meta = info.value.result.meta
    assert (meta["integrator"], meta["dt"], meta["control_dt"], meta["success"]) == ("euler", 1e-2, 1e-2, False)
    assert math.isfinite(meta["energy_drift_rel"]) and isinstance(meta["warnings"], list)


KINEMATIC_RUNS = {
    "pinv": (EndEffectorTask(CIRCLE), None, ()),
    "dls": (EndEffectorTask(CIRCLE), PseudoInverse(Inverse.variable(0.05, 0.05)), ()),
    "nullspace": (EndEffectorTask(CIRCLE), PseudoInverse(), JointRange([0, 3])),
    "augmented": ([EndEffectorTask(CIRCLE), JointTask(3, 1.5)], TaskAugmentation(), ()),
    "priority": ([EndEffectorTask(CIRCLE), JointTask(3, 1.5), JointTask(0, 0.0)], TaskPriority(), ()),
    "robust-priority": ([EndEffectorTask(CIRCLE), JointTask(3, 1.5)], SingularityRobustPriority(), ()),
}


@pytest.mark.parametrize("name", list(KINEMATIC_RUNS))
@pytest.mark.parametrize("integrator", ["rk4", "dop853"])
def test_every_kinematic_run_records_integrator_step_sigma_and_warnings(name, integrator):
    tasks, resolver, objectives = KINEMATIC_RUNS[name]
    res = simulate_kinematic(ARM, tasks, Q_CIRCLE, resolver=resolver, objectives=objectives, duration=0.2,
                             integrator=integrator)
    meta = res.meta
    assert meta["integrator"] == integrator and meta["dt"] == 1e-3
    assert isinstance(meta["warnings"], list) and all(isinstance(w, str) for w in meta["warnings"])
    assert meta["sigma_min_min"] == res["sigma_min"].min() and meta["sigma_min_min"] > 0
    if name in ("pinv", "dls", "nullspace"):  # the matrix inverted is J itself
        assert meta["sigma_min_min"] == pytest.approx(sigma_min_np(ARM, res.q).min(), rel=1e-9)
    assert "energy_drift_rel" not in meta  # a kinematic run has no energy


@pytest.mark.allow_infeasible("gains")
def test_batch_results_record_health_and_their_own_warnings():
    q0s = np.array([Q0, Q0 + 0.1])
    batch = simulate_batch(ARM, q0s, None, 0.05, controller=PD(Q_D, gains=(3e3, 0.0)), dt=1e-2, integrator="euler",
                           ignore_errors=True)
    assert batch.diverged.all()
    one = batch.result(1, ARM)
    meta = one.meta
    assert (meta["integrator"], meta["dt"], meta["control_dt"], meta["success"]) == ("euler", 1e-2, 1e-2, False)
    assert meta["warnings"][0].startswith("robot 1 diverged at t = ")
    ok = simulate_batch(ARM, q0s, None, 0.05).result(0, ARM).meta
    assert ok["success"] is True and ok["warnings"] == []
