"""Dynamics identities (docs/testing.md D) and cross-checks (docs/testing.md E 19, 20) of peintre.dynamics.

Every reference here is independent of the compiled kernels: numpy CoM Jacobians (kinematics.py),
finite differences of the energies, closed forms for the pendulum and the 2R arm, and an in-test
Lagrange closed form written from the CoM Jacobians.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peintre import (
    PlanarArm,
    ShapeError,
    bias_forces,
    com_jacobians,
    com_positions,
    coriolis_matrix,
    forward_dynamics,
    friction_torque,
    gravity_vector,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    mass_matrix_dot,
    potential_energy,
    total_energy,
)

G0 = 9.81


def general_arm(n: int, seed: int, *, friction: bool = False, tilt: bool = False) -> PlanarArm:
    """Unequal links, CoM away from mid-length, non-bar inertias: nothing cancels by symmetry."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 1.0, n)
    kw = {}
    if friction:
        kw.update(viscous=rng.uniform(0.1, 2.0, n), coulomb=rng.uniform(0.1, 1.0, n))
    if tilt:
        kw.update(gravity=(rng.uniform(-4, 4), rng.uniform(-12, -6)))
    return PlanarArm(
        lengths=lengths,
        masses=rng.uniform(0.3, 4.0, n),
        com=lengths * rng.uniform(0.15, 0.85, n),
        inertia=rng.uniform(0.005, 0.3, n),
        **kw,
    )


ARMS = {
    "default": PlanarArm.default(),
    "general4": general_arm(4, 1),
    "general2": general_arm(2, 2),
    "general7-tilted": general_arm(7, 3, tilt=True),
}


@pytest.fixture(params=list(ARMS), ids=list(ARMS))
def arm(request) -> PlanarArm:
    return ARMS[request.param]


