"""The study under interrupts, concurrent runs and reruns: nothing half-written, nothing lost, same numbers."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from peintre import PlanarArm
from peintre.io import load_result
from peintre.study import ExperimentSpec, run_experiment

TIMING_KEYS = {"wall_time_s", "compile_time_s"}


def _check_folder_whole(folder: Path) -> None:
    m = json.loads((folder / "metrics.json").read_text())
    assert m["status"] in ("ok", "warning", "failed")
    r = load_result(folder / "data.npz")
    assert r.n_samples > 0 and np.all(np.isfinite(r.q))
    for png in folder.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _study_cmd(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "peintre", "study", "--out", str(out), *extra]


def test_interrupt_mid_study_keeps_finished_experiments_whole(tmp_path):
    out = tmp_path / "study"
    proc = subprocess.Popen(_study_cmd(out, "--no-video", "--jobs", "2"), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    seen = []
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            seen.append(line)
            if ": ok" in line:  # one experiment is finished, the others are running
                os.killpg(proc.pid, signal.SIGINT)
                break
        rest, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, "".join(seen) + rest
    assert "interrupted" in rest
    folders = [p for p in out.iterdir() if p.is_dir()]
    assert folders, "the finished experiment is missing"
    assert not [p for p in out.iterdir() if p.name.startswith((".staging-", ".old-"))]
    for f in folders:
        _check_folder_whole(f)
    summary = json.loads((out / "study.json").read_text())
    assert summary["interrupted"] is True
    assert {e["id"] for e in summary["experiments"]} == {f.name for f in folders}
    assert "was interrupted" in (out / "report.html").read_text()


def test_two_runs_into_the_same_folder_do_not_corrupt_each_other(tmp_path):
    out = tmp_path / "shared"
    cmd = _study_cmd(out, "--only", "ik-pinv", "reg-pd", "free-fall", "--no-video", "--jobs", "1")
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for _ in range(2)]
    for p in procs:
        p.communicate(timeout=300)
        assert p.returncode == 0
    for name in ("ik-pinv", "reg-pd", "free-fall"):
        _check_folder_whole(out / name)
    assert not [p for p in out.iterdir() if p.name.startswith((".staging-", ".old-"))]
    assert not list(out.rglob("*.tmp"))
    json.loads((out / "study.json").read_text())


@pytest.mark.parametrize("name", ["ik-priority", "track-computed-torque", "free-fall"])
def test_same_experiment_twice_gives_bit_identical_metrics_and_data(tmp_path, name):
    arm = PlanarArm.default()
    a = run_experiment(ExperimentSpec(name, name), arm, tmp_path / "a", video=(), figures=False)
    b = run_experiment(ExperimentSpec(name, name), arm, tmp_path / "b", video=(), figures=False)
    assert a.ok and b.ok, (a.error, b.error)
    ma = {k: v for k, v in a.metrics.items() if k not in TIMING_KEYS}
    mb = {k: v for k, v in b.metrics.items() if k not in TIMING_KEYS}
    assert json.dumps(ma, sort_keys=True) == json.dumps(mb, sort_keys=True)
    with np.load(tmp_path / "a" / name / "data.npz") as za, np.load(tmp_path / "b" / name / "data.npz") as zb:
        arrays = [k for k in za.files if k != "__header__"]
        assert arrays == [k for k in zb.files if k != "__header__"]
        for k in arrays:
            assert za[k].tobytes() == zb[k].tobytes(), k

