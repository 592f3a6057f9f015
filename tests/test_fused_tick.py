"""The fused tick of the compiled closed loop: the computed-torque law and the plant share one angle pass.

At a control tick (zero-order hold, the first RK4 stage) the law's inverse dynamics and the plant's forward
dynamics run at the same state ``(q, qd)``: the loop computes each link's cos/sin once
(``tick_angles_k``) and both read them (``inverse_dynamics_angles_k``, ``aba_from_angles_k``), which gives
the separate kernels' numbers bit for bit. With the plant's own model and no joint saturated, the plant's
first stage is the identity ``qdd = M^-1 (M v + h - h) = v`` (no solve at all); that differs from the
separate solve by its round-off only. Checked here against the same law run as a Python callable, whose
ticks compute everything separately.
"""

from __future__ import annotations

import numpy as np
import pytest

import peintre
from peintre import JointSpline, PlanarArm
from peintre._kernels import energy_k, fk_k, forward_dynamics_aba_k, inverse_dynamics_k, packed
from peintre._kernels.articulated import aba_from_angles_k, tick_angles_k
from peintre._kernels.codes import ControlKind
from peintre._kernels.loop import same_dynamics, shares_angles
from peintre._kernels.planar_dynamics import inverse_dynamics_angles_k
from peintre.control import ComputedTorque

GAINS = (100.0, 20.0)


def general_arm(rng: np.random.Generator, n: int) -> PlanarArm:
    """Offsets, CoM across, rotor inertia, base pose, friction, mixed axis signs: every term of the kernels."""
    return PlanarArm.from_bars(rng.uniform(0.2, 1.0, n), rng.uniform(0.5, 3.0, n)).replace(
        offsets=rng.uniform(-2, 2, n), com_across=rng.uniform(-0.1, 0.1, n), rotor_inertia=rng.uniform(0, 0.2, n),
        base_position=rng.uniform(-1, 1, 2), base_angle=float(rng.uniform(-3, 3)), viscous=rng.uniform(0, 0.3, n),
        coulomb=rng.uniform(0, 0.2, n), axis_sign=rng.choice([-1.0, 1.0], n),
    )


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7])
def test_shared_angle_pass_is_bit_for_bit_the_separate_kernels(n: int) -> None:
    rng = np.random.default_rng(400 + n)
    for _ in range(4):
        arm = general_arm(rng, n)
        other = arm.replace(masses=arm.masses * rng.uniform(0.5, 1.5, n))  # same angles, other dynamics
        P, Pm = packed(arm), packed(other)
        q, qd, v = rng.uniform(-3, 3, n), rng.normal(0, 2, n), rng.normal(0, 5, n)
        qd[0] = 0.0  # Coulomb friction at sign(0) = 0
        work, tip = np.full((n, n + 1), np.nan), np.empty(2)
        kin, pot, om = tick_angles_k(P, q, qd, work, tip)
        tip_ref = np.empty(2)
        fk_k(P, q, tip_ref)
        assert (kin, pot) == energy_k(P, q, qd)
        assert np.array_equal(tip, tip_ref)
        for model in (Pm, P):  # the law's model may differ from the plant where the angles do not
            tau, tau_ref = np.empty(n), np.empty(n)
            inverse_dynamics_angles_k(model, work, qd, v, tau)
            inverse_dynamics_k(model, q, qd, v, tau_ref)
            assert np.array_equal(tau, tau_ref)
        # tau: the plant's own model (the last one)
        qdd, qdd_ref = np.empty(n), np.empty(n)
        aba_from_angles_k(P, qd, tau, work, qdd, om)
        forward_dynamics_aba_k(P, q, qd, tau, np.empty((n, n + 1)), qdd_ref)
        assert np.array_equal(qdd, qdd_ref)
        # the identity the exact-model tick uses: the plant's solve of the law's torque gives back v
        assert np.max(np.abs(qdd - v)) <= 1e-11 * max(1.0, np.abs(v).max(), np.abs(tau).max())


def test_which_ticks_share() -> None:
    arm = PlanarArm.default()
    P = packed(arm)
    none, noisy = np.zeros((0, 8)), np.zeros((3, 8))
    ct, pd = int(ControlKind.CT), int(ControlKind.PD)
    assert shares_angles(ct, P, P, none)
    assert not shares_angles(ct, P, P, noisy)  # the law sees a noisy q: not the plant's angles
    assert not shares_angles(pd, P, P, none)  # no inverse dynamics at the tick
    assert not shares_angles(ct, P, packed(arm.replace(offsets=[0.0, 0.1, 0.0, 0.0])), none)
    assert not shares_angles(ct, P, packed(arm.replace(axis_sign=[1.0, -1.0, 1.0, 1.0])), none)
    heavier = packed(arm.replace(masses=[1.0, 1.0, 1.0, 2.0]))
    assert shares_angles(ct, P, heavier, none) and not same_dynamics(P, heavier)
    assert same_dynamics(P, packed(arm.replace(tau_max=[5.0] * 4)))  # limits are not dynamics


