"""The frame every static figure shares: a Figure of stacked panels, its title and legends, and long
series thinned before they are drawn (no pyplot state, never a window)."""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..results import Result
from .style import RC, experiment_name

__all__ = ["uses_log_scale", "thin", "MAX_POINTS", "new_figure", "finish_figure", "plot_series"]


def new_figure(nrows: int, *, width: float = 7.0, row_height: float = 2.3, sharex: bool = True) -> tuple:
    """A Figure of ``nrows`` stacked panels with fixed margins, and its axes.

    Parameters
    ----------
    nrows : int
        Panels, top to bottom.
    width, row_height : float, optional
        Size in inches of the figure's width and of each panel.
    sharex : bool, optional
        The panels share their time axis. Default True.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : list of Axes
        ``nrows`` axes, top first.

    Examples
    --------
    >>> fig, axes = new_figure(2)
    >>> len(axes), round(float(fig.get_figheight()), 2)
    (2, 5.1)
    """
    with matplotlib.rc_context(RC):
        height = 0.5 + row_height * nrows
        fig = Figure(figsize=(width, height))
        # Fixed margins (in inches) instead of constrained layout: the same look, half the drawing time.
        fig.subplots_adjust(left=0.85 / width, right=1 - 0.75 / width, bottom=0.5 / height, top=1 - 0.55 / height,
                            hspace=0.3 * 2.3 / row_height)
        axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, list(axes)


def finish_figure(fig: Figure, result: Result, what: str, axes: list, *, xlabel: str = "time (s)") -> Figure:
    """Title ``"<experiment>: <what>"``, the x label under the last panel and a legend on every labelled panel.

    Examples
    --------
    >>> fig, axes = new_figure(1)
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[1.0], [1.0]], meta={"experiment": "demo"})
    >>> finish_figure(fig, res, "joints", axes).get_suptitle()
    'demo: joints'
    """
    with matplotlib.rc_context(RC):
        fig.suptitle(f"{experiment_name(result)}: {what}", fontsize=RC["axes.titlesize"] + 1)
        axes[-1].set_xlabel(xlabel)
        for ax in axes:
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc="best", ncols=min(5, max(1, len(ax.get_legend_handles_labels()[0]) // 2 + 1)))
    return fig


def uses_log_scale(values: Any, *, decades: float = 2.0) -> bool:
    """Whether a non-negative series spans at least ``decades`` decades (then plot it on a log axis).

    Parameters
    ----------
    values : array_like
        The series (its absolute value is used; non-finite values are ignored).
    decades : float, optional
        Threshold on ``log10(max / min)`` over the positive values. Default 2.

    Examples
    --------
    >>> uses_log_scale([1.0, 0.5, 1e-4]), uses_log_scale([1.0, 0.5, 0.2])
    (True, False)
    """
    v = np.abs(np.asarray(values, dtype=float)).reshape(-1)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size < 2:
        return False
    return bool(np.log10(v.max() / v.min()) >= decades)


#: Longest series drawn as is; longer ones keep each bucket's first, smallest and largest sample.
MAX_POINTS = 3000


def thin(t: Any, y: Any, *, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Fewer samples of a long time series that look the same when drawn (spikes kept).

    Parameters
    ----------
    t : array_like, shape (K,)
        Times (s).
    y : array_like, shape (K,)
        Values.
    max_points : int, optional
        Up to this many samples are returned unchanged.

    Returns
    -------
    t, y : ndarray, shape (M,)
        ``M <= max_points``: in each of ``max_points // 3`` buckets, its first, smallest and largest sample
        (in time order), plus the last sample.

    Examples
    --------
    >>> t = np.arange(10_000.0)
    >>> y = np.zeros(10_000); y[5_001] = 7.0
    >>> tt, yy = thin(t, y, max_points=300)
    >>> len(tt) <= 300, float(yy.max()), float(tt[-1])
    (True, 7.0, 9999.0)
    """
    ta, ya = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    k = ta.shape[0]
    if k <= max_points:
        return ta, ya
    nb = max(int(max_points) // 3, 1)
    size = -(-k // nb)
    pad = nb * size - k
    yb = np.concatenate([ya, np.full(pad, ya[-1])]).reshape(nb, size)
    fin = np.where(np.isfinite(yb), yb, 0.0)
    base = np.arange(nb) * size
    idx = np.concatenate([base, base + np.argmin(fin, axis=1), base + np.argmax(fin, axis=1), [k - 1]])
    idx = np.unique(np.minimum(idx, k - 1))
    return ta[idx], ya[idx]


def plot_series(ax: Any, t: np.ndarray, y: np.ndarray, **kw: Any) -> Any:
    """``ax.plot`` of a time series, thinned when long (:func:`thin`)."""
    tt, yy = thin(t, y)
    return ax.plot(tt, yy, **kw)

