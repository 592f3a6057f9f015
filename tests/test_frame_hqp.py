"""The torque-level hierarchy of a spatial arm (peintre.control.FrameHQP): it is the one-layer law while no limit
binds, the applied torque never leaves the limits while the task gives way, the speed limits hold, the
per-level statuses are recorded in the Result, and wrong inputs are refused by name.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.control import FrameHQP, FrameOneLayer
from peintre.control.state import ControlState
from peintre.errors import ArgumentTypeError, ConfigError, UnknownNameError
from peintre.redundancy.hierarchy import LevelStatus
from peintre.tasks import EndEffectorTask, FramePoseTask, FramePositionTask, so3_exp

ROBOTS = Path(__file__).parent / "robots"
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
REASON = "FrameHQP has no compiled form (the compiled task-space laws are planar)"


@pytest.fixture(scope="module")
def arm7():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fingers locked at zero (off the chain)
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def _target(arm7) -> np.ndarray:
    T1 = peintre.frame_pose(arm7, Q0)
    T1[:3, :3] = so3_exp(np.array([0.0, 0.0, 0.3])) @ T1[:3, :3]
    T1[:3, 3] += [0.05, 0.05, -0.05]
    return T1


def test_without_a_binding_limit_it_is_the_one_layer_law(arm7):
    task = FramePoseTask(_target(arm7))
    hqp = FrameHQP(task, model=arm7, dt=1e-3, tau_max=1e6, joint_limits=False, kp=150.0, kd=25.0, k_null=7.0)
    one = FrameOneLayer(task, kp=150.0, kd=25.0, k_null=7.0)  # checked against Pinocchio in test_frame_space.py
    state = ControlState.start(arm7, np.zeros((3, arm7.n)))
    rng = np.random.default_rng(5)
    for k in range(10):
        q, qd = Q0 + rng.uniform(-0.5, 0.5, 7), rng.uniform(-1.0, 1.0, 7)
        t = 1e-3 * (k + 1)
        a, b = hqp(t, q, qd), one.torque(t, q, qd, state)
        assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()
    # torque limits and task SOLVED; the posture (N rows) gives way in the task's range
    names = {tuple(LevelStatus(c).name for c in s) for s in hqp.session.statuses}
    assert names == {("SOLVED", "SOLVED", "INFEASIBLE")}


def test_the_torque_stays_within_the_limits_while_the_task_gives_way(arm7):
    task = FramePoseTask(_target(arm7))
    lim = np.array([4.0, 87.0, 5.0, 87.0, 12.0, 12.0, 12.0])  # below the one-layer law's peak on joints 1 and 3
    free = peintre.simulate(arm7, Q0, None, 0.3, controller=FrameOneLayer(task))
    assert np.any(np.abs(free.tau) > 1.5 * lim)  # measured peaks 9.3 and 11.2 N m on joints 1 and 3
    ctrl = FrameHQP(task, model=arm7, dt=1e-3, tau_max=lim)
    res = peintre.simulate(arm7, Q0, None, 1.5, controller=ctrl)
    assert res.meta["engine"] == "python" and res.meta["engine_reason"] == REASON
    assert np.all(np.abs(res.tau) <= lim * (1.0 + 1e-9))
    assert np.abs(res.tau[:50, [0, 2]]).max() > 0.999 * 4.0  # the limits bind at the start
    d = res.meta["hqp"]
    assert d["hqp_levels"] == ["torque limits", "joint limits", "task", "posture"]
    assert d["hqp_status_fractions"]["level1_solved_fraction"] == 1.0  # the torque box is always met
    assert 20 <= d["task_give_way_ticks"] <= 200 and d["task_slack_max"] > 0.1  # measured 57 ticks, 2.7
    assert res["task_slack"].shape == (res.n_samples,) and res["task_slack"][-1] < 1e-9
    found = [f for f in res.meta["findings"] if f["kind"] == "hierarchy"]
    assert len(found) == 1 and found[0]["time"] == 0.0
    # once the limits let go, the task converges (to the floor the file's Coulomb friction leaves)
    assert res["task_error"][-1] < 1e-3 and res["orientation_error"][-1] < 5e-3


def test_the_file_effort_and_speed_limits_hold(arm7):
    T1 = peintre.frame_pose(arm7, Q0)
    task = FramePositionTask(T1[:3, 3] + [0.0, 0.25, 0.0])
    free = peintre.simulate(arm7, Q0, None, 1.0, controller=FrameOneLayer(task, kp=400.0, kd=40.0))
    assert np.abs(free.qd[:, 0]).max() > 2.0 * arm7.qd_max[0]  # measured 5.0 rad/s, the file's limit 2.175
    ctrl = FrameHQP(task, model=arm7, dt=1e-3, kp=400.0, kd=40.0)
    res = peintre.simulate(arm7, Q0, None, 1.0, controller=ctrl)
    assert np.all(np.abs(res.tau) <= arm7.tau_max * (1.0 + 1e-9))  # the file's efforts: 87 and 12 N m
    # the speed bound holds at the control ticks; within a period the held torque overshoots it by 0.1 %
    assert np.abs(res.qd / arm7.qd_max).max() < 1.005
    assert res["task_error"][-1] < 1e-6  # the redundancy takes the task around the speed limit


def test_wrong_inputs_are_refused_by_name(arm7):
    pose = FramePoseTask(np.eye(4))
    with pytest.raises(ConfigError, match="planar task") as err:
        FrameHQP(EndEffectorTask(peintre.Circle()), model=arm7, dt=1e-3)
    assert err.value.key == "task"
    with pytest.raises(UnknownNameError, match="arm7_hand_tcp"):
        FrameHQP(FramePoseTask(np.eye(4), frame="flange"), model=arm7, dt=1e-3)
    with pytest.raises(ArgumentTypeError) as err:
        FrameHQP(pose, model=peintre.PlanarArm.default(), dt=1e-3)
    assert err.value.key == "model"
    for kw, key in (({"dt": 0.0}, "dt"), ({"tau_max": -1.0}, "tau_max"), ({"posture": [0.0]}, "posture")):
        with pytest.raises(ConfigError) as err:
            FrameHQP(pose, model=arm7, **{"dt": 1e-3, **kw})
        assert err.value.key == key
    with pytest.raises(ConfigError, match="compiled engine cannot run"):
        peintre.simulate(arm7, Q0, None, 0.01, controller=FrameHQP(pose, model=arm7, dt=1e-3), engine="compiled")


def test_a_period_that_differs_from_the_run_is_reported(arm7):
    ctrl = FrameHQP(FramePoseTask(peintre.frame_pose(arm7, Q0)), model=arm7, dt=1e-3)
    res = peintre.simulate(arm7, Q0, None, 0.02, controller=ctrl, control_dt=2e-3)
    found = [f for f in res.meta["findings"] if f["kind"] == "hierarchy"]
    assert len(found) == 1 and "differs from the run's control period 0.002 s" in found[0]["message"]
    assert res["task_slack"].shape == (res.n_samples,)
