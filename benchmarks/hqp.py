"""Strict hierarchies with inequalities (HQP): the QP solver chosen by measurement, and pink / mink side by side.

``python benchmarks/hqp.py [--quick]`` prints two tables (and ``--json PATH`` writes the raw numbers):

* **Solvers on the real problems.** The hierarchies that ``ik-hqp-limits`` (4 levels, N = 4: joint
  and speed limits, the circle, q4 = pi/2, q1 = 0), ``ik-hqp-band`` (2 levels) and
  ``task-space-hqp-torque`` (3 levels on qdd) solve at every tick are recorded, then solved again by
  each candidate, interleaved (problem by problem, every candidate in turn, in the same process):
  peintre's compiled cascade (the kernel alone on packed arrays, and through ``solve_hierarchy``, cold
  and warm-started from the previous active sets), one weighted QP on the same rows solved by quadprog
  (what pink and mink solve: the inequality levels hard, the equality levels weighted), and DAQP's own
  hierarchical mode (one call with break points); plus hierarchies of the size of a 7-joint arm (limits
  on every joint, a 6-row pose, a band, a 7-row posture: :func:`arm7_problems`). Per solve: median and
  mean time, the ratio to quadprog's weighted QP, failures, the largest difference of ``x`` from the
  compiled cascade and how often a candidate's slacks are lexicographically worse (> 1e-6 at the first
  differing level).
* **Whole runs.** The 10 s circle at 1 kHz of ``ik-hqp-limits`` and ``ik-hqp-band``: the compiled loop
  (``simulate_kinematic``, ``HierarchicalQP()``; per-solve times from the OS clock read inside the loop)
  against the Python loop (1 s, times 10), interleaved; wall time and per-solve median.
* **Peers** (``pin-pink``, ``mink``: one weighted QP per tick with hard limits, both built from
  peintre's URDF, ``peintre.to_urdf``): the ``ik-hqp-limits`` problem (limits +-150 deg on q2..q4 and
  3 rad/s as hard limits, the circle as a frame task, the joint targets as a low-weight posture task)
  and the band problem (q1, q4 in +-10 deg as hard configuration limits above the circle, the only
  way to make them hard there) from a start on the circle inside the band, 10 s at 1 kHz, Euler steps.
  The peers' frame task aims at ``r_d(t + dt)`` with gain 1 (dead-beat); peintre's circle level is the
  CLIK ``rd_d + K e`` with ``K dt = 1``: the same discrete law.
  Per solve time, circle error over the second half, band fraction, limit violations.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))

import peintre  # noqa: E402
from peintre._kernels import strict_hierarchy as KH  # noqa: E402
from peintre.control import HQPTaskSpace  # noqa: E402
from peintre.experiments.control import TASK_Q_GUESS, _start_on_circle  # noqa: E402
from peintre.redundancy import HierarchicalQP, JointBand, JointLimits, Level, solve_hierarchy  # noqa: E402
from peintre.redundancy.hierarchy import HierarchySession, _cascade_out, _pack, level_violation  # noqa: E402
from peintre.tasks import EndEffectorTask, JointTask  # noqa: E402

LIMIT = math.radians(150.0)
SPEED = 3.0
BAND = math.radians(10.0)


def limited_arm() -> peintre.PlanarArm:
    return peintre.PlanarArm.default().replace(q_min=[-math.inf] + [-LIMIT] * 3, q_max=[math.inf] + [LIMIT] * 3,
                                               qd_max=[SPEED] * 4)


# -- recording the real hierarchies ------------------------------------------------------------------------
class _Recorder(HierarchySession):
    def __init__(self) -> None:
        super().__init__()
        self.problems: list[list[Level]] = []

    def solve(self, levels):  # type: ignore[override]
        self.problems.append(list(levels))
        return super().solve(levels)


def record(duration: float) -> dict[str, list[list[Level]]]:
    """The hierarchies of the three experiments' first ``duration`` seconds (of the 10 s circle)."""
    out = {}
    q0 = np.array([math.pi / 6] * 4)
    stacks = {f"{k} ({len(v[1])} levels)": v for k, v in _stacks().items()}
    for name, (a, tasks) in stacks.items():
        res = HierarchicalQP()
        rec = _Recorder()
        res.session = rec
        peintre.simulate_kinematic(a, tasks, q0, resolver=res, duration=duration, integrator="euler",
                                   engine="python")  # the Python loop calls the session at every tick
        out[name] = rec.problems
    arm = peintre.PlanarArm.default()
    path = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    qs = _start_on_circle(arm, path, TASK_Q_GUESS)
    free = peintre.simulate(arm, qs, None, 10.0, controller=peintre.TaskSpaceOneLayer(path, model=arm))
    class PythonLevels(HQPTaskSpace):  # the levels in Python: the session sees every hierarchy
        def levels(self, t, q, qd):  # noqa: ANN001, ANN202
            return super().levels(t, q, qd)

    ctrl = PythonLevels(path, model=arm, dt=1e-3, tau_max=0.99 * np.max(np.abs(free.tau), axis=0))
    rec = _Recorder()
    ctrl.session = rec
    peintre.simulate(arm, qs, None, duration, controller=ctrl)
    out["task-space-hqp-torque (3 levels, qdd)"] = rec.problems
    return out


