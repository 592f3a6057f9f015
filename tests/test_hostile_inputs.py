"""Bad input tried as a demanding user would (issue 25), one table per class: output paths, numbers past
their range, integers that are not, damaged files, physics no body has, API types, metrics that claim an
event the run did not show, and the messages. Each case asserts the exit code (or the exception class,
which is also the built-in a Python user catches), the words of the message, and that what was written
before is all there, unchanged.

Earlier suites cover the rest: tests/test_hostile.py (API arrays, robot files), tests/test_hostile_preflight.py
(sizes and feasibility of a run), tests/test_hostile_sweep.py (sizes and options of a sweep).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import peintre
import peintre.viz
from peintre import Circle, Gains, JointSpline, PlanarArm, simulate, simulate_kinematic
from peintre.cli import main
from peintre.control import PD
from peintre.description import robot_from_toml, robot_to_toml
from peintre.description.mjcf import from_mjcf
from peintre.description.urdf import from_urdf, to_urdf
from peintre.errors import (
    ArgumentTypeError,
    ConfigError,
    DamagedFile,
    OutputPathError,
    PeintreError,
    ShapeError,
)
from peintre.experiments import registry
from peintre.io import load_result
from peintre.metrics.control import settling_time, steady_state_error
from peintre.results import Result
from peintre.trajectory import Polyline
from test_sweep import _toml  # a sweep spec as TOML text

ARM = PlanarArm.default()
FAST = ["--no-video", "--no-figures"]
Q = [0.1, 0.5, 0.5, 0.5]
SHORT = {"duration": 0.02, "spline_duration": 0.02}
SWEEP = {"experiment": "track-computed-torque", "metrics": ["joint_error_max", "diverged"], "fixed": SHORT,
         "factors": {"omega": [10.0, 20.0, 30.0]}, "chunk_size": 1}


# ================================================================================================
# helpers: what was there before, and a refusal's words
# ================================================================================================
def tree(root: Path) -> dict[str, str]:
    """Every file under ``root`` (hidden ones too) and the hash of its bytes."""
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def kept(before: dict[str, str], root: Path) -> list[str]:
    """The files of ``before`` that are gone or changed (empty: nothing written before was lost)."""
    now = tree(root)
    return [k for k, h in before.items() if now.get(k) != h]


def cli(capsys: pytest.CaptureFixture, *argv: str) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, " ".join((cap.out + cap.err).split())


def said(text: str, *needles: str) -> None:
    for n in needles:
        assert n in text, (n, text)
    assert "Traceback" not in text, text


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished ``peintre run reg-pd`` (1 s, long enough to settle): its folder, data.npz and metrics.json."""
    out = tmp_path_factory.mktemp("earlier") / "runs"
    assert main(["run", "reg-pd", "--set", "duration=1.0", "--out", str(out), *FAST]) == 0
    assert (out / "reg-pd" / "data.npz").is_file()
    return out


@pytest.fixture
def work(tmp_path: Path, earlier_run: Path) -> Path:
    """A working folder holding earlier outputs: a run's folder, a precious file, a folder with a file."""
    shutil.copytree(earlier_run, tmp_path / "runs")
    (tmp_path / "precious.txt").write_bytes(b"written before: keep me")
    (tmp_path / "folder").mkdir()
    (tmp_path / "folder" / "old.urdf").write_text("<robot name='old'/>")
    (tmp_path / "binary.toml").write_bytes(bytes(range(200, 256)))
    return tmp_path


def _chattr(path: Path, flag: str) -> bool:
    try:
        return subprocess.run(["chattr", flag, str(path)], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@pytest.fixture
def immutable(work: Path):  # noqa: ANN201
    """An immutable folder (``chattr +i``; skipped where the file system or the user cannot set it)."""
    folder = work / "frozen"
    folder.mkdir()
    (folder / "old.txt").write_text("frozen before")
    if not _chattr(folder, "+i"):
        pytest.skip("chattr +i is not available here")
    try:
        probe = folder / "probe"
        probe.write_text("x")  # pragma: no cover - chattr claimed success but the folder is writable
        probe.unlink()
        pytest.skip("chattr +i does not make the folder immutable here")
    except OSError:
        pass
    yield folder
    _chattr(folder, "-i")


def _read_only(monkeypatch: pytest.MonkeyPatch, folder: Path) -> None:
    """``folder`` refuses new files as a read-only folder does (a permission the root user bypasses, so it
    is played here at the system call peintre makes: the creation of a temporary file in the folder)."""
    folder.chmod(0o555)
    import tempfile

    real = tempfile.mkstemp

    def mkstemp(*args, **kw):  # noqa: ANN002, ANN003, ANN202
        if Path(kw.get("dir") or ".").resolve() == folder.resolve():
            raise PermissionError(13, "Permission denied", str(folder))
        return real(*args, **kw)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)


def _spec(path: Path, spec: dict | str) -> Path:
    path.write_text(spec if isinstance(spec, str) else _toml(spec))
    return path


