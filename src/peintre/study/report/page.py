"""The report page assembled (title, failures, contents, summary, the robot, each part, versions) and
written with the study's index ``study.json``."""

from __future__ import annotations

import html
import platform
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ... import io as pio
from ...model import PlanarArm
from ...viz import player
from ..parts import PARTS, part_of
from ..reading import reading_for
from ..runner import ExperimentReport
from .assets import _CSS, starts_of
from .sections import _robot_section, _summary, part_section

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
    """The report page as a string (figures and run data read from ``folder``)."""
    folder = Path(folder)
    failed = [r for r in reports if not r.ok and r.status != "warning"]
    by_part: dict[str, list[ExperimentReport]] = {}
    for r in reports:
        by_part.setdefault(r.part, []).append(r)
    order = [p.key for p in PARTS] + [k for k in by_part if k not in {p.key for p in PARTS}]
    starts = starts_of(reports, folder)
    readings = {k: reading_for(k, by_part[k], starts) for k in order if k in by_part}
    body = _header(reports, failed, title=title, robot=robot, robot_file=robot_file, description=description,
                   interrupted=interrupted)
    body.append(_contents(order, by_part, arm))
    body.append(_summary(order, by_part, readings))
    body.append(_robot_section(arm, robot_file))
    for k in order:
        if by_part.get(k):
            body += part_section(k, by_part[k], readings.get(k), starts, folder)
    if versions:
        v = ", ".join(f"{html.escape(k)} {html.escape(val)}" for k, val in sorted(versions.items()))
        body.append(f"<p class='small'>Versions: {v}.</p>")
    script = player.player_script()  # holds no "</" (tested): it is inlined as is
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>" + "\n".join(body)
        + f"<script>{script}</script></body></html>\n"
    )


def _header(reports: Sequence[ExperimentReport], failed: list[ExperimentReport], *, title: str, robot: str,
            robot_file: str | None, description: str, interrupted: bool) -> list[str]:
    """The title, the description, the run's line (robot, counts, date, platform) and the failures."""
    body = [
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{html.escape(description)}</p>" if description else "",
        f"<p class='small'>Robot: {html.escape(robot)}{f' ({html.escape(str(robot_file))})' if robot_file else ''}. "
        f"{len(reports)} experiments, {len(failed)} failed. Generated {time.strftime('%Y-%m-%d %H:%M:%S')} on "
        f"{html.escape(platform.platform())}.</p>",
    ]
    if interrupted:
        body.append("<p class='fail'>The study was interrupted: only the finished experiments are shown.</p>")
    if failed:
        items = "".join(
            f"<li><a href='#{html.escape(r.id)}'>{html.escape(r.id)}</a>: {html.escape(r.error)}</li>" for r in failed
        )
        body.append(f"<div class='fail'><p>Failed experiments:</p><ul>{items}</ul></div>")
    return body


def _contents(order: list[str], by_part: dict[str, list[ExperimentReport]], arm: PlanarArm | None) -> str:
    """The table of contents: the summary, the robot and its model (if any), then each part that ran."""
    toc = "<li><a href='#summary'>Summary</a></li>"
    if arm is not None:
        toc += "<li><a href='#robot'>The robot (question 1)</a></li><li><a href='#model'>Kinematics and dynamics, " \
               "symbolically (questions 2, 3, 8)</a></li>"
    toc += "".join(f"<li><a href='#part-{k}'>{html.escape(part_of(k).title)}</a>"
                   + (f" ({html.escape(part_of(k).questions)})" if part_of(k).questions else "") + "</li>"
                   for k in order if k in by_part)
    return f"<ul>{toc}</ul>"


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