def daqp_hierarchical(levels: list[Level]) -> np.ndarray:
    """DAQP's own hierarchical mode: every level's rows with a break point, one call."""
    import daqp

    rows, lo, up, sense, bps = [], [], [], [], []
    for lev in levels:
        if lev.A is not None:
            rows.append(lev.A), lo.append(lev.b), up.append(lev.b), sense.append(np.full(lev.m_eq, 5))
        if lev.C is not None:
            rows.append(lev.C), lo.append(np.maximum(lev.lower, -1e30)), up.append(np.minimum(lev.upper, 1e30))
            sense.append(np.zeros(lev.m_ineq))
        bps.append(sum(r.shape[0] for r in rows))
    n = levels[0].n
    x, _, flag, _ = daqp.solve(np.eye(n), np.zeros(n), np.ascontiguousarray(np.vstack(rows)), np.concatenate(up),
                               np.concatenate(lo), np.concatenate(sense).astype(np.int32),
                               break_points=np.array(bps, dtype=np.int32))
    if flag < 1:
        raise RuntimeError(f"DAQP hierarchical exit flag {flag}")
    return np.asarray(x)


def quadprog_weighted(levels: list[Level]) -> np.ndarray:
    """What pink and mink solve: one QP on the same rows, the inequality levels hard, the equality levels as
    weighted least squares (weight 1e-3 per level down, the order of the hierarchy) plus 1e-9 |x|^2."""
    import quadprog

    n = levels[0].n
    H, f = 1e-9 * np.eye(n), np.zeros(n)
    G, h = [], []
    w = 1.0
    for lev in levels:
        if lev.A is not None:
            H += w * lev.A.T @ lev.A
            f += w * lev.A.T @ lev.b
            w *= 1e-3
        if lev.C is not None:
            fl, fu = np.isfinite(lev.lower), np.isfinite(lev.upper)
            G += [lev.C[fl], -lev.C[fu]]
            h += [lev.lower[fl], -lev.upper[fu]]
    Cq = np.vstack(G).T if G else np.zeros((n, 0))
    return quadprog.solve_qp(H, f, np.ascontiguousarray(Cq), np.concatenate(h) if h else np.zeros(0), 0)[0]


def _slacks(levels: list[Level], x: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(np.concatenate(level_violation(lev, x))) for lev in levels])