def states(arm: PlanarArm, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    n = arm.n
    return (
        rng.uniform(-np.pi, np.pi, (count, n)),
        rng.normal(0.0, 2.0, (count, n)),
        rng.normal(0.0, 5.0, (count, n)),
    )


# -- independent references --------------------------------------------------------------------
def lagrange_reference(arm: PlanarArm, q, qd, qdd):
    """Lagrange closed form from the numpy CoM Jacobians: returns M, C qd, G, tau (no friction).

    ``M = sum m Jc^T Jc + I Jw^T Jw``; ``C qd = sum m Jc^T (Jcdot qd)`` with the CoM centripetal
    acceleration ``Jcdot_i qd = -sum_{j <= i} a_ij omega_j^2 u_j``; ``G = -sum m Jc^T g``.
    """
    n = arm.n
    jc = com_jacobians(arm, q)  # (..., N, 2, N)
    jw = np.tril(np.ones((n, n)))
    M = np.einsum("i,...iak,...iaj->...kj", arm.masses, jc, jc) + np.einsum("i,ik,ij->kj", arm.inertia, jw, jw)
    th = np.cumsum(q, axis=-1)
    om = np.cumsum(qd, axis=-1)
    lever = np.tril(np.broadcast_to(arm.lengths, (n, n)), -1) + np.diag(arm.com)  # a[i, j]
    u = np.stack([np.cos(th), np.sin(th)], axis=-1)  # (..., N, 2)
    acc = -np.einsum("ij,...j,...ja->...ia", lever, om**2, u)  # (..., N links, 2)
    cqd = np.einsum("i,...iak,...ia->...k", arm.masses, jc, acc)
    G = -np.einsum("i,...iak,a->...k", arm.masses, jc, arm.gravity)
    tau = np.einsum("...kj,...j->...k", M, qdd) + cqd + G
    return M, cqd, G, tau


def lagrangian(arm: PlanarArm, q, qd):
    return kinetic_energy(arm, q, qd) - potential_energy(arm, q)


def d_dq(f, q, h):
    """4th-order central difference of the scalar f at q along every axis."""
    out = np.empty(len(q))
    for k in range(len(q)):
        e = np.zeros(len(q))
        e[k] = h
        out[k] = (-f(q + 2 * e) + 8 * f(q + e) - 8 * f(q - e) + f(q - 2 * e)) / (12 * h)
    return out


def rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# -- D 14: M ---------------------------------------------------------------------------------------
def test_mass_matrix_symmetric_spd_and_matches_com_jacobians(arm):
    q, _, _ = states(arm, 10_000)
    M = mass_matrix(arm, q)
    norm = np.linalg.norm(M, axis=(-2, -1))
    assert np.all(np.max(np.abs(M - np.swapaxes(M, -1, -2)), axis=(-2, -1)) <= 1e-14 * norm)
    np.linalg.cholesky(M)  # raises LinAlgError if one is not positive definite
    assert np.linalg.eigvalsh(M)[..., 0].min() > 0
    ref, _, _, _ = lagrange_reference(arm, q, q, q)
    assert np.all(np.max(np.abs(M - ref), axis=(-2, -1)) <= 1e-13 * norm)


def test_mass_matrix_independent_of_q1(arm):
    q, _, _ = states(arm, 2000, seed=1)
    q2 = q.copy()
    q2[:, 0] = np.random.default_rng(9).uniform(-10, 10, len(q))
    M, M2 = mass_matrix(arm, q), mass_matrix(arm, q2)
    assert np.all(np.max(np.abs(M - M2), axis=(-2, -1)) <= 1e-14 * np.linalg.norm(M, axis=(-2, -1)))


# -- D 15: Mdot, C -----------------------------------------------------------------------------------
def test_mass_matrix_dot_matches_finite_difference(arm):
    q, qd, _ = states(arm, 20, seed=2)
    h = 1e-5
    for qi, qdi in zip(q, qd, strict=True):
        fd = (mass_matrix(arm, qi + h * qdi) - mass_matrix(arm, qi - h * qdi)) / (2 * h)
        assert np.max(np.abs(mass_matrix_dot(arm, qi, qdi) - fd)) <= 1e-8 * max(1.0, np.abs(fd).max())


def test_mdot_minus_2c_is_skew(arm):
    q, qd, _ = states(arm, 5000, seed=3)
    S = mass_matrix_dot(arm, q, qd) - 2 * coriolis_matrix(arm, q, qd)
    assert np.max(np.abs(S + np.swapaxes(S, -1, -2))) <= 1e-12 * max(1.0, np.abs(S).max())
    # with a finite-difference Mdot (docs/testing.md: <= 1e-7)
    h = 1e-6
    for qi, qdi in zip(q[:20], qd[:20], strict=True):
        mdot = (mass_matrix(arm, qi + h * qdi) - mass_matrix(arm, qi - h * qdi)) / (2 * h)
        S = mdot - 2 * coriolis_matrix(arm, qi, qdi)
        assert np.max(np.abs(S + S.T)) <= 1e-7


def test_mdot_equals_c_plus_ct(arm):
    q, qd, _ = states(arm, 5000, seed=4)
    C = coriolis_matrix(arm, q, qd)
    mdot = mass_matrix_dot(arm, q, qd)
    assert np.max(np.abs(mdot - C - np.swapaxes(C, -1, -2))) <= 1e-12 * max(1.0, np.abs(mdot).max())


def test_coriolis_is_zero_at_rest_exactly(arm):
    q, _, _ = states(arm, 100, seed=5)
    assert np.all(coriolis_matrix(arm, q, np.zeros(arm.n)) == 0.0)


def test_coriolis_matrix_times_qd_is_the_velocity_product_torque(arm):
    q, qd, _ = states(arm, 2000, seed=6)
    cqd = np.einsum("...ij,...j->...i", coriolis_matrix(arm, q, qd), qd)
    _, ref, _, _ = lagrange_reference(arm, q, qd, qd)
    assert rel(cqd, ref) <= 1e-12
    assert rel(bias_forces(arm, q, qd), ref + gravity_vector(arm, q)) <= 1e-12


# -- D 16: G -------------------------------------------------------------------------------------------
def test_gravity_is_gradient_of_potential(arm):
    q, _, _ = states(arm, 20, seed=7)
    for qi in q:
        fd = d_dq(lambda x: float(potential_energy(arm, x)), qi, 1e-3)
        assert np.max(np.abs(gravity_vector(arm, qi) - fd)) <= 1e-8


def test_gravity_hand_check_horizontal():
    for arm in (PlanarArm.default(), ARMS["general4"], ARMS["general2"]):
        x_c = com_positions(arm, np.zeros(arm.n))[:, 0]
        G = gravity_vector(arm, np.zeros(arm.n))
        assert abs(G[0] - G0 * np.sum(arm.masses * x_c)) <= 1e-12 * G[0]
        x_joint = np.concatenate([[0.0], np.cumsum(arm.lengths)[:-1]])
        moments = [np.sum(arm.masses[k:] * (x_c[k:] - x_joint[k])) for k in range(arm.n)]
        np.testing.assert_allclose(G, G0 * np.array(moments), rtol=1e-12, atol=0)
        up = np.zeros(arm.n)
        up[0] = np.pi / 2
        assert np.max(np.abs(gravity_vector(arm, up))) <= 1e-13 * G[0]  # straight up: balanced


# -- D 17: kinetic energy --------------------------------------------------------------------------------
def test_kinetic_energy_from_link_velocities(arm):
    q, qd, _ = states(arm, 2000, seed=8)
    v = np.einsum("...iak,...k->...ia", com_jacobians(arm, q), qd)  # CoM velocities
    w = np.cumsum(qd, axis=-1)
    links = 0.5 * np.sum(arm.masses * np.sum(v**2, axis=-1) + arm.inertia * w**2, axis=-1)
    quad = 0.5 * np.einsum("...i,...ij,...j->...", qd, mass_matrix(arm, q), qd)
    assert np.max(np.abs(quad - links) / links) <= 1e-12
    assert np.max(np.abs(kinetic_energy(arm, q, qd) - links) / links) <= 1e-12
    pot = -np.sum(arm.masses * (com_positions(arm, q) @ arm.gravity), axis=-1)
    scale = np.sum(arm.masses) * np.linalg.norm(arm.gravity) * arm.reach
    assert np.max(np.abs(potential_energy(arm, q) - pot)) <= 1e-13 * scale
    assert np.max(np.abs(total_energy(arm, q, qd) - links - pot)) <= 1e-13 * (scale + links.max())


# -- D 18: Euler-Lagrange by finite differences of the Lagrangian -------------------------------------------
def test_lagrangian_finite_difference_reproduces_torques(arm):
    """tau = d/dt (dL/dqd) - dL/dq along q(t) = a + b sin(w t + phi), by finite differences of L only.

    L is quadratic in qd, so the central difference in qd is exact up to round-off (step 1); the time
    derivative and dL/dq use 4th-order stencils.
    """
    n = arm.n
    rng = np.random.default_rng(10)
    a, b = rng.uniform(-1, 1, n), rng.uniform(0.2, 1.0, n)
    w, phi = rng.uniform(0.5, 3.0, n), rng.uniform(0, 2 * np.pi, n)

    def traj(t):
        return a + b * np.sin(w * t + phi), b * w * np.cos(w * t + phi), -b * w**2 * np.sin(w * t + phi)

    def momentum(t):
        q, qd, _ = traj(t)
        return d_dq(lambda v: float(lagrangian(arm, q, v)), qd, 1.0)

    dt = 1e-3
    for t in (0.0, 0.37, 1.3):
        q, qd, qdd = traj(t)
        dpdt = (-momentum(t + 2 * dt) + 8 * momentum(t + dt) - 8 * momentum(t - dt) + momentum(t - 2 * dt)) / (12 * dt)
        dldq = d_dq(lambda x, qd=qd: float(lagrangian(arm, x, qd)), q, 1e-3)
        assert rel(dpdt - dldq, inverse_dynamics(arm, q, qd, qdd)) <= 1e-6


# -- E 19, 20: Newton-Euler vs Lagrange, forward vs inverse ---------------------------------------------------
def test_newton_euler_matches_lagrange_closed_form(arm):
    q, qd, qdd = states(arm, 10_000, seed=11)
    _, _, _, ref = lagrange_reference(arm, q, qd, qdd)
    tau = inverse_dynamics(arm, q, qd, qdd)
    err = np.max(np.abs(tau - ref), axis=-1) / np.max(np.abs(ref), axis=-1)
    assert err.max() <= 1e-10


def test_mass_matrix_from_newton_euler_columns(arm):
    q, _, _ = states(arm, 200, seed=12)
    n = arm.n
    zero = np.zeros(n)
    g = inverse_dynamics(arm, q, zero, zero)
    cols = np.stack([inverse_dynamics(arm, q, zero, e) - g for e in np.eye(n)], axis=-1)
    M = mass_matrix(arm, q)
    assert np.all(np.max(np.abs(cols - M), axis=(-2, -1)) <= 1e-12 * np.linalg.norm(M, axis=(-2, -1)))
    np.testing.assert_allclose(g, gravity_vector(arm, q), rtol=0, atol=1e-12 * np.abs(g).max())


@pytest.mark.parametrize("friction", [False, True], ids=["frictionless", "friction"])
def test_inverse_of_forward_dynamics(arm, friction):
    if friction:
        arm = arm.replace(viscous=np.full(arm.n, 0.7), coulomb=np.full(arm.n, 0.3))
    q, qd, tau = states(arm, 10_000, seed=13)
    tau = 10 * tau
    qdd = forward_dynamics(arm, q, qd, tau)
    back = inverse_dynamics(arm, q, qd, qdd)
    assert np.max(np.abs(back - tau) / np.max(np.abs(tau), axis=-1, keepdims=True)) <= 1e-10
    M = mass_matrix(arm, q)
    rhs = tau - bias_forces(arm, q, qd) - friction_torque(arm, qd)
    assert rel(qdd, np.linalg.solve(M, rhs[..., None])[..., 0]) <= 1e-10


# -- closed forms -------------------------------------------------------------------------------------
def test_one_link_pendulum():
    m, l, c, inertia, b, fc = 2.0, 0.9, 0.35, 0.07, 0.4, 0.25
    arm = PlanarArm([l], [m], [c], [inertia], viscous=[b], coulomb=[fc])
    rng = np.random.default_rng(14)
    q, qd, tau = rng.uniform(-4, 4, (50, 1)), rng.normal(0, 3, (50, 1)), rng.normal(0, 5, (50, 1))
    J = inertia + m * c**2
    np.testing.assert_allclose(mass_matrix(arm, q), np.full((50, 1, 1), J), rtol=1e-15)
    np.testing.assert_allclose(gravity_vector(arm, q), m * G0 * c * np.cos(q), rtol=1e-14, atol=1e-14)
    assert np.all(coriolis_matrix(arm, q, qd) == 0.0)
    np.testing.assert_allclose(friction_torque(arm, qd), b * qd + fc * np.sign(qd), rtol=1e-15)
    expected = (tau - m * G0 * c * np.cos(q) - b * qd - fc * np.sign(qd)) / J
    np.testing.assert_allclose(forward_dynamics(arm, q, qd, tau), expected, rtol=1e-12, atol=1e-12)
    kin = 0.5 * J * qd[:, 0] ** 2
    np.testing.assert_allclose(kinetic_energy(arm, q, qd), kin, rtol=1e-14)
    np.testing.assert_allclose(potential_energy(arm, q), m * G0 * c * np.sin(q[:, 0]), rtol=1e-14, atol=1e-14)
    # a single (1,) state goes through the same checks
    assert forward_dynamics(arm, [0.0], [0.0], [0.0]).shape == (1,)
    assert mass_matrix(arm, [0.3]).shape == (1, 1)


def test_two_link_closed_form():
    m1, m2, l1, l2, c1, c2, i1, i2 = 2.0, 1.3, 0.7, 0.5, 0.3, 0.2, 0.09, 0.04
    arm = PlanarArm([l1, l2], [m1, m2], [c1, c2], [i1, i2])
    rng = np.random.default_rng(15)
    for q, qd, qdd in zip(*(rng.normal(0, 2, (20, 2)) for _ in range(3)), strict=True):
        c2q, s2q = np.cos(q[1]), np.sin(q[1])
        M = np.array(
            [
                [i1 + i2 + m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * c2q), i2 + m2 * (c2**2 + l1 * c2 * c2q)],
                [i2 + m2 * (c2**2 + l1 * c2 * c2q), i2 + m2 * c2**2],
            ]
        )
        h = -m2 * l1 * c2 * s2q
        C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
        G = G0 * np.array(
            [(m1 * c1 + m2 * l1) * np.cos(q[0]) + m2 * c2 * np.cos(q[0] + q[1]), m2 * c2 * np.cos(q[0] + q[1])]
        )
        np.testing.assert_allclose(mass_matrix(arm, q), M, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(coriolis_matrix(arm, q, qd), C, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(gravity_vector(arm, q), G, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(inverse_dynamics(arm, q, qd, qdd), M @ qdd + C @ qd + G, rtol=1e-12, atol=1e-12)


# -- friction ---------------------------------------------------------------------------------------------
def test_friction_signs_and_dissipation():
    arm = general_arm(4, 16, friction=True)
    qd = np.array([1.5, -0.2, 0.0, -3.0])
    f = friction_torque(arm, qd)
    np.testing.assert_allclose(f, arm.viscous * qd + arm.coulomb * np.sign(qd), rtol=1e-15)
    assert f[2] == 0.0 and f[0] > 0 and f[1] < 0 and f[3] < 0
    assert np.all(f * qd >= 0)  # friction takes power out of the arm
    q, qdd = np.array([0.3, -0.4, 1.1, 0.2]), np.array([0.5, 1.0, -2.0, 0.1])
    free = arm.replace(viscous=np.zeros(4), coulomb=np.zeros(4))
    np.testing.assert_allclose(
        inverse_dynamics(arm, q, qd, qdd) - inverse_dynamics(free, q, qd, qdd), f, rtol=0, atol=1e-12
    )
    # energy balance without torque or gravity: dT/dt = qd.M qdd + 1/2 qd.Mdot qd = -qd.tau_f < 0
    flat = arm.replace(gravity=(0.0, 0.0))
    rng = np.random.default_rng(18)
    for v in rng.normal(0, 2, (10, 4)):
        qdd_v = forward_dynamics(flat, q, v, np.zeros(4))
        power = v @ mass_matrix(flat, q) @ qdd_v + 0.5 * v @ mass_matrix_dot(flat, q, v) @ v
        loss = v @ friction_torque(flat, v)
        assert loss > 0
        assert abs(power + loss) <= 1e-12 * loss


# -- batches and errors ------------------------------------------------------------------------------------
def test_batch_broadcasting_equals_a_loop():
    arm = ARMS["general4"]
    rng = np.random.default_rng(17)
    q = rng.normal(size=(3, 2, 4))
    qd = rng.normal(size=(2, 4))  # broadcasts against q
    qdd = rng.normal(size=4)
    funcs = {
        "mass_matrix": (lambda *a: mass_matrix(arm, a[0]), (q,)),
        "coriolis_matrix": (lambda *a: coriolis_matrix(arm, *a), (q, qd)),
        "gravity_vector": (lambda *a: gravity_vector(arm, *a), (q,)),
        "bias_forces": (lambda *a: bias_forces(arm, *a), (q, qd)),
        "friction_torque": (lambda *a: friction_torque(arm, *a), (qd,)),
        "inverse_dynamics": (lambda *a: inverse_dynamics(arm, *a), (q, qd, qdd)),
        "forward_dynamics": (lambda *a: forward_dynamics(arm, *a), (q, qd, qdd)),
        "kinetic_energy": (lambda *a: kinetic_energy(arm, *a), (q, qd)),
        "potential_energy": (lambda *a: potential_energy(arm, *a), (q,)),
        "total_energy": (lambda *a: total_energy(arm, *a), (q, qd)),
        "mass_matrix_dot": (lambda *a: mass_matrix_dot(arm, *a), (q, qd)),
    }
    for name, (f, args) in funcs.items():
        batch = f(*args)
        shape = np.broadcast_shapes(*(a.shape[:-1] for a in args))
        for idx in np.ndindex(shape):
            single = f(*(np.broadcast_to(a, (*shape, 4))[idx] for a in args))
            np.testing.assert_allclose(batch[idx], single, rtol=1e-14, atol=1e-15, err_msg=name)
        assert batch.shape[: len(shape)] == shape, name
    # lists, ints and non-contiguous views are accepted
    np.testing.assert_array_equal(mass_matrix(arm, [0, 1, 2, 3]), mass_matrix(arm, np.arange(4.0)))
    wide = np.arange(8.0)[::2]
    np.testing.assert_array_equal(gravity_vector(arm, wide), gravity_vector(arm, wide.copy()))
    assert mass_matrix(arm, np.zeros((0, 4))).shape == (0, 4, 4)
    assert np.ndim(kinetic_energy(arm, np.zeros(4), np.ones(4))) == 0


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda arm: mass_matrix(arm, [0.0, 0.0, 0.0]), r"q: expected shape \(\.\.\., 4\)"),
        (lambda arm: mass_matrix(arm, 0.5), r"q: expected shape"),
        (lambda arm: gravity_vector(arm, [0.0, np.nan, 0.0, 0.0]), r"q: holds a non-finite value"),
        (lambda arm: forward_dynamics(arm, np.zeros(4), [0, 0, np.inf, 0], np.zeros(4)), r"qd: .*non-finite"),
        (lambda arm: forward_dynamics(arm, np.zeros(4), np.zeros(4), [0, 0, 0, np.nan]), r"tau: .*non-finite"),
        (lambda arm: inverse_dynamics(arm, np.zeros(4), np.zeros(4), ["a", 0, 0, 0]), r"qdd: expected an array"),
        (lambda arm: inverse_dynamics(arm, np.zeros((2, 4)), np.zeros((3, 4)), np.zeros(4)), r"do not broadcast"),
        (lambda arm: coriolis_matrix(arm, np.zeros(4), np.zeros(5)), r"qd: expected shape"),
        (lambda arm: friction_torque(arm, [[1, 2], [3, 4]]), r"qd: expected shape"),
        (lambda arm: kinetic_energy(arm, np.zeros((2, 4)), [np.nan] * 4), r"qd: .*non-finite"),
        (lambda arm: mass_matrix_dot(arm, np.zeros(4), np.zeros(3)), r"qd: expected shape"),
    ],
)
def test_bad_inputs_raise_clear_errors(call, match):
    with pytest.raises(ShapeError, match=match):
        call(PlanarArm.default())


