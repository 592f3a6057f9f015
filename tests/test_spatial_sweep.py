"""A sweep of a control experiment over a spatial arm: every point equals the experiment run on its own."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import peintre
from peintre.experiments import registry
from peintre.sweeps import sweep
from peintre.sweeps.storage import read_results

ROBOT = Path(__file__).parent / "robots" / "arm7_hand.urdf"
SHORT = {"duration": 0.2, "spline_duration": 0.2}
SPEC = {"experiment": "track-computed-torque", "robot": str(ROBOT), "tip": "arm7_hand_tcp",
        "metrics": ["joint_error_max", "task_error_max", "torque_peak", "diverged"], "fixed": SHORT,
        "factors": {"omega": [10.0, 40.0], "payload": [0.0, 1.5]}}


def test_every_point_of_a_spatial_sweep_equals_the_experiment(tmp_path):
    sweep(SPEC, tmp_path, scheduler="inline", report=False)
    t = read_results(tmp_path)
    tab = {k: t.column(k).to_numpy(zero_copy_only=False) for k in t.column_names}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(ROBOT, tip="arm7_hand_tcp")
    exp = registry.get("track-computed-torque")
    for i in range(4):
        m = exp.run(arm, **SHORT, omega=float(tab["omega"][i]), payload=float(tab["payload"][i])).metrics
        for key in ("joint_error_max", "task_error_max", "torque_peak"):
            assert tab[key][i] == pytest.approx(m[key], rel=1e-12, abs=0), (i, key)
        assert not tab["diverged"][i]


def test_a_tip_without_a_robot_file_is_refused_by_key():
    with pytest.raises(peintre.errors.ConfigError, match="tip"):
        sweep({**SPEC, "robot": None}, "unused", scheduler="inline", report=False)
