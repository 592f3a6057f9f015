"""Hostile inputs against the preflight (issue 16): each case asserts the exit code (or the exception), the
message's content and that nothing already written was lost (or, in the Python API, nothing allocated)."""

from __future__ import annotations

import json
import math
import re
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.cli import main
from peintre.errors import ConfigError, Infeasible, RunTooLarge
from peintre.simulation import plan as P
from peintre.tasks import EndEffectorTask, JointTask

ARM = peintre.PlanarArm.default()
LIMITED = ARM.replace(q_min=[-2.0] * 4, q_max=[2.0] * 4)
FAST = ["--no-video", "--no-figures"]


def _cli(capsys, *argv: str) -> tuple[int, str]:  # noqa: ANN001
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, " ".join((cap.out + cap.err).split())


def _earlier(out: Path, name: str) -> dict[str, bytes]:
    """An earlier run's folder, to check that a refused run leaves it whole."""
    folder = out / name
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps({"status": "ok", "experiment": name}))
    (folder / "data.npz").write_bytes(b"earlier results")
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def _kept(out: Path, name: str, before: dict[str, bytes]) -> bool:
    return {p.name: p.read_bytes() for p in (out / name).iterdir()} == before


def _no_alloc(fn, exc):  # noqa: ANN001, ANN202
    """Run ``fn`` expecting ``exc``; assert it allocated less than 1 MiB before refusing."""
    tracemalloc.start()
    try:
        with pytest.raises(exc) as info:
            fn()
        assert tracemalloc.get_traced_memory()[1] < 2**20
    finally:
        tracemalloc.stop()
    return info.value


# -- the three runs of the issue ---------------------------------------------------------------------------
def test_issue_run_ik_pinv_duration_1e9_is_refused_before_allocating(tmp_path, capsys) -> None:
    before = _earlier(tmp_path, "ik-pinv")
    code, text = _cli(capsys, "run", "ik-pinv", "--set", "duration=1e9", "--out", str(tmp_path), *FAST)
    assert code == 2
    assert "duration = 1e+09 s" in text and "dt = 0.001 s" in text and "1e+12 steps" in text
    assert "TiB" in text and "--max-steps" in text and "shorter duration" in text
    assert _kept(tmp_path, "ik-pinv", before) and "earlier results" in text


def test_issue_run_free_fall_dt_1e_9_is_refused_before_starting(tmp_path, capsys) -> None:
    code, text = _cli(capsys, "run", "free-fall", "--set", "dt=1e-9", "--out", str(tmp_path), *FAST)
    assert code == 2 and "dt = 1e-09 s" in text and "1e+10 steps" in text and "larger dt" in text
    saved = json.loads((tmp_path / "free-fall" / "metrics.json").read_text())
    assert saved["status"] == "failed" and "RunTooLarge" in saved["error"]
    assert not (tmp_path / "free-fall" / "data.npz").exists()


def test_issue_run_ik_pinv_radius_5_is_refused_as_out_of_reach(tmp_path, capsys) -> None:
    before = _earlier(tmp_path, "ik-pinv")
    code, text = _cli(capsys, "run", "ik-pinv", "--set", "radius=5", "--out", str(tmp_path), *FAST)
    assert code == 2 and "out of reach" in text and "100.0 %" in text and "first at t = 0 s" in text
    assert "beyond the reach 2 m" in text and "--allow-infeasible" in text
    assert _kept(tmp_path, "ik-pinv", before)


# -- the command line ---------------------------------------------------------------------------------------
def test_cli_partly_out_of_reach_names_the_share_and_the_first_time(tmp_path, capsys) -> None:
    code, text = _cli(capsys, "run", "ik-pinv", "--set", "radius=1.5", "--out", str(tmp_path), *FAST)
    share = float(text.split(" on ")[1].split(" %")[0])
    assert code == 2 and 0 < share < 100 and "first at t = " in text


