"""URDF export and import of planar arms (for Pinocchio, MuJoCo, ROS tools and viewers).

Export (:func:`to_urdf`): a ``base_link``, one link per bar (``link1`` ... ``linkN``) drawn as a box
``l x w x w`` along its x-axis, revolute joints about z (``joint1`` ... ``jointN``) with origin
``(l_{i-1}, 0, 0)`` in the parent link frame, and a massless ``tip`` link fixed at ``(l_N, 0, 0)``.
Each link's inertial frame sits at ``(com, 0, 0)``; its inertia is that of a square-section bar:
``ixx = m w^2 / 6`` (about the bar's own axis), ``iyy = izz = I`` (the arm's inertia about the CoM).
Joints with finite position limits are ``revolute``, the others ``continuous``; friction is written
as ``<dynamics damping="viscous" friction="coulomb"/>``.

peintre's own ``<peintre gravity="gx gy">`` element keeps the gravity in the plane and, per joint,
``<joint name=... rotor_inertia=...>`` the rotor inertia (URDF has neither; other readers ignore the
element). The zero offsets are the joint origins' yaw (the base angle added to the first), the base
position the first joint's origin, the CoM across the link the inertial origin's y.

URDF has no infinity (urdfdom, used by Pinocchio, refuses ``inf``), so a missing limit of a joint
that has one (for example ``tau_max = inf`` on a revolute joint) is written as the largest double,
``1.7976931348623157e+308``, which :func:`from_urdf` reads back as ``inf``. Gravity is not part of
URDF: peintre writes it in its own element; for other files :func:`from_urdf` takes it as a keyword
(default ``(0, 0, -9.81)`` in the base frame).

Import (:func:`from_urdf`, :func:`read_urdf`) accepts planar serial chains of revolute/continuous
joints with parallel axes, from any tool, and refuses anything else with an error naming the joints.
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._chain3d import Body, MovingJoint, Plane, _compose, reduce_chain, rpy_matrix, transform
from .errors import ArgumentTypeError, ConfigError
from .io import atomic_write_text
from .model import PlanarArm, check_value

__all__ = ["UrdfWarning", "ImportedRobot", "to_urdf", "save_urdf", "from_urdf", "read_urdf"]

DBL_MAX = sys.float_info.max
DEFAULT_WIDTH = 0.05
_ZERO_TOL = 1e-12  # |value| below which an origin coordinate or angle counts as zero

#: Characters XML 1.0 cannot hold, even escaped.
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")

MUJOCO_COMPILER = '<mujoco><compiler discardvisual="false" fusestatic="false"/></mujoco>'


class UrdfWarning(UserWarning):
    """A URDF value that peintre reinterprets (an ``effort`` or ``velocity`` of 0 read as no limit)."""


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
    ``(c_i, d_i, 0)`` with ``ixx = m_i w_i^2 / 6``, ``iyy = izz = I_i``.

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
    robot = ET.Element("robot", name=arm.name)
    own = ET.SubElement(robot, "peintre", gravity=_xyz(*arm.gravity))
    for i in np.flatnonzero(arm.rotor_inertia):
        ET.SubElement(own, "joint", name=f"joint{i + 1}", rotor_inertia=_num(arm.rotor_inertia[i]))
    ET.SubElement(robot, "link", name="base_link")
    parent = "base_link"
    for i in range(arm.n):
        l, m, w = float(arm.lengths[i]), float(arm.masses[i]), float(arm.width[i])
        c, inertia = float(arm.com[i]), float(arm.inertia[i])
        link = ET.SubElement(robot, "link", name=f"link{i + 1}")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_xyz(c, float(arm.com_across[i]), 0.0), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_num(m))
        ET.SubElement(
            inertial,
            "inertia",
            ixx=_num(m * w**2 / 6),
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
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_urdf(PlanarArm.default(), pathlib.Path(d) / "arm.urdf")
    ...     from_urdf(p) == PlanarArm.default()
    True
    """
    return atomic_write_text(path, to_urdf(arm, mujoco=mujoco))


