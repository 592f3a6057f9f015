"""URDF export: the text of an arm (:func:`to_urdf`) and its file (:func:`save_urdf`).

The format is described in :mod:`peintre.description.urdf`: a ``base_link``, one link per bar drawn as a box along
its x-axis, revolute (limited) or continuous joints about z, a massless ``tip`` link, peintre's own
``<peintre>`` element for the gravity in the plane and the rotor inertias. URDF has no infinity, so a
missing limit is written as the largest double (:data:`DBL_MAX`).
"""

from __future__ import annotations

import math
import os
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..._validate import check_some_mass
from ...errors import ArgumentTypeError, ConfigError
from ...io import atomic_write_text
from ...model import PlanarArm

__all__ = ["DBL_MAX", "MUJOCO_COMPILER", "to_urdf", "save_urdf"]

DBL_MAX = sys.float_info.max

#: Characters XML 1.0 cannot hold, even escaped.
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")

MUJOCO_COMPILER = '<mujoco><compiler discardvisual="false" fusestatic="false"/></mujoco>'


def _num(v: float) -> str:
    v = float(v)
    if math.isinf(v):
        v = math.copysign(DBL_MAX, v)
    return repr(v)


def _xyz(*v: float) -> str:
    return " ".join(_num(x) for x in v)


def to_urdf(arm: PlanarArm, *, mujoco: bool = False) -> str:
    """The URDF text of an arm.

    Parameters
    ----------
    arm : PlanarArm
    mujoco : bool, optional
        Add ``<mujoco><compiler discardvisual="false" fusestatic="false"/></mujoco>`` so that MuJoCo
        keeps the massless ``base_link`` and ``tip`` bodies (other URDF readers ignore it).

    Returns
    -------
    str
        A URDF document; ``from_urdf(to_urdf(arm)) == arm`` bitwise for an arm in the reference form
        (no base pose, offsets, CoM across the links or rotor inertia), to round-off otherwise.

    Notes
    -----
    Joint i has origin ``(l_{i-1}, 0, 0)`` with yaw ``offsets_i`` in link i-1 and axis ``(0, 0, 1)``
    (joint 1 at the base position, yaw ``base_angle + offsets_0``); link i's inertial origin is
    ``(c_i, d_i, 0)`` with ``ixx = min(m_i w_i^2 / 6, 2 I_i)`` (the triangle inequality of a body),
    ``iyy = izz = I_i``. An arm whose every link is massless is refused (no robot file of it can be read).

    Examples
    --------
    >>> text = to_urdf(PlanarArm.default())
    >>> text.count("<joint "), 'type="continuous"' in text
    (5, True)
    """
    if not isinstance(arm, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm)
    bad = _NOT_XML.search(arm.name)
    if bad:
        raise ConfigError(
            f"holds the character {bad.group()!r}, which XML 1.0 cannot represent", key="name", value=arm.name
        )
    check_some_mass(arm)
    robot = ET.Element("robot", name=arm.name)
    own = ET.SubElement(robot, "peintre", gravity=_xyz(*arm.gravity))
    for i in np.flatnonzero(arm.rotor_inertia):
        ET.SubElement(own, "joint", name=f"joint{i + 1}", rotor_inertia=_num(arm.rotor_inertia[i]))
    ET.SubElement(robot, "link", name="base_link")
    parent = "base_link"
    for i in range(arm.n):
        _add_link(robot, arm, i)
        _add_joint(robot, arm, i, parent)
        parent = f"link{i + 1}"
    ET.SubElement(robot, "link", name="tip")
    tip = ET.SubElement(robot, "joint", name="tip_joint", type="fixed")
    ET.SubElement(tip, "parent", link=parent)
    ET.SubElement(tip, "child", link="tip")
    ET.SubElement(tip, "origin", xyz=_xyz(float(arm.lengths[-1]), 0.0, 0.0), rpy="0 0 0")
    if mujoco:
        robot.insert(0, ET.fromstring(MUJOCO_COMPILER))
    ET.indent(robot, space="  ")
    head = '<?xml version="1.0"?>\n<!-- A planar arm written by peintre: SI units, radians. -->\n'
    return head + ET.tostring(robot, encoding="unicode") + "\n"