def test_cli_allow_infeasible_runs_with_a_warning_status_and_strict_exits_1(tmp_path, capsys) -> None:
    args = ("run", "ik-pinv", "--set", "radius=5", "--set", "duration=0.5", "--out", str(tmp_path), *FAST)
    code, text = _cli(capsys, *args, "--allow-infeasible")
    saved = json.loads((tmp_path / "ik-pinv" / "metrics.json").read_text())
    assert code == 0 and "ik-pinv: warning" in text and "warning (ik-pinv): the task path is out of reach" in text
    assert saved["status"] == "warning" and any("out of reach" in w for w in saved["warnings"])
    code, text = _cli(capsys, *args, "--allow-infeasible", "--strict")
    assert code == 1 and "allowed on purpose" in text
    assert (tmp_path / "ik-pinv" / "data.npz").exists()


def test_cli_max_memory_too_small_names_the_series_and_the_option(tmp_path, capsys) -> None:
    before = _earlier(tmp_path, "ik-pinv")
    code, text = _cli(capsys, "run", "ik-pinv", "--max-memory", "1M", "--out", str(tmp_path), *FAST)
    assert code == 2 and "exceed the memory limit of 1.00 MiB (--max-memory)" in text
    # the half-step path of a 10 s circle (2.75 MiB while it is built) is over 1 MiB alone
    assert "q, qd (K x N each)" in text and "record_every cannot help" in text
    assert _kept(tmp_path, "ik-pinv", before)


@pytest.mark.parametrize("size", ["lots", "0", "-5G", "1e400"])
def test_cli_max_memory_garbage_is_a_usage_error(tmp_path, capsys, size: str) -> None:
    before = _earlier(tmp_path, "ik-pinv")
    code, text = _cli(capsys, "run", "ik-pinv", f"--max-memory={size}", "--out", str(tmp_path), *FAST)
    assert code == 2 and "--max-memory" in text and "expected a positive size" in text
    assert _kept(tmp_path, "ik-pinv", before)


def test_cli_max_steps_below_the_run_refuses_it(tmp_path, capsys) -> None:
    code, text = _cli(capsys, "run", "free-fall", "--max-steps", "1000", "--out", str(tmp_path), *FAST)
    assert code == 2 and "1e+04 steps exceed the limit of 1e+03" in text


def test_cli_report_gains_at_1khz_are_refused_with_the_joint_and_the_rate(tmp_path, capsys) -> None:
    before = _earlier(tmp_path, "reg-pd")
    code, text = _cli(capsys, "run", "reg-pd", "--set", "gains='report'", "--out", str(tmp_path), *FAST)
    assert code == 2 and "joint 4" in text and "unstable" in text and "use control_dt <" in text
    assert _kept(tmp_path, "reg-pd", before)


def test_cli_torque_limit_below_gravity_at_the_target_is_refused(tmp_path, capsys) -> None:
    code, text = _cli(capsys, "run", "reg-pd", "--set", "tau_max=3.0", "--out", str(tmp_path), *FAST)
    assert code == 2 and "the target cannot be held" in text and "beyond its limit 3 N m" in text


def test_cli_joint_target_outside_a_robot_files_limits(tmp_path, capsys) -> None:
    from peintre.description import save_robot

    robot = tmp_path / "robot.toml"
    save_robot(LIMITED.replace(q_max=[2.0, 2.0, 0.5, 2.0]), robot)
    q_d = "q_d=[0.7853981633974483, -0.7853981633974483, 0.7853981633974483, 0.7853981633974483]"
    code, text = _cli(capsys, "run", "reg-pd", "--robot", str(robot), "--out", str(tmp_path / "o"), *FAST, "--set", q_d)
    assert code == 2 and "the target q3 = 0.7854 rad is outside its limits [-2, 0.5] rad" in text
    # the study's default target, written for the reference arm, is moved inside the file's limits and said so
    code, text = _cli(capsys, "run", "reg-pd", "--robot", str(robot), "--out", str(tmp_path / "d"), *FAST)
    notes = (tmp_path / "d" / "reg-pd" / "metrics.json").read_text()
    assert code in (0, 1) and "moves 10 % of the range inside" in notes


