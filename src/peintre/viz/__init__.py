"""Plots, animations and the replay player of peintre Results — the only room that imports matplotlib.

It never holds pyplot state. :func:`replay` puts the study report's player inline in a notebook cell
(the 3-D one, :mod:`peintre.viz.player3d`, for spatial runs; :func:`animate3d` animates them).

Import it on demand (``import peintre.viz``); ``import peintre`` does not load matplotlib. When no
matplotlib backend has been chosen, the headless Agg backend is selected.

Examples
--------
>>> from peintre.viz import plot_joints
>>> from peintre.results import Result
>>> plot_joints(Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[1.0], [1.0]])).axes[0].get_title()
'joint angles'
"""

from __future__ import annotations

import sys

import matplotlib

_get = getattr(matplotlib.rcParams, "_get_backend_or_none", None)
if (_get() if _get is not None else None) is None and "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg")

from .animation import ArmAnimator, animate  # noqa: E402
from .animation3d import ArmAnimator3D, animate3d  # noqa: E402
from .catalogue import FIGURE_NAMES, figures_for, save_figures  # noqa: E402
from .draw import frame_count, frame_poses, frame_times, tip_path  # noqa: E402
from .encode import gif_palette, quantize, write_gif, write_mp4  # noqa: E402
from .frame import thin, uses_log_scale  # noqa: E402
from .notebook import Replay, replay  # noqa: E402
from .plots import (  # noqa: E402
    plot_band_comparison,
    plot_energy,
    plot_joints,
    plot_manipulability,
    plot_path,
    plot_task_error,
    plot_torques,
)

__all__ = [
    "ArmAnimator",
    "ArmAnimator3D",
    "FIGURE_NAMES",
    "Replay",
    "animate",
    "animate3d",
    "figures_for",
    "frame_count",
    "frame_poses",
    "frame_times",
    "gif_palette",
    "plot_band_comparison",
    "plot_energy",
    "plot_joints",
    "plot_manipulability",
    "plot_path",
    "plot_task_error",
    "plot_torques",
    "quantize",
    "replay",
    "save_figures",
    "thin",
    "tip_path",
    "uses_log_scale",
    "write_gif",
    "write_mp4",
]
