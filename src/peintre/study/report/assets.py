"""What the report page embeds: its stylesheet, the figures as data URIs, and each part's replay (the
runs' start and player data, read once per version of each data file)."""

from __future__ import annotations

import base64
import functools
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ...viz import player, player3d
from ..runner import ExperimentReport

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;
color:#1d2430;line-height:1.45}
h1{font-size:1.8em;margin-bottom:.2em}h2{border-bottom:2px solid #d8dde6;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.6em}.eq{font-family:Cambria,Georgia,serif;background:#f4f6fa;border-left:3px solid #7a8cab;
padding:.35em .8em;margin:.3em 0}table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #d8dde6;padding:.25em .6em;text-align:right}th{background:#eef1f6}
td.k,th.k{text-align:left;font-family:ui-monospace,monospace}.fail{color:#b00020;font-weight:600}
.ok{color:#1b7a33}.warn{color:#9a6700;font-weight:600}.figs img{max-width:48%;margin:.3%;border:1px solid #e3e7ee}
.anim img{max-width:420px;border:1px solid #e3e7ee}.note{color:#475266}.reading{background:#f7f9f3;
border-left:3px solid #8ab06b;padding:.4em .9em}.small{font-size:.85em;color:#5a6577}
code{background:#f1f3f7;padding:0 .25em}td.u{text-align:left;color:#5a6577}td.flag{background:#fff4e0}
td.diff{background:#fdeaea}.legend dt{font-family:ui-monospace,monospace;font-weight:600}
.legend dd{margin:0 0 .2em 1.5em}
.legend{font-size:.85em;color:#39414f}.math math{font-size:1.05em}.math details{margin:.4em 0}
.math .eqs{overflow-x:auto}.met{font-size:.8em;color:#5a6577}
""" + player.player_css()


def _img_data(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f"data:image/png;base64,{data}"


def _data_key(folder: Path, rep: ExperimentReport) -> tuple[str, int] | None:
    p = folder / rep.data if rep.data else None
    return (str(p), p.stat().st_mtime_ns) if p is not None and p.exists() else None


@functools.lru_cache(maxsize=128)
def _run_data(key: tuple[str, int], run_id: str, part: str) -> tuple[tuple[float, ...], dict[str, Any] | None]:
    """One run's start and player data, loaded once per file version (the page is rewritten after each run).

    A data file that cannot be read leaves the run out of the replay; the page is still written.
    """
    try:
        return player.load_run(key[0], run_id, part)
    except (OSError, ValueError, KeyError) as exc:
        warnings.warn(f"{key[0]}: left out of the replay: {exc}", stacklevel=2)
        return (), None


def _runs_data(reps: Sequence[ExperimentReport], folder: Path) -> dict[str, tuple]:
    out = {}
    for r in reps:
        key = _data_key(folder, r)
        if key is not None:
            out[r.id] = _run_data(key, r.id, r.part)
    return out


def starts_of(reps: Sequence[ExperimentReport], folder: Path) -> dict[str, tuple[float, ...]]:
    """Each run's start q(0), rounded to 1e-4 rad, by id (runs without data are left out)."""
    return {k: v[0] for k, v in _runs_data(reps, folder).items() if v[0]}


@functools.lru_cache(maxsize=128)
def _run_data3d(key: tuple[str, int], run_id: str, part: str, chain: str) -> dict[str, Any] | None:
    """One run's 3-D player data (:func:`peintre.viz.player3d.load_run`), loaded once per file version."""
    try:
        return player3d.load_run(key[0], run_id, part, chain)[1]
    except (OSError, ValueError, KeyError) as exc:
        warnings.warn(f"{key[0]}: left out of the 3-D replay: {exc}", stacklevel=2)
        return None


def _player(part: str, title: str, reps: Sequence[ExperimentReport], folder: Path, arm: Any = None) -> str:
    """The replay of a part: the player's block (:func:`peintre.viz.player.player_block`, the one a notebook
    cell shows), or "" when no run has data.

    A part with a spatial run (its data.npz holds a spatial arm or ``meta["chain"]``, or the study's ``arm``
    is spatial) gets the 3-D player (:func:`peintre.viz.player3d.player_block`), its planar runs drawn in
    the plane z = 0."""
    runs = _runs_data(reps, folder)
    ids = [r.id for r in reps if r.id in runs]
    if any(runs[i][0] and runs[i][1] is None for i in ids):  # read, but not drawable in the plane: spatial?
        chain = player3d.to_json(player3d.chain_dict(arm)) if player3d.is_spatial(arm) else ""
        keys = {r.id: _data_key(folder, r) for r in reps if r.id in runs and runs[r.id][0]}
        data3d = [_run_data3d(keys[r.id], r.id, r.part, chain) for r in reps if keys.get(r.id) is not None]
        if any(d is not None for d in data3d):
            data = player3d.part_payload(part, title, data3d)
            return "" if data is None else player3d.player_block(f"player-{part}", data, player3d.CAPTION)
    data = player.part_payload(part, title, [runs[i][1] for i in ids])
    if data is None:
        return ""
    return player.player_block(f"player-{part}", data, player.CAPTION)
