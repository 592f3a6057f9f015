"""Tasks and objectives: values, Jacobians and gradients against finite differences (TESTING B6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from peintre import Circle, PlanarArm, forward_kinematics, jacobian, jacobian_dot_qd, manipulability
from peintre._kernels import objectives as TK
from peintre._kernels import pack_arm
from peintre.errors import ConfigError, ShapeError
from peintre.redundancy import nullspace_projector
from peintre.tasks import (
    CustomObjective,
    EndEffectorTask,
    JointLimitDistance,
    JointRange,
    JointTask,
    Manipulability,
    null_space_velocity,
    wrap_angle,
)

ARM = PlanarArm.default()
LIMITED = ARM.replace(q_min=[-2.0, -1.5, -2.5, -1.0], q_max=[2.5, 1.5, 2.0, 3.0])
RNG = np.random.default_rng(11)
CIRCLE = Circle((0.5, 0.5), 0.5, 10.0)


def fd_gradient(f, q, h=1e-6):
    g = np.zeros_like(q)
    for i in range(q.shape[0]):
        dq = np.zeros_like(q)
        dq[i] = h
        g[i] = (f(q + dq) - f(q - dq)) / (2 * h)
    return g


def fd_jacobian(f, q, h=1e-6):
    cols = []
    for i in range(q.shape[0]):
        dq = np.zeros_like(q)
        dq[i] = h
        cols.append((f(q + dq) - f(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


# -- end-effector task -------------------------------------------------------------------------------
@pytest.mark.parametrize("orientation", [None, 0.7])
def test_end_effector_jacobian_matches_finite_differences(orientation):
    task = EndEffectorTask(CIRCLE, gain=3.0, orientation=orientation)
    for q in RNG.uniform(-np.pi, np.pi, size=(20, 4)):
        J = task.jacobian(ARM, q)
        assert J.shape == (task.dim, 4)
        assert np.abs(J - fd_jacobian(lambda x: task.value(ARM, x), q)).max() <= 1e-8


@pytest.mark.parametrize("orientation", [None, -2.5])
def test_end_effector_level_fast_path_equals_generic(orientation):
    task = EndEffectorTask(CIRCLE, gain=4.0, orientation=orientation)
    for t, q in zip(np.linspace(0, 10, 7), RNG.uniform(-np.pi, np.pi, size=(7, 4)), strict=True):
        J, v = task.level(ARM, t, q)
        r_d, rd_d, _ = task.reference(t)
        e = task.error(ARM, t, q)
        assert np.abs(J - task.jacobian(ARM, q)).max() <= 1e-14
        assert np.abs(v - (rd_d + 4.0 * e)).max() <= 1e-13
        # the generic (batched) path gives the same level
        Jb, vb = EndEffectorTask.__mro__[1].level(task, ARM, t, q[None, :])
        assert np.abs(Jb[0] - J).max() <= 1e-14 and np.abs(vb[0] - v).max() <= 1e-13


def test_end_effector_error_wraps_the_angle_and_reference_shapes():
    task = EndEffectorTask(CIRCLE, orientation=math.pi - 0.1)
    q = np.array([0.0, 0.0, 0.0, -math.pi + 0.1])  # phi = -pi + 0.1: 0.2 rad away the short way
    e = task.error(ARM, 0.0, q)
    assert e[2] == pytest.approx(-0.2, abs=1e-12)
    r, rd, rdd = task.reference(np.zeros(5))
    assert r.shape == rd.shape == rdd.shape == (5, 3)
    assert np.all(r[:, 2] == math.pi - 0.1) and np.all(rd[:, 2] == 0.0)
    assert float(wrap_angle(3 * math.pi)) == pytest.approx(-math.pi)


def test_end_effector_jacobian_dot_qd_and_acceleration_level():
    task = EndEffectorTask(CIRCLE, gain=2.0, orientation=0.3)
    q, qd = np.array([0.2, 0.4, -0.3, 0.5]), np.array([0.3, -0.2, 0.6, 0.1])
    h = 1e-6
    fd = (task.jacobian(ARM, q + h * qd) - task.jacobian(ARM, q - h * qd)) / (2 * h) @ qd
    assert np.abs(task.jacobian_dot_qd(ARM, q, qd) - fd).max() <= 1e-7
    J, jdqd, ref = task.acceleration_level(ARM, 1.3, q, qd, kp=25.0, kd=10.0)
    x_d, xd_d, xdd_d = task.reference(1.3)
    expected = xdd_d + 10.0 * (xd_d - J @ qd) + 25.0 * task.error(ARM, 1.3, q)
    assert np.abs(ref - expected).max() <= 1e-12
    assert np.abs(jdqd[:2] - jacobian_dot_qd(ARM, q, qd)).max() <= 1e-14 and jdqd[2] == 0.0


def test_end_effector_validation():
    with pytest.raises(ConfigError, match="trajectory"):
        EndEffectorTask(object())
    with pytest.raises(ConfigError, match="gain"):
        EndEffectorTask(CIRCLE, gain=-1.0)
    with pytest.raises(ConfigError, match="orientation"):
        EndEffectorTask(CIRCLE, orientation=float("nan"))
    assert EndEffectorTask(CIRCLE).duration == 10.0


def test_compiled_fk_jacobian_matches_kinematics():
    for q in RNG.uniform(-np.pi, np.pi, size=(50, 4)):
        x, J = TK.fk_jac(pack_arm(ARM), q)
        assert np.abs(x - forward_kinematics(ARM, q, orientation=True)).max() <= 1e-14
        assert np.abs(J - jacobian(ARM, q, orientation=True)).max() <= 1e-14


# -- joint task --------------------------------------------------------------------------------------------
def test_joint_task_level_and_jacobian():
    task = JointTask(2, 0.5, gain=3.0)
    q = np.array([0.1, 0.2, -0.4, 0.0])
    J, v = task.level(ARM, 0.0, q)
    assert J.tolist() == [[0.0, 0.0, 1.0, 0.0]]
    assert v == pytest.approx([3.0 * 0.9])
    assert np.abs(task.jacobian(ARM, q) - fd_jacobian(lambda x: task.value(ARM, x), q)).max() <= 1e-9
    J3, jdqd, ref = task.acceleration_level(ARM, 0.0, q, np.array([0, 0, 0.2, 0]), kp=4.0, kd=1.0)
    assert jdqd.tolist() == [0.0] and ref == pytest.approx([1.0 * -0.2 + 4.0 * 0.9])
    assert task.reference(np.zeros(3))[0].shape == (3, 1)
    assert task.jacobian(ARM, np.zeros((5, 4))).shape == (5, 1, 4)


def test_joint_task_validation():
    with pytest.raises(ConfigError, match="joint index"):
        JointTask(-1, 0.0)
    with pytest.raises(ConfigError, match="angle"):
        JointTask(0, float("inf"))
    with pytest.raises(ConfigError, match="out of range"):
        JointTask(4, 0.0).check(ARM)


# -- objectives: analytic gradients against finite differences -------------------------------------------
OBJECTIVES = [
    (JointRange([0, 3], center=[0.1, -0.2], half_width=[0.3, 0.2], gain=0.5), ARM),
    (JointRange([1], gain=1.0), ARM),
    (Manipulability(gain=1.0), ARM),
    (JointLimitDistance(gain=0.1), LIMITED),
]


@pytest.mark.parametrize("obj, arm", OBJECTIVES, ids=lambda x: getattr(x, "label", ""))
def test_objective_gradient_matches_finite_differences(obj, arm):
    lo = np.where(np.isfinite(arm.q_min), arm.q_min + 0.1, -np.pi)
    hi = np.where(np.isfinite(arm.q_max), arm.q_max - 0.1, np.pi)
    for q in RNG.uniform(lo, hi, size=(30, 4)):
        g = obj.gradient(arm, q)
        fd = fd_gradient(lambda x, obj=obj, arm=arm: float(obj.value(arm, x)), q)
        assert np.abs(g - fd).max() <= 1e-6 * max(1.0, np.abs(fd).max())


@pytest.mark.parametrize("obj, arm", OBJECTIVES, ids=lambda x: getattr(x, "label", ""))
def test_each_objective_alone_moves_the_null_space(obj, arm):
    """RTB #499: every secondary objective with its gain > 0 produces non-zero null motion."""
    q = np.array([0.4, 0.9, -0.7, 0.6])
    z = obj.null_velocity(arm, q)
    P = nullspace_projector(jacobian(arm, q))
    assert np.linalg.norm(P @ z) > 1e-3
    assert np.abs(z + obj.gain * obj.gradient(arm, q)).max() <= 1e-15


