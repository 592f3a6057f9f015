"""peintre's benchmarks side by side with Pinocchio, MuJoCo, Robotics Toolbox and Modern Robotics.

Run ``make bench`` (or ``python benchmarks/run.py``). Options::

    --quick          fewer repeats, shorter batch runs, no study rows (a smoke run, ~1 min)
    --only ROW ...   run only these rows (see ROWS; "agreement" always runs)
    --skip ROW ...   skip these rows
    --out FILE       JSON output (default benchmarks/results/latest.json)
    --readme         also paste the table into benchmarks/README.md (between the bench markers)

Every reference library is first checked against peintre (FK, Jacobian, M, inverse and forward
dynamics to 1e-9, and the closed-loop trajectory); a library that disagrees is not timed. Timings are
medians of repeated runs in this one process; the ratios are what to read, never the absolute numbers
(the machines are noisy). Nothing here is asserted by the test suite.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import cases, peintre_side, references, timing  # noqa: E402
from benchmarks.report import render_table, write_readme  # noqa: E402

ROWS = (
    "agreement",
    "closed_loop",
    "cold_warm",
    "cold_cli",
    "per_call",
    "batch",
    "symbolic",
    "circle",
    "study",
    "scaling",
)
LIBS = ("pinocchio", "mujoco", "rtb", "modern_robotics")
CALLS = ("fk", "jacobian", "mass", "rnea", "fd")


# ------------------------------------------------------------------------------------ machine
def machine() -> dict:
    """The machine and the versions (for the README)."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "unknown"
    try:
        nproc = len(os.sched_getaffinity(0))
    except AttributeError:
        nproc = os.cpu_count() or 1
    try:
        commit = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
        ).stdout.strip()
    except OSError:
        commit = ""
    dists = ["numpy", "numba", "scipy", "sympy", "pin", "mujoco", "roboticstoolbox-python", "modern-robotics"]
    import peintre

    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "nproc": nproc,
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "peintre": getattr(peintre, "__version__", "?"),
        "commit": commit,
        "versions": {d: references.version(d) for d in dists},
        "loadavg_start": _loadavg(),
    }


def _loadavg() -> list[float] | None:
    """The 1, 5, 15-minute load averages (other processes compete for the cores)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except (AttributeError, OSError):
        return None


# ---------------------------------------------------------------------------------------- rows
def row_agreement(arm, refs: dict, missing: dict, spec: cases.LoopSpec, out: dict) -> dict:  # noqa: ANN001
    """Check every reference against peintre; drop those that disagree. Returns the trusted refs."""
    res: dict = {}
    trusted = {}
    qr, qdr, qddr = spec.reference()
    try:
        pres = peintre_side.closed_loop(arm, spec)
        peintre_q, peintre_qd = np.asarray(pres.q), np.asarray(pres.qd)
    except Exception as exc:  # noqa: BLE001
        peintre_q = peintre_qd = None
        res["peintre_loop_error"] = f"{type(exc).__name__}: {exc}"
    for name, ref in refs.items():
        entry = {"version": ref.version, "notes": ref.notes}
        try:
            entry["max_abs_diff"] = cases.agreement(arm, ref, raise_=False)
        except Exception as exc:  # noqa: BLE001  (peintre function missing, library error)
            entry["error"] = f"{type(exc).__name__}: {exc}"
            res[name] = entry
            continue
        ok = all(v <= cases.TOL for v in entry["max_abs_diff"].values())
        if name in cases.LOOPS and peintre_q is not None:
            short = cases.LoopSpec(duration=0.5 if name == "rtb" else spec.duration)
            k = short.steps + 1
            Q, QD, _ = cases.LOOPS[name](ref, short, qr[:k], qdr[:k], qddr[:k])
            diff = max(float(np.max(np.abs(Q - peintre_q[:k]))), float(np.max(np.abs(QD - peintre_qd[:k]))))
            entry["closed_loop_max_diff"] = diff
            entry["closed_loop_checked_s"] = short.duration
            ok = ok and diff <= cases.TOL
        entry["agrees"] = ok
        res[name] = entry
        if ok:
            trusted[name] = ref
    if "pinocchio" in trusted:
        entry = res["pinocchio"]
        entry["urdf_vs_hand_built"] = references.pinocchio_urdf_check(arm, np.random.default_rng(1))
        entry["agrees"] = entry["agrees"] and entry["urdf_vs_hand_built"] <= cases.TOL
        if not entry["agrees"]:
            trusted.pop("pinocchio")
    for name, why in missing.items():
        res[name] = {"unavailable": why}
    out["agreement"] = res
    return trusted


def row_closed_loop(arm, refs: dict, spec, quick: bool, out: dict) -> None:  # noqa: ANN001
    """peintre, Pinocchio and MuJoCo in interleaved rounds; RTB (seconds per run) on its own, once."""
    repeat = 3 if quick else 7
    res: dict = {"steps": spec.steps, "dt": spec.dt, "duration": spec.duration}

    def loop_of(name: str):  # noqa: ANN202
        ref, loop = refs[name], cases.LOOPS[name]
        # the reference table is sampled inside the timed region, as peintre does
        return lambda: loop(ref, spec, *spec.reference())

    fns = {}
    try:
        peintre_side.closed_loop(arm, spec)
        fns["peintre"] = lambda: peintre_side.closed_loop(arm, spec)
    except Exception as exc:  # noqa: BLE001
        res["peintre"] = {"error": f"{type(exc).__name__}: {exc}"}
    for name in ("pinocchio", "mujoco"):
        if name in refs:
            fns[name] = loop_of(name)
    res.update(timing.wall_interleaved(fns, repeat=repeat))
    if "rtb" in refs:
        res["rtb"] = timing.wall(loop_of("rtb"), repeat=1, warm=False)
    out["closed_loop"] = res


_COLD_CODE = """
import json, time
t0 = time.perf_counter()
import numpy as np
import peintre
from benchmarks import cases, peintre_side
t1 = time.perf_counter()
arm = peintre.PlanarArm.default()
spec = cases.LoopSpec()
peintre_side.closed_loop(arm, spec)
t2 = time.perf_counter()
peintre_side.closed_loop(arm, spec)
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_call": t2 - t1, "second_call": t3 - t2}))
"""


def row_cold_warm(out: dict) -> None:
    """The closed loop in a fresh process with an empty JIT cache (compile), then again (cache load)."""
    with tempfile.TemporaryDirectory(prefix="peintre-numba-") as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = timing.in_subprocess(_COLD_CODE, env=env)
        warm = timing.in_subprocess(_COLD_CODE, env=env)
    out["cold_warm"] = {"cold": cold, "warm": warm}


_COLD_CLI_CODE = """
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
proc = subprocess.run([sys.executable, "-m", "peintre", "run", "ik-pinv", "--no-video", "--out", sys.argv[1]],
                      capture_output=True, text=True, check=True)