def _separate(arm: PlanarArm, model: PlanarArm, spline: JointSpline):  # noqa: ANN202
    """The computed-torque law as a Python callable: its ticks run every kernel separately."""
    Pm = packed(model)
    kp, kd = GAINS

    def law(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        qr, vr, ar = (a[0] for a in spline.evaluate(np.array([t])))
        v = ar + kp * (qr - q) + kd * (vr - qd)
        tau = np.empty(arm.n)
        inverse_dynamics_k(Pm, q, qd, v, tau)
        return tau

    return law


@pytest.fixture(scope="module")
def spline() -> JointSpline:
    return JointSpline(np.zeros(4), np.array([np.pi / 3, -np.pi / 4, np.pi / 4, np.pi / 2]), 0.5, "quintic")


def _both(arm: PlanarArm, model: PlanarArm, spline: JointSpline, **kw):  # noqa: ANN003, ANN202
    fused = peintre.simulate(arm, np.zeros(4), None, 0.5, controller=ComputedTorque(spline, gains=GAINS, model=model),
                             **kw)
    separate = peintre.simulate(arm, np.zeros(4), None, 0.5, controller=_separate(arm, model, spline), **kw)
    assert fused.meta["engine"] == "compiled" and separate.meta["engine"] == "python"
    return fused, separate


def test_other_model_shares_the_angles_bit_for_bit(spline: JointSpline) -> None:
    arm = PlanarArm.default()
    model = arm.replace(masses=[1.2, 0.9, 1.1, 0.8])  # same angles, other dynamics: the solve runs, shared angles
    fused, separate = _both(arm, model, spline)
    for key in ("q", "qd", "qdd", "tau"):
        assert np.array_equal(fused[key], separate[key]), key
    assert np.array_equal(fused["energy"], separate["energy"])
    assert np.array_equal(fused["r"], separate["r"])


@pytest.mark.parametrize("integrator", ["rk4", "semi-implicit-euler"])
def test_exact_model_first_stage_is_the_law_acceleration(spline: JointSpline, integrator: str) -> None:
    arm = PlanarArm.default()
    fused, separate = _both(arm, arm, spline, integrator=integrator)
    # the plant's acceleration at each tick is exactly the law's v (the identity, no solve) ...
    v = fused["qdd_d"] + GAINS[0] * (fused["q_d"] - fused.q) + GAINS[1] * (fused["qd_d"] - fused.qd)
    assert np.array_equal(fused.qdd, v)
    # ... which the separate solve of the law's torque gives to its round-off, and the runs agree to 1e-12
    scale = max(1.0, np.abs(separate.qdd).max())
    assert 0 < np.max(np.abs(fused.qdd - separate.qdd)) <= 1e-12 * scale
    for key in ("q", "qd"):
        assert np.max(np.abs(fused[key] - separate[key])) <= 1e-12, key
    assert np.max(np.abs(fused.tau - separate.tau)) <= 1e-12 * np.abs(separate.tau).max()


def test_saturated_ticks_solve(spline: JointSpline) -> None:
    arm = PlanarArm.default().replace(tau_max=[40.0, 25.0, 10.0, 5.0])
    fused, separate = _both(arm, arm, spline)
    assert fused.meta["saturated_fraction"] > 0.0
    assert np.array_equal(fused.tau, separate.tau) or np.max(np.abs(fused.tau - separate.tau)) <= 1e-11
    saturated = np.any(np.abs(fused["tau_cmd"]) > arm.tau_max, axis=1)
    assert saturated.any()
    v = fused["qdd_d"] + GAINS[0] * (fused["q_d"] - fused.q) + GAINS[1] * (fused["qd_d"] - fused.qd)
    # where a joint saturates, the plant solves with the clipped torque: not the law's v
    assert np.all(np.max(np.abs(fused.qdd[saturated] - v[saturated]), axis=1) > 1e-6)
    assert np.max(np.abs(fused.q - separate.q)) <= 1e-12


def test_noise_runs_the_separate_tick(spline: JointSpline) -> None:
    arm = PlanarArm.default()
    fused, separate = _both(arm, arm, spline, sensor_noise=1e-4)
    for key in ("q", "qd", "qdd", "tau"):
        assert np.array_equal(fused[key], separate[key]), key


def test_energy_balance_kernel_is_numpy_bit_for_bit() -> None:
    from peintre._kernels.loop import energy_balance_k

    rng = np.random.default_rng(5)
    for n, k in ((1, 2), (4, 300), (7, 1000)):
        E, TAU = rng.normal(0, 50, k + 3), rng.normal(0, 30, (k + 3, n))
        Q = np.cumsum(rng.normal(0, 1e-2, (k + 3, n)), axis=0)
        e, q = E[:k], Q[:k]
        work = np.concatenate([[0.0], np.cumsum(np.sum(TAU[: k - 1] * np.diff(q, axis=0), axis=1))])
        assert energy_balance_k(E, TAU, Q, k) == float(np.max(np.abs(e - e[0] - work)))
    E[1] = np.nan
    assert np.isnan(energy_balance_k(E, TAU, Q, 5))
