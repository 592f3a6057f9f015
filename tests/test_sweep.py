"""Sweeps: every point equals `peintre run` with the same values, the same bits whatever the chunking and the
workers, resume, interrupted and killed-worker runs, divergence as a row, bad specs refused before any work."""

from __future__ import annotations

import json
import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from peintre.cli import main
from peintre.experiments import registry
from peintre.model import PlanarArm
from peintre.sweeps import parse_spec, sweep
from peintre.sweeps.design import make_design
from peintre.sweeps.report import _cell_stats, cells_of
from peintre.sweeps.spec import Factor
from peintre.sweeps.storage import read_results

SHORT = {"duration": 0.2, "spline_duration": 0.2}
TRACK = {
    "experiment": "track-computed-torque",
    "metrics": ["joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms", "diverged",
                "saturated_fraction"],
    "fixed": SHORT,
    "factors": {"omega": [10.0, 40.0], "payload": [0.0, 1.5], "sensor_noise": [0.0, 1e-3],
                "tau_max": [math.inf, 30.0]},
}


def _table(out: Path) -> dict[str, np.ndarray]:
    t = read_results(out)
    return {k: t.column(k).to_numpy(zero_copy_only=False) for k in t.column_names}


def _same_bits(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), k
        else:
            assert np.array_equal(x, y), k


@pytest.fixture(scope="module")
def inline_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "inline"
    sweep(TRACK, out, scheduler="inline", chunk_size=3)
    return out


def test_every_point_equals_the_experiment(inline_run: Path) -> None:
    t = _table(inline_run)
    spec = parse_spec(TRACK)
    exp = registry.get("track-computed-torque")
    arm = PlanarArm.default()
    assert t["index"].tolist() == list(range(16))
    for i in range(16):
        p = {f: (t[f][i].item()) for f in spec.names}
        metrics = exp.run(arm, **SHORT, **p).metrics
        for m in spec.metrics:
            if m in metrics:
                assert t[m][i] == pytest.approx(metrics[m], rel=1e-12, abs=0), (i, m)
    assert not t["diverged"].any()
    assert t["saturated_fraction"][t["tau_max"] == 30.0].max() > 0  # the limit bites somewhere: not a dead factor


def test_a_point_equals_peintre_run_on_the_command_line(inline_run: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture) -> None:
    t = _table(inline_run)
    i = 14  # omega 40, payload 1.5, noise 1e-3, tau_max inf
    sets = [f"{k}={v!r}" for k, v in {**SHORT, "omega": 40.0, "payload": 1.5, "sensor_noise": 1e-3}.items()]
    assert (t["omega"][i], t["payload"][i], t["sensor_noise"][i], t["tau_max"][i]) == (40.0, 1.5, 1e-3, math.inf)
    args = ["run", "track-computed-torque", "--out", str(tmp_path), "--json", "--no-video", "--no-figures"]
    assert main(args + [x for s in sets for x in ("--set", s)]) == 0
    rep = json.loads(capsys.readouterr().out)
    for m in ("joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms"):
        assert t[m][i] == pytest.approx(rep["metrics"][m], rel=1e-12, abs=0)


def test_regulation_metrics_equal_the_experiment(tmp_path: Path) -> None:
    spec = {"experiment": "reg-pid", "metrics": ["steady_state_error", "settling_time", "overshoot", "torque_peak",
                                                  "torque_rms"],
            "fixed": {"duration": 0.3}, "factors": {"omega": [8.0, 20.0], "sensor_noise_qd": [0.0, 1e-2]}}
    sweep(spec, tmp_path, scheduler="inline")
    t = _table(tmp_path)
    exp = registry.get("reg-pid")
    for i in range(4):
        metrics = exp.run(PlanarArm.default(), duration=0.3, omega=float(t["omega"][i]),
                          sensor_noise_qd=float(t["sensor_noise_qd"][i])).metrics
        for m in spec["metrics"]:
            assert t[m][i] == pytest.approx(metrics[m], rel=1e-12, abs=0), (i, m)


def test_same_bits_whatever_the_chunking(inline_run: Path, tmp_path: Path) -> None:
    sweep(TRACK, tmp_path / "one", scheduler="inline", chunk_size=1, report=False)
    sweep(TRACK, tmp_path / "all", scheduler="inline", chunk_size=16, report=False)
    ref = _table(inline_run)
    _same_bits(ref, _table(tmp_path / "one"))
    _same_bits(ref, _table(tmp_path / "all"))


