"""The sections of the report page as data for its templates: the robot (question 1) and its symbolic model
(questions 2, 3, 8), the summary, one part (its equations, reading, replay and table) and one experiment
(parameters, health, warnings, notes, figures, animations)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...model import PlanarArm
from ...model_spatial import SpatialArm
from ...pages import macro
from ..parts import part_of
from ..reading import integration_warning
from ..runner import ExperimentReport
from .assets import _img_data, _player
from .cells import _fmt, _warned
from .tables import table_view


def experiment_view(r: ExperimentReport, folder: Path) -> dict[str, Any]:
    """One experiment as data for the template: title and status, equation, parameters, health, warnings,
    notes, figures (embedded), animations and data files."""
    warned = integration_warning(r)
    figs = [f for f in r.figures if (folder / f).exists()]
    anims = [a for a in r.animations if (folder / a).exists()]
    return {
        "id": r.id, "title": r.title, "status": r.status, "equation": r.equation,
        "given": [(k, _fmt(v)) for k, v in sorted(r.params.items())],
        "ran": [(k, _fmt(v)) for k, v in sorted(r.parameters.items()) if v is not None],
        "compute_s": f"{r.compute_s:.3g}", "render_s": f"{r.render_s:.3g}",
        "error": None if r.ok else r.error,
        "health": [f"{k} = {_fmt(r.meta[k])}" for k in HEALTH if k in r.meta],
        "warnings": [str(w) for w in r.meta.get("warnings") or []],
        "integration": None if not warned else {"time": None if warned[1] is None else f"{warned[1]:g}"},
        "notes": list(r.notes),
        "figures": [{"alt": Path(f).stem, "src": _img_data(folder / f)} for f in figs],
        "gifs": [a for a in anims if a.endswith(".gif")],
        "videos": [{"path": a, "name": Path(a).name} for a in anims if not a.endswith(".gif")],
        "data": r.data or "",
    }


#: The numbers of a run's numerical health, in this order, where its metadata has them.
HEALTH = ("integrator", "dt", "control_dt", "energy_drift_rel", "sigma_min_min", "saturated_fraction")


#: Units of the robot's fields; a field the table does not know is shown with its name and no unit.
FIELD_UNITS = {"lengths": "m", "masses": "kg", "com": "m", "inertia": "kg m²", "width": "m", "q_min": "rad",
               "q_max": "rad", "qd_max": "rad/s", "tau_max": "N m", "gravity": "m/s²", "viscous": "N m s/rad",
               "coulomb": "N m"}


def _unit_of(f: dataclasses.Field) -> str:
    """A field's unit: the model's own metadata (``"1"``: none), else the table above, typeset."""
    unit = f.metadata.get("unit") if f.metadata else None
    unit = FIELD_UNITS.get(f.name, "") if unit is None else ("" if unit == "1" else str(unit))
    return unit.replace("^2", "²")


def robot_view(arm: PlanarArm, robot_file: str | None = None) -> dict[str, Any]:
    """The robot's parameters as data: one row per per-link field of :class:`PlanarArm`, the others listed.

    Generic over the dataclass fields, so a field added to the model appears without a change here.
    """
    n = arm.n
    rows, extra = [], []
    for f in dataclasses.fields(arm):
        if f.name == "name":
            continue
        v = getattr(arm, f.name)
        unit = _unit_of(f)
        if f.name == "source":
            robot_file = robot_file or v or None
            continue
        a = np.asarray(v) if v is not None and not isinstance(v, str) else None
        if a is not None and a.dtype.kind in "fiub" and a.shape == (n,):
            rows.append({"name": f.name, "unit": unit, "cells": [_fmt(float(x)) for x in a]})
        elif isinstance(arm, SpatialArm):  # placements, inertias, frames...: in the chain's summary below
            continue
        else:
            extra.append({"name": f.name, "value": _fmt(a.tolist() if a is not None else v), "unit": unit})
    spatial = isinstance(arm, SpatialArm)
    return {"name": arm.name, "n": n, "robot_file": str(robot_file) if robot_file else "", "rows": rows,
            "extra": extra, "joints_word": "joints of a spatial chain" if spatial else "revolute joints",
            "links_word": "" if spatial else "Each link is a bar; "}


def robot_table(arm: PlanarArm, robot_file: str | None = None) -> str:
    """The robot's parameters as an HTML table: one row per field of :class:`PlanarArm`, one column per link.

    Examples
    --------
    >>> "<td class='k'>masses</td>" in robot_table(PlanarArm.default())
    True
    """
    return macro("robot_table", robot_view(arm, robot_file))


@functools.lru_cache(maxsize=4)
def math_section(n: int) -> str:
    """Transforms, FK, Jacobian, M, C, G of the ``n``-joint arm as MathML (cached: one typesetting per N)."""
    try:
        from ...symbolic.mathml import study_mathml

        blocks, error = study_mathml(n), ""
    except Exception as exc:  # the page must still be written: say what is missing and why
        blocks, error = [], str(exc)
    return macro("math", blocks, error)


def summary_view(order: list[str], by_part: dict[str, list[ExperimentReport]],
                 readings: dict[str, list[str]]) -> tuple[list[dict[str, str]], list[dict[str, str]]]:
    """The summary's items (each part's reading) and the runs with warnings, as data."""
    items = [{"key": k, "title": part_of(k).title, "reading": " ".join(readings[k])} for k in order if readings.get(k)]
    warned = [{"id": r.id, "text": "; ".join(str(x) for x in (r.meta.get("warnings") or [r.status]))}
              for k in order for r in by_part.get(k, []) if _warned(r)]
    return items, warned


def robot_section(arm: PlanarArm | None, robot_file: str | None) -> dict[str, Any] | None:
    """The robot (question 1) and its symbolic model (questions 2, 3, 8), as data (None without an arm)."""
    if arm is None:
        return None
    if isinstance(arm, SpatialArm):  # its chain as text; the planar symbolic model does not apply to it
        return {"spatial": True, "table": robot_table(arm, robot_file), "summary": arm.summary(), "general": False,
                "math": ""}
    return {"table": robot_table(arm, robot_file), "general": not getattr(arm, "is_reference_form", True),
            "math": math_section(arm.n)}


def _general_form_note(arm: PlanarArm) -> str:
    """Say so when the arm has a base pose, offsets, CoM across, rotor inertia or flipped axes."""
    return "" if getattr(arm, "is_reference_form", True) else macro("general_form_note")


def part_view(key: str, reps: Sequence[ExperimentReport], reading: list[str] | None,
              starts: dict[str, tuple], folder: Path, arm: Any = None) -> dict[str, Any]:
    """One part of the study as data: its title, intro and equations, the reading, the replay (3-D for a
    spatial part, ``arm`` the study's), the table and each run."""
    p = part_of(key)
    return {"key": key, "title": p.title, "questions": p.questions, "intro": p.intro, "equations": list(p.equations),
            "reading": " ".join(reading or []), "player": _player(key, p.title, reps, folder, arm),
            "table": table_view(reps, p.headline, starts), "experiments": [experiment_view(r, folder) for r in reps]}
