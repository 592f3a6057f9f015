"""Parameters a user can write: the forms of the gains, what is recorded as run, and metric names that say
what they measure on any robot."""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.cli import main
from peintre.control import PRESETS, joint_inertia
from peintre.description import load_robot
from peintre.errors import ConfigError
from peintre.experiments import registry
from peintre.study import ExperimentSpec, parse_study, run_experiment

ARM = peintre.PlanarArm.default()
ARM7 = load_robot("planar-7r")
SHORT = dict(duration=0.2)
JOINT_GAINS = ["reg-pd", "reg-pid", "reg-pd-gravity", "track-pd-gravity", "track-pd-ffw", "track-computed-torque",
               "track-computed-torque-payload", "task-space-two-layer"]
TASK_GAINS = ["task-space-two-layer", "task-space-one-layer"]


def _short(name: str) -> dict:
    return dict(duration=0.2, spline_duration=0.2) if name.startswith("track") else dict(SHORT)


@pytest.mark.parametrize("name", JOINT_GAINS)
def test_every_control_experiment_takes_the_three_forms_of_joint_gains(name):
    exp = registry.get(name)
    assert {"omega", "zeta", "kp", "kd", "ki", "gains"} <= set(exp.defaults)
    p = exp.parameters(ARM, omega=12.0, zeta=0.8)
    assert len(p["kp"]) == len(p["kd"]) == len(p["ki"]) == 4 and p["gains"] is None
    given = exp.parameters(ARM, kp=[400.0, 300.0, 200.0, 100.0], kd=20.0)
    assert given["kp"] == [400.0, 300.0, 200.0, 100.0] and given["kd"] == [20.0] * 4 and given["ki"] == [0.0] * 4
    assert given["omega"] is None and given["zeta"] is None  # the form not used is recorded as null
    preset = exp.parameters(ARM, gains="report")
    assert preset["kp"] == list(PRESETS["report"]["kp"]) and preset["ki"] == list(PRESETS["report"]["ki"])


@pytest.mark.parametrize(
    "given, keys",
    [
        (dict(omega=10.0, kp=[1.0] * 4), "omega, kp"),
        (dict(zeta=0.7, kd=1.0), "zeta, kd"),
        (dict(gains="report", omega=10.0), "omega, gains"),
        (dict(ki=1.0, gains="report"), "ki, gains"),
    ],
)
def test_two_forms_of_the_joint_gains_are_refused_naming_both_keys(given, keys):
    with pytest.raises(ConfigError, match=f"^{keys}: two forms of the same gains"):
        registry.get("reg-pid").parameters(ARM, **given)


def test_two_forms_are_refused_in_a_study_file_and_on_the_command_line(tmp_path, capsys):
    study = {"experiment": [{"name": "task-space-one-layer", "params": {"omega_task": 5.0, "kd_task": 3.0}}]}
    with pytest.raises(ConfigError, match=r"^s\.toml: experiment\[0\]\.params\.omega_task, "
                                          r"experiment\[0\]\.params\.kd_task: two forms"):
        parse_study(study, source="s.toml")
    code = main(["run", "reg-pd", "--set", "omega=10", "--set", "kp=100", "--out", str(tmp_path), "--no-video"])
    assert code == 2 and "--set: omega, kp: two forms of the same gains" in capsys.readouterr().err


def test_the_omega_form_is_the_inertia_scaled_closed_form():
    p = registry.get("reg-pd").parameters(ARM, omega=15.0, zeta=0.5)
    m = joint_inertia(ARM, registry.get("reg-pd").defaults["q_d"])  # M_ii at the target
    np.testing.assert_allclose(p["kp"], m * 15.0**2, rtol=1e-15)
    np.testing.assert_allclose(p["kd"], 2 * 0.5 * 15.0 * m, rtol=1e-15)
    np.testing.assert_allclose(p["ki"], 0.1 * 15.0 * np.asarray(p["kp"]), rtol=1e-15)
    ct = registry.get("track-computed-torque").parameters(ARM, omega=15.0)  # acceleration gains: unit inertia
    assert ct["kp"] == [225.0] * 4 and ct["kd"] == [30.0] * 4


@pytest.mark.parametrize("name", ["reg-pid", "track-pd-ffw", "task-space-two-layer"])
def test_the_recorded_gains_rerun_the_same_experiment_bitwise(name):
    exp = registry.get(name)
    first = exp.run(ARM, omega=14.0, **_short(name))
    ran = first.params
    again = exp.run(ARM, kp=ran["kp"], kd=ran["kd"], ki=ran["ki"], **_short(name))
    assert first.metrics.keys() == again.metrics.keys()
    for k, v in first.metrics.items():
        assert v == again.metrics[k] or (k == "wall_time_s") or (math.isnan(v) and math.isnan(again.metrics[k]))
    np.testing.assert_array_equal(first.result.q, again.result.q)


