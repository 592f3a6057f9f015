"""Figures of a parameter sweep (drawn from aggregated arrays; the aggregation is :mod:`peintre.sweeps.report`).

Each function returns a new ``matplotlib.figure.Figure`` in the study's style (:mod:`peintre.viz.style`);
:func:`figure_png` encodes one as PNG bytes for an HTML page.
"""

from __future__ import annotations

import io as _io
from collections.abc import Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .style import COLORS, FIG_DPI, RC, joint_color

__all__ = ["Axis", "plot_sweep_heatmap", "plot_sweep_lines", "plot_sweep_marginals", "figure_png"]


class Axis:
    """One factor as drawn: its ``label``, the cell ``centers`` and whether its scale is logarithmic."""

    def __init__(self, label: str, centers: Any, log: bool = False) -> None:
        self.label, self.centers, self.log = label, np.asarray(centers, dtype=float), bool(log)


def _edges(a: Axis) -> np.ndarray:
    c = np.log10(a.centers) if a.log else a.centers
    if c.size == 1:
        e = np.array([c[0] - 0.5, c[0] + 0.5])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return 10.0**e if a.log else e


def plot_sweep_heatmap(x: Axis, y: Axis, z: Any, diverged: Any, *, zlabel: str, title: str) -> Figure:
    """Heat map of ``z`` (ny, nx) over two factors, NaN cells grey, with the divergence boundary.

    The boundary is the 50 % contour of ``diverged`` (ny, nx), the fraction of diverged points in each
    cell; cells where every point diverged are hatched.

    Examples
    --------
    >>> fig = plot_sweep_heatmap(Axis("omega", [1.0, 2.0]), Axis("payload", [0.0, 1.0, 2.0]),
    ...                          [[1.0, 2.0], [2.0, 3.0], [np.nan, 4.0]], [[0, 0], [0, 0], [1, 0]],
    ...                          zlabel="error (rad)", title="t")
    >>> len(fig.axes)
    2
    """
    z = np.asarray(z, dtype=float)
    d = np.asarray(diverged, dtype=float)
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(6.4, 4.6))
        ax = fig.add_subplot(1, 1, 1)
        ax.set_facecolor("#c8c8c8")
        mesh = ax.pcolormesh(_edges(x), _edges(y), np.ma.masked_invalid(z), cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label=zlabel)
        if np.any(d >= 1.0):
            ax.pcolor(_edges(x), _edges(y), np.ma.masked_less(d, 1.0), hatch="//", alpha=0.0, shading="flat")
        if x.centers.size > 1 and y.centers.size > 1 and np.nanmax(d) > 0.5 > np.nanmin(d):
            ax.contour(x.centers, y.centers, d, levels=[0.5], colors=COLORS["out_band"], linewidths=2.0)
            proxy = Line2D([], [], color=COLORS["out_band"], lw=2.0)
            ax.legend([proxy], ["divergence boundary (half the points diverge)"], loc="upper right")
        for a, set_scale, set_label in ((x, ax.set_xscale, ax.set_xlabel), (y, ax.set_yscale, ax.set_ylabel)):
            set_scale("log" if a.log else "linear")
            set_label(a.label)
        ax.grid(False)
        ax.set_title(title)
        fig.tight_layout()
    return fig


def plot_sweep_lines(x: Axis, third: str, levels: Sequence[Any], curves: Any, *, zlabel: str, title: str) -> Figure:
    """One line of ``curves[j]`` (over ``x``) per level ``levels[j]`` of the factor ``third``.

    Examples
    --------
    >>> fig = plot_sweep_lines(Axis("omega", [1.0, 2.0]), "zeta", [0.7, 1.0], [[1.0, 2.0], [0.5, 1.5]],
    ...                        zlabel="e", title="t")
    >>> len(fig.axes[0].lines)
    2
    """
    curves = np.asarray(curves, dtype=float)
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(6.4, 3.8))
        ax = fig.add_subplot(1, 1, 1)
        for j, lev in enumerate(levels):
            ax.plot(x.centers, curves[j], marker="o", ms=3, color=joint_color(j), label=f"{third} = {lev:g}"
                    if isinstance(lev, (int, float)) else f"{third} = {lev}")
        ax.set_xscale("log" if x.log else "linear")
        ax.set_xlabel(x.label)
        ax.set_ylabel(zlabel)
        ax.set_title(title)
        ax.legend(loc="best")
        fig.tight_layout()
    return fig


def plot_sweep_marginals(axes: Sequence[Axis], means: Sequence[Any], lows: Sequence[Any], highs: Sequence[Any],
                         diverged: Sequence[Any], *, zlabel: str) -> Figure:
    """The marginal effect of each factor: the metric's mean (and 10-90 % band) over the other factors,
    with the fraction of diverged points (dashed, right axis).

    Examples
    --------
    >>> fig = plot_sweep_marginals([Axis("omega", [1.0, 2.0])], [[1.0, 2.0]], [[0.5, 1.5]], [[1.5, 2.5]],
    ...                            [[0.0, 0.5]], zlabel="e")
    >>> len(fig.axes)
    2
    """
    k = len(axes)
    cols = min(3, k)
    rows = -(-k // cols)
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(3.4 * cols, 2.7 * rows))
        for i, (a, m, lo, hi, dv) in enumerate(zip(axes, means, lows, highs, diverged, strict=True)):
            ax = fig.add_subplot(rows, cols, i + 1)
            ax.fill_between(a.centers, lo, hi, color=joint_color(0), alpha=0.2, lw=0)
            ax.plot(a.centers, m, marker="o", ms=3, color=joint_color(0))
            ax.set_xscale("log" if a.log else "linear")
            ax.set_xlabel(a.label)
            ax.set_ylabel(zlabel if i % cols == 0 else "")
            if np.nanmax(np.asarray(dv, dtype=float), initial=0.0) > 0:
                tw = ax.twinx()
                tw.plot(a.centers, dv, ls="--", color=COLORS["out_band"])
                tw.set_ylim(0, 1.05)
                tw.set_ylabel("diverged" if i % cols == cols - 1 or i == k - 1 else "", color=COLORS["out_band"])
                tw.grid(False)
        fig.tight_layout()
    return fig


def figure_png(fig: Figure, *, dpi: float = FIG_DPI) -> bytes:
    """The figure as PNG bytes.

    Examples
    --------
    >>> figure_png(plot_sweep_lines(Axis("x", [0.0, 1.0]), "z", [1], [[0.0, 1.0]], zlabel="e", title=""))[:4]
    b'\\x89PNG'
    """
    buf = _io.BytesIO()
    with matplotlib.rc_context(RC):
        fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
