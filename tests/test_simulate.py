"""peintre.simulate: integrators, energy, zero-order hold, divergence guard, paths, batches (TESTING F).

Energy and gravity are recomputed here from the CoM Jacobians of peintre.kinematics (independent of the
compiled dynamics kernels). Energies are normalised by ``E_ref = sum m g sum l``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import peintre
from peintre import PlanarArm
from peintre.errors import ConfigError, IntegrationFailed, ShapeError, SimulationDiverged
from peintre.simulation.guard import ControllerFailed

ARM = PlanarArm.default()
E_REF = float(ARM.masses.sum() * 9.81 * ARM.lengths.sum())
HORIZONTAL = np.zeros(4)
Q_STAR = np.full(4, -math.pi / 4)
Q_REPORT = np.array([0.0, -math.pi / 4, -math.pi / 4, -math.pi / 4])


def _rot_sel(n: int) -> np.ndarray:
    return np.tril(np.ones((n, n)))  # row i: omega_i = sum_{j <= i} qd_j


def energy_np(arm: PlanarArm, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Total energy from CoM Jacobians: sum 1/2 m |Jc qd|^2 + 1/2 I omega^2 - m g . pc."""
    jc = peintre.com_jacobians(arm, q)  # (..., N, 2, N)
    vc = np.einsum("...ikj,...j->...ik", jc, qd)
    om = np.einsum("ij,...j->...i", _rot_sel(arm.n), qd)
    kin = 0.5 * np.sum(arm.masses * np.sum(vc**2, -1) + arm.inertia * om**2, -1)
    pc = peintre.com_positions(arm, q)
    pot = -np.sum(arm.masses * (pc @ arm.gravity), -1)
    return kin + pot


def gravity_np(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    """G(q) = -sum m_i Jc_i^T g."""
    jc = peintre.com_jacobians(arm, q)
    return -np.einsum("i,...ikj,k->...j", arm.masses, jc, arm.gravity)


def drift(res: peintre.Result, arm: PlanarArm = ARM) -> float:
    e = energy_np(arm, res.q, res.qd)
    return float(np.max(np.abs(e - e[0])) / E_REF)


# -- energy and order (F23, F24) ---------------------------------------------------------------------
def test_energy_rk4_from_horizontal() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 10.0)
    assert drift(res) <= 1e-5
    assert res.meta["energy_drift_rel"] == pytest.approx(drift(res), rel=1e-3, abs=1e-12)
    assert np.max(np.abs(res.qd)) > 3.0  # it really swings


def test_energy_rk4_small_swing() -> None:
    q0 = np.array([-math.pi / 2 + 0.01, 0.01, -0.01, 0.01])
    assert drift(peintre.simulate(ARM, q0, None, 10.0)) <= 1e-10


def test_energy_adaptive_dop853() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 10.0, integrator="dop853", rtol=1e-10)
    assert drift(res) <= 1e-8
    assert res.n_samples == 10001 and res.meta["success"]


def test_rk4_order() -> None:
    errs = [drift(peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=h)) for h in (4e-3, 2e-3, 1e-3)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(12.0 <= r <= 20.0 for r in ratios), (errs, ratios)


def test_integrator_ordering() -> None:
    d = {
        m: drift(peintre.simulate(ARM, HORIZONTAL, None, 10.0, integrator=m))
        for m in ("euler", "semi-implicit-euler", "rk4")
    }
    assert d["euler"] > d["semi-implicit-euler"] >= d["rk4"]


def test_rk4_and_dop853_agree_under_control() -> None:
    ctrl = peintre.PDGravity([0.3, -0.2, 0.4, 0.1])
    a = peintre.simulate(ARM, HORIZONTAL, None, 0.5, controller=ctrl, dt=1e-4)
    b = peintre.simulate(ARM, HORIZONTAL, None, 0.5, controller=ctrl, integrator="dop853")
    assert np.max(np.abs(a.q - b.q)) < 1e-9
    assert not b.meta["compiled"] and a.meta["compiled"]


