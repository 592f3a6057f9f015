"""``DIR/sweep.html``: what a sweep found, on one self-contained page.

A heat map of one metric over two factors (the mean over the other factors; for random and Latin designs
over bins of the factors), the divergence boundary (where half the points of a cell diverge), one line per
level of a third factor when there is one with few levels, and the marginal effect of every numeric
factor (mean, 10-90 % band, fraction diverged). The figures are drawn by :mod:`peintre.viz.sweep`.
"""

from __future__ import annotations

import base64
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_bytes
from ..pages import render
from . import storage
from .spec import Factor, SweepSpec

__all__ = ["write_report", "Cells", "cells_of"]

#: Bins of a continuous factor on the figures.
N_BINS = 12
#: Levels spanning more than this ratio get a logarithmic axis.
LOG_SPAN = 30.0
#: A third factor gets one line per level when it has at most this many.
MAX_LINES = 8
_CSS = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#1d2430}"
        "table{border-collapse:collapse;margin:.8em 0;font-size:.9em}th,td{border:1px solid #d8dde6;"
        "padding:.25em .6em;text-align:right}th{background:#eef1f6}td.k{text-align:left;font-family:monospace}"
        "img{max-width:100%;border:1px solid #e3e7ee;margin:.4em 0}.note{color:#475266}")


@dataclass(frozen=True)
class Cells:
    """A factor cut into cells: ``index`` (n,) of each point's cell, cell ``centers``, log scale or not."""

    name: str
    index: np.ndarray
    centers: np.ndarray
    log: bool
    levels: bool


def _numeric(col: np.ndarray) -> bool:
    return col.dtype.kind in "fiu"


def cells_of(f: Factor, values: np.ndarray) -> Cells:
    """The cells of factor ``f``: its distinct levels, or :data:`N_BINS` bins of its range (log for
    ``loguniform``). Positive levels spanning more than :data:`LOG_SPAN` are drawn on a log axis.

    Examples
    --------
    >>> c = cells_of(Factor("p", distribution="uniform", low=0.0, high=1.0), np.array([0.05, 0.5, 0.99]))
    >>> c.index.tolist(), c.centers.size
    ([0, 6, 11], 12)
    """
    log = f.distribution == "loguniform"
    if f.levels is not None or f.distribution == "integers" and f.high - f.low <= N_BINS:
        centers = np.unique(values)
        wide = centers.size > 2 and centers[0] > 0 and centers[-1] / centers[0] > LOG_SPAN
        return Cells(f.name, np.searchsorted(centers, values), centers.astype(float), bool(wide), True)
    lo, hi = (math.log10(f.low), math.log10(f.high)) if log else (f.low, f.high)
    edges = np.linspace(lo, hi, N_BINS + 1)
    v = np.log10(values) if log else values.astype(float)
    idx = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, N_BINS - 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return Cells(f.name, idx, 10.0**mid if log else mid, log, False)


