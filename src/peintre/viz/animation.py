"""Animations of the arm drawing its path: GIF (Pillow) or MP4 (the ffmpeg that imageio-ffmpeg ships).

Frames are rendered by :class:`ArmAnimator`: one persistent matplotlib Figure on an Agg canvas whose
static part (axes, workspace, desired path, title, band gauge) is drawn once; each frame restores that
background and draws only the moving artists (links, joints, tip, traced path, current target, time
stamp and readouts) — blitting, with no FuncAnimation and no pyplot; the text readouts are pasted from
pre-rendered glyphs (:mod:`peintre.viz._glyphs`). Frame times and poses follow :mod:`peintre.viz.draw`:
``F = round(duration * fps) + 1`` frames at evenly spaced times of the run, joint angles linearly
interpolated. Encoding is in :mod:`peintre.viz.encode`.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle as CirclePatch

from ..errors import ConfigError, OutOfRangeError
from ..io import atomic_write_bytes
from ..kinematics import forward_kinematics, joint_positions
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..results import Result
from ._glyphs import GlyphText
from .draw import (
    band_of,
    decimate,
    frame_times,
    interpolate_rows,
    lower_task_keys,
    lower_task_label,
    resolve_arm,
    task_error_series,
    view_limits,
)
from .encode import encode_indexed_gif, quantize_rgba, write_mp4
from .style import COLORS, RC, experiment_name, joint_label

__all__ = ["ArmAnimator", "animate"]


class ArmAnimator:
    """Renders the frames of an animation of ``result`` (RGB arrays), with blitting on an Agg canvas.

    Parameters
    ----------
    result : Result
    arm : PlanarArm, optional
        Default ``result.arm``.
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

    Attributes
    ----------
    times : ndarray, shape (F,)
        The run's time at each frame (s).
    q : ndarray, shape (F, N)
        Joint angles drawn at each frame (rad).
    poses : ndarray, shape (F, N + 1, 2)
        Base, joints and tip drawn at each frame (m).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> anim = ArmAnimator(res, fps=4, dpi=20)
    >>> anim.n_frames, anim.render(0).shape
    (5, (120, 120, 3))
    """

    def __init__(self, result: Result, *, arm: PlanarArm | None = None, fps: float = 25.0,
                 duration: float | None = None, dpi: float = 80.0, size: float = 6.0, trail: bool = True) -> None:
        if not (np.isfinite(float(dpi)) and float(dpi) > 0):
            raise ConfigError(f"expected a positive dpi, got {dpi!r}", key="dpi", value=dpi)
        if not (np.isfinite(float(size)) and float(size) > 0):
            raise ConfigError(f"expected a positive frame size in inches, got {size!r}", key="size", value=size)
        self.result = result
        self.arm = resolve_arm(result, arm)
        self.fps = float(fps)
        self.times = frame_times(result, fps=fps, duration=duration)
        self.q = interpolate_rows(result.t, result.q, self.times)
        self.poses = joint_positions(self.arm, self.q)
        self.trail = bool(trail)
        ser = result.series
        self._rd_path = ser["r_d"][:, :2] if "r_d" in ser and ser["r_d"].ndim == 2 else None
        self._rd = None if self._rd_path is None else interpolate_rows(result.t, self._rd_path, self.times)
        err = task_error_series(result)
        self._err = None if err is None else interpolate_rows(result.t, err, self.times)
        self._levels = []
        for k in lower_task_keys(result):
            e = np.asarray(ser[k]).reshape(result.n_samples, -1)[:, 0]
            self._levels.append((lower_task_label(result, k), interpolate_rows(result.t, e, self.times)))
        self._level_unit = str(result.meta.get("level_unit", "rad"))
        self._band = band_of(result)
        idx = decimate(result.n_samples, max(4 * len(self.times), 400))
        self._trail_t = result.t[idx]
        self._trail_xy = forward_kinematics(self.arm, result.q[idx])
        step = (self.times[-1] - self.times[0]) / max(len(self.times) - 1, 1)
        self._decimals = 2 if step <= 0 else int(np.clip(np.ceil(-np.log10(step) - 1e-9), 2, 6))
        with matplotlib.rc_context(RC):
            self._build(float(dpi), float(size))

    # -- construction ---------------------------------------------------------------------
    def _build(self, dpi: float, size: float) -> None:
        fig = Figure(figsize=(size, size), dpi=dpi)
        self._canvas = FigureCanvasAgg(fig)
        self._fig = fig
        band = self._band
        main_rect = [0.13, 0.27, 0.83, 0.65] if band else [0.13, 0.09, 0.83, 0.83]
        ax = self._build_scene(fig, main_rect)
        anim = self._build_arm(ax, dpi)
        self._gauge_marks: list[Any] = []
        if band:
            anim += self._build_gauge(fig, dpi)
        self._animated = anim
        self._canvas.draw()
        self._background = self._canvas.copy_from_bbox(fig.bbox)
        self._build_readout(ax, dpi)

    def _build_scene(self, fig: Figure, main_rect: list[float]) -> Any:
        """The still part of the main axes: title, limits (equal aspect), workspace, desired path, base."""
        ax = fig.add_axes(main_rect)
        self._ax = ax
        fig.text(0.5, 0.975, experiment_name(self.result), ha="center", va="top",
                 fontsize=RC["axes.titlesize"] + 1, color=COLORS["text"])
        pts = [self.poses.reshape(-1, 2), self._trail_xy]
        if self._rd_path is not None:
            pts.append(self._rd_path)
        xlim, ylim = view_limits(*pts, margin=0.06)
        ratio = (main_rect[2] * fig.get_figwidth()) / (main_rect[3] * fig.get_figheight())
        xlim, ylim = _stretch(xlim, ratio), _stretch(ylim, 1.0 / ratio)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_autoscale_on(False)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.add_patch(CirclePatch((0.0, 0.0), self.arm.reach, fill=False, ls=":", lw=1.0, ec=COLORS["workspace"]))
        if self._rd_path is not None:
            i = decimate(len(self._rd_path), 2000)
            ax.plot(self._rd_path[i, 0], self._rd_path[i, 1], color=COLORS["desired"], ls="--", lw=1.2)
        ax.plot(0.0, 0.0, marker="^", ms=11, color=COLORS["base"], ls="none", zorder=2)
        return ax

    def _build_arm(self, ax: Any, dpi: float) -> list[Any]:
        """The animated artists of the arm: the tip's trail, the target, the links, joints and tip."""
        lw = 6.0 * dpi / 80.0
        anim: list[Any] = []
        if self.trail:
            (self._trail_line,) = ax.plot([], [], color=COLORS["tip"], lw=1.5, zorder=3, animated=True)
            anim.append(self._trail_line)
        if self._rd is not None:
            (self._target,) = ax.plot([], [], ls="none", marker="x", ms=7, mew=1.8, color=COLORS["target"],
                                      zorder=4, animated=True)
            anim.append(self._target)
        (self._links,) = ax.plot([], [], color=COLORS["link"], lw=lw, solid_capstyle="round",
                                 solid_joinstyle="round", zorder=5, animated=True)
        face = [COLORS["joint_face"]] * self.arm.n
        self._joints = ax.scatter(np.zeros(self.arm.n), np.zeros(self.arm.n), s=(lw * 1.6) ** 2, c=face,
                                  edgecolors=COLORS["link"], linewidths=1.2, zorder=6, animated=True)
        (self._tip,) = ax.plot([], [], ls="none", marker="o", ms=lw * 0.8, color=COLORS["tip"], zorder=7,
                               animated=True)
        anim += [self._links, self._joints, self._tip]
        return anim

    def _build_readout(self, ax: Any, dpi: float) -> None:
        """The frame size and the text readout (its lines for every frame and its pixel box)."""
        w, h = self._canvas.get_width_height()
        self.width, self.height = int(w), int(h)
        self._glyphs = GlyphText(8.0, dpi)
        bb = ax.get_window_extent()
        self._readout_xy = (int(bb.x0) + 5, int(self.height - bb.y1) + 5)
        self._lines = [self._readout(i) for i in range(self.n_frames)]
        self._n_chars = max(len(s) for lines in self._lines for s in lines)
        bw, bh = self._glyphs.size(self._n_chars, len(self._lines[0]))
        x, y = self._readout_xy
        #: Pixel box (x0, y0, x1, y1) of the text readout (row 0 at the top, end exclusive).
        self.readout_box = (x, y, min(x + bw, self.width), min(y + bh, self.height))

    def _build_gauge(self, fig: Figure, dpi: float) -> list[Any]:
        half, joints = self._band  # type: ignore[misc]
        g = fig.add_axes([0.13, 0.085, 0.83, 0.09])
        deg = np.degrees(self.q[:, list(joints)])
        lim = float(min(180.0, max(3.0 * np.degrees(half), 1.05 * float(np.max(np.abs(deg))))))
        g.set_xlim(-lim, lim)
        self._gauge_lim = 0.98 * lim  # angles beyond the gauge are shown at its edge
        g.set_ylim(-0.6, len(joints) - 0.4)
        g.axvspan(-np.degrees(half), np.degrees(half), color=COLORS["band_fill"], alpha=0.25, lw=0)
        g.set_yticks(range(len(joints)), [joint_label(j) for j in joints])
        g.tick_params(axis="y", length=0)
        g.set_xlabel(f"joint angle (deg), ±{np.degrees(half):g}° band", fontsize=7, labelpad=1)
        g.grid(False)
        for row in range(len(joints)):
            g.axhline(row, color=COLORS["workspace"], lw=1.0, zorder=1)
            (m,) = g.plot([], [], ls="none", marker="o", ms=7 * dpi / 80.0, mec=COLORS["link"], zorder=3,
                          animated=True)
            self._gauge_marks.append(m)
        self._gauge = g
        return list(self._gauge_marks)

    # -- frames ---------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        """Number of frames F."""
        return int(self.times.shape[0])

    def _update(self, i: int) -> None:
        p = self.poses[i]
        s = float(self.times[i])
        self._links.set_data(p[:, 0], p[:, 1])
        self._joints.set_offsets(p[:-1])
        self._tip.set_data([p[-1, 0]], [p[-1, 1]])
        if self.trail:
            n = int(np.searchsorted(self._trail_t, s, side="right"))
            xy = np.vstack([self._trail_xy[:n], p[-1:]])
            self._trail_line.set_data(xy[:, 0], xy[:, 1])
        if self._rd is not None:
            self._target.set_data([self._rd[i, 0]], [self._rd[i, 1]])
        if self._band is not None:
            half, joints = self._band
            face = [COLORS["joint_face"]] * self.arm.n
            for row, j in enumerate(joints):
                colour = COLORS["in_band"] if abs(self.q[i, j]) <= half else COLORS["out_band"]
                face[j] = colour
                shown = float(np.clip(np.degrees(self.q[i, j]), -self._gauge_lim, self._gauge_lim))
                self._gauge_marks[row].set_data([shown], [row])
                self._gauge_marks[row].set_markerfacecolor(colour)
            self._joints.set_facecolor(face)

    def _readout(self, i: int) -> list[str]:
        """The text lines of frame ``i``: time, task error, lower-task errors, band status."""
        stamp = f"t = {float(self.times[i]):.{self._decimals}f} s"
        if self.times[-1] == self.times[0]:
            stamp += f"  ({i + 1}/{self.n_frames})"
        lines = [stamp]
        if self._err is not None:
            lines.append(f"task error {self._err[i]:.2e} m")
        for label, e in self._levels:
            lines.append(f"{label}  e = {e[i]:+.2e} {self._level_unit}")
        if self._band is not None:
            half, joints = self._band
            state = ", ".join(f"{joint_label(j)} {'in' if abs(self.q[i, j]) <= half else 'OUT'}" for j in joints)
            lines.append(f"±{np.degrees(half):g}° band: {state}")
        return lines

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
        >>> arm = PlanarArm.default()
        >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
        >>> anim = ArmAnimator(res, fps=2, dpi=20)
        >>> bool((anim.render(0) != anim.render(2)).any())
        True
        """
        return self._draw(i)[:, :, :3].copy()

    def _draw(self, i: int) -> np.ndarray:
        """Draw frame ``i`` on the canvas and return the canvas's own RGBA buffer (H, W, 4) (no copy)."""
        if not 0 <= int(i) < self.n_frames:
            raise OutOfRangeError(f"frame {i} out of range: this animation has {self.n_frames} frames", key="i",
                                  value=i)
        self._update(int(i))
        self._canvas.restore_region(self._background)
        for a in self._animated:
            self._fig.draw_artist(a)
        rgba = np.asarray(self._canvas.buffer_rgba())
        x, y = self._readout_xy
        self._glyphs.draw(rgba[:, :, :3], self._lines[int(i)], x, y, n_chars=self._n_chars,
                          color=COLORS["text"], edge=COLORS["workspace"])
        return rgba

    def palette_indices(self, i: int) -> np.ndarray:
        """Frame ``i`` as :func:`gif_palette` indices, shape (height, width), uint8 (as ``quantize(render(i))``).

        Examples
        --------
        >>> arm = PlanarArm.default()
        >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
        >>> from peintre.viz.encode import quantize
        >>> anim = ArmAnimator(res, fps=2, dpi=20)
        >>> bool(np.array_equal(anim.palette_indices(1), quantize(anim.render(1))))
        True
        """
        return quantize_rgba(self._draw(i))

    def frames(self) -> Iterator[np.ndarray]:
        """All frames in order (RGB arrays, see :meth:`render`).

        Examples
        --------
        >>> arm = PlanarArm.default()
        >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
        >>> len(list(ArmAnimator(res, fps=2, dpi=20).frames()))
        3
        """
        for i in range(self.n_frames):
            yield self.render(i)

    def to_pixels(self, xy: Any) -> np.ndarray:
        """Pixel coordinates ``(column, row)`` (row 0 at the top) of plane points ``xy`` (m), shape (..., 2).

        Examples
        --------
        >>> arm = PlanarArm.default()
        >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
        >>> ArmAnimator(res, fps=1, dpi=20).to_pixels([0.0, 0.0]).shape
        (2,)
        """
        pts = np.asarray(xy, dtype=float)
        disp = self._ax.transData.transform(pts.reshape(-1, 2))
        out = np.stack([disp[:, 0], self.height - disp[:, 1]], axis=-1)
        return out.reshape(pts.shape)