def test_arm_must_be_a_planar_arm():
    with pytest.raises(TypeError, match="arm: expected a PlanarArm"):
        mass_matrix({"lengths": [1.0]}, [0.0])
    with pytest.raises(TypeError, match="arm: expected a PlanarArm"):
        forward_dynamics(None, [0.0], [0.0], [0.0])


def test_results_are_fresh_arrays():
    arm = PlanarArm.default()
    q = np.zeros(4)
    a, b = gravity_vector(arm, q), gravity_vector(arm, q)
    assert a is not b and not np.shares_memory(a, b)
    a[:] = 0
    assert np.any(gravity_vector(arm, q) != 0)


# -- property tests over random arms ---------------------------------------------------------------------------
@st.composite
def arm_and_state(draw):
    n = draw(st.integers(1, 7))
    floats = st.floats
    lengths = np.array(draw(st.lists(floats(0.05, 2.0), min_size=n, max_size=n)))
    masses = np.array(draw(st.lists(floats(0.05, 10.0), min_size=n, max_size=n)))
    frac = np.array(draw(st.lists(floats(0.0, 1.0), min_size=n, max_size=n)))
    inertia = masses * lengths**2 * np.array(draw(st.lists(floats(0.01, 0.5), min_size=n, max_size=n)))
    arm = PlanarArm(lengths=lengths, masses=masses, com=frac * lengths, inertia=inertia)
    vec = st.lists(floats(-10.0, 10.0), min_size=n, max_size=n)
    q, qd, tau = (np.array(draw(vec)) for _ in range(3))
    return arm, q, qd, 10 * tau


