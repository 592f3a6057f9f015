"""Every command of the CLI, its outputs and its errors (exit codes 0, 1, 2), without tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from peintre import PlanarArm, Result
from peintre.cli import main
from peintre.errors import SimulationDiverged
from peintre.experiments import registry
from peintre.experiments.registry import Outcome


def _result(arm: PlanarArm) -> Result:
    t = np.linspace(0.0, 1.0, 11)
    q = np.outer(t, np.ones(arm.n)) * 0.3
    return Result(t=t, q=q, qd=np.full_like(q, 0.3), arm=arm)


@pytest.fixture
def fake_experiments():
    def good(arm, *, gain=1.0):
        return Outcome(_result(arm), {"gain_seen": gain})

    def bad(arm, *, when=0.5):
        raise SimulationDiverged("diverged at t = 0.5 s in qd[3]", result=_result(arm), time=when)

    registry.experiment("cli-good", part="dynamics", title="good")(good)
    registry.experiment("cli-bad", part="dynamics", title="bad")(bad)
    yield
    registry.EXPERIMENTS.pop("cli-good", None)
    registry.EXPERIMENTS.pop("cli-bad", None)


def test_help_and_no_command(capsys):
    assert main(["--help"]) == 0
    assert "study" in capsys.readouterr().out
    assert main([]) == 2


def test_unknown_command_is_usage_error(capsys):
    assert main(["frobnicate"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_list_json(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, dict)
    assert main(["list"]) == 0


def test_run_ok_failed_and_bad_parameters(tmp_path, capsys, fake_experiments):
    out = tmp_path / "o"
    assert main(["run", "cli-good", "--set", "gain=2.5", "--out", str(out), "--no-video", "--no-figures",
                 "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["metrics"]["gain_seen"] == 2.5 and rep["status"] == "ok"
    assert json.loads((out / "cli-good" / "metrics.json").read_text())["params"]["gain"] == 2.5
    assert main(["run", "cli-bad", "--out", str(out), "--no-video", "--no-figures"]) == 1
    assert main(["run", "cli-good", "--set", "gian=2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'gain'" in err and "Traceback" not in err
    assert main(["run", "cli-good", "--set", "novalue", "--out", str(out)]) == 2
    assert main(["run", "no-such-experiment", "--out", str(out)]) == 2


def test_run_with_a_bad_robot_file(tmp_path, capsys, fake_experiments):
    bad = tmp_path / "arm.toml"
    bad.write_text("[[link]]\nlength = -1.0\nmass = 1.0\n")
    assert main(["run", "cli-good", "--robot", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "arm.toml" in err and "length" in err and "Traceback" not in err
    assert main(["run", "cli-good", "--robot", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 2


def test_study_with_a_failure_exits_1_and_reports_it(tmp_path, capsys, fake_experiments):
    study = tmp_path / "s.toml"
    study.write_text('title = "mini"\n[[experiment]]\nname = "cli-good"\n[[experiment]]\nname = "cli-bad"\n')
    out = tmp_path / "out"
    code = main(["study", "--study", str(study), "--out", str(out), "--no-video", "--no-figures", "--jobs", "1"])
    assert code == 1
    page = (out / "report.html").read_text()
    assert "cli-bad" in page and "Failed experiments" in page
    summary = json.loads((out / "study.json").read_text())
    assert [e["status"] for e in summary["experiments"]] == ["ok", "failed"]
    code = main(["study", "--study", str(study), "--out", str(out), "--only", "cli-good", "--no-video",
                 "--no-figures", "--jobs", "1"])
    assert code == 0
    assert main(["study", "--study", str(study), "--out", str(out), "--only", "cli-goo", "--jobs", "1"]) == 2
    assert main(["study", "--study", str(study), "--video", "avi", "--out", str(out)]) == 2


def test_robot_show_and_urdf(tmp_path, capsys):
    assert main(["robot", "show"]) == 0
    assert "peintre-4r" in capsys.readouterr().out
    target = tmp_path / "arm.urdf"
    assert main(["robot", "urdf", "--out", str(target)]) == 0
    assert target.read_text().lstrip().startswith("<")
    assert main(["robot", "show", str(tmp_path / "missing.toml")]) == 2


def test_animate_errors(tmp_path, capsys):
    assert main(["animate", str(tmp_path / "nothing.npz")]) == 2
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    assert main(["animate", str(junk)]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_python_dash_m_and_console_script():
    out = subprocess.run([sys.executable, "-m", "peintre", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and "peintre" in out.stdout


def test_animate_a_saved_result(tmp_path, capsys):
    from peintre.io import save_result

    arm = PlanarArm.default()
    data = save_result(_result(arm), tmp_path / "data.npz")
    assert main(["animate", str(data), "--fps", "5"]) == 0
    gif = tmp_path / "animation.gif"
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 6  # 1 s at 5 fps, both ends included
    assert main(["animate", str(tmp_path), "--out", str(tmp_path / "a.mp4"), "--fps", "5"]) == 0
    assert (tmp_path / "a.mp4").stat().st_size > 0


def test_derive_latex(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PEINTRE_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "dyn.tex"
    assert main(["derive", "--n", "2", "--latex", str(out)]) == 0
    tex = out.read_text()
    assert "m_{2}" in tex and "\\dot{q}_{1}" in tex
    assert main(["derive", "--n", "2"]) == 0
    assert "m_{1}" in capsys.readouterr().out