def _stretch(lim: tuple[float, float], factor: float) -> tuple[float, float]:
    """Widen an interval about its centre by ``factor`` when ``factor > 1``."""
    if factor <= 1.0:
        return lim
    c, h = (lim[0] + lim[1]) / 2, (lim[1] - lim[0]) / 2 * factor
    return c - h, c + h


def animate(result: Result, path: str | os.PathLike[str], *, fps: float = 25.0, duration: float | None = None,
            dpi: float = 80.0, trail: bool = True, arm: PlanarArm | SpatialArm | None = None, size: float = 6.0,
            format: str | None = None) -> Path:
    """Write an animation of the arm drawing its path: a GIF or an MP4 (in 3-D for a spatial arm).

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
    arm : PlanarArm or SpatialArm, optional
        Default ``result.arm``. A :class:`~peintre.model_spatial.SpatialArm` is drawn in 3-D
        (:func:`peintre.viz.animation3d.animate3d`).
    size : float, optional
        Frame side (inches). Default 6.
    format : {"gif", "mp4"}, optional

    Returns
    -------
    Path
        The file written (atomically: through a temporary file and a rename).

    Notes
    -----
    ``F = round(duration * fps) + 1`` frames at ``linspace(t[0], t[-1], F)``; the joint angles of each
    frame are linearly interpolated between samples (:func:`peintre.viz.draw.frame_poses`), so a 10 s run
    at 25 fps gives 251 frames whose first and last poses are those of ``q[0]`` and ``q[-1]``.

    Examples
    --------
    >>> import tempfile
    >>> from PIL import Image
    >>> arm = PlanarArm.default()
    >>> res = Result(t=[0.0, 1.0], q=[[0.0] * 4, [0.3] * 4], qd=np.zeros((2, 4)), arm=arm)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = animate(res, Path(d) / "a.gif", fps=5, dpi=20)
    ...     Image.open(path).n_frames
    6
    """
    if isinstance(arm if arm is not None else result.arm, SpatialArm):  # a spatial run: in 3-D
        from .animation3d import animate3d

        return animate3d(result, path, fps=fps, duration=duration, dpi=dpi, trail=trail, arm=arm, size=size,
                         format=format)
    path = Path(path)
    fmt = (format or path.suffix.lstrip(".")).lower()
    if fmt not in ("gif", "mp4"):
        raise ConfigError(f"expected a .gif or .mp4 file (or format='gif'/'mp4'), got {str(path)!r}",
                          key="path", value=str(path))
    anim = ArmAnimator(result, arm=arm, fps=fps, duration=duration, dpi=dpi, size=size, trail=trail)
    if fmt == "gif":
        data = encode_indexed_gif((anim.palette_indices(i) for i in range(anim.n_frames)), fps)
        atomic_write_bytes(path, data)
    else:
        write_mp4((anim._draw(i) for i in range(anim.n_frames)), path, fps)
    return path