def test_other_gains_change_the_run():
    exp = registry.get("reg-pd")
    soft, stiff = exp.run(ARM, omega=5.0, duration=0.5), exp.run(ARM, omega=40.0, duration=0.5)
    # PD under gravity: the stiffer loop leaves a smaller steady-state error
    assert stiff.metrics["steady_state_error"] < soft.metrics["steady_state_error"]


@pytest.mark.parametrize("name", TASK_GAINS)
def test_task_gains_as_a_frequency_equal_the_same_kp_kd(name):
    exp = registry.get(name)
    p = exp.parameters(ARM, omega_task=6.0, zeta_task=0.5)
    assert (p["kp_task"], p["kd_task"]) == (36.0, 6.0) and (p["omega_task"], p["zeta_task"]) == (6.0, 0.5)
    assert exp.parameters(ARM, omega_task=6.0)["kd_task"] == 12.0  # zeta_task defaults to 1
    by_freq = exp.run(ARM, omega_task=6.0, zeta_task=0.5, q0_offset=0.05, **SHORT)
    by_gain = exp.run(ARM, kp_task=36.0, kd_task=6.0, q0_offset=0.05, **SHORT)
    assert by_freq.metrics["task_error_max"] == by_gain.metrics["task_error_max"]
    np.testing.assert_array_equal(by_freq.result.q, by_gain.result.q)


def test_metrics_json_records_what_ran_on_a_7_joint_arm(tmp_path):
    spec = ExperimentSpec(name="reg-pd-gravity", id="r7", params={"duration": 0.1, "omega": 10.0})
    rep = run_experiment(spec, ARM7, tmp_path, video=(), figures=False)
    assert rep.ok, rep.error
    saved = json.loads((tmp_path / "r7" / "metrics.json").read_text())
    assert saved["params"] == {"duration": 0.1, "omega": 10.0}  # what the user gave
    ran = saved["parameters"]
    assert ran == rep.parameters
    assert len(ran["q0"]) == len(ran["q_d"]) == len(ran["kp"]) == len(ran["ki"]) == 7  # adapted to N, resolved
    assert ran["omega"] == 10.0 and ran["duration"] == 0.1 and ran["tau_max"] == "inf"


@pytest.mark.allow_infeasible("gains")  # the preflight refuses these gains at 1 kHz; here they run and diverge
def test_a_failed_experiment_still_records_its_resolved_parameters(tmp_path):
    spec = ExperimentSpec(name="reg-pd", id="stiff", params={"gains": "report", "duration": 2.0})
    rep = run_experiment(spec, ARM, tmp_path, video=(), figures=False)
    assert rep.status == "failed" and rep.error_type == "SimulationDiverged"
    ran = json.loads((tmp_path / "stiff" / "metrics.json").read_text())["parameters"]
    assert ran["kp"] == list(PRESETS["report"]["kp"]) and ran["gains"] == "report"


def test_the_band_metric_names_the_joints_it_watched():
    m4 = registry.get("ik-pinv").run(ARM, duration=0.05).metrics
    assert "band_fraction_q1_q4" in m4
    m7 = registry.get("ik-nullspace").run(ARM7, duration=0.05)
    assert "band_fraction_q1_q7" in m7.metrics and "band_fraction_q1_q4" not in m7.metrics
    assert m7.params["band_joints"] == [0, 6] and any("q1 and q7" in n for n in m7.notes)
    # the pseudo-inverse watches the same joints, so the two are compared on the same metric
    assert "band_fraction_q1_q7" in registry.get("ik-pinv").run(ARM7, duration=0.05).metrics
    custom = registry.get("ik-dls").run(ARM, duration=0.05, band_joints=[1, 2], compare=False).metrics
    assert "band_fraction_q2_q3" in custom


def test_peintre_list_json_shows_the_forms_of_each_experiment(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["reg-pd"]["forms"] == [[["omega", "zeta"], ["kp", "kd", "ki"], ["gains"]]]
    assert data["task-space-one-layer"]["forms"] == [[["omega_task", "zeta_task"], ["kp_task", "kd_task"]]]
    assert data["ik-pinv"]["forms"] == [] and data["reg-pd"]["params"]["kp"] is None


def test_the_study_file_of_docs_parameters_md_is_valid():
    text = (Path(__file__).resolve().parents[1] / "docs" / "parameters.md").read_text(encoding="utf-8")
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    study = parse_study(tomllib.loads(block), source="docs/parameters.md")
    assert study.experiments[0].params == {"omega": 30.0, "zeta": 0.9}
    assert registry.get("reg-pid").parameters(ARM, **study.experiments[0].params)["kp"][0] > 0