def test_cli_strict_without_warnings_exits_0(tmp_path, capsys) -> None:
    code, text = _cli(capsys, "run", "free-fall", "--set", "duration=0.2", "--strict", "--out", str(tmp_path), *FAST)
    assert code == 0 and "free-fall: ok" in text and "warning" not in text


# -- study files ----------------------------------------------------------------------------------------------
def _study(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text('title = "hostile"\n' + body)
    return path


def test_study_with_a_refused_experiment_runs_the_others_and_exits_2(tmp_path, capsys) -> None:
    study = _study(tmp_path, '[[experiment]]\nname = "free-fall"\n[experiment.params]\nduration = 0.2\n'
                             '[[experiment]]\nname = "ik-pinv"\nid = "far"\n[experiment.params]\nradius = 5.0\n')
    out = tmp_path / "out"
    before = _earlier(out, "far")
    code, text = _cli(capsys, "study", "--study", str(study), "--out", str(out), "--jobs", "1", *FAST)
    assert code == 2 and "out of reach" in text and "1 failed" in text
    assert json.loads((out / "free-fall" / "metrics.json").read_text())["status"] == "ok"
    assert _kept(out, "far", before) and (out / "report.html").exists()


def test_study_under_a_step_limit_refuses_every_run(tmp_path, capsys) -> None:
    study = _study(tmp_path, '[[experiment]]\nname = "free-fall"\n[experiment.params]\nduration = 0.2\n')
    code, text = _cli(capsys, "study", "--study", str(study), "--out", str(tmp_path / "o"), "--jobs", "1",
                      "--max-steps", "10", *FAST)
    assert code == 2 and "exceed the limit of 10" in text and "--max-steps" in text


def test_study_strict_turns_a_warning_into_exit_1(tmp_path, capsys) -> None:
    study = _study(tmp_path, '[[experiment]]\nname = "ik-pinv"\n[experiment.params]\nradius = 5.0\nduration = 0.5\n')
    args = ("study", "--study", str(study), "--out", str(tmp_path / "o"), "--jobs", "1", "--allow-infeasible", *FAST)
    code, text = _cli(capsys, *args)
    assert code == 0 and "1 with warnings" in text and "warning (ik-pinv)" in text
    code, _ = _cli(capsys, *args, "--strict")
    assert code == 1 and json.loads((tmp_path / "o" / "ik-pinv" / "metrics.json").read_text())["status"] == "warning"


def test_study_file_with_a_huge_duration_is_refused_in_the_worker(tmp_path, capsys) -> None:
    study = _study(tmp_path, '[[experiment]]\nname = "reg-pd"\n[experiment.params]\nduration = 1e9\n'
                             '[[experiment]]\nname = "free-fall"\n[experiment.params]\nduration = 0.1\n')
    code, text = _cli(capsys, "study", "--study", str(study), "--out", str(tmp_path / "o"), "--jobs", "2", *FAST)
    assert code == 2 and "1e+12 steps" in text
    assert json.loads((tmp_path / "o" / "free-fall" / "metrics.json").read_text())["status"] == "ok"


# -- the Python API ---------------------------------------------------------------------------------------------
def test_api_simulate_a_year_is_refused_without_allocating() -> None:
    err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 3.2e7), RunTooLarge)
    assert err.plan.steps == 32_000_000_000 and "3.2e+07 s" in str(err) and isinstance(err, ValueError)


def test_api_simulate_tiny_dt_is_refused_on_steps() -> None:
    err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 10.0, dt=1e-9), RunTooLarge)
    assert "1e+10 steps" in str(err) and "dt up to control_dt" in str(err)


def test_api_python_controller_is_planned_at_its_own_speed() -> None:
    seen: list = []
    with P.observe(seen.append):
        peintre.simulate(ARM, [0.0] * 4, None, 0.01, controller=lambda t, q, qd: np.zeros(4))
    assert seen[0].engine == "python" and seen[0].seconds > seen[0].steps / P.RATES["compiled-dynamic"]