# -- power balance, gravity sign (F25, F26) --------------------------------------------------------
def _sine_controller(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return 5.0 * np.sin(3.0 * t + np.arange(4)) - 2.0 * qd + gravity_np(ARM, q)


def test_power_balance() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 3.0, controller=_sine_controller)
    e = energy_np(ARM, res.q, res.qd)
    work = np.sum(res.tau[:-1] * np.diff(res.q, axis=0))  # exact under zero-order hold
    assert abs(e[-1] - e[0] - work) <= 1e-6 * E_REF
    assert abs(work) > 1.0  # torques did real work


def test_power_balance_with_viscous_friction() -> None:
    arm = ARM.replace(viscous=[0.5, 0.4, 0.3, 0.2])
    res = peintre.simulate(arm, HORIZONTAL, None, 2.0, controller=np.array([20.0, 5.0, 1.0, 0.2]), dt=1e-4,
                           control_dt=1e-4)
    e = energy_np(arm, res.q, res.qd)
    work = np.sum(res.tau[:-1] * np.diff(res.q, axis=0))
    p_fric = np.sum(arm.viscous * res.qd**2, axis=1)
    h = 1e-4
    dissipated = h / 3 * (p_fric[0] + p_fric[-1] + 4 * p_fric[1:-1:2].sum() + 2 * p_fric[2:-1:2].sum())
    assert abs(e[-1] - e[0] - (work - dissipated)) <= 1e-6 * E_REF
    assert dissipated > 0.1


def test_gravity_sign() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 0.01)
    y = res["r"][:, 1]
    assert np.all(np.diff(y) < 0)
    hold = peintre.simulate(ARM, HORIZONTAL, None, 0.01, controller=peintre.PDGravity(HORIZONTAL))
    assert hold.tau[0, 0] > 0


# -- grid and zero-order hold (F27) -------------------------------------------------------------------
def test_logging_grid_and_one_call_per_period() -> None:
    calls: list[float] = []

    def ctrl(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        calls.append(t)
        return np.zeros(4)

    res = peintre.simulate(ARM, HORIZONTAL, None, 0.5, dt=1e-4, controller=ctrl)  # control_dt 1e-3
    assert res.n_samples == 501
    for key in ("q", "qd", "qdd", "tau"):
        assert res[key].shape == (501, 4)
    assert res["energy"].shape == (501,)
    assert len(calls) == 501
    np.testing.assert_allclose(calls, np.arange(501) * 1e-3, atol=1e-15)
    np.testing.assert_allclose(res.t, np.arange(501) * 1e-3, atol=1e-15)
    assert res.meta["n_substeps"] == 10 and res.meta["control_dt"] == 1e-3


def test_grid_validation() -> None:
    with pytest.raises(ConfigError, match="multiple of dt"):
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, dt=3e-4)
    with pytest.raises(ConfigError, match="duration"):
        peintre.simulate(ARM, HORIZONTAL, None, 1.0005)
    with pytest.raises(ShapeError, match="q0"):
        peintre.simulate(ARM, [0.0, np.nan, 0.0, 0.0], None, 1.0)
    with pytest.raises(ConfigError, match="integrator"):
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, integrator="leapfrog")
    with pytest.raises(ConfigError, match="controller"):
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller="pd")


def test_qdd_is_the_acceleration_after_each_tick() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 0.2, controller=peintre.PD(Q_STAR))
    h = 1e-3
    fd = (res.qd[2:] - res.qd[:-2]) / (2 * h)
    # qdd_k is the right-limit at t_k; the torque jumps at ticks, so compare away from the jumps loosely
    assert np.max(np.abs(fd - 0.5 * (res.qdd[1:-1] + res.qdd[:-2]))) < 0.05 * np.max(np.abs(res.qdd))


