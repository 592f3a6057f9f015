"""Writing a robot file: an arm as TOML text (floats exact, defaults left out) and as a file."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .._validate import check_some_mass
from ..errors import ArgumentTypeError
from ..io import atomic_write_text
from ..model import PlanarArm, bar_inertia
from .toml_read import LINK_KEYS

__all__ = ["robot_to_toml", "save_robot"]


def _toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_float(v: float) -> str:
    return repr(float(v))  # shortest repr: exact round trip; 'inf' and '-inf' are TOML too


def robot_to_toml(arm: PlanarArm) -> str:
    """The robot file text of an arm (floats written exactly, with ``repr``).

    Parameters
    ----------
    arm : PlanarArm

    Returns
    -------
    str
        TOML text; ``robot_from_toml(robot_to_toml(arm)) == arm`` bitwise. ``com`` and ``inertia``
        are written only when they differ from the uniform-bar defaults (they are then recomputed
        bitwise-identically), as are limits only when finite and friction only when non-zero.

    Examples
    --------
    >>> text = robot_to_toml(PlanarArm.default())
    >>> print(text.splitlines()[2])
    name = "peintre-4r"
    >>> from peintre.description import robot_from_toml
    >>> robot_from_toml(text) == PlanarArm.default()
    True
    """
    if not isinstance(arm, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm)
    check_some_mass(arm)
    com_default = arm.lengths / 2
    inertia_default = bar_inertia(arm.masses, arm.lengths, arm.width)
    inertia_default = np.where(inertia_default > 0, inertia_default, 1e-12)
    lines = [
        "# peintre robot file: SI units, radians (see peintre.description).",
        *([f"# imported from {arm.source}"] if arm.source and "\n" not in arm.source else []),
        "",
        f"name = {_toml_string(arm.name)}",
        f"gravity = [{_toml_float(arm.gravity[0])}, {_toml_float(arm.gravity[1])}]  # m/s^2",
    ]
    if arm.base_position.any():
        bx, by = (_toml_float(v) for v in arm.base_position)
        lines.append(f"base = [{bx}, {by}]  # m, the first joint in the plane")
    if arm.base_angle != 0.0:
        lines.append(f"base_angle = {_toml_float(arm.base_angle)}  # rad")
    for i in range(arm.n):
        lines += ["", "[[link]]"]
        lines.append(f"length = {_toml_float(arm.lengths[i])}  # m")
        lines.append(f"mass = {_toml_float(arm.masses[i])}  # kg")
        lines.append(f"width = {_toml_float(arm.width[i])}  # m")
        for key, default, what in (
            ("com", com_default, "m from the joint (default length / 2)"),
            ("inertia", inertia_default, "kg m^2 about the CoM (default m (l^2 + w^2) / 12)"),
        ):
            v = float(getattr(arm, key)[i])
            if v == float(default[i]):
                lines.append(f"# {key} = {_toml_float(v)}  # {what}")
            else:
                lines.append(f"{key} = {_toml_float(v)}  # {what}")
        for key, skip, unit in (
            ("q_min", -math.inf, "rad"),
            ("q_max", math.inf, "rad"),
            ("qd_max", math.inf, "rad/s"),
            ("tau_max", math.inf, "N m"),
            ("viscous", 0.0, "N m s/rad"),
            ("coulomb", 0.0, "N m"),
            ("offset", 0.0, "rad, joint zero offset"),
            ("com_across", 0.0, "m, CoM across the link"),
            ("rotor_inertia", 0.0, "kg m^2, reflected rotor inertia"),
            ("axis_sign", 1.0, "the joint turns about -z"),
        ):
            v = float(getattr(arm, LINK_KEYS[key][0])[i])
            if v != skip:
                lines.append(f"{key} = {_toml_float(v)}  # {unit}")
    return "\n".join(lines) + "\n"


# Alike on purpose: save_robot and save_urdf share their numpydoc frame (the arm, a path, an atomic write).
def save_robot(arm: PlanarArm, path: str | os.PathLike[str]) -> Path:
    """Write an arm as a robot file, atomically (no half-written file is ever left).

    Parameters
    ----------
    arm : PlanarArm
    path : str or path-like
        Destination (parent folders are created).

    Returns
    -------
    Path
        The path written; ``load_robot(path) == arm`` bitwise.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from peintre.description import load_robot
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_robot(PlanarArm.default(), pathlib.Path(d) / "arm.toml")
    ...     load_robot(p) == PlanarArm.default()
    True
    """
    return atomic_write_text(path, robot_to_toml(arm))
