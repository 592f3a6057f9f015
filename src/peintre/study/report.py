"""The HTML report: one page organised like the study's questions, with no external resource.

The robot's parameters (question 1), its transforms, forward kinematics, Jacobian and M, C, G typeset
as MathML (questions 2, 3, 8), then each part: its equations, the reading, an interactive replay of its
runs (``player.js`` with the data embedded as compact JSON), the metric table (units, definitions,
starts, engine, rates, flags) and each experiment's figures (base64 PNG). Animations are the files next
to the page in the study folder.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import html
import math
import platform
import time
import warnings
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import io as pio
from ..metrics.kinematic import MET_TOL
from ..model import PlanarArm
from . import replay
from .catalogue import describe
from .parts import PARTS, part_of
from .reading import ROBUST_AFTER_WARNING, integration_warning, reading_for
from .runner import ExperimentReport

__all__ = ["write_report", "render_report"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;
color:#1d2430;line-height:1.45}
h1{font-size:1.8em;margin-bottom:.2em}h2{border-bottom:2px solid #d8dde6;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.6em}.eq{font-family:Cambria,Georgia,serif;background:#f4f6fa;border-left:3px solid #7a8cab;
padding:.35em .8em;margin:.3em 0}table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #d8dde6;padding:.25em .6em;text-align:right}th{background:#eef1f6}
td.k,th.k{text-align:left;font-family:ui-monospace,monospace}.fail{color:#b00020;font-weight:600}
.ok{color:#1b7a33}.warn{color:#9a6700;font-weight:600}.figs img{max-width:48%;margin:.3%;border:1px solid #e3e7ee}
.anim img{max-width:420px;border:1px solid #e3e7ee}.note{color:#475266}.reading{background:#f7f9f3;
border-left:3px solid #8ab06b;padding:.4em .9em}.small{font-size:.85em;color:#5a6577}
code{background:#f1f3f7;padding:0 .25em}td.u{text-align:left;color:#5a6577}td.flag{background:#fff4e0}
td.diff{background:#fdeaea}.legend dt{font-family:ui-monospace,monospace;font-weight:600}
.legend dd{margin:0 0 .2em 1.5em}
.legend{font-size:.85em;color:#39414f}.player{border:1px solid #d8dde6;padding:.5em;margin:.8em 0;background:#fff}
.pp-bar{display:flex;gap:.5em;align-items:center;flex-wrap:wrap}.pp-slider{flex:1;min-width:200px}
.pp-legend label{margin-right:1em;font-family:ui-monospace,monospace;font-size:.85em}.player canvas{display:block;
margin-top:.4em;border:1px solid #eef1f6}.math math{font-size:1.05em}.math details{margin:.4em 0}
.math .eqs{overflow-x:auto}.met{font-size:.8em;color:#5a6577}
"""


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float)):
        f = float(v)
        if not math.isfinite(f):
            return str(f)
        if f == 0:
            return "0"
        a = abs(f)
        return f"{f:.3e}" if a < 1e-3 or a >= 1e5 else f"{f:.4g}"
    if isinstance(v, str) and v in ("inf", "-inf", "nan"):
        return v
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return html.escape(str(v))


