"""Static figures of a spatial arm's run: the tip path in 3-D with the arm at a few instants."""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..errors import ConfigError
from ..kinematics import frame_pose
from ..model_spatial import SpatialArm
from ..results import Result
from .draw import decimate, interpolate_rows
from .style import COLORS, RC, experiment_name

__all__ = ["chain_points", "plot_path3d"]


def chain_points(arm: SpatialArm, q: np.ndarray) -> np.ndarray:
    """The world positions of the base, every joint origin and the tip, for each configuration.

    Parameters
    ----------
    arm : SpatialArm
    q : array_like, shape (..., N)
        Joint positions (rad, m).

    Returns
    -------
    ndarray, shape (..., N + 2, 3)
        The base origin, the origin of each link's frame (its joint, in chain order), the tip frame's origin (m).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = SpatialArm.from_planar(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
    >>> chain_points(arm, np.zeros(2)).round(6).tolist()
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 0.0, 0.0]]
    """
    q = np.asarray(q, dtype=float)
    base = np.broadcast_to(arm.base[:3, 3], (*q.shape[:-1], 3))
    links = [frame_pose(arm, q, name)[..., :3, 3] for name in arm.link_names]
    return np.stack([base, *links, frame_pose(arm, q)[..., :3, 3]], axis=-2)


def plot_path3d(result: Result, *, n_poses: int = 5) -> Figure:
    """The tip path in 3-D against the desired path, and the spatial arm at a few instants.

    Parameters
    ----------
    result : Result
        A run of a :class:`~peintre.model_spatial.SpatialArm` (``result.arm``); uses ``series["r"]`` (else the tip
        frame's position at ``q``) and ``series["r_d"]`` when present.
    n_poses : int, optional
        Number of arm poses drawn, evenly spaced in time (first and last included). Default 5.

    Returns
    -------
    Figure
        3-D axes in m, equal scales.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.4] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> plot_path3d(res).axes[0].get_zlabel()
    'z (m)'
    """
    arm = result.arm
    if not isinstance(arm, SpatialArm) or arm.n != result.n_joints:
        raise ConfigError("plot_path3d draws a Result of a SpatialArm (result.arm)", key="arm")
    tip = result.series.get("r")
    tip = frame_pose(arm, result.q)[:, :3, 3] if tip is None or np.shape(tip)[-1] != 3 else np.asarray(tip)
    rd = result.series.get("r_d")
    rd = np.asarray(rd) if rd is not None and np.shape(rd)[-1] == 3 else None
    times = np.linspace(result.t[0], result.t[-1], max(int(n_poses), 1))
    poses = chain_points(arm, interpolate_rows(result.t, result.q, times))
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(6.4, 6.0))
        ax = fig.add_subplot(projection="3d")
        if rd is not None:
            idx = decimate(len(rd), 4000)
            ax.plot(*rd[idx].T, color=COLORS["desired"], ls="--", lw=1.3, label="desired path")
        idx = decimate(len(tip), 4000)
        ax.plot(*tip[idx].T, color=COLORS["tip"], lw=2.0, label="tip path")
        for k, pts in enumerate(poses):
            shade = 0.25 + 0.75 * k / max(len(poses) - 1, 1)
            ax.plot(*pts.T, "-o", color=COLORS["link"], alpha=shade, lw=2.5, ms=3,
                    label="arm (first to last)" if k == len(poses) - 1 else None)
        every = np.concatenate([tip, poses.reshape(-1, 3)] + ([rd] if rd is not None else []))
        mid, half = every.mean(axis=0), max(float(np.ptp(every, axis=0).max()) / 2, 1e-3) * 1.1
        ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half),
               zlim=(mid[2] - half, mid[2] + half), xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.legend(loc="upper left", fontsize=8)
        fig.suptitle(f"{experiment_name(result)}: tip path in 3-D", fontsize=RC["axes.titlesize"] + 1)
    return fig
