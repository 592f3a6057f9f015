"""Animations of a spatial arm in 3-D: GIF (Pillow) or MP4 (imageio-ffmpeg's ffmpeg), drawn with mplot3d.

The planar :mod:`peintre.viz.animation`'s shape: :class:`ArmAnimator3D` renders the frames (RGB arrays) on
one persistent Agg Figure, :func:`animate3d` writes the file; :func:`peintre.viz.animate` hands a run of a
:class:`~peintre.model_spatial.SpatialArm` over to it. The frames follow :mod:`peintre.viz.draw`:
``F = round(duration * fps) + 1`` frames at evenly spaced times of the run, joint positions linearly
interpolated. The links are thick lines between consecutive joint origins (base, joints, tip), the joints
markers, with the traced tip path, the desired one (dashed), a ground grid and the world axes, seen from
the 3-D player's default camera (:mod:`peintre.viz.player3d`). mplot3d redraws the whole axes per frame
(no blitting): about 70 ms a frame at 480 x 480.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import ConfigError, OutOfRangeError
from ..io import atomic_write_bytes
from ..kinematics import frame_pose
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..results import Result
from .draw import decimate, frame_times, interpolate_rows
from .encode import encode_indexed_gif, quantize_rgba, write_mp4
from .player3d import AZIMUTH, ELEVATION, _arm_of, chain_points
from .style import COLORS, RC, experiment_name

__all__ = ["ArmAnimator3D", "animate3d"]

#: The world axes x, y, z (as the 3-D player's).
AXIS_COLORS_3D = ("#d62728", "#2ca02c", "#1f77b4")


class ArmAnimator3D:
    """Renders the frames of a 3-D animation of ``result`` (RGB arrays) on an Agg canvas with mplot3d.

    Parameters
    ----------
    result : Result
    arm : SpatialArm or PlanarArm, optional
        Default ``result.arm`` (else ``result.meta["chain"]``); a planar arm is drawn in the plane z = 0.
    fps : float, optional
        Playback frames per second. Default 25.
    duration : float, optional
        Playback length (s). Default the run's length (real time).
    dpi : float, optional
        Pixels per inch; the frame is ``size * dpi`` pixels square. Default 80 (480 x 480).
    size : float, optional
        Frame side (inches). Default 6.
    trail : bool, optional
        Draw the tip path traced so far. Default True.
    azimuth, elevation : float, optional
        The camera (rad, as the 3-D player's: azimuth from +x about z, elevation above the ground).

    Attributes
    ----------
    times : ndarray, shape (F,)
        The run's time at each frame (s).
    q : ndarray, shape (F, N)
        Joint positions drawn at each frame (rad, or m).
    points : ndarray, shape (F, N + 2, 3)
        Base, joint origins and tip drawn at each frame (m).

    Examples
    --------
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> anim = ArmAnimator3D(res, fps=4, dpi=20)
    >>> anim.n_frames, anim.render(0).shape
    (5, (120, 120, 3))
    """

    def __init__(self, result: Result, *, arm: SpatialArm | PlanarArm | None = None, fps: float = 25.0,
                 duration: float | None = None, dpi: float = 80.0, size: float = 6.0, trail: bool = True,
                 azimuth: float = AZIMUTH, elevation: float = ELEVATION) -> None:
        if not (np.isfinite(float(dpi)) and float(dpi) > 0):
            raise ConfigError(f"expected a positive dpi, got {dpi!r}", key="dpi", value=dpi)
        if not (np.isfinite(float(size)) and float(size) > 0):
            raise ConfigError(f"expected a positive frame size in inches, got {size!r}", key="size", value=size)
        self.result = result
        self.arm = _arm_of(result, arm)
        self.times = frame_times(result, fps=fps, duration=duration)
        self.q = interpolate_rows(result.t, result.q, self.times)
        self.points, _ = chain_points(self.arm, self.q)
        self.trail = bool(trail)
        idx = decimate(result.n_samples, max(4 * len(self.times), 400))
        self._trail_t = result.t[idx]
        self._trail_xyz = frame_pose(self.arm, result.q[idx]).reshape(len(idx), 4, 4)[:, :3, 3]
        self._desired = None
        if "r_d" in result and np.ndim(result["r_d"]) == 2 and np.shape(result["r_d"])[1] >= 3:
            self._desired = np.asarray(result["r_d"])[decimate(result.n_samples, 2000), :3]
        elif "q_d" in result:
            i = decimate(result.n_samples, 2000)
            self._desired = frame_pose(self.arm, np.asarray(result["q_d"])[i]).reshape(len(i), 4, 4)[:, :3, 3]
        step = (self.times[-1] - self.times[0]) / max(len(self.times) - 1, 1)
        self._decimals = 2 if step <= 0 else int(np.clip(np.ceil(-np.log10(step) - 1e-9), 2, 6))
        with matplotlib.rc_context(RC):
            self._build(float(dpi), float(size), float(azimuth), float(elevation))

    def _build(self, dpi: float, size: float, azimuth: float, elevation: float) -> None:
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the "3d" projection; loaded on first use)

        fig = Figure(figsize=(size, size), dpi=dpi)
        self._canvas = FigureCanvasAgg(fig)
        self._fig = fig
        ax = fig.add_axes([0.0, 0.0, 1.0, 0.93], projection="3d")
        self._ax = ax
        fig.text(0.5, 0.975, experiment_name(self.result), ha="center", va="top",
                 fontsize=RC["axes.titlesize"] + 1, color=COLORS["text"])
        chunks = [self.points.reshape(-1, 3), self._trail_xyz, np.zeros((1, 3))]
        if self._desired is not None:
            chunks.append(self._desired)
        p = np.vstack(chunks)
        lo, hi = p.min(axis=0), p.max(axis=0)
        c, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1e-3) * 1.05
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ground = min(0.0, float(lo[2]))
        ax.set_zlim(c[2] - half, c[2] + half)
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.view_init(elev=math.degrees(elevation), azim=math.degrees(azimuth))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
        ax.grid(False)
        ticks = np.linspace(-half, half, 7)
        for v in ticks:
            ax.plot([c[0] + v] * 2, [c[1] - half, c[1] + half], [ground] * 2, color=COLORS["grid"], lw=0.8)
            ax.plot([c[0] - half, c[0] + half], [c[1] + v] * 2, [ground] * 2, color=COLORS["grid"], lw=0.8)
        L = 0.25 * half
        for k in range(3):
            e = np.zeros(3)
            e[k] = L
            ax.plot([0.0, e[0]], [0.0, e[1]], [0.0, e[2]], color=AXIS_COLORS_3D[k], lw=2.0)
            ax.text(*(1.15 * e), "xyz"[k], color=AXIS_COLORS_3D[k], fontsize=8)
        if self._desired is not None:
            d = self._desired
            ax.plot(d[:, 0], d[:, 1], d[:, 2], color=COLORS["desired"], ls="--", lw=1.2)
        lw = 6.0 * dpi / 80.0
        (self._trail_line,) = ax.plot([], [], [], color=COLORS["tip"], lw=1.5)
        (self._links,) = ax.plot([], [], [], color=COLORS["link"], lw=lw, solid_capstyle="round",
                                 solid_joinstyle="round")
        (self._joints,) = ax.plot([], [], [], ls="none", marker="o", ms=lw * 1.3, mfc=COLORS["joint_face"],
                                  mec=COLORS["link"], mew=1.2)
        (self._tip,) = ax.plot([], [], [], ls="none", marker="o", ms=lw * 0.8, color=COLORS["tip"])
        self._stamp = fig.text(0.03, 0.03, "", fontsize=8, color=COLORS["text"], family="monospace")
        self._canvas.draw()
        w, h = self._canvas.get_width_height()
        self.width, self.height = int(w), int(h)

    @property
    def n_frames(self) -> int:
        """Number of frames F."""
        return int(self.times.shape[0])

    def _draw(self, i: int) -> np.ndarray:
        """Draw frame ``i`` and return the canvas's own RGBA buffer (H, W, 4) (no copy)."""
        if not 0 <= int(i) < self.n_frames:
            raise OutOfRangeError(f"frame {i} out of range: this animation has {self.n_frames} frames", key="i",
                                  value=i)
        p = self.points[int(i)]
        s = float(self.times[int(i)])
        self._links.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
        self._joints.set_data_3d(p[1:-1, 0], p[1:-1, 1], p[1:-1, 2])
        self._tip.set_data_3d([p[-1, 0]], [p[-1, 1]], [p[-1, 2]])
        if self.trail:
            n = int(np.searchsorted(self._trail_t, s, side="right"))
            xyz = np.vstack([self._trail_xyz[:n], p[-1:]])
            self._trail_line.set_data_3d(xyz[:, 0], xyz[:, 1], xyz[:, 2])
        self._stamp.set_text(f"t = {s:.{self._decimals}f} s")
        with matplotlib.rc_context(RC):
            self._canvas.draw()
        return np.asarray(self._canvas.buffer_rgba())

    def render(self, i: int) -> np.ndarray:
        """Frame ``i`` as an RGB image.

        Parameters
        ----------
        i : int
            Frame index, ``0 <= i < n_frames``.

        Returns
        -------
        ndarray of uint8, shape (height, width, 3)

        Examples
        --------
        >>> arm = SpatialArm.from_planar(PlanarArm.default())
        >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.8] * 4], qd=np.zeros((2, 4)), arm=arm)
        >>> anim = ArmAnimator3D(res, fps=2, dpi=20)
        >>> bool((anim.render(0) != anim.render(2)).any())
        True
        """
        return self._draw(i)[:, :, :3].copy()

    def palette_indices(self, i: int) -> np.ndarray:
        """Frame ``i`` as :func:`peintre.viz.gif_palette` indices, shape (height, width), uint8."""
        return quantize_rgba(self._draw(i))

    def frames(self) -> Iterator[np.ndarray]:
        """All frames in order (RGB arrays, see :meth:`render`)."""
        for i in range(self.n_frames):
            yield self.render(i)


def animate3d(result: Result, path: str | os.PathLike[str], *, fps: float = 25.0, duration: float | None = None,
              dpi: float = 80.0, trail: bool = True, arm: SpatialArm | PlanarArm | None = None, size: float = 6.0,
              format: str | None = None, azimuth: float = AZIMUTH, elevation: float = ELEVATION) -> Path:
    """Write a 3-D animation of a spatial arm drawing its path: a GIF or an MP4.

    Parameters
    ----------
    result : Result
    path : path-like
        Target file; its suffix (``.gif`` or ``.mp4``) chooses the format unless ``format`` is given.
    fps : float, optional
        Playback frames per second. Default 25.
    duration : float, optional
        Playback length (s). Default: the run's length (real time).
    dpi : float, optional
        Pixels per inch. Default 80 (a 480 x 480 frame with ``size = 6``).
    trail : bool, optional
        Draw the tip path traced so far. Default True.
    arm : SpatialArm or PlanarArm, optional
        Default ``result.arm``.
    size : float, optional
        Frame side (inches). Default 6.
    format : {"gif", "mp4"}, optional
    azimuth, elevation : float, optional
        The camera (rad). Default the 3-D player's.

    Returns
    -------
    Path
        The file written (atomically: through a temporary file and a rename).

    Notes
    -----
    ``F = round(duration * fps) + 1`` frames at ``linspace(t[0], t[-1], F)``, joint positions linearly
    interpolated between samples, as :func:`peintre.viz.animate`.

    Examples
    --------
    >>> import tempfile
    >>> from PIL import Image
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = animate3d(res, Path(d) / "a.gif", fps=5, dpi=20)
    ...     Image.open(path).n_frames
    6
    """
    path = Path(path)
    fmt = (format or path.suffix.lstrip(".")).lower()
    if fmt not in ("gif", "mp4"):
        raise ConfigError(f"expected a .gif or .mp4 file (or format='gif'/'mp4'), got {str(path)!r}",
                          key="path", value=str(path))
    anim = ArmAnimator3D(result, arm=arm, fps=fps, duration=duration, dpi=dpi, size=size, trail=trail,
                         azimuth=azimuth, elevation=elevation)
    if fmt == "gif":
        atomic_write_bytes(path, encode_indexed_gif((anim.palette_indices(i) for i in range(anim.n_frames)), fps))
    else:
        write_mp4((anim._draw(i) for i in range(anim.n_frames)), path, fps)
    return path