def test_objectives_broadcast_over_batches():
    qs = RNG.uniform(-2, 2, size=(3, 5, 4))
    for obj, arm in OBJECTIVES:
        g = obj.gradient(arm, qs)
        v = obj.value(arm, qs)
        assert g.shape == (3, 5, 4) and v.shape == (3, 5)
        assert np.abs(g[1, 2] - obj.gradient(arm, qs[1, 2])).max() <= 1e-14


def test_joint_range_closed_form():
    obj = JointRange([0, 3], half_width=math.radians(10.0))
    q = np.array([math.radians(10.0), 1.0, 2.0, -math.radians(20.0)])
    assert float(obj.value(ARM, q)) == pytest.approx(0.5 * (1 + 4))
    a, b = obj.weights(4)
    assert np.allclose(a * q - b, obj.gradient(ARM, q))
    with pytest.raises(ConfigError, match="twice"):
        JointRange([0, 0])
    with pytest.raises(ConfigError, match="half_width"):
        JointRange([0], half_width=0.0)
    with pytest.raises(ConfigError, match="one per chosen joint"):
        JointRange([0, 1], center=[0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="out of range"):
        JointRange([7]).gradient(ARM, np.zeros(4))


def test_manipulability_value_kernel_and_ascent():
    obj = Manipulability()
    for q in RNG.uniform(-np.pi, np.pi, size=(30, 4)):
        assert -float(obj.value(ARM, q)) == pytest.approx(float(manipulability(ARM, q)), abs=1e-12)
        w, g = TK.manipulability_grad(pack_arm(ARM), q)
        assert w == pytest.approx(float(manipulability(ARM, q)), abs=1e-12)
        assert np.abs(-g - obj.gradient(ARM, q)).max() <= 1e-12
    q = np.array([0.2, 0.1, 0.1, 0.1])  # nearly stretched
    step = q + 1e-3 * obj.null_velocity(ARM, q)
    assert float(manipulability(ARM, step)) > float(manipulability(ARM, q))
    w0, g0 = TK.manipulability_grad(pack_arm(ARM), np.zeros(4))
    assert w0 == 0.0 and np.all(g0 == 0.0)


def test_joint_limit_distance_kernel_and_validation():
    obj = JointLimitDistance()
    for q in RNG.uniform(-0.9, 1.4, size=(20, 4)):
        g = np.empty(LIMITED.n)
        TK.limit_barrier_grad_k(q, LIMITED.q_min, LIMITED.q_max, g)
        assert np.abs(g - obj.gradient(LIMITED, q)).max() <= 1e-12
    mid = (LIMITED.q_min + LIMITED.q_max) / 2
    assert float(obj.value(LIMITED, mid)) == pytest.approx(4.0)
    assert np.abs(obj.gradient(LIMITED, mid)).max() <= 1e-12
    with pytest.raises(ConfigError, match="no finite joint limits"):
        obj.check(ARM)
    partial = ARM.replace(q_min=[-1.0, -np.inf, -np.inf, -np.inf], q_max=[1.0, np.inf, np.inf, np.inf])
    g = obj.gradient(partial, np.array([0.5, 0.3, 0.3, 0.3]))
    assert g[0] > 0 and np.all(g[1:] == 0.0)


def test_custom_objective_and_sum():
    obj = CustomObjective(lambda arm, q: q - 1.0, value=lambda arm, q: 0.5 * float(np.sum((q - 1.0) ** 2)), gain=2.0)
    q = np.array([0.0, 1.0, 2.0, 3.0])
    assert obj.null_velocity(ARM, q).tolist() == [2.0, 0.0, -2.0, -4.0]
    assert float(obj.value(ARM, q)) == pytest.approx(3.0)
    both = null_space_velocity(ARM, q, [obj, JointRange([0], half_width=1.0, gain=1.0)])
    assert both.tolist() == [2.0, 0.0, -2.0, -4.0]  # q1 = 0 is the centre of the band
    with pytest.raises(ConfigError, match="shape"):
        CustomObjective(lambda arm, q: np.zeros(3)).gradient(ARM, q)
    with pytest.raises(ConfigError, match="no value"):
        CustomObjective(lambda arm, q: q).value(ARM, q)
    with pytest.raises(ConfigError, match="callable"):
        CustomObjective("grad")
    with pytest.raises(ShapeError):
        obj.gradient(ARM, [1.0, 2.0])
