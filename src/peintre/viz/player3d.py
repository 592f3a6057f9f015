"""The 3-D replay of spatial runs: their data as compact JSON for ``player3d.js``, and the HTML that holds it.

The 3-D player is the planar player (:mod:`peintre.viz.player`, ``player.js``) with another view: the same
controls, legend, ghosts and time-series plot, and instead of the plane a 3-D view that the reader orbits
(drag) and zooms (wheel), drawn by a small renderer of its own on a 2-D canvas (a perspective camera,
primitives in painter's order: links as shaded cylinders between consecutive joint origins, joints as
spheres with their axis, the tip, the desired and traced tip paths, a ground grid and the world axes);
docs/replay3d.md says why there is no WebGL library.

Each run is decimated to at most ``max_frames`` of its own samples (never interpolated: a frame is exactly
a sample of ``data.npz``) and carries, for every frame, the world positions of the base, of every joint
origin and of the tip (m, rounded to ``digits`` decimals) and every joint's axis in the world (unit
vectors, 2 decimals), the joint positions, the desired tip path and the key series for the plot.

The camera is shared by ``player3d.js`` and :func:`camera_matrices` (the tests hold the two together):
the eye orbits ``view["center"]`` at ``distance``, ``azimuth`` and ``elevation`` (z up), the projection
is OpenGL's perspective of vertical field of view ``fovy``, and a world point ``p`` is drawn at pixel
``((x_ndc + 1) W / 2, (1 - y_ndc) H / 2)`` with ``ndc = (P V [p, 1])[:3] / w``.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import io as pio
from ..errors import ConfigError
from ..kinematics import frame_pose
from ..model import PlanarArm
from ..model_spatial import Frame, SpatialArm
from ..results import Result
from .player import (
    DIGITS,
    LOG_FLOOR,
    MAX_FRAMES,
    PALETTE,
    _finite,
    _r,
    decimate_indices,
    key_series,
    to_json,
)

__all__ = ["CAPTION", "WIDTH", "HEIGHT", "is_spatial", "as_spatial", "chain_dict", "chain_from_dict",
           "chain_points", "run_payload", "part_payload", "load_run", "default_view", "camera_matrices",
           "project", "player_script", "player_block"]

#: The 3-D player's caption: how to read and drive it.
CAPTION = ("Every run in one 3-D view (drag to orbit, wheel to zoom, double-click to reset; dashed: the desired "
           "tip path; thin line: the traced path), the time cursor on the plot below; tick runs on and off, "
           "ghosts show earlier poses; with the player focused, space plays or pauses and the arrows step one "
           "frame.")
#: The 3-D view's canvas (pixels), as ``player.js`` makes it.
WIDTH, HEIGHT = 560, 420
#: The default camera: azimuth and elevation (rad), vertical field of view (rad).
AZIMUTH, ELEVATION, FOVY = math.radians(-55.0), math.radians(22.0), math.radians(40.0)
AXIS_DIGITS = 2


def is_spatial(arm: Any) -> bool:
    """True for a :class:`~peintre.model_spatial.SpatialArm` (the 3-D player's arms).

    Examples
    --------
    >>> is_spatial(SpatialArm.from_planar(PlanarArm.default())), is_spatial(PlanarArm.default())
    (True, False)
    """
    return isinstance(arm, SpatialArm)


def as_spatial(arm: PlanarArm | SpatialArm) -> SpatialArm:
    """``arm`` as a spatial chain (a planar arm is its chain in the plane z = 0)."""
    return arm if isinstance(arm, SpatialArm) else SpatialArm.from_planar(arm)


def chain_dict(arm: SpatialArm) -> dict[str, Any]:
    """The kinematic part of a spatial arm as plain JSON data (what the 3-D player needs to redraw it).

    Placements, axes, joint kinds, the base pose, names, tool frames and the tip; no masses.

    Examples
    --------
    >>> d = chain_dict(SpatialArm.from_planar(PlanarArm.from_bars([1.0], [1.0])))
    >>> sorted(d)[:4], d["tip"]
    (['axes', 'base', 'base_name', 'frames'], 'tip')
    """
    return {
        "placements": np.asarray(arm.placements).tolist(), "axes": np.asarray(arm.axes).tolist(),
        "prismatic": [bool(x) for x in arm.prismatic], "base": np.asarray(arm.base).tolist(),
        "joint_names": list(arm.joint_names), "link_names": list(arm.link_names),
        "frames": [{"name": f.name, "parent": int(f.parent), "placement": np.asarray(f.placement).tolist()}
                   for f in arm.frames],
        "tip": arm.tip, "base_name": arm.base_name, "name": arm.name, "source": arm.source,
    }


def chain_from_dict(d: Mapping[str, Any]) -> SpatialArm:
    """The spatial arm of a :func:`chain_dict`: the same kinematics (frame poses to 1e-15), unit dummy bodies.

    Examples
    --------
    >>> arm = SpatialArm.from_planar(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
    >>> back = chain_from_dict(chain_dict(arm))
    >>> bool(np.allclose(frame_pose(back, [0.3, 0.2]), frame_pose(arm, [0.3, 0.2])))
    True
    """
    n = len(d["placements"])
    return SpatialArm(
        placements=np.asarray(d["placements"], float), axes=np.asarray(d["axes"], float),
        prismatic=np.asarray(d["prismatic"], bool), masses=np.ones(n), coms=np.zeros((n, 3)),
        inertias=np.tile(np.eye(3) * 1e-3, (n, 1, 1)), joint_names=tuple(d["joint_names"]),
        link_names=tuple(d["link_names"]), base=np.asarray(d["base"], float),
        frames=tuple(Frame(f["name"], int(f["parent"]), np.asarray(f["placement"], float)) for f in d["frames"]),
        tip=str(d["tip"]), base_name=str(d.get("base_name", "base")), name=str(d.get("name", "arm")),
        source=str(d.get("source", "")))


def chain_points(arm: SpatialArm, q: Any) -> tuple[np.ndarray, np.ndarray]:
    """World positions of the base, every joint origin and the tip, and every joint's axis in the world.

    Parameters
    ----------
    arm : SpatialArm
    q : array_like, shape (K, N)
        Joint positions (rad, or m for a prismatic joint).

    Returns
    -------
    points : ndarray, shape (K, N + 2, 3)
        Base origin, joint origins 1 .. N, tip (``arm.tip``) (m).
    axes : ndarray, shape (K, N, 3)
        Joint axes (unit vectors, world).

    Examples
    --------
    >>> arm = SpatialArm.from_planar(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
    >>> pts, ax = chain_points(arm, [[0.0, 0.0]])
    >>> pts[0].round(12).tolist(), ax[0, 1].tolist()
    ([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 0.0, 0.0]], [0.0, 0.0, 1.0])
    """
    q = np.asarray(q, dtype=float).reshape(-1, arm.n)
    k = q.shape[0]
    pts = np.empty((k, arm.n + 2, 3))
    axes = np.empty((k, arm.n, 3))
    pts[:, 0] = np.asarray(arm.base)[:3, 3]
    for i, name in enumerate(arm.link_names):
        T = frame_pose(arm, q, name).reshape(k, 4, 4)  # body i's frame: joint i's frame after its motion
        pts[:, i + 1] = T[:, :3, 3]
        axes[:, i] = T[:, :3, :3] @ np.asarray(arm.axes[i])
    pts[:, -1] = frame_pose(arm, q).reshape(k, 4, 4)[:, :3, 3]
    return pts, axes


def _arm_of(result: Result, arm: PlanarArm | SpatialArm | None) -> SpatialArm:
    a = arm if arm is not None else result.arm
    if a is None and isinstance(result.meta.get("chain"), Mapping):
        a = chain_from_dict(result.meta["chain"])
    if a is None:
        raise ConfigError("this Result carries no arm: give arm=SpatialArm(...)", key="arm")
    a = as_spatial(a)
    if a.n != result.n_joints:
        raise ConfigError(f"the arm has {a.n} joints but result.q has {result.n_joints} columns", key="arm",
                          value=a.name)
    return a


def run_payload(run_id: str, result: Result, part: str, *, arm: PlanarArm | SpatialArm | None = None,
                max_frames: int = MAX_FRAMES, digits: int = DIGITS) -> dict[str, Any]:
    """The JSON-ready data of one spatial run for ``player3d.js`` (no colour yet).

    Parameters
    ----------
    run_id : str
        The run's name in the legend.
    result : Result
        The run; its arm is ``arm``, else ``result.arm``, else ``result.meta["chain"]`` (a :func:`chain_dict`).
        A planar arm is drawn in the plane z = 0.
    part : str
        The study part (it chooses the key series, :func:`peintre.viz.player.key_series`).
    arm : SpatialArm or PlanarArm, optional
    max_frames : int, optional
        At most this many frames: samples spread evenly over the run, never interpolated.
    digits : int, optional
        Decimals of the positions (m) and joint values.

    Returns
    -------
    dict
        ``id``; ``t`` (F,) (s); ``q`` (F, N); ``pts`` (F, 3 (N + 2)): base, joint origins, tip, flattened
        (m); ``axes`` (F, 3 N): joint axes (world, unit); ``desired`` (D, 3) or None: the desired tip path
        (m); ``y`` (F,): the key series, with ``plot_label`` and ``log``; ``n_joints``.

    Examples
    --------
    >>> arm = SpatialArm.from_planar(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
    >>> r = Result(t=[0.0, 1.0], q=[[0.0, 0.0], [0.5, 0.1]], qd=[[0.5, 0.1]] * 2, arm=arm)
    >>> p = run_payload("a", r, "")
    >>> len(p["pts"]), len(p["pts"][0]), p["pts"][0][-3:]
    (2, 12, [1.5, 0.0, 0.0])
    """
    sp = _arm_of(result, arm)
    idx = decimate_indices(result.n_samples, max_frames)
    q = result.q[idx]
    pts, axes = chain_points(sp, _finite(q, 0.0))
    desired = None
    if "r_d" in result and np.ndim(result["r_d"]) == 2 and np.shape(result["r_d"])[1] >= 2:
        rd = np.asarray(result["r_d"])[idx]
        desired = rd[:, :3] if rd.shape[1] >= 3 else np.column_stack([rd[:, :2], np.zeros(len(rd))])
    elif "q_d" in result:
        desired = frame_pose(sp, _finite(np.asarray(result["q_d"])[idx], 0.0)).reshape(len(idx), 4, 4)[:, :3, 3]
    ser = key_series(result, part)
    vals = ser.values[idx]
    vals = np.maximum(np.abs(_finite(vals, LOG_FLOOR)), LOG_FLOOR) if ser.log else _finite(vals, 0.0)
    return {
        "id": run_id,
        "t": _r(result.t[idx], 6),
        "pts": _r(_finite(pts.reshape(len(idx), -1), 0.0), digits),
        "axes": _r(_finite(axes.reshape(len(idx), -1), 0.0), AXIS_DIGITS),
        "q": _r(_finite(q, 0.0), digits),
        "desired": None if desired is None else _r(_finite(desired, 0.0), digits),
        "y": [float(f"{v:.4g}") for v in vals],
        "plot_label": f"{ser.label} ({ser.unit})",
        "log": ser.log,
        "n_joints": int(sp.n),
        "dim": 3,
    }


def default_view(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The camera that fits every run: the bounding sphere of all drawn points, seen whole at ``FOVY``.

    Returns
    -------
    dict
        ``center`` (3,) and ``radius`` (m) of the sphere, ``distance`` (m), ``azimuth``, ``elevation``,
        ``fovy`` (rad), ``ground`` (m, the height of the grid: 0, or lower if the arm goes below) and
        ``link_radius`` (m, the drawn links' radius).

    Examples
    --------
    >>> v = default_view([{"pts": [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]], "desired": None}])
    >>> v["center"], v["radius"]
    ([0.0, 0.0, 0.5], 0.5)
    """
    chunks = []
    for r in runs:
        chunks.append(np.asarray(r["pts"], float).reshape(-1, 3))
        if r.get("desired"):
            chunks.append(np.asarray(r["desired"], float).reshape(-1, 3))
    p = np.vstack(chunks) if chunks else np.zeros((1, 3))
    p = np.vstack([p, np.zeros((1, 3))])  # the world origin: its axes are drawn
    lo, hi = p.min(axis=0), p.max(axis=0)
    c = (lo + hi) / 2
    radius = max(float(np.max(np.linalg.norm(p - c, axis=1))), 1e-3)
    return {"center": _r(c, 4), "radius": round(radius, 4),
            "distance": round(1.08 * radius / math.sin(FOVY / 2), 4), "azimuth": round(AZIMUTH, 6),
            "elevation": round(ELEVATION, 6), "fovy": round(FOVY, 6), "ground": round(min(0.0, float(lo[2])), 4),
            "link_radius": round(0.035 * radius, 4)}


def part_payload(part: str, title: str, runs: Sequence[dict[str, Any] | None]) -> dict[str, Any] | None:
    """The 3-D player data of one part from its runs' data (``None`` entries skipped), each run in its colour."""
    runs = [{**r, "color": PALETTE[i % len(PALETTE)]} for i, r in enumerate(x for x in runs if x is not None)]
    if not runs:
        return None
    return {"part": part, "title": title, "runs": runs, "view": default_view(runs), "dim": 3,
            "plot_label": runs[0]["plot_label"], "log": runs[0]["log"], "duration": max(r["t"][-1] for r in runs),
            "width": WIDTH, "height": HEIGHT}


def load_run(path: str | Path, run_id: str, part: str, chain: str = "") -> tuple[tuple[float, ...],
                                                                                 dict[str, Any] | None]:
    """A run's start ``q(0)`` (rounded to 1e-4 rad) and its 3-D player data, from its ``data.npz``.

    The arm: the one saved with the run (spatial, or planar drawn in z = 0), else ``meta["chain"]``, else
    ``chain`` (the study's arm as :func:`to_json` of a :func:`chain_dict`, when it has as many joints).
    """
    result = pio.load_result(path)
    if result.n_samples < 1:
        return (), None
    start = tuple(float(x) for x in np.round(result.q[0], 4))
    arm: SpatialArm | PlanarArm | None = result.arm
    if arm is None and chain and "chain" not in result.meta:
        import json

        study_arm = chain_from_dict(json.loads(chain))
        arm = study_arm if study_arm.n == result.n_joints else None
    if arm is None and "chain" not in result.meta:
        return start, None
    return start, run_payload(run_id, result, part, arm=arm)


def camera_matrices(view: Mapping[str, Any], width: int = WIDTH, height: int = HEIGHT, *,
                    azimuth: float | None = None, elevation: float | None = None,
                    distance: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The view and projection matrices of the 3-D player's camera (as ``player3d.js`` computes them).

    Parameters
    ----------
    view : mapping
        A :func:`default_view` (``center``, ``distance``, ``azimuth``, ``elevation``, ``fovy``).
    width, height : int, optional
        The canvas (pixels).
    azimuth, elevation, distance : float, optional
        Overrides of the view's (rad, rad, m), e.g. after an orbit.

    Returns
    -------
    V, P : ndarray, shape (4, 4)
        World to camera (looking down -z, y up on screen), and camera to clip space.

    Examples
    --------
    >>> v = default_view([{"pts": [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]], "desired": None}])
    >>> V, P = camera_matrices(v)
    >>> (V @ [0.0, 0.0, 0.5, 1.0])[:3].round(9).tolist() == [0.0, 0.0, -v["distance"]]
    True
    """
    az = float(view["azimuth"] if azimuth is None else azimuth)
    el = float(view["elevation"] if elevation is None else elevation)
    d = float(view["distance"] if distance is None else distance)
    c = np.asarray(view["center"], float)
    eye = c + d * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    f = (c - eye) / np.linalg.norm(c - eye)
    s = np.cross(f, [0.0, 0.0, 1.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    V = np.eye(4)
    V[0, :3], V[1, :3], V[2, :3] = s, u, -f
    V[:3, 3] = -V[:3, :3] @ eye
    near, far = _clip_planes(d, float(view.get("radius", d)))
    g = 1.0 / math.tan(float(view["fovy"]) / 2)
    P = np.zeros((4, 4))
    P[0, 0], P[1, 1] = g * height / width, g
    P[2, 2], P[2, 3], P[3, 2] = (far + near) / (near - far), 2 * far * near / (near - far), -1.0
    return V, P


def _clip_planes(distance: float, radius: float) -> tuple[float, float]:
    return 0.01 * distance, distance + 20.0 * radius


def project(points: Any, V: np.ndarray, P: np.ndarray, width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """Pixel coordinates ``(column, row)`` (row 0 at the top) of world points, shape (..., 3) -> (..., 2).

    Examples
    --------
    >>> v = default_view([{"pts": [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]], "desired": None}])
    >>> project([0.0, 0.0, 0.5], *camera_matrices(v)).round(9).tolist()
    [280.0, 210.0]
    """
    p = np.asarray(points, float)
    h = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)
    clip = h @ (P @ V).T
    ndc = clip[..., :2] / clip[..., 3:4]
    return np.stack([(ndc[..., 0] + 1) * width / 2, (1 - ndc[..., 1]) * height / 2], axis=-1)


def player_script() -> str:
    """The 3-D player's JavaScript (``player3d.js``); it runs after ``player.js``, whose Player it extends."""
    return (resources.files("peintre.viz") / "player3d.js").read_text(encoding="utf-8")


def player_block(pid: str, data: dict[str, Any], caption: str = CAPTION) -> str:
    """The HTML of one 3-D player: its element ``pid`` with a caption, and its data for ``player3d.js``.

    Examples
    --------
    >>> block = player_block("p1", {"runs": []}, "a <caption>")
    >>> "class='peintre-player3d-data'" in block and "a &lt;caption&gt;" in block
    True
    """
    pid = html.escape(pid)
    return (f"<div class='player peintre-player peintre-player3d' id='{pid}'><p class='pp-caption'>"
            f"{html.escape(caption)}</p><p class='pp-nojs'>The replay needs JavaScript: in a notebook, trust it "
            "(or run its cells again) to see the player.</p></div>"
            f"<script type='application/json' class='peintre-player3d-data' data-target='{pid}'>{to_json(data)}"
            "</script>")