# -- static equilibrium under tau = G(q*) -----------------------------------------------------------------
def test_constant_torque_holds_at_q_star() -> None:
    tau = gravity_np(ARM, Q_STAR)
    res = peintre.simulate(ARM, Q_STAR, None, 2.0, controller=tau)
    assert np.max(np.abs(res.q - Q_STAR)) < 1e-9
    moving = peintre.simulate(ARM, Q_REPORT, None, 0.5, controller=tau)
    assert np.max(np.abs(moving.q - Q_REPORT)) > 0.05
    # E - tau^T q is conserved under a constant torque
    assert moving.meta["energy_drift_rel"] < 1e-6


# -- divergence guard (F28) -----------------------------------------------------------------------------
def test_nan_torque_at_half_second() -> None:
    def ctrl(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return np.array([np.nan if t >= 0.5 else 0.0, 0.0, 0.0, 0.0])

    with pytest.raises(SimulationDiverged) as info:
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=ctrl)
    err = info.value
    assert err.time == pytest.approx(0.5) and err.variable == "tau" and err.joint == 0
    msg = str(err)
    assert "t = 0.5 s" in msg and "tau[0]" in msg and "smaller dt" in msg and "smaller gains" in msg
    part = err.result
    assert part.n_samples == 500 and part.t[-1] == pytest.approx(0.499)
    for key in ("q", "qd", "qdd", "tau", "energy"):
        assert np.all(np.isfinite(part[key]))
    assert part.meta["success"] is False


@pytest.mark.allow_infeasible("gains")
def test_stiff_gains_with_euler_detected_within_one_second() -> None:
    ctrl = peintre.PD(Q_STAR, gains=(1e9, 0.0))
    with pytest.raises(SimulationDiverged) as info:
        peintre.simulate(ARM, HORIZONTAL, None, 5.0, dt=1e-2, integrator="euler", controller=ctrl)
    err = info.value
    assert err.time <= 1.0
    assert err.variable in ("q", "qd", "qdd", "tau", "energy")
    assert np.all(np.isfinite(err.result.q)) and np.all(np.abs(err.result.q) <= 1e10)


@pytest.mark.allow_infeasible("gains")
def test_report_gains_diverge_at_1khz_and_say_so() -> None:
    """The report's gains are too stiff for the light last links at 1 kHz: measured, it diverges in ms."""
    ctrl = peintre.PDGravity([math.pi / 4, -math.pi / 4, math.pi / 4, math.pi / 4], gains="report")
    with pytest.raises(SimulationDiverged) as info:
        peintre.simulate(ARM, Q_REPORT, None, 2.0, controller=ctrl)
    assert info.value.time < 0.1
    assert "smaller gains" in str(info.value)
    # with ignore_errors the partial, healthy result comes back
    res = peintre.simulate(ARM, Q_REPORT, None, 2.0, controller=ctrl, ignore_errors=True)
    assert res.meta["success"] is False and "diverged" in res.meta["message"]
    assert np.all(np.isfinite(res.q))
    # ... and at 10 kHz the same gains are fine
    fast = peintre.simulate(ARM, Q_REPORT, None, 0.5, controller=ctrl, dt=1e-4, control_dt=1e-4)
    assert fast.meta["success"]


def test_python_controller_error_is_wrapped() -> None:
    def ctrl(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        if t > 0.25:
            raise ZeroDivisionError("boom")
        return np.zeros(4)

    with pytest.raises(ControllerFailed) as info:
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=ctrl)
    err = info.value
    assert isinstance(err.__cause__, ZeroDivisionError)
    assert err.time == pytest.approx(0.251) and "boom" in str(err) and "0.251" in str(err)
    assert err.result.n_samples == 251

    with pytest.raises(ControllerFailed, match="shape"):
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=lambda t, q, qd: np.zeros(3))