# -- import ----------------------------------------------------------------------------------
class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, message: str, key: str | None = None, value: Any = None) -> ConfigError:
        return ConfigError(message, source=self.source, key=key, value=value)

    def number(self, elem: ET.Element, attr: str, where: str, default: float | None = None) -> float:
        raw = elem.get(attr)
        if raw is None:
            if default is None:
                raise self.error(f"<{elem.tag}> has no {attr!r} attribute", where)
            return default
        try:
            v = float(raw)
        except ValueError:
            raise self.error(f"<{elem.tag} {attr}={raw!r}>: expected a number", where, raw) from None
        if math.isnan(v):
            raise self.error(f"<{elem.tag} {attr}={raw!r}>: expected a number, got nan", where, raw)
        return v

    def triple(self, elem: ET.Element | None, attr: str, where: str, default: str) -> tuple[float, ...]:
        raw = default if elem is None else elem.get(attr, default)
        try:
            v = tuple(float(x) for x in raw.split())
        except ValueError:
            v = ()
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            raise self.error(f"<{attr}={raw!r}>: expected 3 finite numbers", where, raw)
        return v


def _read(text_or_path: str | os.PathLike[str]) -> tuple[str, str]:
    if isinstance(text_or_path, str) and text_or_path.lstrip().startswith("<"):
        return text_or_path, "<urdf string>"
    if not isinstance(text_or_path, (str, os.PathLike)):
        raise ArgumentTypeError(f"expected URDF text or a file path, got {type(text_or_path).__name__}",
                                key="path_or_xml", value=text_or_path)
    if isinstance(text_or_path, str) and not text_or_path.strip():
        raise ConfigError("path_or_xml: empty; expected URDF text (starting with '<') or a file path",
                          source="<urdf string>")
    p = Path(text_or_path)
    try:
        return p.read_bytes().decode("utf-8"), str(p)
    except FileNotFoundError:
        raise ConfigError("no such URDF file", source=str(p)) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, expected a URDF file", source=str(p)) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text: {exc}", source=str(p)) from exc
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror or exc}", source=str(p)) from exc


def _unlimited(v: float) -> float:
    return math.copysign(math.inf, v) if abs(v) >= DBL_MAX else v


MOVING = ("revolute", "continuous")
KNOWN_TYPES = ("revolute", "continuous", "fixed", "prismatic", "floating", "planar")


@dataclass(frozen=True)
class ImportedRobot:
    """What an importer read: the arm, the plane it moves in, the tip frame, the joints and notes.

    Parameters
    ----------
    arm : PlanarArm
        The planar arm; ``arm.source`` names the file.
    plane : Plane
        The plane of motion in the file's base frame: in-plane unit axes ``e1``, ``e2`` and the
        normal (the joints' axis), each shape (3,). A point ``p`` of the file is at
        ``plane.project(p)`` in the arm's plane.
    tip : str
        The link, frame, site or body taken as the tip.
    joints : tuple of str
        The file's names of the arm's joints, base first.
    notes : tuple of str
        What the importer reinterpreted or left out (also given as warnings by ``from_urdf``).
    """

    arm: PlanarArm
    plane: Plane
    tip: str
    joints: tuple[str, ...]
    notes: tuple[str, ...]


