"""Kinematics against independent truths: known poses, transform products, finite differences.

Thresholds from docs/testing.md part A.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fd import directional_fd, jacobian_fd, max_abs_diff, second_time_derivative_fd, time_derivative_fd
from peintre.description import load_robot
from peintre.errors import ShapeError
from peintre.kinematics import (
    com_jacobians,
    com_positions,
    forward_kinematics,
    jacobian,
    jacobian_dot,
    jacobian_dot_qd,
    joint_positions,
    link_transforms,
    manipulability,
    singular_values,
)
from peintre.model import PlanarArm

ARM = PlanarArm.default()
EPS = np.finfo(float).eps


def random_q(n: int, size: int | tuple[int, ...], seed: int = 0) -> np.ndarray:
    shape = (size,) if isinstance(size, int) else size
    return np.random.default_rng(seed).uniform(-math.pi, math.pi, shape + (n,))


def general_arm() -> PlanarArm:
    """Unequal links, CoM off the middle, arbitrary inertias: no accidental symmetry."""
    return PlanarArm(
        lengths=[0.7, 0.45, 0.33, 0.21, 0.12],
        masses=[3.1, 2.2, 1.3, 0.9, 0.4],
        com=[0.31, 0.19, 0.2, 0.05, 0.09],
        inertia=[0.11, 0.05, 0.02, 0.004, 0.001],
    )


ARMS = [ARM, general_arm(), load_robot("planar-7r"), PlanarArm.from_bars([1.3], [2.0])]
ARM_IDS = ["default", "general5", "planar7", "one-link"]


def product_of_transforms(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    """Tip pose as the product T01 T12 ... of link_transforms, batched."""
    T = link_transforms(arm, q)
    P = T[..., 0, :, :]
    for i in range(1, arm.n + 1):
        P = P @ T[..., i, :, :]
    return P


# -- A1: forward kinematics -------------------------------------------------------------------
def test_known_pose_stretched_along_x_is_exact():
    r = forward_kinematics(ARM, [0.0, 0.0, 0.0, 0.0])
    # Exactly (sum L, 0): in floating point 0.8 + 0.6 + 0.4 + 0.2 is 2 - 2.2e-16, one ulp under 2.
    assert r[0] == ARM.lengths.sum() and r[1] == 0.0
    assert abs(r[0] - 2.0) <= 2 * EPS


def test_known_pose_straight_up():
    r = forward_kinematics(ARM, [math.pi / 2, 0.0, 0.0, 0.0])
    assert r[1] == ARM.lengths.sum()  # sin(pi/2) == 1.0 exactly
    # cos(pi/2) = 6.1e-17 in floating point, so x is sum(L) * 6.1e-17, a rounding of 0 (1.2e-16).
    assert abs(r[0]) <= 4 * EPS * ARM.reach


def test_known_pose_two_link_closed_form():
    arm = PlanarArm.from_bars([0.9, 0.4], [1.0, 1.0])
    q1, q2 = 0.7, -1.9
    expected = [0.9 * math.cos(q1) + 0.4 * math.cos(q1 + q2), 0.9 * math.sin(q1) + 0.4 * math.sin(q1 + q2)]
    assert max_abs_diff(forward_kinematics(arm, [q1, q2]), expected) <= 1e-15


def test_orientation_is_sum_of_angles():
    q = random_q(4, 100, seed=1)
    r3 = forward_kinematics(ARM, q, orientation=True)
    assert r3.shape == (100, 3)
    assert np.array_equal(r3[:, :2], forward_kinematics(ARM, q))
    assert max_abs_diff(r3[:, 2], q.sum(-1)) <= 1e-15


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_fk_equals_product_of_link_transforms_1000_random_q(arm):
    q = random_q(arm.n, 1000, seed=2)
    P = product_of_transforms(arm, q)
    assert max_abs_diff(P[:, :2, 3], forward_kinematics(arm, q)) <= 1e-12
    # the rotation part is Rot_z(q1 + ... + qN)
    phi = q.sum(-1)
    assert max_abs_diff(P[:, 0, 0], np.cos(phi)) <= 1e-12
    assert max_abs_diff(P[:, 1, 0], np.sin(phi)) <= 1e-12
    assert np.array_equal(P[:, 2, :], np.broadcast_to([0.0, 0.0, 1.0, 0.0], (1000, 4)))


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_joint_positions_are_partial_products(arm):
    q = random_q(arm.n, 50, seed=3)
    T = link_transforms(arm, q)
    pts = joint_positions(arm, q)
    assert pts.shape == (50, arm.n + 1, 2)
    P = np.broadcast_to(np.eye(4), (50, 4, 4))
    for i in range(arm.n + 1):
        P = P @ T[:, i]
        assert max_abs_diff(pts[:, i], P[:, :2, 3]) <= 1e-12
    assert np.array_equal(pts[:, -1], forward_kinematics(arm, q))
    # consecutive joints are one link length apart
    seg = np.linalg.norm(np.diff(pts, axis=1), axis=-1)
    assert max_abs_diff(seg, np.broadcast_to(arm.lengths, seg.shape)) <= 1e-12


def test_com_positions_on_the_links():
    arm = general_arm()
    q = random_q(arm.n, 50, seed=4)
    pts, com = joint_positions(arm, q), com_positions(arm, q)
    u = (pts[:, 1:] - pts[:, :-1]) / arm.lengths[:, None]
    assert max_abs_diff(com, pts[:, :-1] + arm.com[:, None] * u) <= 1e-12


# -- A2: Jacobian -----------------------------------------------------------------------------
@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_jacobian_matches_central_difference(arm):
    q = random_q(arm.n, 200, seed=5)
    J = jacobian(arm, q)
    Jfd = jacobian_fd(lambda x: forward_kinematics(arm, x), q, h=1e-6)
    assert J.shape == (200, 2, arm.n)
    assert max_abs_diff(J, Jfd) <= 1e-8


def test_orientation_row_is_exactly_ones():
    q = random_q(4, 100, seed=6)
    J3 = jacobian(ARM, q, orientation=True)
    assert J3.shape == (100, 3, 4)
    assert np.array_equal(J3[:, 2], np.ones((100, 4)))
    assert np.array_equal(J3[:, :2], jacobian(ARM, q))
    Jfd = jacobian_fd(lambda x: forward_kinematics(ARM, x, orientation=True), q)
    assert max_abs_diff(J3, Jfd) <= 1e-8


def test_jacobian_last_column_is_the_last_link_rotated():
    arm = general_arm()
    q = random_q(arm.n, 20, seed=7)
    th = q.sum(-1)
    col = jacobian(arm, q)[:, :, -1]
    assert max_abs_diff(col, arm.lengths[-1] * np.stack([-np.sin(th), np.cos(th)], -1)) <= 1e-15


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_com_jacobians_match_central_difference(arm):
    q = random_q(arm.n, 100, seed=8)
    Jc = com_jacobians(arm, q)
    Jfd = jacobian_fd(lambda x: com_positions(arm, x), q)
    assert Jc.shape == (100, arm.n, 2, arm.n)
    assert max_abs_diff(Jc, Jfd) <= 1e-8
    # link i does not depend on the joints after it
    for i in range(arm.n):
        assert np.all(Jc[:, i, :, i + 1 :] == 0.0)


# -- A3: Jdot -------------------------------------------------------------------------------
@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_jacobian_dot_matches_directional_difference(arm):
    q = random_q(arm.n, 200, seed=9)
    qd = np.random.default_rng(10).uniform(-2.0, 2.0, q.shape)
    Jd = jacobian_dot(arm, q, qd)
    Jd_fd = directional_fd(lambda x: jacobian(arm, x), q, qd, h=1e-6)
    assert max_abs_diff(Jd, Jd_fd) <= 1e-7
    Jd3 = jacobian_dot(arm, q, qd, orientation=True)
    assert np.array_equal(Jd3[:, :2], Jd) and np.array_equal(Jd3[:, 2], np.zeros(q.shape))


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_jacobian_dot_qd_is_the_product(arm):
    q = random_q(arm.n, 200, seed=11)
    qd = np.random.default_rng(12).uniform(-3.0, 3.0, q.shape)
    prod = np.einsum("...ij,...j->...i", jacobian_dot(arm, q, qd), qd)
    scale = arm.reach * 9.0 * arm.n**2  # |l| |thetadot|^2
    assert max_abs_diff(jacobian_dot_qd(arm, q, qd), prod) <= 1e-14 * scale


def test_jacobian_dot_qd_is_tip_acceleration_at_constant_joint_speed():
    """Along q(t) = q0 + t qd (qdd = 0) the tip acceleration is exactly Jdot qd."""
    arm = general_arm()
    rng = np.random.default_rng(13)
    q0, qd = rng.uniform(-math.pi, math.pi, (20, arm.n)), rng.uniform(-1.5, 1.5, (20, arm.n))
    acc_fd = second_time_derivative_fd(lambda t: forward_kinematics(arm, q0 + t * qd), 0.0)
    # second difference at h = 1e-4: rounding ~ eps |r| / h^2 = 2e-8
    assert max_abs_diff(acc_fd, jacobian_dot_qd(arm, q0, qd)) <= 1e-6


def test_fk_second_derivative_along_a_trajectory():
    """rddot = J qdd + Jdot qd along q(t) = q0 + a sin(w t): FK differentiated twice in time."""
    arm = ARM
    rng = np.random.default_rng(14)
    q0, a, w = rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 4), rng.uniform(0.5, 2.0, 4)
    t = np.linspace(0.1, 5.0, 40)

    def q_of(t):
        return q0 + a * np.sin(w * t[..., None])

    qd = a * w * np.cos(w * t[:, None])
    qdd = -a * w**2 * np.sin(w * t[:, None])
    r = q_of(t)
    acc = np.einsum("...ij,...j->...i", jacobian(arm, r), qdd) + jacobian_dot_qd(arm, r, qd)
    acc_fd = second_time_derivative_fd(lambda s: forward_kinematics(arm, q_of(s)), t)
    assert max_abs_diff(acc, acc_fd) <= 1e-6
    # and, more tightly, the time derivative of the analytic tip velocity J qd
    vel = lambda s: np.einsum(  # noqa: E731
        "...ij,...j->...i", jacobian(arm, q_of(s)), a * w * np.cos(w * s[..., None])
    )
    assert max_abs_diff(acc, time_derivative_fd(vel, t)) <= 1e-7


# -- A4: singularities -------------------------------------------------------------------------
@pytest.mark.parametrize("theta", [0.0, 0.4, -1.3, math.pi / 2, 2.9])
def test_stretched_arm_is_singular(theta):
    q = [theta, 0.0, 0.0, 0.0]
    assert float(manipulability(ARM, q)) <= 1e-12
    sv = singular_values(ARM, q)
    assert sv[-1] <= 1e-12 and sv[0] > 1.0
    assert np.linalg.matrix_rank(jacobian(ARM, q)) == 1


def test_folded_back_arm_is_singular():
    q = [0.3, math.pi, 0.0, 0.0]  # links 2-4 folded back along link 1: all collinear
    assert float(manipulability(ARM, q)) <= 1e-12
    assert np.linalg.matrix_rank(jacobian(ARM, q)) == 1


def test_generic_pose_has_full_rank_and_manipulability_is_sqrt_det():
    q = random_q(4, 100, seed=15)
    J = jacobian(ARM, q)
    w = manipulability(ARM, q)
    assert max_abs_diff(w, np.sqrt(np.linalg.det(J @ np.swapaxes(J, -1, -2)))) <= 1e-12
    assert np.all(np.linalg.matrix_rank(J) == 2)
    sv = singular_values(ARM, q)
    assert np.all(sv[:, 0] >= sv[:, 1]) and np.all(sv[:, 1] > 0)
    w3 = manipulability(ARM, q, orientation=True)
    J3 = jacobian(ARM, q, orientation=True)
    assert max_abs_diff(w3, np.sqrt(np.linalg.det(J3 @ np.swapaxes(J3, -1, -2)))) <= 1e-12


# -- broadcasting ----------------------------------------------------------------------------
FUNCS_Q = {
    "forward_kinematics": lambda arm, q: forward_kinematics(arm, q),
    "forward_kinematics_orient": lambda arm, q: forward_kinematics(arm, q, orientation=True),
    "joint_positions": joint_positions,
    "com_positions": com_positions,
    "link_transforms": link_transforms,
    "jacobian": lambda arm, q: jacobian(arm, q, orientation=True),
    "com_jacobians": com_jacobians,
    "manipulability": manipulability,
    "singular_values": singular_values,
}


@pytest.mark.parametrize("name", FUNCS_Q)
def test_batch_shape_equals_a_loop(name):
    f = FUNCS_Q[name]
    q = random_q(4, (3, 5), seed=16)
    batched = f(ARM, q)
    single = f(ARM, q[0, 0])
    assert batched.shape == (3, 5) + single.shape
    for idx in np.ndindex(3, 5):
        assert max_abs_diff(batched[idx], f(ARM, q[idx])) <= 1e-15


@pytest.mark.parametrize("f", [jacobian_dot, jacobian_dot_qd], ids=["jacobian_dot", "jacobian_dot_qd"])
def test_q_qd_batches_broadcast_like_a_loop(f):
    q = random_q(4, (3, 5), seed=17)
    qd = random_q(4, 5, seed=18)  # (5, 4) broadcasts against (3, 5, 4)
    out = f(ARM, q, qd)
    assert out.shape[:2] == (3, 5)
    for i, j in np.ndindex(3, 5):
        assert max_abs_diff(out[i, j], f(ARM, q[i, j], qd[j])) <= 1e-15
    single_qd = f(ARM, q, qd[0])  # one qd for the whole batch
    assert max_abs_diff(single_qd[2, 4], f(ARM, q[2, 4], qd[0])) <= 1e-15


def test_lists_and_int_arrays_are_accepted():
    assert np.array_equal(forward_kinematics(ARM, [0, 1, 0, 0]), forward_kinematics(ARM, [0.0, 1.0, 0.0, 0.0]))
    assert np.array_equal(jacobian(ARM, np.array([0, 1, 0, 0])), jacobian(ARM, [0.0, 1.0, 0.0, 0.0]))
    assert forward_kinematics(ARM, np.zeros((0, 4))).shape == (0, 2)


# -- bad inputs --------------------------------------------------------------------------------
ALL_Q_FUNCS = [*FUNCS_Q.values()]


@pytest.mark.parametrize("f", ALL_Q_FUNCS, ids=list(FUNCS_Q))
@pytest.mark.parametrize(
    "bad, words",
    [
        ([0.0, 0.0, 0.0], ["q", "(..., 4)", "(3,)"]),
        (np.zeros((10, 5)), ["q", "(..., 4)", "(10, 5)"]),
        (0, ["q", "(..., 4)", "()"]),
        (1.5, ["q", "(..., 4)"]),
        ([0.0, float("nan"), 0.0, 0.0], ["q", "non-finite", "nan", "(1,)"]),
        ([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, float("inf"), 0.0]], ["q", "non-finite", "inf", "(1, 2)"]),
        (["a", "b", "c", "d"], ["q", "expected an array of numbers"]),
        ([[0.0, 0.0], [0.0]], ["q"]),
        (None, ["q"]),
    ],
    ids=["short", "wide-batch", "int-scalar", "float-scalar", "nan", "inf", "strings", "ragged", "none"],
)
def test_bad_q_raises_shape_error(f, bad, words):
    with pytest.raises(ShapeError) as exc:
        f(ARM, bad)
    assert isinstance(exc.value, ValueError)  # callers catching ValueError still work
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("f", [jacobian_dot, jacobian_dot_qd], ids=["jacobian_dot", "jacobian_dot_qd"])
def test_bad_qd_and_non_broadcasting_batches(f):
    with pytest.raises(ShapeError, match=r"qd: expected shape \(\.\.\., 4\).*\(3,\)"):
        f(ARM, [0.0] * 4, [0.0] * 3)
    with pytest.raises(ShapeError, match=r"qd: holds a non-finite value .*nan.* at index \(2,\)"):
        f(ARM, [0.0] * 4, [0.0, 0.0, float("nan"), 0.0])
    with pytest.raises(ShapeError, match=r"batch shapes do not broadcast: q \(3, 4\), qd \(5, 4\)"):
        f(ARM, np.zeros((3, 4)), np.zeros((5, 4)))


# -- property tests on random arms -----------------------------------------------------------
@st.composite
def arms_and_q(draw):
    n = draw(st.integers(1, 8))
    floats = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731
    lengths = draw(st.lists(floats(0.05, 1.0), min_size=n, max_size=n))
    masses = draw(st.lists(floats(0.0, 5.0), min_size=n, max_size=n))
    coms = [draw(floats(0.0, 1.0)) * l for l in lengths]
    q = draw(st.lists(floats(-math.pi, math.pi), min_size=n, max_size=n))
    qd = draw(st.lists(floats(-3.0, 3.0), min_size=n, max_size=n))
    arm = PlanarArm.from_bars(lengths, masses).replace(com=np.array(coms))
    return arm, np.array(q), np.array(qd)


@settings(max_examples=60, deadline=None)
@given(arms_and_q())
def test_property_jacobians_match_finite_differences(data):
    arm, q, qd = data
    assert max_abs_diff(jacobian(arm, q), jacobian_fd(lambda x: forward_kinematics(arm, x), q)) <= 1e-8
    assert max_abs_diff(com_jacobians(arm, q), jacobian_fd(lambda x: com_positions(arm, x), q)) <= 1e-8
    assert max_abs_diff(jacobian_dot(arm, q, qd), directional_fd(lambda x: jacobian(arm, x), q, qd)) <= 1e-7


@settings(max_examples=60, deadline=None)
@given(arms_and_q())
def test_property_fk_is_product_of_link_transforms(data):
    arm, q, _ = data
    P = product_of_transforms(arm, q)
    assert max_abs_diff(P[:2, 3], forward_kinematics(arm, q)) <= 1e-12
    assert np.linalg.norm(forward_kinematics(arm, q)) <= arm.reach * (1 + 1e-12)


def test_fifty_link_arm():
    arm = PlanarArm.from_bars(np.full(50, 0.04), np.full(50, 0.1))
    q = random_q(50, 5, seed=19) * 0.2
    assert max_abs_diff(product_of_transforms(arm, q)[:, :2, 3], forward_kinematics(arm, q)) <= 1e-12
    assert max_abs_diff(jacobian(arm, q), jacobian_fd(lambda x: forward_kinematics(arm, x), q)) <= 1e-8
    assert forward_kinematics(arm, np.zeros(50))[0] == pytest.approx(2.0, abs=1e-14)