def test_adaptive_failure_raises_with_message() -> None:
    # a torque growing like q^3 blows the state up within one control period: the solver gives up
    def ctrl(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return 1e6 * (1.0 + q**2) * np.sign(q + 1e-3) * np.exp(np.minimum(np.abs(qd), 50.0))

    with pytest.raises(IntegrationFailed, match="radau failed between t = ") as info:
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=ctrl, integrator="radau", max_abs=1e300,
                         energy_ratio=1e300)
    err = info.value
    assert "step size" in str(err)  # the solver's own message
    assert err.result is not None and err.result.meta["success"] is False
    assert 0 < err.result.n_samples < 1001 and np.all(np.isfinite(err.result.q))
    res = peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=ctrl, integrator="radau", max_abs=1e300,
                           energy_ratio=1e300, ignore_errors=True)
    assert res.meta["success"] is False and res.meta["message"]


# -- paths, determinism, noise, saturation, batches --------------------------------------------------
def test_compiled_and_python_paths_agree() -> None:
    qd_target = np.array([0.5, -0.3, 0.4, 0.2])
    kp = np.array([400.0, 200.0, 80.0, 20.0])
    kd = np.array([40.0, 20.0, 8.0, 1.0])
    built_in = peintre.simulate(ARM, HORIZONTAL, None, 2.0, controller=peintre.PDGravity(qd_target, gains=(kp, kd)))

    def pdg(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return kp * (qd_target - q) - kd * qd + gravity_np(ARM, q)

    python = peintre.simulate(ARM, HORIZONTAL, None, 2.0, controller=pdg)
    for key in ("q", "qd", "qdd", "tau"):
        np.testing.assert_allclose(python[key], built_in[key], rtol=0, atol=1e-11)
    np.testing.assert_allclose(python["energy"], built_in["energy"], rtol=0, atol=1e-10)
    assert built_in.meta["compiled"] and not python.meta["compiled"]


def test_deterministic_bitwise() -> None:
    sp = peintre.JointSpline(HORIZONTAL, [0.5, -0.3, 0.2, 0.1], 1.0)
    runs = [
        peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=peintre.ComputedTorque(sp), sensor_noise=(1e-3, 1e-2))
        for _ in range(2)
    ]
    for key in ("q", "qd", "qdd", "tau", "energy"):
        assert np.array_equal(runs[0][key], runs[1][key])
    other = peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=peintre.ComputedTorque(sp),
                             sensor_noise=(1e-3, 1e-2), seed=1)
    assert not np.array_equal(other.q, runs[0].q)
    clean = peintre.simulate(ARM, HORIZONTAL, None, 1.0, controller=peintre.ComputedTorque(sp))
    assert 0 < np.max(np.abs(clean.q - runs[0].q)) < 0.01