def test_interrupted_sweep_leaves_whole_chunks_and_resumes(inline_run: Path, tmp_path: Path) -> None:
    seen = []

    def stop_after_two(stats) -> None:  # noqa: ANN001
        seen.append(stats.index)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(TRACK, tmp_path, scheduler="inline", chunk_size=3, on_chunk=stop_after_two)
    files = sorted((tmp_path / "results").iterdir())
    assert [f.name for f in files] == ["chunk-000000.parquet", "chunk-000001.parquet"]
    assert all(pq.read_table(f).num_rows == 3 for f in files)  # whole files
    assert not (tmp_path / "sweep.html").exists()
    run = sweep(TRACK, tmp_path, scheduler="inline", chunk_size=3)
    assert (run.chunks_skipped, run.chunks_run) == (2, 4)
    _same_bits(_table(inline_run), _table(tmp_path))
    again = sweep(TRACK, tmp_path, scheduler="inline", report=False)  # the stored chunking is kept
    assert (again.chunks_skipped, again.chunks_run) == (6, 0)


def test_another_spec_in_the_same_folder_is_refused(inline_run: Path) -> None:
    other = {**TRACK, "factors": {"omega": [10.0]}}
    with pytest.raises(ValueError, match="another sweep"):
        sweep(other, inline_run, scheduler="inline")


@pytest.mark.allow_infeasible("gains")  # the experiment alone is refused by the preflight; here it runs and diverges
def test_a_diverging_point_is_a_row(tmp_path: Path) -> None:
    spec = {"experiment": "track-pd-gravity", "metrics": ["joint_error_max", "diverged", "diverged_at"],
            "fixed": SHORT, "factors": {"omega": [20.0, 3000.0]}}
    sweep(spec, tmp_path, scheduler="inline")
    t = _table(tmp_path)
    assert t["diverged"].tolist() == [False, True]
    assert math.isnan(t["joint_error_max"][1]) and 0 < t["diverged_at"][1] <= 0.2
    assert math.isfinite(t["joint_error_max"][0]) and math.isnan(t["diverged_at"][0])
    with pytest.raises(Exception, match="diverged"):  # the experiment itself fails there
        registry.get("track-pd-gravity").run(PlanarArm.default(), **SHORT, omega=3000.0)


@pytest.mark.parametrize(("change", "key"), [
    ({"experiment": "track-nothing"}, "experiment"),
    ({"experiment": "task-space-one-layer"}, "experiment"),
    ({"factors": {"omegaa": [1.0]}}, "factors.omegaa"),
    ({"metrics": ["joint_error_max", "speed"]}, "metrics"),
    ({"factors": {"omega": []}}, "factors.omega"),
    ({"design": "random", "samples": 4, "factors": {"payload": {"uniform": [1.0, 1.0]}}}, "factors.payload.uniform"),
    ({"factors": {"omega": ["fast"]}}, "factors.omega[0]"),
    ({"factors": {"sensor_noise": [0.0, -1.0]}}, "factors.sensor_noise"),
    ({"factors": {"q_start": [[0.0, 1.0]]}}, "factors.q_start[0]"),
    ({"design": "latin", "factors": {"omega": [1.0]}}, "samples"),
    ({"fixed": {"duration": 0.2005}}, "fixed"),
    ({"colour": "red"}, "colour"),
])
def test_a_bad_spec_exits_2_naming_the_key_before_any_work(change: dict, key: str, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture) -> None:
    spec = {**TRACK, **change}
    path = tmp_path / "bad.toml"
    path.write_text(_toml(spec))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{key}:" in err, err
    assert not out.exists()


def _toml(spec: dict) -> str:
    def val(v: object) -> str:
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return json.dumps(v)

    top = [f"{k} = {val(v)}" for k, v in spec.items() if not isinstance(v, dict)]
    tables = [f"[{k}]\n" + "\n".join(f"{a} = {val(b)}" for a, b in v.items()) for k, v in spec.items()
              if isinstance(v, dict)]
    return "\n".join(top + tables) + "\n"


def test_designs() -> None:
    base = {"experiment": "track-computed-torque", "metrics": ["torque_peak"]}
    grid = make_design(parse_spec({**base, "factors": {"omega": [1.0, 2.0], "zeta": [0.5, 0.7, 1.0]}}))
    assert [(p["omega"], p["zeta"]) for p in grid.rows(0, 6)] == [(a, b) for a in (1.0, 2.0) for b in (0.5, 0.7, 1.0)]
    rnd = {**base, "design": "latin", "samples": 50, "seed": 3,
           "factors": {"payload": {"uniform": [0.0, 2.0]}, "sensor_noise": {"loguniform": [1e-5, 1e-2]},
                       "seed": {"integers": [0, 5]}}}
    d = make_design(parse_spec(rnd))
    strata = np.floor(d.columns["payload"] / 2.0 * 50).astype(int)
    assert sorted(strata.tolist()) == list(range(50))  # one point per stratum
    logs = np.floor((np.log10(d.columns["sensor_noise"]) + 5) / 3 * 50).astype(int)
    assert sorted(logs.tolist()) == list(range(50))
    assert d.seeds.tolist() == d.columns["seed"].tolist() and set(d.seeds.tolist()) <= set(range(5))
    again = make_design(parse_spec(rnd))
    assert np.array_equal(again.columns["payload"], d.columns["payload"])
    per_point = make_design(parse_spec({**rnd, "design": "random", "noise_seeds": "per-point",
                                        "factors": {"payload": {"uniform": [0.0, 2.0]}}}))
    assert len(set(per_point.seeds.tolist())) == 50