def test_api_python_controller_gets_the_same_time_not_the_same_steps() -> None:
    fn = lambda t, q, qd: np.zeros(4)  # noqa: E731
    err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 1e4, controller=fn), RunTooLarge)
    assert "1e+07 steps exceed the limit of 8e+05 for a Python loop" in str(err) and "h" in str(err)
    with P.limits(max_steps=1e13):
        err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 1e4, controller=fn, max_abs=-1.0),
                        ValueError)  # the arguments are checked first, by name
    assert "max_abs" in str(err)


def test_api_memory_limit_names_the_record_every_that_fits_and_it_fits() -> None:
    with P.limits(max_memory="20K"):
        err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 1.0), RunTooLarge)
        assert "exceed the memory limit of 20.00 KiB" in str(err)
        r = int(re.search(r"record_every = (\d+) or more", str(err)).group(1))
        res = peintre.simulate(ARM, [0.0] * 4, None, 1.0, record_every=r)  # the hint is enough
        with pytest.raises(RunTooLarge):
            peintre.simulate(ARM, [0.0] * 4, None, 1.0, record_every=r - 1)  # and the smallest
    assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(1.0) and res.meta["record_every"] == r


def test_api_batch_memory_limit_suggests_record_every_and_it_works() -> None:
    q0s = np.zeros((50, 4))
    with P.limits(max_memory="2M"):
        err = _no_alloc(lambda: peintre.simulate_batch(ARM, q0s, None, 1.0), RunTooLarge)
        assert "record_every > 1" in str(err) and "50 x 1001 x 4" in str(err)
        out = peintre.simulate_batch(ARM, q0s, None, 1.0, record_every=100)
    assert out.q.shape == (50, 11, 4)


def test_api_batch_out_of_reach_task_space_controller() -> None:
    ctrl = peintre.TaskSpaceOneLayer(peintre.Circle((3.0, 0.0), 0.5, 1.0))
    err = _no_alloc(lambda: peintre.simulate_batch(ARM, np.zeros((2, 4)), None, 1.0, controller=ctrl), Infeasible)
    assert "100.0 %" in str(err) and err.findings[0].check == "reach"


def test_api_kinematic_out_of_reach_carries_findings() -> None:
    task = EndEffectorTask(peintre.Circle((0.5, 0.5), 5.0, 10.0))
    err = _no_alloc(lambda: peintre.simulate_kinematic(ARM, task, [0.5] * 4), Infeasible)
    assert isinstance(err, ConfigError) and err.findings[0].severity is P.Severity.FAILED
    assert "4.528 m from the base" in str(err)


def test_api_kinematic_orientation_puts_the_wrist_out_of_reach() -> None:
    task = EndEffectorTask(peintre.Circle((1.9, 0.0), 0.05, 1.0), orientation=math.pi)  # the tip is in reach
    assert P.reach_findings(ARM, task.trajectory, 1.0) == []
    err = _no_alloc(lambda: peintre.simulate_kinematic(ARM, task, [0.1] * 4), Infeasible)
    assert "the wrist (tip angle 3.14159 rad)" in str(err) and "beyond the reach 1.8 m" in str(err)


def test_api_kinematic_joint_target_outside_its_limits() -> None:
    tasks = [EndEffectorTask(peintre.Circle((0.5, 0.5), 0.3, 1.0)), JointTask(1, 3.0)]
    err = _no_alloc(lambda: peintre.simulate_kinematic(LIMITED, tasks, [0.5] * 4), Infeasible)
    assert "the level-2 target q2 = 3 rad is outside its limits [-2, 2] rad" in str(err)


def test_api_pd_target_outside_its_limits() -> None:
    ctrl = peintre.PD([0.0, 2.5, 0.0, 0.0])
    err = _no_alloc(lambda: peintre.simulate(LIMITED, [0.0] * 4, None, 1.0, controller=ctrl), Infeasible)
    assert "the target q2 = 2.5 rad is outside its limits" in str(err)