def test_noise_is_seen_by_a_python_controller_the_same_way() -> None:
    seen = []

    def ctrl(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        seen.append(q.copy())
        return np.zeros(4)

    res = peintre.simulate(ARM, Q_STAR, None, 0.01, controller=ctrl, sensor_noise=1e-3, seed=7)
    noise = np.array(seen) - res.q
    rng = np.random.default_rng(7)
    np.testing.assert_allclose(noise, rng.normal(0.0, 1e-3, (11, 4)), atol=1e-15)


@pytest.mark.allow_infeasible("torque", "gains")
def test_torque_saturation() -> None:
    arm = ARM.replace(tau_max=[30.0, 15.0, 5.0, 1.0])
    ctrl = peintre.PD([1.0, -1.0, 1.0, -1.0], gains=(200.0, 10.0))
    res = peintre.simulate(arm, HORIZONTAL, None, 2.0, controller=ctrl)
    assert np.all(np.abs(res.tau) <= arm.tau_max)
    frac = res.meta["saturated_fraction"]
    assert 0 < frac <= 1
    sat = np.any(np.abs(res.tau[:-1]) >= arm.tau_max, axis=1)
    assert frac == pytest.approx(sat.mean())
    assert np.any(np.abs(res["tau_cmd"]) > arm.tau_max)
    tighter = peintre.PD([1.0, -1.0, 1.0, -1.0], gains=(200.0, 10.0), tau_max=2.0)
    assert np.max(np.abs(peintre.simulate(arm, HORIZONTAL, None, 0.5, controller=tighter).tau)) <= 2.0


def test_batch_matches_single_runs() -> None:
    rng = np.random.default_rng(3)
    q0s = rng.uniform(-1, 1, (5, 4))
    ctrl = peintre.ComputedTorque(peintre.JointSpline(HORIZONTAL, [math.pi / 3, -math.pi / 4, math.pi / 4,
                                                                   math.pi / 2], 1.0), gains=(100.0, 20.0))
    batch = peintre.simulate_batch(ARM, q0s, None, 1.0, controller=ctrl)
    assert batch.q.shape == (5, 1001, 4) and not batch.diverged.any()
    for b in (0, 4):
        single = peintre.simulate(ARM, q0s[b], None, 1.0, controller=ctrl)
        assert np.array_equal(batch.q[b], single.q) and np.array_equal(batch.tau[b], single.tau)
    sub = peintre.simulate_batch(ARM, q0s, None, 1.0, controller=ctrl, record_every=10)
    assert sub.q.shape == (5, 101, 4) and np.array_equal(sub.q[:, -1], batch.q[:, -1])
    assert batch.meta["robot_steps_per_s"] > 0
    assert batch.result(2, ARM).n_samples == 1001


@pytest.mark.allow_infeasible("gains")
def test_batch_divergence_is_reported_per_robot() -> None:
    q0s = np.zeros((3, 4))
    ctrl = peintre.PD(Q_STAR, gains="report")
    with pytest.raises(SimulationDiverged, match="3 of 3 robots"):
        peintre.simulate_batch(ARM, q0s, None, 0.5, controller=ctrl)
    out = peintre.simulate_batch(ARM, q0s, None, 0.5, controller=ctrl, ignore_errors=True)
    assert out.diverged.all() and np.all(out.n_valid < 501)
    with pytest.raises(ConfigError):
        peintre.simulate_batch(ARM, q0s, None, 0.5, controller=lambda t, q, qd: q)


def test_batch_task_space_reference_is_per_robot() -> None:
    circle = peintre.Circle((0.5, 0.5), 0.5, 1.0, timing="quintic")
    q0s = np.array([[-1.22, 1.77, 1.25, 1.10], [-1.0, 1.5, 1.2, 1.0]])
    for ctrl in (peintre.TaskSpaceTwoLayer(circle), peintre.TaskSpaceOneLayer(circle)):
        batch = peintre.simulate_batch(ARM, q0s, None, 1.0, controller=ctrl)
        for b in range(2):
            single = peintre.simulate(ARM, q0s[b], None, 1.0, controller=ctrl)
            assert np.array_equal(batch.q[b], single.q)


def test_the_closed_loops_findings_are_structured() -> None:
    """Saturation and a joint outside its limits come as findings with their numbers (the report reads these)."""
    import peintre
    from peintre.control import PD

    arm = peintre.PlanarArm.default().replace(gravity=(0.0, 0.0), tau_max=[5.0] * 4, q_min=[-0.2] * 4,
                                              q_max=[0.2] * 4)
    res = peintre.simulate(arm, [0.0] * 4, [2.0, -2.0, 2.0, -2.0], 0.5, controller=PD([0.0] * 4, gains=(50.0, 10.0)))
    kinds = {f["kind"]: f for f in res.meta["findings"]}
    assert kinds["saturation"]["value"] == pytest.approx(res.meta["saturated_fraction"])
    limit = kinds["joint-limit"]
    k = int(np.argmax(np.abs(res.q[:, limit["joint"]]) > 0.2))
    assert limit["time"] == pytest.approx(res.t[k]) and limit["value"] == pytest.approx(res.q[k, limit["joint"]])
    assert abs(limit["threshold"]) == 0.2
    assert [f["message"] for f in res.meta["findings"]] == list(res.meta["warnings"])
