"""Reading a URDF document: the text or file, the XML tree (links, joints, origins, inertials) and
each joint's limits and friction, with errors that name the file, the element and what was expected.

Internal to :mod:`peintre.description.urdf`; :mod:`~peintre.description.urdf.chain` builds the arm from what is
read here.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from ..._validate import body_physics
from ...errors import ArgumentTypeError, ConfigError
from ...model import check_value
from ..chain3d import Body, plane_gravity, rpy_matrix, transform
from .export import DBL_MAX

DEFAULT_WIDTH = 0.05
URDF_STRING = "<urdf string>"  #: the source named for URDF given as text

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
        return text_or_path, URDF_STRING
    if not isinstance(text_or_path, (str, os.PathLike)):
        raise ArgumentTypeError(f"expected URDF text or a file path, got {type(text_or_path).__name__}",
                                key="path_or_xml", value=text_or_path)
    if isinstance(text_or_path, str) and not text_or_path.strip():
        raise ConfigError("path_or_xml: empty; expected URDF text (starting with '<') or a file path",
                          source=URDF_STRING)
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


def _root(rd: _Reader, text: str) -> ET.Element:
    """The ``<robot>`` element of plain URDF text (malformed XML and xacro refused)."""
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
    return root


def _unlimited(v: float) -> float:
    return math.copysign(math.inf, v) if abs(v) >= DBL_MAX else v


MOVING = ("revolute", "continuous")
KNOWN_TYPES = ("revolute", "continuous", "fixed", "prismatic", "floating", "planar")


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
        impossible = body_physics(mass, inertia)  # the rule of every robot file (MJCF and TOML too)
        if impossible:
            raise self.rd.error(f"<inertial>: {impossible}", where, inertia.tolist())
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


def _joint_fields(rd: _Reader, j: ET.Element, notes: list[str], own: bool) -> dict[str, float]:
    where = f"joint {j.get('name')!r}"
    fields: dict[str, list[float]] = {k: [] for k in ("q_min", "q_max", "tau_max", "qd_max", "viscous", "coulomb")}
    _joint_limits(rd, j, where, fields, notes, own)
    return {k: v[0] for k, v in fields.items()}


def _box_end(rd: _Reader, link: ET.Element, notes: list[str], joint: str) -> np.ndarray:
    """The tip of a last link that nothing is fixed to: the end of its visual box along its x axis, or, without
    a box, the link's own origin (joint ``joint``): a last link of zero length, which the dynamics need no more."""
    where = f"link {link.get('name')!r}"
    box = link.find("visual/geometry/box")
    if box is None:
        notes.append(f"{where} is the last link and nothing is fixed to it: the tip is taken at its joint "
                     f"{joint!r} (a last link of zero length; give tip=NAME, or fix a child link, for a tool point)")
        return np.zeros(3)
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
    return plane_gravity(gravity, rd.source, "the file's base frame")


def _joint_limits(
    rd: _Reader, j: ET.Element, where: str, fields: dict[str, list[float]], notes: list[str], own: bool
) -> None:
    lim = j.find("limit")
    revolute = j.get("type") in ("revolute", "prismatic")  # URDF: both need a <limit>
    if revolute and lim is None:
        raise rd.error(f"a {j.get('type')} joint needs a <limit> (use type continuous for no limits)", where)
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