wall = time.perf_counter() - t0
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
meta = json.load(open(sys.argv[1] + "/ik-pinv/metrics.json"))["meta"]
print(json.dumps({"wall_s": wall, "cpu_s": ru.ru_utime + ru.ru_stime, "compile_time_s": meta["compile_time_s"],
                  "run_wall_time_s": meta["wall_time_s"]}))
"""


def row_cold_cli(out: dict) -> None:
    """``peintre run ik-pinv --no-video`` in a fresh environment (empty JIT and symbolic caches), median of 3:
    CPU and wall time of the command, and the compile and run times it writes to metrics.json."""
    runs = []
    for _ in range(3):
        with tempfile.TemporaryDirectory(prefix="peintre-cold-") as tmp:
            env = {"NUMBA_CACHE_DIR": f"{tmp}/numba", "PEINTRE_CACHE_DIR": f"{tmp}/peintre",
                   "XDG_CACHE_HOME": f"{tmp}/xdg"}
            code = _COLD_CLI_CODE.replace("sys.argv[1]", repr(f"{tmp}/out"))
            runs.append(timing.in_subprocess(code, env=env))
    out["cold_cli"] = {key: sorted(r[key] for r in runs)[1] for key in runs[0]} | {"load": _loadavg()}


def row_per_call(arm, refs: dict, quick: bool, out: dict) -> None:  # noqa: ANN001
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, arm.n)
    qd, qdd = rng.normal(size=arm.n), rng.normal(size=arm.n)
    tau = rng.normal(size=arm.n) * 5.0
    repeat, target = (3, 0.02) if quick else (7, 0.05)
    res: dict = {name: {} for name in ("peintre", "peintre_kernel", *refs)}
    fns = {}
    for key, fn in peintre_side.public_calls(arm, q, qd, qdd, tau).items():
        if isinstance(fn, str):
            res["peintre"][key] = fn
        else:
            fns[("peintre", key)] = fn
    for name, ref in refs.items():
        if name != "modern_robotics":
            fns.update({(name, key): fn for key, fn in ref.calls(q, qd, qdd, tau).items()})
    for (name, key), t in timing.per_call_interleaved(fns, repeat=repeat, target=target).items():
        res[name][key] = t
    if "modern_robotics" in refs:  # ~10 ms per call: a few calls, not interleaved
        for key, fn in refs["modern_robotics"].calls(q, qd, qdd, tau).items():
            res["modern_robotics"][key] = timing.per_call(fn, repeat=3, target=target)
    try:
        kern = peintre_side.kernel_per_call(arm, q, qd, qdd, tau, reps=50_000 if quick else 200_000)
        res["peintre_kernel"] = {k: {"median": v} for k, v in kern.items()}
    except Exception as exc:  # noqa: BLE001
        res["peintre_kernel"] = {k: f"{type(exc).__name__}: {exc}" for k in CALLS}
    out["per_call"] = res


def row_batch(arm, refs: dict, spec, quick: bool, out: dict) -> None:  # noqa: ANN001
    size = 1000
    duration = 0.1 if quick else 1.0
    steps = int(round(duration / spec.dt))
    q0s = peintre_side.batch_starts(arm.n, size)
    res: dict = {"size": size, "duration": duration, "steps": steps}
    try:
        peintre_side.batch(arm, spec, q0s[:2], 0.01)  # compile / load
        t = timing.wall(
            lambda: peintre_side.batch(arm, spec, q0s, duration), repeat=3 if quick else 5, warm=False
        )
        t["robot_steps_per_s"] = size * steps / t["median"]
        res["peintre"] = t
        # the same with one sample recorded in 100 (less memory traffic)
        t = timing.wall(lambda: peintre_side.batch(arm, spec, q0s, duration, record_every=100), repeat=3)
        t["robot_steps_per_s"] = size * steps / t["median"]
        res["peintre_record_every_100"] = t
        # the same on one thread: the parallel speedup shows whether both cores were really free
        import numba

        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            t = timing.wall(lambda: peintre_side.batch(arm, spec, q0s, duration, record_every=100), repeat=3)
        finally:
            numba.set_num_threads(threads)
        t["robot_steps_per_s"] = size * steps / t["median"]
        res["peintre_1_thread"] = t
        # agreement: robot 0 of the batch against one simulate from the same start
        b = peintre_side.batch(arm, spec, q0s[:3], 0.2)
        one = peintre_side._simulate()(
            arm, q0s[1], None, 0.2, dt=spec.dt, controller=peintre_side.controller(spec), control_dt=spec.dt
        )
        res["batch_vs_simulate_max_diff"] = float(np.max(np.abs(b.q[1] - one.q)))
    except Exception as exc:  # noqa: BLE001
        res["peintre"] = {"error": f"{type(exc).__name__}: {exc}"}
    if "mujoco" in refs:
        # open loop: the torque of the single closed-loop run, replayed for every start
        tau = (
            np.asarray(peintre_side.closed_loop(arm, spec, duration).tau)
            if "error" not in res["peintre"]
            else None
        )
        if tau is None:
            qr, qdr, qddr = spec.reference()
            tau = cases.mujoco_loop(refs["mujoco"], cases.LoopSpec(duration=duration), qr, qdr, qddr)[2]
        nproc = out.get("machine", {}).get("nproc", 2)
        res["mujoco_rollout"] = cases.mujoco_rollout(refs["mujoco"], spec, q0s, steps, tau, nthread=nproc)
    out["batch"] = res


_SYMBOLIC_CODE = """
import json, time
t0 = time.perf_counter()
from peintre.symbolic import numeric_functions
t1 = time.perf_counter()
fn = numeric_functions(4)
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "numeric_functions": t2 - t1}))
"""

_DERIVE_CODE = """
import json, time
t0 = time.perf_counter()
from peintre.symbolic import derive
t1 = time.perf_counter()
sd = derive(4)
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "derive": t2 - t1}))
"""


def row_symbolic(out: dict) -> None:
    """M, C, G for N = 4: derivation + code generation cold (empty cache), then warm (disk cache)."""
    res = {}
    with tempfile.TemporaryDirectory(prefix="peintre-sym-") as cache:
        env = {"PEINTRE_CACHE_DIR": cache}
        res["derive_cold"] = timing.in_subprocess(_DERIVE_CODE, env=env)
    with tempfile.TemporaryDirectory(prefix="peintre-sym-") as cache:
        env = {"PEINTRE_CACHE_DIR": cache}
        res["cold"] = timing.in_subprocess(_SYMBOLIC_CODE, env=env)
        res["warm"] = timing.in_subprocess(_SYMBOLIC_CODE, env=env)
    out["symbolic"] = res


def row_circle(quick: bool, out: dict) -> None:
    res: dict = {}
    try:
        runs = peintre_side.circle_runs()
    except Exception as exc:  # noqa: BLE001
        out["circle"] = {"error": f"{type(exc).__name__}: {exc}"}
        return
    for label, run in runs.items():
        try:
            res[label] = timing.wall(run, repeat=3 if quick else 7)
        except Exception as exc:  # noqa: BLE001
            res[label] = {"error": f"{type(exc).__name__}: {exc}"}
    out["circle"] = res


def row_study(out: dict) -> None:
    """``peintre study`` without and with animations, in subprocesses (JIT cache warm from the rows above)."""
    res = {}
    with tempfile.TemporaryDirectory(prefix="peintre-study-") as tmp:
        for label, extra in (("no_video", ["--no-video"]), ("video", [])):
            args = [sys.executable, "-m", "peintre", "study", "--out", str(Path(tmp) / label), *extra]
            res[label] = timing.command(args, env={"MPLBACKEND": "Agg"})
            res[label]["command"] = "peintre study " + " ".join(["--out DIR", *extra])
    out["study"] = res


def row_scaling(quick: bool, out: dict) -> None:
    from benchmarks import scaling

    out["scaling"] = scaling.run(quick=quick, plot=True)


# ---------------------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats, shorter batches, no study rows")
    p.add_argument("--only", nargs="+", choices=ROWS, metavar="ROW", help=f"rows to run: {', '.join(ROWS)}")
    p.add_argument("--skip", nargs="+", choices=ROWS, default=[], metavar="ROW", help="rows to skip")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "latest.json"), help="JSON output")
    p.add_argument("--readme", action="store_true", help="paste the table into benchmarks/README.md")
    args = p.parse_args(argv)
    rows = set(args.only or ROWS) - set(args.skip)
    if args.quick and not args.only:
        rows -= {"study"}
    rows.add("agreement")

    import peintre

    t_start = time.perf_counter()
    arm = peintre.PlanarArm.default()
    spec = cases.LoopSpec()
    out: dict = {"machine": machine(), "quick": args.quick, "rows": sorted(rows)}
    print(f"peintre benchmarks on {out['machine']['cpu']} ({out['machine']['nproc']} cores)", flush=True)
    refs, missing = references.build(arm)
    for name, why in missing.items():
        print(f"  {name}: {why}", flush=True)

    def step(label: str, fn, *a) -> None:  # noqa: ANN001
        t0 = time.perf_counter()
        print(f"- {label} ...", end=" ", flush=True)
        fn(*a)
        print(f"{time.perf_counter() - t0:.1f} s", flush=True)

    trusted: dict = {}

    def agree() -> None:
        trusted.update(row_agreement(arm, refs, missing, spec, out))

    step("agreement", agree)
    for name, entry in out["agreement"].items():
        if name in refs and not entry.get("agrees"):
            print(f"  {name} DISAGREES with peintre, not timed: {entry}", flush=True)
    if "closed_loop" in rows:
        step("closed loop", row_closed_loop, arm, trusted, spec, args.quick, out)
    if "cold_warm" in rows:
        step("cold / warm JIT", row_cold_warm, out)
    if "cold_cli" in rows:
        step("cold first run of peintre run ik-pinv (x3)", row_cold_cli, out)
    if "per_call" in rows:
        step("per call", row_per_call, arm, trusted, args.quick, out)
    if "batch" in rows:
        step("batch of 1000", row_batch, arm, trusted, spec, args.quick, out)
    if "symbolic" in rows:
        step("symbolic", row_symbolic, out)
    if "circle" in rows:
        step("task-space circle", row_circle, args.quick, out)
    if "study" in rows:
        step("peintre study (twice: no video, video)", row_study, out)
    if "scaling" in rows:
        step("scaling", row_scaling, args.quick, out)
    out["total_s"] = time.perf_counter() - t_start
    out["machine"]["loadavg_end"] = _loadavg()

    table = render_table(out)
    print()
    print(table)
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1, default=_json_default) + "\n")
    path.with_suffix(".md").write_text(table + "\n")
    print(f"\nwrote {path} and {path.with_suffix('.md')}")
    if args.readme:
        write_readme(ROOT / "benchmarks" / "README.md", table)
        print("updated benchmarks/README.md")
    return 0


def _json_default(o: object) -> object:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, float) and math.isnan(o):
        return None
    return str(o)


if __name__ == "__main__":
    raise SystemExit(main())
