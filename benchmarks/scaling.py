"""How the cost grows with the number of links N and with the batch size B.

``python benchmarks/scaling.py [--quick]`` (also run by ``benchmarks/run.py``) prints two tables and
writes ``benchmarks/scaling.png``:

* versus N = 4, 8, 16, 32 (random bar arms, ``PlanarArm.from_bars``): M and forward dynamics per call
  (peintre's public function, its kernel from an njit loop, Pinocchio), and the computed-torque closed
  loop per step (peintre ``simulate``; the Pinocchio Python loop). Pinocchio is first checked against
  peintre at every N (1e-9) and not timed where it disagrees.
* versus B = 1 ... 1e5 robots: ``simulate_batch`` throughput (robot-steps/s) of the same closed loop
  (N = 4) from scattered starts, with fewer steps for larger batches (about 2e6 robot-steps per size),
  recording only the first and last samples; ``mujoco.rollout`` (open loop, same torques) alongside.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import cases, peintre_side, references, timing  # noqa: E402
from benchmarks.report import fmt_time  # noqa: E402

__all__ = ["NS", "SIZES", "random_arm", "run", "render", "plot_scaling"]

NS = (4, 8, 16, 32)
SIZES = (1, 10, 100, 1000, 10_000, 100_000)
PNG = ROOT / "benchmarks" / "scaling.png"


def random_arm(n: int, seed: int = 0):  # noqa: ANN201
    """A random arm of ``n`` uniform bars: total length 2 m, masses 0.5-3 kg, decreasing outwards."""
    import peintre

    rng = np.random.default_rng(seed + n)
    lengths = rng.uniform(0.5, 1.5, n)
    lengths *= 2.0 / lengths.sum()
    masses = np.sort(rng.uniform(0.5, 3.0, n))[::-1] * 4.0 / n
    return peintre.PlanarArm.from_bars(lengths, masses, width=0.05, name=f"random-{n}r")


def _spec(n: int, duration: float) -> cases.LoopSpec:
    rng = np.random.default_rng(100 + n)
    return cases.LoopSpec(q_goal=tuple(rng.uniform(-0.8, 0.8, n)), duration=duration)


def steps_for(size: int) -> int:
    """Control steps per robot for a batch of ``size``: 5000 at most, 20 at least, ~2e6 robot-steps."""
    return int(max(20, min(5000, 2_000_000 // size)))


def _links_row(n: int, quick: bool) -> dict:
    import peintre

    repeat, target = (3, 0.02) if quick else (5, 0.05)
    arm = random_arm(n)
    rng = np.random.default_rng(n)
    q = rng.uniform(-np.pi, np.pi, n)
    qd, tau = rng.normal(size=n), rng.normal(size=n)
    spec = _spec(n, 1.0 if quick else 2.0)
    row: dict = {"n": n, "steps": spec.steps}
    row["peintre_mass"] = timing.per_call(lambda: peintre.mass_matrix(arm, q), repeat=repeat, target=target)
    row["peintre_fd"] = timing.per_call(
        lambda: peintre.forward_dynamics(arm, q, qd, tau), repeat=repeat, target=target
    )
    kern = peintre_side.kernel_per_call(arm, q, qd, qd, tau, reps=20_000 if quick else 100_000, repeat=3)
    row["kernel_mass"], row["kernel_fd"] = {"median": kern["mass"]}, {"median": kern["fd"]}
    t = timing.wall(lambda: peintre_side.closed_loop(arm, spec), repeat=repeat)
    t["per_step"] = t["median"] / spec.steps
    row["peintre_loop"] = t
    try:
        ref = references.build_pinocchio(arm)
    except references.Unavailable as exc:
        row["pinocchio"] = str(exc)
        return row
    worst = cases.agreement(arm, ref, samples=5, raise_=False)
    row["pinocchio_agreement"] = worst
    if not all(v <= cases.TOL for v in worst.values()):
        return row
    calls = ref.calls(q, qd, qd, tau)
    row["pin_mass"] = timing.per_call(calls["mass"], repeat=repeat, target=target)
    row["pin_fd"] = timing.per_call(calls["fd"], repeat=repeat, target=target)
    t = timing.wall(lambda: cases.pinocchio_loop(ref, spec, *spec.reference()), repeat=1 if quick else 3)
    t["per_step"] = t["median"] / spec.steps
    row["pin_loop"] = t
    Q = cases.pinocchio_loop(ref, spec, *spec.reference())[0]
    row["loop_max_diff"] = float(np.max(np.abs(Q - peintre_side.closed_loop(arm, spec).q)))
    return row


def run_links(quick: bool = False) -> list[dict]:
    """The cost-versus-N rows."""
    return [_links_row(n, quick) for n in NS]


def run_batch(quick: bool = False) -> list[dict]:
    """The throughput-versus-B rows."""
    import peintre

    arm = peintre.PlanarArm.default()
    spec = cases.LoopSpec()
    sizes = SIZES[:-1] if quick else SIZES
    try:
        mj = references.build_mujoco(arm)
    except references.Unavailable:
        mj = None
    tau_full = np.asarray(peintre_side.closed_loop(arm, spec).tau)
    peintre_side.batch(arm, spec, peintre_side.batch_starts(arm.n, 2), 0.01)  # compile / load
    rows = []
    for size in sizes:
        steps = steps_for(size) // (10 if quick else 1)
        steps = max(steps, 10)
        duration = steps * spec.dt
        q0s = peintre_side.batch_starts(arm.n, size, seed=size)
        t = timing.wall(
            lambda q0s=q0s, d=duration, s=steps: peintre_side.batch(arm, spec, q0s, d, record_every=s),
            repeat=3,
            warm=size <= 1000,
        )
        row: dict = {"size": size, "steps": steps, "peintre": t}
        t["robot_steps_per_s"] = size * steps / t["median"]
        if mj is not None:
            r = cases.mujoco_rollout(
                mj,
                spec,
                q0s,
                steps,
                tau_full,
                nthread=len(os.sched_getaffinity(0)),
                repeat=1,
                warm=size <= 1000,
            )
            row["mujoco_rollout"] = r
        rows.append(row)
    return rows


def run(quick: bool = False, plot: bool = True) -> dict:
    """Both tables; writes :data:`PNG` when ``plot``."""
    out = {"links": run_links(quick), "batch": run_batch(quick)}
    if plot:
        out["png"] = str(plot_scaling(out))
    return out


def render(res: dict) -> list[str]:
    """Markdown tables of :func:`run`'s result."""
    lines = [
        "Scaling with the number of links (random bar arms; per call from Python, kernel from an njit loop;"
        " closed loop per control step, RK4 at 1 kHz):",
        "",
        "| N | M: peintre | M: kernel | M: Pinocchio | FD: peintre | FD: kernel | FD: Pinocchio"
        " | loop/step: peintre | loop/step: Pinocchio (Python loop) | loop ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res.get("links", []):
        m = _getter(r)

        pl = r.get("peintre_loop", {}).get("per_step")
        ql = r.get("pin_loop", {}).get("per_step")
        ratio = f"{pl / ql:.3g}" if pl and ql else "—"
        cells = [
            fmt_time(m("peintre_mass")),
            fmt_time(m("kernel_mass")),
            fmt_time(m("pin_mass")),
            fmt_time(m("peintre_fd")),
            fmt_time(m("kernel_fd")),
            fmt_time(m("pin_fd")),
            fmt_time(pl),
            fmt_time(ql),
            ratio,
        ]
        lines.append(f"| {r['n']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Scaling with the batch size (N = 4, computed torque, RK4, 1 kHz; robot-steps/s, higher is better):",
        "",
        "| robots B | steps each | peintre `simulate_batch` | wall | `mujoco.rollout` (open loop)"
        " | peintre / MuJoCo |",
        "|---|---|---|---|---|---|",
    ]
    for r in res.get("batch", []):
        p = r["peintre"]["robot_steps_per_s"]
        mj = r.get("mujoco_rollout", {}).get("robot_steps_per_s")
        lines.append(
            f"| {r['size']:g} | {r['steps']} | {p:.3g} | {fmt_time(r['peintre']['median'])} | "
            + (f"{mj:.3g} | {p / mj:.3g} |" if mj else "— | — |")
        )
    return lines


def _getter(row: dict):  # noqa: ANN202
    def m(key: str) -> float | None:
        e = row.get(key)
        return e.get("median") if isinstance(e, dict) else None

    return m


def plot_scaling(res: dict, path: Path = PNG) -> Path:
    """Two panels: cost versus N (log-log) and throughput versus B."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5.4))
    links = res["links"]
    ns = [r["n"] for r in links]

    def series(key: str, sub: str = "median") -> list[float]:
        return [r[key][sub] if isinstance(r.get(key), dict) else np.nan for r in links]

    styles = [
        ("kernel_mass", "median", "M, peintre kernel", "C0", "-"),
        ("peintre_mass", "median", "M, peintre public", "C0", "--"),
        ("pin_mass", "median", "M, Pinocchio crba", "C0", ":"),
        ("kernel_fd", "median", "FD, peintre kernel", "C1", "-"),
        ("peintre_fd", "median", "FD, peintre public", "C1", "--"),
        ("pin_fd", "median", "FD, Pinocchio aba", "C1", ":"),
        ("peintre_loop", "per_step", "closed loop per step, peintre", "C2", "-"),
        ("pin_loop", "per_step", "closed loop per step, Pinocchio (Python)", "C2", ":"),
    ]
    for key, sub, label, color, ls in styles:
        y = series(key, sub)
        if not np.all(np.isnan(y)):
            ax1.loglog(ns, y, ls, color=color, marker="o", ms=3, label=label)
    ax1.set_xticks(ns)
    ax1.set_xticklabels([str(n) for n in ns])
    ax1.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax1.set_xlabel("number of links N")
    ax1.set_ylabel("time (s)")
    ax1.set_title("cost versus N")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)

    batch = res["batch"]
    sizes = [r["size"] for r in batch]
    ax2.loglog(
        sizes,
        [r["peintre"]["robot_steps_per_s"] for r in batch],
        "-o",
        ms=3,
        label="peintre simulate_batch (closed loop)",
    )
    mj = [r.get("mujoco_rollout", {}).get("robot_steps_per_s", np.nan) for r in batch]
    if not np.all(np.isnan(mj)):
        ax2.loglog(sizes, mj, ":o", ms=3, label="mujoco.rollout (open loop)")
    ax2.axhline(2e6, color="k", lw=0.8, ls="--", label="goal 2e6")
    ax2.set_xlabel("robots in the batch B")
    ax2.set_ylabel("robot-steps per second")
    ax2.set_title("batch throughput (N = 4)")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    import argparse
    import json

    p = argparse.ArgumentParser(description="peintre scaling benchmarks (N and batch size)")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)
    res = run(quick=args.quick, plot=not args.no_plot)
    print("\n".join(render(res)))
    out = ROOT / "benchmarks" / "results" / "scaling.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
