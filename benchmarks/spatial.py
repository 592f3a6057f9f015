"""Per-call speed of the spatial kinematics and dynamics (issue 22) against Pinocchio's Python bindings.

Run: ``PYTHONPATH=src python benchmarks/spatial.py [--quick] [--out FILE]``. The arm is the Panda-like
7-joint fixture ``tests/robots/arm7_hand.urdf`` (tip ``arm7_hand_tcp``), read by ``peintre.load_robot``;
Pinocchio's model is the same file with the finger joints locked at zero (``buildReducedModel``), as
tests/test_spatial.py builds it. Both are first checked to agree to 1e-9 on random states; then every
call is timed in interleaved rounds in this one process (:func:`timing.per_call_interleaved`), so that a
change of the machine's load hits both alike. Only the ratios peintre / Pinocchio are to be read.

Rows (peintre's public call, then Pinocchio's thinnest call for the same number):

* ``mass``: ``peintre.mass_matrix(arm, q)``; ``pin.crba`` (upper triangle only: Pinocchio leaves the
  lower one unset).
* ``rnea``: ``peintre.inverse_dynamics(arm, q, qd, qdd)``; ``pin.rnea``.
* ``aba``: ``peintre.forward_dynamics(arm, q, qd, tau)``; ``pin.aba``.
* ``jacobian``: ``peintre.frame_jacobian(arm, q)`` (the tip, world axes); ``pin.computeFrameJacobian``
  (LOCAL_WORLD_ALIGNED).
* ``fk``: ``peintre.frame_pose(arm, q)`` (the tip); ``pin.forwardKinematics`` + ``updateFramePlacement`` (also
  shown: ``pin.framesForwardKinematics``, which places every frame).
* ``batch``: ``peintre.mass_matrix(arm, Q)`` with ``Q`` (1000, 7) against a Python loop of ``pin.crba``.

Each row is also timed through ``peintre._spatial`` (the spatial form the public function hands a SpatialArm
to): the difference is the cost of the public function's dispatch on the model's kind.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import peintre  # noqa: E402
from benchmarks import timing  # noqa: E402
from peintre import _spatial  # noqa: E402
from peintre._kernels import spatial_dynamics as sd  # noqa: E402
from peintre._kernels import spatial_kinematics as sk  # noqa: E402

URDF = ROOT / "tests" / "robots" / "arm7_hand.urdf"
TIP = "arm7_hand_tcp"
TOL = 1e-9
BATCH = 1000
CALLS = ("mass", "rnea", "aba", "jacobian", "fk")

__all__ = ["build", "states", "agreement", "calls", "per_call", "kernels", "batch", "main"]


def build():  # noqa: ANN201
    """``(arm, pin, model, data, fid)``: peintre's arm and Pinocchio's reduced model of the fixture."""
    import pinocchio as pin

    with warnings.catch_warnings():  # the finger joints are off the chain: locked, as said
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(URDF, tip=TIP)
    full = pin.buildModelFromXML(URDF.read_text())
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in arm.joint_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    if list(model.names[1:]) != list(arm.joint_names):
        raise RuntimeError(f"Pinocchio's joints {list(model.names[1:])} are not peintre's {arm.joint_names}")
    if any(j.nq != 1 for j in model.joints[1:]):
        raise RuntimeError("the fixture's joints are expected to be revolute or prismatic (nq = 1)")
    return arm, pin, model, model.createData(), model.getFrameId(TIP)


def states(n: int, seed: int = 11) -> tuple[np.ndarray, ...]:
    """One random state ``(q, qd, qdd, tau)``, each (n,) float64."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, n), rng.normal(size=n), rng.normal(size=n), rng.normal(size=n) * 5.0


def _rel(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1e-300))


