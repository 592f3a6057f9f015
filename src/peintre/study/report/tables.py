"""The comparison table of a part: the runs' starts, status, engine, rates and times, then every metric with
its unit, its definition as a hover and a legend; a number measured after an integration warning is flagged."""

from __future__ import annotations

import html
from collections import Counter
from collections.abc import Sequence
from typing import Any

from ...metrics.catalogue import describe
from ...metrics.kinematic import MET_TOL
from ..reading import ROBUST_AFTER_WARNING, integration_warning
from ..runner import ExperimentReport
from .cells import _fmt, _is_number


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