def _cell_stats(idx: Sequence[np.ndarray], shape: tuple[int, ...], z: np.ndarray, div: np.ndarray) -> tuple:
    """Per cell: mean of ``z`` over the points that did not diverge, the 10 and 90 % quantiles, and the
    fraction diverged (NaN for empty cells)."""
    flat = np.ravel_multi_index(tuple(idx), shape)
    size = int(np.prod(shape))
    count = np.bincount(flat, minlength=size).astype(float)
    ndiv = np.bincount(flat, weights=div.astype(float), minlength=size)
    ok = ~div & np.isfinite(z)
    nok = np.bincount(flat[ok], minlength=size).astype(float)
    s = np.bincount(flat[ok], weights=z[ok], minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(nok > 0, s / nok, np.nan)
        frac = np.where(count > 0, ndiv / count, np.nan)
    lo = np.full(size, np.nan)
    hi = np.full(size, np.nan)
    order = np.argsort(flat[ok], kind="stable")
    zs, fs = z[ok][order], flat[ok][order]
    for c in np.unique(fs):
        part = zs[np.searchsorted(fs, c): np.searchsorted(fs, c, side="right")]
        lo[c], hi[c] = np.quantile(part, [0.1, 0.9])
    return mean.reshape(shape), lo.reshape(shape), hi.reshape(shape), frac.reshape(shape)


def _figures(spec: SweepSpec, cols: dict[str, np.ndarray]) -> list[tuple[str, bytes]]:
    from ..viz.sweep import Axis, figure_png, plot_sweep_heatmap, plot_sweep_lines, plot_sweep_marginals

    metric = spec.report.get("metric") or next((m for m in spec.metrics if m not in ("diverged", "diverged_at")),
                                               "diverged")
    div = np.asarray(cols["diverged"], dtype=bool)
    z = div.astype(float) if metric == "diverged" else np.asarray(cols[metric], dtype=float)
    cells = [cells_of(f, np.asarray(cols[f.name])) for f in spec.factors
             if f.name in cols and _numeric(np.asarray(cols[f.name]))]
    by = {c.name: c for c in cells}
    out: list[tuple[str, bytes]] = []
    if len(cells) >= 2:
        xn = spec.report.get("x", cells[0].name)
        yn = spec.report.get("y", next(c.name for c in cells if c.name != xn))
        cx, cy = by[xn], by[yn]
        mean, _, _, frac = _cell_stats([cy.index, cx.index], (cy.centers.size, cx.centers.size), z, div)
        title = f"{spec.experiment}: {metric} (mean over the other factors)"
        fig = plot_sweep_heatmap(Axis(xn, cx.centers, cx.log), Axis(yn, cy.centers, cy.log), mean, frac,
                                 zlabel=metric, title=title)
        out.append((f"{metric} over {xn} and {yn}", figure_png(fig)))
        third = next((c for c in cells if c.name not in (xn, yn) and c.levels and c.centers.size <= MAX_LINES), None)
        if third is not None:
            m3, _, _, _ = _cell_stats([third.index, cx.index], (third.centers.size, cx.centers.size), z, div)
            fig = plot_sweep_lines(Axis(xn, cx.centers, cx.log), third.name, list(third.centers), m3, zlabel=metric,
                                   title=f"{metric} against {xn}, one line per {third.name}")
            out.append((f"{metric} against {xn} per level of {third.name}", figure_png(fig)))
    if cells:
        stats = [_cell_stats([c.index], (c.centers.size,), z, div) for c in cells]
        fig = plot_sweep_marginals([Axis(c.name, c.centers, c.log) for c in cells], [s[0] for s in stats],
                                   [s[1] for s in stats], [s[2] for s in stats], [s[3] for s in stats], zlabel=metric)
        out.append((f"marginal effect of each factor on {metric}", figure_png(fig)))
    return out


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _factor_view(f: Factor) -> dict[str, str]:
    what = (", ".join(_fmt(x) for x in f.levels) if f.levels is not None
            else f"{f.distribution} [{_fmt(f.low)}, {_fmt(f.high)}]")
    return {"name": f.name, "what": what}


def write_report(out: str | Path, spec: SweepSpec, run: Any = None) -> Path:
    """Write ``out/sweep.html`` from the results found in ``out/results`` (and this run's timing), from the
    template ``sweep.html.j2`` (:mod:`peintre.pages`)."""
    out = Path(out)
    table = storage.read_results(out)
    cols = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    n = table.num_rows
    div = np.asarray(cols["diverged"], dtype=bool)
    this_run = None if run is None else {
        "chunks_run": run.chunks_run, "chunk_size": run.chunk_size, "chunks_skipped": run.chunks_skipped,
        "workers": run.workers, "wall_s": f"{run.wall_s:.1f}", "robot_steps": f"{run.robot_steps:.3g}",
        "robot_steps_per_s": f"{run.robot_steps_per_s:.3g}"}
    figures = [{"caption": caption, "src": "data:image/png;base64," + base64.b64encode(png).decode("ascii")}
               for caption, png in (_figures(spec, cols) if n else [])]
    page = render("sweep.html.j2", experiment=spec.experiment, n=n, design=spec.design, n_diverged=int(div.sum()),
                  diverged_pct=f"{100 * div.mean() if n else 0:.1f}", written=time.strftime("%Y-%m-%d %H:%M:%S"),
                  run=this_run, factors=[_factor_view(f) for f in spec.factors],
                  fixed=[(k, _fmt(v)) for k, v in spec.fixed.items()], figures=figures, css=_CSS)
    path = out / "sweep.html"
    atomic_write_bytes(path, page.encode())
    return path
