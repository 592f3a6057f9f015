"""Task-space control of a spatial arm with orientation (peintre.control.frame_space): the one-layer law against
the same equation written with Pinocchio's dynamics and frame kinematics, closed-loop behaviour (a pose target,
a vertical circle with the orientation held, the two-layer scheme), the engine rule and the refusals.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.control import FrameOneLayer, FrameTwoLayer, TaskSpaceOneLayer
from peintre.control.state import ControlState
from peintre.errors import ArgumentTypeError, ConfigError, UnknownNameError
from peintre.tasks import (
    Circle3D,
    EndEffectorTask,
    FrameOrientationTask,
    FramePoseTask,
    FramePositionTask,
    HeldOrientation,
    PosePath,
    Slerp,
    so3_exp,
)

ROBOTS = Path(__file__).parent / "robots"
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])


def rel(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(np.asarray(ours) - theirs).max() / max(np.abs(theirs).max(), 1e-300))


@pytest.fixture(scope="module")
def arm7():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fingers locked at zero (off the chain)
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is not installed")


def _pin_model(pin, arm):
    full = pin.buildModelFromXML((ROBOTS / "arm7_hand.urdf").read_text())
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in arm.joint_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert list(model.names[1:]) == list(arm.joint_names) and model.nq == arm.n
    return model


def _pose_path(T0: np.ndarray) -> PosePath:
    """A moving pose: a circle about a point near the tip and a turn of 0.4 rad, both with their accelerations."""
    circle = Circle3D(T0[:3, 3] - [0.0, 0.0, 0.1], 0.1, 2.0, normal=(1.0, 0.0, 0.0))
    R1 = so3_exp(np.array([0.2, -0.3, 0.1])) @ T0[:3, :3]
    return PosePath(circle, Slerp(T0[:3, :3], R1, 2.0))


def _reference_torque(pin, model, data, task, kind, t, q, qd, kp, kd, kn, lam, arm):
    """``M v + nle + tau_f`` with ``v`` of the law, every term from Pinocchio (LOCAL_WORLD_ALIGNED)."""
    fid = model.getFrameId("arm7_hand_tcp")
    lwa = pin.LOCAL_WORLD_ALIGNED
    pin.forwardKinematics(model, data, q, qd, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    J = pin.getFrameJacobian(model, data, fid, lwa)
    jdqd = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
    oMf = data.oMf[fid]
    pos, rot = task.position, task.orientation
    p_d, v_d, a_d = (np.asarray(x)[0] for x in pos.evaluate(np.array([t])))
    R_d, w_d, wd_d = (np.asarray(x)[0] for x in rot.evaluate(np.array([t])))
    e = np.concatenate([p_d - oMf.translation, pin.log3(R_d @ oMf.rotation.T)])
    xd, xdd = np.concatenate([v_d, w_d]), np.concatenate([a_d, wd_d])
    rows = {"pose": slice(0, 6), "position": slice(0, 3), "orientation": slice(3, 6)}[kind]
    J, jdqd, e, xd, xdd = J[rows], jdqd[rows], e[rows], xd[rows], xdd[rows]
    a = xdd + kd * (xd - J @ qd) + kp * e - jdqd
    Jp = np.linalg.pinv(J) if lam == 0 else J.T @ np.linalg.inv(J @ J.T + lam**2 * np.eye(J.shape[0]))
    v = Jp @ a + (np.eye(arm.n) - Jp @ J) @ (-kn * qd)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    fric = arm.viscous * qd + arm.coulomb * np.sign(qd)
    return M @ v + pin.nonLinearEffects(model, data, q, qd) + fric


@pytest.mark.parametrize("kind", ["pose", "position", "orientation"])
@pytest.mark.parametrize("lam", [0.0, 0.05])
def test_one_layer_torque_is_the_law_written_with_pinocchio(arm7, pin, kind, lam):
    model = _pin_model(pin, arm7)
    data = model.createData()
    path = _pose_path(peintre.frame_pose(arm7, Q0))
    task = {"pose": FramePoseTask(path), "position": FramePositionTask(path.position),
            "orientation": FrameOrientationTask(path.orientation)}[kind]
    ref_task = FramePoseTask(path)  # the reference reads the paths through Pinocchio's frames
    ctrl = FrameOneLayer(task, kp=150.0, kd=25.0, k_null=7.0, damping=lam)
    state = ControlState.start(arm7, np.zeros((3, arm7.n)))
    rng = np.random.default_rng(23)
    worst = 0.0
    for _ in range(10):
        q = Q0 + rng.uniform(-0.5, 0.5, arm7.n)
        qd = rng.uniform(-1.0, 1.0, arm7.n)
        t = float(rng.uniform(0.0, 2.0))
        ours = ctrl.torque(t, q, qd, state)
        theirs = _reference_torque(pin, model, data, ref_task, kind, t, q, qd, 150.0, 25.0, 7.0, lam, arm7)
        worst = max(worst, rel(ours, theirs))
    assert worst < 1e-9, worst


def test_a_reachable_pose_target_converges(arm7):
    T0 = peintre.frame_pose(arm7, Q0)
    T1 = T0.copy()
    T1[:3, :3] = so3_exp(np.array([0.0, 0.0, 0.3])) @ T0[:3, :3]
    T1[:3, 3] += [0.05, 0.05, -0.05]  # 8.7 cm and 0.3 rad away
    res = peintre.simulate(arm7, Q0, None, 1.5, controller=FrameOneLayer(FramePoseTask(T1)))
    assert res.meta["engine"] == "python"
    assert res.meta["engine_reason"] == "FrameOneLayer has no compiled form (the compiled task-space laws are planar)"
    assert res["r_d"].shape == (res.n_samples, 3) and np.allclose(res["r_d"], T1[:3, 3])
    assert res["task_error"][0] == pytest.approx(np.linalg.norm([0.05, 0.05, 0.05]))
    assert res["orientation_error"][0] == pytest.approx(0.3)
    # the Coulomb friction of the file, compensated at the control ticks only, leaves a floor (measured 4e-4 m,
    # 3e-3 rad); without it the error falls as e'' + 20 e' + 100 e = 0 (below 1e-5 at 1.5 s)
    assert res["task_error"][-1] < 1e-3 and res["orientation_error"][-1] < 5e-3
    smooth = arm7.replace(coulomb=np.zeros(arm7.n))
    res = peintre.simulate(smooth, Q0, None, 1.5, controller=FrameOneLayer(FramePoseTask(T1)))
    assert res["task_error"][-1] < 1e-5 and res["orientation_error"][-1] < 1e-5


def _circle_task(arm7):
    T0 = peintre.frame_pose(arm7, Q0)
    circle = Circle3D(T0[:3, 3] - [0.0, 0.0, 0.1], 0.1, 4.0, normal=(1.0, 0.0, 0.0))  # in the plane x = 0.49 m
    return FramePoseTask(PosePath(circle, HeldOrientation(T0[:3, :3])))


@pytest.mark.parametrize("cls", [FrameOneLayer, FrameTwoLayer])
def test_a_vertical_circle_is_tracked_with_the_orientation_held(arm7, cls):
    task = _circle_task(arm7)
    assert abs(np.asarray(task.position.evaluate(np.array([0.0]))[0])[0, 0] - 0.485) < 1e-3  # in front of the arm
    res = peintre.simulate(arm7, Q0, None, 4.0, controller=cls(task, kp=400.0, kd=40.0))
    assert res.meta["engine_reason"] == f"{cls.__name__} has no compiled form (the compiled task-space laws are planar)"
    after = res.t >= 0.5  # past the start: the arm starts at rest, the circle at 0.157 m/s
    # measured: 2.9 mm at the start (both); after 0.5 s 6.9e-5 m (one layer), 1.1e-4 m (two layers); orientation
    # 5.6e-3 rad (one layer: the wrist's Coulomb friction at the velocity reversals), 6.4e-4 rad (two layers)
    assert res["task_error"].max() < 4e-3 and res["orientation_error"].max() < 1e-2
    assert res["task_error"][after].max() < 3e-4 and res["task_error"][-1] < 1e-5
    assert np.allclose(res["r_d"], np.asarray(task.position.evaluate(res.t)[0]))
    if cls is FrameTwoLayer:
        assert "tracking_error" in res.series and res["q_d"].shape == res.q.shape


def test_the_two_layer_reference_tracks_the_task_kinematically(arm7):
    task = _circle_task(arm7)
    ctrl = FrameTwoLayer(task, kp=400.0, kd=40.0)
    times = np.arange(2001) * 1e-3
    ref = ctrl.reference(arm7, times, Q0)
    err = task.error(arm7, times, ref[:, 0])
    # its error obeys e'' + 40 e' + 400 e = 0 from e(0) = 0, e'(0) = v_d(0) (the circle starts at 0.157 m/s, the
    # reference at rest): e(t) = v_d(0) t exp(-20 t) exactly (2.9 mm at t = 50 ms), here to RK4's error
    v0 = np.asarray(task.position.evaluate(np.array([0.0]))[1])[0]
    closed = v0 * (times * np.exp(-20.0 * times))[:, None]
    assert np.abs(err[:, :3] - closed).max() < 1e-7 * np.abs(closed).max() + 1e-9
    assert np.abs(err[:, 3:]).max() < 1e-9  # the orientation held
    # qd_d is the derivative of q_d (the RK4 integral), to the step's order
    fd = np.gradient(ref[:, 0], 1e-3, axis=0)
    assert np.abs(fd[1:-1] - ref[1:-1, 1]).max() < 1e-3


def test_a_model_that_differs_from_the_plant(arm7):
    heavy = arm7.replace(masses=arm7.masses * 1.2)
    T1 = peintre.frame_pose(arm7, Q0)
    T1[:3, 3] += [0.0, 0.05, 0.0]
    exact = peintre.simulate(arm7, Q0, None, 1.0, controller=FrameOneLayer(FramePositionTask(T1[:3, 3])))
    wrong = peintre.simulate(arm7, Q0, None, 1.0, controller=FrameOneLayer(FramePositionTask(T1[:3, 3]), model=heavy))
    assert wrong["task_error"][-1] > 10 * exact["task_error"][-1]  # a 20 % mass error leaves a gravity offset
    assert wrong["task_error"][-1] < 0.02


def test_torque_limits_are_applied_by_the_loop(arm7):
    T1 = peintre.frame_pose(arm7, Q0)
    T1[:3, 3] += [0.05, 0.05, -0.05]
    lim = np.array([4.0, 87.0, 5.0, 87.0, 12.0, 12.0, 12.0])
    res = peintre.simulate(arm7, Q0, None, 0.3, controller=FrameOneLayer(FramePoseTask(T1), tau_max=lim))
    assert np.all(np.abs(res.tau) <= lim) and res.meta["saturated_fraction"] > 0


def test_wrong_inputs_are_refused_by_name(arm7):
    with pytest.raises(ConfigError, match="EndEffectorTask is a planar task") as err:
        FrameOneLayer(EndEffectorTask(peintre.Circle()))
    assert err.value.key == "task"
    with pytest.raises(ConfigError) as err:
        FrameTwoLayer("tip")
    assert err.value.key == "task"
    with pytest.raises(UnknownNameError, match="arm7_hand_tcp"):  # the known frames are named
        peintre.simulate(arm7, Q0, None, 0.01, controller=FrameOneLayer(FramePoseTask(np.eye(4), frame="flange")))
    with pytest.raises(ConfigError) as err:
        peintre.simulate(arm7, Q0, None, 0.01, controller=TaskSpaceOneLayer(peintre.Circle()))
    assert err.value.key == "controller"
    with pytest.raises(ArgumentTypeError) as err:
        peintre.simulate(peintre.PlanarArm.default(), np.zeros(4), None, 0.01,
                         controller=FrameOneLayer(FramePositionTask([1.0, 0.0, 0.0])))
    assert err.value.key == "arm"
    with pytest.raises(ConfigError, match="compiled engine cannot run") as err:
        peintre.simulate(arm7, Q0, None, 0.01, controller=FrameOneLayer(FramePoseTask(np.eye(4))), engine="compiled")
    assert "FrameOneLayer has no compiled form" in str(err.value)
    with pytest.raises(ConfigError, match="^kd: expected a non-negative"):
        FrameOneLayer(FramePoseTask(np.eye(4)), kd=-1.0)
    with pytest.raises(ArgumentTypeError) as err:
        FrameTwoLayer(FramePoseTask(np.eye(4)), inner=lambda t, q, qd: q)
    assert err.value.key == "inner"
