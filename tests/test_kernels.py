"""The compiled kernels (peintre._kernels) against the numpy kinematics and independent formulas."""

from __future__ import annotations

import numpy as np
import pytest

from peintre import (
    PlanarArm,
    com_jacobians,
    com_positions,
    forward_kinematics,
    jacobian,
    jacobian_dot_qd,
)
from peintre._kernels import (
    bias_k,
    cholesky_solve_k,
    coriolis_k,
    energy_k,
    fk_k,
    forward_dynamics_k,
    friction_k,
    gravity_k,
    inverse_dynamics_k,
    jac_k,
    jdot_qd_k,
    mass_k,
    mass_upper_k,
    pack_arm,
    packed,
    rnea_k,
)

NS = (1, 2, 3, 4, 7)


def general_arm(n: int, rng: np.random.Generator) -> PlanarArm:
    """Unequal links, CoM off the middle, friction and a tilted gravity: nothing is symmetric."""
    lengths = rng.uniform(0.2, 1.0, n)
    return PlanarArm(
        lengths=lengths,
        masses=rng.uniform(0.3, 4.0, n),
        com=lengths * rng.uniform(0.15, 0.85, n),
        inertia=rng.uniform(0.005, 0.3, n),
        gravity=(rng.uniform(-3, 3), rng.uniform(-12, -5)),
        viscous=rng.uniform(0.0, 2.0, n),
        coulomb=rng.uniform(0.0, 1.0, n),
    )


def mass_reference(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    """M = sum_i m_i Jc_i^T Jc_i + I_i Jw_i^T Jw_i from the numpy CoM Jacobians."""
    n = arm.n
    jc = com_jacobians(arm, q)
    jw = np.tril(np.ones((n, n)))  # row i: omega_i = sum_{k <= i} qd_k
    return np.einsum("i,iak,iaj->kj", arm.masses, jc, jc) + np.einsum("i,ik,ij->kj", arm.inertia, jw, jw)


@pytest.fixture(params=NS, ids=lambda n: f"N{n}")
def case(request):
    n = request.param
    rng = np.random.default_rng(100 + n)
    arm = general_arm(n, rng)
    q = rng.uniform(-np.pi, np.pi, n)
    qd = rng.normal(0, 2, n)
    qdd = rng.normal(0, 3, n)
    return arm, packed(arm), q, qd, qdd


def test_pack_layout():
    arm = general_arm(3, np.random.default_rng(0))
    P = pack_arm(arm)
    assert P.shape == (14, 3) and P.dtype == np.float64 and P.flags.c_contiguous and not P.flags.writeable
    np.testing.assert_array_equal(P[0], arm.lengths)
    np.testing.assert_array_equal(P[1], arm.masses)
    np.testing.assert_array_equal(P[2], arm.com)
    np.testing.assert_array_equal(P[3], arm.inertia)
    np.testing.assert_array_equal(P[4], arm.viscous)
    np.testing.assert_array_equal(P[5], arm.coulomb)
    np.testing.assert_array_equal(P[6], arm.tau_max)
    np.testing.assert_array_equal(P[7], [*arm.gravity, 0.0])
    one = pack_arm(PlanarArm.from_bars([1.0], [2.0]))
    assert one.shape == (14, 2) and one[7, :2].tolist() == [0.0, -9.81] and one[0, 1] == 0.0


def test_packed_cache_per_instance():
    arm = PlanarArm.default()
    assert packed(arm) is packed(arm)
    other = arm.replace(masses=[1.0, 1.0, 1.0, 1.0])
    assert packed(other) is not packed(arm)
    assert packed(other)[1].tolist() == [1.0, 1.0, 1.0, 1.0]
    assert arm == PlanarArm.default()  # the cache does not change equality
    assert "_peintre_packed" not in repr(arm)


def test_kinematics_kernels(case):
    arm, P, q, qd, _ = case
    r = np.empty(2)
    fk_k(P, q, r)
    np.testing.assert_allclose(r, forward_kinematics(arm, q), rtol=0, atol=1e-14)
    J = np.empty((2, arm.n))
    jac_k(P, q, J)
    np.testing.assert_allclose(J, jacobian(arm, q), rtol=0, atol=1e-14)
    a = np.empty(2)
    jdot_qd_k(P, q, qd, a)
    np.testing.assert_allclose(a, jacobian_dot_qd(arm, q, qd), rtol=0, atol=1e-13)


def test_mass_kernel_vs_com_jacobians(case):
    arm, P, q, _, _ = case
    M = np.full((arm.n, arm.n), np.nan)
    mass_k(P, q, M)
    ref = mass_reference(arm, q)
    assert np.max(np.abs(M - ref)) <= 1e-13 * np.linalg.norm(ref)
    np.testing.assert_array_equal(M, M.T)
    wide = np.full((arm.n, arm.n + 1), np.nan)
    mass_upper_k(P, q, wide)
    iu = np.triu_indices(arm.n)
    np.testing.assert_array_equal(wide[iu], M[iu])


def test_coriolis_kernel_vs_jacobian_formula(case):
    """C = sum_i m_i Jc_i^T Jcdot_i, with Jcdot by a central difference of the numpy Jc along qd."""
    arm, P, q, qd, _ = case
    h = 1e-6
    jc = com_jacobians(arm, q)
    jcdot = (com_jacobians(arm, q + h * qd) - com_jacobians(arm, q - h * qd)) / (2 * h)
    ref = np.einsum("i,iak,iaj->kj", arm.masses, jc, jcdot)
    C = np.full((arm.n, arm.n), np.nan)
    coriolis_k(P, q, qd, C)
    assert np.max(np.abs(C - ref)) <= 1e-7 * max(1.0, np.abs(ref).max())


def test_bias_is_coriolis_plus_gravity(case):
    arm, P, q, qd, qdd = case
    n = arm.n
    C, G, b, b2 = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
    coriolis_k(P, q, qd, C)
    gravity_k(P, q, G)
    bias_k(P, q, qd, b)
    rnea_k(P, q, qd, qdd * np.nan, False, b2)  # qdd ignored
    scale = np.abs(C @ qd).max() + np.abs(G).max()
    assert np.max(np.abs(b - (C @ qd + G))) <= 1e-13 * scale
    np.testing.assert_array_equal(b, b2)


def test_inverse_and_forward_kernels(case):
    arm, P, q, qd, qdd = case
    n = arm.n
    M, C, G, f = np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n)
    mass_k(P, q, M)
    coriolis_k(P, q, qd, C)
    gravity_k(P, q, G)
    friction_k(P, qd, f)
    tau = np.empty(n)
    inverse_dynamics_k(P, q, qd, qdd, tau)
    lagrange = M @ qdd + C @ qd + G + f
    assert np.max(np.abs(tau - lagrange)) <= 1e-12 * np.abs(lagrange).max()
    work, acc = np.full((n, n + 1), np.nan), np.empty(n)
    forward_dynamics_k(P, q, qd, tau, work, acc)
    assert np.max(np.abs(acc - qdd)) <= 1e-10 * max(1.0, np.abs(qdd).max())


