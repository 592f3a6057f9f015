"""Position-level inverse kinematics (TESTING C11 to C13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from peintre import PlanarArm, forward_kinematics
from peintre.errors import ConfigError, ShapeError
from peintre.ik import IK_STATUSES, solve_ik, workspace_radii

ARM = PlanarArm.default()
RNG = np.random.default_rng(5)


def test_reachable_targets_converge():
    for _ in range(40):
        target = forward_kinematics(ARM, RNG.uniform(-np.pi, np.pi, size=4))
        res = solve_ik(ARM, target, RNG.uniform(-np.pi, np.pi, size=4))
        assert res.status == "converged" and res.success, res.message
        assert res.error <= 1e-6 and res.iterations <= 200
        assert np.linalg.norm(forward_kinematics(ARM, res.q) - target) == pytest.approx(res.error, abs=1e-15)
        assert res.history.shape == (res.iterations + 1,) and res.iterates.shape == (res.iterations + 1, 4)


def test_pose_target_converges_in_position_and_angle():
    q_true = np.array([0.3, -0.8, 1.1, 0.4])
    target = forward_kinematics(ARM, q_true, orientation=True)
    res = solve_ik(ARM, target + [0.0, 0.0, 2 * math.pi], [0.0, 0.5, 0.5, 0.5])  # the angle is wrapped
    assert res.success and res.error <= 1e-6 and res.angle_error <= 1e-6


def test_error_ratio_per_step_is_one_minus_gain():
    """Near convergence e_{k+1} = (1 - K dt) e_k (within 5 %)."""
    target = forward_kinematics(ARM, [0.4, 0.6, -0.5, 0.8])
    for alpha in (0.05, 0.1, 0.3):
        res = solve_ik(ARM, target, [0.5, 0.5, -0.4, 0.7], gain=alpha, max_iter=2000)
        assert res.success
        h = res.history
        ratio = h[-10:] / h[-11:-1]
        assert np.all(np.abs(ratio - (1 - alpha)) <= 0.05 * (1 - alpha))
        assert np.all(np.abs((1 - ratio) / alpha - 1) <= 0.05)


def test_gain_of_two_or_more_is_refused():
    for gain in (2.0, 2.5, 0.0, -1.0):
        with pytest.raises(ConfigError, match="gain"):
            solve_ik(ARM, [0.5, 0.5], [0.1] * 4, gain=gain)


def test_unreachable_target_beyond_reach():
    for target in ([3.0, 1.0], [0.0, -2.5], [-2.0001, 0.0]):
        res = solve_ik(ARM, target, [0.3, 0.3, 0.3, 0.3])
        assert res.status == "unreachable" and res.success is False
        assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.history))
        assert res.error == pytest.approx(np.hypot(*target) - ARM.reach, abs=1e-3)
        # stretched toward the target
        assert np.abs(np.sin(res.q[1:])).max() <= 1e-3
        tip = forward_kinematics(ARM, res.q)
        assert np.dot(tip, target) / (np.linalg.norm(tip) * np.linalg.norm(target)) == pytest.approx(1.0, abs=1e-9)
        assert "beyond the reach" in res.message


def test_unreachable_inside_the_inner_disc_and_bad_orientation():
    arm = PlanarArm.from_bars([1.0, 0.3], [1.0, 1.0])
    assert workspace_radii(arm.lengths) == pytest.approx((0.7, 1.3))
    res = solve_ik(arm, [0.2, 0.1], [0.3, 0.3])
    assert res.status == "unreachable" and not res.success
    assert res.error >= 0.7 - np.hypot(0.2, 0.1) - 1e-6  # never closer than the inner radius allows
    # a position at the edge of the workspace but with the tip angle pointing back
    res = solve_ik(ARM, [1.95, 0.0, math.pi], [0.1, 0.1, 0.1, 0.1])
    assert res.status == "unreachable" and not res.success and "wrist" in res.message


def test_joint_limits_every_iterate_inside():
    arm = ARM.replace(q_min=[-0.5, -1.0, -1.0, -1.0], q_max=[1.0, 1.0, 1.0, 1.0])
    for _ in range(10):
        q_true = RNG.uniform(arm.q_min, arm.q_max)
        res = solve_ik(arm, forward_kinematics(arm, q_true), RNG.uniform(arm.q_min, arm.q_max), limits=True)
        assert np.all(res.iterates >= arm.q_min) and np.all(res.iterates <= arm.q_max)  # tolerance 0
        assert res.status in ("converged", "limits")
    # a target that needs q1 beyond its limit when the others are tightly limited
    tight = ARM.replace(q_min=[-0.1, -0.05, -0.05, -0.05], q_max=[0.1, 0.05, 0.05, 0.05])
    res = solve_ik(tight, [0.0, 1.9], [0.0] * 4, limits=True)
    assert res.status == "limits" and not res.success
    assert res.joint is not None and f"q{res.joint + 1}" in res.message
    assert np.all(res.iterates >= tight.q_min) and np.all(res.iterates <= tight.q_max)
    # without limits the same target is reached
    assert solve_ik(tight, [0.0, 1.9], [0.0] * 4).success


def test_limits_name_the_blocking_joint():
    arm = ARM.replace(q_min=[-np.inf, -np.inf, -np.inf, -np.inf], q_max=[0.2, np.inf, np.inf, np.inf])
    arm = arm.replace(q_min=[-0.2, -0.02, -0.02, -0.02], q_max=[0.2, 0.02, 0.02, 0.02])
    res = solve_ik(arm, [0.0, 2.0 - 1e-3], [0.0] * 4, limits=True)
    assert res.status == "limits"
    assert res.joint == 0 and "upper limit" in res.message


def test_start_outside_limits_is_moved_inside():
    arm = ARM.replace(q_min=[-1.0] * 4, q_max=[1.0] * 4)
    target = forward_kinematics(arm, [0.2, 0.3, 0.4, 0.1])
    res = solve_ik(arm, target, [2.0, 0.0, 0.0, -3.0], limits=True)
    assert res.success and res.warnings and "outside its limits" in res.warnings[0]
    assert np.all(res.iterates[0] == [1.0, 0.0, 0.0, -1.0])


def test_max_iter_status_and_no_step_when_already_there():
    target = forward_kinematics(ARM, [0.4, 0.6, -0.5, 0.8])
    res = solve_ik(ARM, target, [2.0, -1.0, 1.0, 0.5], max_iter=1)
    assert res.status == "max_iter" and not res.success and res.iterations == 1
    res = solve_ik(ARM, target, [0.4, 0.6, -0.5, 0.8])
    assert res.success and res.iterations == 0
    assert set(IK_STATUSES) == {"converged", "max_iter", "unreachable", "limits"}


def test_singular_start_is_left():
    res = solve_ik(ARM, [0.5, 0.5], [0.0, 0.0, 0.0, 0.0])
    assert res.success and np.all(np.isfinite(res.iterates))


def test_validation():
    with pytest.raises(ConfigError, match="target"):
        solve_ik(ARM, [1.0, 2.0, 3.0, 4.0], [0.0] * 4)
    with pytest.raises(ShapeError, match="q0"):
        solve_ik(ARM, [1.0, 0.0], [0.0] * 3)
    with pytest.raises(ShapeError, match="non-finite"):
        solve_ik(ARM, [1.0, np.nan], [0.0] * 4)
    with pytest.raises(ConfigError, match="tol"):
        solve_ik(ARM, [1.0, 0.0], [0.0] * 4, tol=0.0)
    with pytest.raises(ConfigError, match="max_iter"):
        solve_ik(ARM, [1.0, 0.0], [0.0] * 4, max_iter=-1)
    res = solve_ik(ARM, [1.0, 0.5], [0.1] * 4)
    with pytest.raises(ValueError):
        res.q[0] = 1.0  # frozen arrays
