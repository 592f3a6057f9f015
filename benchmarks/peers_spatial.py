"""Inverse kinematics on a spatial arm (issue 23 point 4): peintre's strict hierarchy against pink and mink, the
same tasks, start, limits and step, in one process.

Run: ``PYTHONPATH=src python benchmarks/peers_spatial.py [--quick] [--out FILE]``.

The arm: ``tests/robots/arm7_hand.urdf`` (tip ``arm7_hand_tcp``), from ``Q0`` (tests/test_spatial_clik.py's
posture). The path: ``Circle3D(p0 - (0, 0, R), R, T, normal=(1, 0, 0))`` (a vertical circle of radius R = 0.1 m
in front of the arm through the tip's start, one turn in T = 5 s), the orientation held at the start's
(``HeldOrientation``). Step dt = 5 ms (1000 steps), explicit Euler ``q+ = q + dt qd`` for all three.

What each solver is asked, every step k (time t_k):

* peintre: ``simulate_kinematic(arm, [JointLimits(q_min, q_max, qd_max=qd_max, gain=50), FramePoseTask(path,
  gain=20)], Q0, resolver=HierarchicalQP(), dt, integrator="euler")`` -- strictly: the limits (velocity damper
  ``50 (q_min - q) <= qd <= 50 (q_max - q)`` and ``|qd| <= qd_max``) first, then the pose
  ``J qd = xd_d(t_k) + 20 e`` in the least-squares sense over the limits' feasible set.
* pink 4 (``pink.solve_ik``, solver daqp): ``FrameTask("arm7_hand_tcp", position_cost=1, orientation_cost=1,
  gain=1)`` targeting the path's pose at t_{k+1}, ``PostureTask(cost=1e-3)`` to Q0, ``ConfigurationLimit``
  (the file's position limits, its default gain 0.5) and ``VelocityLimit`` (the file's velocity limits) as
  constraints, ``damping=1e-12``.
* mink (``mink.solve_ik``, solver daqp) on the same chain in MuJoCo (the MJCF of ``spatial_loops.mjcf``):
  ``FrameTask("arm7_hand_tcp", "site", position_cost=1, orientation_cost=1, gain=1)`` to the pose at t_{k+1},
  ``PostureTask(cost=1e-3)`` to Q0, ``ConfigurationLimit`` (gain 0.95) and ``VelocityLimit`` (the file's).

Cases: ``nominal`` (the file's limits), ``tight`` (joint 4's limits tightened to Q0 +- 0.02 rad so that the circle
is not reachable within them: all three hold limits as constraints, all give way on the pose), ``elbow`` (an
equality-like task above the pose: the elbow ``arm7_link4``'s position held at its start. peintre: strictly
above the pose (``FramePositionTask(p_elbow, frame="arm7_link4", gain=20)`` at level 2); pink and mink: a
``FrameTask`` on that frame with ``position_cost=1, orientation_cost=0`` weighted beside the pose task).

Measured per run: the time per step (µs; everything the user's loop does: the tasks, the solve, the
integration), peintre's per-solve time (its session's), and each level's error measured alike on the q
trajectory with peintre's ``frame_pose``: the limit violation max (rad; and the speed violation, rad/s), the
elbow's position error max (m), the tip's position (m) and orientation (rad) error max against the path.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import peintre  # noqa: E402
from benchmarks import spatial_loops  # noqa: E402
from peintre.redundancy import HierarchicalQP, JointLimits  # noqa: E402
from peintre.tasks import Circle3D, FramePoseTask, FramePositionTask, HeldOrientation, PosePath  # noqa: E402

URDF = spatial_loops.URDF
TIP = spatial_loops.TIP
ELBOW = "arm7_link4"
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
RADIUS, DURATION, DT = 0.1, 5.0, 5e-3
GAIN, LIMIT_GAIN, POSTURE_COST = 20.0, 50.0, 1e-3
CASES = ("nominal", "tight", "elbow")

__all__ = ["setup", "run_peintre", "run_pink", "run_mink", "errors", "compare", "main"]


def setup(case: str = "nominal", duration: float = DURATION) -> dict:
    """The arm, the path and the limits of a case (see the module docstring)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(URDF, tip=TIP)
    T0 = peintre.frame_pose(arm, Q0)
    circle = Circle3D(T0[:3, 3] - [0.0, 0.0, RADIUS], RADIUS, DURATION, normal=(1.0, 0.0, 0.0))
    path = PosePath(circle, HeldOrientation(T0[:3, :3]))
    lo, hi = np.array(arm.q_min, float), np.array(arm.q_max, float)
    if case == "tight":  # joint 4 (the elbow) within +-0.02 rad of its start: the wrist's distance to the
        lo[3], hi[3] = Q0[3] - 0.02, Q0[3] + 0.02  # shoulder is then all but fixed, which the circle is not
    steps = int(round(duration / DT))
    t = np.arange(steps + 1) * DT
    return {"case": case, "arm": arm, "path": path, "q_min": lo, "q_max": hi, "qd_max": np.array(arm.qd_max, float),
            "steps": steps, "t": t, "elbow": peintre.frame_pose(arm, Q0, ELBOW)[:3, 3].copy(), "T0": T0}