def _closed_port() -> int:
    """A local TCP port where nothing listens (bound, then closed)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ================================================================================================
# 1. output paths: exit 2 before any work, naming the option, the path and what was expected
# ================================================================================================
# (id, argv with {F} a file, {FS} a path under it, {D} a folder, then the words)
OUT_PATHS = [
    ("run-onto-a-file", ["run", "reg-pd", "--out", "{F}", *FAST], ["--out:", "precious.txt is a file, not a folder",
                                                                   "the file is left as it is"]),
    ("run-under-a-file", ["run", "reg-pd", "--out", "{FS}", *FAST], ["--out:", "lies under", "precious.txt, which "
                                                                     "is a file"]),
    ("study-onto-a-file", ["study", "--only", "reg-pd", "--out", "{F}", *FAST], ["--out:", "is a file, not a folder"]),
    ("study-under-a-file", ["study", "--only", "reg-pd", "--out", "{FS}", *FAST], ["--out:", "lies under"]),
    ("robot-urdf-onto-a-folder", ["robot", "urdf", "--out", "{D}"], ["--out:", "folder is a folder: expected the name "
                                                                     "of a file to write"]),
    ("robot-toml-onto-a-folder", ["robot", "toml", "--out", "{D}"], ["--out:", "is a folder"]),
    ("robot-urdf-under-a-file", ["robot", "urdf", "--out", "{FS}"], ["--out:", "lies under"]),
    ("robot-toml-under-a-file", ["robot", "toml", "--out", "{FS}"], ["--out:", "lies under"]),
    ("sweep-onto-a-file", ["sweep", "{SPEC}", "--out", "{F}", "--scheduler", "inline", "--quiet"],
     ["spec.toml: out:", "is a file, not a folder"]),
    ("sweep-under-a-file", ["sweep", "{SPEC}", "--out", "{FS}", "--scheduler", "inline", "--quiet"],
     ["spec.toml: out:", "lies under"]),
    ("animate-onto-a-folder", ["animate", "{RUN}", "--out", "{D}"], ["--out:", "is a folder"]),
    ("animate-under-a-file", ["animate", "{RUN}", "--out", "{FS}"], ["--out:", "lies under"]),
    ("derive-latex-onto-a-folder", ["derive", "--n", "2", "--latex", "{D}"], ["--latex:", "is a folder"]),
]


def _argv(work: Path, argv: list[str]) -> list[str]:
    subs = {"{F}": work / "precious.txt", "{FS}": work / "precious.txt" / "out", "{D}": work / "folder",
            "{SPEC}": _spec(work / "spec.toml", SWEEP), "{RUN}": work / "runs" / "reg-pd"}
    return [str(subs.get(a, a)) for a in argv]


@pytest.mark.parametrize(("argv", "words"), [c[1:] for c in OUT_PATHS], ids=[c[0] for c in OUT_PATHS])
def test_an_output_path_that_cannot_be_written_exits_2_and_keeps_everything(work: Path, capsys, argv, words) -> None:
    argv = _argv(work, argv)
    before = tree(work)
    code, text = cli(capsys, *argv)
    assert code == 2, text
    said(text, *words)
    assert kept(before, work) == []
    assert set(tree(work)) == set(before)  # and nothing new: refused before any work


IMMUTABLE = [
    ("run", ["run", "reg-pd", "--out", "{I}", *FAST]),
    ("study", ["study", "--only", "reg-pd", "--out", "{I}", *FAST]),
    ("robot-urdf", ["robot", "urdf", "--out", "{I}/arm.urdf"]),
    ("robot-toml", ["robot", "toml", "--out", "{I}/arm.toml"]),
    ("sweep", ["sweep", "{SPEC}", "--out", "{I}", "--scheduler", "inline", "--quiet"]),
    ("animate", ["animate", "{RUN}", "--out", "{I}/a.gif"]),
]


@pytest.mark.parametrize("argv", [c[1] for c in IMMUTABLE], ids=[c[0] for c in IMMUTABLE])
def test_an_immutable_folder_exits_2_naming_it(work: Path, immutable: Path, capsys, argv) -> None:
    argv = [a.replace("{I}", str(immutable)) for a in _argv(work, argv)]
    before = tree(work)
    code, text = cli(capsys, *argv)
    assert code == 2, text
    said(text, f"cannot write into the folder {immutable}", "Operation not permitted", "expected a folder this user "
         "can write to")
    assert kept(before, work) == [] and set(tree(work)) == set(before)


def test_an_immutable_file_to_replace_is_kept_and_named(work: Path, capsys) -> None:
    target = work / "folder" / "old.urdf"
    if not _chattr(target, "+i"):
        pytest.skip("chattr +i is not available here")
    try:
        before = tree(work)
        code, text = cli(capsys, "robot", "urdf", "--out", target)
    finally:
        _chattr(target, "-i")
    assert code == 2, text
    said(text, f"cannot write {target}", "Operation not permitted", "the file it would replace is kept")
    assert kept(before, work) == [] and set(tree(work)) == set(before)  # no temporary left beside it


@pytest.mark.parametrize("argv", [["run", "reg-pd", "--out", "{R}", *FAST], ["robot", "urdf", "--out", "{R}/a.urdf"]],
                         ids=["run", "robot-urdf"])
def test_a_read_only_folder_exits_2_naming_it(work: Path, monkeypatch, capsys, argv) -> None:
    folder = work / "readonly"
    folder.mkdir()
    before = tree(work)
    _read_only(monkeypatch, folder)
    try:
        code, text = cli(capsys, *[a.replace("{R}", str(folder)) for a in argv])
    finally:
        folder.chmod(0o755)
    assert code == 2, text
    said(text, f"cannot write into the folder {folder}", "Permission denied")
    assert kept(before, work) == [] and set(tree(work)) == set(before)


def test_the_api_raises_an_output_path_error_that_is_an_oserror(work: Path) -> None:
    from peintre.io import save_json
    from peintre.study import ExperimentSpec, run_experiment

    before = tree(work)
    with pytest.raises(OSError, match="is a folder"):  # what a Python user catches around a write
        save_json(work / "folder", {"a": 1})
    with pytest.raises(OutputPathError, match="out: .*precious.txt is a file, not a folder") as info:
        run_experiment(ExperimentSpec(name="reg-pd", id="reg-pd"), ARM, work / "precious.txt", video=())
    assert isinstance(info.value, ConfigError) and isinstance(info.value, OSError)
    with pytest.raises(OutputPathError, match="lies under"):
        peintre.sweep(SWEEP, work / "precious.txt" / "sweep", scheduler="inline", report=False)
    assert kept(before, work) == []


# ================================================================================================
# 2. numbers past their range, integers that are not, strings that are no numbers
# ================================================================================================
RUN_VALUES = [
    ("omega-1e300-reg-pd", "reg-pd", "omega=1e300", ["omega:", "1e+300 rad/s", "past the range of a float",
                                                     "expected omega below"]),
    ("omega-1e300-reg-pid", "reg-pid", "omega=1e300", ["omega:", "past the range of a float"]),
    ("omega-1e300-track", "track-computed-torque", "omega=1e300", ["omega:", "past the range of a float"]),
    ("seed-1.5", "reg-pd", "seed=1.5", ["seed:", "expected a whole number >= 0 (a noise seed), got 1.5"]),
    ("seed--1", "reg-pd", "seed=-1", ["seed:", "expected a whole number >= 0 (a noise seed), got -1"]),
    ("seed-string", "reg-pd", 'seed="3"', ["seed:", "got '3'"]),
    ("duration-string", "reg-pd", 'duration="1"', ["duration:", "expected a number (like the default 5.0), got the "
                                                   "str '1'"]),
    ("duration-bool", "reg-pd", "duration=true", ["duration:", "got the bool True"]),
    ("q0-past-the-guard", "reg-pd", "q0=[1e300, 0.0, 0.0, 0.0]", ["q0[0] = 1e+300", "divergence guard"]),
    ("payload-1e300", "reg-pd", "payload=1e300", ["arm: the dynamics of the arm at q0 are past the range of a float",
                                                  "masses up to 1e+300 kg"]),
    ("noise-1e300", "reg-pd", "sensor_noise=1e300", ["sensor_noise: noise levels [1e+300, 0.0] past the divergence "
                                                     "guard"]),
]


@pytest.mark.parametrize(("name", "setting", "words"), [c[1:] for c in RUN_VALUES], ids=[c[0] for c in RUN_VALUES])
def test_run_refuses_a_value_by_name_and_keeps_the_earlier_results(work: Path, capsys, name, setting, words) -> None:
    out = work / "runs"
    if name != "reg-pd":
        assert main(["run", name, "--set", "duration=0.05", "--out", str(out), *FAST]) == 0
        capsys.readouterr()
    before = tree(work)
    code, text = cli(capsys, "run", name, "--set", "sensor_noise=1e-3", "--set", setting, "--out", out, *FAST)
    assert code == 2, text  # a bad input, not "an experiment failed"
    said(text, *words, "are kept (a bad input does not replace them)")
    assert kept(before, work) == []


SWEEP_VALUES = [
    ("omega-1e300-factor", {"factors": {"omega": [10.0, 1e300]}}, ["factors.omega", "1e+300", "past the range"]),
    ("omega-1e300-fixed", {"fixed": {**SHORT, "omega": 1e300}, "factors": {"payload": [0.0, 1.0]}},
     ["omega", "past the range"]),
    ("seed-1.5-factor", {"factors": {"seed": [1.5]}}, ["factors.seed[0]", "whole number >= 0", "1.5"]),
    ("seed--1-factor", {"factors": {"seed": [2, -1]}}, ["factors.seed[1]", "got -1"]),
    ("seed--1-fixed", {"fixed": {**SHORT, "seed": -1}}, ["fixed.seed", "got -1"]),
    ("seed--1-design", {"seed": -1, "design": "random", "samples": 2, "factors": {"omega": {"uniform": [10.0, 20.0]}}},
     ["seed:", "got -1"]),
    ("seed-integers-below-0", {"design": "random", "samples": 2, "factors": {"seed": {"integers": [-5, 5]}}},
     ["factors.seed.integers", "low = -5"]),
    ("payload-1e300-factor", {"factors": {"payload": [0.0, 1e300]}}, ["factors.payload", "1e+300 is refused",
                                                                     "past the range of a float"]),
    ("noise-1e300-fixed", {"fixed": {**SHORT, "sensor_noise": 1e300}}, ["sensor_noise: noise levels [1e+300, 0.0] "
                                                                        "past the divergence guard"]),
    ("q-start-past-the-guard-factor", {"factors": {"q_start": [[1e300, 0.0, 0.0, 0.0]]}},
     ["factors.q_start", "1e+300", "divergence guard"]),
    ("robot-file-impossible", {"robot": "impossible.urdf"}, ["spec.toml: robot:", "impossible.urdf: link 'link1'",
                                                              "triangle inequality"]),
]


@pytest.mark.parametrize(("change", "words"), [c[1:] for c in SWEEP_VALUES], ids=[c[0] for c in SWEEP_VALUES])
def test_a_sweep_refuses_a_value_in_its_preflight_naming_the_file(work: Path, capsys, change, words) -> None:
    (work / "impossible.urdf").write_text(_urdf_with('ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'))
    spec = _spec(work / "spec.toml", {**SWEEP, **change})
    before = tree(work)
    code, text = cli(capsys, "sweep", spec, "--out", work / "sweep", "--scheduler", "inline", "--quiet")
    assert code == 2, text
    said(text, "spec.toml:", *words)
    assert kept(before, work) == [] and not (work / "sweep").exists()


@pytest.mark.parametrize(("change", "cls", "match"), [
    ({"seed": 1.5}, ConfigError, "seed: expected int, got float 1.5"),
    ({"seed": -1}, ConfigError, "seed: expected a whole number >= 0"),
    ({"factors": {"seed": [1.5]}}, ConfigError, r"factors.seed\[0\]: expected a whole number >= 0"),
], ids=["seed-1.5", "seed--1", "seed-factor-1.5"])
def test_the_sweep_api_refuses_the_same_values(tmp_path: Path, change, cls, match) -> None:
    with pytest.raises(cls, match=match):
        peintre.sweep({**SWEEP, **change}, tmp_path / "s", scheduler="inline", report=False)
    assert not (tmp_path / "s").exists()


API_VALUES = [
    ("simulate-seed-1.5", lambda: simulate(ARM, Q, None, 0.01, sensor_noise=1e-3, seed=1.5), ConfigError,
     "seed: expected a whole number >= 0 (a noise seed), got 1.5"),
    ("simulate-seed--1-without-noise", lambda: simulate(ARM, Q, None, 0.01, seed=-1), ConfigError, "got -1"),
    ("simulate-seed-string", lambda: simulate(ARM, Q, None, 0.01, seed="3"), ArgumentTypeError, "got '3' (str)"),
    ("simulate-duration-string", lambda: simulate(ARM, Q, None, "0.01"), ArgumentTypeError,
     "duration: expected a number, got '0.01' (str)"),
    ("simulate-dt-bool", lambda: simulate(ARM, Q, None, 0.01, dt=True), ArgumentTypeError, "dt: expected a number"),
    ("circle-radius-string", lambda: Circle((1.0, 0.5), radius="0.2"), ArgumentTypeError, "radius: expected a number"),
    ("circle-turns-string", lambda: Circle((1.0, 0.5), 0.2, turns="2"), ArgumentTypeError, "turns: expected a number"),
    ("circle-turns-nan", lambda: Circle((1.0, 0.5), 0.2, turns=math.nan), ShapeError,
     "turns: expected a positive finite number, got nan"),
    ("circle-phi0-inf", lambda: Circle((1.0, 0.5), 0.2, phi0=math.inf), ShapeError, "phi0: expected a finite angle"),
    ("circle-direction-true", lambda: Circle((1.0, 0.5), 0.2, direction=True), ConfigError,
     "direction: expected 1 or -1, got True"),
    ("polyline-complex", lambda: Polyline([(0.0, 0.0), (1j, 1.0)]), ArgumentTypeError,
     "points: expected real numbers, got complex values"),
    ("polyline-ragged", lambda: Polyline([(0.0, 0.0), (1.0,)]), ConfigError, "points: expected at least 2 finite"),
    ("experiment-duration-string", lambda: registry.get("reg-pd").parameters(ARM, duration="1"), ConfigError,
     "duration: expected a number"),
    ("experiment-gain-nan", lambda: registry.get("reg-pd").parameters(ARM, omega=math.nan), ShapeError,
     "omega: expected a number, got nan"),
    ("gains-omega-1e300", lambda: Gains.from_frequency(1e300, 1.0, inertia="unit"), ConfigError,
     "omega: 1e+300 rad/s (zeta = 1) gives gains past the range of a float"),
    ("simulate-payload-1e300", lambda: simulate(ARM.with_payload(1e300), Q, None, 0.01), ConfigError,
     "past the range of a float"),
    ("simulate-q0-past-the-guard", lambda: simulate(ARM, [1e11, 0, 0, 0], None, 0.01), ConfigError,
     "q0: q0[0] = 1e+11: expected a start within the divergence guard"),
]


@pytest.mark.parametrize(("call", "cls", "words"), [c[1:] for c in API_VALUES], ids=[c[0] for c in API_VALUES])
def test_the_api_refuses_a_value_with_a_peintre_error_of_the_builtin_kind(call, cls, words) -> None:
    with pytest.raises(cls) as info:
        call()
    said(str(info.value), words)
    assert isinstance(info.value, PeintreError)
    assert isinstance(info.value, TypeError if cls is ArgumentTypeError else ValueError)


# ================================================================================================
# 3. damaged files: refused by name (npz), set aside and run again (a sweep's chunk)
# ================================================================================================
def _truncated(p: Path) -> None:
    p.write_bytes(p.read_bytes()[:3000])


def _junk(p: Path) -> None:
    p.write_bytes(b"not a zip, not an npz")


def _without_q(p: Path) -> None:
    with zipfile.ZipFile(p) as z:
        members = {n: z.read(n) for n in z.namelist() if n != "q.npy"}
    with zipfile.ZipFile(p, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)


def _bit_flipped(p: Path) -> None:
    data = bytearray(p.read_bytes())
    with zipfile.ZipFile(p) as z:
        info = z.getinfo("q.npy")
    h = info.header_offset  # the local header: 30 bytes, the name, the extra field, then the compressed bytes
    start = h + 30 + int.from_bytes(data[h + 26:h + 28], "little") + int.from_bytes(data[h + 28:h + 30], "little")
    data[start + info.compress_size // 2] ^= 0xFF
    p.write_bytes(bytes(data))


DAMAGED_NPZ = [
    ("truncated", _truncated, "not an npz archive (truncated, damaged or another kind of file)"),
    ("junk", _junk, "not an npz archive"),
    ("no-q-array", _without_q, "holds no 'q' array"),
    ("bit-flipped", _bit_flipped, "cannot be read"),
]


@pytest.mark.parametrize(("damage", "words"), [c[1:] for c in DAMAGED_NPZ], ids=[c[0] for c in DAMAGED_NPZ])
def test_animate_refuses_a_damaged_npz_by_name(work: Path, capsys, damage, words) -> None:
    data = work / "runs" / "reg-pd" / "data.npz"
    damage(data)
    before = tree(work)
    code, text = cli(capsys, "animate", data)
    assert code == 2, text
    said(text, f"{data}:", words, "expected a data.npz written by peintre")
    assert kept(before, work) == [] and set(tree(work)) == set(before)  # no animation.gif beside it
    with pytest.raises(DamagedFile, match=re.escape(words)) as info:
        load_result(data)
    assert isinstance(info.value, OSError) and isinstance(info.value, ValueError)


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "done"
    peintre.sweep(SWEEP, out, scheduler="inline", report=False)
    return out


def _rows(out: Path, c: int) -> list:
    import pyarrow.parquet as pq

    return pq.read_table(out / "results" / f"chunk-{c:06d}.parquet").to_pylist()


def _cut(p: Path) -> None:
    p.write_bytes(p.read_bytes()[:100])


def _another_chunk(p: Path) -> None:
    shutil.copy(p.with_name("chunk-000000.parquet"), p)


def _emptied(p: Path) -> None:
    p.write_bytes(b"")


DAMAGED_CHUNK = [
    ("truncated", _cut, "Parquet magic bytes not found"),
    ("another-chunks-rows", _another_chunk, "not the points of this chunk"),
    ("empty", _emptied, "is damaged"),
]


@pytest.mark.parametrize(("damage", "words"), [c[1:] for c in DAMAGED_CHUNK], ids=[c[0] for c in DAMAGED_CHUNK])
def test_a_damaged_chunk_is_set_aside_by_name_and_run_again(tmp_path: Path, finished_sweep: Path, capsys, damage,
                                                            words) -> None:
    out = tmp_path / "sweep"
    shutil.copytree(finished_sweep, out)
    want = _rows(out, 1)
    chunk = out / "results" / "chunk-000001.parquet"
    damage(chunk)
    damaged, others = chunk.read_bytes(), {c: (out / "results" / f"chunk-{c:06d}.parquet").read_bytes() for c in (0, 2)}
    code, text = cli(capsys, "sweep", _spec(tmp_path / "spec.toml", SWEEP), "--out", out, "--scheduler", "inline",
                     "--quiet")
    assert code == 0, text
    said(text, f"note: {chunk} is damaged", words, "kept as .damaged-chunk-000001.parquet", "the chunk is run again",
         "1 chunks run, 2 already done")
    assert (out / "results" / ".damaged-chunk-000001.parquet").read_bytes() == damaged  # kept, not deleted
    assert _rows(out, 1) == want  # the same points and metrics again (a run is deterministic)
    assert all((out / "results" / f"chunk-{c:06d}.parquet").read_bytes() == b for c, b in others.items())


SCHEDULERS = [
    ("closed-port", "tcp://127.0.0.1:{port}", ["no Dask scheduler answers at 127.0.0.1:{port}", "Connection refused",
                                               "nothing was written"]),
    ("closed-port-no-scheme", "127.0.0.1:{port}", ["no Dask scheduler answers"]),
    ("http-scheme", "http://127.0.0.1:{port}", ["is not an address", "tcp://127.0.0.1:8786"]),
    ("port-out-of-range", "tcp://127.0.0.1:99999", ["is not an address"]),
    ("words", "my laptop", ["'my laptop' is not an address", "or 'inline'"]),
]


@pytest.mark.parametrize(("address", "words"), [c[1:] for c in SCHEDULERS], ids=[c[0] for c in SCHEDULERS])
def test_a_bad_or_unreachable_scheduler_is_refused_quickly_before_sweep_json(tmp_path: Path, finished_sweep: Path,
                                                                            capsys, address, words) -> None:
    port = _closed_port()
    address = address.format(port=port)
    new, resumed = tmp_path / "new", tmp_path / "resumed"
    shutil.copytree(finished_sweep, resumed)
    before = tree(resumed)
    spec = _spec(tmp_path / "spec.toml", SWEEP)
    for out in (new, resumed):
        t0 = time.perf_counter()
        code, text = cli(capsys, "sweep", spec, "--out", out, "--scheduler", address, "--quiet")
        assert code == 2 and time.perf_counter() - t0 < 10.0, text
        said(text, "spec.toml: scheduler: --scheduler", address, *[w.format(port=port) for w in words])
    assert not new.exists()  # no sweep.json, no folder
    assert kept(before, resumed) == [] and set(tree(resumed)) == set(before)
    with pytest.raises(ConfigError, match="scheduler"):
        peintre.sweep(SWEEP, new, scheduler=f"tcp://127.0.0.1:{port}", report=False)


# ================================================================================================
# 4. physics no body has: the same rules and words for URDF, MJCF and TOML
# ================================================================================================
def _urdf_with(inertia: str, rpy: str = "0 0 0", *, massless: bool = False) -> str:
    text = to_urdf(ARM)
    text = re.sub(r"<inertia [^>]*/>", f"<inertia {inertia} />", text, count=1)
    text = re.sub(r'(<inertial>\s*<origin xyz="[^"]*" rpy=")[^"]*"', rf'\g<1>{rpy}"', text, count=1)
    return re.sub(r'<mass value="[^"]*" ?/>', '<mass value="0" />', text) if massless else text


def _mjcf_with(inertial: str) -> str:
    return (f'<mujoco><worldbody><body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/>'
            f'<inertial pos="0.5 0 0" mass="1" {inertial}/><site name="tip" pos="1 0 0"/></body></worldbody>'
            '</mujoco>')


TRIANGLE = "break the triangle inequality a + b >= c: no rigid body has them"
NOT_PSD = "is not positive semi-definite"
PHYSICS = [
    ("urdf-triangle", lambda: from_urdf(_urdf_with('ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"')),
     ["link 'link1'", "<inertial>", "(1, 1, 3) kg m^2", TRIANGLE]),
    ("urdf-not-psd", lambda: from_urdf(_urdf_with('ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"')),
     ["link 'link1'", NOT_PSD, "(-1, 1, 3)"]),
    ("urdf-negative-moment", lambda: from_urdf(_urdf_with('ixx="-0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"')),
     [NOT_PSD, "negative moment of inertia"]),
    ("urdf-triangle-in-a-rotated-frame",  # the rule holds in every frame: a rotation keeps the principal moments
     lambda: from_urdf(_urdf_with('ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"', rpy="0.3 1.1 -0.4")),
     ["link 'link1'", TRIANGLE]),
    ("urdf-massless", lambda: from_urdf(_urdf_with('ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', massless=True)),
     ["every link has zero mass: expected at least one positive mass"]),
    ("mjcf-triangle", lambda: from_mjcf(_mjcf_with('diaginertia="0.01 0.01 0.05"')),
     ["body 'l1'", "<inertial>", "(0.01, 0.01, 0.05) kg m^2", TRIANGLE]),
    ("mjcf-not-psd", lambda: from_mjcf(_mjcf_with('fullinertia="1 1 1 2 0 0"')), ["body 'l1'", NOT_PSD, "(-1, 1, 3)"]),
    ("mjcf-negative-moment", lambda: from_mjcf(_mjcf_with('diaginertia="0.01 -0.01 0.01"')),
     [NOT_PSD, "negative moment of inertia"]),
    ("toml-massless", lambda: robot_from_toml("[[link]]\nlength = 1.0\nmass = 0.0\n[[link]]\nlength = 0.5\n"
                                              "mass = 0.0\n"),
     ["link[*].mass", "every link has zero mass: expected at least one positive mass"]),
    ("urdf-writer-massless", lambda: to_urdf(PlanarArm.from_bars([1.0, 1.0], [0.0, 0.0])),
     ["masses: every link has zero mass", "could not be read back"]),
    ("toml-writer-massless", lambda: robot_to_toml(PlanarArm.from_bars([1.0], [0.0])),
     ["every link has zero mass"]),
]


@pytest.mark.parametrize(("load", "words"), [c[1:] for c in PHYSICS], ids=[c[0] for c in PHYSICS])
def test_a_body_that_cannot_exist_is_refused_with_the_same_words_in_every_format(load, words) -> None:
    with pytest.raises(ConfigError) as info:
        load()
    said(str(info.value), *words)


def test_a_physical_tensor_in_a_rotated_frame_is_taken(capsys) -> None:
    arm = from_urdf(_urdf_with('ixx="0.2" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.1"', rpy="0.3 1.1 -0.4"))
    assert arm.inertia[0] > 0  # the rules refuse no real body: a flat or rotated one is fine


@pytest.mark.parametrize("kind", ["urdf", "mjcf"])
def test_robot_show_refuses_an_impossible_body_by_file(work: Path, capsys, kind: str) -> None:
    path = work / f"arm.{'urdf' if kind == 'urdf' else 'xml'}"
    path.write_text(_urdf_with('ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"') if kind == "urdf"
                    else _mjcf_with('diaginertia="0.01 0.01 0.05"'))
    before = tree(work)
    code, text = cli(capsys, "robot", "urdf", path, "--out", work / "folder" / "old.urdf")
    assert code == 2, text
    said(text, f"{path}:", TRIANGLE)
    assert kept(before, work) == []  # the old URDF of that name is kept


# ================================================================================================
# 5. API types
# ================================================================================================
COMPLEX = np.array([0.1 + 1e-20j, 0.0, 0.0, 0.0])
API_TYPES = [
    ("fk-complex-array", lambda: peintre.forward_kinematics(ARM, COMPLEX), ArgumentTypeError,
     "q: expected real numbers, got complex values"),
    ("jacobian-complex-list", lambda: peintre.jacobian(ARM, COMPLEX.tolist()), ArgumentTypeError, "complex values"),
    ("mass-matrix-complex", lambda: peintre.mass_matrix(ARM, COMPLEX), ArgumentTypeError, "complex values"),
    ("inverse-dynamics-complex-qdd", lambda: peintre.inverse_dynamics(ARM, Q, Q, COMPLEX), ArgumentTypeError,
     "qdd: expected real numbers"),
    ("simulate-complex-q0", lambda: simulate(ARM, COMPLEX, None, 0.01), ArgumentTypeError, "q0: expected real numbers"),
    ("pd-3-joint-target", lambda: simulate(ARM, Q, None, 0.01, controller=PD([0.0, 0.0, 0.0])), ShapeError,
     r"reference: expected shape \(4,\), got \(3,\)"),
    ("spline-3-joints", lambda: simulate(ARM, Q, None, 0.01, controller=PD(JointSpline([0, 0, 0], [1, 1, 1], 1.0))),
     ShapeError, "reference q_d: .* one value per joint of the 4-joint arm, got 3 joint values \\(JointSpline\\)"),
    ("metric-3-joint-target", lambda: steady_state_error(simulate(ARM, Q, None, 0.01), [0.0, 0.0, 0.0]), ShapeError,
     r"q_d: expected shape \(\.\.\., 4\)"),
    ("metric-complex-target", lambda: steady_state_error(simulate(ARM, Q, None, 0.01), [0, 0, 0, 1j]),
     ArgumentTypeError, "q_d: expected real numbers"),
    ("circle-as-the-tasks", lambda: simulate_kinematic(ARM, Circle((1.0, 0.5), 0.2), Q, duration=0.1),
     ArgumentTypeError, "tasks: expected a Task or a sequence of Tasks, got Circle.*is a trajectory, not a task; wrap "
     "it in one, e.g. EndEffectorTask"),
    ("number-as-the-tasks", lambda: simulate_kinematic(ARM, 3.0, Q, duration=0.1), ArgumentTypeError,
     "tasks: expected a Task or a sequence of Tasks, got 3.0"),
    ("arm-complex-lengths", lambda: PlanarArm(lengths=np.array([1.0 + 1j]), masses=[1.0], com=[0.5], inertia=[0.1]),
     ArgumentTypeError, "lengths: expected real numbers, got complex values"),
    ("from-bars-masses-string", lambda: PlanarArm.from_bars([1.0], "x"), ConfigError, "masses: expected numbers"),
    ("from-bars-complex", lambda: PlanarArm.from_bars([1.0 + 1j], [1.0]), ArgumentTypeError,
     "lengths: expected real numbers"),
    ("from-bars-widths-for-another-n", lambda: PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0], width=[0.1] * 3),
     ConfigError, "width: width has 3 values for 2 links"),
    ("save-result-of-a-string", lambda: peintre.io.save_result("x", "/nonexistent/r.npz"), ArgumentTypeError,
     "result: expected a Result, got str"),
    ("sweep-out-a-number", lambda: peintre.sweep(SWEEP, 123, scheduler="inline"), ArgumentTypeError,
     "out: expected a folder path, got int 123"),
    ("animate-fps-string", lambda: peintre.viz.animate(simulate(ARM, Q, None, 0.01), "/nonexistent/a.gif", fps="25"),
     ArgumentTypeError, "fps: expected a number, got '25' (str)"),
]


@pytest.mark.parametrize(("call", "cls", "match"), [c[1:] for c in API_TYPES], ids=[c[0] for c in API_TYPES])
def test_an_argument_of_the_wrong_type_or_size_is_refused_by_name(call, cls, match) -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way: refused, never made real
        with pytest.raises(cls) as info:
            call()
    assert re.search(match, str(info.value)) or match in str(info.value), (match, str(info.value))
    assert isinstance(info.value, TypeError if cls is ArgumentTypeError else ValueError)


def test_real_input_still_takes_the_fast_path_and_ints_the_checked_one() -> None:
    q = np.array(Q)
    fk = peintre.forward_kinematics
    assert np.array_equal(fk(ARM, [1, 0, 0, 0]), fk(ARM, [1.0, 0, 0, 0]))
    f32 = q.astype(np.float32)
    assert np.array_equal(peintre.mass_matrix(ARM, f32), peintre.mass_matrix(ARM, f32.astype(float)))


# ================================================================================================
# 6. metrics that claim what a run did not show
# ================================================================================================
def test_reg_pd_cut_short_says_not_reached_and_is_no_ok(work: Path, capsys) -> None:
    out = work / "short"
    code, text = cli(capsys, "run", "reg-pd", "--set", "duration=0.1", "--out", out, *FAST)
    assert code == 0, text
    said(text, "reg-pd: warning", "settling_time: not reached within the 0.1 s run", "not of a steady state")
    saved = json.loads((out / "reg-pd" / "metrics.json").read_text())
    assert saved["status"] == "warning" and saved["metrics"]["settling_time"] == "inf"
    assert any("not reached" in w for w in saved["warnings"])
    code, text = cli(capsys, "run", "reg-pd", "--set", "duration=0.1", "--out", out, "--strict", *FAST)
    assert code == 1, text  # --strict: a warning fails the run


def test_a_run_long_enough_to_settle_still_reports_its_settling_time(work: Path) -> None:
    saved = json.loads((work / "runs" / "reg-pd" / "metrics.json").read_text())
    assert saved["status"] == "ok" and 0 < saved["metrics"]["settling_time"] < 0.9  # before the last 10 %


@pytest.mark.parametrize(("q", "want"), [
    ([0.0, 0.9, 1.0], math.inf),  # inside its own band at the last sample only: not seen to settle
    ([0.0, 0.9, 1.0, 1.0, 1.0], 2.0),
    ([0.0, 0.5, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.5], math.inf),  # leaves the band at the end
], ids=["cut-short", "settled", "leaves-at-the-end"])
def test_settling_time_counts_only_what_the_run_shows(q: list, want: float) -> None:
    r = Result(t=np.arange(len(q), dtype=float), q=np.array(q)[:, None], qd=np.zeros((len(q), 1)))
    assert settling_time(r) == want


def test_the_sweep_kernel_says_not_reached_like_the_metric(tmp_path: Path) -> None:
    spec = {"experiment": "reg-pd", "metrics": ["settling_time", "steady_state_error"],
            "factors": {"duration": [0.1, 1.5]}}
    run = peintre.sweep(spec, tmp_path / "s", scheduler="inline", report=False)
    from peintre.sweeps.storage import read_results

    rows = {r["duration"]: r for r in read_results(run.out).to_pylist()}
    assert math.isinf(rows[0.1]["settling_time"])
    exp = registry.get("reg-pd").run(ARM, duration=1.5)
    assert rows[1.5]["settling_time"] == pytest.approx(exp.metrics["settling_time"], abs=2e-3)
    assert math.isfinite(rows[1.5]["settling_time"])


# ================================================================================================
# 7. messages
# ================================================================================================
MESSAGES = [
    ("plugin-file", ["run", "reg-pd", "--plugin", "{W}/missing.py"], ["--plugin: no experiment file", "missing.py"],
     "PEINTRE_PLUGINS"),
    ("plugin-module", ["run", "reg-pd", "--plugin", "no_such_module_xyz"], ["--plugin: no experiment module"],
     "PEINTRE_PLUGINS"),
    ("max-steps-word", ["run", "reg-pd", "--max-steps", "abc", "--out", "{W}/o"],
     ["--max-steps: expected a whole number of integration steps >= 1", "got 'abc'"], "bytes"),
    ("max-steps-fraction", ["run", "reg-pd", "--max-steps", "2.5", "--out", "{W}/o"], ["integration steps", "'2.5'"],
     "bytes"),
    ("study-file-not-text", ["study", "--study", "{W}/binary.toml", "--out", "{W}/st", *FAST],
     ["binary.toml: is not a text file (not UTF-8 at byte 0): expected a study TOML file"], "UnicodeDecodeError"),
    ("sweep-workers-0", ["sweep", "{SPEC}", "--out", "{W}/s", "--workers", "0", "--quiet"],
     ["spec.toml: workers: expected a whole number of worker processes >= 1"], None),
    ("sweep-too-many-steps", ["sweep", "{SPEC}", "--out", "{W}/s", "--scheduler", "inline", "--max-steps", "5",
                              "--quiet"], ["spec.toml: factors: refused before starting", "--max-steps"], None),
    ("sweep-workers-and-inline", ["sweep", "{SPEC}", "--out", "{W}/s", "--scheduler", "inline", "--workers", "2",
                                  "--quiet"], ["spec.toml: workers:", "drop --workers or --scheduler"], None),
]


@pytest.mark.parametrize(("argv", "words", "never"), [c[1:] for c in MESSAGES], ids=[c[0] for c in MESSAGES])
def test_a_refusal_speaks_of_what_the_user_gave(work: Path, capsys, argv, words, never) -> None:
    spec = _spec(work / "spec.toml", SWEEP)
    before = tree(work)
    code, text = cli(capsys, *[a.replace("{W}", str(work)).replace("{SPEC}", str(spec)) for a in argv])
    assert code == 2, text
    said(text, *words)
    assert never is None or never not in text, text
    assert kept(before, work) == [] and set(tree(work)) == set(before)


def test_plugins_of_the_environment_are_still_named_by_it(work: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("PEINTRE_PLUGINS", str(work / "gone.py"))
    code, text = cli(capsys, "list")
    assert code == 2 and "PEINTRE_PLUGINS: no experiment file" in text, text


def test_a_sweeps_robot_file_notes_are_printed_as_notes(work: Path, capsys) -> None:
    urdf = Path(__file__).parent / "robots" / "pendulum2_sw_across.urdf"  # read with notes (effort = 0, ...)
    spec = _spec(work / "spec.toml", {**SWEEP, "robot": str(urdf), "factors": {"omega": [10.0]}})
    code, text = cli(capsys, "sweep", spec, "--out", work / "s", "--scheduler", "inline", "--quiet")
    assert code == 0, text
    said(text, "note: ", "effort = 0 read as no limit")  # as `peintre run --robot` prints them
    assert "UrdfWarning" not in text and "warnings.warn" not in text, text


@pytest.mark.skipif(sys.platform != "linux", reason="process groups and SIGINT as on Linux")
def test_ctrl_c_on_a_cluster_sweep_exits_130_without_a_worker_traceback(tmp_path: Path) -> None:
    spec = _spec(tmp_path / "spec.toml", {**SWEEP, "fixed": {"duration": 20.0, "spline_duration": 1.0},
                                          "factors": {"omega": {"linspace": [10.0, 40.0, 1000]}}})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "peintre", "sweep", str(spec), "--out", str(tmp_path / "s"),
                             "--workers", "1", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list((tmp_path / "s" / "results").glob("chunk-*.parquet")):
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: every process of the terminal's group
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = err.decode()
    assert proc.returncode == 130, text
    assert "peintre: interrupted" in text and "Traceback" not in text and "KeyboardInterrupt" not in text, text
    assert not list((tmp_path / "s" / "results").glob(".chunk-*.tmp"))  # finished chunks whole, no temporaries
