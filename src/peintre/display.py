"""How peintre's data look in a notebook: HTML for an arm, a :class:`~peintre.results.Result` and an Outcome.

Jupyter (Lab, Notebook, VS Code) shows an object by its ``_repr_html_``; :class:`~peintre.model.PlanarArm`,
:class:`~peintre.results.Result` and :class:`~peintre.experiments.Outcome` hand theirs to the functions
here (through :mod:`peintre._display`, filled when this module is imported, which ``import peintre`` does).
The HTML holds no script and no external resource (inline style and SVG), so it shows in an untrusted
notebook and in an exported page alike. For the animated replay, see :func:`peintre.viz.replay`.

Examples
--------
>>> from peintre import PlanarArm
>>> page = PlanarArm.default()._repr_html_()
>>> page.count("<svg"), "lengths" in page
(1, True)
"""

from __future__ import annotations

import dataclasses
import html
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from . import _display
from .experiments.registry import Outcome
from .kinematics import com_positions, joint_positions
from .metrics.catalogue import describe
from .model import LINK_FIELDS, PlanarArm
from .results import Result

__all__ = ["arm_svg", "arm_table", "arm_html", "result_html", "outcome_html", "report_html", "status_of"]

#: Fields always shown in an arm's table; the others only where they differ from their default.
_ALWAYS = ("lengths", "masses", "com", "inertia")
_STATUS_COLOUR = {"ok": "#1b7a33", "warning": "#9a6700", "failed": "#b00020"}
# its own colours (readable in a dark theme too); a wide table scrolls inside its cell
_STYLE = ("<style>.peintre-html{color:#1d2430;background:#fff;padding:.2em .4em;overflow-x:auto}"
          ".peintre-html table{border-collapse:collapse;font-size:.9em;margin:.3em 0}"
          ".peintre-html th,.peintre-html td{border:1px solid #d8dde6;padding:.15em .5em;text-align:right}"
          ".peintre-html th{background:#eef1f6}.peintre-html .k{text-align:left;font-family:ui-monospace,monospace}"
          ".peintre-html .u{text-align:left;color:#5a6577}.peintre-html .warn{background:#fff4e0;"
          "border-left:3px solid #9a6700;padding:.2em .6em}.peintre-html .small{font-size:.85em;color:#5a6577}"
          "</style>")


def _num(v: Any) -> str:
    """A number for a table: 4 significant digits, ``0``, ``inf``, ``-inf`` or ``nan``.

    Examples
    --------
    >>> [_num(x) for x in (0.0, 1.0 / 3.0, 12345.678, float("inf"), 2)]
    ['0', '0.3333', '1.235e+04', 'inf', '2']
    """
    f = float(v)
    if not math.isfinite(f) or f == 0:
        return "0" if f == 0 else str(f)
    return f"{f:.4g}"


def _cell(v: Any) -> str:
    """A table cell's text: numbers by :func:`_num`, lists of numbers bracketed, anything else escaped."""
    if isinstance(v, bool) or v is None:
        return html.escape(str(v))
    if isinstance(v, (int, float, np.floating, np.integer)):
        return _num(v)
    if isinstance(v, (list, tuple, np.ndarray)) and all(isinstance(x, (int, float, np.number)) for x in v):
        return "[" + ", ".join(_num(x) for x in v) + "]"
    return html.escape(str(v))


def _unit(f: dataclasses.Field) -> str:
    unit = str(f.metadata.get("unit", "")) if f.metadata else ""
    return "" if unit == "1" else unit.replace("^2", "²")


def _wrap(body: str) -> str:
    return f"<div class='peintre-html'>{_STYLE}{body}</div>"