def test_api_joint_spline_leaving_the_limits_names_the_time() -> None:
    spline = peintre.JointSpline([0.0] * 4, [0.0, 0.0, 3.0, 0.0], 2.0)
    ctrl = peintre.ComputedTorque(spline)
    err = _no_alloc(lambda: peintre.simulate(LIMITED, [0.0] * 4, None, 2.0, controller=ctrl), Infeasible)
    assert "the reference q3" in str(err) and " at t = " in str(err)


def test_api_torque_limit_below_gravity_at_the_start_only_warns() -> None:
    target = [-math.pi / 2, 0.0, 0.0, 0.0]  # hanging: no gravity torque to hold
    arm = ARM.replace(tau_max=[200.0, 200.0, 200.0, 0.5])
    horizontal = [0.0, 0.0, 0.0, 0.0]  # the last link needs |G4| = 0.98 N m > 0.5 N m
    assert abs(peintre.gravity_vector(arm, horizontal)[3]) > 0.5
    res = peintre.simulate(arm, horizontal, None, 0.05, controller=peintre.PDGravity(target))
    assert any("gravity at the start" in w and "sags" in w for w in res.meta["warnings"])


def test_api_pure_p_gains_with_torque_limits_warn_instead_of_refusing() -> None:
    arm = ARM.replace(tau_max=[200.0] * 4)
    ctrl = peintre.PD([0.1] * 4, gains=(3000.0, 0.0))
    with pytest.raises(Infeasible, match="add damping"):
        peintre.simulate(ARM, [0.0] * 4, None, 1.0, dt=1e-2, controller=ctrl)
    res = peintre.simulate(arm, [0.0] * 4, None, 1.0, dt=1e-2, controller=ctrl, ignore_errors=True)
    assert any("slowly unstable" in w or "unstable" in w for w in res.meta["warnings"])


def test_api_path_along_the_boundary_warns() -> None:
    c = peintre.Circle((0.0, 0.0), 2.0, 1.0)
    with P.allow():
        f = P.reach_findings(ARM, c, 1.0)
    assert f[0].severity is P.Severity.WARNING and "along the workspace boundary" in f[0].message


def test_api_allow_lets_a_run_go_and_says_so() -> None:
    task = EndEffectorTask(peintre.Circle((0.5, 0.5), 5.0, 0.2))
    with P.allow("reach"):
        res = peintre.simulate_kinematic(ARM, task, [0.5] * 4)
    assert any("allowed on purpose" in w for w in res.meta["warnings"])


@pytest.mark.parametrize(("kw", "match"), [({"max_steps": -1}, "integration steps >= 1"),
                                           ({"max_memory": "x"}, "positive")])