# Alike on purpose: save_robot and save_urdf share their numpydoc frame (the arm, a path, an atomic write).
def save_urdf(arm: PlanarArm, path: str | os.PathLike[str], *, mujoco: bool = False) -> Path:
    """Write :func:`to_urdf` of an arm to a file, atomically.

    Parameters
    ----------
    arm : PlanarArm
    path : str or path-like
        Destination (parent folders are created).
    mujoco : bool, optional
        See :func:`to_urdf`.

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from peintre.description.urdf import from_urdf
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_urdf(PlanarArm.default(), pathlib.Path(d) / "arm.urdf")
    ...     from_urdf(p) == PlanarArm.default()
    True
    """
    return atomic_write_text(path, to_urdf(arm, mujoco=mujoco))


def _add_link(robot: ET.Element, arm: PlanarArm, i: int) -> None:
    """``<link name="link{i+1}">``: the bar's inertial (a square-section bar about its CoM) and a box."""
    l, m, w = float(arm.lengths[i]), float(arm.masses[i]), float(arm.width[i])
    c, inertia = float(arm.com[i]), float(arm.inertia[i])
    link = ET.SubElement(robot, "link", name=f"link{i + 1}")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_xyz(c, float(arm.com_across[i]), 0.0), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_num(m))
    ET.SubElement(
        inertial,
        "inertia",
        ixx=_num(min(m * w**2 / 6, 2.0 * inertia)),  # a physical tensor: ixx <= iyy + izz
        ixy="0",
        ixz="0",
        iyy=_num(inertia),
        iyz="0",
        izz=_num(inertia),
    )
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", xyz=_xyz(l / 2, 0.0, 0.0), rpy="0 0 0")
    geom = ET.SubElement(visual, "geometry")
    ET.SubElement(geom, "box", size=_xyz(l, w, w))


def _add_joint(robot: ET.Element, arm: PlanarArm, i: int, parent: str) -> None:
    """``<joint name="joint{i+1}">`` from ``parent``: origin, axis, limits (revolute) and friction."""
    limited = math.isfinite(arm.q_min[i]) or math.isfinite(arm.q_max[i])
    joint = ET.SubElement(robot, "joint", name=f"joint{i + 1}", type="revolute" if limited else "continuous")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=f"link{i + 1}")
    if i == 0:
        xyz = _xyz(float(arm.base_position[0]), float(arm.base_position[1]), 0.0)
        yaw = float(arm.base_angle + arm.offsets[0])
    else:
        xyz, yaw = _xyz(float(arm.lengths[i - 1]), 0.0, 0.0), float(arm.offsets[i])
    ET.SubElement(joint, "origin", xyz=xyz, rpy="0 0 " + _num(yaw) if yaw else "0 0 0")
    ET.SubElement(joint, "axis", xyz="0 0 1" if arm.axis_sign[i] > 0 else "0 0 -1")
    effort, velocity = float(arm.tau_max[i]), float(arm.qd_max[i])
    if limited:
        ET.SubElement(
            joint,
            "limit",
            lower=_num(arm.q_min[i]),
            upper=_num(arm.q_max[i]),
            effort=_num(effort),
            velocity=_num(velocity),
        )
    elif math.isfinite(effort) or math.isfinite(velocity):
        ET.SubElement(joint, "limit", effort=_num(effort), velocity=_num(velocity))
    if arm.viscous[i] != 0 or arm.coulomb[i] != 0:
        ET.SubElement(joint, "dynamics", damping=_num(arm.viscous[i]), friction=_num(arm.coulomb[i]))