def test_energy_kernel(case):
    arm, P, q, qd, _ = case
    n = arm.n
    M = np.empty((n, n))
    mass_k(P, q, M)
    kin, pot = energy_k(P, q, qd)
    assert abs(kin - 0.5 * qd @ M @ qd) <= 1e-13 * kin
    pc = com_positions(arm, q)
    assert abs(pot + np.sum(arm.masses * (pc @ arm.gravity))) <= 1e-13 * np.sum(arm.masses) * 10


def test_friction_kernel_signs():
    arm = PlanarArm.from_bars([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], viscous=[0.5, 0.5, 0.5], coulomb=[2, 2, 2])
    out = np.empty(3)
    friction_k(packed(arm), np.array([1.0, 0.0, -3.0]), out)
    assert out.tolist() == [2.5, 0.0, -3.5]


def test_cholesky_solve_kernel_and_not_spd():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 5))
    A = a @ a.T + 5 * np.eye(5)
    b = rng.normal(size=5)
    work = np.hstack([A, b[:, None]])
    x = np.empty(5)
    assert cholesky_solve_k(work, 5, x)
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-12)
    bad = np.hstack([-np.eye(2), np.ones((2, 1))])
    y = np.empty(2)
    assert not cholesky_solve_k(bad, 2, y)
    assert np.isnan(y).all()


def test_single_state_drivers_refuse_bad_inputs():
    from peintre._kernels import batch

    arm = general_arm(3, np.random.default_rng(20))
    P = packed(arm)
    q = np.array([0.1, 0.2, 0.3])
    out = np.full(3, -1.0)
    assert batch.gravity_one(P, q, out) and np.all(out != -1.0)
    for bad in (np.array([0.1, np.nan, 0.3]), np.array([0.1, 0.2]), np.array([0.1, 0.2, 0.3, 0.4])):
        out[:] = -1.0
        assert not batch.gravity_one(P, bad, out)
        assert not batch.inverse_one(P, q, bad, q, out)
        assert not batch.forward_one(P, q, q, bad, np.empty((3, 4)), out)
        assert np.all(out == -1.0)  # nothing computed
    one = packed(PlanarArm.from_bars([1.0], [1.0]))  # P has a padding column: never the fast path
    assert not batch.gravity_one(one, np.zeros(1), np.empty(1))


def test_batch_drivers_equal_the_kernels_row_by_row():
    from peintre._kernels import batch

    rng = np.random.default_rng(21)
    arm = general_arm(4, rng)
    P = packed(arm)
    Q, QD, X = (rng.normal(size=(6, 4)) for _ in range(3))
    out, ref = np.empty((6, 4)), np.empty(4)
    batch.forward_many(P, Q, QD, X, np.empty((4, 5)), out)
    for b in range(6):
        forward_dynamics_k(P, Q[b], QD[b], X[b], np.empty((4, 5)), ref)
        np.testing.assert_array_equal(out[b], ref)
    mats, m = np.empty((6, 4, 4)), np.empty((4, 4))
    batch.coriolis_many(P, Q, QD, mats)
    for b in range(6):
        coriolis_k(P, Q[b], QD[b], m)
        np.testing.assert_array_equal(mats[b], m)