# -- the arm ---------------------------------------------------------------------------------------------
def arm_svg(arm: PlanarArm, q: Any = None, *, width: int = 260) -> str:
    """An inline SVG drawing of ``arm`` at ``q``: bars at their width, joints, CoMs, the base and the reach.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (N,), optional
        Joint angles (rad). Default: zero (the arm as its file describes it, offsets included).
    width : int, optional
        Width of the drawing (CSS px); it is square.

    Returns
    -------
    str
        An ``<svg>`` element in metres, y up: the bars (their ``width``), white joints, black centres of
        mass, the base joint's triangle, the dashed circle of radius ``reach`` around the base and a scale bar.

    Examples
    --------
    >>> svg = arm_svg(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
    >>> svg.startswith("<svg") and svg.count("<line") == 3  # two bars and the scale bar
    True
    """
    q = np.zeros(arm.n) if q is None else np.asarray(q, dtype=float)
    pts = joint_positions(arm, q)
    coms = com_positions(arm, q)
    (bx, by), r = arm.base_position, arm.reach
    half = 1.15 * r
    w = max(float(np.max(arm.width)), 0.04 * r)  # the joints' size: a narrow arm still shows them
    view = f"{bx - half:.6g} {-(by + half):.6g} {2 * half:.6g} {2 * half:.6g}"

    def xy(p: np.ndarray) -> str:  # SVG's y points down: the drawing flips y
        return f"{p[0]:.6g} {-p[1]:.6g}"

    bars = "".join(
        f"<line x1='{a[0]:.6g}' y1='{-a[1]:.6g}' x2='{b[0]:.6g}' y2='{-b[1]:.6g}' stroke='{c}' "
        f"stroke-width='{lw:.6g}' stroke-linecap='round'/>"
        for a, b, lw, c in zip(pts[:-1], pts[1:], arm.width, _colours(arm.n), strict=True)
    )
    joints = "".join(f"<circle cx='{p[0]:.6g}' cy='{-p[1]:.6g}' r='{0.4 * w:.6g}' fill='#fff' stroke='#1d2430' "
                     f"stroke-width='{0.08 * w:.6g}'/>" for p in pts[:-1])
    dots = "".join(f"<circle cx='{p[0]:.6g}' cy='{-p[1]:.6g}' r='{0.2 * w:.6g}' fill='#1d2430'/>" for p in coms)
    s = 0.8 * w
    base = f"<path d='M{bx - s:.6g} {-by + s:.6g} L{bx + s:.6g} {-by + s:.6g} L{xy(np.array([bx, by]))} Z' " \
           "fill='#475266'/>"
    bar_len = _scale_length(r)
    y_bar = -(by - 1.08 * r)
    scale = (f"<line x1='{bx - half * 0.95:.6g}' y1='{y_bar:.6g}' x2='{bx - half * 0.95 + bar_len:.6g}' "
             f"y2='{y_bar:.6g}' stroke='#1d2430' stroke-width='{0.01 * r:.6g}'/>"
             f"<text x='{bx - half * 0.95:.6g}' y='{y_bar - 0.02 * r:.6g}' font-size='{0.06 * r:.6g}' "
             f"font-family='sans-serif' fill='#1d2430'>{bar_len:g} m</text>")
    reach = (f"<circle cx='{bx:.6g}' cy='{-by:.6g}' r='{r:.6g}' fill='none' stroke='#9aa3b2' "
             f"stroke-width='{0.005 * r:.6g}' stroke-dasharray='{0.03 * r:.6g} {0.02 * r:.6g}'/>")
    return (f"<svg xmlns='http://www.w3.org/2000/svg' viewBox='{view}' width='{width}' height='{width}' "
            f"role='img' aria-label='{html.escape(arm.name)} at q = {html.escape(_cell(list(q)))} rad'>"
            f"{reach}{bars}{base}{joints}{dots}{scale}</svg>")


def _colours(n: int) -> list[str]:
    palette = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2")
    return [palette[i % len(palette)] for i in range(n)]


def _scale_length(reach: float) -> float:
    """A round length near a quarter of the reach (m), for the scale bar.

    Examples
    --------
    >>> _scale_length(2.0), _scale_length(0.3), _scale_length(7.0)
    (0.5, 0.05, 1.0)
    """
    target = reach / 4 * (1 + 1e-9)  # 5 * 0.1 is a hair above 0.5
    p = 10.0 ** math.floor(math.log10(target))
    return max(m * p for m in (1, 2, 5) if m * p <= target)


def arm_table(arm: PlanarArm) -> str:
    """The arm's parameters as an HTML table: one row per field, one column per link, units from the model.

    Generic over the dataclass fields (a field added to the model appears without a change here).
    ``lengths``, ``masses``, ``com`` and ``inertia`` are always shown; another per-link field only where it
    differs from its default, the fields left at their default being named under the table.

    Examples
    --------
    >>> t = arm_table(PlanarArm.default())
    >>> "<td class='k'>inertia</td><td class='u'>kg m²</td>" in t, "<td class='k'>offsets</td>" in t
    (True, False)
    """
    head = "".join(f"<th>{i + 1}</th>" for i in range(arm.n))
    rows, default = [], []
    for f in dataclasses.fields(arm):
        value = getattr(arm, f.name)
        if f.name in LINK_FIELDS:
            fill = LINK_FIELDS[f.name][1]
            if f.name not in _ALWAYS and np.all(value == fill):
                default.append(f"{f.name} = {_num(fill)}")
                continue
            cells = "".join(f"<td>{_num(x)}</td>" for x in value)
            rows.append(f"<tr><td class='k'>{f.name}</td><td class='u'>{_unit(f)}</td>{cells}</tr>")
        elif f.name not in ("name", "source"):
            rows.append(f"<tr><td class='k'>{f.name}</td><td class='u'>{_unit(f)}</td>"
                        f"<td colspan='{arm.n}'>{_cell(value)}</td></tr>")
    note = f"<p class='small'>At their default: {html.escape(', '.join(default))}.</p>" if default else ""
    return (f"<table><tr><th class='k'>parameter</th><th class='k'>unit</th>{head}</tr>{''.join(rows)}</table>"
            + note)