@settings(max_examples=150, deadline=None)
@given(arm_and_state())
def test_property_mass_matrix_spd(case):
    arm, q, _, _ = case
    M = mass_matrix(arm, q)
    np.testing.assert_array_equal(M, M.T)
    np.linalg.cholesky(M)
    assert np.linalg.eigvalsh(M)[0] > 0


@settings(max_examples=150, deadline=None)
@given(arm_and_state())
def test_property_mdot_minus_2c_skew(case):
    arm, q, qd, _ = case
    S = mass_matrix_dot(arm, q, qd) - 2 * coriolis_matrix(arm, q, qd)
    assert np.max(np.abs(S + S.T)) <= 1e-12 * max(1.0, np.abs(S).max())


@settings(max_examples=150, deadline=None)
@given(arm_and_state())
def test_property_inverse_of_forward(case):
    arm, q, qd, tau = case
    qdd = forward_dynamics(arm, q, qd, tau)
    back = inverse_dynamics(arm, q, qd, qdd)
    M = mass_matrix(arm, q)
    # backward-stable solve: the residual is bounded by cond(M) eps |M qdd| + eps |bias|
    scale = np.abs(tau).max() + np.abs(bias_forces(arm, q, qd)).max() + np.abs(M).max() * np.abs(qdd).max()
    assert np.max(np.abs(back - tau)) <= 1e-10 * scale
