"""The computed-torque closed loop and the batch on a spatial arm (issue 22 point 6): peintre against the loop a
user writes with Pinocchio and with MuJoCo, interleaved in one process.

Run: ``PYTHONPATH=src python benchmarks/spatial_loops.py [--quick] [--out FILE]``.

The arm is the Panda-like 7-joint fixture ``tests/robots/arm7_hand.urdf`` (tip ``arm7_hand_tcp``, the fingers
locked off the chain) read by ``peintre.load_robot``, with its **torque limits removed and its friction set to
zero** (``arm.replace(tau_max=inf, viscous=0, coulomb=0)``): computed torque then cancels the dynamics exactly
(nothing saturates), and Pinocchio's ``rnea``/``aba`` and MuJoCo's dynamics (whose Coulomb friction is a
constraint, not a torque) integrate the same ODE as peintre. The torque the run asks for is reported against
the file's effort limits (``tau_over_file_limit``).

The loop (all three alike): computed torque ``tau = M v + C qd + G`` with
``v = qdd_d + Kp (q_d - q) + Kd (qd_d - qd)``, Kp = 100, Kd = 20, tracking a quintic from ``Q0`` to ``Q_GOAL``
in 5 s, RK4 with dt = 1 ms, the control period equal to the step and the torque held over it; the reference
sampled at the ticks once, before the loop.

* (a) peintre: ``peintre.simulate(arm, Q0, None, 5, dt=1e-3, controller=ComputedTorque(spline, gains=(100,
  20)), integrator="rk4", control_dt=1e-3)`` (one compiled loop, the Result with its series).
* (b) Pinocchio, in Python: ``pin.rnea(model, data, q, qd, v)`` once per tick, four ``pin.aba`` per RK4 step;
  the model is the same file through ``buildModelFromXML`` + ``buildReducedModel`` (fingers locked at zero),
  gravity and armature set from the arm.
* (c) MuJoCo, in Python: the same chain as MJCF written from the SpatialArm's parameters (:func:`mjcf`: body
  placements, joint axes, masses, centres of mass, full inertias, armature; no geoms, contacts and
  constraints disabled), ``opt.integrator = RK4``, timestep 1 ms; per tick ``mj_inverse`` with ``qacc = v``
  into ``qfrc_applied``, then ``mj_step`` -- the planar benchmark's MuJoCo row (``cases.mujoco_loop``).

Before timing: MuJoCo's ``qM`` (``mj_fullM``) and ``qfrc_bias`` must equal peintre's M and ``C qd + G`` to 1e-8
on random states, and the trajectories of (b) and (c) must equal (a)'s to 1e-8.

Batch: ``peintre.simulate_batch`` of 1000 arms from starts ``Q0 + U(-0.1, 0.1)`` under the same computed
torque, 1 s, against ``mujoco.rollout`` of the same MJCF model (open loop, zero control, the same robots and
steps, ``nthread`` = the cores), in robot-steps per second; peintre also recording one tick in 100
(``record_every=100``: the default records q, qd, tau of every tick, 170 MB for 1000 robots x 1 s).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import peintre  # noqa: E402
from benchmarks import timing  # noqa: E402
from benchmarks.references import mujoco_full_mass  # noqa: E402

URDF = ROOT / "tests" / "robots" / "arm7_hand.urdf"
TIP = "arm7_hand_tcp"
TOL = 1e-8
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q_GOAL = np.array([0.6, 0.3, -0.4, -1.2, 0.5, 1.2, -0.3])
KP, KD = 100.0, 20.0
DT = 1e-3
BATCH = 1000

__all__ = ["arm7", "mjcf", "pin_model", "reference", "peintre_loop", "pinocchio_loop", "mujoco_loop",
           "model_check", "agreement", "closed_loop", "batch", "main"]


def arm7(*, friction: bool = False, torque_limits: bool = False) -> peintre.SpatialArm:
    """The fixture as peintre reads it; by default without friction and torque limits (see the docstring)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(URDF, tip=TIP)
    changes: dict = {}
    if not friction:
        changes.update(viscous=np.zeros(arm.n), coulomb=np.zeros(arm.n))
    if not torque_limits:
        changes["tau_max"] = np.full(arm.n, np.inf)
    return arm.replace(**changes) if changes else arm


