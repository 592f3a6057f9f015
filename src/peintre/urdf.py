"""URDF export and import of planar arms (for Pinocchio, MuJoCo, ROS tools and viewers).

Export (:func:`to_urdf`): a ``base_link``, one link per bar (``link1`` ... ``linkN``) drawn as a box
``l x w x w`` along its x-axis, revolute joints about z (``joint1`` ... ``jointN``) with origin
``(l_{i-1}, 0, 0)`` in the parent link frame, and a massless ``tip`` link fixed at ``(l_N, 0, 0)``.
Each link's inertial frame sits at ``(com, 0, 0)``; its inertia is that of a square-section bar:
``ixx = m w^2 / 6`` (about the bar's own axis), ``iyy = izz = I`` (the arm's inertia about the CoM).
Joints with finite position limits are ``revolute``, the others ``continuous``; friction is written
as ``<dynamics damping="viscous" friction="coulomb"/>``.

URDF has no infinity (urdfdom, used by Pinocchio, refuses ``inf``), so a missing limit of a joint
that has one (for example ``tau_max = inf`` on a revolute joint) is written as the largest double,
``1.7976931348623157e+308``, which :func:`from_urdf` reads back as ``inf``. Gravity is not part of
URDF: :func:`from_urdf` takes it as a keyword.

Import (:func:`from_urdf`) accepts planar serial chains of revolute/continuous joints about +z
and refuses anything else with an error naming the joint or link.
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArgumentTypeError, ConfigError
from .io import atomic_write_text
from .model import PlanarArm, check_value

__all__ = ["UrdfWarning", "to_urdf", "save_urdf", "from_urdf"]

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
        A URDF document; ``from_urdf(to_urdf(arm), gravity=arm.gravity) == arm`` bitwise.

    Notes
    -----
    Joint i has origin ``(l_{i-1}, 0, 0)`` (``l_0 = 0``) in link i-1 and axis ``(0, 0, 1)``;
    link i's inertial origin is ``(c_i, 0, 0)`` with ``ixx = m_i w_i^2 / 6``, ``iyy = izz = I_i``.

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
    ET.SubElement(robot, "link", name="base_link")
    parent = "base_link"
    for i in range(arm.n):
        l, m, w = float(arm.lengths[i]), float(arm.masses[i]), float(arm.width[i])
        c, inertia = float(arm.com[i]), float(arm.inertia[i])
        link = ET.SubElement(robot, "link", name=f"link{i + 1}")
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_xyz(c, 0.0, 0.0), rpy="0 0 0")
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
        shift = 0.0 if i == 0 else float(arm.lengths[i - 1])
        ET.SubElement(joint, "origin", xyz=_xyz(shift, 0.0, 0.0), rpy="0 0 0")
        ET.SubElement(joint, "axis", xyz="0 0 1")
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

    def plain_origin(self, elem: ET.Element, where: str, what: str) -> float:
        """The x of an ``<origin>`` child that must be ``(x, 0, 0)`` with zero rotation."""
        origin = elem.find("origin")
        xyz = self.triple(origin, "xyz", where, "0 0 0")
        rpy = self.triple(origin, "rpy", where, "0 0 0")
        if abs(xyz[1]) > _ZERO_TOL or abs(xyz[2]) > _ZERO_TOL or any(abs(a) > _ZERO_TOL for a in rpy):
            raise self.error(
                f"{what} origin xyz={' '.join(map(repr, xyz))} rpy={' '.join(map(repr, rpy))}: expected "
                "(x, 0, 0) along the parent link with zero rotation (a planar arm in the x-y plane)",
                where,
            )
        return xyz[0]


def _unlimited(v: float) -> float:
    return math.copysign(math.inf, v) if abs(v) >= DBL_MAX else v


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


def from_urdf(
    path_or_xml: str | os.PathLike[str],
    *,
    gravity: Any = (0.0, -9.81),
    name: str | None = None,
) -> PlanarArm:
    """Import a planar serial arm from URDF.

    Parameters
    ----------
    path_or_xml : str or path-like
        A URDF file, or URDF text (a string starting with ``<``).
    gravity : array_like, shape (2,), optional
        Gravity in the plane (m/s^2); URDF does not hold it. Default ``(0, -9.81)``.
    name : str, optional
        The arm's name. Default: the ``<robot name>``.

    Returns
    -------
    PlanarArm
        Lengths from the joint origins (the last one from the first fixed joint after the last
        moving joint, or else the last link's visual box), masses, CoM offsets and ``izz`` from the
        inertials, widths from the visual boxes (default 0.05 m), limits, and
        ``damping``/``friction`` as viscous/Coulomb friction.

    Raises
    ------
    ConfigError
        Malformed XML (with line and column); a branch; a joint that is not revolute/continuous
        (fixed joints are accepted only before the first or after the last moving joint); an
        axis other than +z; an origin that is not ``(x, 0, 0)`` with zero rotation; missing or
        non-planar inertial data. The message names the joint or link.

    Notes
    -----
    ``effort`` or ``velocity`` of 0, or of at least the largest double, mean "no limit"
    (a 0 also gives a :class:`UrdfWarning`).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> from_urdf(to_urdf(arm)) == arm
    True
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

    links: dict[str, ET.Element] = {}
    for el in root.findall("link"):
        lname = el.get("name")
        if not lname:
            raise rd.error("a <link> has no name")
        if lname in links:
            raise rd.error(f"link {lname!r} is defined twice", f"link {lname!r}")
        links[lname] = el
    joints: dict[str, ET.Element] = {}  # by child link
    children: dict[str, list[ET.Element]] = {k: [] for k in links}
    for el in root.findall("joint"):
        jname = el.get("name", "?")
        where = f"joint {jname!r}"
        p, c = el.find("parent"), el.find("child")
        if p is None or c is None or p.get("link") not in links or c.get("link") not in links:
            raise rd.error("expected <parent link=...> and <child link=...> naming defined links", where)
        child = c.get("link", "")
        if child in joints:
            raise rd.error(f"link {child!r} is the child of two joints", where)
        joints[child] = el
        children[p.get("link", "")].append(el)
    roots = [k for k in links if k not in joints]
    if len(roots) != 1:
        raise rd.error(f"expected one root link (a tree), found {len(roots)}: {', '.join(roots)}")

    chain: list[ET.Element] = []
    current = roots[0]
    while children[current]:
        if len(children[current]) > 1:
            names = ", ".join(repr(j.get("name")) for j in children[current])
            raise rd.error(f"branches into joints {names}: expected a serial chain", f"link {current!r}")
        j = children[current][0]
        chain.append(j)
        current = j.find("child").get("link", "")  # type: ignore[union-attr]

    kinds = [j.get("type", "") for j in chain]
    moving = [k for k, t in enumerate(kinds) if t in ("revolute", "continuous")]
    for j, t in zip(chain, kinds, strict=True):
        if t not in ("revolute", "continuous", "fixed"):
            raise rd.error(
                f"type {t!r} is not supported: expected revolute or continuous joints about z "
                "(and fixed joints before the first or after the last)",
                f"joint {j.get('name')!r}",
                t,
            )
    if not moving:
        raise rd.error("no revolute or continuous joint: expected a chain of at least one")
    first, last = moving[0], moving[-1]
    for k in range(first, last + 1):
        if kinds[k] == "fixed":
            raise rd.error(
                "a fixed joint between moving joints is not supported: merge its links",
                f"joint {chain[k].get('name')!r}",
            )
    for k in range(first):
        j = chain[k]
        x = rd.plain_origin(j, f"joint {j.get('name')!r}", "fixed base joint")
        if abs(x) > _ZERO_TOL:
            raise rd.error(
                f"fixed base joint origin x = {x!r}: expected 0 (the base at the origin)", f"joint {j.get('name')!r}"
            )

    lengths: list[float] = []
    fields: dict[str, list[float]] = {
        k: []
        for k in ("masses", "com", "inertia", "width", "q_min", "q_max", "qd_max", "tau_max", "viscous", "coulomb")
    }
    for idx, k in enumerate(moving):
        j = chain[k]
        where = f"joint {j.get('name')!r}"
        x = rd.plain_origin(j, where, "joint")
        if idx == 0:
            if abs(x) > _ZERO_TOL:
                raise rd.error(f"first joint origin x = {x!r}: expected 0 (the base joint at the origin)", where)
        else:
            if not (x > 0 and math.isfinite(x)):
                raise rd.error(f"origin x = {x!r}: expected a positive link length (m)", where, x)
            lengths.append(x)
        axis = rd.triple(j.find("axis"), "xyz", where, "1 0 0")
        if np.linalg.norm(np.subtract(axis, (0.0, 0.0, 1.0))) > _ZERO_TOL:
            raise rd.error(f"axis {' '.join(map(repr, axis))}: expected 0 0 1 (every joint about +z)", where)
        _joint_limits(rd, j, where, fields)
        _link_inertial(rd, links[j.find("child").get("link", "")], fields)  # type: ignore[union-attr]

    last_link = links[chain[last].find("child").get("link", "")]  # type: ignore[union-attr]
    if last + 1 < len(chain):
        tipj = chain[last + 1]
        l_tip = rd.plain_origin(tipj, f"joint {tipj.get('name')!r}", "tip joint")
        where = f"joint {tipj.get('name')!r}"
        for k in range(last + 1, len(chain)):
            lk = links[chain[k].find("child").get("link", "")]  # type: ignore[union-attr]
            mass = lk.find("inertial/mass")
            if mass is not None and rd.number(mass, "value", f"link {lk.get('name')!r}") != 0:
                raise rd.error(
                    "has mass but is fixed beyond the last moving joint: merge it into the last link",
                    f"link {lk.get('name')!r}",
                )
    else:
        where = f"link {last_link.get('name')!r}"
        box = last_link.find("visual/geometry/box")
        if box is None:
            raise rd.error(
                "cannot tell the length of the last link: expected a fixed tip joint after it (or a visual <box>)",
                where,
            )
        l_tip = rd.triple(box, "size", where, "0 0 0")[0]
    if not (l_tip > 0 and math.isfinite(l_tip)):
        raise rd.error(f"last link length {l_tip!r}: expected a positive length (m)", where, l_tip)
    lengths.append(l_tip)

    try:
        return PlanarArm(
            lengths=np.array(lengths),
            gravity=gravity,
            name=root.get("name", "arm") if name is None else name,
            **{k: np.array(v) for k, v in fields.items()},
        )
    except ConfigError as exc:  # e.g. a bad gravity argument: keep the message, add the source
        msg = str(exc).removeprefix(f"{exc.key}: ") if exc.key else str(exc)
        raise ConfigError(msg, source=source, key=exc.key, value=exc.value) from exc


def _joint_limits(rd: _Reader, j: ET.Element, where: str, fields: dict[str, list[float]]) -> None:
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
        effort = _unlimited(rd.number(lim, "effort", where, math.inf))
        velocity = _unlimited(rd.number(lim, "velocity", where, math.inf))
        for attr, v in (("effort", effort), ("velocity", velocity)):
            if v == 0:
                warnings.warn(f"{rd.source}: {where}: {attr} = 0 read as no limit", UrdfWarning, stacklevel=4)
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


def _link_inertial(rd: _Reader, link: ET.Element, fields: dict[str, list[float]]) -> None:
    where = f"link {link.get('name')!r}"
    inertial = link.find("inertial")
    if inertial is None:
        raise rd.error("has no <inertial>: expected its mass, CoM origin and inertia", where)
    mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
    if mass_el is None or inertia_el is None:
        raise rd.error("<inertial> needs a <mass> and an <inertia>", where)
    mass = rd.number(mass_el, "value", where)
    msg = check_value(mass, "nonnegative")
    if msg:
        raise rd.error(f"mass: {msg}", where, mass)
    com = rd.plain_origin(inertial, where, "inertial")
    izz = rd.number(inertia_el, "izz", where)
    msg = check_value(izz, "positive")
    if msg:
        raise rd.error(f"izz: {msg} (kg m^2)", where, izz)
    box = link.find("visual/geometry/box")
    width = DEFAULT_WIDTH
    if box is not None:
        width = rd.triple(box, "size", where, "0 0 0")[1]
        if check_value(width, "positive"):
            width = DEFAULT_WIDTH
    fields["masses"].append(mass)
    fields["com"].append(com)
    fields["inertia"].append(izz)
    fields["width"].append(width)
