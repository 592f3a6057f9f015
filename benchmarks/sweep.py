"""Sweep benchmarks: the sweep path against simulate_batch alone, one against two Dask workers, Dask's
per-task overhead, and (``--big``) a 1e5-point random sweep of 1-second runs.

Run: ``PYTHONPATH=src python benchmarks/sweep.py [--points 4000] [--big] [--out DIR]``. Prints a Markdown
table and writes ``DIR/sweep-bench.json``. Every rate is robot-steps (control periods) per second of wall
time, after a warm-up (numba's cache loaded in every process).
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np

import peintre
from peintre.control import ComputedTorque, Gains
from peintre.experiments.control import TRACK_Q_END
from peintre.experiments.dynamics import Q_REPORT
from peintre.sweeps import sweep

DURATION = 1.0


def grid_spec(points: int) -> dict:
    """A grid of ``points`` 1-second tracking runs over omega x payload (no noise, as simulate_batch)."""
    n_pay = 20
    return {"experiment": "track-computed-torque", "metrics": ["joint_error_max", "torque_peak", "diverged"],
            "fixed": {"duration": DURATION, "spline_duration": DURATION},
            "factors": {"omega": {"linspace": [10.0, 60.0, max(1, points // n_pay)]},
                        "payload": {"linspace": [0.0, 2.0, n_pay]}}}


def batch_alone(points: int, repeats: int = 3) -> tuple[float, float]:
    """simulate_batch on the same number of points (one shared controller: the default gains), best of
    repeats: (robot-steps per wall second, per CPU second of the process)."""
    arm = peintre.PlanarArm.default()
    spline = peintre.JointSpline(Q_REPORT, TRACK_Q_END, DURATION, "quintic")
    ctrl = ComputedTorque(spline, gains=Gains.from_frequency(20.0, 1.0, inertia="unit").resized(4), model=arm)
    q0 = np.tile(np.asarray(Q_REPORT, dtype=float), (points, 1))
    peintre.simulate_batch(arm, q0[:4], None, DURATION, controller=ctrl, record_every=1000)
    best, best_cpu = math.inf, math.inf
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        b = peintre.simulate_batch(arm, q0, None, DURATION, controller=ctrl, record_every=1000)
        best, best_cpu = min(best, time.perf_counter() - t), min(best_cpu, time.process_time() - c)
    steps = points * round(DURATION / b.meta["control_dt"])
    return steps / best, steps / best_cpu


def sweep_rate(spec: dict, root: Path, tag: str, points: int, *, client: object = None,
               scheduler: str | None = None, repeats: int = 3) -> tuple[float, object, float, float]:
    """``repeats`` rounds of (simulate_batch alone, a fresh sweep of ``spec``), interleaved so that both see
    the same load: the best sweep throughput (robot-steps per wall second), its run, the best robot-steps
    per CPU second (this process's for inline runs, else the chunks' own threads), and the median over the
    rounds of (sweep / simulate_batch alone) in wall time."""
    best, best_run, best_cpu, ratios = 0.0, None, 0.0, []
    for r in range(repeats):
        alone = batch_alone(points, repeats=1)[0]
        c = time.process_time()
        run = sweep(spec, root / f"{tag}-{r}", client=client, scheduler=scheduler, report=False)
        cpu = time.process_time() - c if client is None else sum(st.cpu_s for st in run.stats)
        best_cpu = max(best_cpu, run.robot_steps / cpu)
        ratios.append(run.robot_steps_per_s / alone)
        if run.robot_steps_per_s > best:
            best, best_run = run.robot_steps_per_s, run
    return best, best_run, best_cpu, float(np.median(ratios))


def _warm(client: object, root: Path) -> None:
    tiny = {**grid_spec(40), "fixed": {"duration": 0.01, "spline_duration": 0.01}}
    sweep(tiny, root / f"warm-{time.monotonic_ns()}", client=client, report=False)


def dask_overhead(client: object, tasks: int = 400) -> float:
    """Wall time per trivial task (s) through submit / as_completed."""
    from dask.distributed import as_completed

    t = time.perf_counter()
    futs = client.map(abs, range(tasks), pure=False)
    for f in as_completed(futs):
        f.result()
    return (time.perf_counter() - t) / tasks


def on_cluster(n_workers: int, spec: dict, root: Path, points: int) -> dict:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster, Client(cluster) as client:
        client.wait_for_workers(n_workers, timeout=300)
        _warm(client, root)
        rate, run, cpu_rate, ratio = sweep_rate(spec, root, f"dask{n_workers}", points, client=client)
        over = dask_overhead(client)
    per_chunk = run.compute_s / run.chunks_run
    return {"workers": n_workers, "rate": rate, "cpu_rate": cpu_rate, "ratio_interleaved": ratio,
            "wall_s": run.wall_s, "chunks": run.chunks_run,
            "chunk_points": run.chunk_size, "chunk_s": per_chunk, "task_overhead_s": over,
            "busy": run.compute_s / (run.wall_s * n_workers)}


def big(root: Path) -> dict:
    """The 1e5-point random sweep of 1-second runs (``benchmarks/sweep-1e5.toml``: random gains, payload,
    noise), on the default LocalCluster; its page is ``ROOT/sweep-1e5/sweep.html``."""
    out = root / "sweep-1e5"
    t = time.perf_counter()
    run = sweep(Path(__file__).with_name("sweep-1e5.toml"), out, progress=True)
    total = time.perf_counter() - t
    from peintre.sweeps.storage import read_results

    table = read_results(out)
    return {"points": table.num_rows, "wall_s": run.wall_s, "total_s": total, "rate": run.robot_steps_per_s,
            "chunks": run.chunks_run, "chunk_points": run.chunk_size, "workers": run.workers,
            "diverged": int(np.asarray(table.column("diverged")).sum()), "report": str(out / "sweep.html")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=4000)
    ap.add_argument("--big", action="store_true", help="also run the 1e5-point random sweep")
    ap.add_argument("--out", default=None, help="folder for the results (default: a temporary one)")
    args = ap.parse_args()
    root = Path(args.out or tempfile.mkdtemp(prefix="sweep-bench-"))
    spec = grid_spec(args.points)
    res: dict = {"points": args.points, "duration_s": DURATION}
    res["batch_alone"], res["batch_alone_cpu"] = batch_alone(args.points)
    sweep(grid_spec(40) | {"fixed": {"duration": 0.01, "spline_duration": 0.01}}, root / "warm-inline",
          scheduler="inline", report=False)
    res["inline"], _, res["inline_cpu"], res["inline_ratio"] = sweep_rate(spec, root, "inline", args.points,
                                                                          scheduler="inline")
    res["dask1"] = on_cluster(1, spec, root, args.points)
    res["dask2"] = on_cluster(2, spec, root, args.points)
    res["batch_alone_after"], res["batch_alone_cpu_after"] = batch_alone(args.points)
    if args.big:
        res["big"] = big(root)
    (root / "sweep-bench.json").write_text(json.dumps(res, indent=2))
    alone = max(res["batch_alone"], res["batch_alone_after"])
    alone_cpu = max(res["batch_alone_cpu"], res["batch_alone_cpu_after"])
    print("| path | robot-steps/s (wall, best) | ratio, interleaved (median) | robot-steps per CPU s | ratio |\n"
          "|---|---|---|---|---|")
    print(f"| simulate_batch alone (2 threads) | {alone:.3g} | 1 | {alone_cpu:.3g} | 1 |")
    print(f"| sweep, inline (2 numba threads) | {res['inline']:.3g} | {res['inline_ratio']:.3f} | "
          f"{res['inline_cpu']:.3g} | {res['inline_cpu'] / alone_cpu:.3f} |")
    for k in ("dask1", "dask2"):
        d = res[k]
        print(f"| sweep, LocalCluster {d['workers']} worker(s) | {d['rate']:.3g} | {d['ratio_interleaved']:.3f} | "
              f"{d['cpu_rate']:.3g} | {d['cpu_rate'] / alone_cpu:.3f} |")
    print(f"\ntwo workers / one: {res['dask2']['rate'] / res['dask1']['rate']:.3f}")
    for k in ("dask1", "dask2"):
        d = res[k]
        print(f"{k}: {d['chunks']} chunks of {d['chunk_points']} points, {d['chunk_s']:.3f} s per chunk, "
              f"task overhead {1e3 * d['task_overhead_s']:.2f} ms, workers busy {100 * d['busy']:.1f} %")
    if "big" in res:
        print(f"1e5 sweep: {json.dumps(res['big'])}")
    print(f"json: {root / 'sweep-bench.json'}")


if __name__ == "__main__":
    main()
