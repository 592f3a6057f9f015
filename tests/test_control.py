"""peintre.control: regulation, tracking, task space, saturation and gains (TESTING G).

Static balances and Lyapunov functions are computed here from the CoM Jacobians of peintre.kinematics
(independent of the compiled kernels the controllers use).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import fsolve

import peintre
from peintre import PlanarArm
from peintre._kernels.control import resolve_acc_k
from peintre.control import Gains, joint_inertia
from peintre.errors import ConfigError

ARM = PlanarArm.default()
Q_D = np.array([math.pi / 4, -math.pi / 4, math.pi / 4, math.pi / 4])
Q_START = np.array([0.0, -math.pi / 4, -math.pi / 4, -math.pi / 4])
SPLINE = peintre.JointSpline(Q_START, [math.pi / 2, -math.pi / 4, -math.pi / 4, -math.pi / 4], 3.0)
BENCH = peintre.JointSpline(np.zeros(4), [math.pi / 3, -math.pi / 4, math.pi / 4, math.pi / 2], 5.0)


def gravity_np(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    jc = peintre.com_jacobians(arm, q)
    return -np.einsum("i,...ikj,k->...j", arm.masses, jc, arm.gravity)


def mass_np(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    jc = peintre.com_jacobians(arm, q)  # (..., N, 2, N)
    sel = np.tril(np.ones((arm.n, arm.n)))  # omega_i = sel[i] . qd
    m = np.einsum("i,...iak,...iaj->...kj", arm.masses, jc, jc)
    return m + np.einsum("i,ik,ij->kj", arm.inertia, sel, sel)


# -- regulation (G30, G31) -------------------------------------------------------------------------
def test_pd_steady_state_error_matches_the_static_balance() -> None:
    g = Gains.from_frequency(20.0, 1.0, arm=ARM, q=Q_D)
    res = peintre.simulate(ARM, Q_START, None, 10.0, controller=peintre.PD(Q_D, gains=g))
    q_eq = fsolve(lambda q: g.kp * (Q_D - q) - gravity_np(ARM, q), Q_D, xtol=1e-13)
    assert np.max(np.abs(res.q[-1] - q_eq)) <= 1e-6
    assert np.linalg.norm(Q_D - res.q[-1]) > 0.05  # PD alone leaves a real error under gravity


def test_pd_first_order_prediction_in_the_small_error_regime() -> None:
    g = Gains.from_frequency(60.0, 1.0, arm=ARM, q=Q_D)
    res = peintre.simulate(ARM, Q_START, None, 4.0, controller=peintre.PD(Q_D, gains=g))
    e_sim = Q_D - res.q[-1]
    e_lin = gravity_np(ARM, Q_D) / g.kp
    assert np.linalg.norm(e_sim - e_lin) <= 0.05 * np.linalg.norm(e_sim)


def test_pd_gravity_reaches_the_target() -> None:
    res = peintre.simulate(ARM, Q_START, None, 3.0, controller=peintre.PDGravity(Q_D))
    assert np.max(np.abs(Q_D - res.q[-1])) <= 1e-6
    m = peintre.metrics.control.regulation_metrics(res, Q_D)
    assert m["steady_state_error"] <= 1e-6 and m["settling_time"] < 1.5
    assert 0.0 <= m["overshoot"] < 0.5 and m["torque_peak"] >= m["torque_rms"] > 0


def test_pid_removes_a_constant_bias() -> None:
    # PID without gravity compensation: gravity is the constant bias near q_d
    res = peintre.simulate(ARM, Q_START, None, 10.0, controller=peintre.PID(Q_D))
    assert np.max(np.abs(Q_D - res.q[-1])) <= 1e-4
    pd = peintre.simulate(ARM, Q_START, None, 10.0, controller=peintre.PD(Q_D))
    assert np.max(np.abs(Q_D - pd.q[-1])) > 1e-2
    # the integral settles to Ki^-1 G(q_d)
    g = peintre.PID(Q_D).resolved_gains(ARM)
    np.testing.assert_allclose(res["integral"][-1] * g.ki, gravity_np(ARM, Q_D), rtol=1e-4, atol=1e-6)


def test_pd_gravity_lyapunov_function_never_increases() -> None:
    """V = 1/2 qd^T M qd + 1/2 e^T Kp e along PD+G, sampled at 20 kHz.

    At 1 kHz the zero-order hold itself injects a little energy (measured max increase 4e-6 V0,
    shrinking as control_dt^2), so the continuous-time property is checked at a fast control rate.
    """
    g = Gains.from_frequency(20.0, 1.0, arm=ARM, q=Q_D)
    h = 5e-5
    res = peintre.simulate(ARM, Q_START, None, 1.0, controller=peintre.PDGravity(Q_D, gains=g), dt=h, control_dt=h)
    e = Q_D - res.q
    v = 0.5 * np.einsum("ki,kij,kj->k", res.qd, mass_np(ARM, res.q), res.qd) + 0.5 * np.sum(g.kp * e * e, 1)
    assert np.max(np.diff(v)) <= 1e-9 * v[0]
    assert v[-1] < 1e-6 * v[0]


# -- tracking (G32) -----------------------------------------------------------------------------------
def test_computed_torque_exact_model_tracks_a_quintic() -> None:
    gains = Gains.from_frequency(200.0, 1.0, inertia="unit")  # acceleration gains
    res = peintre.simulate(ARM, np.full(4, 0.01), None, 5.0, controller=peintre.ComputedTorque(BENCH, gains=gains))
    e = res["q_d"] - res.q
    assert np.max(np.abs(e[res.t >= 0.5])) <= 1e-6  # after the transient from the 0.01 rad offset
    assert np.max(np.abs(e[:5])) > 5e-3


def test_computed_torque_error_is_a_zero_order_hold_effect() -> None:
    """With an exact model the residual error comes from holding the torque: it halves with control_dt."""
    ctrl = peintre.ComputedTorque(BENCH, gains=(100.0, 20.0))
    e1 = peintre.metrics.control.joint_error_max(peintre.simulate(ARM, np.zeros(4), None, 5.0, controller=ctrl))
    e2 = peintre.metrics.control.joint_error_max(
        peintre.simulate(ARM, np.zeros(4), None, 5.0, controller=ctrl, dt=5e-4, control_dt=5e-4)
    )
    assert 1.8 < e1 / e2 < 2.2


def test_feedforward_beats_pd_gravity_on_the_same_spline() -> None:
    errs = {}
    for cls in (peintre.PDGravity, peintre.PDFeedforward, peintre.ComputedTorque):
        res = peintre.simulate(ARM, Q_START, None, 3.0, controller=cls(SPLINE))
        errs[cls.name] = peintre.metrics.control.joint_error_max(res)
    assert errs["pd-feedforward"] < 0.5 * errs["pd-gravity"]
    assert errs["computed-torque"] < errs["pd-feedforward"]


def test_payload_mismatch_degrades_gracefully() -> None:
    payloads = (0.0, 0.1, 0.5, 2.0)
    errs = []
    for payload in payloads:
        res = peintre.simulate(ARM.with_payload(payload), Q_START, None, 3.0,
                               controller=peintre.ComputedTorque(SPLINE, model=ARM))
        assert res.meta["success"]
        errs.append(peintre.metrics.control.tracking_metrics(res)["joint_error_max"])
    assert errs[0] < 1e-4
    for i in range(1, len(payloads) - 1):
        (m1, e1), (m2, e2) = (payloads[i], errs[i]), (payloads[i + 1], errs[i + 1])
        assert e1 < e2 <= 1.1 * e1 * m2 / m1  # more unknown mass, more error, at most in proportion
    assert errs[-1] < 1.0


def test_parameter_error_of_ten_percent_stays_bounded() -> None:
    wrong = ARM.replace(masses=ARM.masses * 1.1, inertia=ARM.inertia * 1.1, com=ARM.com * 0.9)
    res = peintre.simulate(ARM, Q_START, None, 3.0, controller=peintre.ComputedTorque(SPLINE, model=wrong))
    exact = peintre.simulate(ARM, Q_START, None, 3.0, controller=peintre.ComputedTorque(SPLINE))
    e_wrong = peintre.metrics.control.joint_error_max(res)
    assert peintre.metrics.control.joint_error_max(exact) < e_wrong < 0.05


# -- task space (G33) ------------------------------------------------------------------------------
def _start_on(path: peintre.Circle) -> np.ndarray:
    r0 = path.evaluate(np.zeros(1))[0][0]
    q = np.array([-1.2, 1.8, 1.2, 1.1])
    for _ in range(50):
        J = peintre.jacobian(ARM, q)
        q = q + np.linalg.pinv(J) @ (r0 - peintre.forward_kinematics(ARM, q))
    assert np.linalg.norm(peintre.forward_kinematics(ARM, q) - r0) < 1e-12
    return q


CIRCLE = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")


@pytest.mark.parametrize("cls", [peintre.TaskSpaceTwoLayer, peintre.TaskSpaceOneLayer])
def test_task_space_circle_tracked_with_the_exact_model(cls: type) -> None:
    q0 = _start_on(CIRCLE)
    res = peintre.simulate(ARM, q0, None, 10.0, controller=cls(CIRCLE))
    assert np.max(res["task_error"]) <= 1e-4
    assert np.max(np.linalg.norm(res.qd, axis=1)) < 3.0  # null-space damping: no drifting self-motion
    np.testing.assert_allclose(res["r_d"], CIRCLE.evaluate(res.t)[0], atol=1e-15)
    m = peintre.metrics.control.task_space_metrics(res)
    assert m["task_error_max"] <= 1e-4 and m["wall_time_s"] > 0


def test_task_space_recovers_from_an_initial_offset() -> None:
    q0 = _start_on(CIRCLE) + np.array([0.05, -0.05, 0.05, 0.0])
    for cls in (peintre.TaskSpaceTwoLayer, peintre.TaskSpaceOneLayer):
        res = peintre.simulate(ARM, q0, None, 10.0, controller=cls(CIRCLE))
        err = res["task_error"]
        assert err[0] > 0.01 and np.max(err[res.t >= 2.0]) <= 1e-4


def test_two_layer_accepts_any_joint_controller() -> None:
    q0 = _start_on(CIRCLE)
    ctrl = peintre.TaskSpaceTwoLayer(CIRCLE, inner=peintre.PDFeedforward())
    res = peintre.simulate(ARM, q0, None, 10.0, controller=ctrl)
    assert np.max(res["task_error"]) < 5e-3
    # the reference itself follows the circle
    r_ref = peintre.forward_kinematics(ARM, res["q_d"])
    assert np.max(np.linalg.norm(r_ref - res["r_d"], axis=1)) < 1e-6


@given(st.integers(0, 2**31 - 1))
def test_acceleration_resolution_matches_numpy_and_peintre_redundancy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    q, qd = rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 4)
    r_d, rd_d, rdd_d = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
    kp, kd, kn = 100.0, 20.0, 10.0
    J = peintre.jacobian(ARM, q)
    if np.linalg.svd(J, compute_uv=False)[-1] < 1e-3:
        return
    jdqd = peintre.jacobian_dot_qd(ARM, q, qd)
    xdd = rdd_d + kd * (rd_d - J @ qd) + kp * (r_d - peintre.forward_kinematics(ARM, q))
    Jp = np.linalg.pinv(J)
    expect = Jp @ (xdd - jdqd) + (np.eye(4) - Jp @ J) @ (-kn * qd)
    out = np.zeros(4)
    tref = np.stack([r_d, rd_d, rdd_d])[None]
    resolve_acc_k(peintre._kernels.packed(ARM), q, qd, tref, 0, kp, kd, kn, 0.0, np.zeros((2, 4)), np.zeros(2),
                  np.zeros(2), out)
    assert np.allclose(out, expect, rtol=0, atol=1e-9 * (1 + np.abs(expect).max()))
    ref, _ = peintre.PseudoInverse().resolve_acceleration([(J, jdqd, xdd)], qd, null_damping=kn)
    assert np.allclose(out, ref, rtol=0, atol=1e-9 * (1 + np.abs(expect).max()))


# -- saturation and anti-windup (G34) -------------------------------------------------------------
def test_pid_anti_windup_keeps_the_integral_bounded() -> None:
    weak = ARM.replace(tau_max=[20.0, 8.0, 3.0, 1.0])  # too weak to reach the target
    target = np.array([math.pi / 2, 0.0, 0.0, 0.0])
    runs = {}
    for aw in (True, False):
        res = peintre.simulate(weak, np.array([-math.pi / 2, 0, 0, 0]), None, 6.0,
                               controller=peintre.PID(target, anti_windup=aw))
        assert np.all(np.abs(res.tau) <= weak.tau_max)
        assert res.meta["saturated_fraction"] > 0.5
        runs[aw] = res
    z_aw = np.abs(runs[True]["integral"][:, 0])
    z_free = np.abs(runs[False]["integral"][:, 0])
    half = z_aw.shape[0] // 2
    assert z_aw[-1] <= 1.01 * z_aw[:half].max()  # frozen while saturated
    assert z_free[-1] > 1.8 * z_free[half]  # without anti-windup it keeps growing
    # P and PD hold no state: their command depends on the present error only
    pd = peintre.simulate(weak, np.array([-math.pi / 2, 0, 0, 0]), None, 1.0, controller=peintre.PD(target))
    g = peintre.PD(target).resolved_gains(weak)
    np.testing.assert_allclose(pd["tau_cmd"], g.kp * (target - pd.q) - g.kd * pd.qd, atol=1e-9)


# -- gains --------------------------------------------------------------------------------------------
def test_gains_from_frequency_and_inertia() -> None:
    q = np.array([0.3, -0.2, 0.5, 0.1])
    m = np.diagonal(mass_np(ARM, q))
    g = Gains.from_frequency(15.0, 0.7, arm=ARM, q=q)
    np.testing.assert_allclose(g.kp, m * 225.0, rtol=1e-12)
    np.testing.assert_allclose(g.kd, 2 * 0.7 * 15.0 * m, rtol=1e-12)
    np.testing.assert_allclose(g.ki, 0.1 * 15.0 * g.kp, rtol=1e-12)
    eff = joint_inertia(ARM, q, mode="effective")
    np.testing.assert_allclose(eff, 1 / np.diagonal(np.linalg.inv(mass_np(ARM, q))), rtol=1e-12)
    bound = joint_inertia(ARM, q, mode="bound")
    assert np.all(bound <= eff + 1e-15) and np.all(eff <= m + 1e-15) and np.all(bound > 0)
    unit = Gains.from_frequency(10.0, 1.0, inertia="unit")
    assert unit.resized(4).kp.tolist() == [100.0] * 4


def test_report_preset() -> None:
    g = Gains.preset("report")
    assert g.kp.tolist() == [10000.0, 5000.0, 2500.0, 1250.0]
    assert g.kd.tolist() == [500.0, 250.0, 125.0, 62.5]
    assert g.ki.tolist() == g.kp.tolist()
    with pytest.raises(ConfigError, match="4 joints"):
        Gains.preset("report", n=7)
    with pytest.raises(ConfigError, match="report"):
        Gains.preset("nope")


@pytest.mark.parametrize("cls", [peintre.PD, peintre.PID, peintre.PDGravity, peintre.PDFeedforward,
                                 peintre.ComputedTorque])
def test_default_gains_are_stable_at_1khz(cls: type) -> None:
    rng = np.random.default_rng(11)
    for _ in range(2):
        q0, q_d = rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 4)
        res = peintre.simulate(ARM, q0, None, 4.0, controller=cls(q_d))
        assert res.meta["success"]
        assert np.max(np.abs(res.qd[-1])) < 1e-3  # it settles (PD: at its offset, the others at q_d)
        if cls is not peintre.PD:
            assert np.max(np.abs(q_d - res.q[-1])) < 1e-3


def test_controller_model_size_is_checked() -> None:
    with pytest.raises(ConfigError, match="joints"):
        peintre.simulate(ARM, np.zeros(4), None, 0.1,
                         controller=peintre.ComputedTorque(np.zeros(4), model=PlanarArm.from_bars([1.0], [1.0])))