def arm_html(arm: PlanarArm) -> str:
    """An arm in a notebook: a line (name, joints, reach, mass, source), its drawing at q = 0 and its table.

    Examples
    --------
    >>> page = arm_html(PlanarArm.default())
    >>> "peintre-4r" in page and "4 revolute joints" in page and "reach 2 m" in page
    True
    """
    src = f"from <code>{html.escape(arm.source)}</code>" if arm.source else "built in code"
    line = (f"<p><b>{html.escape(arm.name)}</b>: {arm.n} revolute joints, reach {_num(arm.reach)} m, mass "
            f"{_num(arm.masses.sum())} kg, gravity ({_num(arm.gravity[0])}, {_num(arm.gravity[1])}) m/s², {src}."
            "</p>")
    figure = ("<figure style='margin:0 1.5em 0 0'>" + arm_svg(arm) +
              "<figcaption class='small'>at q = 0; dashed: the reach; dots: the centres of mass</figcaption></figure>")
    return _wrap(line + f"<div style='display:flex;flex-wrap:wrap;align-items:flex-start'>{figure}"
                        f"<div style='flex:1;min-width:320px'>{arm_table(arm)}</div></div>")


# -- a Result --------------------------------------------------------------------------------------------
def status_of(result: Result) -> str:
    """``"failed"`` if the run did not complete, ``"warning"`` if warnings qualify it, else ``"ok"``.

    Examples
    --------
    >>> r = Result(t=[0.0], q=[[0.0]], qd=[[0.0]], meta={"success": True, "warnings": ["step too large"]})
    >>> status_of(r), status_of(r.with_meta(success=False)), status_of(r.with_meta(warnings=[]))
    ('warning', 'failed', 'ok')
    """
    if not result.meta.get("success", True):
        return "failed"
    return "warning" if result.meta.get("warnings") else "ok"


def _badge(status: str) -> str:
    colour = _STATUS_COLOUR.get(status, "#b00020")
    return f"<b style='color:{colour}'>{html.escape(status)}</b>"


def _result_rows(result: Result) -> Iterable[tuple[str, Any, str]]:
    """(quantity, value, unit) of a Result's summary, each only where the Result has it."""
    meta = result.meta
    t = result.t
    yield "duration", (t[-1] - t[0]) if result.n_samples else 0.0, "s"
    yield "samples", result.n_samples, ""
    for key, label, unit in (("dt", "step", "s"), ("control_dt", "control period", "s"),
                             ("integrator", "integrator", ""), ("method", "resolver", ""),
                             ("controller", "controller", ""), ("engine", "engine", "")):
        if key in meta:
            yield label, meta[key], unit
    if "task_error" in result and result.n_samples:
        e = np.asarray(result["task_error"], dtype=float)
        yield "tip error, final", e[-1], "m"
        yield "tip error, largest", np.max(e), "m"
    if "q_d" in result and result.n_samples:
        yield "joint error, final max_i |q_d,i − q_i|", np.max(np.abs(result["q_d"][-1] - result.q[-1])), "rad"
    if result.tau is not None and result.n_samples:
        yield "torque peak max |τ|", np.max(np.abs(result.tau)), "N m"
    for key, label, unit in (("energy_drift_rel", "energy drift (relative)", "1"),
                             ("sigma_min_min", "smallest σ_min(J) met", "m/rad"),
                             ("wall_time_s", "wall time", "s"), ("compile_time_s", "compile time", "s")):
        if key in meta:
            yield label, meta[key], unit


def _warnings(items: Iterable[Any]) -> str:
    lines = [f"<li>{html.escape(str(w))}</li>" for w in items]
    return f"<div class='warn'><b>warnings</b><ul>{''.join(lines)}</ul></div>" if lines else ""


def result_html(result: Result) -> str:
    """A Result in a notebook: its status and message, then a summary table with units, then its warnings.

    Examples
    --------
    >>> r = Result(t=[0.0, 0.5], q=[[0.0], [0.1]], qd=[[0.0], [0.2]], series={"task_error": [0.2, 0.01]},
    ...            meta={"success": True, "message": "completed", "dt": 0.5})
    >>> page = result_html(r)
    >>> ">ok</b>" in page and "<td class='k'>tip error, final</td><td>0.01</td><td class='u'>m</td>" in page
    True
    """
    return _wrap(_result_body(result))


