"""Which static figures a Result gets, and writing them as PNG files."""

from __future__ import annotations

import io as _io
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.figure import Figure

from ..errors import ConfigError
from ..io import atomic_write_bytes
from ..model_spatial import SpatialArm
from ..results import Result
from .draw import lower_task_keys, task_error_series
from .plots import (
    plot_band_comparison,
    plot_energy,
    plot_joints,
    plot_manipulability,
    plot_path,
    plot_task_error,
    plot_torques,
)
from .plots3d import plot_path3d
from .style import COLORS, FIG_DPI, RC

__all__ = ["FIGURE_NAMES", "figures_for", "save_figures"]

#: The figures :func:`figures_for` may return, in this order.
FIGURE_NAMES = ("joints", "torques", "task_error", "path", "manipulability", "energy", "band")


def figures_for(result: Result) -> dict[str, Figure]:
    """The figures that make sense for ``result``, by name (in :data:`FIGURE_NAMES` order).

    ``joints`` always; ``torques`` when ``tau`` exists; ``task_error`` with a task error (or ``r`` and
    ``r_d``, or lower-task errors); ``path`` with ``r``, ``r_d`` or an arm; ``manipulability`` with one of
    its series; ``energy`` with one of the energy series.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.1], [0.1]], tau=[[1.0], [1.0]])
    >>> list(figures_for(res))
    ['joints', 'torques']
    """
    return {name: build(result) for name, build in _relevant(result).items()}


def _relevant(result: Result) -> dict[str, Any]:
    ser = result.series
    out: dict[str, Any] = {"joints": plot_joints}
    if result.tau is not None:
        out["torques"] = plot_torques
    if task_error_series(result) is not None or lower_task_keys(result):
        out["task_error"] = plot_task_error
    has_arm = result.arm is not None and result.arm.n == result.n_joints
    if isinstance(result.arm, SpatialArm) and has_arm:
        out["path"] = plot_path3d  # the tip in 3-D, the arm drawn by its joint origins
    elif "r" in ser or "r_d" in ser or has_arm:
        out["path"] = plot_path
    if any(k in ser for k in ("manipulability", "sigma_min", "cond")):
        out["manipulability"] = plot_manipulability
    if any(k in ser for k in ("energy", "kinetic", "potential")):
        out["energy"] = plot_energy
    if "q_nullspace" in ser:
        out["band"] = plot_band_comparison
    return out


def save_figures(result: Result, folder: str | os.PathLike[str], *, dpi: float = FIG_DPI,
                 names: Iterable[str] | None = None) -> list[Path]:
    """Write the figures of :func:`figures_for` as ``folder/<name>.png`` (atomic writes).

    Parameters
    ----------
    result : Result
    folder : path-like
        Created when missing.
    dpi : float, optional
        Resolution. Default 110.
    names : iterable of str, optional
        Only these figures (among those that apply).

    Returns
    -------
    list of Path
        The files written, in :data:`FIGURE_NAMES` order.

    Examples
    --------
    >>> import tempfile
    >>> res = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.1], [0.1]])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     [p.name for p in save_figures(res, d, dpi=40)]
    ['joints.png']
    """
    wanted = None if names is None else set(names)
    if wanted is not None:
        unknown = sorted(wanted - set(FIGURE_NAMES))
        if unknown:
            raise ConfigError(f"unknown figure {unknown[0]!r}; expected among {', '.join(FIGURE_NAMES)}",
                              key="names", value=unknown[0])
    folder = Path(folder)
    written = []
    for name, build in _relevant(result).items():
        if wanted is not None and name not in wanted:
            continue
        fig = build(result)
        buf = _io.BytesIO()
        with matplotlib.rc_context(RC):
            fig.savefig(buf, format="png", dpi=dpi, facecolor=COLORS["background"])
        written.append(atomic_write_bytes(folder / f"{name}.png", buf.getvalue()))
    return written
