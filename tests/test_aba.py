"""The articulated-body forward dynamics kernels (peintre._kernels.articulated) against the Cholesky
kernel, Newton-Euler inverse dynamics, M and the energy/FK kernels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from peintre import PlanarArm
from peintre._kernels import (
    energy_k,
    fk_k,
    forward_dynamics_aba_k,
    forward_dynamics_energy_k,
    forward_dynamics_k,
    inverse_dynamics_k,
    mass_k,
    packed,
)


def random_arm(n: int, rng: np.random.Generator) -> PlanarArm:
    """Unequal links, CoM anywhere (even outside the link), massless links, friction, tilted gravity."""
    lengths = rng.uniform(0.2, 1.0, n)
    masses = rng.uniform(0.0, 4.0, n)
    masses[rng.random(n) < 0.15] = 0.0
    return PlanarArm(
        lengths=lengths,
        masses=masses,
        com=lengths * rng.uniform(-0.2, 1.2, n),
        inertia=rng.uniform(0.002, 0.3, n),
        gravity=(rng.uniform(-3, 3), rng.uniform(-12, -5)),
        viscous=rng.uniform(0.0, 2.0, n),
        coulomb=rng.uniform(0.0, 1.0, n),
    )


def random_state(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = rng.uniform(-np.pi, np.pi, n)
    qd = rng.normal(0.0, 3.0, n)
    qd[rng.random(n) < 0.2] = 0.0  # Coulomb friction at sign(0) = 0
    return q, qd, rng.normal(0.0, 5.0, n)


@pytest.mark.parametrize("n", range(1, 13))
def test_aba_equals_cholesky_and_inverts_newton_euler(n: int) -> None:
    rng = np.random.default_rng(1000 + n)
    worst = 0.0
    for _ in range(6):
        arm = random_arm(n, rng)
        P = packed(arm)
        for _ in range(10):
            q, qd, tau = random_state(n, rng)
            chol, aba, back = np.empty(n), np.empty(n), np.empty(n)
            forward_dynamics_k(P, q, qd, tau, np.full((n, n + 1), np.nan), chol)
            forward_dynamics_aba_k(P, q, qd, tau, np.full((n, n + 1), np.nan), aba)
            worst = max(worst, np.max(np.abs(aba - chol)) / np.max(np.abs(chol)))
            inverse_dynamics_k(P, q, qd, aba, back)  # M qdd + C qd + G + tau_f = tau
            assert np.max(np.abs(back - tau)) <= 1e-12 * max(1.0, np.abs(tau).max())
    assert worst <= 1e-12


def test_aba_single_link_closed_form() -> None:
    """One link: (I + m c^2) qdd = tau - b qd - f sign(qd) - G, G = dU/dq = m c (gx sin q - gy cos q)."""
    arm = PlanarArm(lengths=[0.7], masses=[2.0], com=[0.3], inertia=[0.05], gravity=(1.5, -9.0), viscous=[0.4],
                    coulomb=[0.2])
    q, qd, tau = np.array([0.8]), np.array([-1.3]), np.array([2.5])
    out = np.empty(1)
    forward_dynamics_aba_k(packed(arm), q, qd, tau, np.empty((1, 2)), out)
    rhs = 2.5 - 0.4 * -1.3 + 0.2 - 2.0 * 0.3 * (1.5 * np.sin(0.8) - -9.0 * np.cos(0.8))
    assert out[0] == pytest.approx(rhs / (0.05 + 2.0 * 0.09), rel=1e-15)


@given(
    n=st.integers(1, 8),
    seed=st.integers(0, 2**32 - 1),
)
def test_aba_is_the_inverse_of_m_property(n: int, seed: int) -> None:
    """Without gravity, friction and velocity, qdd = M^-1 tau: M @ aba(tau) = tau, linear in tau."""
    rng = np.random.default_rng(seed)
    arm = random_arm(n, rng).replace(gravity=(0.0, 0.0), viscous=np.zeros(n), coulomb=np.zeros(n))
    P = packed(arm)
    q = rng.uniform(-np.pi, np.pi, n)
    zero = np.zeros(n)
    t1, t2 = rng.normal(size=n), rng.normal(size=n)
    M = np.empty((n, n))
    mass_k(P, q, M)
    a1, a2, a12 = np.empty(n), np.empty(n), np.empty(n)
    work = np.empty((n, n + 1))
    forward_dynamics_aba_k(P, q, zero, t1, work, a1)
    forward_dynamics_aba_k(P, q, zero, t2, work, a2)
    forward_dynamics_aba_k(P, q, zero, t1 + 2.0 * t2, work, a12)
    cond = np.linalg.cond(M)
    assert np.max(np.abs(M @ a1 - t1)) <= 1e-13 * cond * np.abs(t1).max()
    assert np.max(np.abs(a12 - (a1 + 2.0 * a2))) <= 1e-13 * cond * (np.abs(a1).max() + np.abs(a2).max())


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7])
def test_fused_tick_kernel_is_bit_for_bit_aba_energy_and_fk(n: int) -> None:
    rng = np.random.default_rng(2000 + n)
    arm = random_arm(n, rng)
    P = packed(arm)
    for _ in range(5):
        q, qd, tau = random_state(n, rng)
        aba, fused = np.empty(n), np.empty(n)
        tip, tip_fused = np.empty(2), np.empty(2)
        forward_dynamics_aba_k(P, q, qd, tau, np.empty((n, n + 1)), aba)
        kin, pot = forward_dynamics_energy_k(P, q, qd, tau, np.empty((n, n + 1)), fused, tip_fused)
        fk_k(P, q, tip)
        assert np.array_equal(fused, aba)
        assert (kin, pot) == energy_k(P, q, qd)
        assert np.array_equal(tip_fused, tip)


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_aba_scratch_shape_and_content_do_not_matter(n: int) -> None:
    """(N, N+1) scratch is enough (the Cholesky kernel's); a wider one or garbage in it gives the same bits."""
    rng = np.random.default_rng(3000 + n)
    P = packed(random_arm(n, rng))
    q, qd, tau = random_state(n, rng)
    ref = np.empty(n)
    forward_dynamics_aba_k(P, q, qd, tau, np.zeros((n, n + 1)), ref)
    for work in (np.full((n, n + 1), np.nan), np.full((n, n + 7), 1e300)):
        out = np.full(n, np.nan)
        forward_dynamics_aba_k(P, q, qd, tau, work, out)
        assert np.array_equal(out, ref)


def test_aba_non_finite_inputs_give_nan() -> None:
    """The simulation's divergence guard relies on NaN coming out of a NaN or inf state."""
    P = packed(PlanarArm.default())
    out = np.empty(4)
    for bad in ("q", "qd", "tau"):
        for value in (np.nan, np.inf):
            x = {"q": np.full(4, 0.1), "qd": np.full(4, 0.2), "tau": np.full(4, 0.3)}
            x[bad][2] = value
            forward_dynamics_aba_k(P, x["q"], x["qd"], x["tau"], np.empty((4, 5)), out)
            assert not np.all(np.isfinite(out)), (bad, value, out)
