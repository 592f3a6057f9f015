"""URDF import: the chain from the root link to the tip, reduced to a planar arm.

:func:`read_urdf` (the arm, its plane, the tip, the joints and notes) and :func:`from_urdf` (the arm,
the notes as :class:`UrdfWarning`). See :mod:`peintre.description.urdf` for what is accepted.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

from ...model import PlanarArm
from ..chain3d import Body, ImportedRobot, MovingJoint, _compose, build_arm, inertia_floor, reduce_chain
from .parse import (
    MOVING,
    URDF_STRING,
    _box_end,
    _gravity,
    _joint_fields,
    _read,
    _Reader,
    _root,
    _rotor_inertias,
    _Urdf,
    _width,
)

__all__ = ["UrdfWarning", "read_urdf", "from_urdf"]


class UrdfWarning(UserWarning):
    """A URDF value that peintre reinterprets (an ``effort`` or ``velocity`` of 0 read as no limit)."""


def _choose_tip(doc: _Urdf, tip: str | None, notes: list[str], quiet: bool) -> str:
    """The tip link: ``tip``, else the end of the moving chain's fixed descendants (with a note)."""
    if tip is not None:
        if tip not in doc.links:
            raise doc.rd.error(f"tip={tip!r}: no such link; expected one of {', '.join(doc.links)}", "tip", tip)
        return tip
    link = doc.root
    while True:
        moving = [j for j in doc.children[link] if j.get("type") != "fixed" or doc.moving_below(doc.child(j))]
        if len(moving) > 1:
            raise doc.branch(moving, at=link)
        if not moving:
            break
        link = doc.child(moving[0])
    leaves = []

    def walk(lk: str) -> None:
        if not doc.children[lk]:
            leaves.append(lk)
        for j in doc.children[lk]:
            walk(doc.child(j))

    walk(link)
    chosen = leaves[0]
    if len(leaves) > 1 or (chosen != link and not quiet):
        others = f" (also fixed to it: {', '.join(repr(x) for x in leaves[1:])})" if len(leaves) > 1 else ""
        notes.append(f"no tip= given: took link {chosen!r} as the tip{others}")
    return chosen


# Alike on purpose: read_urdf/from_urdf and read_mjcf/from_mjcf take the same keywords (tip=, gravity=,
# name=) with the same numpydoc text, since load_robot passes them to either; the shared work is in chain3d.
def read_urdf(
    path_or_xml: str | os.PathLike[str],
    *,
    tip: str | None = None,
    gravity: Any = None,
    name: str | None = None,
) -> ImportedRobot:
    """Import a planar serial chain from URDF, with the plane, the tip and notes (see :func:`from_urdf`).

    Examples
    --------
    >>> from peintre.description.urdf import to_urdf
    >>> robot = read_urdf(to_urdf(PlanarArm.default()))
    >>> robot.tip, robot.joints[0], robot.plane.normal.tolist()
    ('tip', 'joint1', [0.0, 0.0, 1.0])
    """
    text, source = _read(path_or_xml)
    rd = _Reader(source)
    root = _root(rd, text)
    doc = _Urdf(rd, root)
    notes: list[str] = []
    own = root.find("peintre")
    tip_link = _choose_tip(doc, tip, notes, quiet=own is not None)
    path = doc.path_to(tip_link)
    moving_idx = _check_chain(doc, path)
    base = _through(doc, path[: moving_idx[0]])
    joints = _moving_joints(doc, path, moving_idx, own, notes)
    tip_T = _through(doc, path[moving_idx[-1] + 1 :])
    if tip is None and tip_link == doc.child(path[moving_idx[-1]]):
        tip_T[:3, 3] = _box_end(rd, doc.links[tip_link], notes, path[moving_idx[-1]].get("name"))
    g3, g2 = _gravity(rd, gravity, own)
    red = reduce_chain(source, base, joints, tip_T[:3, 3], tip_link, g3, g2)
    notes += red.notes
    inertia_floor(red.fields, joints, notes)
    if own is None:
        geoms = len(root.findall("link/visual")) + len(root.findall("link/collision"))
        if geoms:
            notes.append(f"{geoms} visual/collision elements ignored (geometry does not enter the dynamics)")
    arm = build_arm(root.get("name", "arm") if name is None else name, source, red.fields, from_text=URDF_STRING)
    return ImportedRobot(arm, red.plane, tip_link, tuple(j.name for j in joints), tuple(notes))


def _check_chain(doc: _Urdf, path: list[ET.Element]) -> list[int]:
    """The indices in ``path`` of its moving joints, once the chain is known to be a planar revolute one."""
    rd = doc.rd
    moving_idx = [k for k, j in enumerate(path) if j.get("type") in MOVING]
    wrong = [j for j in path if j.get("type") not in (*MOVING, "fixed")]
    if wrong:
        names = ", ".join(f"{j.get('name')!r} ({j.get('type')})" for j in wrong)
        raise rd.error(
            f"type {wrong[0].get('type')!r} on the chain (joints {names}): expected revolute or continuous "
            "joints (a planar revolute chain)",
            f"joint {wrong[0].get('name')!r}",
            wrong[0].get("type"),
        )
    if not moving_idx:
        raise rd.error("no revolute or continuous joint: expected a chain of at least one")
    on_path = {id(j) for j in path}
    off = [j for lk in doc.links for j in doc.children[lk] if j.get("type") != "fixed" and id(j) not in on_path]
    if off:
        raise doc.branch(off)
    for j in path:
        if j.find("mimic") is not None:
            raise rd.error("is a mimic joint: expected independent joints", f"joint {j.get('name')!r}")
    return moving_idx