def _result_body(result: Result) -> str:
    status = status_of(result)
    who = f"{html.escape(str(result.meta['experiment']))}, " if "experiment" in result.meta else ""
    arm = f" of {html.escape(result.arm.name)} ({result.arm.n} joints)" if result.arm is not None else ""
    kind = "dynamic" if result.tau is not None else "kinematic"
    message = html.escape(str(result.meta.get("message", "")))
    head = f"<p><b>Result</b> {who}a {kind} run{arm}: {_badge(status)}{' — ' + message if message else ''}</p>"
    rows = "".join(f"<tr><td class='k'>{html.escape(k)}</td><td>{_cell(v)}</td><td class='u'>{html.escape(u)}</td>"
                   "</tr>" for k, v, u in _result_rows(result))
    table = f"<table><tr><th class='k'>quantity</th><th>value</th><th class='k'>unit</th></tr>{rows}</table>"
    series = ", ".join(["t", "q", "qd"] + [k for k in ("qdd", "tau") if k in result] + sorted(result.series))
    return (head + table + _warnings(result.meta.get("warnings", ())) +
            f"<p class='small'>series: <code>{html.escape(series)}</code> (<code>result[name]</code>)</p>")


# -- an experiment's Outcome -----------------------------------------------------------------------------
def _metrics_table(metrics: Mapping[str, Any]) -> str:
    rows = []
    for key, value in metrics.items():
        info = describe(key)
        unit, text = (info.unit, info.definition) if info is not None else ("", "no definition")
        rows.append(f"<tr><td class='k' title='{html.escape(text)}'>{html.escape(key)}</td><td>{_cell(value)}</td>"
                    f"<td class='u'>{html.escape('' if unit == '1' else unit)}</td></tr>")
    return f"<table><tr><th class='k'>metric</th><th>value</th><th class='k'>unit</th></tr>{''.join(rows)}</table>"


def _experiment(name: str, status: str, metrics: Mapping[str, Any], notes: Iterable[str], params: Mapping[str, Any],
                warnings: Iterable[Any], more: str) -> str:
    """One experiment's run: name and status, notes, metrics with units, warnings, parameters, then ``more``."""
    notes = "".join(f"<li>{html.escape(str(n))}</li>" for n in notes)
    rows = "".join(f"<tr><td class='k'>{html.escape(k)}</td><td style='text-align:left'>{_cell(v)}</td></tr>"
                   for k, v in params.items())
    return _wrap(
        f"<p><b>{html.escape(name)}</b>: {_badge(status)}, {len(metrics)} metrics</p>"
        + (f"<ul>{notes}</ul>" if notes else "") + _metrics_table(metrics) + _warnings(warnings)
        + f"<details><summary>parameters ({len(params)})</summary><table>{rows}</table></details>" + more)


def outcome_html(outcome: Outcome) -> str:
    """An experiment's Outcome in a notebook: its notes, its metrics with units, its parameters and its Result.

    A metric's definition shows when its name is hovered (from :mod:`peintre.metrics.catalogue`).

    Examples
    --------
    >>> r = Result(t=[0.0], q=[[0.0]], qd=[[0.0]], meta={"experiment": "probe"})
    >>> page = outcome_html(Outcome(r, {"task_error_max": 0.002}, ("a note",), {"duration": 1.0}))
    >>> "<b>probe</b>" in page and "a note" in page and "<td class='u'>m</td>" in page
    True
    """
    r = outcome.result
    return _experiment(str(r.meta.get("experiment", "experiment")), status_of(r), outcome.metrics, outcome.notes,
                       outcome.params, r.meta.get("warnings", ()),
                       f"<details><summary>the Result</summary>{_result_body(r)}</details>")


def report_html(report: Any) -> str:
    """A study's run of one experiment (:class:`~peintre.study.runner.ExperimentReport`) in a notebook.

    Its status (``ok``, ``warning``, ``failed``, ``interrupted``), the error if it failed, its notes, metrics
    with units, warnings, every parameter it ran with, and the files it wrote.
    """
    error = (f"<div class='warn'><b>{html.escape(report.error_type or 'error')}</b>: {html.escape(report.error)}"
             "</div>") if report.error else ""
    files = [f for f in (report.data, *report.figures, *report.animations) if f]
    listed = f"<p class='small'>files: <code>{html.escape(', '.join(files))}</code></p>" if files else ""
    return _experiment(report.id, report.status, report.metrics, report.notes, report.parameters, report.warnings,
                       error + listed)


_display.register(PlanarArm, arm_html)
_display.register(Result, result_html)
_display.register(Outcome, outcome_html)
