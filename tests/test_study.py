"""The study runner and report: failures isolated, files whole, parameters validated."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from peintre import PlanarArm, Result
from peintre.errors import ConfigError, SimulationDiverged
from peintre.experiments import registry
from peintre.experiments.registry import Outcome
from peintre.study import ExperimentSpec, StudySpec, load_study, parse_study, run_experiment, run_study, write_report
from peintre.study.config import default_study_path


def _fake_result(arm: PlanarArm, k: int = 11) -> Result:
    t = np.linspace(0.0, 1.0, k)
    q = np.outer(t, np.ones(arm.n)) * 0.3
    return Result(t=t, q=q, qd=np.full_like(q, 0.3), arm=arm, meta={"integrator": "rk4", "dt": 0.1})


@pytest.fixture
def fakes():
    """Register throwaway experiments for the duration of a test."""
    added = []

    def add(name, fn, part="dynamics"):
        registry.experiment(name, part=part, title=f"fake {name}", equation="x = y")(fn)
        added.append(name)

    yield add
    for n in added:
        registry.EXPERIMENTS.pop(n, None)


def _good(arm, *, gain=1.0):
    return Outcome(_fake_result(arm), {"gain_seen": gain, "task_error_max": 1e-3 * gain}, ("a note",))


def _bad(arm, *, when=0.5):
    raise SimulationDiverged(
        f"diverged at t = {when} s in qd[3]", result=_fake_result(arm, 6), time=when, variable="qd", joint=3
    )


def _crash(arm, *, x=1):
    return [][x]  # an IndexError from deep inside: must be reported, not propagated


def test_one_failing_experiment_does_not_stop_the_others(tmp_path, fakes):
    fakes("fake-good", _good)
    fakes("fake-bad", _bad)
    fakes("fake-crash", _crash)
    spec = parse_study({"experiment": [{"name": "fake-good"}, {"name": "fake-bad"}, {"name": "fake-crash"},
                                       {"name": "fake-good", "id": "again", "params": {"gain": 2.0}}]})
    arm = PlanarArm.default()
    reps = run_study(spec, arm, tmp_path, video=(), figures=False, jobs=1)
    assert [r.status for r in reps] == ["ok", "failed", "failed", "ok"]
    assert "SimulationDiverged" in reps[1].error and "qd[3]" in reps[1].error
    assert "IndexError" in reps[2].error
    assert reps[3].metrics["gain_seen"] == 2.0
    # the partial result of the diverged run is kept, and its metrics.json says it failed
    assert (tmp_path / "fake-bad" / "data.npz").exists()
    m = json.loads((tmp_path / "fake-bad" / "metrics.json").read_text())
    assert m["status"] == "failed" and "diverged" in m["error"]
    page = write_report(reps, tmp_path, title="t")
    html = page.read_text()
    assert "Failed experiments" in html and "fake-bad" in html and "fake-crash" in html
    assert not list(tmp_path.glob(".staging-*")) and not list(tmp_path.glob(".old-*"))


def test_rerun_into_the_same_folder_replaces_each_folder_whole(tmp_path, fakes):
    fakes("fake-good", _good)
    arm = PlanarArm.default()
    run_experiment(ExperimentSpec("fake-good", "x", {"gain": 1.0}), arm, tmp_path, video=(), figures=False)
    (tmp_path / "x" / "stale.txt").write_text("from the first run")
    run_experiment(ExperimentSpec("fake-good", "x", {"gain": 3.0}), arm, tmp_path, video=(), figures=False)
    m = json.loads((tmp_path / "x" / "metrics.json").read_text())
    assert m["metrics"]["gain_seen"] == 3.0
    assert not (tmp_path / "x" / "stale.txt").exists()


def test_unknown_parameter_is_a_config_error_with_a_hint(fakes):
    fakes("fake-good", _good)
    with pytest.raises(ConfigError, match="did you mean 'gain'"):
        parse_study({"experiment": [{"name": "fake-good", "params": {"gian": 2}}]}, source="s.toml")
    with pytest.raises(ConfigError, match="s.toml: experiment\\[0\\].name"):
        parse_study({"experiment": [{"name": "fake-godo"}]}, source="s.toml")
    with pytest.raises(ConfigError, match="used twice"):
        parse_study({"experiment": [{"name": "fake-good"}, {"name": "fake-good"}]})
    with pytest.raises(ConfigError, match="did you mean 'params'"):
        parse_study({"experiment": [{"name": "fake-good", "parms": {}}]})
    with pytest.raises(ConfigError, match="at least one"):
        parse_study({"title": "empty"})


def test_study_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("title = 'x'\n[[experiment]\nname = 1\n")
    with pytest.raises(ConfigError, match="bad.toml: malformed TOML"):
        load_study(bad)
    with pytest.raises(ConfigError, match="no such study file"):
        load_study(tmp_path / "missing.toml")
    typed = tmp_path / "typed.toml"
    typed.write_text("[[experiment]]\nname = 3\n")
    with pytest.raises(ConfigError, match="typed.toml: experiment\\[0\\].name: expected an experiment name"):
        load_study(typed)


def test_only_rejects_unknown_names(tmp_path, fakes):
    fakes("fake-good", _good)
    spec = parse_study({"experiment": [{"name": "fake-good"}]})
    with pytest.raises(ConfigError, match="did you mean fake-good"):
        run_study(spec, PlanarArm.default(), tmp_path, only=["fake-goo"], video=(), figures=False, jobs=1)


def test_default_study_covers_every_experiment():
    data = tomllib.loads(default_study_path().read_text())
    listed = {e["name"] for e in data["experiment"]}
    registered = set(registry.load_all())
    assert registered, "no experiment is registered"
    assert registered <= listed, f"not in the default study: {sorted(registered - listed)}"
    spec = load_study()  # and it validates against the registry
    assert isinstance(spec, StudySpec) and len(spec.experiments) >= len(registered)


@pytest.mark.parametrize("name", ["ik-nullspace", "ik-priority", "reg-pd-gravity", "track-computed-torque",
                                  "task-space-one-layer"])
def test_a_users_robot_replaces_the_default_arm(name):
    """The 7-link shipped robot runs the study's experiments: joint-vector defaults adapt, and say so."""
    from peintre.description import load_robot

    arm = load_robot("planar-7r")
    out = registry.get(name).run(arm)
    assert out.result.n_joints == 7
    assert any("adapted to this 7-joint arm" in n for n in out.notes)
    assert np.all(np.isfinite(out.result.q))


def test_user_values_are_never_adapted():
    from peintre.description import load_robot

    arm = load_robot("planar-7r")
    with pytest.raises(ConfigError, match="7"):
        registry.get("reg-pd").run(arm, q0=[0.0, 0.1, 0.2, 0.3])
    assert registry.adapt_defaults({"q0": [1.0] * 4}, 4) == {}