def _through(doc: _Urdf, joints: list[ET.Element]) -> np.ndarray:
    """The transform of a run of joints at q = 0, the first one's parent frame to the last one's child."""
    T = np.eye(4)
    for j in joints:
        T = _compose(T, doc.origin(j, f"joint {j.get('name')!r}"))
    return T


def _moving_joints(
    doc: _Urdf, path: list[ET.Element], moving_idx: list[int], own: ET.Element | None, notes: list[str]
) -> list[MovingJoint]:
    """Each moving joint of the chain: its placement (fixed joints before it folded in), axis, body, fields."""
    rd = doc.rd
    rotor = _rotor_inertias(rd, own)
    joints: list[MovingJoint] = []
    for idx, k in enumerate(moving_idx):
        j = path[k]
        where = f"joint {j.get('name')!r}"
        placement = doc.origin(j, where)
        prev_end = moving_idx[idx - 1] + 1 if idx else k
        for fj in path[prev_end:k]:  # fixed joints between two moving ones: into this placement
            placement = _compose(doc.origin(fj, f"joint {fj.get('name')!r}"), placement)
        axis = np.array(rd.triple(j.find("axis"), "xyz", where, "1 0 0"))
        if not np.linalg.norm(axis) > 0:
            raise rd.error("axis 0 0 0: expected a direction", where)
        nxt = path[moving_idx[idx + 1]] if idx + 1 < len(moving_idx) else None
        stop = path[k + 1] if k + 1 < len(path) and nxt is not None else None
        body = _chain_body(doc, path, k, nxt, stop)
        fields = _joint_fields(rd, j, notes, own is not None)
        fields["rotor_inertia"] = rotor.pop(j.get("name", ""), 0.0)
        fields["width"] = _width(rd, doc.links[doc.child(j)])
        joints.append(MovingJoint(j.get("name", "?"), doc.child(j), placement, axis, body, fields))
    if rotor:
        raise rd.error(f"<peintre> names joints {', '.join(map(repr, rotor))} that are not in the chain")
    return joints


def _chain_body(doc: _Urdf, path: list[ET.Element], k: int, nxt: ET.Element | None, stop: ET.Element | None) -> Body:
    """Link of the moving joint ``path[k]`` with the fixed links after it up to the next moving joint."""
    link = doc.child(path[k])
    if nxt is None:
        return doc.composite(link, None)
    body = Body.empty()
    T = np.eye(4)
    m = k + 1
    while True:  # walk the fixed joints between path[k] and nxt, merging each link and its side links
        step = path[m]
        body = body.plus(doc.composite(link, step).moved(T))
        if step is nxt:
            return body
        T = _compose(T, doc.origin(step, f"joint {step.get('name')!r}"))
        link = doc.child(step)
        m += 1


# Alike on purpose: read_urdf/from_urdf and read_mjcf/from_mjcf take the same keywords (tip=, gravity=,
# name=) with the same numpydoc text, since load_robot passes them to either; the shared work is in chain3d.
def from_urdf(
    path_or_xml: str | os.PathLike[str],
    *,
    tip: str | None = None,
    gravity: Any = None,
    name: str | None = None,
) -> PlanarArm:
    """Import a planar serial arm from URDF (a file written by peintre or by another tool).

    Parameters
    ----------
    path_or_xml : str or path-like
        A URDF file, or URDF text (a string starting with ``<``).
    tip : str, optional
        The link whose origin is the tip. Default: the link at the end of the fixed joints after the
        last moving joint (the first in file order if several; a :class:`UrdfWarning` names it).
    gravity : array_like, shape (3,) or (2,), optional
        Gravity (m/s^2) in the file's base frame (3 values; projected into the plane, the part along
        the joint axes does no work), or already in the plane (2 values). Default: the file's
        ``<peintre gravity>`` if peintre wrote it, else ``(0, 0, -9.81)`` (as Pinocchio and Gazebo).
    name : str, optional
        The arm's name. Default: the ``<robot name>``.

    Returns
    -------
    PlanarArm
        Joint angles are the file's joint coordinates (``q = 0`` is the file's zero pose, the sign is
        the file's axis). See :func:`read_urdf` for the plane and the notes.

    Raises
    ------
    ConfigError
        Malformed XML (with line and column); a branch, a prismatic/floating/planar joint on the chain,
        axes that are not parallel or not in the same direction, coincident joints, bad numbers.
        The message names the joints or link and what was expected.

    Notes
    -----
    Revolute and continuous joints with parallel axes (any direction) define the plane. Fixed joints
    are merged into their parent link (mass, CoM and inertia combined by the parallel-axis theorem);
    inertia tensors (with products of inertia) are projected on the axis; ``<dynamics damping
    friction>`` become viscous and Coulomb friction. Exporter placeholders read as "no limit" with a
    :class:`UrdfWarning` naming the joint: ``lower = upper = 0`` on a revolute joint, ``effort = 0``,
    ``velocity = 0``; a limit of at least the largest double also means none. Visual and collision
    geometry is ignored (one warning). Link i of the arm runs from joint i to joint i+1 (the tip for
    the last): an origin across the parent link gives the length ``|p_{i+1} - p_i|`` in the plane
    and a zero offset; the CoM is expressed along and across that direction.

    Examples
    --------
    >>> from peintre.description.urdf import to_urdf
    >>> arm = PlanarArm.default()
    >>> from_urdf(to_urdf(arm)) == arm
    True
    """
    robot = read_urdf(path_or_xml, tip=tip, gravity=gravity, name=name)
    for note in robot.notes:
        warnings.warn(f"{robot.arm.source}: {note}", UrdfWarning, stacklevel=2)
    return robot.arm


