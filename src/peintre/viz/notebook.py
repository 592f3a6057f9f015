"""The study report's replay player inline in a notebook cell: :func:`replay`.

The cell holds everything (the runs' data as JSON, the player's script and style from
:mod:`peintre.viz.player`, the very code of the report), so JupyterLab, Notebook, VS Code and a page
exported with nbconvert show it without a server, a widget extension or the network.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ArgumentTypeError, ConfigError
from ..experiments.registry import Outcome
from ..results import Result
from . import player as _player
from . import player3d as _player3d

__all__ = ["Replay", "replay"]


@dataclass(frozen=True)
class Replay:
    """A replay player as one self-contained piece of HTML; a notebook shows it (``_repr_html_``).

    Parameters
    ----------
    html : str
        The player's element, its data, style and script.
    runs : tuple of str
        The names of the runs it overlays, in order.
    """

    html: str = field(repr=False)  # ~100 kB: a terminal shows the runs, a notebook the player
    runs: tuple[str, ...] = ()

    def _repr_html_(self) -> str:
        return self.html

    def save(self, path: str | Path) -> Path:
        """Write the player as a page of its own (``.html``, no external resource); returns the path."""
        path = Path(path)
        names = ", ".join(self.runs)
        path.write_text(f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>replay: {names}"
                        f"</title></head><body>{self.html}</body></html>\n", encoding="utf-8")
        return path


def _named(runs: Any) -> list[tuple[str, Result]]:
    """``(name, Result)`` pairs from a Result, an Outcome, a sequence of them or a mapping name -> one."""
    if isinstance(runs, (Result, Outcome)):
        runs = [runs]
    items = list(runs.items()) if isinstance(runs, Mapping) else [(None, r) for r in runs] \
        if isinstance(runs, Sequence) and not isinstance(runs, str) else None
    if items is None:
        raise ArgumentTypeError(f"expected a Result, an Outcome, a list or a dict of them, got {type(runs).__name__}",
                                key="results", value=runs)
    out = []
    for i, (name, r) in enumerate(items):
        res = r.result if isinstance(r, Outcome) else r
        if not isinstance(res, Result):
            raise ArgumentTypeError(f"expected a Result or an Outcome, got {type(r).__name__}", key=f"results[{i}]",
                                    value=r)
        if (res.arm is None and "chain" not in res.meta) or res.n_samples < 1:
            raise ConfigError("cannot be replayed: it has no samples or no arm (give Result(..., arm=arm))",
                              key=f"results[{i}]")
        out.append((str(name) if name is not None else str(res.meta.get("experiment", f"run {i + 1}")), res))
    if not out:
        raise ConfigError("expected at least one Result to replay, got none", key="results")
    return out


def replay(results: Any, *, title: str = "replay", max_frames: int = _player.MAX_FRAMES) -> Replay:
    """The report's replay player for ``results``, to show in a notebook cell.

    Every run is drawn on one canvas (its arm, the traced tip path, the desired path dashed), with a time
    slider, play/pause, frame steps, speeds, ghosts and the plot of its key series (tip error, joint
    error or tip height, as in the report) or of its joint angles under it. Runs of a spatial arm
    (:class:`~peintre.model_spatial.SpatialArm`) get the 3-D player (:mod:`peintre.viz.player3d`): one 3-D
    view to orbit (drag) and zoom (wheel), with the same controls.

    Parameters
    ----------
    results : Result, Outcome, sequence of them, or mapping of str to them
        The runs to overlay; each Result must carry its arm (every simulation's does), or a spatial one's
        chain in ``meta["chain"]`` (:func:`peintre.viz.player3d.chain_dict`). Names: the keys of
        a mapping, else each run's ``meta["experiment"]``, else ``run 1``, ``run 2`` ...
    title : str, optional
        Shown in the player's caption.
    max_frames : int, optional
        At most this many frames per run: samples spread evenly over the run, never interpolated.

    Returns
    -------
    Replay
        Its ``_repr_html_`` is the player: 14 kB of script and style plus the runs' data, about 50 kB per
        run of a 4-joint arm at 400 frames (measured: one run 66 kB, two runs 117 kB); in 3-D, 27 kB of
        script and style plus about 150 kB per run of a 7-joint arm at 400 frames.

    Raises
    ------
    ArgumentTypeError
        Something else than Results or Outcomes.
    ConfigError
        A Result without an arm or without samples, or no Result at all.

    Examples
    --------
    >>> from peintre import PlanarArm, Result
    >>> arm = PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0])
    >>> r = Result(t=[0.0, 0.5, 1.0], q=[[0.0, 0.0], [0.2, 0.1], [0.4, 0.2]], qd=[[0.4, 0.2]] * 3, arm=arm)
    >>> player = replay({"slow": r})
    >>> player.runs, player.html.count("class='peintre-player-data'")
    (('slow',), 1)
    >>> player
    Replay(runs=('slow',))
    """
    named = _named(results)
    pid = f"peintre-replay-{uuid.uuid4().hex[:12]}"
    if any(_player3d.is_spatial(r.arm) or r.arm is None for _, r in named):  # planar arms among them: in z = 0
        data = _player3d.part_payload(
            "notebook", title, [_player3d.run_payload(name, r, "", max_frames=max_frames) for name, r in named])
        block = _player3d.player_block(pid, data, f"{title}: " + _player3d.CAPTION)
        script = f"<script>{_player.player_script()}</script><script>{_player3d.player_script()}</script>"
    else:
        data = _player.part_payload(
            "notebook", title, [_player.run_payload(name, r, "", max_frames=max_frames) for name, r in named])
        block = _player.player_block(pid, data, f"{title}: " + _player.CAPTION)
        script = f"<script>{_player.player_script()}</script>"
    page = f"<style>{_player.player_css()}</style>" + block + script
    return Replay(page, tuple(name for name, _ in named))