def _targets(s: dict) -> np.ndarray:
    """The path's pose (4, 4) at every t_k."""
    return np.ascontiguousarray(s["path"].evaluate(s["t"])[0])


# ------------------------------------------------------------------------------------------ solvers
def run_peintre(s: dict) -> dict:
    levels = [JointLimits(s["q_min"], s["q_max"], qd_max=s["qd_max"], gain=LIMIT_GAIN, n=s["arm"].n)]
    if s["case"] == "elbow":
        levels.append(FramePositionTask(s["elbow"], frame=ELBOW, gain=GAIN))
    levels.append(FramePoseTask(s["path"], gain=GAIN))
    hqp = HierarchicalQP()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = peintre.simulate_kinematic(s["arm"], levels, Q0, resolver=hqp, duration=s["steps"] * DT, dt=DT,
                                         integrator="euler")
    wall = time.perf_counter() - t0
    tm = hqp.timing()
    return {"q": np.asarray(res.q), "step_us": 1e6 * wall / s["steps"],
            "solve_us": tm.get("solve_wall_time_median_us", float("nan"))}


def run_pink(s: dict, targets: np.ndarray) -> dict:
    import pink
    import pinocchio as pin
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    _, model, data = spatial_loops.pin_model(s["arm"])
    model.lowerPositionLimit = s["q_min"].copy()
    model.upperPositionLimit = s["q_max"].copy()
    model.velocityLimit = s["qd_max"].copy()
    data = model.createData()
    tip = FrameTask(TIP, position_cost=1.0, orientation_cost=1.0, gain=1.0)
    posture = PostureTask(cost=POSTURE_COST)
    tasks = [tip, posture]
    conf = pink.Configuration(model, data, Q0.copy())
    posture.set_target(Q0.copy())
    if s["case"] == "elbow":
        elbow = FrameTask(ELBOW, position_cost=1.0, orientation_cost=0.0, gain=1.0)
        elbow.set_target(conf.get_transform_frame_to_world(ELBOW).copy())
        tasks.append(elbow)
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    Q = np.empty((s["steps"] + 1, s["arm"].n))
    Q[0] = Q0
    solve = 0.0
    t0 = time.perf_counter()
    for k in range(s["steps"]):
        tip.set_target(pin.SE3(targets[k + 1][:3, :3], targets[k + 1][:3, 3]))
        ts = time.perf_counter()
        v = pink.solve_ik(conf, tasks, DT, solver="daqp", limits=limits, safety_break=False)
        solve += time.perf_counter() - ts
        conf.integrate_inplace(v, DT)
        Q[k + 1] = conf.q
    wall = time.perf_counter() - t0
    return {"q": Q, "step_us": 1e6 * wall / s["steps"], "solve_us": 1e6 * solve / s["steps"]}


def run_mink(s: dict, targets: np.ndarray) -> dict:
    import mink
    import mujoco

    model = mujoco.MjModel.from_xml_string(spatial_loops.mjcf(s["arm"]))
    model.jnt_range[:, 0], model.jnt_range[:, 1] = s["q_min"], s["q_max"]
    conf = mink.Configuration(model, Q0.copy())
    tip = mink.FrameTask(TIP, "site", position_cost=1.0, orientation_cost=1.0, gain=1.0)
    posture = mink.PostureTask(model, cost=POSTURE_COST)
    posture.set_target(Q0.copy())
    tasks = [tip, posture]
    if s["case"] == "elbow":
        elbow = mink.FrameTask(ELBOW, "body", position_cost=1.0, orientation_cost=0.0, gain=1.0)
        elbow.set_target(conf.get_transform_frame_to_world(ELBOW, "body"))
        tasks.append(elbow)
    names = s["arm"].joint_names
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, dict(zip(names, s["qd_max"], strict=True)))]
    Q = np.empty((s["steps"] + 1, s["arm"].n))
    Q[0] = Q0
    solve = 0.0
    t0 = time.perf_counter()
    for k in range(s["steps"]):
        T = targets[k + 1]
        tip.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(T[:3, :3]), T[:3, 3]))
        ts = time.perf_counter()
        v = mink.solve_ik(conf, tasks, DT, solver="daqp", limits=limits)
        solve += time.perf_counter() - ts
        conf.integrate_inplace(v, DT)
        Q[k + 1] = conf.q
    wall = time.perf_counter() - t0
    return {"q": Q, "step_us": 1e6 * wall / s["steps"], "solve_us": 1e6 * solve / s["steps"]}


