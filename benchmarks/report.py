"""Markdown tables of a benchmark run (``benchmarks/results/latest.json``) and the README update."""

from __future__ import annotations

from pathlib import Path

__all__ = ["fmt_time", "render_table", "write_readme", "BEGIN", "END"]

BEGIN = "<!-- bench:begin -->"
END = "<!-- bench:end -->"
LIBS = ("pinocchio", "mujoco", "rtb", "modern_robotics")
TITLES = {
    "pinocchio": "Pinocchio",
    "mujoco": "MuJoCo",
    "rtb": "Robotics Toolbox",
    "modern_robotics": "Modern Robotics",
}
CALL_TITLES = {"fk": "FK", "jacobian": "Jacobian", "mass": "M", "rnea": "RNEA", "fd": "forward dynamics"}


def fmt_time(s: float | None) -> str:
    """``1.2 us``, ``35 ns``, ``9.4 ms``, ``1.23 s``."""
    if s is None:
        return "—"
    a = abs(s)
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if a >= scale or unit == "ns":
            v = s / scale
            return f"{v:.3g} {unit}" if v < 100 else f"{v:.0f} {unit}"
    return f"{s:g} s"


def _med(entry: object) -> float | None:
    return entry.get("median") if isinstance(entry, dict) and "median" in entry else None


def _cell(entry: object) -> str:
    if entry is None:
        return "—"
    if isinstance(entry, str):
        return entry
    if isinstance(entry, dict) and "error" in entry:
        return "error: " + str(entry["error"])[:80]
    return fmt_time(_med(entry))


def _lib_cell(out: dict, name: str, entry: object) -> str:
    agreement = out.get("agreement", {}).get(name, {})
    if "unavailable" in agreement:
        return agreement["unavailable"]
    if agreement and not agreement.get("agrees", False):
        return "disagrees (not timed)"
    return _cell(entry)


def _ratio(num: float | None, den: float | None) -> str:
    if num is None or den is None or den == 0:
        return "—"
    return f"{num / den:.3g}"


def _yes(ok: bool | None) -> str:
    return "—" if ok is None else ("yes" if ok else "**no**")


