"""simulate_kinematic on a spatial arm (the Panda-like arm7_hand): behaviour as tests. A reachable pose is
reached, a circle in a vertical plane is tracked with the orientation held, strict priority keeps the higher
levels, the HQP keeps joint limits while a lower level gives way, and every resolver runs; spatial arms and
tasks run in the Python engine, said by the engine rule, and the compiled engine asked explicitly is refused by
name."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre import frame_pose, simulate_kinematic
from peintre.errors import ArgumentTypeError, ConfigError, Infeasible
from peintre.redundancy import (
    HierarchicalQP,
    Inverse,
    JointBand,
    JointLimits,
    NullSpaceProjection,
    PseudoInverse,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
)
from peintre.simulation.clik import SPATIAL_REASON
from peintre.tasks import (
    Circle3D,
    EndEffectorTask,
    FrameOrientationTask,
    FramePoseTask,
    FramePositionTask,
    HeldOrientation,
    JointRange,
    JointTask,
    Manipulability,
    PosePath,
    RelativeFrameTask,
    Slerp,
    so3_exp,
    so3_log,
)

ROBOTS = Path(__file__).parent / "robots"
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])  # a comfortable Panda-like posture, the hand down


@pytest.fixture(scope="module")
def arm():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the hand's fingers are locked (named in a UrdfWarning)
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def _run(arm, tasks, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_kinematic(arm, tasks, Q0, **kw)


def test_a_reachable_pose_is_reached_and_the_error_falls(arm):
    target = frame_pose(arm, Q0 + np.array([0.3, 0.2, -0.2, 0.3, 0.2, -0.2, 0.3]))
    res = _run(arm, FramePoseTask(target, gain=5.0), duration=5.0, dt=1e-2)
    pos, rot = res["task_error"], res["orientation_error"]
    assert pos[0] > 0.05 and rot[0] > 0.2  # 0.10 m and 0.33 rad away at the start
    # the pseudo-inverse makes both parts decay as e' = -K e (the log map's Jacobian keeps e as it is)
    assert np.all(np.diff(pos) < 0) and np.all(np.diff(rot) < 0)
    assert pos[-1] < 1e-6 and rot[-1] < 1e-6  # measured: 1.4e-12 m, 4.6e-12 rad after 5 s at K = 5
    T = frame_pose(arm, res.q[-1])
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-6
    assert np.linalg.norm(so3_log(target[:3, :3] @ T[:3, :3].T)) < 1e-6
    assert res["r"].shape == (501, 3) and res["r_d"].shape == (501, 3)
    np.testing.assert_allclose(res["r"], frame_pose(arm, res.q)[:, :3, 3], atol=0)
    np.testing.assert_allclose(res["r_d"][-1], target[:3, 3], atol=1e-12)
    assert res.meta["engine"] == "python" and SPATIAL_REASON in res.meta["engine_reason"]
    assert "FramePoseTask has no compiled form" in res.meta["engine_reason"]
    assert res.meta["success"] and not res.meta["warnings"]


def test_a_circle_in_a_vertical_plane_is_tracked_with_the_orientation_held(arm):
    T0 = frame_pose(arm, Q0)
    p0 = T0[:3, 3]  # 0.49 m in front of the base, 0.49 m high
    circle = Circle3D(p0 - np.array([0.0, 0.0, 0.1]), 0.1, 5.0, normal=(1.0, 0.0, 0.0))  # the plane x = p0_x
    np.testing.assert_allclose(circle.evaluate(0.0)[0], p0, atol=1e-15)  # it starts at the tip
    task = FramePoseTask(PosePath(circle, HeldOrientation(T0[:3, :3])), gain=10.0)
    res = _run(arm, task, dt=5e-3)  # the duration: the path's, 5 s
    assert res.n_samples == 1001
    # measured: 1.1e-10 m and 7.6e-12 rad at most (the feedforward makes the error the integrator's only)
    assert res["task_error"].max() < 1e-6 and res["orientation_error"].max() < 1e-6
    r = res["r"]
    np.testing.assert_allclose(r[:, 0], p0[0], atol=1e-6)  # in the plane
    np.testing.assert_allclose(np.linalg.norm(r - circle.center, axis=-1), 0.1, atol=1e-6)
    assert r[:, 2].max() - r[:, 2].min() == pytest.approx(0.2, abs=1e-4)  # a whole turn, up and down


def test_an_orientation_path_is_followed(arm):
    R0 = frame_pose(arm, Q0)[:3, :3]
    R1 = so3_exp([0.0, 0.4, 0.3]) @ R0
    res = _run(arm, [FrameOrientationTask(Slerp(R0, R1, 2.0), gain=10.0),
                     FramePositionTask(frame_pose(arm, Q0)[:3, 3], gain=10.0)], dt=1e-2)
    assert res["orientation_error"].max() < 1e-5 and res["task_error"].max() < 1e-5
    Tend = frame_pose(arm, res.q[-1])
    assert np.linalg.norm(so3_log(R1 @ Tend[:3, :3].T)) < 1e-5


def test_strict_priority_keeps_the_higher_levels_when_levels_conflict(arm):
    p0 = frame_pose(arm, Q0)[:3, 3]
    R0 = frame_pose(arm, Q0)[:3, :3]
    elbow = frame_pose(arm, Q0 + [0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0], "arm7_link4")[:3, 3]  # on its own sphere
    tip = FramePositionTask(p0 + [0.05, 0.05, -0.05], gain=5.0)  # 3 rows
    hand = FrameOrientationTask(R0, gain=5.0)  # 3 rows: one degree of freedom left
    arm4 = FramePositionTask(elbow, frame="arm7_link4", gain=5.0)  # 3 rows: it cannot be met as well
    res = _run(arm, [tip, hand, arm4], duration=4.0, dt=1e-2)
    assert res.meta["method"] == "priority"
    # measured: 1.8e-10 m, 2e-16 rad; the elbow from 0.130 m to 0.078 m
    assert res["task_error"][-1] < 1e-6 and res["orientation_error"][-1] < 1e-6
    assert res["level3_error"][-1] > 0.05  # the lowest level gives way
    assert res["level3_error"][-1] < res["level3_error"][0]  # ... but gets what the redundancy allows
    # the elbow first: now it is met, and the hand (lowest) gives way
    res = _run(arm, [arm4, tip, hand], duration=4.0, dt=1e-2)
    assert res["level1_error"][-1] < 1e-6 and res["task_error"][-1] < 1e-6
    assert res["orientation_error"][-1] > 1e-2


def test_the_hqp_keeps_joint_limits_while_a_lower_level_gives_way(arm):
    lo, hi = Q0 - 0.1, Q0 + 0.1  # a narrow box around Q0 (inside the arm's own limits)
    qd_max = np.full(arm.n, 0.5)
    limits = JointLimits(lo, hi, qd_max=qd_max, n=arm.n)
    target = frame_pose(arm, Q0)[:3, 3] + [0.0, 0.3, 0.0]  # beyond what the box allows
    res = _run(arm, [limits, FramePositionTask(target, gain=5.0)], duration=3.0, dt=1e-2, resolver=HierarchicalQP())
    assert res.meta["method"] == "hqp"
    assert np.all(res.q >= lo - 1e-9) and np.all(res.q <= hi + 1e-9)
    assert np.abs(res.qd).max() <= 0.5 + 1e-9
    assert np.isclose(res.q, hi, atol=1e-9).any() or np.isclose(res.q, lo, atol=1e-9).any()  # a limit is met
    assert res["task_error"][-1] > 0.1 and res["task_error"][-1] < res["task_error"][0]
    # a band on two joints at the first level, the pose below it
    band = JointBand([0, 2], center=[0.0, 0.0], half_width=0.05)
    res = _run(arm, [band, FramePositionTask(target, gain=5.0)], duration=3.0, dt=1e-2, resolver=HierarchicalQP())
    assert np.abs(res.q[:, [0, 2]]).max() <= 0.05 + 1e-9


def test_the_algorithmic_singularity_of_task_augmentation_is_detected(arm):
    p0 = frame_pose(arm, Q0)[:3, 3]
    tasks = [FramePositionTask(p0 + [0.05, 0.0, 0.0], gain=5.0), FramePositionTask(p0 - [0.05, 0.0, 0.0], gain=5.0)]
    res = _run(arm, tasks, duration=1.0, dt=1e-2, resolver=TaskAugmentation())
    assert any("algorithmic singularity" in w for w in res.meta["warnings"])
    assert res["task_error"][-1] == pytest.approx(0.05, abs=1e-3)  # damped least squares splits the difference


@pytest.mark.parametrize("resolver", [PseudoInverse(Inverse.dls(0.01)), NullSpaceProjection(), TaskPriority(),
                                      SingularityRobustPriority(), TaskAugmentation()],
                         ids=["dls", "nullspace", "priority", "sr-priority", "augmented"])
def test_every_resolver_reaches_a_pose(arm, resolver):
    target = frame_pose(arm, Q0 + 0.2)
    tasks = [FramePoseTask(target, gain=5.0)]
    if resolver.name in ("priority", "sr-priority", "augmented"):
        tasks = [FramePositionTask(target[:3, 3], gain=5.0), FrameOrientationTask(target[:3, :3], gain=5.0)]
    objectives = [JointRange([2], half_width=0.5, gain=1.0)] if resolver.name == "nullspace" else []
    res = _run(arm, tasks, duration=4.0, dt=1e-2, resolver=resolver, objectives=objectives)
    assert res["task_error"][-1] < 1e-6 and res["orientation_error"][-1] < 1e-6


def test_a_relative_frame_task_and_a_joint_task_run(arm):
    Ta, Tb = frame_pose(arm, Q0 + 0.1), frame_pose(arm, Q0 + 0.1, "arm7_link2")
    rel = np.linalg.inv(Tb) @ Ta
    task = RelativeFrameTask(None, relative_to="arm7_link2", position=rel[:3, 3], rotation=rel[:3, :3], gain=5.0)
    res = _run(arm, [task, JointTask(0, 0.3, gain=5.0)], duration=4.0, dt=1e-2)
    assert res["level1_error"][-1] < 1e-6 and res["level2_error"][-1] < 1e-6  # joint 0 moves the pair as a whole
    assert "task_error" not in res.series  # no tip task in the world: the tip's r is recorded alone
    assert res["r"].shape == (401, 3)


def test_the_compiled_engine_asked_explicitly_is_refused_by_name(arm):
    with pytest.raises(ConfigError, match="compiled engine cannot run") as info:
        _run(arm, FramePoseTask(frame_pose(arm, Q0)), duration=0.1, engine="compiled")
    assert "SpatialArm" in str(info.value) and "FramePoseTask has no compiled form" in str(info.value)
    # joint-space tasks alone have compiled forms, but the arm is spatial: Python, said so
    with pytest.raises(ConfigError, match="SpatialArm runs in the Python engine"):
        _run(arm, JointTask(0, 0.2), duration=0.1, engine="compiled")
    res = _run(arm, JointTask(0, 0.2), duration=0.1)
    assert res.meta["engine"] == "python" and res.meta["engine_reason"] == SPATIAL_REASON
    assert any("task 1 JointTask: compiled" in p for p in res.meta["engine_parts"])


def test_planar_objects_are_refused_on_a_spatial_arm_by_name(arm):
    with pytest.raises(ArgumentTypeError, match="EndEffectorTask is planar.*FramePoseTask"):
        _run(arm, EndEffectorTask(peintre.Circle()), duration=0.1)
    with pytest.raises(ArgumentTypeError, match="Manipulability"):
        _run(arm, FramePoseTask(frame_pose(arm, Q0)), duration=0.1, resolver=NullSpaceProjection(),
             objectives=[Manipulability()])
    with pytest.raises(peintre.errors.UnknownNameError, match="arm7_hand_tcp"):
        _run(arm, FramePoseTask(np.eye(4), frame="tool0"), duration=0.1)


def test_the_preflight_refuses_a_target_beyond_the_reach(arm):
    far = np.eye(4)
    far[:3, 3] = (2.0, 0.0, 0.5)  # the arm reaches about 1.2 m from its shoulder
    with pytest.raises(Infeasible, match="out of reach of the frame 'arm7_hand_tcp'"):
        _run(arm, FramePoseTask(far), duration=0.1)
    with pytest.raises(Infeasible, match="arm7_link4"):
        _run(arm, FramePositionTask(Circle3D((0.0, 0.0, 0.3), 2.0, 1.0, normal=(0, 0, 1)), frame="arm7_link4"),
             duration=0.1)


def test_spatial_tasks_run_on_a_planar_arm_too():
    """Chosen: a spatial task on a PlanarArm is its chain in the plane z = 0 (the frame kinematics take it)."""
    arm = peintre.PlanarArm.default()
    q0 = np.array([0.3, 0.5, 0.5, 0.5])
    target = frame_pose(arm, q0 + 0.1)[:3, 3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_kinematic(arm, FramePositionTask(target, gain=5.0), q0, duration=3.0, dt=1e-2)
    np.testing.assert_allclose(frame_pose(arm, res.q[-1])[:3, 3], target, atol=1e-6)
    assert res["r"].shape == (301, 2) and res.meta["engine"] == "python"


def test_the_preflight_says_what_it_did_not_analyse():
    """A chain with a prismatic joint has no reach bound, and a task whose own reference runs is not judged on
    its path: both are said in the Result's warnings, and the run goes on."""
    import dataclasses

    chain = peintre.SpatialArm.from_planar(peintre.PlanarArm.default())
    slider = dataclasses.replace(chain, prismatic=[False, True, False, False])
    q0 = np.array([0.3, 0.2, 0.5, 0.5])
    target = frame_pose(slider, q0 + 0.05)[:3, 3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_kinematic(slider, FramePositionTask(target, gain=5.0), q0, duration=4.0, dt=1e-2)
    assert any("prismatic joint (joint2)" in w for w in res.meta["warnings"])
    assert res["task_error"][-1] < 1e-6

    class Shifted(FramePositionTask):
        def reference(self, t):
            p, v, a = super().reference(t)
            return p + 0.01, v, a

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_kinematic(chain, Shifted(frame_pose(chain, q0)[:3, 3]), q0, duration=0.1, dt=1e-2)
    assert any("Shifted overrides reference()" in w for w in res.meta["warnings"])
