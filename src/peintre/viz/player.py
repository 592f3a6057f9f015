"""The interactive replay: the runs' data as compact JSON for ``player.js``, and the HTML that holds both.

One player, two hosts: the study report (one player per part) and a notebook cell
(:func:`peintre.viz.replay`) embed the same :func:`player_block`, :func:`player_css` and
:func:`player_script`, so what a notebook shows is what the report shows.

Each run is decimated to at most ``max_frames`` of its own samples (never interpolated, so a frame is
exactly a sample of ``data.npz``), rounded to ``digits`` decimals, and carries the joint positions of
every frame (the arm drawn as a polyline, base included), the joint angles, the desired path and one key
time series for the plot under the canvas.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import io as pio
from ..kinematics import forward_kinematics, joint_positions
from ..model import PlanarArm
from ..results import Result

__all__ = ["PlotSeries", "key_series", "decimate_indices", "run_payload", "load_run", "part_payload", "player_script",
           "player_css", "player_block", "to_json", "MAX_FRAMES", "DIGITS"]

MAX_FRAMES = 400
DIGITS = 4
#: Values below this are drawn at this height on a log-scale plot (a zero error has no logarithm).
LOG_FLOOR = 1e-16
#: The player's caption: how to read and drive it.
CAPTION = ("Every run on one canvas (dashed: the desired path; thin line: the traced path), the time cursor on the "
           "plot below; tick runs on and off, ghosts show earlier poses; with the player focused, space plays or "
           "pauses and the arrows step one frame.")
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#7f7f7f")


@dataclass(frozen=True)
class PlotSeries:
    """The time series drawn under the arm: values (K,), its label, unit and whether the axis is log."""

    values: np.ndarray
    label: str
    unit: str
    log: bool


def key_series(result: Result, part: str) -> PlotSeries:
    """The one series that tells a run of ``part`` apart: task error, joint error, or the tip height (y, or z in 3-D).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.1]], qd=[[0.0], [0.0]], series={"q_d": [[0.0], [0.0]]})
    >>> s = key_series(r, "regulation")
    >>> s.label, s.values.tolist()
    ('joint error max_i |q_d,i − q_i|', [0.0, 0.1])
    """
    if "task_error" in result and part not in ("regulation", "tracking"):
        return PlotSeries(np.asarray(result["task_error"], float), "tip error ||r_d − f(q)||", "m", True)
    if "q_d" in result:
        e = np.max(np.abs(np.asarray(result["q_d"]) - result.q), axis=-1)
        return PlotSeries(e, "joint error max_i |q_d,i − q_i|", "rad", True)
    if "r" in result:
        r = np.asarray(result["r"]).reshape(result.n_samples, -1)
        if r.shape[1] >= 3 and not isinstance(result.arm, PlanarArm):  # a spatial tip: its height is z
            return PlotSeries(r[:, 2], "tip height z", "m", False)
        return PlotSeries(r[:, 1], "tip height y", "m", False)
    return PlotSeries(result.q[:, 0], "q1", "rad", False)


def decimate_indices(n: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """At most ``max_frames`` sample indices spread evenly over ``0 .. n-1``, first and last included.

    Examples
    --------
    >>> decimate_indices(10, 4).tolist()
    [0, 3, 6, 9]
    >>> decimate_indices(3, 400).tolist()
    [0, 1, 2]
    """
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(int))


def _r(a: Any, digits: int = DIGITS) -> list:
    return np.round(np.asarray(a, dtype=float), digits).tolist()


def _finite(a: np.ndarray, fill: float) -> np.ndarray:
    return np.where(np.isfinite(a), a, fill)


def run_payload(run_id: str, result: Result, part: str, *, max_frames: int = MAX_FRAMES,
                digits: int = DIGITS) -> dict[str, Any]:
    """The JSON-ready data of one run: frame times, joint points, q, desired path, key series (no colour yet)."""
    arm = result.arm
    idx = decimate_indices(result.n_samples, max_frames)
    q = result.q[idx]
    pts = joint_positions(arm, q)  # (F, N+1, 2)
    desired = None
    if "r_d" in result:
        desired = np.asarray(result["r_d"])[idx, :2]
    elif "q_d" in result:
        desired = forward_kinematics(arm, np.asarray(result["q_d"])[idx])
    ser = key_series(result, part)
    vals = ser.values[idx]
    vals = np.maximum(np.abs(_finite(vals, LOG_FLOOR)), LOG_FLOOR) if ser.log else _finite(vals, 0.0)
    return {
        "id": run_id,
        "t": _r(result.t[idx], 6),
        "pts": _r(_finite(pts.reshape(len(idx), -1), 0.0), digits),
        "q": _r(_finite(q, 0.0), digits),
        "desired": None if desired is None else _r(_finite(desired, 0.0), digits),
        "y": [float(f"{v:.4g}") for v in vals],
        "plot_label": f"{ser.label} ({ser.unit})",
        "log": ser.log,
    }


def _view(runs: Sequence[dict[str, Any]]) -> list[float]:
    xs: list[float] = []
    ys: list[float] = []
    for r in runs:
        p = np.asarray(r["pts"]).reshape(-1, 2)
        xs += [float(p[:, 0].min()), float(p[:, 0].max())]
        ys += [float(p[:, 1].min()), float(p[:, 1].max())]
        if r["desired"]:
            d = np.asarray(r["desired"])
            xs += [float(d[:, 0].min()), float(d[:, 0].max())]
            ys += [float(d[:, 1].min()), float(d[:, 1].max())]
    if not xs:
        return [-1.0, 1.0, -1.0, 1.0]
    return [min(xs), max(xs), min(ys), max(ys)]


def load_run(path: str | Path, run_id: str, part: str) -> tuple[tuple[float, ...], dict[str, Any] | None]:
    """A run's start ``q(0)`` (rounded to 1e-4 rad) and its player data, from its ``data.npz`` (None without a
    planar arm: a spatial run is :func:`peintre.viz.player3d.load_run`'s)."""
    result = pio.load_result(path)
    if result.n_samples < 1:
        return (), None
    start = tuple(float(x) for x in np.round(result.q[0], 4))
    return start, (run_payload(run_id, result, part) if isinstance(result.arm, PlanarArm) else None)