# ------------------------------------------------------------------------------------------ errors
def errors(s: dict, Q: np.ndarray, targets: np.ndarray) -> dict[str, float]:
    """Each level's error over the run, measured alike for every solver (peintre's frame_pose)."""
    from peintre.tasks import so3_log

    arm = s["arm"]
    T = peintre.frame_pose(arm, Q)
    pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
    rot = np.array([np.linalg.norm(so3_log(targets[k, :3, :3] @ T[k, :3, :3].T)) for k in range(len(Q))])
    qd = np.diff(Q, axis=0) / DT
    out = {
        "limit_violation": float(max(0.0, np.max(Q - s["q_max"]), np.max(s["q_min"] - Q))),
        "speed_violation": float(max(0.0, np.max(np.abs(qd) - s["qd_max"]))),
        "position_error_max": float(pos.max()),
        "orientation_error_max": float(rot.max()),
    }
    if s["case"] == "elbow":
        pe = peintre.frame_pose(arm, Q, ELBOW)[:, :3, 3]
        out["elbow_error_max"] = float(np.linalg.norm(pe - s["elbow"], axis=1).max())
    return out


SOLVERS = {"peintre": None, "pink": "pink", "mink": "mink"}


def compare(case: str, duration: float = DURATION, repeat: int = 1) -> dict:
    """Run the three on a case (the fastest of ``repeat`` runs for the times); each missing peer is reported."""
    s = setup(case, duration)
    targets = _targets(s)
    runs = {"peintre": lambda: run_peintre(s), "pink": lambda: run_pink(s, targets),
            "mink": lambda: run_mink(s, targets)}
    out: dict = {}
    best: dict = {}
    run_peintre(setup(case, 0.02))  # compile / load peintre's kernels
    for _ in range(repeat):  # interleaved rounds
        for name, fn in runs.items():
            if name in out and "unavailable" in out[name]:
                continue
            try:
                r = fn()
            except ImportError as exc:
                out[name] = {"unavailable": str(exc)}
                continue
            if name not in best or r["step_us"] < best[name]["step_us"]:
                best[name] = r
    for name, r in best.items():
        out[name] = {"step_us": r["step_us"], "solve_us": r["solve_us"], **errors(s, r["q"], targets)}
    return out


def _table(res: dict) -> str:
    cols = ["step_us", "solve_us", "limit_violation", "speed_violation", "elbow_error_max", "position_error_max",
            "orientation_error_max"]
    lines = []
    for case, rows in res["cases"].items():
        lines += [f"\ncase {case}:", "| solver | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for name, r in rows.items():
            if "unavailable" in r:
                lines.append(f"| {name} | {r['unavailable']} |")
                continue
            cells = [f"{r[c]:.1f}" if c.endswith("_us") else (f"{r[c]:.1e}" if c in r else "-") for c in cols]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for p in ("peintre", "pin", "pin-pink", "mink", "mujoco", "daqp", "qpsolvers"):
        try:
            out[p] = version(p)
        except PackageNotFoundError:
            out[p] = "not installed"
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 s of the path, one round")
    ap.add_argument("--out", type=Path, help="write the results as JSON here")
    args = ap.parse_args(argv)
    load = os.getloadavg()
    duration, repeat = (1.0, 1) if args.quick else (DURATION, 3)
    res = {"cases": {c: compare(c, duration, repeat) for c in CASES}, "versions": versions()}
    res["load"] = [load, os.getloadavg()]
    print(_table(res))
    print("versions:", ", ".join(f"{k} {v}" for k, v in res["versions"].items()))
    print(f"load average before / after: {', '.join(f'{x:.2f}' for x in load)} / "
          f"{', '.join(f'{x:.2f}' for x in res['load'][1])}")
    if args.out:
        args.out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