# ------------------------------------------------------------------------------------------- models
def _quat(R: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix (Shepperd's method; MuJoCo renormalises)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def _f(values) -> str:  # noqa: ANN001
    return " ".join(repr(float(v)) for v in np.ravel(values))


def mjcf(arm, *, timestep: float = DT, integrator: str = "RK4") -> str:  # noqa: ANN001
    """MJCF text of a SpatialArm's chain, from its parameters (no geoms: nothing to collide or draw).

    Body i is placed by ``placements[i]`` in body i-1 (the base pose composed into the first), with a hinge
    (or slide) along ``axes[i]`` at its origin, its mass, centre of mass and full inertia about the centre of
    mass (``fullinertia``: MuJoCo diagonalises it), the joint's armature, range and no damping or friction
    loss; each tool frame is a site. Contacts and constraints are disabled (the joint ranges stay in the
    model for inverse-kinematics libraries that read them, e.g. mink).
    """
    g = _f(arm.gravity)
    lines = [
        f'<mujoco model="{arm.name}">',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{timestep!r}" integrator="{integrator}" gravity="{g}">',
        '    <flag contact="disable" constraint="disable"/>',
        "  </option>",
        "  <worldbody>",
    ]
    indent = "    "
    sites: dict[int, list] = {}
    for fr in arm.frames:
        sites.setdefault(fr.parent, []).append(fr)
    for i in range(arm.n):
        P = np.asarray(arm.placements[i], float)
        if i == 0:
            P = np.asarray(arm.base, float) @ P
        lines.append(f'{indent}<body name="{arm.link_names[i]}" pos="{_f(P[:3, 3])}" quat="{_f(_quat(P[:3, :3]))}">')
        kind = "slide" if bool(arm.prismatic[i]) else "hinge"
        lo, hi = float(arm.q_min[i]), float(arm.q_max[i])
        rng = f' range="{lo!r} {hi!r}"' if np.isfinite(lo) and np.isfinite(hi) else ""
        lines.append(
            f'{indent}  <joint name="{arm.joint_names[i]}" type="{kind}" axis="{_f(arm.axes[i])}" pos="0 0 0"'
            f' armature="{float(arm.armature[i])!r}" damping="0" frictionloss="0"{rng}/>'
        )
        inertia = np.asarray(arm.inertias[i], float)
        full = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
        lines.append(
            f'{indent}  <inertial pos="{_f(arm.coms[i])}" mass="{float(arm.masses[i])!r}" fullinertia="{_f(full)}"/>'
        )
        for fr in sites.get(i, []):
            T = np.asarray(fr.placement, float)
            lines.append(f'{indent}  <site name="{fr.name}" pos="{_f(T[:3, 3])}" quat="{_f(_quat(T[:3, :3]))}"/>')
        indent += "  "
    for _ in range(arm.n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


def mujoco_model(arm):  # noqa: ANN001, ANN201
    """``(mujoco, model, data)`` of :func:`mjcf`."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(mjcf(arm))
    return mujoco, model, mujoco.MjData(model)


def pin_model(arm):  # noqa: ANN001, ANN201
    """``(pin, model, data)``: the fixture in Pinocchio, fingers locked (``buildReducedModel``), gravity and
    armature from the arm, as tests/test_loop_kinds.py builds it."""
    import pinocchio as pin

    full = pin.buildModelFromXML(URDF.read_text())
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in arm.joint_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    if list(model.names[1:]) != list(arm.joint_names):
        raise RuntimeError(f"Pinocchio's joints {list(model.names[1:])} are not peintre's {arm.joint_names}")
    model.gravity.linear = np.asarray(arm.gravity, dtype=float)
    model.armature = np.asarray(arm.armature, dtype=float)
    return pin, model, model.createData()


# ------------------------------------------------------------------------------------------- loops
def spline(duration: float = 5.0):  # noqa: ANN201
    return peintre.JointSpline(Q0, Q_GOAL, 5.0 if duration < 5.0 else duration, "quintic")


def reference(duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q_d, qd_d, qdd_d)`` at the ticks ``k dt``, k = 0..steps (the quintic lasts 5 s, or ``duration``)."""
    steps = int(round(duration / DT))
    q, qd, qdd = spline(duration).evaluate(np.arange(steps + 1) * DT)
    return np.ascontiguousarray(q), np.ascontiguousarray(qd), np.ascontiguousarray(qdd)


def controller(duration: float = 5.0):  # noqa: ANN201
    return peintre.control.ComputedTorque(spline(duration), gains=(KP, KD))


ENGINE = "auto"  #: peintre's engine for (a); ``--engine python`` runs its Python loop (a diagnosis, not timed as (a))


def peintre_loop(arm, duration: float):  # noqa: ANN001, ANN201
    """(a): ``peintre.simulate`` (a Result)."""
    return peintre.simulate(arm, Q0, None, duration, dt=DT, controller=controller(duration), integrator="rk4",
                            control_dt=DT, engine=ENGINE)


def pinocchio_loop(handles, duration: float, ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # noqa: ANN001
    """(b): the loop in Python around ``pin.rnea`` (the law, once per tick) and ``pin.aba`` (each RK4 stage)."""
    pin, model, data = handles
    aba, rnea = pin.aba, pin.rnea
    qr, qdr, qddr = ref
    steps, h = int(round(duration / DT)), DT
    n = model.nv
    Q, QD, TAU = np.empty((steps + 1, n)), np.empty((steps + 1, n)), np.empty((steps + 1, n))
    q, qd = Q0.copy(), np.zeros(n)
    Q[0], QD[0] = q, qd
    h2, h6 = 0.5 * h, h / 6.0
    for k in range(steps):
        tau = rnea(model, data, q, qd, qddr[k] + KP * (qr[k] - q) + KD * (qdr[k] - qd))
        a1 = aba(model, data, q, qd, tau)
        v2 = qd + h2 * a1
        a2 = aba(model, data, q + h2 * qd, v2, tau)
        v3 = qd + h2 * a2
        a3 = aba(model, data, q + h2 * v2, v3, tau)
        v4 = qd + h * a3
        a4 = aba(model, data, q + h * v3, v4, tau)
        q = q + h6 * (qd + 2.0 * v2 + 2.0 * v3 + v4)
        qd = qd + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        Q[k + 1], QD[k + 1], TAU[k] = q, qd, tau
    TAU[steps] = TAU[steps - 1]
    return Q, QD, TAU


def mujoco_loop(handles, duration: float, ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # noqa: ANN001
    """(c): ``mj_inverse`` (``qacc = v``) into ``qfrc_applied`` per tick, then ``mj_step`` with RK4 (as
    ``benchmarks/cases.py``'s ``mujoco_loop`` does for the planar arm)."""
    mujoco, model, data = handles
    qr, qdr, qddr = ref
    steps = int(round(duration / DT))
    n = model.nv
    model.opt.timestep = DT
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    mujoco.mj_resetData(model, data)
    data.qpos[:] = Q0
    Q, QD, TAU = np.empty((steps + 1, n)), np.empty((steps + 1, n)), np.empty((steps + 1, n))
    Q[0], QD[0] = data.qpos, data.qvel
    inverse, step = mujoco.mj_inverse, mujoco.mj_step
    qpos, qvel, qacc, qfrc_inv, qfrc_app = data.qpos, data.qvel, data.qacc, data.qfrc_inverse, data.qfrc_applied
    for k in range(steps):
        qacc[:] = qddr[k] + KD * (qdr[k] - qvel) + KP * (qr[k] - qpos)
        inverse(model, data)
        qfrc_app[:] = qfrc_inv
        TAU[k] = qfrc_inv
        step(model, data)
        Q[k + 1], QD[k + 1] = qpos, qvel
    TAU[steps] = TAU[steps - 1]
    qfrc_app[:] = 0.0
    return Q, QD, TAU


# ------------------------------------------------------------------------------------------- checks
def model_check(arm, handles, samples: int = 10, seed: int = 2) -> dict[str, float]:  # noqa: ANN001
    """Largest relative difference of MuJoCo's ``qM`` and ``qfrc_bias`` from peintre's M and ``C qd + G``
    on random states; raises beyond 1e-8."""
    mujoco, model, data = handles
    rng = np.random.default_rng(seed)
    worst = {"M": 0.0, "bias": 0.0}
    M = np.zeros((model.nv, model.nv))
    full_m = mujoco_full_mass(mujoco, model, data)
    for _ in range(samples):
        q, qd = rng.uniform(-1.5, 1.5, arm.n), rng.normal(size=arm.n)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        full_m(M)
        ours_m = peintre.mass_matrix(arm, q)
        ours_b = peintre.inverse_dynamics(arm, q, qd, np.zeros(arm.n))  # friction is zero here
        worst["M"] = max(worst["M"], float(np.abs(M - ours_m).max() / np.abs(ours_m).max()))
        worst["bias"] = max(worst["bias"], float(np.abs(data.qfrc_bias - ours_b).max() / np.abs(ours_b).max()))
    if not max(worst.values()) <= TOL:
        raise RuntimeError(f"MuJoCo's model is not peintre's (relative, tolerance {TOL}): {worst}")
    return worst


def agreement(arm, pin_h, mj_h, duration: float) -> dict[str, float]:  # noqa: ANN001
    """Largest |q| and |qd| difference of (b) and (c) from (a) over the run; raises beyond 1e-8 (scaled by
    max(1, |x|))."""
    ref = reference(duration)
    res = peintre_loop(arm, duration)
    out = {"tau_over_file_limit": float(np.max(np.abs(np.asarray(res.tau)) / arm7(torque_limits=True).tau_max)),
           "tracking_error_max": float(np.abs(np.asarray(res.q) - ref[0]).max())}
    for name, fn, h in (("pinocchio", pinocchio_loop, pin_h), ("mujoco", mujoco_loop, mj_h)):
        if h is None:
            continue
        Q, QD, _ = fn(h, duration, ref)
        dq = float(np.abs(Q - res.q).max() / max(1.0, np.abs(Q).max()))
        dqd = float(np.abs(QD - res.qd).max() / max(1.0, np.abs(QD).max()))
        out[f"{name}_q"], out[f"{name}_qd"] = dq, dqd
        if not max(dq, dqd) <= TOL:
            raise RuntimeError(f"{name}'s trajectory differs from peintre's by {max(dq, dqd):.3g} (> {TOL})")
    return out


def _handles(arm):  # noqa: ANN001, ANN202
    pin_h = mj_h = None
    try:
        pin_h = pin_model(arm)
    except ImportError:
        pass
    try:
        mj_h = mujoco_model(arm)
    except ImportError:
        pass
    return pin_h, mj_h


# ------------------------------------------------------------------------------------------- timing
def closed_loop(duration: float = 5.0, *, quick: bool = False) -> dict:
    """The checks, then (a), (b), (c) timed in interleaved rounds; ratios a/b and a/c."""
    arm = arm7()
    pin_h, mj_h = _handles(arm)
    out: dict = {"duration": duration, "dt": DT}
    if mj_h is not None:
        out["mujoco_model"] = model_check(arm, mj_h)
    out["agreement"] = agreement(arm, pin_h, mj_h, duration)
    ref = reference(duration)
    fns = {"peintre": lambda: peintre_loop(arm, duration)}
    if pin_h is not None:
        fns["pinocchio"] = lambda: pinocchio_loop(pin_h, duration, ref)
    if mj_h is not None:
        fns["mujoco"] = lambda: mujoco_loop(mj_h, duration, ref)
    t = timing.wall_interleaved(fns, repeat=3 if quick else 9)
    out["times"] = {k: v["median"] for k, v in t.items()}
    out["runs"] = {k: v["runs"] for k, v in t.items()}
    for k in ("pinocchio", "mujoco"):
        if k in t:
            out[f"ratio_{k}"] = t["peintre"]["median"] / t[k]["median"]
    return out


def starts(size: int = BATCH, seed: int = 3) -> np.ndarray:
    return Q0 + np.random.default_rng(seed).uniform(-0.1, 0.1, (size, len(Q0)))


def batch(size: int = BATCH, duration: float = 1.0, *, quick: bool = False) -> dict:
    """``simulate_batch`` (computed torque) against ``mujoco.rollout`` (open loop, zero control), robot-steps/s."""
    arm = arm7()
    q0s = starts(size)
    steps = int(round(duration / DT))
    ctrl = controller()
    kw = dict(controller=ctrl, dt=DT, integrator="rk4", control_dt=DT)
    peintre.simulate_batch(arm, q0s[:2], None, 0.01, **kw)  # compile / load
    b = peintre.simulate_batch(arm, q0s[:3], None, 0.2, **kw)
    one = peintre.simulate(arm, q0s[1], None, 0.2, **kw)
    out: dict = {"size": size, "steps": steps, "batch_vs_simulate": float(np.abs(b.q[1] - one.q).max())}
    nthread = os.cpu_count() or 1
    fns = {"peintre": lambda: peintre.simulate_batch(arm, q0s, None, duration, **kw),
           "peintre_rec100": lambda: peintre.simulate_batch(arm, q0s, None, duration, record_every=100, **kw)}
    try:
        import mujoco
        from mujoco import rollout
    except ImportError:
        mujoco = None
    pool = None
    if mujoco is not None:
        _, model, data = mujoco_model(arm)
        kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state0 = np.empty((size, mujoco.mj_stateSize(model, kind)))
        for i, q0 in enumerate(q0s):
            mujoco.mj_resetData(model, data)
            data.qpos[:] = q0
            mujoco.mj_getState(model, data, state0[i], kind)
        control = np.zeros((size, steps, model.nu))
        datas = [mujoco.MjData(model) for _ in range(nthread)]
        pool = rollout.Rollout(nthread=nthread)
        fns["mujoco"] = lambda: pool.rollout(model, datas, state0, control, nstep=steps)
    try:
        t = timing.wall_interleaved(fns, repeat=3 if quick else 7)
    finally:
        if pool is not None:
            pool.close()
    for k, v in t.items():
        out[k] = {"median": v["median"], "robot_steps_per_s": size * steps / v["median"]}
    out["nthread"] = nthread
    if "mujoco" in out:
        out["ratio"] = out["peintre"]["robot_steps_per_s"] / out["mujoco"]["robot_steps_per_s"]
        out["ratio_rec100"] = out["peintre_rec100"]["robot_steps_per_s"] / out["mujoco"]["robot_steps_per_s"]
    return out


def _table(res: dict) -> str:
    cl, ag = res["closed_loop"], res["closed_loop"]["agreement"]
    mm = cl.get("mujoco_model", {})
    ms = {k: f"{v * 1e3:.1f} ms" for k, v in cl["times"].items()}
    lines = [
        f"closed loop, computed torque, {cl['duration']:g} s, RK4, dt 1 ms (median of interleaved rounds):",
        "| peintre.simulate | Pinocchio loop (rnea + 4 aba) | MuJoCo loop (mj_inverse + mj_step RK4) "
        "| a/b | a/c |",
        "|---|---|---|---|---|",
        f"| {ms['peintre']} | {ms.get('pinocchio', '-')} | {ms.get('mujoco', '-')} "
        f"| {cl.get('ratio_pinocchio', float('nan')):.3f} | {cl.get('ratio_mujoco', float('nan')):.3f} |",
        "",
        f"agreement with (a): Pinocchio q {ag.get('pinocchio_q', float('nan')):.1e}, qd "
        f"{ag.get('pinocchio_qd', float('nan')):.1e}; MuJoCo q {ag.get('mujoco_q', float('nan')):.1e}, qd "
        f"{ag.get('mujoco_qd', float('nan')):.1e}; MuJoCo model M {mm.get('M', float('nan')):.1e}"
        f", bias {mm.get('bias', float('nan')):.1e}; tracking error max "
        f"{ag['tracking_error_max']:.1e} rad; max |tau| / file's effort limit {ag['tau_over_file_limit']:.2f}",
    ]
    if "batch" in res:
        b = res["batch"]
        lines += [
            "",
            f"batch: {b['size']} robots x {b['steps']} steps ({b['nthread']} threads):",
            "| peintre.simulate_batch (computed torque) | mujoco.rollout (open loop, zero control) | ratio |",
            "|---|---|---|",
            f"| {b['peintre']['robot_steps_per_s']:.3g} robot-steps/s ({b['peintre']['median'] * 1e3:.0f} ms) "
            f"| {b.get('mujoco', {}).get('robot_steps_per_s', float('nan')):.3g} robot-steps/s "
            f"({b.get('mujoco', {}).get('median', float('nan')) * 1e3:.0f} ms) | {b.get('ratio', float('nan')):.2f}x |",
            f"(recording 1 tick in 100: {b['peintre_rec100']['robot_steps_per_s']:.3g} robot-steps/s, "
            f"{b.get('ratio_rec100', float('nan')):.2f}x)",
            f"(batch robot 1 vs simulate from its start: {b['batch_vs_simulate']:.1e} rad)",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds, a 1 s loop and a 0.2 s batch")
    ap.add_argument("--out", type=Path, help="write the results as JSON here")
    ap.add_argument("--engine", default="auto", help="peintre's engine for (a) (python: a diagnosis)")
    ap.add_argument("--no-batch", action="store_true", help="skip the batch")
    ap.add_argument("--smoke", action="store_true", help="0.05 s runs, a batch of 20: the checks (the smoke test)")
    args = ap.parse_args(argv)
    global ENGINE
    ENGINE = args.engine
    load = os.getloadavg()
    quick = args.quick or args.smoke
    duration = 0.05 if args.smoke else (1.0 if args.quick else 5.0)
    res = {"closed_loop": closed_loop(duration, quick=quick), "engine": ENGINE}
    if not args.no_batch:
        res["batch"] = batch(20 if args.smoke else BATCH, duration=0.05 if args.smoke else (0.2 if args.quick else 1.0),
                             quick=quick)
    res["load"] = [load, os.getloadavg()]
    print(_table(res))
    print(f"load average before / after: {', '.join(f'{x:.2f}' for x in load)} / "
          f"{', '.join(f'{x:.2f}' for x in res['load'][1])}")
    if args.out:
        args.out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
