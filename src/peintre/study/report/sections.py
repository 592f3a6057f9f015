"""The sections of the report page: the robot (question 1) and its symbolic model (questions 2, 3, 8),
the summary, one part (its equations, reading, replay and table) and one experiment (parameters, health,
warnings, notes, figures, animations)."""

from __future__ import annotations

import dataclasses
import functools
import html
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ...model import PlanarArm
from ..parts import part_of
from ..reading import integration_warning
from ..runner import ExperimentReport
from .assets import _img_data, _player
from .cells import _fmt, _status_badge, _warned
from .tables import metrics_table


def _experiment_html(r: ExperimentReport, folder: Path) -> str:
    """One experiment: its title and status, equation, parameters, health, notes, figures and data."""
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
    parts += _run_health(r)
    parts += _media(r, folder)
    return "\n".join(parts)


def _run_health(r: ExperimentReport) -> list[str]:
    """A run's failure, numerical health, warnings (an integration warning in red) and notes."""
    parts = []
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
    return parts


def _media(r: ExperimentReport, folder: Path) -> list[str]:
    """A run's figures (embedded), animations (next to the page) and the links to its data."""
    parts = []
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
    return parts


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
        from ...symbolic.mathml import study_mathml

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


def part_section(key: str, reps: Sequence[ExperimentReport], reading: list[str] | None,
                 starts: dict[str, tuple], folder: Path) -> list[str]:
    """One part of the study: its title, intro and equations, the reading, the replay, the table, each run."""
    p = part_of(key)
    body = [
        f"<h2 id='part-{key}'>{html.escape(p.title)}"
        + (f" <span class='small'>({html.escape(p.questions)})</span>" if p.questions else "")
        + "</h2>"
    ]
    if p.intro:
        body.append(f"<p>{html.escape(p.intro)}</p>")
    body += [f"<div class='eq'>{html.escape(e)}</div>" for e in p.equations]
    if reading:
        body.append("<div class='reading'><p>" + " ".join(html.escape(s) for s in reading) + "</p></div>")
    body.append(_player(key, p.title, reps, folder))
    body.append(metrics_table(reps, p.headline, starts))
    body += [_experiment_html(r, folder) for r in reps]
    return body
