"""Hostile sweeps: sizes, extreme and non-finite values, infeasible ranges, contradictory options, a folder
that is a file, a resume with another spec, specs of the wrong type. Each case asserts the exit code, what
the message names, and that the chunk files already in DIR/results are all there, unchanged."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from peintre.cli import main
from peintre.errors import ConfigError, Infeasible, RunTooLarge
from peintre.simulation import plan
from peintre.sweeps import parse_spec, sweep
from peintre.sweeps.design import make_design
from peintre.sweeps.preflight import plan_sweep
from peintre.sweeps.storage import read_results
from test_sweep import _toml  # the spec as a TOML text (NaN and infinities too)

SHORT = {"duration": 0.02, "spline_duration": 0.02}
BASE = {"experiment": "track-computed-torque", "metrics": ["joint_error_max", "diverged"], "fixed": SHORT,
        "factors": {"omega": [10.0, 20.0, 30.0]}, "chunk_size": 1}


def _snapshot(out: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((out / "results").iterdir())}


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished sweep of BASE: three chunk files."""
    out = tmp_path_factory.mktemp("hostile") / "done"
    sweep(BASE, out, scheduler="inline", report=False)
    assert len(_snapshot(out)) == 3
    return out


@pytest.fixture
def existing(finished: Path, tmp_path: Path) -> tuple[Path, dict[str, str]]:
    """A copy of the finished sweep (its folder, its chunk files' hashes) for a case to aim at."""
    out = tmp_path / "sweep"
    shutil.copytree(finished, out)
    return out, _snapshot(out)


def _cli(tmp_path: Path, spec: dict | str, out: Path, *options: str) -> int:
    path = tmp_path / "spec.toml"
    path.write_text(spec if isinstance(spec, str) else _toml(spec))
    return main(["sweep", str(path), "--out", str(out), "--quiet", *options])


def _refused(capsys: pytest.CaptureFixture, code: int, *needles: str, expect: int = 2) -> str:
    err = capsys.readouterr().err
    assert code == expect, err
    for n in needles:
        assert n in err, (n, err)
    return err


SIZES = [
    # 1e6 points of 1000 s at 1 kHz: 1e12 robot-steps, refused by the plan with the total and the option
    ({**BASE, "design": "random", "samples": 10**6, "chunk_size": 10, "factors": {"omega": {"uniform": [10.0, 40.0]}},
      "fixed": {"duration": 1000.0, "spline_duration": 1.0}}, (), ("1e+12 robot-steps", "--max-steps", "steps")),
    # 1e12 samples: refused before the design is drawn (it would take 7 TiB)
    ({**BASE, "design": "random", "samples": 10**12, "factors": {"omega": {"uniform": [10.0, 40.0]}}}, (),
     ("samples:", "1e+12 points", "--max-steps")),
    # a grid of 1e13 points with the steps limit raised: refused because listing it takes 436 TiB
    ({**BASE, "factors": {"omega": {"linspace": [10.0, 40.0, 100000]}, "payload": {"linspace": [0.0, 1.0, 100000]},
                          "sensor_noise": {"linspace": [0.0, 1e-3, 1000]}}}, ("--max-steps", "1e20"),
     ("factors:", "1e+13 points", "memory limit", "TiB")),
    # one point of 1e9 s: refused by its probe before its reference table (TiB) is allocated
    ({**BASE, "fixed": {"spline_duration": 0.02}, "factors": {"duration": [0.02, 1e9]}}, (),
     ("factors.duration", "1e+09", "steps exceed")),
    # chunks too large for the memory (noise tables): refused naming chunk_size and --max-memory
    ({**BASE, "design": "random", "samples": 200000, "chunk_size": 200000,
      "fixed": {"duration": 1.0, "spline_duration": 1.0}, "factors": {"sensor_noise": {"uniform": [0.0, 1e-3]}}}, (),
     ("chunk_size", "GiB a chunk", "--max-memory", "no trajectory is stored")),
    # the limits given on the command line apply to the sweep as to `peintre run`
    (BASE, ("--max-steps", "10"), ("3 points", "of at least 20 control periods", "exceed the limit of 10",
                                   "--max-steps")),
    (BASE, ("--max-steps", "50"), ("factors:", "3 points", "60 robot-steps", "exceed the limit of 50")),
    (BASE, ("--max-memory", "1K"), ("memory limit of 1.00 KiB", "--max-memory")),
    (BASE, ("--max-memory", "lots"), ("--max-memory", "'lots'")),
]