def agreement(samples: int = 10) -> dict[str, float]:
    """The largest relative difference of each row's numbers, peintre against Pinocchio; raises beyond 1e-9."""
    arm, pin, model, data, fid = build()
    worst = dict.fromkeys(CALLS, 0.0)
    lwa = pin.LOCAL_WORLD_ALIGNED
    for s in range(samples):
        q, qd, qdd, tau = states(arm.n, s)
        fric = peintre.friction_torque(arm, qd)
        M = pin.crba(model, data, q)
        pairs = {
            "mass": (np.triu(peintre.mass_matrix(arm, q)), np.triu(M)),
            "rnea": (peintre.inverse_dynamics(arm, q, qd, qdd) - fric, pin.rnea(model, data, q, qd, qdd)),
            "aba": (peintre.forward_dynamics(arm, q, qd, tau + fric), pin.aba(model, data, q, qd, tau)),
            "jacobian": (peintre.frame_jacobian(arm, q), pin.computeFrameJacobian(model, data, q, fid, lwa)),
        }
        pin.framesForwardKinematics(model, data, q)
        pairs["fk"] = (peintre.frame_pose(arm, q), data.oMf[fid].homogeneous)
        for key, (ours, theirs) in pairs.items():
            worst[key] = max(worst[key], _rel(ours, theirs))
    bad = {k: v for k, v in worst.items() if not v <= TOL}
    if bad:
        raise RuntimeError(f"peintre and Pinocchio disagree beyond {TOL}: {bad}")
    return worst


def calls() -> dict[tuple[str, str], Callable[[], object]]:
    """The timed calls, keyed ``(library, row)``; one fixed state."""
    arm, pin, model, data, fid = build()
    q, qd, qdd, tau = states(arm.n)
    lwa, crba, rnea, aba = pin.LOCAL_WORLD_ALIGNED, pin.crba, pin.rnea, pin.aba
    fjac, ffk, fk, ufp = pin.computeFrameJacobian, pin.framesForwardKinematics, pin.forwardKinematics, \
        pin.updateFramePlacement
    mm, idyn, fdyn = peintre.mass_matrix, peintre.inverse_dynamics, peintre.forward_dynamics
    fj, fp = peintre.frame_jacobian, peintre.frame_pose
    sp = peintre._spatial  # the spatial forms behind the public functions, without their dispatch on the kind

    def pin_fk_all() -> object:
        ffk(model, data, q)
        return data.oMf[fid]

    def pin_fk_one() -> object:
        fk(model, data, q)
        return ufp(model, data, fid)

    return {
        ("peintre", "mass"): lambda: mm(arm, q),
        ("pinocchio", "mass"): lambda: crba(model, data, q),
        ("peintre", "rnea"): lambda: idyn(arm, q, qd, qdd),
        ("pinocchio", "rnea"): lambda: rnea(model, data, q, qd, qdd),
        ("peintre", "aba"): lambda: fdyn(arm, q, qd, tau),
        ("pinocchio", "aba"): lambda: aba(model, data, q, qd, tau),
        ("peintre", "jacobian"): lambda: fj(arm, q),
        ("pinocchio", "jacobian"): lambda: fjac(model, data, q, fid, lwa),
        ("peintre", "fk"): lambda: fp(arm, q),
        ("pinocchio", "fk"): pin_fk_one,
        ("pinocchio", "fk_all_frames"): pin_fk_all,
        ("spatial", "mass"): lambda: sp.mass_matrix(arm, q),
        ("spatial", "rnea"): lambda: sp.inverse_dynamics(arm, q, qd, qdd),
        ("spatial", "aba"): lambda: sp.forward_dynamics(arm, q, qd, tau),
        ("spatial", "jacobian"): lambda: sp.frame_jacobian(arm, q),
        ("spatial", "fk"): lambda: sp.frame_pose(arm, q),
    }


def per_call(quick: bool = False) -> dict[str, dict]:
    """Median seconds per call of each row for both libraries, and the ratio peintre / Pinocchio."""
    repeat, target = (3, 0.02) if quick else (21, 0.02)
    t = timing.per_call_interleaved(calls(), repeat=repeat, target=target)
    out: dict[str, dict] = {}
    for row in CALLS:
        ours, theirs, inner = (t[(lib, row)]["median"] for lib in ("peintre", "pinocchio", "spatial"))
        best = {lib: t[(lib, row)]["min"] for lib in ("peintre", "pinocchio", "spatial")}
        out[row] = {"peintre": ours, "pinocchio": theirs, "ratio": ours / theirs, "spatial": inner,
                    "spatial_ratio": inner / theirs, "min": best,
                    "min_ratio": best["peintre"] / best["pinocchio"],
                    "min_spatial_ratio": best["spatial"] / best["pinocchio"]}
    out["fk"]["pinocchio_all_frames"] = t[("pinocchio", "fk_all_frames")]["median"]
    return out


