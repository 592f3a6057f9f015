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
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import peintre
from peintre.control import ComputedTorque, Gains
from peintre.experiments.control import TRACK_Q_END
from peintre.experiments.free_motion import Q_REPORT
from peintre.sweeps import sweep

DURATION = 1.0


def grid_spec(points: int, factor: str = "zeta") -> dict:
    """A grid of ``points`` 1-second tracking runs over omega x ``factor`` (no noise, as simulate_batch).

    ``zeta`` (the default) keeps every point's plant the controller's model, as simulate_batch's points
    are: the same work per tick. ``payload`` makes the plant differ from the model, which costs one more
    forward dynamics per tick (the computed-torque tick's first RK4 stage is ``qdd = v`` only for the
    exact model), so it is not "the same points" as simulate_batch runs; ``--factor payload`` shows that
    cost.
    """
    n_second = 20
    second = {"zeta": {"linspace": [0.6, 1.5, n_second]}, "payload": {"linspace": [0.0, 2.0, n_second]}}[factor]
    return {"experiment": "track-computed-torque", "metrics": ["joint_error_max", "torque_peak", "diverged"],
            "fixed": {"duration": DURATION, "spline_duration": DURATION},
            "factors": {"omega": {"linspace": [10.0, 60.0, max(1, points // n_second)]}, factor: second}}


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


def steady_rate(run: object) -> float:
    """Robot-steps per second while every worker had a chunk to run: from the last first-chunk start to the
    first last-chunk end over the workers (the start and the tail of a run, which a long sweep does not see,
    left out; the gaps between a worker's chunks stay in). Chunks straddling the window count pro rata."""
    by_pid: dict[int, list] = {}
    for st in run.stats:
        by_pid.setdefault(st.pid, []).append(st)
    a = max(min(st.t_start for st in v) for v in by_pid.values())
    b = min(max(st.t_end for st in v) for v in by_pid.values())
    if b <= a:
        return run.robot_steps_per_s
    done = sum(st.steps * max(0.0, min(st.t_end, b) - max(st.t_start, a)) / (st.t_end - st.t_start)
               for st in run.stats)
    return done / (b - a)


def _cpu(procs: list) -> float:
    total = 0.0
    for p in procs:
        t = p.cpu_times()
        total += t.user + t.system
    return total


class Cluster:
    """A LocalCluster of ``n`` workers with the sweep's own settings (``peintre.sweeps._dask``), warmed
    up; :meth:`sweep` runs a fresh sweep on it and measures it (wall, steady state, CPU of every process)."""

    def __init__(self, n: int, spec: dict) -> None:
        import psutil

        from peintre.sweeps._dask import local_cluster

        t = time.perf_counter()
        self.cluster, self.client = local_cluster(n)
        self.client.wait_for_workers(n, timeout=300)
        self.start_s = time.perf_counter() - t
        self.n = n
        pids = set(self.client.run(os.getpid).values())
        self.workers = [psutil.Process(p) for p in pids]
        self.me = psutil.Process()
        t = time.perf_counter()
        self.first = self.sweep(spec, Path(tempfile.mkdtemp(prefix="warm-")))  # warm-up + the first sweep
        self.first_s = time.perf_counter() - t

    def sweep(self, spec: dict, out: Path) -> dict:
        w0, c0 = _cpu(self.workers), _cpu([self.me])
        run = sweep(spec, out, client=self.client, report=False)
        w, c = _cpu(self.workers) - w0, _cpu([self.me]) - c0
        chunk_cpu = [st.cpu_s for st in run.stats]
        c -= run.plan_s  # the plan (the preflight of every point, before the chunks): reported apart
        return {"rate": run.robot_steps_per_s, "steady": steady_rate(run), "startup_s": run.startup_s,
                "plan_s": run.plan_s,
                "wall_s": run.wall_s, "chunks": run.chunks_run, "chunk_points": run.chunk_size,
                "chunk_s": float(np.median([st.seconds for st in run.stats])),
                "chunk_cpu_s": float(np.median(chunk_cpu)), "workers_cpu_s": w, "client_cpu_s": c,
                "cpu_rate": run.robot_steps / (w + c), "steps": run.robot_steps}

    def close(self) -> None:
        self.client.close()
        self.cluster.close()


def chunk_breakdown(spec: dict, repeats: int = 5) -> dict:
    """Where a chunk's time goes, in this process on one thread (best of ``repeats``, s): the points' rows,
    their arrays, the compiled batch, the Parquet file; and shipping the chunk (pickle round trip)."""
    import pickle

    from peintre.sweeps import binding as bd
    from peintre.sweeps import execute, parse_spec, storage
    from peintre.sweeps.design import make_design

    s = parse_spec(spec)
    design = make_design(s)
    size = s.chunk_size or execute.default_chunk_size(s, design)
    task = execute.ChunkTask(s, 0, 0, design.slice(0, size), tempfile.mkdtemp(prefix="chunk-"), 1)
    b = bd.binding(s.experiment, s.arm)
    execute.warm_up(s, design.point(0))
    t: dict[str, list[float]] = {}
    for _ in range(repeats):
        marks = [time.perf_counter()]
        pickle.loads(pickle.dumps(task))
        marks.append(time.perf_counter())
        rows = task.points.rows(0, task.points.n)
        marks.append(time.perf_counter())
        x = bd.batch_arrays(b, [{**b.defaults, **s.fixed, **r} for r in rows])
        marks.append(time.perf_counter())
        o, inf = execute._run_kernel(x, 0, 1, x.n_ticks)
        marks.append(time.perf_counter())
        storage.write_chunk(Path(task.out), 0, execute._columns(s, task, rows, o, inf, np.full(len(rows), math.nan)))
        marks.append(time.perf_counter())
        execute.run_chunk(task)
        marks.append(time.perf_counter())
        for k, t0, t1 in zip(("ship (pickle round trip)", "rows", "arrays", "compiled batch", "parquet",
                              "whole run_chunk"), marks[:-1], marks[1:], strict=True):
            t.setdefault(k, []).append(t1 - t0)
    return {"points": size, **{k: min(v) for k, v in t.items()}}


def interleaved(spec: dict, points: int, rounds: int) -> dict:
    """``rounds`` rounds of (simulate_batch alone, a sweep on 1 worker, a sweep on 2 workers), both clusters up
    and warm; per round the two ratios of the goals from the steady-state rates and from the whole runs."""
    c1, c2 = Cluster(1, spec), Cluster(2, spec)
    res: dict = {"startup": {k: {"cluster_s": c.start_s, "first_sweep_s": c.first_s,
                                 "warm_up_s": c.first["startup_s"]} for k, c in (("dask1", c1), ("dask2", c2))},
                 "rounds": []}
    root = Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    try:
        for r in range(rounds):
            load = os.getloadavg()[0]
            alone, alone_cpu = batch_alone(points, repeats=1)
            d1 = c1.sweep(spec, root / f"d1-{r}")
            d2 = c2.sweep(spec, root / f"d2-{r}")
            res["rounds"].append({"load": load, "alone": alone, "alone_cpu": alone_cpu, "dask1": d1, "dask2": d2,
                                  "sweep_over_batch": d2["steady"] / alone, "two_over_one": d2["steady"] / d1["steady"],
                                  "sweep_over_batch_whole": d2["rate"] / alone,
                                  "two_over_one_whole": d2["rate"] / d1["rate"]})
            print(f"round {r}: load {load:.2f}; batch alone {alone:.3g}; 1 worker {d1['steady']:.3g} "
                  f"(whole run {d1['rate']:.3g}); 2 workers {d2['steady']:.3g} (whole run {d2['rate']:.3g})",
                  flush=True)
    finally:
        c1.close()
        c2.close()
    return res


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


def _median(rounds: list[dict], key: str) -> float:
    return float(np.median([r[key] for r in rounds]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=16000, help="grid points (16 chunks of points/16)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (alone, 1 worker, 2 workers)")
    ap.add_argument("--big", action="store_true", help="also run the 1e5-point random sweep")
    ap.add_argument("--factor", choices=("zeta", "payload"), default="zeta",
                    help="the grid's second factor (payload: plants that differ from the model, see grid_spec)")
    ap.add_argument("--out", default=None, help="folder for the results (default: a temporary one)")
    args = ap.parse_args()
    root = Path(args.out or tempfile.mkdtemp(prefix="sweep-bench-"))
    spec = grid_spec(args.points, args.factor)
    res: dict = {"points": args.points, "duration_s": DURATION, "load_before": os.getloadavg()}
    res["breakdown"] = chunk_breakdown(spec)
    res["batch_alone"], res["batch_alone_cpu"] = batch_alone(args.points)
    sweep(grid_spec(40) | {"fixed": {"duration": 0.01, "spline_duration": 0.01}}, root / "warm-inline",
          scheduler="inline", report=False)
    c = time.process_time()
    inline = sweep(spec, root / "inline", scheduler="inline", report=False)
    res["inline"], res["inline_cpu"] = inline.robot_steps_per_s, inline.robot_steps / (time.process_time() - c)
    res.update(interleaved(spec, args.points, args.rounds))
    res["load_after"] = os.getloadavg()
    if args.big:
        res["big"] = big(root)
    (root / "sweep-bench.json").write_text(json.dumps(res, indent=2))
    report(res)
    print(f"json: {root / 'sweep-bench.json'}")


def report(res: dict) -> None:
    """Print the breakdown, the rounds' medians and, last, the two ratios of the goals."""
    rounds = res["rounds"]
    bd = res["breakdown"]
    print(f"\nper chunk of {bd['points']} points (one thread, this process): "
          + ", ".join(f"{k} {1e3 * v:.2f} ms" for k, v in bd.items() if k != "points"))
    for k in ("dask1", "dask2"):
        st = res["startup"][k]
        d = [r[k] for r in rounds]
        print(f"{k}: cluster start {st['cluster_s']:.2f} s, warm-up of the workers {st['warm_up_s']:.2f} s, the "
              f"plan {np.median([x['plan_s'] for x in d]):.2f} s; "
              f"{d[0]['chunks']} chunks of {d[0]['chunk_points']}, chunk {np.median([x['chunk_s'] for x in d]):.3f} s "
              f"wall / {np.median([x['chunk_cpu_s'] for x in d]):.3f} s CPU; robot-steps per CPU s (workers + client) "
              f"{np.median([x['cpu_rate'] for x in d]):.3g}")
    print(f"simulate_batch alone (2 threads): {_median(rounds, 'alone'):.3g} robot-steps/s, "
          f"{_median(rounds, 'alone_cpu'):.3g} per CPU s; sweep inline {res['inline']:.3g} "
          f"({res['inline_cpu']:.3g} per CPU s)")
    print(f"whole runs (with start and tail): sweep/batch {_median(rounds, 'sweep_over_batch_whole'):.3f}, "
          f"two/one {_median(rounds, 'two_over_one_whole'):.3f}")
    cpu2 = np.median([r["dask2"]["cpu_rate"] / r["alone_cpu"] for r in rounds])
    print(f"CPU terms (robot-steps per CPU s of the workers and the driver, the plan left out, over simulate_batch's "
          f"per CPU s): {cpu2:.3f}; per chunk CPU, 2 workers over 1: "
          f"{np.median([r['dask2']['chunk_cpu_s'] / r['dask1']['chunk_cpu_s'] for r in rounds]):.3f}")
    print(f"load average before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}, during rounds "
          f"{min(r['load'] for r in rounds):.2f}-{max(r['load'] for r in rounds):.2f}")
    print(f"GOAL sweep through LocalCluster / simulate_batch (steady state, median of {len(rounds)} rounds; "
          f">= 0.9): {_median(rounds, 'sweep_over_batch'):.3f}")
    print(f"GOAL two workers / one worker (steady state, median of {len(rounds)} rounds; >= 1.8): "
          f"{_median(rounds, 'two_over_one'):.3f}")


if __name__ == "__main__":
    main()