@pytest.mark.parametrize(("spec", "options", "needles"), SIZES)
def test_sizes_are_refused_before_any_work(spec: dict, options: tuple, needles: tuple, tmp_path: Path,
                                           existing: tuple[Path, dict], capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline", *options), *needles)
    assert _snapshot(out) == before


VALUES = [
    ({"duration": [0.02, 0.0]}, "factors.duration", "0.0"),
    ({"duration": [0.0, 0.02]}, "factors.duration", "0.0"),  # the first level: still named, not "fixed"
    ({"dt": [1e-3, -1e-3]}, "factors.dt", "-0.001"),
    ({"control_dt": [1e-3, 0.0]}, "factors.control_dt", "0.0"),
    ({"omega": [10.0, float("nan")]}, "factors.omega[1]", "nan"),  # refused by its declared type: the level named
    ({"omega": [10.0, float("inf")]}, "factors.omega", "inf"),
    ({"payload": [0.0, float("-inf")]}, "factors.payload", "-inf"),
    ({"payload": {"uniform": [0.0, float("nan")]}}, "factors.payload.uniform", "nan"),
]


@pytest.mark.parametrize(("factors", "key", "value"), VALUES)
def test_zero_negative_and_non_finite_values_are_named(factors: dict, key: str, value: str, tmp_path: Path,
                                                       existing: tuple[Path, dict],
                                                       capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    spec = {**BASE, "factors": factors} | ({"design": "random", "samples": 4} if "uniform" in str(factors) else {})
    if "duration" in factors:
        spec["fixed"] = {"spline_duration": 0.02}
    err = _refused(capsys, _cli(tmp_path, spec, out), f"{key}:", value)
    assert "Traceback" not in err
    assert _snapshot(out) == before


def test_a_range_where_every_point_is_unstable_is_refused(tmp_path: Path, existing: tuple[Path, dict],
                                                          capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    spec = {**BASE, "factors": {"omega": [5000.0, 8000.0]}}
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline"), "gains:", "every one of the 2 points",
             "Kd h / m = 10", "--allow-infeasible")
    assert _snapshot(out) == before


def test_a_range_where_no_target_can_be_held_is_refused(tmp_path: Path, existing: tuple[Path, dict],
                                                        capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    spec = {"experiment": "reg-pd-gravity", "metrics": ["steady_state_error"], "fixed": {"duration": 0.02},
            "factors": {"tau_max": [0.5, 1.0]}}
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline"), "torque:", "every one of the 2 points",
             "the target cannot be held", "tau_max")
    assert _snapshot(out) == before


def test_some_infeasible_points_are_rows_not_a_refusal(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Points `peintre run` would refuse run in a sweep and are reported; --strict makes that exit 1."""
    spec = {**BASE, "factors": {"omega": [20.0, 5000.0]}}
    out = tmp_path / "some"
    err = _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline"),
                   "1 of 2 points would be refused by `peintre run` (gains 1)", "rows to report", expect=0)
    assert "Kd h / m = 10" in err
    t = read_results(out)
    assert t.num_rows == 2 and t.column("diverged").to_pylist() == [False, True]
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline", "--strict"), "gains 1", expect=1)
    assert read_results(out).num_rows == 2  # the rerun resumed: nothing lost, nothing recomputed


def test_allow_infeasible_runs_an_all_refused_range(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    spec = {**BASE, "factors": {"omega": [5000.0, 8000.0]}}
    out = tmp_path / "allowed"
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline", "--allow-infeasible"),
             "2 would run with a warning (gains 2)", expect=0)
    assert read_results(out).column("diverged").to_pylist() == [True, True]


OPTIONS = [
    (("--workers", "0"), "workers:", ">= 1, got 0"),
    (("--workers", "-2"), "workers:", ">= 1, got -2"),
    (("--workers", "two"), "--workers", "invalid int value"),
    (("--scheduler", "tcp://127.0.0.1:9", "--workers", "2"), "workers:", "drop --workers or --scheduler"),
    (("--scheduler", "inline", "--workers", "2"), "workers:", "--scheduler inline runs in this process"),
]


@pytest.mark.parametrize(("options", "key", "needle"), OPTIONS)
def test_contradictory_options_are_refused(options: tuple, key: str, needle: str, tmp_path: Path,
                                           existing: tuple[Path, dict], capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    _refused(capsys, _cli(tmp_path, BASE, out, *options), key, needle)
    assert _snapshot(out) == before


def test_an_output_folder_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "results.parquet"
    out.write_bytes(b"precious")
    _refused(capsys, _cli(tmp_path, BASE, out, "--scheduler", "inline"), "out:", "is a file, not a folder")
    assert out.read_bytes() == b"precious"


def test_a_resume_with_a_changed_spec_keeps_the_chunks(tmp_path: Path, existing: tuple[Path, dict],
                                                       capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    spec = {**BASE, "factors": {"omega": [10.0, 20.0, 31.0]}}
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline"), "out:", "belongs to another sweep",
             "3 chunk files are kept", "choose another --out")
    assert _snapshot(out) == before
    spec = {**BASE, "chunk_size": 2}  # the same points, chunked otherwise: the stored chunking is kept
    _refused(capsys, _cli(tmp_path, spec, out, "--scheduler", "inline"), "chunk_size:", "started with chunk_size = 1")
    assert _snapshot(out) == before


def test_a_damaged_manifest_is_named_and_the_chunks_kept(tmp_path: Path, existing: tuple[Path, dict],
                                                         capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    (out / "sweep.json").write_text("{not json")
    _refused(capsys, _cli(tmp_path, BASE, out, "--scheduler", "inline"), "out:", "is not a sweep manifest")
    assert _snapshot(out) == before


WRONG = [
    ('experiment = 5\nmetrics = ["joint_error_max"]\n[factors]\nomega = [10.0]\n', "experiment:", "expected str"),
    ('[[experiment]]\nname = "x"\n', "experiment:", "expected str"),
    ('experiment = "track-computed-torque"\nmetrics = "joint_error_max"\n[factors]\nomega = [10.0]\n', "metrics:",
     "expected a non-empty list"),
    ('experiment = "track-computed-torque"\nmetrics = ["joint_error_max"]\nfactors = "omega"\n', "factors:",
     "expected a table"),
    ('experiment = "ik-pinv"\nmetrics = ["joint_error_max"]\n[factors]\nradius = [0.5]\n', "experiment:",
     "cannot be swept"),
    ("\x00\x01 not toml", "spec.toml", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "key", "needle"), WRONG)
def test_a_spec_of_the_wrong_type(text: str, key: str, needle: str, tmp_path: Path, existing: tuple[Path, dict],
                                  capsys: pytest.CaptureFixture) -> None:
    out, before = existing
    _refused(capsys, _cli(tmp_path, text, out), key, needle)
    assert _snapshot(out) == before


def test_a_folder_given_as_the_spec(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code = main(["sweep", str(tmp_path), "--out", str(tmp_path / "o"), "--quiet"])
    _refused(capsys, code, "cannot be read as a sweep file")
    assert not (tmp_path / "o").exists()


def test_the_python_api_refuses_the_same_way(tmp_path: Path, existing: tuple[Path, dict]) -> None:
    out, before = existing
    with pytest.raises(ConfigError, match="expected a table, got int"):
        sweep(42, out, scheduler="inline")  # type: ignore[arg-type]
    with pytest.raises(Infeasible, match="every one of the 2 points"):
        sweep({**BASE, "factors": {"omega": [5000.0, 8000.0]}}, out, scheduler="inline")
    with plan.limits(max_steps=50), pytest.raises(RunTooLarge, match="exceed the limit of 50"):
        sweep({**BASE, "factors": {"omega": [10.0, 20.0, 30.0, 40.0]}}, out, scheduler="inline")
    with pytest.raises(ConfigError, match="workers"):
        sweep(BASE, out, scheduler="inline", workers=2)
    assert _snapshot(out) == before


def test_the_plan_counts_match_peintre_runs_own_preflight() -> None:
    """The sweep's per-point verdicts against the preflight of the experiment run point by point."""
    from peintre.experiments import registry
    from peintre.model import PlanarArm

    spec = parse_spec({**BASE, "factors": {"omega": [20.0, 600.0, 5000.0], "payload": [0.0, 2.0]}})
    design = make_design(spec)
    p = plan_sweep(spec, design, 2)
    assert (p.n_points, p.robot_steps, p.steps, p.checked) == (6, 6 * 20, 6 * 20, 6)
    exp = registry.get("track-computed-torque")
    refused = 0
    for i in range(design.n):
        try:
            exp.run(PlanarArm.default(), **SHORT, **{k: v for k, v in design.point(i).items() if k != "seed"})
        except Infeasible:
            refused += 1
    assert 0 < p.n_refused == refused < 6