def part_payload(part: str, title: str, runs: Sequence[dict[str, Any] | None]) -> dict[str, Any] | None:
    """The player data of one part from its runs' data (``None`` entries skipped), each run in its colour."""
    runs = [{**r, "color": PALETTE[i % len(PALETTE)]} for i, r in enumerate(x for x in runs if x is not None)]
    if not runs:
        return None
    return {"part": part, "title": title, "runs": runs, "view": _view(runs), "plot_label": runs[0]["plot_label"],
            "log": runs[0]["log"], "duration": max(r["t"][-1] for r in runs)}


def to_json(payload: Any) -> str:
    """Compact JSON safe inside a ``<script>`` element (no ``</`` sequence).

    Examples
    --------
    >>> to_json({"a": "</script>"})
    '{"a":"<\\\\/script>"}'
    """
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/")


def player_script() -> str:
    """The player's JavaScript (``player.js`` beside this module), inlinable as is (it holds no ``</``)."""
    return (resources.files("peintre.viz") / "player.js").read_text(encoding="utf-8")


#: The player's style, every rule under ``.peintre-player`` so that a notebook's own style is left alone.
_PLAYER_CSS = """.peintre-player{border:1px solid #d8dde6;padding:.5em;margin:.8em 0;background:#fff;color:#1d2430;
max-width:600px}.peintre-player .pp-bar{display:flex;gap:.5em;align-items:center;flex-wrap:wrap}
.peintre-player .pp-slider{flex:1;min-width:200px}.peintre-player .pp-legend label{margin-right:1em;
font-family:ui-monospace,monospace;font-size:.85em}.peintre-player canvas{display:block;margin-top:.4em;
border:1px solid #eef1f6;max-width:100%}.peintre-player .pp-caption{font-size:.85em;color:#5a6577;margin:.2em 0}
"""


def player_css() -> str:
    """The player's stylesheet (rules scoped to ``.peintre-player``)."""
    return _PLAYER_CSS


def player_block(pid: str, data: dict[str, Any], caption: str) -> str:
    """The HTML of one player: its element ``pid`` with a caption, and its data for ``player.js``.

    Parameters
    ----------
    pid : str
        The element's id, unique in the page.
    data : dict
        The player's data (:func:`part_payload`).
    caption : str
        Plain text shown above the controls (escaped here). Until ``player.js`` runs, a line under it
        says that the replay needs JavaScript (shown where scripts are blocked, e.g. an untrusted notebook).

    Examples
    --------
    >>> block = player_block("p1", {"runs": []}, "a <caption>")
    >>> "id='p1'" in block and "a &lt;caption&gt;" in block and "data-target='p1'" in block
    True
    """
    pid = html.escape(pid)
    return (f"<div class='player peintre-player' id='{pid}'><p class='pp-caption'>{html.escape(caption)}</p>"
            "<p class='pp-nojs'>The replay needs JavaScript: in a notebook, trust it (or run its cells again) "
            "to see the player.</p></div>"
            f"<script type='application/json' class='peintre-player-data' data-target='{pid}'>{to_json(data)}</script>")

