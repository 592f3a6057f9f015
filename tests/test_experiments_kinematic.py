"""The six kinematic experiments: what the report observed, measured with margins (issue 4)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from peintre import Circle, PlanarArm
from peintre.errors import ConfigError
from peintre.experiments import get, load_all
from peintre.io import to_jsonable

ARM = PlanarArm.default()
NAMES = ["ik-pinv", "ik-nullspace", "ik-augmented", "ik-augmented-conflict", "ik-priority", "ik-dls"]
METRICS = ["task_error_max", "task_error_rms", "task_error_final", "task_error_max_tracking", "joint_speed_max",
           "joint_path_length", "band_fraction_q1_q4", "manipulability_min", "jacobian_cond_max", "cyclicity"]


@pytest.fixture(scope="module")
def outcomes():
    return {name: get(name).run(ARM) for name in NAMES}


def test_all_six_are_registered_with_plain_defaults():
    reg = load_all()
    for name in NAMES:
        exp = reg[name]
        assert exp.part == "redundancy" and exp.title and exp.equation
        for key, value in exp.defaults.items():
            ok = isinstance(value, (bool, int, float, str)) or (
                isinstance(value, list) and all(isinstance(v, (int, float)) for v in value))
            assert ok, (name, key, value)
        d = exp.defaults
        assert d["duration"] == 10.0 and d["dt"] == 1e-3 and d["center"] == [0.5, 0.5] and d["radius"] == 0.5
        assert d["integrator"] == "rk4" and d["start"] == "initial-error"
    for name in NAMES[:-1]:
        assert reg[name].defaults["q0"] == [math.pi / 6] * 4


def test_outcomes_carry_the_metrics_and_meta(outcomes):
    for name, out in outcomes.items():
        for key in METRICS:
            assert key in out.metrics and np.isfinite(out.metrics[key]) or key == "jacobian_cond_max", (name, key)
        json.dumps(to_jsonable(out.metrics))
        meta = out.result.meta
        assert meta["experiment"] == name and meta["integrator"] == "rk4" and meta["dt"] == 1e-3
        assert meta["band_deg"] == 10.0 and meta["band_joints"] == [0, 3]
        assert meta["success"] is True and out.result.n_samples == 10001
        assert all(isinstance(n, str) for n in out.notes)
    for name in ("ik-augmented", "ik-augmented-conflict", "ik-priority"):
        assert "level2_error_rms" in outcomes[name].metrics and "level3_error_rms" in outcomes[name].metrics
        assert outcomes[name].result.meta["level_labels"][0] == "q4 = 1.571 rad"
        assert outcomes[name].result.meta["level_unit"] == "rad"


def test_pseudo_inverse_tracks_but_the_joints_wander(outcomes):
    m = outcomes["ik-pinv"].metrics
    assert m["task_error_max"] == pytest.approx(1.5436, abs=1e-3)  # the initial error
    assert m["task_error_max_tracking"] <= 1e-9  # measured 1.4e-13
    assert m["cyclicity"] >= 0.5  # measured 2.63 rad
    assert m["band_fraction_q1_q4"] <= 0.05  # measured 0
    on_path = get("ik-pinv").run(ARM, start="on-path").metrics
    assert on_path["task_error_max"] <= 1e-6 and on_path["cyclicity"] >= 0.5  # measured 5e-8 m, 1.8 rad


def test_nullspace_keeps_q1_q4_in_the_band_most_of_the_time(outcomes):
    m = outcomes["ik-nullspace"].metrics
    assert m["band_fraction_q1_q4"] >= 0.85  # measured 0.907 (the quick check: about 90 %)
    assert m["task_error_max_tracking"] <= 1e-9
    res = outcomes["ik-nullspace"].result
    late = res.t >= 2.0  # after the transient from q(0) = 30 deg
    q = res.q[late][:, [0, 3]]
    assert np.mean(np.all(np.abs(q) <= math.radians(10.0), axis=1)) >= 0.99
    assert m["band_fraction_q1_q4"] > outcomes["ik-pinv"].metrics["band_fraction_q1_q4"] + 0.5


def test_augmentation_with_compatible_targets_meets_every_task(outcomes):
    out = outcomes["ik-augmented"]
    m, res = out.metrics, out.result
    assert m["task_error_max_tracking"] <= 1e-9
    late = res.t >= 2.0
    assert res["level2_error"][late].max() <= 1e-6 and res["level3_error"][late].max() <= 1e-6
    assert res["level2_error"][-1] <= 1e-12 and res["level3_error"][-1] <= 1e-12
    assert m["jacobian_cond_max"] <= 100.0  # measured 15.7
    assert res.q[-1, 3] == pytest.approx(math.pi / 2, abs=1e-9) and res.q[-1, 0] == pytest.approx(math.pi / 3, abs=1e-9)


def test_augmentation_with_conflicting_targets_breaks_down(outcomes):
    out = outcomes["ik-augmented-conflict"]
    m = out.metrics
    # measured: task error 1.63 m over the second half, joint speed 5.6e3 rad/s, cond(J_A) 3.3e4
    assert m["task_error_max_tracking"] >= 0.1
    assert m["joint_speed_max"] >= 100.0
    assert m["jacobian_cond_max"] >= 1e2
    assert out.result.meta["resolver"]["switch_to_dls"] is False
    assert any("singular" in w for w in out.result.meta["warnings"])
    assert any("cond(J_A)" in n for n in out.notes)


def feasible_q1_zero(t):
    """Where the circle can be drawn with q1 = 0 and q4 = pi/2: distance from joint 2 within the sub-arm's annulus."""
    r = Circle((0.5, 0.5), 0.5, 10.0).evaluate(t)[0]
    d = np.linalg.norm(r - [0.8, 0.0], axis=-1)  # joint 2 sits at (l1, 0) when q1 = 0
    virtual = math.hypot(0.4, 0.2)  # links 3 and 4 at a right angle
    return d, 0.6 - virtual, 0.6 + virtual


