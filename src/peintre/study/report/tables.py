"""The comparison table of a part: the runs' starts, status, engine, rates and times, then every metric with
its unit, its definition as a hover and a legend; a number measured after an integration warning is flagged.

:func:`table_view` gives the table as data, the template ``macros.html.j2`` (``metrics_table``) draws it."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

from ...metrics.catalogue import describe
from ...metrics.resolution import MET_TOL
from ...pages import macro
from ..reading import ROBUST_AFTER_WARNING, integration_warning
from ..runner import ExperimentReport
from .cells import _fmt, _is_number


def _c(text: str = "", *, cls: str = "", title: str = "", mark: str = "", met: str = "",
       status: str = "") -> dict[str, str]:
    """One cell of the table: its text (or a run ``status`` badge), class, hover, a mark after it and the
    "met" note of a fraction."""
    return {"text": text, "cls": cls, "title": title, "mark": mark, "met": met, "status": status}


def _row(name: str, unit: str, cells: list[dict[str, str]], *, cls: str = "k", title: str = "") -> dict[str, Any]:
    return {"name": name, "unit": unit, "cells": cells, "cls": cls, "title": title}


def _start_row(reps: Sequence[ExperimentReport], starts: dict[str, tuple]) -> dict[str, Any]:
    common = Counter(starts[r.id] for r in reps if r.id in starts).most_common(1)
    ref = common[0][0] if common else None
    cells = []
    for r in reps:
        s = starts.get(r.id)
        if s is None:
            cells.append(_c("—"))
        elif s == ref:
            cells.append(_c(_fmt(list(s))))
        else:
            cells.append(_c(_fmt(list(s)), cls="diff", mark="≠", title="another start than the other runs of this "
                            "table: compare its numbers with theirs with care"))
    return _row("start q(0)", "rad", cells)


def _info_rows(reps: Sequence[ExperimentReport]) -> list[dict[str, Any]]:
    def row(name: str, unit: str, fn: Callable[[ExperimentReport], dict[str, Any]]) -> dict[str, Any]:
        return _row(name, unit, [fn(r) for r in reps])

    def rate(r: ExperimentReport) -> dict[str, Any]:
        dt = r.meta.get("control_dt")
        return _c(f"{1 / float(dt):g}" if _is_number(dt) and dt > 0 else "—")

    def step(r: ExperimentReport) -> dict[str, Any]:
        dt = r.meta.get("dt")
        return _c(f"{r.meta.get('integrator', '')} {_fmt(dt)}" if _is_number(dt) else "—")

    def status(r: ExperimentReport) -> dict[str, Any]:
        return _c(status=str(r.metrics.get("status") or r.meta.get("status") or r.status))

    def engine(r: ExperimentReport) -> dict[str, Any]:
        return _c(str(r.meta.get("engine") or r.metrics.get("engine") or "—"))

    def seconds(key: str) -> Callable[[ExperimentReport], dict[str, Any]]:
        def get(r: ExperimentReport) -> dict[str, Any]:
            v = r.metrics.get(key, r.meta.get(key))
            return _c(_fmt(v) if _is_number(v) else "—")
        return get

    return [row("status", "", status), row("engine", "", engine), row("integrator, dt", "s", step),
            row("control rate", "Hz", rate), row("run time", "s", seconds("wall_time_s")),
            row("compile time", "s", seconds("compile_time_s"))]


def _cell(r: ExperimentReport, m: str) -> dict[str, Any]:
    if m not in r.metrics:
        return _c("—")
    v = r.metrics[m]
    met = f"(≤ {MET_TOL:g}, 2nd half)" if m.endswith("_fraction_met") and _is_number(v) else ""
    warned = integration_warning(r)
    if warned and m not in ROBUST_AFTER_WARNING:
        when = f" at t = {warned[1]:g} s" if warned[1] is not None else ""
        return _c(_fmt(v), met=met, cls="flag", mark="⚠", title=f"measured over a run whose integration warned{when} "
                  "(a singularity was crossed): this number depends on dt")
    return _c(_fmt(v), met=met)


def table_view(reps: Sequence[ExperimentReport], headline: Sequence[str],
               starts: dict[str, tuple] | None = None) -> dict[str, Any]:
    """The comparison table of a part as data: ``ids`` (the columns), ``rows`` (starts, status, engine, rates,
    then every metric: ``name``, ``unit``, ``title`` (its definition), ``cells``), ``flags`` and ``legend``.

    Headline metrics first, the others alphabetically.
    """
    names: list[str] = [m for m in headline if any(m in r.metrics for r in reps)]
    names += sorted({k for r in reps for k, v in r.metrics.items() if _is_number(v)} - set(names))
    rows = [_start_row(reps, starts or {})] + _info_rows(reps)
    legend = []
    for m in names:
        info = describe(m)
        unit, definition = (info.unit, info.definition) if info else ("?", "no definition")
        rows.append(_row(m, unit, [_cell(r, m) for r in reps], cls="k" if info else "k fail", title=definition))
        legend.append({"name": m, "unit": unit, "definition": definition})
    flags = []
    if not any(_is_number(r.metrics.get("compile_time_s", r.meta.get("compile_time_s"))) for r in reps):
        flags.append("Run time is the simulation's wall-clock time; where no compile time is given, the first run of "
                     "its kind in a worker process includes the JIT compilation.")
    if any(integration_warning(r) for r in reps):
        flags.append("⚠ a number measured over a run whose integration warned (see its warnings): it depends on the "
                     f"step dt and is left out of the reading; {', '.join(ROBUST_AFTER_WARNING)} does not (checked at "
                     "four steps).")
    return {"ids": [r.id for r in reps], "rows": rows, "flags": flags, "legend": legend}


def metrics_table(reps: Sequence[ExperimentReport], headline: Sequence[str],
                  starts: dict[str, tuple] | None = None) -> str:
    """The comparison table of a part as HTML (:func:`table_view`, drawn by the template)."""
    return macro("metrics_table", table_view(reps, headline, starts))
