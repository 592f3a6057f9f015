"""The HTML report: one page organised like the study, with no external resource.

Figures are embedded (base64 PNG); animations are the files next to the page in the study folder.
"""

from __future__ import annotations

import base64
import html
import math
import platform
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import io as pio
from .parts import PARTS, part_of
from .reading import reading_for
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
.ok{color:#1b7a33}.figs img{max-width:48%;margin:.3%;border:1px solid #e3e7ee}
.anim img{max-width:420px;border:1px solid #e3e7ee}.note{color:#475266}.reading{background:#f7f9f3;
border-left:3px solid #8ab06b;padding:.4em .9em}.small{font-size:.85em;color:#5a6577}
code{background:#f1f3f7;padding:0 .25em}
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


def _metrics_table(reps: Sequence[ExperimentReport], headline: Sequence[str]) -> str:
    names: list[str] = [m for m in headline if any(m in r.metrics for r in reps)]
    rest = sorted({k for r in reps for k in r.metrics} - set(names))
    names += rest
    if not names:
        return ""
    head = "".join(f"<th>{html.escape(r.id)}</th>" for r in reps)
    rows = []
    for m in names:
        cells = "".join(f"<td>{_fmt(r.metrics[m]) if m in r.metrics else '—'}</td>" for r in reps)
        rows.append(f"<tr><td class='k'>{html.escape(m)}</td>{cells}</tr>")
    return f"<table><tr><th class='k'>metric</th>{head}</tr>{''.join(rows)}</table>"


def _experiment_html(r: ExperimentReport, folder: Path) -> str:
    parts = [
        f"<h3 id='{html.escape(r.id)}'>{html.escape(r.id)} — {html.escape(r.title)} "
        + ("<span class='ok'>ok</span>" if r.ok else f"<span class='fail'>{html.escape(r.status)}</span>")
        + "</h3>"
    ]
    if r.equation:
        parts.append(f"<div class='eq'>{html.escape(r.equation)}</div>")
    params = ", ".join(f"<code>{html.escape(k)} = {_fmt(v)}</code>" for k, v in sorted(r.params.items()))
    parts.append(
        f"<p class='small'>Parameters: {params or 'defaults'}. Computed in {r.compute_s:.3g} s"
        f" (rendering {r.render_s:.3g} s).</p>"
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


def render_report(
    reports: Sequence[ExperimentReport],
    folder: Path,
    *,
    title: str = "peintre study",
    robot: str = "",
    interrupted: bool = False,
    versions: dict[str, str] | None = None,
) -> str:
    """The report page as a string (figures read from ``folder``)."""
    failed = [r for r in reports if not r.ok]
    by_part: dict[str, list[ExperimentReport]] = {}
    for r in reports:
        by_part.setdefault(r.part, []).append(r)
    order = [p.key for p in PARTS] + [k for k in by_part if k not in {p.key for p in PARTS}]
    body = [
        f"<h1>{html.escape(title)}</h1>",
        f"<p class='small'>Robot: {html.escape(robot)}. {len(reports)} experiments, "
        f"{len(failed)} failed. Generated {time.strftime('%Y-%m-%d %H:%M:%S')} on "
        f"{html.escape(platform.platform())}.</p>",
    ]
    if interrupted:
        body.append("<p class='fail'>The study was interrupted: only the finished experiments are shown.</p>")
    if failed:
        items = "".join(
            f"<li><a href='#{html.escape(r.id)}'>{html.escape(r.id)}</a>: {html.escape(r.error)}</li>" for r in failed
        )
        body.append(f"<div class='fail'><p>Failed experiments:</p><ul>{items}</ul></div>")
    toc = "".join(f"<li><a href='#part-{k}'>{html.escape(part_of(k).title)}</a></li>" for k in order if k in by_part)
    body.append(f"<ul>{toc}</ul>")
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
        reading = reading_for(k, reps)
        if reading:
            body.append("<div class='reading'><p>" + " ".join(html.escape(s) for s in reading) + "</p></div>")
        body.append(_metrics_table(reps, p.headline))
        body += [_experiment_html(r, folder) for r in reps]
    if versions:
        v = ", ".join(f"{html.escape(k)} {html.escape(val)}" for k, val in sorted(versions.items()))
        body.append(f"<p class='small'>Versions: {v}.</p>")
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>" + "\n".join(body) + "</body></html>\n"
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
            "interrupted": kw.get("interrupted", False),
            "versions": kw.get("versions", {}),
            "experiments": [r.to_json() for r in reports],
        },
    )
    return pio.atomic_write_text(folder / "report.html", page)
