"""One visual style for every figure and animation of peintre: colours, sizes, labels.

Every plot and every animation frame takes its colours and rc settings from here, so that joint
``i`` has the same colour everywhere and a figure of one experiment looks like that of another.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from cycler import cycler

__all__ = [
    "RC",
    "JOINT_COLORS",
    "joint_color",
    "joint_label",
    "COLORS",
    "experiment_name",
    "FIG_DPI",
]

#: Resolution of saved figures (dots per inch).
FIG_DPI = 110

#: Colours of the joints (q1, q2, ...), cycled beyond ten joints.
JOINT_COLORS: tuple[str, ...] = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
)

#: Named colours of the drawing elements.
COLORS: Mapping[str, str] = {
    "link": "#34495e",        # arm links
    "joint_face": "#ffffff",  # joint circles
    "base": "#111111",
    "tip": "#d95f02",         # the actual tip and its traced path
    "desired": "#6f6f6f",     # the desired path / desired joint angles
    "target": "#1b9e77",      # the current desired point
    "workspace": "#b0b0b0",
    "in_band": "#2ca02c",
    "out_band": "#d62728",
    "band_fill": "#2ca02c",
    "kinetic": "#1f77b4",
    "potential": "#9467bd",
    "total": "#111111",
    "grid": "#dddddd",
    "text": "#111111",
    "background": "#ffffff",
}

_RC_BASE: dict[str, Any] = {
    "figure.facecolor": COLORS["background"],
    "axes.facecolor": COLORS["background"],
    "savefig.facecolor": COLORS["background"],
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.85,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.color": COLORS["grid"],
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "path.simplify": True,
    "path.simplify_threshold": 0.5,
    "agg.path.chunksize": 10000,
}


#: Matplotlib rc settings applied (through ``matplotlib.rc_context``) while a figure is built and saved.
RC: Mapping[str, Any] = {**_RC_BASE, "axes.prop_cycle": cycler(color=list(JOINT_COLORS))}


def joint_color(i: int) -> str:
    """Colour of joint ``i`` (0-based), the same in every figure.

    Examples
    --------
    >>> joint_color(0), joint_color(10)
    ('#1f77b4', '#1f77b4')
    """
    return JOINT_COLORS[int(i) % len(JOINT_COLORS)]


def joint_label(i: int) -> str:
    """Label of joint ``i`` (0-based) as in the study: ``q1``, ``q2``, ...

    Examples
    --------
    >>> joint_label(3)
    'q4'
    """
    return f"q{int(i) + 1}"


def experiment_name(result: Any) -> str:
    """The name to put in titles: ``meta["experiment"]``, else the arm's name, else ``"run"``.

    Examples
    --------
    >>> from peintre.results import Result
    >>> experiment_name(Result(t=[0.0], q=[[0.0]], qd=[[0.0]], meta={"experiment": "ik-pinv"}))
    'ik-pinv'
    """
    name = result.meta.get("experiment") if result.meta else None
    if name:
        return str(name)
    if result.arm is not None:
        return str(result.arm.name)
    return "run"
