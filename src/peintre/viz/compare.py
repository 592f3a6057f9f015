"""Figures that put two methods side by side on one figure (e.g. ``ik-hqp-band`` beside ``ik-nullspace``)."""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..errors import ConfigError
from ..results import Result
from .plots import _figure, _finish, _plot
from .style import COLORS, RC, joint_color

__all__ = ["plot_band_comparison"]


def plot_band_comparison(result: Result) -> Figure:
    """The band joints of a hard-band run (``q``) and of the null-space run (series ``q_nullspace``), in deg.

    One panel per band joint (``meta["band_joints"]``, default q1 and q4) with the band
    ``+-meta["band_deg"]`` (default 10 deg) shaded.

    Examples
    --------
    >>> res = Result(t=[0.0, 1.0], q=[[0.3, 0.0], [0.1, 0.0]], qd=[[0.0, 0.0], [0.0, 0.0]],
    ...              series={"q_nullspace": [[0.3, 0.0], [0.2, 0.0]]}, meta={"band_joints": [0, 1]})
    >>> [ax.get_ylabel() for ax in plot_band_comparison(res).axes]
    ['q1 (deg)', 'q2 (deg)']
    """
    if "q_nullspace" not in result.series:
        raise ConfigError("this Result has no 'q_nullspace' series to compare with", key="series")
    joints = [int(j) for j in result.meta.get("band_joints", [0, 3])]
    band = float(result.meta.get("band_deg", 10.0))
    ref = np.asarray(result["q_nullspace"], dtype=float)
    fig, axes = _figure(len(joints))
    with matplotlib.rc_context(RC):
        for ax, j in zip(axes, joints, strict=True):
            ax.axhspan(-band, band, color=COLORS.get("band", "#cfe8cf"), alpha=0.35, lw=0,
                       label=f"band +-{band:g} deg")
            _plot(ax, result.t, np.degrees(ref[:, j]), color="#888888", lw=1.2, ls="--",
                  label="null-space gradient (ik-nullspace)")
            _plot(ax, result.t, np.degrees(result.q[:, j]), color=joint_color(j), lw=1.6,
                  label="hard inequality (HQP)")
            ax.set_ylabel(f"q{j + 1} (deg)")
            lim = max(band * 1.5, float(np.max(np.abs(np.degrees(result.q[:, j])))), 1.0)
            ax.set_ylim(-min(lim, 4 * band + 30), min(lim, 4 * band + 30))
        axes[0].set_title("band joints: hard inequality vs null-space gradient")
    return _finish(fig, result, "band", axes)
