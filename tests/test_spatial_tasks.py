"""The spatial tasks (peintre.tasks.frame) and the SO(3) maps: every Jacobian against finite differences of its
value (one helper; rotation rows differenced on SO(3) through scipy's rotation vectors), every ``Jdot qd``
against finite differences of ``J(q + qd h) qd``, the log map against scipy's ``as_rotvec``, and the checks at
the boundary."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import peintre
from fd import directional_fd
from peintre import PlanarArm, frame_pose
from peintre.engine import decide
from peintre.errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError
from peintre.redundancy import JointBand, JointLimits
from peintre.tasks import (
    FrameOrientationTask,
    FramePoseTask,
    FramePositionTask,
    JointTask,
    RelativeFrameTask,
    Slerp,
    so3_exp,
    so3_log,
)

ROBOTS = Path(__file__).parent / "robots"


def _load(name: str, tip: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the hand's fingers are locked (named in a UrdfWarning)
        return peintre.load_robot(ROBOTS / name, tip=tip)


@pytest.fixture(scope="module")
def arm7():
    return _load("arm7_hand.urdf", "arm7_hand_tcp")


@pytest.fixture(scope="module")
def arm6():
    return _load("arm6_tool0.urdf", "tool0")


def _rot(seed: int) -> np.ndarray:
    return Rotation.random(random_state=seed).as_matrix()


# -- the tasks, with which of their rows are rotations (differenced on SO(3)) -------------------------------
def _tasks() -> list[tuple[str, object, list[slice]]]:
    R = _rot(1)
    return [
        ("position-tip", FramePositionTask([0.4, 0.1, 0.5]), []),
        ("position-link5", FramePositionTask([0.4, 0.1, 0.5], frame="arm7_link5"), []),
        ("orientation-tip", FrameOrientationTask(R), [slice(0, 3)]),
        ("orientation-link6", FrameOrientationTask(R, frame="arm7_link6"), [slice(0, 3)]),
        ("pose-tip", FramePoseTask(np.eye(4)), [slice(3, 6)]),
        ("relative-position", RelativeFrameTask(None, relative_to="arm7_link3", position=[0.1, 0.0, 0.3]), []),
        ("relative-rotation", RelativeFrameTask("arm7_hand", relative_to="arm7_link2", rotation=R), [slice(0, 3)]),
        ("relative-pose", RelativeFrameTask(None, relative_to="arm7_link4", position=[0.0, 0.1, 0.2], rotation=R),
         [slice(3, 6)]),
    ]


TASKS = _tasks()


def chart_jacobian_fd(value, q: np.ndarray, rot_rows: list[slice], h: float = 1e-6) -> np.ndarray:
    """The one finite-difference helper of this file: ``(x(q + h e_k) - x(q - h e_k)) / 2h`` column by column,
    where the rows of a rotation (given as rotation vectors ``log R``) are differenced on SO(3):
    ``rotvec(R(q + h e_k) R(q - h e_k)^T) / 2h`` (scipy's maps, independent of peintre's), the world-axes
    angular velocity that ``J_omega`` gives."""
    cols = []
    for k in range(q.shape[-1]):
        e = np.zeros_like(q)
        e[..., k] = h
        xp, xm = np.asarray(value(q + e), float), np.asarray(value(q - e), float)
        col = (xp - xm) / (2 * h)
        for rows in rot_rows:
            Rp = Rotation.from_rotvec(xp[..., rows]).as_matrix()
            Rm = Rotation.from_rotvec(xm[..., rows]).as_matrix()
            col[..., rows] = Rotation.from_matrix(Rp @ np.swapaxes(Rm, -1, -2)).as_rotvec() / (2 * h)
        cols.append(col)
    return np.stack(cols, axis=-1)


def _states(n: int, count: int = 5, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, (count, n)), rng.uniform(-1.0, 1.0, (count, n))


@pytest.mark.parametrize(("name", "task", "rot_rows"), TASKS, ids=[t[0] for t in TASKS])
def test_jacobian_matches_finite_differences_of_the_value(arm7, name, task, rot_rows):
    task.check(arm7)
    q, _ = _states(arm7.n)
    J = task.jacobian(arm7, q)
    assert J.shape == (q.shape[0], task.dim, arm7.n)
    fd = chart_jacobian_fd(lambda x: task.value(arm7, x), q, rot_rows)
    np.testing.assert_allclose(J, fd, atol=1e-7, rtol=0)


@pytest.mark.parametrize(("name", "task", "rot_rows"), TASKS, ids=[t[0] for t in TASKS])
def test_jdot_qd_matches_finite_differences_of_j_qd(arm7, name, task, rot_rows):
    q, qd = _states(arm7.n, seed=3)
    got = task.jacobian_dot_qd(arm7, q, qd)
    assert got.shape == (q.shape[0], task.dim)
    fd = directional_fd(lambda x: np.einsum("...ij,...j->...i", task.jacobian(arm7, x), qd), q, qd)
    np.testing.assert_allclose(got, fd, atol=1e-7, rtol=0)


@pytest.mark.parametrize(("name", "task", "rot_rows"), TASKS, ids=[t[0] for t in TASKS])
def test_one_configuration_gives_the_batched_rows(arm7, name, task, rot_rows):
    q, qd = _states(arm7.n, count=2, seed=5)
    for i in range(2):
        np.testing.assert_allclose(task.jacobian(arm7, q[i]), task.jacobian(arm7, q)[i], atol=1e-14)
        np.testing.assert_allclose(task.jacobian_dot_qd(arm7, q[i], qd[i]), task.jacobian_dot_qd(arm7, q, qd)[i],
                                   atol=1e-14)


def test_the_pose_task_is_the_frame_jacobian_and_its_error_vanishes_at_the_target(arm7):
    q = np.linspace(-0.5, 0.5, arm7.n)
    T = frame_pose(arm7, q)
    task = FramePoseTask(T)
    np.testing.assert_allclose(task.jacobian(arm7, q), peintre.frame_jacobian(arm7, q), atol=0)
    assert np.abs(task.error(arm7, 0.0, q)).max() < 1e-12
    J, v = task.level(arm7, 0.0, q)  # nothing to do: zero velocity asked
    assert J.shape == (6, arm7.n) and np.abs(v).max() < 1e-11


def test_the_orientation_error_is_the_world_rotation_from_r_to_r_d(arm7):
    q = np.full(arm7.n, 0.2)
    R = frame_pose(arm7, q)[:3, :3]
    w = np.array([0.3, -0.2, 0.5])
    Rd = so3_exp(w) @ R  # turn by w about world axes
    e = FrameOrientationTask(Rd).error(arm7, 0.0, q)
    np.testing.assert_allclose(e, w, atol=1e-12)
    # the level: J qd = K e, so a small step along qd turns R towards R_d by dt K e
    task = FrameOrientationTask(Rd, gain=1.0)
    J, v = task.level(arm7, 0.0, q)
    qd = np.linalg.pinv(J) @ v
    dt = 1e-6
    turned = Rotation.from_matrix(frame_pose(arm7, q + dt * qd)[:3, :3] @ R.T).as_rotvec() / dt
    np.testing.assert_allclose(turned, w, atol=1e-5)


def test_the_orientation_error_is_robust_near_a_half_turn(arm7):
    q = np.full(arm7.n, 0.1)
    R = frame_pose(arm7, q)[:3, :3]
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for angle in (math.pi - 1e-9, math.pi - 1e-5, math.pi - 1e-2):
        e = FrameOrientationTask(so3_exp(angle * axis) @ R).error(arm7, 0.0, q)
        np.testing.assert_allclose(e, angle * axis, atol=1e-8)


def test_relative_task_is_the_pose_of_a_in_b(arm7):
    q = np.linspace(0.3, -0.3, arm7.n)
    Ta, Tb = frame_pose(arm7, q), frame_pose(arm7, q, "arm7_link3")
    rel = np.linalg.inv(Tb) @ Ta
    task = RelativeFrameTask(None, relative_to="arm7_link3", position=rel[:3, 3], rotation=rel[:3, :3])
    np.testing.assert_allclose(task.value(arm7, q), np.r_[rel[:3, 3], Rotation.from_matrix(rel[:3, :3]).as_rotvec()],
                               atol=1e-12)
    assert np.abs(task.error(arm7, 0.0, q)).max() < 1e-12
    # joints 4.. do not move link3: only the joints before it change the task through frame B
    J = task.jacobian(arm7, q)
    ja = FramePoseTask(np.eye(4)).jacobian(arm7, q)
    assert np.abs(J[:, 3:]).max() > 0 and np.abs(ja).max() > 0


@pytest.mark.parametrize("seed", [0, 1])
def test_tasks_on_the_six_joint_arm(arm6, seed):
    task = RelativeFrameTask("tool0", relative_to="upper_arm_link", position=[0.0, 0.0, 0.5], rotation=_rot(seed))
    q, qd = _states(arm6.n, count=3, seed=seed)
    np.testing.assert_allclose(task.jacobian(arm6, q),
                               chart_jacobian_fd(lambda x: task.value(arm6, x), q, [slice(3, 6)]), atol=1e-7)
    fd = directional_fd(lambda x: np.einsum("...ij,...j->...i", task.jacobian(arm6, x), qd), q, qd)
    np.testing.assert_allclose(task.jacobian_dot_qd(arm6, q, qd), fd, atol=1e-7)


def test_a_planar_arm_is_taken_as_its_chain_in_the_plane():
    """Chosen: a spatial task on a PlanarArm works (the frame kinematics take it as SpatialArm.from_planar)."""
    arm = PlanarArm.default()
    q = np.array([0.3, 0.5, -0.2, 0.4])
    task = FramePositionTask([1.0, 1.0, 0.0])
    np.testing.assert_allclose(task.value(arm, q)[:2], peintre.forward_kinematics(arm, q), atol=1e-12)
    np.testing.assert_allclose(task.jacobian(arm, q)[:2], peintre.jacobian(arm, q), atol=1e-12)
    with pytest.raises(UnknownNameError, match="link1"):
        FramePositionTask([0, 0, 0], frame="tool0").check(arm)


# -- the joint-space tasks on a spatial arm (they read arm.n and the limits only) ----------------------------
def test_joint_tasks_bands_and_limits_take_a_spatial_arm(arm7):
    q = np.linspace(-0.5, -0.2, arm7.n)
    JointTask(6, 0.5).check(arm7)
    J, v = JointTask(6, 0.5, gain=2.0).level(arm7, 0.0, q)
    assert J.shape == (1, 7) and J[0, 6] == 1.0 and v[0] == pytest.approx(2.0 * (0.5 - q[6]))
    lim = JointLimits.from_arm(arm7)
    lim.check(arm7)
    lev = lim.level(arm7, 0.0, q)
    assert lev.C.shape == (7, 7)
    band = JointBand([0, 3], center=[0.0, -1.5])
    band.check(arm7)
    assert band.level(arm7, 0.0, q).C.shape == (2, 7)
    with pytest.raises(ConfigError):
        JointTask(7, 0.0).check(arm7)


# -- the boundary ---------------------------------------------------------------------------------------------
def test_an_unknown_frame_is_refused_naming_the_known_ones(arm7):
    for task in (FramePoseTask(np.eye(4), frame="flange"),
                 RelativeFrameTask(None, relative_to="nowhere", position=[0, 0, 0])):
        with pytest.raises(UnknownNameError, match="arm7_hand_tcp") as info:
            task.check(arm7)
        assert all(name in str(info.value) for name in arm7.frame_names)


@pytest.mark.parametrize(("make", "error"), [
    (lambda: FramePositionTask([1.0, 2.0]), ShapeError),
    (lambda: FramePositionTask([1.0, np.nan, 0.0]), ShapeError),
    (lambda: FramePositionTask("here"), ArgumentTypeError),
    (lambda: FrameOrientationTask(np.ones((3, 3))), ConfigError),
    (lambda: FrameOrientationTask(np.eye(4)), ShapeError),
    (lambda: FrameOrientationTask(np.diag([1.0, 1.0, -1.0])), ConfigError),  # a reflection
    (lambda: FramePoseTask(np.eye(3)), ShapeError),
    (lambda: FramePoseTask(np.eye(4), frame=3), ArgumentTypeError),
    (lambda: FramePoseTask(np.eye(4), gain=-1.0), ConfigError),
    (lambda: RelativeFrameTask(None, relative_to="arm7_link3"), ConfigError),
    (lambda: RelativeFrameTask(None, relative_to=2, position=[0, 0, 0]), ArgumentTypeError),
])
def test_wrong_targets_are_refused_with_peintres_errors(make, error):
    with pytest.raises(error):
        make()


def test_spatial_tasks_run_in_python_said_by_the_engine_rule():
    task = FramePoseTask(np.eye(4))
    choice = decide("auto", [("task 1", task)], what="this kinematic run")
    assert choice.engine == "python" and "FramePoseTask has no compiled form" in choice.reason
    with pytest.raises(ConfigError, match="FramePoseTask has no compiled form"):
        decide("compiled", [("task 1", task)], what="this kinematic run")


def test_a_path_target_gives_the_reference_and_the_duration(arm7):
    R0, R1 = _rot(2), _rot(3)
    task = FrameOrientationTask(Slerp(R0, R1, 2.0, timing="linear"))
    assert task.duration == 2.0
    x, w, wd = task.reference(np.array([0.0, 1.0]))
    assert x.shape == (2, 3) and np.abs(wd).max() == 0.0
    np.testing.assert_allclose(w[0], Rotation.from_matrix(R1 @ R0.T).as_rotvec() / 2.0, atol=1e-12)
    # the acceleration level: J qdd = wd_d + Kd (w_d - J qd) + Kp e - Jdot qd
    q, qd = np.full(7, 0.2), np.full(7, 0.1)
    J, a, ref = task.acceleration_level(arm7, 0.5, q, qd, kp=4.0, kd=2.0)
    assert J.shape == (3, 7) and a.shape == (3,) and ref.shape == (3,)


# -- the SO(3) maps against scipy ------------------------------------------------------------------------------
_axis = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).filter(lambda v: np.linalg.norm(v) > 1e-3)


@given(_axis, st.floats(0.0, math.pi - 1e-6))
def test_log_matches_scipy_as_rotvec(axis, angle):
    w = angle * np.asarray(axis) / np.linalg.norm(axis)
    R = Rotation.from_rotvec(w).as_matrix()
    np.testing.assert_allclose(so3_log(R), Rotation.from_matrix(R).as_rotvec(), atol=1e-9)
    np.testing.assert_allclose(so3_exp(w), R, atol=1e-12)


@given(_axis, st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3]))
def test_log_near_a_half_turn(axis, gap):
    """Within ``gap`` of pi: the angle and the axis (up to the sign a half turn leaves free) are right."""
    k = np.asarray(axis) / np.linalg.norm(axis)
    R = Rotation.from_rotvec((math.pi - gap) * k).as_matrix()
    w = so3_log(R)
    assert np.linalg.norm(w) == pytest.approx(math.pi - gap, abs=1e-9)
    np.testing.assert_allclose(so3_exp(w), R, atol=1e-9)
    if gap >= 1e-6:  # away from pi exactly the sign is fixed: scipy's
        np.testing.assert_allclose(w, Rotation.from_matrix(R).as_rotvec(), atol=1e-7)


@given(_axis, st.sampled_from([0.0, 1e-14, 1e-10, 1e-7, 1e-5, 1e-4, 2e-4]))
def test_log_and_exp_near_the_identity(axis, angle):
    w = angle * np.asarray(axis) / np.linalg.norm(axis)
    R = Rotation.from_rotvec(w).as_matrix()
    np.testing.assert_allclose(so3_exp(w), R, atol=1e-15)
    np.testing.assert_allclose(so3_log(R), w, atol=1e-15)


def test_log_is_batched():
    ws = Rotation.random(50, random_state=7).as_rotvec()
    np.testing.assert_allclose(so3_log(so3_exp(ws).reshape(5, 10, 3, 3)), ws.reshape(5, 10, 3), atol=1e-10)
    # one matrix at a time (the loop's case, on Python floats) and the batch give the same, near 0 and pi too
    k = np.array([2.0, -1.0, 2.0]) / 3.0
    ws = np.array([a * k for a in (0.0, 1e-9, 1e-5, 0.5, 3.0 - 1e-9, 3.0 + 1e-9, math.pi - 1e-7)])
    Rs = so3_exp(ws)
    np.testing.assert_allclose(so3_log(Rs), [so3_log(R) for R in Rs], atol=1e-15)
    np.testing.assert_allclose(so3_log(Rs), ws, atol=1e-9)


def test_the_acceleration_level_gives_the_frame_acceleration_asked(arm7):
    """``J qdd = ref - Jdot qd`` solved for qdd: the frame's twist then changes at the rate ``ref`` (checked by
    differencing the twist ``J(q(t)) qd(t)`` along ``q(t) = q + qd t + qdd t^2 / 2``)."""
    R0 = frame_pose(arm7, np.zeros(7))[:3, :3]
    task = FramePoseTask(peintre.PosePath(peintre.Line3D((0.3, 0.0, 0.5), (0.4, 0.1, 0.4), 2.0),
                                          Slerp(R0, so3_exp([0.2, 0.1, 0.0]) @ R0, 2.0)))
    q, qd = np.linspace(-0.4, 0.6, 7), np.linspace(0.3, -0.2, 7)
    J, jdqd, ref = task.acceleration_level(arm7, 0.7, q, qd, kp=9.0, kd=6.0)
    qdd = np.linalg.lstsq(J, ref - jdqd, rcond=None)[0]
    h = 1e-5

    def twist(s):
        return task.jacobian(arm7, q + qd * s + 0.5 * qdd * s * s) @ (qd + qdd * s)

    np.testing.assert_allclose((twist(h) - twist(-h)) / (2 * h), ref, atol=1e-7)