class _Urdf:
    """The parsed document: links, joints (by child), children (by parent) and helpers."""

    def __init__(self, rd: _Reader, root: ET.Element) -> None:
        self.rd = rd
        self.links: dict[str, ET.Element] = {}
        for el in root.findall("link"):
            lname = el.get("name")
            if not lname:
                raise rd.error("a <link> has no name")
            if lname in self.links:
                raise rd.error(f"link {lname!r} is defined twice", f"link {lname!r}")
            self.links[lname] = el
        self.joint_of: dict[str, ET.Element] = {}
        self.children: dict[str, list[ET.Element]] = {k: [] for k in self.links}
        for el in root.findall("joint"):
            where = f"joint {el.get('name', '?')!r}"
            p, c = el.find("parent"), el.find("child")
            if p is None or c is None or p.get("link") not in self.links or c.get("link") not in self.links:
                raise rd.error("expected <parent link=...> and <child link=...> naming defined links", where)
            child = c.get("link", "")
            if child in self.joint_of:
                raise rd.error(f"link {child!r} is the child of two joints", where)
            kind = el.get("type", "")
            if kind not in KNOWN_TYPES:
                raise rd.error(f"type {kind!r}: expected one of {', '.join(KNOWN_TYPES)}", where, kind)
            self.joint_of[child] = el
            self.children[p.get("link", "")].append(el)
        roots = [k for k in self.links if k not in self.joint_of]
        if len(roots) != 1:
            raise rd.error(f"expected one root link (a tree), found {len(roots)}: {', '.join(roots)}")
        self.root = roots[0]

    @staticmethod
    def child(j: ET.Element) -> str:
        return j.find("child").get("link", "")  # type: ignore[union-attr]

    def origin(self, el: ET.Element | None, where: str) -> np.ndarray:
        o = None if el is None else el.find("origin")
        xyz = self.rd.triple(o, "xyz", where, "0 0 0")
        rpy = self.rd.triple(o, "rpy", where, "0 0 0")
        return transform(rpy_matrix(*rpy), np.array(xyz))

    def moving_below(self, link: str) -> list[ET.Element]:
        """Every non-fixed joint in the subtree of ``link``."""
        out = []
        for j in self.children[link]:
            if j.get("type") != "fixed":
                out.append(j)
            out += self.moving_below(self.child(j))
        return out

    def body(self, link: str) -> Body:
        """The inertial of one link, in its frame (massless if it has none)."""
        where = f"link {link!r}"
        inertial = self.links[link].find("inertial")
        if inertial is None:
            return Body.empty()
        mass_el = inertial.find("mass")
        mass = 0.0 if mass_el is None else self.rd.number(mass_el, "value", where)
        msg = check_value(mass, "nonnegative")
        if msg:
            raise self.rd.error(f"mass: {msg}", where, mass)
        ie = inertial.find("inertia")
        vals = {k: (0.0 if ie is None else self.rd.number(ie, k, where, 0.0)) for k in _INERTIA_KEYS}
        for k, v in vals.items():
            if not math.isfinite(v):
                raise self.rd.error(f"inertia {k} = {v!r}: expected a finite number (kg m^2)", where, v)
        inertia = np.array(
            [
                [vals["ixx"], vals["ixy"], vals["ixz"]],
                [vals["ixy"], vals["iyy"], vals["iyz"]],
                [vals["ixz"], vals["iyz"], vals["izz"]],
            ]
        )
        T = self.origin(inertial, where)
        return Body(mass, np.zeros(3), inertia).moved(T)

    def composite(self, link: str, stop: ET.Element | None) -> Body:
        """``link`` with every link fixed to it (not through ``stop``, the chain's next joint)."""
        b = self.body(link)
        for j in self.children[link]:
            if j is stop:
                continue
            if j.get("type") != "fixed":
                raise self.branch([j])
            b = b.plus(self.composite(self.child(j), None).moved(self.origin(j, f"joint {j.get('name')!r}")))
        return b

    def branch(self, joints: list[ET.Element], at: str | None = None) -> ConfigError:
        names = ", ".join(f"{j.get('name')!r} ({j.get('type')})" for j in joints)
        if at is not None:
            return self.rd.error(
                f"branches into joints {names}: expected a serial chain (choose the tip with tip=, or remove "
                "the branch)",
                f"link {at!r}",
            )
        return self.rd.error(
            f"joints {names} are off the chain from {self.root!r} to the tip: a branch; expected a serial "
            "chain of revolute/continuous joints (choose the tip with tip=, or remove the branch)"
        )

    def path_to(self, tip: str) -> list[ET.Element]:
        path = []
        link = tip
        while link in self.joint_of:
            j = self.joint_of[link]
            path.append(j)
            link = j.find("parent").get("link", "")  # type: ignore[union-attr]
        return path[::-1]


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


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