def _img_data(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f"data:image/png;base64,{data}"


def _status_badge(status: str) -> str:
    """``ok`` in green, ``warning`` in amber, anything else (``failed``, ``interrupted``) in red."""
    cls = {"ok": "ok", "warning": "warn"}.get(status, "fail")
    return f"<span class='{cls}'>{html.escape(status)}</span>"


def _experiment_html(r: ExperimentReport, folder: Path) -> str:
    parts = [
        f"<h3 id='{html.escape(r.id)}'>{html.escape(r.id)} — {html.escape(r.title)} "
        + _status_badge(r.status)
        + "</h3>"
    ]
    if r.equation:
        parts.append(f"<div class='eq'>{html.escape(r.equation)}</div>")
    given = ", ".join(f"<code>{html.escape(k)} = {_fmt(v)}</code>" for k, v in sorted(r.params.items()))
    ran = ", ".join(f"<code>{html.escape(k)} = {_fmt(v)}</code>" for k, v in sorted(r.parameters.items())
                    if v is not None)
    parts.append(
        f"<p class='small'>Parameters set by the study: {given or 'none (the defaults)'}. Computed in "
        f"{r.compute_s:.3g} s (rendering {r.render_s:.3g} s).</p>"
        + (f"<details class='small'><summary>Parameters it ran with</summary><p>{ran}</p></details>" if ran else "")
    )
    if not r.ok:
        parts.append(f"<p class='fail'>This experiment failed: {html.escape(r.error)}</p>")
    health = []
    for k in ("integrator", "dt", "control_dt", "energy_drift_rel", "sigma_min_min", "saturated_fraction"):
        if k in r.meta:
            health.append(f"{k} = {_fmt(r.meta[k])}")
    if health:
        parts.append(f"<p class='small'>Numerical health: {'; '.join(health)}.</p>")
    warns = r.meta.get("warnings") or []
    if warns:
        items = "".join(f"<li>{html.escape(str(w))}</li>" for w in warns)
        parts.append(f"<p class='small'>Warnings:</p><ul class='small'>{items}</ul>")
    warned = integration_warning(r)
    if warned:
        when = f" at t = {warned[1]:g} s" if warned[1] is not None else ""
        parts.append(f"<p class='fail'>⚠ The integration of this run warned{when}: the numbers below that include "
                     "later samples depend on the step dt.</p>")
    if r.notes:
        parts.append("<ul class='note'>" + "".join(f"<li>{html.escape(n)}</li>" for n in r.notes) + "</ul>")
    figs = [f for f in r.figures if (folder / f).exists()]
    if figs:
        parts.append(
            "<div class='figs'>"
            + "".join(f"<img alt='{html.escape(Path(f).stem)}' src='{_img_data(folder / f)}'>" for f in figs)
            + "</div>"
        )
    anims = [a for a in r.animations if (folder / a).exists()]
    gifs = [a for a in anims if a.endswith(".gif")]
    others = [a for a in anims if not a.endswith(".gif")]
    if gifs or others:
        s = "<div class='anim'>"
        s += "".join(f"<img alt='animation of {html.escape(r.id)}' src='{html.escape(a)}'>" for a in gifs)
        s += "".join(f"<p class='small'><a href='{html.escape(a)}'>{html.escape(Path(a).name)}</a></p>" for a in others)
        parts.append(s + "</div>")
    if r.data:
        parts.append(
            f"<p class='small'>Data: <a href='{html.escape(r.data)}'>{html.escape(r.data)}</a>, "
            f"<a href='{html.escape(r.id)}/metrics.json'>metrics.json</a></p>"
        )
    return "\n".join(parts)



# -- the robot and its symbolic model (questions 1, 2, 3, 8) ----------------------------------------------
#: Units of the robot's fields; a field the table does not know is shown with its name and no unit.
FIELD_UNITS = {"lengths": "m", "masses": "kg", "com": "m", "inertia": "kg m²", "width": "m", "q_min": "rad",
               "q_max": "rad", "qd_max": "rad/s", "tau_max": "N m", "gravity": "m/s²", "viscous": "N m s/rad",
               "coulomb": "N m"}


def _unit_of(f: dataclasses.Field) -> str:
    """A field's unit: the model's own metadata (``"1"``: none), else the table above, typeset."""
    unit = f.metadata.get("unit") if f.metadata else None
    unit = FIELD_UNITS.get(f.name, "") if unit is None else ("" if unit == "1" else str(unit))
    return unit.replace("^2", "²")


def robot_table(arm: PlanarArm, robot_file: str | None = None) -> str:
    """The robot's parameters as an HTML table: one row per field of :class:`PlanarArm`, one column per link.

    Generic over the dataclass fields, so a field added to the model appears without a change here.

    Examples
    --------
    >>> "<td class='k'>masses</td>" in robot_table(PlanarArm.default())
    True
    """
    n = arm.n
    head = "".join(f"<th>link {i + 1}</th>" for i in range(n))
    rows, extra = [], []
    for f in dataclasses.fields(arm):
        if f.name == "name":
            continue
        v = getattr(arm, f.name)
        unit = _unit_of(f)
        if f.name == "source":
            robot_file = robot_file or v or None
            continue
        a = np.asarray(v) if v is not None and not isinstance(v, str) else None
        if a is not None and a.dtype.kind in "fiub" and a.shape == (n,):
            cells = "".join(f"<td>{_fmt(float(x))}</td>" for x in a)
            rows.append(f"<tr><td class='k'>{html.escape(f.name)}</td><td class='u'>{unit}</td>{cells}</tr>")
        else:
            extra.append(f"<li><code>{html.escape(f.name)}</code> = {_fmt(a.tolist() if a is not None else v)}"
                         f"{' ' + unit if unit else ''}</li>")
    src = (f"from the robot file <code>{html.escape(str(robot_file))}</code>" if robot_file
           else "the reference arm <code>PlanarArm.default()</code>")
    return (f"<p>{html.escape(arm.name)}: {n} revolute joints, {src}. Each link is a bar; ±inf means no limit.</p>"
            f"<table><tr><th class='k'>parameter</th><th class='k'>unit</th>{head}</tr>{''.join(rows)}</table>"
            + (f"<ul class='small'>{''.join(extra)}</ul>" if extra else ""))


@functools.lru_cache(maxsize=4)
def math_section(n: int) -> str:
    """Transforms, FK, Jacobian, M, C, G of the ``n``-joint arm as MathML (cached: the page is rewritten often)."""
    try:
        from ..symbolic.mathml import study_mathml

        blocks = study_mathml(n)
    except Exception as exc:  # the page must still be written: say what is missing and why
        return f"<p class='fail'>The symbolic model could not be typeset: {html.escape(str(exc))}</p>"
    out = []
    for b in blocks:
        eqs = "".join(f"<div class='eqs'>{e}</div>" for e in b.equations)
        body = f"<p class='small'>{html.escape(b.note)}</p>{eqs}"
        if len(b.equations) > 4:
            out.append(f"<details><summary><b>{html.escape(b.title)}</b> — {len(b.equations)} entries</summary>"
                       f"{body}</details>")
        else:
            out.append(f"<h4>{html.escape(b.title)}</h4>{body}")
    return "<div class='math'>" + "\n".join(out) + "</div>"


# -- runs' data: starts and player payloads ------------------------------------------------------------
def _data_key(folder: Path, rep: ExperimentReport) -> tuple[str, int] | None:
    p = folder / rep.data if rep.data else None
    return (str(p), p.stat().st_mtime_ns) if p is not None and p.exists() else None


@functools.lru_cache(maxsize=128)
def _run_data(key: tuple[str, int], run_id: str, part: str) -> tuple[tuple[float, ...], dict[str, Any] | None]:
    """One run's start and player data, loaded once per file version (the page is rewritten after each run).

    A data file that cannot be read leaves the run out of the replay; the page is still written.
    """
    try:
        return replay.load_run(key[0], run_id, part)
    except (OSError, ValueError, KeyError) as exc:
        warnings.warn(f"{key[0]}: left out of the replay: {exc}", stacklevel=2)
        return (), None


def _runs_data(reps: Sequence[ExperimentReport], folder: Path) -> dict[str, tuple]:
    out = {}
    for r in reps:
        key = _data_key(folder, r)
        if key is not None:
            out[r.id] = _run_data(key, r.id, r.part)
    return out


def starts_of(reps: Sequence[ExperimentReport], folder: Path) -> dict[str, tuple[float, ...]]:
    """Each run's start q(0), rounded to 1e-4 rad, by id (runs without data are left out)."""
    return {k: v[0] for k, v in _runs_data(reps, folder).items() if v[0]}


def _player(part: str, title: str, reps: Sequence[ExperimentReport], folder: Path) -> str:
    runs = _runs_data(reps, folder)
    data = replay.part_payload(part, title, [runs[r.id][1] for r in reps if r.id in runs])
    if data is None:
        return ""
    pid = f"player-{part}"
    return (f"<div class='player' id='{html.escape(pid)}'><p class='small'>Replay of this part: every run on one "
            "canvas (dashed: the desired path; thin line: the traced path), the time cursor on the plot below; "
            "tick runs on and off, ghosts show earlier poses; with the player focused, space plays or pauses and the "
            "arrows step one frame.</p></div>"
            f"<script type='application/json' class='peintre-player-data' data-target='{html.escape(pid)}'>"
            f"{replay.to_json(data)}</script>")


# -- the tables ----------------------------------------------------------------------------------------
def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _warned(r: ExperimentReport) -> bool:
    """A run whose status says ``warning`` (preflight) or which logged warnings."""
    return r.status == "warning" or r.meta.get("status") == "warning" or r.metrics.get("status") == "warning" \
        or bool(r.meta.get("warnings"))


def _start_row(reps: Sequence[ExperimentReport], starts: dict[str, tuple]) -> str:
    common = Counter(starts[r.id] for r in reps if r.id in starts).most_common(1)
    ref = common[0][0] if common else None
    cells = []
    for r in reps:
        s = starts.get(r.id)
        if s is None:
            cells.append("<td>—</td>")
        elif s == ref:
            cells.append(f"<td>{_fmt(list(s))}</td>")
        else:
            cells.append(f"<td class='diff' title='another start than the other runs of this table: compare its "
                         f"numbers with theirs with care'>{_fmt(list(s))} ≠</td>")
    return "<tr><td class='k'>start q(0)</td><td class='u'>rad</td>" + "".join(cells) + "</tr>"


def _info_rows(reps: Sequence[ExperimentReport]) -> list[str]:
    def row(name: str, unit: str, fn: Any) -> str:
        return f"<tr><td class='k'>{name}</td><td class='u'>{unit}</td>" + "".join(
            f"<td>{fn(r)}</td>" for r in reps) + "</tr>"

    def rate(r: ExperimentReport) -> str:
        dt = r.meta.get("control_dt")
        return f"{1 / float(dt):g}" if _is_number(dt) and dt > 0 else "—"

    def step(r: ExperimentReport) -> str:
        dt = r.meta.get("dt")
        return f"{html.escape(str(r.meta.get('integrator', '')))} {_fmt(dt)}" if _is_number(dt) else "—"

    def status(r: ExperimentReport) -> str:
        st = r.metrics.get("status") or r.meta.get("status") or r.status
        return f"<span class='{'ok' if st == 'ok' else 'fail'}'>{html.escape(str(st))}</span>"

    def engine(r: ExperimentReport) -> str:
        return html.escape(str(r.meta.get("engine") or r.metrics.get("engine") or "—"))

    def seconds(key: str) -> Any:
        def get(r: ExperimentReport) -> str:
            v = r.metrics.get(key, r.meta.get(key))
            return _fmt(v) if _is_number(v) else "—"
        return get

    return [row("status", "", status), row("engine", "", engine), row("integrator, dt", "s", step),
            row("control rate", "Hz", rate), row("run time", "s", seconds("wall_time_s")),
            row("compile time", "s", seconds("compile_time_s"))]


def _cell(r: ExperimentReport, m: str) -> str:
    if m not in r.metrics:
        return "<td>—</td>"
    v = r.metrics[m]
    text = _fmt(v)
    if m.endswith("_fraction_met") and _is_number(v):
        text += f" <span class='met'>(≤ {MET_TOL:g}, 2nd half)</span>"
    warned = integration_warning(r)
    if warned and m not in ROBUST_AFTER_WARNING:
        when = f" at t = {warned[1]:g} s" if warned[1] is not None else ""
        return (f"<td class='flag' title='measured over a run whose integration warned{when} "
                f"(a singularity was crossed): this number depends on dt'>{text} ⚠</td>")
    return f"<td>{text}</td>"


def metrics_table(reps: Sequence[ExperimentReport], headline: Sequence[str],
                  starts: dict[str, tuple] | None = None) -> str:
    """The comparison table of a part: starts, status, engine, rates, then every metric with its unit.

    Headline metrics first, the others alphabetically; the metric names carry their definition as a hover,
    and a legend under the table gives every unit and definition.
    """
    names: list[str] = [m for m in headline if any(m in r.metrics for r in reps)]
    names += sorted({k for r in reps for k, v in r.metrics.items() if _is_number(v)} - set(names))
    head = "".join(f"<th>{html.escape(r.id)}</th>" for r in reps)
    rows = [_start_row(reps, starts or {})] + _info_rows(reps)
    legend = []
    for m in names:
        info = describe(m)
        unit, definition = (info.unit, info.definition) if info else ("?", "no definition")
        title = html.escape(definition, quote=True)
        cls = "k" if info else "k fail"
        rows.append(f"<tr><td class='{cls}' title='{title}'>{html.escape(m)}</td><td class='u'>{html.escape(unit)}</td>"
                    + "".join(_cell(r, m) for r in reps) + "</tr>")
        legend.append(f"<dt>{html.escape(m)} ({html.escape(unit)})</dt><dd>{html.escape(definition)}</dd>")
    flags = ""
    if not any(_is_number(r.metrics.get("compile_time_s", r.meta.get("compile_time_s"))) for r in reps):
        flags += ("<p class='small'>Run time is the simulation's wall-clock time; where no compile time is given, "
                  "the first run of its kind in a worker process includes the JIT compilation.</p>")
    if any(integration_warning(r) for r in reps):
        flags += ("<p class='small'>⚠ a number measured over a run whose integration warned (see its warnings): it "
                 "depends on the step dt and is left out of the reading; "
                 f"{', '.join(ROBUST_AFTER_WARNING)} does not (checked at four steps).</p>")
    return (f"<table><tr><th class='k'>metric</th><th class='k'>unit</th>{head}</tr>{''.join(rows)}</table>"
            + flags + "<details class='legend'><summary>units and definitions</summary><dl>"
            + "".join(legend) + "</dl></details>")


# -- the page ------------------------------------------------------------------------------------------
def _summary(order: list[str], by_part: dict[str, list[ExperimentReport]], readings: dict[str, list[str]]) -> str:
    items = []
    for k in order:
        if readings.get(k):
            items.append(f"<li><a href='#part-{k}'>{html.escape(part_of(k).title)}</a>: "
                         + " ".join(html.escape(s) for s in readings[k]) + "</li>")
    warned = [r for k in order for r in by_part.get(k, []) if _warned(r)]
    w = ""
    if warned:
        w = ("<p>Experiments with warnings (numbers measured after an integration warning are not quoted "
             "above):</p><ul>") + "".join(
            f"<li><a href='#{html.escape(r.id)}'>{html.escape(r.id)}</a> ⚠ "
            + html.escape("; ".join(str(x) for x in (r.meta.get("warnings") or [r.status]))) + "</li>"
            for r in warned) + "</ul>"
    return "<h2 id='summary'>Summary</h2><ul class='reading'>" + "".join(items) + "</ul>" + w


def _robot_section(arm: PlanarArm | None, robot_file: str | None) -> str:
    if arm is None:
        return ""
    return ("<h2 id='robot'>The robot <span class='small'>(question 1)</span></h2>" + robot_table(arm, robot_file)
            + "<h2 id='model'>Kinematics and dynamics, symbolically <span class='small'>(questions 2, 3, 8)</span>"
            "</h2><p>From the symbolic derivation (sympy, Lagrange), for every arm of this form: l_i, m_i, c_i, I_i "
            "are the parameters of the table above; θ_i = q_1 + … + q_i.</p>" + _general_form_note(arm)
            + math_section(arm.n))


def _general_form_note(arm: PlanarArm) -> str:
    """Say so when the arm has a base pose, offsets, CoM across, rotor inertia or flipped axes."""
    if getattr(arm, "is_reference_form", True):
        return ""
    return ("<p class='warn'>This arm is of the general planar form (base pose, joint offsets, CoM across the "
            "link, rotor inertia or joint axes along −z): the expressions typeset below are those of the "
            "reference form; every number on this page comes from the general chain, θ_i = β + Σ_{j≤i} "
            "(s_j q_j + o_j), with the CoM at (c_i, d_i) in link i's frame and the rotor inertia on M's "
            "diagonal (<code>peintre.symbolic.derive(n, general=True)</code> derives the general form).</p>")


def render_report(
    reports: Sequence[ExperimentReport],
    folder: Path,
    *,
    title: str = "peintre study",
    robot: str = "",
    interrupted: bool = False,
    versions: dict[str, str] | None = None,
    arm: PlanarArm | None = None,
    robot_file: str | None = None,
    description: str = "",
) -> str:
    """The report page as a string (figures and run data read from ``folder``)."""
    folder = Path(folder)
    failed = [r for r in reports if not r.ok and r.status != "warning"]
    by_part: dict[str, list[ExperimentReport]] = {}
    for r in reports:
        by_part.setdefault(r.part, []).append(r)
    order = [p.key for p in PARTS] + [k for k in by_part if k not in {p.key for p in PARTS}]
    starts = starts_of(reports, folder)
    readings = {k: reading_for(k, by_part[k], starts) for k in order if k in by_part}
    body = [
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{html.escape(description)}</p>" if description else "",
        f"<p class='small'>Robot: {html.escape(robot)}{f' ({html.escape(str(robot_file))})' if robot_file else ''}. "
        f"{len(reports)} experiments, {len(failed)} failed. Generated {time.strftime('%Y-%m-%d %H:%M:%S')} on "
        f"{html.escape(platform.platform())}.</p>",
    ]
    if interrupted:
        body.append("<p class='fail'>The study was interrupted: only the finished experiments are shown.</p>")
    if failed:
        items = "".join(
            f"<li><a href='#{html.escape(r.id)}'>{html.escape(r.id)}</a>: {html.escape(r.error)}</li>" for r in failed
        )
        body.append(f"<div class='fail'><p>Failed experiments:</p><ul>{items}</ul></div>")
    toc = "<li><a href='#summary'>Summary</a></li>"
    if arm is not None:
        toc += "<li><a href='#robot'>The robot (question 1)</a></li><li><a href='#model'>Kinematics and dynamics, " \
               "symbolically (questions 2, 3, 8)</a></li>"
    toc += "".join(f"<li><a href='#part-{k}'>{html.escape(part_of(k).title)}</a>"
                   + (f" ({html.escape(part_of(k).questions)})" if part_of(k).questions else "") + "</li>"
                   for k in order if k in by_part)
    body.append(f"<ul>{toc}</ul>")
    body.append(_summary(order, by_part, readings))
    body.append(_robot_section(arm, robot_file))
    for k in order:
        reps = by_part.get(k)
        if not reps:
            continue
        p = part_of(k)
        body.append(
            f"<h2 id='part-{k}'>{html.escape(p.title)}"
            + (f" <span class='small'>({html.escape(p.questions)})</span>" if p.questions else "")
            + "</h2>"
        )
        if p.intro:
            body.append(f"<p>{html.escape(p.intro)}</p>")
        body += [f"<div class='eq'>{html.escape(e)}</div>" for e in p.equations]
        if readings.get(k):
            body.append("<div class='reading'><p>" + " ".join(html.escape(s) for s in readings[k]) + "</p></div>")
        body.append(_player(k, p.title, reps, folder))
        body.append(metrics_table(reps, p.headline, starts))
        body += [_experiment_html(r, folder) for r in reps]
    if versions:
        v = ", ".join(f"{html.escape(k)} {html.escape(val)}" for k, val in sorted(versions.items()))
        body.append(f"<p class='small'>Versions: {v}.</p>")
    script = replay.player_script()  # holds no "</" (tested): it is inlined as is
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>" + "\n".join(body)
        + f"<script>{script}</script></body></html>\n"
    )


def write_report(reports: Sequence[ExperimentReport], folder: str | Path, **kw: Any) -> Path:
    """Write ``folder/report.html`` and ``folder/study.json`` atomically; return the page's path."""
    folder = Path(folder)
    page = render_report(reports, folder, **kw)
    pio.save_json(
        folder / "study.json",
        {
            "title": kw.get("title", ""),
            "robot": kw.get("robot", ""),
            "robot_file": str(kw.get("robot_file") or ""),
            "interrupted": kw.get("interrupted", False),
            "versions": kw.get("versions", {}),
            "experiments": [r.to_json() for r in reports],
        },
    )
    return pio.atomic_write_text(folder / "report.html", page)