def arm7_problems(count: int, seed: int = 0) -> list[list[Level]]:
    """Hierarchies of the size of a 7-joint arm's velocity-level control, along a random walk of ``q``: joint
    position limits (velocity damper, K = 50 1/s) and speed limits (2 rad/s) on every joint; a 6-row pose
    task (a 6 x 7 Jacobian of singular values 1 to 0.05, turning slowly); a band on joints 1 and 3 (+-0.3 rad);
    a 7-row posture."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, 7)
    U0, V0 = np.linalg.qr(rng.normal(size=(6, 6)))[0], np.linalg.qr(rng.normal(size=(7, 7)))[0]
    W = rng.normal(size=(7, 7)) * 0.02
    K, vmax, qmax = 50.0, 2.0, 2.5
    probs = []
    for i in range(count):
        V = V0 @ np.linalg.qr(np.eye(7) + (i % 200) * 1e-3 * (W - W.T))[0]
        J = (U0 * np.linspace(1.0, 0.05, 6)) @ V[:, :6].T
        lim = Level(C=np.eye(7), lower=np.maximum(-vmax, K * (-qmax - q)), upper=np.minimum(vmax, K * (qmax - q)))
        pose = Level(A=J, b=2.0 * np.sin(0.01 * i + np.arange(6)))
        band = Level(C=np.eye(7)[[1, 3]], lower=np.clip(K * (-0.3 - q[[1, 3]]), -vmax, vmax),
                     upper=np.clip(K * (0.3 - q[[1, 3]]), -vmax, vmax))  # a damper, within the speed limits
        posture = Level(A=np.eye(7), b=-10.0 * q)
        probs.append([lim, pose, band, posture])
        x = solve_hierarchy(probs[-1]).x
        q = q + 1e-3 * x
    return probs


#: The candidate whose arrays are packed before the clock starts: only the compiled call is timed.
KERNEL_ALONE = "compiled cascade, kernel alone (cold)"


def _packed_call(levels: list[Level]) -> tuple:
    P = _pack(levels, levels[0].n)
    L = len(levels)
    out = _cascade_out(levels[0].n, L, P.A.shape[0], P.C.shape[0])
    return P, np.zeros((L, levels[0].n)), np.zeros(L, dtype=bool), 1e-10, out, False


def solver_table(problems: dict[str, list[list[Level]]]) -> list[dict]:
    """Every candidate on every recorded problem, interleaved: per solve median/mean (us), failures, and against
    the compiled cascade's solution: the largest difference of ``x``, and how often a candidate's slacks are
    lexicographically worse (> 1e-6 relative at the first differing level)."""
    rows = []
    for name, probs in problems.items():
        ref = [solve_hierarchy(p) for p in probs]
        warm_c = HierarchySession("compiled")
        cands = {
            KERNEL_ALONE: None,
            "solve_hierarchy (cold)": lambda p: solve_hierarchy(p).x,
            "solve_hierarchy (warm: previous active sets)": lambda p, s=warm_c: s.solve(p).x,
            "quadprog, one weighted QP on the same rows": quadprog_weighted,
            "DAQP hierarchical mode": daqp_hierarchical,
        }
        stats = {c: {"times": [], "fails": 0, "dx": 0.0, "worse": 0} for c in cands}
        names = list(cands)
        for i, (p, r) in enumerate(zip(probs, ref, strict=True)):
            for cname in names[i % len(names):] + names[:i % len(names)]:  # a rotating order
                st = stats[cname]
                fn = cands[cname]
                try:
                    if fn is None:
                        args = _packed_call(p)
                        t0 = time.perf_counter()
                        failed, _ = KH.cascade(*args)
                        st["times"].append(time.perf_counter() - t0)
                        if failed:
                            raise RuntimeError("a level FAILED")
                        x = args[4].x
                    else:
                        t0 = time.perf_counter()
                        x = fn(p)
                        st["times"].append(time.perf_counter() - t0)
                except Exception:  # noqa: BLE001 - a candidate's failure is counted, not fatal
                    st["fails"] += 1
                    continue
                st["dx"] = max(st["dx"], float(np.max(np.abs(x - r.x))))
                d = (_slacks(p, x) - np.asarray(r.slack_norms)) / (1.0 + np.asarray(r.slack_norms))
                k = np.nonzero(np.abs(d) > 1e-6)[0]
                st["worse"] += int(k.size > 0 and d[k[0]] > 0)
        base = np.median(stats["quadprog, one weighted QP on the same rows"]["times"] or [math.nan])
        for cname, st in stats.items():
            us = 1e6 * np.asarray(st["times"]) if st["times"] else np.array([math.nan])
            rows.append({"problem": name, "solver": cname, "solves": len(probs), "median_us": float(np.median(us)),
                         "mean_us": float(np.mean(us)), "ratio_to_quadprog": float(np.median(us) / (1e6 * base)),
                         "failures": st["fails"], "max_dx": st["dx"], "lex_worse": st["worse"]})
    return rows


def _stacks() -> dict[str, tuple[peintre.PlanarArm, list]]:
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0)
    arm = limited_arm()
    return {"ik-hqp-limits": (arm, [JointLimits.from_arm(arm), EndEffectorTask(circle, gain=1000.0),
                                    JointTask(3, math.pi / 2, gain=10.0), JointTask(0, 0.0, gain=10.0)]),
            "ik-hqp-band": (peintre.PlanarArm.default(), [EndEffectorTask(circle, gain=300.0),
                                                          JointBand([0, 3], gain=50.0, margin=1e-8)])}


def run_table(repeats: int) -> list[dict]:
    """The 10 s runs: the compiled loop (``repeats`` times) and the Python loop (the tasks' Python code around
    the same compiled cascade; 1 s, x 10)."""
    q0 = np.array([math.pi / 6] * 4)
    rows = []
    for name, (arm, tasks) in _stacks().items():
        walls = {"compiled loop, 10 s": [], "Python loop, 1 s x 10": []}
        meds = {k: [] for k in walls}
        for _ in range(repeats):
            for label, engine, dur, scale in (("compiled loop, 10 s", "compiled", 10.0, 1.0),
                                              ("Python loop, 1 s x 10", "python", 1.0, 10.0)):
                res = HierarchicalQP()
                out = peintre.simulate_kinematic(arm, tasks, q0, resolver=res, duration=dur, integrator="euler",
                                                 engine=engine)
                walls[label].append(scale * out.meta["wall_time_s"])
                meds[label].append(res.timing()["solve_wall_time_median_us"])
        for label in walls:
            rows.append({"problem": name, "run": label, "wall_s_median": float(np.median(walls[label])),
                         "wall_s_min": float(np.min(walls[label])),
                         "per_solve_median_us": float(np.median(meds[label]))})
    return rows


# -- the peers ------------------------------------------------------------------------------------------------
def _circle_point(circle: peintre.Circle, t: float) -> np.ndarray:
    return np.asarray(circle.evaluate(np.array([t]))[0][0], dtype=float)


def _summary(t: np.ndarray, q: np.ndarray, qd: np.ndarray, err: np.ndarray, times: list[float],
             arm: peintre.PlanarArm, band: bool) -> dict:
    half = t >= t[-1] / 2
    pos = np.maximum(0.0, np.maximum(arm.q_min - q, q - arm.q_max)).max()
    spd = np.maximum(0.0, np.abs(qd) - arm.qd_max).max()
    out = {"per_solve_us": float(1e6 * np.median(times)), "circle_error_max_2nd_half": float(err[half].max()),
           "circle_error_rms": float(np.sqrt(np.mean(err**2))), "limit_violation_max": float(max(pos, spd))}
    if band:
        out["band_fraction"] = float(np.mean(np.all(np.abs(q[:, [0, 3]]) <= BAND + 1e-9, axis=1)))
    return out


def _q_from_pin(pin_q: np.ndarray, model) -> np.ndarray:
    out = []
    for j in range(1, model.njoints):
        i = model.joints[j].idx_q
        out.append(math.atan2(pin_q[i + 1], pin_q[i]) if model.joints[j].nq == 2 else pin_q[i])
    return np.array(out)


def run_pink(arm: peintre.PlanarArm, q0: np.ndarray, circle, dt: float, steps: int, posture: np.ndarray,
             band: bool) -> dict:
    import pink
    import pinocchio as pin
    from pink.limits import ConfigurationLimit, VelocityLimit

    model = pin.buildModelFromXML(peintre.to_urdf(arm))
    qp = np.zeros(model.nq)
    for j, qj in zip(range(1, model.njoints), q0, strict=True):
        i = model.joints[j].idx_q
        qp[i:i + model.joints[j].nq] = [math.cos(qj), math.sin(qj)] if model.joints[j].nq == 2 else [qj]
    config = pink.Configuration(model, model.createData(), qp)
    tip = pink.FrameTask("tip", position_cost=1.0, orientation_cost=0.0, gain=1.0)
    post = pink.PostureTask(cost=1e-3)
    post_q = qp.copy()
    for j, qj in zip(range(1, model.njoints), posture, strict=True):
        i = model.joints[j].idx_q
        post_q[i:i + model.joints[j].nq] = [math.cos(qj), math.sin(qj)] if model.joints[j].nq == 2 else [qj]
    post.set_target(post_q)
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    qs, qds, errs, times, ts = [], [], [], [], []
    for k in range(steps + 1):
        t = k * dt
        target = pin.SE3(np.eye(3), np.r_[_circle_point(circle, t + dt), 0.0])
        tip.set_target(target)
        q = _q_from_pin(config.q, model)
        t0 = time.perf_counter()
        v = pink.solve_ik(config, [tip, post], dt, solver="quadprog", limits=limits)
        times.append(time.perf_counter() - t0)
        qs.append(q), qds.append(v.copy()), ts.append(t)
        errs.append(float(np.linalg.norm(peintre.forward_kinematics(arm, q)[:2] - _circle_point(circle, t))))
        config.integrate_inplace(v, dt)
    return _summary(np.array(ts), np.array(qs), np.array(qds), np.array(errs), times, arm, band)


def run_mink(arm: peintre.PlanarArm, q0: np.ndarray, circle, dt: float, steps: int, posture: np.ndarray,
             band: bool) -> dict:
    import mink
    import mujoco

    model = mujoco.MjModel.from_xml_string(peintre.to_urdf(arm, mujoco=True))
    config = mink.Configuration(model, q=np.array(q0, dtype=float))
    tip = mink.FrameTask("tip", "body", position_cost=1.0, orientation_cost=0.0, gain=1.0)
    post = mink.PostureTask(model, cost=1e-3)
    post.set_target(np.array(posture, dtype=float))
    vel = {model.joint(j).name: SPEED for j in range(model.njnt)} if np.all(np.isfinite(arm.qd_max)) else {}
    limits = [mink.ConfigurationLimit(model)] + ([mink.VelocityLimit(model, vel)] if vel else [])
    qs, qds, errs, times, ts = [], [], [], [], []
    for k in range(steps + 1):
        t = k * dt
        tip.set_target(mink.SE3.from_translation(np.r_[_circle_point(circle, t + dt), 0.0]))
        q = config.q.copy()
        t0 = time.perf_counter()
        v = mink.solve_ik(config, [tip, post], dt, solver="quadprog", limits=limits)
        times.append(time.perf_counter() - t0)
        qs.append(q), qds.append(v.copy()), ts.append(t)
        errs.append(float(np.linalg.norm(peintre.forward_kinematics(arm, q)[:2] - _circle_point(circle, t))))
        config.integrate_inplace(v, dt)
    return _summary(np.array(ts), np.array(qs), np.array(qds), np.array(errs), times, arm, band)


def run_peintre(arm: peintre.PlanarArm, tasks: list, q0: np.ndarray, dt: float, steps: int, band: bool) -> dict:
    res = HierarchicalQP()
    t0 = time.perf_counter()
    out = peintre.simulate_kinematic(arm, tasks, q0, resolver=res, dt=dt, duration=steps * dt, integrator="euler")
    wall = time.perf_counter() - t0
    s = _summary(out.t, out.q, out.qd, out["task_error"], res.session.solve_times, arm, band)
    return {**s, "whole_run_s": wall}


def peer_table(duration: float) -> list[dict]:
    dt, steps = 1e-3, int(round(duration / 1e-3))
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0)
    rows = []
    # the limits problem: limits hard, then the circle, then q4 = pi/2, q1 = 0 (weighted QPs: a posture task)
    arm = limited_arm()
    q0 = peintre.solve_ik(arm, _circle_point(circle, 0.0), [0.0, 1.0, 1.0, math.pi / 2]).q
    posture = np.array([0.0, q0[1], q0[2], math.pi / 2])
    tasks = [JointLimits.from_arm(arm), EndEffectorTask(circle, gain=1.0 / dt), JointTask(3, math.pi / 2, gain=10.0),
             JointTask(0, 0.0, gain=10.0)]
    for lib, fn in (("peintre HQP", None), ("pink", run_pink), ("mink", run_mink)):
        r = run_peintre(arm, tasks, q0, dt, steps, False) if fn is None else fn(arm, q0, circle, dt, steps,
                                                                              posture, False)
        rows.append({"problem": "ik-hqp-limits", "library": lib, **r})
    # the band problem: a start on the circle inside the band; peers hold the band as configuration limits
    band_arm = peintre.PlanarArm.default().replace(q_min=[-BAND, -math.inf, -math.inf, -BAND],
                                                   q_max=[BAND, math.inf, math.inf, BAND])
    q0 = np.asarray(peintre.solve_ik(band_arm, _circle_point(circle, 0.0), [0.0, 1.2, 0.8, 0.0], limits=True).q)
    if not np.all(np.abs(q0[[0, 3]]) < BAND):
        raise RuntimeError(f"no start on the circle inside the band: {q0}")
    tasks = [EndEffectorTask(circle, gain=1.0 / dt), JointBand([0, 3], gain=50.0, margin=1e-8)]
    for lib, fn in (("peintre HQP", None), ("pink", run_pink), ("mink", run_mink)):
        a = peintre.PlanarArm.default() if fn is None else band_arm
        r = run_peintre(a, tasks, q0, dt, steps, True) if fn is None else fn(a, q0, circle, dt, steps, q0, True)
        rows.append({"problem": "ik-hqp-band", "library": lib, **r})
    return rows


def _table(rows: list[dict], cols: list[str]) -> str:
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = ""
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, "")
            cells.append(f"{v:.3g}" if isinstance(v, float) else str(v))
        body += "| " + " | ".join(cells) + " |\n"
    return head + body


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="0.5 s of recorded problems, 2 s peer runs")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()}")
    problems = record(0.5 if args.quick else 2.0)
    problems["7-joint arm (4 levels: limits, 6-row pose, band, posture)"] = arm7_problems(500 if args.quick else 2000)
    solvers = solver_table(problems)
    print(_table(solvers, ["problem", "solver", "solves", "median_us", "mean_us", "ratio_to_quadprog", "failures",
                           "max_dx", "lex_worse"]))
    runs = run_table(1 if args.quick else 3)
    print(_table(runs, ["problem", "run", "wall_s_median", "wall_s_min", "per_solve_median_us"]))
    peers = peer_table(2.0 if args.quick else 10.0)
    print(_table(peers, ["problem", "library", "per_solve_us", "circle_error_max_2nd_half", "circle_error_rms",
                         "band_fraction", "limit_violation_max", "whole_run_s"]))
    if args.json:
        args.json.write_text(json.dumps({"solvers": solvers, "runs": runs, "peers": peers}, indent=1))
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