def _joint_fields(rd: _Reader, j: ET.Element, notes: list[str], own: bool) -> dict[str, float]:
    where = f"joint {j.get('name')!r}"
    fields: dict[str, list[float]] = {k: [] for k in ("q_min", "q_max", "tau_max", "qd_max", "viscous", "coulomb")}
    _joint_limits(rd, j, where, fields, notes, own)
    return {k: v[0] for k, v in fields.items()}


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
    >>> robot = read_urdf(to_urdf(PlanarArm.default()))
    >>> robot.tip, robot.joints[0], robot.plane.normal.tolist()
    ('tip', 'joint1', [0.0, 0.0, 1.0])
    """
    text, source = _read(path_or_xml)
    rd = _Reader(source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = exc.position
        raise rd.error(f"malformed XML at line {line}, column {col}: {exc}") from None
    if root.tag != "robot":
        raise rd.error(f"expected a <robot> root element, got <{root.tag}>")
    if any(el.tag.startswith("{http://www.ros.org/wiki/xacro}") for el in root.iter()):
        raise rd.error("is a xacro file (xacro:... macros): expected plain URDF; expand it first with "
                       "`xacro FILE.urdf.xacro > FILE.urdf`")
    doc = _Urdf(rd, root)
    notes: list[str] = []
    own = root.find("peintre")
    tip_link = _choose_tip(doc, tip, notes, quiet=own is not None)
    path = doc.path_to(tip_link)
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
    base = np.eye(4)
    for j in path[: moving_idx[0]]:
        base = _compose(base, doc.origin(j, f"joint {j.get('name')!r}"))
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
    tip_T = np.eye(4)
    for fj in path[moving_idx[-1] + 1 :]:
        tip_T = _compose(tip_T, doc.origin(fj, f"joint {fj.get('name')!r}"))
    if tip is None and tip_link == doc.child(path[moving_idx[-1]]):
        tip_T[:3, 3] = _box_end(rd, doc.links[tip_link], notes)
    g3, g2 = _gravity(rd, gravity, own)
    red = reduce_chain(source, base, joints, tip_T[:3, 3], tip_link, g3, g2)
    notes += red.notes
    _inertia_floor(red.fields, joints, notes)
    if own is None:
        geoms = len(root.findall("link/visual")) + len(root.findall("link/collision"))
        if geoms:
            notes.append(f"{geoms} visual/collision elements ignored (geometry does not enter the dynamics)")
    try:
        arm = PlanarArm(
            name=root.get("name", "arm") if name is None else name,
            source="" if source == "<urdf string>" else source,
            **red.fields,
        )
    except ConfigError as exc:  # e.g. a bad gravity argument: keep the message, add the source
        msg = str(exc).removeprefix(f"{exc.key}: ") if exc.key else str(exc)
        raise ConfigError(msg, source=source, key=exc.key, value=exc.value) from exc
    return ImportedRobot(arm, red.plane, tip_link, tuple(j.name for j in joints), tuple(notes))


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


def _box_end(rd: _Reader, link: ET.Element, notes: list[str]) -> np.ndarray:
    """The end of the last link's visual box along its x axis, when nothing is fixed after it."""
    where = f"link {link.get('name')!r}"
    box = link.find("visual/geometry/box")
    if box is None:
        raise rd.error(
            "is the last link and nothing is fixed to it: cannot tell where the tip is; expected tip=NAME "
            "(a link), a fixed child link, or a visual <box> along the link's x axis",
            where,
        )
    length = rd.triple(box, "size", where, "0 0 0")[0]
    notes.append(f"{where}: the tip taken at the end of its visual box, x = {length!r} m")
    return np.array([length, 0.0, 0.0])


def _width(rd: _Reader, link: ET.Element) -> float:
    where = f"link {link.get('name')!r}"
    box = link.find("visual/geometry/box")
    if box is not None:
        w = rd.triple(box, "size", where, "0 0 0")[1]
        return w if check_value(w, "positive") is None else DEFAULT_WIDTH
    cyl = link.find("visual/geometry/cylinder")
    if cyl is not None:
        r = rd.number(cyl, "radius", where, DEFAULT_WIDTH / 2)
        return 2 * r if check_value(r, "positive") is None else DEFAULT_WIDTH
    return DEFAULT_WIDTH