def test_api_bad_limits_are_config_errors(kw: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        with P.limits(**kw):
            pass


def test_api_contradictory_options_still_fail_by_name_before_the_plan() -> None:
    with pytest.raises(ConfigError, match="control_dt"):
        peintre.simulate(ARM, [0.0] * 4, None, 1e9, dt=1e-2, control_dt=1e-3)
    with pytest.raises(ConfigError, match="record_every"):
        peintre.simulate_batch(ARM, np.zeros((2, 4)), None, 1e9, record_every=0)


@pytest.mark.parametrize("name", ["task-space-two-layer", "task-space-one-layer", "task-space-hqp-torque"])
def test_task_space_experiments_refuse_a_circle_out_of_reach_before_their_ik(name):
    """The IK of the start would fail as an experiment failure (exit 1); the circle's reach is checked first."""
    from peintre.experiments import registry

    with pytest.raises(Infeasible, match=r"out of reach .* 100\.0 % of the run"):
        registry.get(name).run(peintre.PlanarArm.default(), radius=5.0)


# -- record_every and the progress bar ---------------------------------------------------------------------------
@pytest.mark.parametrize(("value", "shown", "expected"), [
    ("0", "got 0", "whole number of samples >= 1"), ("-5", "got -5", "whole number of samples >= 1"),
    # not an integer at all: refused by the experiment's declared type (record_every: int)
    ("2.5", "got 2.5", "expected an integer"), ('"ten"', "got the str 'ten'", "expected an integer"),
    ("true", "got the bool True", "expected an integer")])
def test_cli_record_every_that_is_not_a_whole_positive_number_exits_2(tmp_path, capsys, value: str,
                                                                       shown: str, expected: str) -> None:
    code, text = _cli(capsys, "run", "free-fall", "--set", f"record_every={value}", "--set", "duration=0.1",
                      "--out", str(tmp_path), *FAST)
    assert code == 2 and "record_every" in text and expected in text and shown in text
    saved = json.loads((tmp_path / "free-fall" / "metrics.json").read_text())  # the failure is on record
    assert saved["status"] == "failed" and "record_every" in saved["error"]
    assert not (tmp_path / "free-fall" / "data.npz").exists()  # and no results pretend it ran


@pytest.mark.parametrize(("setting", "said"), [("record_every=0", "are kept"), ('duration="abc"', "are kept"),
                                               ("dt=-1e-3", "are kept"), ("no_such_parameter=1", "known: dt")])
def test_cli_a_bad_value_keeps_an_earlier_runs_results(tmp_path, capsys, setting: str, said: str) -> None:
    before = _earlier(tmp_path, "free-fall")
    code, text = _cli(capsys, "run", "free-fall", "--set", setting, "--out", str(tmp_path), *FAST)
    assert code == 2 and setting.split("=")[0] in text and said in text  # an unknown name: refused by the parser
    assert _kept(tmp_path, "free-fall", before)  # a typo does not cost the results already written


@pytest.mark.parametrize("value", [0, -1, 1.5, math.nan, True, "7", None])
def test_api_bad_record_every_is_refused_by_name_before_allocating(value) -> None:  # noqa: ANN001
    calls: list[float] = []

    def fn(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        calls.append(t)
        return np.zeros(4)

    err = _no_alloc(lambda: peintre.simulate(ARM, [0.0] * 4, None, 1e4, controller=fn, record_every=value,
                                             engine="python"), ConfigError)
    assert "record_every" in str(err) and isinstance(err, ValueError) and calls == []  # the loop never started
    circle = peintre.Circle((0.5, 0.5), 0.5, 1e4)
    err = _no_alloc(lambda: peintre.simulate_kinematic(ARM, EndEffectorTask(circle), [0.5] * 4, record_every=value),
                    ConfigError)
    assert "whole number of samples" in str(err)


def test_cli_record_every_larger_than_the_run_warns_and_keeps_the_first_and_last(tmp_path, capsys) -> None:
    args = ("run", "free-fall", "--set", "duration=0.05", "--set", "record_every=1000000", "--out", str(tmp_path),
            *FAST)
    code, text = _cli(capsys, *args)
    assert code == 0 and "exceeds the run (50 control ticks)" in text and "first and the last" in text
    saved = json.loads((tmp_path / "free-fall" / "metrics.json").read_text())
    assert saved["status"] == "warning" and any("record_every" in w for w in saved["warnings"])
    with np.load(tmp_path / "free-fall" / "data.npz") as data:
        assert data["t"].tolist() == [0.0, 0.05]
    code, _ = _cli(capsys, *args, "--strict")
    assert code == 1 and (tmp_path / "free-fall" / "data.npz").exists()


def test_cli_refused_for_memory_then_allowed_with_the_record_every_it_names(tmp_path, capsys) -> None:
    before = _earlier(tmp_path, "free-fall")
    base = ("run", "free-fall", "--set", "duration=200", "--max-memory", "16M", "--out", str(tmp_path), *FAST)
    code, text = _cli(capsys, *base)
    assert code == 2 and "exceed the memory limit of 16.00 MiB" in text
    every = int(re.search(r"record_every = (\d+) or more", text).group(1))
    assert 2 <= every <= 20 and _kept(tmp_path, "free-fall", before)
    code, text = _cli(capsys, *base, "--set", f"record_every={every}")
    assert code == 0, text
    with np.load(tmp_path / "free-fall" / "data.npz") as data:
        t = data["t"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(200.0) and t.shape[0] == -(-200_000 // every) + 1
    saved = json.loads((tmp_path / "free-fall" / "metrics.json").read_text())
    # zero torque: the balance over the recorded samples is max |E - E(0)|, exact at those samples
    assert saved["parameters"]["record_every"] == every and 0 < saved["metrics"]["energy_drift_rel"] < 1e-3


def test_api_kinematic_refused_for_memory_then_allowed_with_record_every() -> None:
    circle = peintre.Circle((0.5, 0.5), 0.5, 2.0)
    q0 = [0.5] * 4
    run = lambda **kw: peintre.simulate_kinematic(ARM, EndEffectorTask(circle), q0, engine="python", **kw)  # noqa: E731
    with P.limits(max_memory="256K"):
        err = _no_alloc(run, RunTooLarge)
        every = int(re.search(r"record_every = (\d+) or more", str(err)).group(1))
        res = run(record_every=every)
        with pytest.raises(RunTooLarge):
            run(record_every=every - 1)
    assert 2 <= every <= 8 and res.meta["record_every"] == every and res.t[-1] == pytest.approx(2.0)
    # the compiled loop's half-step path table (2K, kept per step) is over that limit whatever record_every
    with P.limits(max_memory="256K"):
        err = _no_alloc(lambda: peintre.simulate_kinematic(ARM, EndEffectorTask(circle), q0, record_every=every),
                        RunTooLarge)
    assert "record_every cannot help" in str(err) and "desired path's evaluation" in str(err)


def test_python_engine_with_record_every_matches_the_compiled_rows_and_is_planned_as_python() -> None:
    ctrl = peintre.PD([0.2, -0.1, 0.1, 0.0], gains=(50.0, 10.0))
    seen: list = []
    with P.observe(seen.append), P.allow("gains"):
        a = peintre.simulate(ARM, [0.0] * 4, None, 0.1, controller=ctrl, record_every=3, engine="python")
        b = peintre.simulate(ARM, [0.0] * 4, None, 0.1, controller=ctrl, record_every=3)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.n_samples == 35 and seen[0].samples == 35 and seen[0].record_every == 3


def test_cli_progress_is_not_drawn_when_stderr_is_not_a_terminal(tmp_path, capsys, monkeypatch) -> None:
    from peintre.simulation import progress

    monkeypatch.setattr(progress, "DELAY", 0.0)  # a bar at once, for any run ...
    monkeypatch.setattr(progress, "MIN_LEFT", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.001)
    code, text = _cli(capsys, "run", "free-fall", "--set", "duration=2", "--set", "dt=1e-5", "--out", str(tmp_path),
                      *FAST)
    assert code == 0 and "ticks/s" not in text and "\r" not in capsys.readouterr().err  # ... but not on a pipe
    assert json.loads((tmp_path / "free-fall" / "metrics.json").read_text())["status"] == "ok"


def test_cli_progress_on_a_terminal_ends_at_the_last_tick_and_the_results_are_written(tmp_path, capsys,
                                                                                     monkeypatch) -> None:
    import io
    import sys

    from peintre.simulation import progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    term = Terminal()
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "MIN_LEFT", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.001)
    monkeypatch.setattr(sys, "stderr", term)
    code = main(["run", "free-fall", "--set", "duration=2", "--set", "dt=1e-5", "--out", str(tmp_path), *FAST])
    frames = [f for f in term.getvalue().split("\r") if "ticks" in f]
    assert code == 0 and frames and "2000/2000 ticks" in frames[-1] and "ticks/s" in frames[-1]
    assert (tmp_path / "free-fall" / "data.npz").exists()
