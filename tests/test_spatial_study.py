"""The study's questions on a spatial arm: `peintre study --robot FILE --tip NAME`, the task adapted and said so.

Short runs (a study file of this test's own, 2 s each) of a kinematic, a priority, a strict-hierarchy, a regulation
and a tracking experiment on the Panda-like fixture: each ends ok or with a warning whose cause the metrics show,
the pose task holds the circle and the orientation, the page and the notes say how the study was adapted.
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.experiments.spatial_setup import ready_pose, spatial_defaults, spatial_study

ROBOTS = Path(__file__).parent / "robots"
STUDY = """
title = "the study on a 7-joint arm, short"
[[experiment]]
name = "ik-pinv"
[experiment.params]
duration = 2.0
[[experiment]]
name = "ik-priority"
[experiment.params]
duration = 2.0
[[experiment]]
name = "ik-hqp-band"
[experiment.params]
duration = 2.0
compare = false
[[experiment]]
name = "reg-pd-gravity"
[experiment.params]
duration = 2.0
[[experiment]]
name = "track-computed-torque"
[experiment.params]
duration = 2.0
"""


@pytest.fixture(scope="module")
def arm7():  # noqa: ANN201
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def test_the_circle_faces_the_base_in_a_vertical_plane_and_the_joints_are_the_self_motions(arm7):
    s = spatial_study(arm7)
    u, v = s.axes
    assert abs(u @ v) < 1e-12 and abs(u[2]) < 1e-12 and v[2] > 0.99  # horizontal and vertical in-plane axes
    normal = np.cross(u, v)
    out = s.center - arm7.base[:3, 3]
    assert abs(normal[2]) < 1e-12 and abs(abs(normal @ out) - np.hypot(out[0], out[1])) < 1e-9  # faces the base
    assert np.allclose(peintre.frame_pose(arm7, ready_pose(arm7))[:3, 3], s.center)
    J = peintre.frame_jacobian(arm7, s.ready)
    null = np.linalg.svd(J)[2][-1]
    assert set(s.joints) == set(np.argsort(-np.abs(null))[:2].tolist())
    d = spatial_defaults("ik-augmented", "redundancy", arm7, {"target_joints": [3, 0], "targets": [1.0, 1.0],
                                                                "q0": [0.5] * 4, "dt": 1e-3, "integrator": "rk4"})
    assert len(d["target_joints"]) == 1 and d["q0"] == s.ready.tolist() and d["dt"] == 5e-3


def test_the_study_runs_on_a_spatial_arm_and_says_how_it_was_adapted(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    out = subprocess.run([sys.executable, "-m", "peintre", "study", "--robot", str(ROBOTS / "arm7_hand.urdf"), "--tip",
                          "arm7_hand_tcp", "--study", str(study), "--no-video", "--jobs", "1", "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=1500)
    assert out.returncode in (0, 1), out.stderr[-3000:]
    runs = {e["id"]: e for e in json.loads((tmp_path / "out" / "study.json").read_text())["experiments"]}
    assert set(runs) == {"ik-pinv", "ik-priority", "ik-hqp-band", "reg-pd-gravity", "track-computed-torque"}
    for e in runs.values():
        assert e["status"] in ("ok", "warning"), (e["id"], e["error"])
        assert all(np.isfinite(v) for v in e["metrics"].values() if isinstance(v, float) and v == v), e["id"]
        assert any("on this spatial arm the study's circle" in n for n in e["notes"]), e["id"]
    m = runs["ik-pinv"]["metrics"]  # one turn in 2 s at 200 Hz RK4, K = 10: measured 5e-6 m and rad
    assert m["task_error_max_tracking"] < 1e-4 and m["orientation_error_max_tracking"] < 1e-4
    prio = runs["ik-priority"]["metrics"]
    assert prio["level2_error_rms"] < 0.05 < prio["level3_error_rms"]  # one free joint: the third level gives way
    assert runs["reg-pd-gravity"]["metrics"]["steady_state_error"] < 1e-2
    page = (tmp_path / "out" / "report.html").read_text()
    assert "on this spatial arm the study" in page and "arm7_hand" in page


def test_the_hierarchy_keeps_the_files_limits_while_a_lower_level_gives_way(arm7):
    """ik-hqp-limits on the spatial arm: the file's joint and speed limits on top, never exceeded by more than
    1e-9; the lowest joint target (no free joint left for it) gives way."""
    from peintre.experiments import registry

    registry.load_all()
    out = registry.get("ik-hqp-limits").run(arm7, duration=2.0)
    m = out.metrics
    assert m["position_limit_violation_max"] <= 1e-9 and m["speed_limit_violation_max"] <= 1e-9
    assert m["slack_level4_fraction"] > 0.5  # the third task: 6 + 1 rows use the 7 joints
    assert any("the file's speed limits" in n for n in out.notes)


def test_the_torque_level_hierarchy_keeps_its_limits_and_says_which_level_gave_way(arm7):
    """task-space-hqp-torque on the spatial arm (2 s): the torque never over its limits, the pose task's
    give-way (which level, how many ticks, the largest slack) in the notes."""
    from peintre.experiments import registry

    registry.load_all()
    out = registry.get("task-space-hqp-torque").run(arm7, duration=2.0)
    m = out.metrics
    assert m["torque_violation_max"] == 0.0 and m["task_error_max"] < 1e-2
    assert any("the pose task (level 3) gave way to the limits on" in n for n in out.notes)
    assert np.all(np.abs(out.result.tau) <= np.asarray(out.result.meta["tau_limit"]) * (1 + 1e-9))