def test_report_cells_against_a_direct_loop(inline_run: Path) -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 1, 400)
    z = rng.normal(size=400)
    div = rng.random(400) < 0.2
    c = cells_of(Factor("x", distribution="uniform", low=0.0, high=1.0), x)
    mean, lo, hi, frac = _cell_stats([c.index], (c.centers.size,), z, div)
    for j in range(c.centers.size):
        inside = (x >= j / 12) & (x < (j + 1) / 12)
        assert mean[j] == pytest.approx(z[inside & ~div].mean(), rel=1e-12)
        assert frac[j] == pytest.approx(div[inside].mean(), rel=1e-12)
        assert lo[j] == pytest.approx(np.quantile(z[inside & ~div], 0.1), rel=1e-12)
    page = (inline_run / "sweep.html").read_text()
    assert page.count("<img") == 3  # heat map, lines per level of a third factor, marginals
    assert "omega over" not in page and "joint_error_max over omega and payload" in page


def test_killed_worker_is_replaced_and_its_chunk_rerun(inline_run: Path, tmp_path: Path) -> None:
    from dask.distributed import Client, LocalCluster

    spec = {**TRACK, "fixed": {"duration": 0.6, "spline_duration": 0.6}}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=50) as cluster, Client(cluster, timeout=120) as client:
        client.wait_for_workers(2, timeout=300)
        before = set(client.run(os.getpid).values())
        killed: list[int] = []

        def kill_one(stats) -> None:  # noqa: ANN001
            if not killed:
                victim = next(p for p in before if p != stats.pid)  # the worker still busy with its chunk
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

        run = sweep(spec, tmp_path / "killed", client=client, chunk_size=2, on_chunk=kill_one, report=False)
        assert killed and run.chunks_run == 8
        client.wait_for_workers(2, timeout=300)
        deadline = time.monotonic() + 120
        while killed[0] in set(client.run(os.getpid).values()) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert killed[0] not in set(client.run(os.getpid).values())
        sweep(TRACK, tmp_path / "dask", client=client, chunk_size=5, report=False)
    ref = tmp_path / "ref"
    sweep(spec, ref, scheduler="inline", chunk_size=2, report=False)
    _same_bits(_table(ref), _table(tmp_path / "killed"))
    _same_bits(_table(inline_run), _table(tmp_path / "dask"))  # two worker processes, other chunks: same bits


def test_the_per_point_shortcuts_give_the_experiments_bits() -> None:
    from peintre._kernels import packed
    from peintre.experiments import control as ctl
    from peintre.sweeps.binding import binding, frequency_gains, plant_column, unit_inertia

    arm = PlanarArm.default()
    rng = np.random.default_rng(1)
    for payload in rng.uniform(0.0, 3.0, 20):
        assert np.array_equal(plant_column(arm, packed(arm), float(payload)), packed(arm.with_payload(float(payload))))
    q_ref = np.array([0.1, -0.4, 0.3, 0.2])
    for name in ("track-computed-torque", "reg-pd", "reg-pid"):
        b = binding(name, arm)
        m = unit_inertia(b, q_ref)
        for omega, zeta in rng.uniform(1.0, 100.0, (10, 2)):
            p = b.point({**b.defaults, "omega": float(omega), "zeta": float(zeta)})
            g = ctl._gains(arm, p, lambda: q_ref, unit=name.startswith("track"))
            assert np.array_equal(frequency_gains(b, p, q_ref, m), np.stack([g.kp, g.kd, g.ki])), name


def test_the_example_spec_is_valid() -> None:
    from peintre.sweeps import load_spec

    spec = load_spec(Path(__file__).resolve().parents[1] / "examples" / "sweep-robustness.toml")
    assert make_design(spec).n == 140 and spec.report["x"] == "omega"