@njit(cache=True, _nrt=False)
def _kernel_loop(which, P, q, qd, qdd, parent, X, buf, vec, mat, pose, jac, reps):  # noqa: ANN001, ANN202
    """``reps`` calls of one ``*_w`` kernel (0 M, 1 RNEA, 2 ABA, 3 Jacobian, 4 pose), q moved a little each time."""
    ws = sk.workspace_views(buf, q.shape[0])
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        if which == 0:
            sd.spatial_mass_w(P, q, ws, mat)
            s += mat[0, 0]
        elif which == 1:
            sd.spatial_rnea_w(P, q, qd, qdd, ws, vec)
            s += vec[0]
        elif which == 2:
            sd.spatial_aba_w(P, q, qd, qdd, ws, vec)
            s += vec[0]
        elif which == 3:
            sk.frame_jacobian_w(P, q, parent, X, ws, jac)
            s += jac[0, 0]
        else:
            sk.frame_pose_w(P, q, parent, X, ws, pose)
            s += pose[0, 3]
    return s


def kernels(reps: int = 100_000, repeat: int = 7) -> dict[str, float]:
    """Seconds per call of each row's compiled kernel alone, from inside a compiled loop (min of ``repeat``)."""
    import time

    arm = build()[0]
    n = arm.n
    P, (parent, X) = _spatial.packed_spatial(arm), _spatial._frame(arm, None)
    q, qd, qdd, _ = states(n)
    args = (P, q.copy(), qd, qdd, parent, X, np.zeros(sk.workspace_size(n)), np.empty(n), np.empty((n, n)),
            np.empty((4, 4)), np.empty((6, n)))
    out = {}
    for which, row in enumerate(CALLS):
        _kernel_loop(which, *args, 10)  # compile or load
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            _kernel_loop(which, *args, reps)
            runs.append((time.perf_counter() - t0) / reps)
        out[row] = float(min(runs))
    return out


def batch(size: int = BATCH, quick: bool = False) -> dict[str, float]:
    """``peintre.mass_matrix(arm, Q)`` on ``Q`` (size, N) against a Python loop of ``pin.crba`` (s per batch)."""
    arm, pin, model, data, _ = build()
    Q = np.random.default_rng(5).uniform(-1.5, 1.5, (size, arm.n))
    crba = pin.crba

    def pin_loop() -> None:
        for q in Q:
            crba(model, data, q)

    t = timing.wall_interleaved({"peintre": lambda: peintre.mass_matrix(arm, Q), "pinocchio": pin_loop},
                                repeat=5 if quick else 21)
    ours, theirs = t["peintre"]["median"], t["pinocchio"]["median"]
    return {"size": size, "peintre": ours, "pinocchio": theirs, "ratio": ours / theirs}


def _table(res: dict) -> str:
    lines = ["| call | peintre | Pinocchio | ratio (of the mins) | peintre._spatial | ratio (of the mins) |",
             "|---|---|---|---|---|---|"]
    for row in CALLS:
        r = res[row]
        lines.append(f"| {row} | {r['peintre'] * 1e6:.2f} us | {r['pinocchio'] * 1e6:.2f} us | {r['ratio']:.2f}x "
                     f"({r['min_ratio']:.2f}x) | {r['spatial'] * 1e6:.2f} us | {r['spatial_ratio']:.2f}x "
                     f"({r['min_spatial_ratio']:.2f}x) |")
    r = res["batch"]
    lines.append(f"| batch M ({r['size']} states) | {r['peintre'] * 1e3:.2f} ms | {r['pinocchio'] * 1e3:.2f} ms "
                 f"| {r['ratio']:.2f}x | | |")
    lines.append("\nTimes are medians of the interleaved rounds; in brackets the ratio of the fastest rounds.")
    kern = ", ".join(f"{row} {res['kernel'][row] * 1e9:.0f} ns" for row in CALLS)
    lines.append(f"\nThe kernels alone, in a compiled loop: {kern}.")
    every = res["fk"]["pinocchio_all_frames"] * 1e6
    lines.append(f"\n(fk: Pinocchio's forwardKinematics + updateFramePlacement of the tip; framesForwardKinematics, "
                 f"every frame: {every:.2f} us)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer, shorter rounds")
    ap.add_argument("--out", type=Path, help="write the results as JSON here")
    args = ap.parse_args(argv)
    load = os.getloadavg()
    res = {"agreement": agreement(), **per_call(args.quick), "batch": batch(quick=args.quick),
           "kernel": kernels(reps=20_000 if args.quick else 100_000)}
    res["load"] = [load, os.getloadavg()]
    print(_table(res))
    print(f"load average before / after: {load[0]:.2f} / {res['load'][1][0]:.2f}")
    if args.out:
        args.out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