def test_priority_keeps_the_circle_meets_q4_and_gives_up_q1_only_where_it_must(outcomes):
    out = outcomes["ik-priority"]
    m, res = out.metrics, out.result
    t = res.t
    # the circle, to the integrator's accuracy: the residual shrinks like dt^4
    assert m["task_error_max_tracking"] <= 1e-9  # measured 1.8e-11
    finer = get("ik-priority").run(ARM, dt=5e-4).metrics["task_error_max_tracking"]
    assert m["task_error_max_tracking"] / finer >= 8.0  # measured 15.9 (RK4: 16)
    # q4 = pi/2 almost everywhere (after its transient)
    assert res["level2_error"][t >= 2.0].max() <= 1e-6
    # q1 = 0: met wherever it is geometrically possible (away from the boundary, after recovering) ...
    d, lo, hi = feasible_q1_zero(t)
    infeasible = (d < lo) | (d > hi)
    assert 0.15 <= infeasible.mean() <= 0.35  # measured 0.24 of the circle
    last = np.maximum.accumulate(np.where(infeasible, t, -np.inf))
    ok = (d > lo + 0.02) & (d < hi - 0.02) & (t - last > 1.5) & (t > 1.5)
    assert ok.mean() >= 0.3
    assert res["level3_error"][ok].max() <= 1e-6  # measured 4e-9
    # ... and given up where it must
    deep = (d < lo - 0.01) | (d > hi + 0.01)
    assert res["level3_error"][deep].min() >= 1e-3  # measured 1.3e-2
    # the same tasks broke augmentation
    assert m["task_error_max_tracking"] * 1e6 < outcomes["ik-augmented-conflict"].metrics["task_error_max_tracking"]


def test_priority_plain_pseudo_inverse_at_lower_levels_blows_up():
    """Without damping, (J_3 P_2)# meets the algorithmic singularity at the edge of the feasible set."""
    m = get("ik-priority").run(ARM, lower_damping=0.0, duration=7.0).metrics
    assert m["joint_speed_max"] >= 1e3  # measured 1.8e4 rad/s over 10 s


def test_singularity_robust_priority_variant():
    out = get("ik-priority").run(ARM, method="priority-sr")
    assert out.result.meta["method"] == "priority-sr"
    assert out.metrics["task_error_max_tracking"] <= 1e-9 and out.metrics["joint_speed_max"] <= 100.0


def test_dls_crosses_the_stretched_start_where_the_pseudo_inverse_fails(outcomes):
    out = outcomes["ik-dls"]
    m, res = out.metrics, out.result
    assert m["task_error_max_tracking"] <= 1e-9
    assert m["joint_path_length"] <= 20.0  # measured 5.7 rad
    assert m["joint_speed_max"] <= 200.0  # measured 55 rad/s
    assert res["damping"][0] == pytest.approx(0.1) and res["damping"][-1] == 0.0
    assert any("pseudo-inverse from the same start" in n for n in out.notes)
    pinv = get("ik-pinv").run(ARM, q0=[0.0, 0.0, 0.0, 0.0], duration=2.0)
    assert pinv.metrics["joint_path_length"] >= 100 * m["joint_path_length"]  # measured 7e5 rad in 10 s
    assert any("unreliable integration" in w for w in pinv.result.meta["warnings"])


def test_on_path_start_and_parameter_validation():
    out = get("ik-priority").run(ARM, start="on-path", duration=1.0)
    assert out.result["task_error"][0] <= 1e-6
    with pytest.raises(ConfigError, match="start"):
        get("ik-pinv").run(ARM, start="somewhere")
    with pytest.raises(ConfigError, match="did you mean"):
        get("ik-pinv").run(ARM, gian=3.0)
    with pytest.raises(ConfigError, match="q0"):
        get("ik-pinv").run(ARM, q0=[0.0, 0.0])
    with pytest.raises(ConfigError, match="one target per joint"):
        get("ik-augmented").run(ARM, targets=[1.0])
    with pytest.raises(ConfigError, match="method"):
        get("ik-priority").run(ARM, method="fancy", duration=0.01)
