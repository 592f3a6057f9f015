"""The report page assembled (title, failures, contents, summary, the robot, each part, versions) and
written with the study's index ``study.json``."""

from __future__ import annotations

import platform
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ... import io as pio
from ...model import PlanarArm
from ...pages import render
from ...viz import player, player3d
from ..parts import PARTS
from ..reading import reading_for
from ..runner import ExperimentReport
from .assets import _CSS, starts_of
from .sections import part_view, robot_section, summary_view

__all__ = ["render_report", "write_report"]


def render_report(
    reports: Sequence[ExperimentReport],
    folder: Path,
    *,
    title: str = "peintre study",
    robot: str = "",
    interrupted: bool = False,
    versions: dict[str, str] | None = None,
    arm: PlanarArm | None = None,
    robot_file: str | None = None,
    description: str = "",
) -> str:
    """The report page as a string (figures and run data read from ``folder``), from ``report.html.j2``."""
    folder = Path(folder)
    by_part: dict[str, list[ExperimentReport]] = {}
    for r in reports:
        by_part.setdefault(r.part, []).append(r)
    order = [p.key for p in PARTS] + [k for k in by_part if k not in {p.key for p in PARTS}]
    order = [k for k in order if by_part.get(k)]
    starts = starts_of(reports, folder)
    readings = {k: reading_for(k, by_part[k], starts) for k in order}
    summary, warned = summary_view(order, by_part, readings)
    parts = [part_view(k, by_part[k], readings.get(k), starts, folder, arm) for k in order]
    return render(
        "report.html.j2", title=title, description=description, robot=robot,
        robot_file=str(robot_file) if robot_file else "", n_reports=len(reports),
        failed=[{"id": r.id, "error": r.error} for r in reports if not r.ok and r.status != "warning"],
        generated=time.strftime("%Y-%m-%d %H:%M:%S"), platform=platform.platform(), interrupted=interrupted,
        robot_section=robot_section(arm, robot_file), summary=summary, warned=warned,
        parts=parts, versions=", ".join(f"{k} {v}" for k, v in sorted((versions or {}).items())), css=_CSS,
        script=player.player_script(),  # the scripts hold no "</" (tested): they are inlined as they are
        script3d=player3d.player_script() if any("peintre-player3d-data" in p["player"] for p in parts) else "")


def write_report(reports: Sequence[ExperimentReport], folder: str | Path, **kw: Any) -> Path:
    """Write ``folder/report.html`` and ``folder/study.json`` atomically; return the page's path."""
    folder = Path(folder)
    page = render_report(reports, folder, **kw)
    pio.save_json(
        folder / "study.json",
        {
            "title": kw.get("title", ""),
            "robot": kw.get("robot", ""),
            "robot_file": str(kw.get("robot_file") or ""),
            "interrupted": kw.get("interrupted", False),
            "versions": kw.get("versions", {}),
            "experiments": [r.to_json() for r in reports],
        },
    )
    return pio.atomic_write_text(folder / "report.html", page)