def _rotor_inertias(rd: _Reader, own: ET.Element | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for el in [] if own is None else own.findall("joint"):
        where = f"<peintre><joint name={el.get('name')!r}>"
        v = rd.number(el, "rotor_inertia", where, 0.0)
        msg = check_value(v, "nonnegative")
        if msg:
            raise rd.error(f"rotor_inertia: {msg} (kg m^2)", where, v)
        out[el.get("name", "")] = v
    return out


def _gravity(rd: _Reader, gravity: Any, own: ET.Element | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(g in the base frame, None)`` or ``(None, g in the plane)`` from the keyword or the file."""
    if gravity is None and own is not None and own.get("gravity") is not None:
        try:
            gravity = [float(x) for x in own.get("gravity", "").split()]
        except ValueError:
            raise rd.error(f"<peintre gravity={own.get('gravity')!r}>: expected 2 numbers", "gravity") from None
    if gravity is None:
        return np.array([0.0, 0.0, -9.81]), None
    try:
        g = np.array(gravity, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        g = np.array([math.nan])
    if g.shape == (2,):
        return None, g
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise rd.error(
            f"expected 3 finite numbers (in the file's base frame) or 2 (in the plane), in m/s^2, got {gravity!r}",
            "gravity",
            gravity,
        )
    return g, None


def _inertia_floor(fields: dict[str, Any], joints: list[MovingJoint], notes: list[str]) -> None:
    """A link with no inertia about the axis gets 1e-12 kg m^2 (M stays definite), with a note."""
    inertia = fields["inertia"]
    for i, v in enumerate(inertia):
        if not v > 0:
            if v < -1e-12:
                raise ConfigError(
                    f"inertia about the joint axis {v!r} kg m^2 < 0: expected a physical inertia tensor",
                    key=f"link {joints[i].link!r}",
                )
            inertia[i] = 1e-12
            notes.append(f"link {joints[i].link!r} has no inertia about the joint axis: 1e-12 kg m^2 used")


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
    >>> arm = PlanarArm.default()
    >>> from_urdf(to_urdf(arm)) == arm
    True
    """
    robot = read_urdf(path_or_xml, tip=tip, gravity=gravity, name=name)
    for note in robot.notes:
        warnings.warn(f"{robot.arm.source}: {note}", UrdfWarning, stacklevel=2)
    return robot.arm


def _joint_limits(
    rd: _Reader, j: ET.Element, where: str, fields: dict[str, list[float]], notes: list[str], own: bool
) -> None:
    lim = j.find("limit")
    revolute = j.get("type") == "revolute"
    if revolute and lim is None:
        raise rd.error("a revolute joint needs a <limit> (use type continuous for no limits)", where)
    lo, hi = -math.inf, math.inf
    effort = velocity = math.inf
    if lim is not None:
        if revolute:  # URDF: lower and upper default to 0
            lo = _unlimited(rd.number(lim, "lower", where, 0.0))
            hi = _unlimited(rd.number(lim, "upper", where, 0.0))
            if lo > hi:
                raise rd.error(f"lower = {lo!r} > upper = {hi!r}: expected lower <= upper", where, lo)
            if lo == hi == 0.0 and not own:  # peintre's own files mean a locked joint
                notes.append(f"{where}: lower = upper = 0 (an exporter's placeholder) read as no limit")
                lo, hi = -math.inf, math.inf
        effort = _unlimited(rd.number(lim, "effort", where, math.inf))
        velocity = _unlimited(rd.number(lim, "velocity", where, math.inf))
        for attr, v in (("effort", effort), ("velocity", velocity)):
            if v == 0:
                notes.append(f"{where}: {attr} = 0 read as no limit")
            elif v < 0:
                raise rd.error(f"{attr} = {v!r}: expected a positive limit", where, v)
        effort = math.inf if effort == 0 else effort
        velocity = math.inf if velocity == 0 else velocity
    fields["q_min"].append(lo)
    fields["q_max"].append(hi)
    fields["tau_max"].append(effort)
    fields["qd_max"].append(velocity)
    dyn = j.find("dynamics")
    for key, attr in (("viscous", "damping"), ("coulomb", "friction")):
        v = 0.0 if dyn is None else rd.number(dyn, attr, where, 0.0)
        msg = check_value(v, "nonnegative")
        if msg:
            raise rd.error(f"<dynamics {attr}>: {msg}", where, v)
        fields[key].append(v)