def render_table(out: dict) -> str:
    """The main table (the issue's rows), the agreement table and the scaling table."""
    m = out.get("machine", {})
    lines = [
        f"Run {m.get('date', '?')} on {m.get('cpu', '?')}, {m.get('nproc', '?')} cores,"
        f" Python {m.get('python', '?')}"
        f" (peintre {m.get('peintre', '?')} {m.get('commit', '')}; "
        + ", ".join(f"{k} {v}" for k, v in m.get("versions", {}).items())
        + ")"
        + (" — quick run" if out.get("quick") else "")
        + (
            f". Load average at start / end: {m.get('loadavg_start')} / {m.get('loadavg_end')}"
            if m.get("loadavg_start")
            else ""
        ),
        "",
        "| benchmark | peintre | Pinocchio | MuJoCo | Robotics Toolbox | Modern Robotics"
        " | peintre / fastest ref | goal | reached |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def row(name: str, peintre: str, libs: dict, ratio: str, goal: str, ok: bool | None) -> None:
        cells = [libs.get(lib, "—") for lib in LIBS]
        lines.append(f"| {name} | {peintre} | " + " | ".join(cells) + f" | {ratio} | {goal} | {_yes(ok)} |")

    cl = out.get("closed_loop")
    if cl:
        p = _med(cl.get("peintre"))
        refs = {lib: _med(cl.get(lib)) for lib in ("pinocchio", "mujoco", "rtb")}
        fastest = min((v for v in refs.values() if v), default=None)
        row(
            f"closed loop: computed torque on the quintic, {cl['duration']:g} s, RK4,"
            f" dt {cl['dt'] * 1e3:g} ms",
            _cell(cl.get("peintre")),
            {lib: _lib_cell(out, lib, cl.get(lib)) for lib in ("pinocchio", "mujoco", "rtb")}
            | {"modern_robotics": "(no loop: see per call)"},
            _ratio(p, fastest),
            "<= 0.05 of the fastest (issue 11)",
            None if p is None or fastest is None else p <= 0.05 * fastest,
        )
    cw = out.get("cold_warm")
    if cw:
        cold, warm = cw["cold"], cw["warm"]
        row(
            "closed loop, fresh process: first call cold (empty JIT cache) / warm (cache loaded)",
            f"{fmt_time(cold['first_call'])} / {fmt_time(warm['first_call'])}"
            f" (import {fmt_time(cold['import'])} / {fmt_time(warm['import'])})",
            {},
            "—",
            "second run does not compile",
            warm["first_call"] < 0.25 * cold["first_call"],
        )
    cc = out.get("cold_cli")
    if cc:
        row(
            "first `peintre run ik-pinv --no-video` in a fresh environment (empty JIT cache), median of 3",
            f"{cc['cpu_s']:.1f} s CPU, {cc['wall_s']:.1f} s wall (compile {cc['compile_time_s']:.1f} s, "
            f"run {cc['run_wall_time_s']:.2f} s; load {cc['load'][0] if cc.get('load') else '?'})",
            {},
            "—",
            "<= 5 s CPU",
            cc["cpu_s"] <= 5.0,
        )
    pc = out.get("per_call")
    if pc:
        for key, title in CALL_TITLES.items():
            p = _med(pc.get("peintre", {}).get(key))
            kern = _med(pc.get("peintre_kernel", {}).get(key))
            pin = _med(pc.get("pinocchio", {}).get(key))
            refs = {lib: _med(pc.get(lib, {}).get(key)) for lib in LIBS}
            fastest = min((v for v in refs.values() if v), default=None)
            pcell = _cell(pc.get("peintre", {}).get(key))
            if kern is not None:
                pcell += f" (kernel in njit loop: {fmt_time(kern)})"
            row(
                f"per call from Python: {title}",
                pcell,
                {lib: _lib_cell(out, lib, pc.get(lib, {}).get(key)) for lib in LIBS},
                _ratio(p, fastest) + (f" (vs Pinocchio {_ratio(p, pin)})" if pin and pin != fastest else ""),
                "<= 1.3 x Pinocchio",
                None if p is None or pin is None else p <= 1.3 * pin,
            )
    bt = out.get("batch")
    if bt:
        pe = bt.get("peintre", {})
        rate = pe.get("robot_steps_per_s")
        rec = bt.get("peintre_record_every_100", {}).get("robot_steps_per_s")
        mj = bt.get("mujoco_rollout", {})
        mrate = mj.get("robot_steps_per_s")
        pcell = f"{rate:.3g} robot-steps/s" if rate else _cell(pe)
        one = bt.get("peintre_1_thread", {}).get("robot_steps_per_s")
        if rec:
            pcell += f" ({rec:.3g} recording 1 sample in 100"
            pcell += f"; on 1 thread {one:.3g}, parallel speedup {rec / one:.2g})" if one else ")"
        row(
            f"batch of {bt['size']} robots, same closed loop from scattered starts"
            f" ({bt['duration']:g} s each)",
            pcell,
            {
                "pinocchio": "(none)",
                "mujoco": (
                    f"`mujoco.rollout`, open loop, {mj.get('nthread')} threads: {mrate:.3g} robot-steps/s"
                    if mrate
                    else _lib_cell(out, "mujoco", mj or None)
                ),
                "rtb": "(none)",
                "modern_robotics": "(none)",
            },
            (f"{rate / mrate:.3g} x the rate" if rate and mrate else "—"),
            ">= 2e6 robot-steps/s",
            None if not rate else rate >= 2e6,
        )
    sy = out.get("symbolic")
    if sy:
        cold = sy["cold"]["numeric_functions"]
        warm = sy["warm"]["numeric_functions"]
        derive = sy.get("derive_cold", {}).get("derive")
        row(
            "symbolic M, C, G for N = 4 (derivation + generated code; fresh cache / cached)",
            f"cold {fmt_time(cold)} (derivation alone {fmt_time(derive)}), warm {fmt_time(warm)}",
            {},
            "—",
            "cold <= 10 s, cached after",
            cold <= 10.0 and warm < cold,
        )
    ci = out.get("circle")
    if ci:
        for label, what in (
            ("experiment", "experiment `task-space-one-layer` (no figures)"),
            ("simulate", "the `simulate` call alone"),
        ):
            if label not in ci:
                continue
            v = _med(ci[label])
            row(
                f"task-space circle, one turn, 10 s at 1 kHz, warm: {what}",
                _cell(ci[label]),
                {},
                "—",
                "<= 50 ms",
                None if v is None else v <= 0.05,
            )
    st = out.get("study")
    if st:
        for label, goal, limit in (("no_video", "<= 10 s", 10.0), ("video", "<= 90 s", 90.0)):
            e = st.get(label, {})
            ok = e.get("returncode") == 0
            row(
                f"`{e.get('command', 'peintre study')}` (wall, JIT cache warm)",
                fmt_time(e.get("wall")) + ("" if ok else f" (exit {e.get('returncode')})"),
                {},
                "—",
                goal,
                ok and e.get("wall", 1e9) <= limit,
            )
    lines += ["", *render_agreement(out)]
    if out.get("scaling"):
        from benchmarks.scaling import render as render_scaling

        lines += ["", *render_scaling(out["scaling"])]
    return "\n".join(lines)


def render_agreement(out: dict) -> list[str]:
    """Largest differences from peintre over 20 random states (and the closed-loop trajectory)."""
    ag = out.get("agreement", {})
    lines = [
        "Agreement with peintre (largest difference over 20 random states; forward dynamics relative to"
        " max(1, |qdd|); closed loop: q and qd over the whole trajectory; tolerance 1e-9):",
        "",
        "| library | version | FK | Jacobian | M | RNEA | forward dynamics | closed loop | timed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for lib in LIBS:
        e = ag.get(lib)
        if e is None:
            continue
        if "unavailable" in e:
            lines.append(f"| {TITLES[lib]} | — | {e['unavailable']} | | | | | | no |")
            continue
        if "error" in e:
            lines.append(f"| {TITLES[lib]} | {e.get('version')} | error: {e['error'][:90]} | | | | | | no |")
            continue
        d = e["max_abs_diff"]
        loop = e.get("closed_loop_max_diff")
        loop_cell = "—" if loop is None else f"{loop:.1e} ({e['closed_loop_checked_s']:g} s)"
        cells = " | ".join(f"{d[k]:.1e}" for k in ("fk", "jacobian", "mass", "rnea", "fd"))
        lines.append(f"| {TITLES[lib]} | {e['version']} | {cells} | {loop_cell} | {_yes(e.get('agrees'))} |")
    if "pinocchio" in ag and "urdf_vs_hand_built" in ag["pinocchio"]:
        lines.append("")
        lines.append(
            "Pinocchio model built from peintre's URDF export (continuous joints, nq = 2) vs the hand-built"
            f" JointModelRZ model: {ag['pinocchio']['urdf_vs_hand_built']:.1e} (M, rnea, aba)."
        )
    diff = out.get("batch", {}).get("batch_vs_simulate_max_diff")
    if diff is not None:
        lines.append("")
        lines.append(f"peintre `simulate_batch` robot vs `simulate` from the same start: {diff:.1e} rad.")
    if ag.get("peintre_loop_error"):
        lines.append(f"\npeintre's closed loop failed: {ag['peintre_loop_error']}")
    return lines


def write_readme(path: Path, table: str) -> None:
    """Replace the text between :data:`BEGIN` and :data:`END` in ``path`` by ``table``."""
    text = path.read_text() if path.exists() else f"{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text = text.rstrip() + f"\n\n{BEGIN}\n{END}\n"
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")