def test_ctrl_c_on_the_command_line_leaves_only_whole_chunks(tmp_path: Path) -> None:
    import subprocess
    import sys

    spec = {"experiment": "track-computed-torque", "metrics": ["joint_error_max", "diverged"], "chunk_size": 4,
            "factors": {"omega": {"linspace": [10.0, 40.0, 100]}, "payload": [0.0, 1.0]}}  # 200 points of 6 s
    path = tmp_path / "long.toml"
    path.write_text(_toml(spec))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.Popen([sys.executable, "-m", "peintre", "sweep", str(path), "--out", str(out), "--quiet",
                             "--scheduler", "inline"], env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list((out / "results").glob("chunk-*.parquet"))) < 2 and time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130
    files = sorted((out / "results").iterdir())
    assert 2 <= len(files) < 50 and all(f.name.startswith("chunk-") for f in files)  # no temporaries
    assert all(pq.read_table(f).num_rows == 4 for f in files)


def test_the_sweep_benchmark_compares_like_with_like(tmp_path: Path) -> None:
    """benchmarks/sweep.py: its grid has the points it says, and its simulate_batch baseline runs (no timing)."""
    import sys

    root = Path(__file__).resolve().parents[1]
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from benchmarks import sweep as bench

    assert make_design(parse_spec(bench.grid_spec(400))).n == 400
    wall, cpu = bench.batch_alone(4, repeats=1)
    assert wall > 0 and cpu > 0


def test_per_joint_gains_are_factors_too(tmp_path: Path) -> None:
    kps = [[100.0, 80.0, 40.0, 10.0], [400.0, 300.0, 100.0, 30.0]]
    spec = {"experiment": "track-pd-gravity", "metrics": ["joint_error_max", "torque_rms"],
            "fixed": {**SHORT, "kd": [20.0, 15.0, 8.0, 2.0]}, "factors": {"kp": kps}}
    sweep(spec, tmp_path, scheduler="inline")
    t = _table(tmp_path)
    exp = registry.get("track-pd-gravity")
    for i, kp in enumerate(kps):
        m = exp.run(PlanarArm.default(), **SHORT, kp=kp, kd=[20.0, 15.0, 8.0, 2.0]).metrics
        assert [float(x) for x in t["kp"][i]] == kp
        for k in spec["metrics"]:
            assert t[k][i] == pytest.approx(m[k], rel=1e-12, abs=0)


def test_a_chunk_runs_on_exactly_its_threads_and_restores_numbas() -> None:
    """A Dask worker's chunk runs on one numba thread (an idle second thread would spin-wait through it), with
    the same bits as on all threads; the thread count is restored after."""
    import numba

    from peintre.sweeps.binding import batch_arrays, binding
    from peintre.sweeps.kernel import run_kernel

    spec = parse_spec(TRACK)
    b = binding(spec.experiment, spec.arm)
    points = [b.point({**b.defaults, **spec.fixed, **make_design(spec).point(i)}) for i in range(4)]
    x = batch_arrays(b, points)
    before = numba.get_num_threads()
    one, _ = run_kernel(x, 0, 1, x.n_ticks)
    assert numba.get_num_threads() == before
    every, _ = run_kernel(x, 0, numba.config.NUMBA_NUM_THREADS, x.n_ticks)
    assert np.array_equal(one.view(np.int64), every.view(np.int64))


def test_the_sweeps_own_cluster_is_quiet_and_warms_its_workers() -> None:
    """The LocalCluster a sweep starts runs without Dask's profiler, and every worker holds the warm-up plugin
    (numba's cache loaded before the first chunk, also on a worker that joins later)."""
    import dask

    from peintre.sweeps import _dask

    spec = parse_spec(TRACK)
    cluster, client = _dask.local_cluster(1)
    try:
        _dask.warm_workers(client, spec, make_design(spec).point(0))
        seen = client.run(lambda dask_worker: (dask.config.get("distributed.worker.profile.enabled"),
                                               _dask.WarmUp.name in dask_worker.plugins))
        assert list(seen.values()) == [(False, True)]
    finally:
        client.close()
        cluster.close()


def test_a_ctrl_c_that_lands_inside_dasks_waiting_is_still_an_interrupt() -> None:
    """Ctrl-C inside ``as_completed``'s condition variable surfaces as "cannot release un-acquired lock" (a
    RuntimeError while the KeyboardInterrupt is handled): the sweep reads it as the interrupt it is (exit 130)."""
    from peintre.sweeps.execute import _interrupt_of

    ctrl_c = KeyboardInterrupt()
    try:
        try:
            raise ctrl_c
        except KeyboardInterrupt:
            raise RuntimeError("cannot release un-acquired lock") from None
    except RuntimeError as exc:
        landed = exc
    assert _interrupt_of(landed) is ctrl_c and _interrupt_of(ctrl_c) is ctrl_c
    assert _interrupt_of(RuntimeError("a real failure")) is None and _interrupt_of(ValueError()) is None
