"""What a figure or a frame shows of a Result: frame times, arm poses, tip paths, bands, view limits.

Pure numpy on top of :mod:`peintre.kinematics` (nothing here draws on screen by itself except
:func:`draw_arm`, which adds artists to a given matplotlib ``Axes``).

Frame sampling (used by :mod:`peintre.viz.animation`): an animation of playback length ``D`` seconds at
``fps`` frames per second has ``F = round(D * fps) + 1`` frames at the times
``linspace(t[0], t[-1], F)`` of the result (``D`` defaults to ``t[-1] - t[0]``, i.e. real time), and the
joint angles of each frame are linearly interpolated in time, joint by joint, between the two nearest
samples of ``result.q`` (so the first and last frames are exactly ``q[0]`` and ``q[-1]``).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from .._validate import real_number
from ..errors import ArgumentTypeError, ConfigError, ShapeError
from ..kinematics import forward_kinematics, joint_positions
from ..model import PlanarArm
from ..results import Result
from .style import COLORS

__all__ = [
    "resolve_arm",
    "frame_count",
    "frame_times",
    "interpolate_rows",
    "frame_poses",
    "tip_path",
    "band_of",
    "in_band",
    "view_limits",
    "decimate",
    "draw_arm",
    "task_error_series",
    "lower_task_keys",
    "lower_task_label",
]

_LEVEL_RE = re.compile(r"^level(\d+)_error$")


def resolve_arm(result: Result, arm: PlanarArm | None = None) -> PlanarArm:
    """The arm to draw: ``arm`` if given, else ``result.arm``; its joint count must match ``result.q``.

    Parameters
    ----------
    result : Result
    arm : PlanarArm, optional

    Returns
    -------
    PlanarArm

    Examples
    --------
    >>> r = Result(t=[0.0], q=[[0.0] * 4], qd=[[0.0] * 4], arm=PlanarArm.default())
    >>> resolve_arm(r).n
    4
    """
    a = arm if arm is not None else result.arm
    if a is None:
        raise ConfigError(
            "this Result carries no arm (result.arm is None): pass arm=PlanarArm(...) to draw it", key="arm"
        )
    if not isinstance(a, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(a).__name__}", key="arm", value=a)
    if a.n != result.n_joints:
        raise ConfigError(
            f"the arm has {a.n} joints but result.q has {result.n_joints} columns", key="arm", value=a.name
        )
    return a


def frame_count(duration: float, fps: float) -> int:
    """Number of frames of an animation: ``round(duration * fps) + 1`` (both ends included).

    Parameters
    ----------
    duration : float
        Playback length (s), >= 0.
    fps : float
        Frames per second, > 0.

    Examples
    --------
    >>> frame_count(10.0, 25)
    251
    """
    d, f = real_number(duration, "duration"), real_number(fps, "fps")  # "25" is no frame rate
    if not (np.isfinite(f) and f > 0):
        raise ConfigError(f"expected a positive frame rate, got {fps!r}", key="fps", value=fps)
    if not (np.isfinite(d) and d >= 0):
        raise ConfigError(f"expected a non-negative duration in s, got {duration!r}", key="duration", value=duration)
    return int(round(d * f)) + 1


def _check_time(result: Result) -> np.ndarray:
    t = result.t
    if t.ndim != 1 or t.size == 0:
        raise ShapeError(f"Result.t: expected a non-empty (K,) time vector, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ShapeError("Result.t: holds a non-finite time")
    if t.size > 1 and np.any(np.diff(t) < 0):
        k = int(np.argmax(np.diff(t) < 0))
        raise ShapeError(f"Result.t: expected non-decreasing times, got t[{k}] = {t[k]} > t[{k + 1}] = {t[k + 1]}")
    return t


def frame_times(result: Result, *, fps: float = 25.0, duration: float | None = None) -> np.ndarray:
    """Times (in the result's clock) of the frames of an animation of ``result``.

    Parameters
    ----------
    result : Result
    fps : float, optional
        Playback frames per second. Default 25.
    duration : float, optional
        Playback length (s). Default: the run's own length ``t[-1] - t[0]`` (real time).

    Returns
    -------
    ndarray, shape (F,)
        ``linspace(t[0], t[-1], F)`` (s), ``F = round(duration * fps) + 1``.

    Notes
    -----
    The run is mapped linearly onto the playback: frame k shows the state at
    ``t[0] + k (t[-1] - t[0]) / (F - 1)``. A run of one sample (or of zero length) gives ``F`` frames
    of that one state.

    Examples
    --------
    >>> r = Result(t=np.linspace(0.0, 10.0, 1001), q=np.zeros((1001, 1)), qd=np.zeros((1001, 1)))
    >>> frame_times(r).shape
    (251,)
    >>> frame_times(r, fps=2, duration=1.0).tolist()
    [0.0, 5.0, 10.0]
    """
    t = _check_time(result)
    span = float(t[-1] - t[0])
    n = frame_count(span if duration is None else duration, fps)
    if n == 1:
        return t[:1].copy()
    return np.linspace(t[0], t[-1], n)


def interpolate_rows(t: np.ndarray, y: np.ndarray, times: Any) -> np.ndarray:
    """Linear interpolation in time of every column of ``y`` (the frame sampling rule).

    Parameters
    ----------
    t : ndarray, shape (K,)
        Non-decreasing sample times (s).
    y : ndarray, shape (K, ...)
        Samples.
    times : array_like, shape (F,)
        Query times (s) within ``[t[0], t[-1]]``.

    Returns
    -------
    ndarray, shape (F, ...)

    Notes
    -----
    ``y(s) = y_k + (s - t_k) (y_{k+1} - y_k) / (t_{k+1} - t_k)`` for ``t_k <= s <= t_{k+1}``; exact at the
    samples (``numpy.interp`` per column).

    Examples
    --------
    >>> interpolate_rows(np.array([0.0, 1.0]), np.array([[0.0], [2.0]]), [0.25, 1.0]).tolist()
    [[0.5], [2.0]]
    """
    s = np.asarray(times, dtype=float).reshape(-1)
    if not np.all(np.isfinite(s)):
        raise ShapeError("times: holds a non-finite value")
    tol = 1e-9 * max(1.0, float(np.max(np.abs(t))))
    if s.size and (s.min() < t[0] - tol or s.max() > t[-1] + tol):
        raise ShapeError(
            f"times: expected values within the run [{t[0]:g}, {t[-1]:g}] s, got [{s.min():g}, {s.max():g}]"
        )
    flat = y.reshape(y.shape[0], -1)
    out = np.empty((s.size, flat.shape[1]))
    for j in range(flat.shape[1]):
        out[:, j] = np.interp(s, t, flat[:, j])
    return out.reshape((s.size,) + y.shape[1:])


def frame_poses(result: Result, times: Any, *, arm: PlanarArm | None = None) -> np.ndarray:
    """The arm pose drawn at each frame time: positions of the base, the joints and the tip.

    Parameters
    ----------
    result : Result
    times : array_like, shape (F,)
        Frame times (s), e.g. from :func:`frame_times`.
    arm : PlanarArm, optional
        Default ``result.arm``.

    Returns
    -------
    ndarray, shape (F, N + 1, 2)
        ``joint_positions(arm, q(times))`` (m), ``q`` interpolated as in :func:`interpolate_rows`.

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> r = Result(t=[0.0, 1.0], q=np.zeros((2, 4)), qd=np.zeros((2, 4)), arm=arm)
    >>> frame_poses(r, [0.0, 1.0])[:, -1].tolist()
    [[2.0, 0.0], [2.0, 0.0]]
    """
    a = resolve_arm(result, arm)
    t = _check_time(result)
    q = interpolate_rows(t, result.q, times)
    return joint_positions(a, q)


def tip_path(result: Result, arm: PlanarArm | None = None) -> np.ndarray | None:
    """The tip path (K, 2) in m: ``series["r"]`` when present, else ``f(q)`` when an arm is known.

    Examples
    --------
    >>> tip_path(Result(t=[0.0], q=[[0.0]], qd=[[0.0]])) is None
    True
    """
    if "r" in result.series and result.series["r"].ndim == 2 and result.series["r"].shape[1] >= 2:
        return result.series["r"][:, :2]
    a = arm if arm is not None else result.arm
    if a is None or a.n != result.n_joints:
        return None
    return forward_kinematics(a, result.q)


def band_of(result: Result) -> tuple[float, tuple[int, ...]] | None:
    """The joint band of the lower tasks: ``(half width in rad, joint indices)`` from the metadata.

    Reads ``meta["band_deg"]`` (half width, degrees) and ``meta["band_joints"]`` (0-based indices);
    ``None`` when either is absent. The band is centred on 0.

    Examples
    --------
    >>> r = Result(t=[0.0], q=[[0.0] * 4], qd=[[0.0] * 4], meta={"band_deg": 10.0, "band_joints": [0, 3]})
    >>> half, joints = band_of(r)
    >>> round(half, 6), joints
    (0.174533, (0, 3))
    """
    meta = result.meta
    if meta.get("band_deg") is None or meta.get("band_joints") is None:
        return None
    try:
        half = float(np.radians(float(meta["band_deg"])))
        joints = tuple(int(j) for j in np.atleast_1d(meta["band_joints"]))
    except (TypeError, ValueError) as exc:
        raise ConfigError(
            f"expected a number and a list of joint indices, got {meta['band_deg']!r}, {meta['band_joints']!r}",
            key="meta.band_deg/band_joints",
        ) from exc
    bad = [j for j in joints if not 0 <= j < result.n_joints]
    if bad or not (np.isfinite(half) and half > 0):
        raise ConfigError(
            f"expected band_deg > 0 and 0-based joints below {result.n_joints}, got {meta['band_deg']!r}, "
            f"{list(joints)}",
            key="meta.band_joints",
        )
    return half, joints


def in_band(q: Any, half: float) -> np.ndarray:
    """Whether each angle lies inside the band ``|q| <= half`` (rad).

    Examples
    --------
    >>> in_band([0.1, -0.2], 0.15).tolist()
    [True, False]
    """
    return np.abs(np.asarray(q, dtype=float)) <= half


def view_limits(*point_sets: Any, margin: float = 0.08, min_span: float = 0.2) -> tuple[tuple, tuple]:
    """Square x-y limits that hold every point of every set, with a margin.

    Parameters
    ----------
    *point_sets : array_like, shape (..., 2)
        Points (m); ``None`` entries are skipped.
    margin : float, optional
        Fraction of the span added on each side.
    min_span : float, optional
        Smallest span (m) of the view.

    Returns
    -------
    (xmin, xmax), (ymin, ymax)

    Examples
    --------
    >>> view_limits([[0.0, 0.0], [1.0, 0.5]], margin=0.0)
    ((0.0, 1.0), (-0.25, 0.75))
    """
    pts = [np.asarray(p, dtype=float).reshape(-1, 2) for p in point_sets if p is not None]
    pts = [p[np.all(np.isfinite(p), axis=1)] for p in pts]
    allp = np.concatenate(pts) if pts else np.zeros((0, 2))
    if allp.size == 0:
        allp = np.zeros((1, 2))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    span = max(float(np.max(hi - lo)), min_span) * (1 + 2 * margin)
    h = span / 2
    return (float(centre[0] - h), float(centre[0] + h)), (float(centre[1] - h), float(centre[1] + h))


def decimate(n: int, max_points: int) -> np.ndarray:
    """Indices of at most ``max_points`` evenly spread samples out of ``n``, always keeping the last.

    Examples
    --------
    >>> decimate(10, 4).tolist()
    [0, 3, 6, 9]
    """
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max(int(max_points), 2))).astype(int))


def draw_arm(ax: Any, arm: PlanarArm, q: Any, *, alpha: float = 1.0, linewidth: float = 4.0,
             zorder: float = 3.0, label: str | None = None) -> list[Any]:
    """Draw the arm at one pose on ``ax``: links as thick lines, joints as circles, the base.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    arm : PlanarArm
    q : array_like, shape (N,)
        Joint angles (rad).
    alpha, linewidth, zorder : float, optional
        Opacity, link width (points) and drawing order.
    label : str, optional
        Legend label of the links.

    Returns
    -------
    list of matplotlib artists
        The links (Line2D) and the joints (Line2D of markers).

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().add_subplot()
    >>> links, joints = draw_arm(ax, PlanarArm.default(), [0.0, 0.5, 0.5, 0.5])
    >>> links.get_xydata().shape
    (5, 2)
    """
    p = joint_positions(arm, q)
    (links,) = ax.plot(p[:, 0], p[:, 1], color=COLORS["link"], lw=linewidth, alpha=alpha,
                       solid_capstyle="round", solid_joinstyle="round", zorder=zorder, label=label)
    (joints,) = ax.plot(p[:-1, 0], p[:-1, 1], ls="none", marker="o", ms=linewidth * 1.3,
                        mfc=COLORS["joint_face"], mec=COLORS["link"], mew=1.0, alpha=alpha, zorder=zorder + 0.1)
    return [links, joints]


def task_error_series(result: Result) -> np.ndarray | None:
    """The task error (K,) in m: ``series["task_error"]``, else ``||r_d - r||``, else ``None``.

    Examples
    --------
    >>> res = Result(t=[0.0], q=[[0.0]], qd=[[0.0]], series={"r": [[0.0, 0.0]], "r_d": [[3.0, 4.0]]})
    >>> task_error_series(res).tolist()
    [5.0]
    """
    ser = result.series
    if "task_error" in ser:
        return ser["task_error"].reshape(result.n_samples, -1)[:, 0]
    if "r" in ser and "r_d" in ser and ser["r"].shape == ser["r_d"].shape and ser["r"].ndim == 2:
        return np.linalg.norm(ser["r_d"][:, :2] - ser["r"][:, :2], axis=-1)
    return None


def lower_task_keys(result: Result) -> list[str]:
    """Names of the lower-task error series (``level2_error``, ``level3_error``, ...), by level.

    Examples
    --------
    >>> res = Result(t=[0.0], q=[[0.0]], qd=[[0.0]], series={"level3_error": [0.0], "level2_error": [0.0]})
    >>> lower_task_keys(res)
    ['level2_error', 'level3_error']
    """
    keys = [(int(m.group(1)), k) for k in result.series if (m := _LEVEL_RE.match(k))]
    return [k for _, k in sorted(keys)]


def lower_task_label(result: Result, key: str) -> str:
    """Label of a lower-task series: ``"level 2"``, or ``"level 2: <meta['level_labels'][0]>"``.

    Examples
    --------
    >>> res = Result(t=[0.0], q=[[0.0]], qd=[[0.0]], meta={"level_labels": ["q4 = pi/2"]})
    >>> lower_task_label(res, "level2_error")
    'level 2: q4 = pi/2'
    """
    m = _LEVEL_RE.match(key)
    if m is None:
        raise ConfigError(f"expected a key like 'level2_error', got {key!r}", key="series", value=key)
    level = int(m.group(1))
    labels = result.meta.get("level_labels")
    if labels is not None and 0 <= level - 2 < len(labels):
        return f"level {level}: {labels[level - 2]}"
    return f"level {level}"
