"""Robot files: a :class:`~peintre.model.PlanarArm` written as TOML, validated at load time.

A robot file holds a ``name``, an optional ``gravity`` and one ``[[link]]`` table per link, base
first::

    name = "peintre-4r"
    gravity = [0.0, -9.81]   # m/s^2, optional (default: a vertical plane, g along -y)
    base = [0.0, 0.0]        # m, optional: position of the first joint in the plane
    base_angle = 0.0         # rad, optional: angle of the base frame's x axis

    [[link]]
    length = 0.8             # m, required
    mass = 4.0               # kg, required
    width = 0.05             # m, optional (default 0.05)
    com = 0.4                # m from the joint along the link, optional (default length / 2)
    inertia = 0.2141666      # kg m^2 about the CoM, optional (default mass (length^2 + width^2) / 12)
    q_min = -3.0             # rad, optional; or q_min_deg = -170 (never both)
    q_max = 3.0              # rad, optional; or q_max_deg
    qd_max = 2.0             # rad/s, optional; or qd_max_deg (deg/s)
    tau_max = 50.0           # N m, optional
    viscous = 0.1            # N m s/rad, optional (default 0)
    coulomb = 0.05           # N m, optional (default 0)
    offset = 0.0             # rad, optional: joint zero offset (or offset_deg); default 0
    com_across = 0.0         # m, optional: CoM across the link (left of it); default 0
    rotor_inertia = 0.0      # kg m^2, optional: reflected motor inertia added to M_ii; default 0
    axis_sign = 1            # optional: -1 if the joint turns about -z (link i by -q_i); default 1

Link i points at ``base_angle + sum_{j <= i} (axis_sign_j q_j + offset_j)``. Omitted limits mean "no limit" (``inf``
is accepted too). Every error is a
:class:`~peintre.errors.ConfigError` naming the file, the key path (``link[2].mass``, links
counted from 0), the bad value and what was expected; a suspicious value (a CoM outside the link,
a gravity that is neither 0 nor Earth's) gives a :class:`RobotFileWarning`.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ._chain3d import build_arm
from .errors import ArgumentTypeError, ConfigError, UnknownNameError
from .io import atomic_write_text
from .model import PlanarArm, bar_inertia, check_value, value_error

__all__ = [
    "RobotFileWarning",
    "REFERENCE_ROBOT",
    "ROBOTS_DIR",
    "shipped_robots",
    "load_robot",
    "save_robot",
    "robot_to_toml",
    "robot_from_toml",
]

#: Folder of the robot files shipped with peintre.
ROBOTS_DIR = Path(__file__).parent / "robots"

#: The reference arm of the study as a robot file: ``load_robot(REFERENCE_ROBOT) == PlanarArm.default()``.
REFERENCE_ROBOT = ROBOTS_DIR / "reference.toml"


class RobotFileWarning(UserWarning):
    """A robot file value that is legal but probably a mistake (CoM outside its link, odd gravity)."""


TOP_KEYS = ("name", "gravity", "base", "base_angle", "link")

#: key in a [[link]] table -> (PlanarArm field, rule of peintre.model.check_value, unit).
LINK_KEYS: dict[str, tuple[str, str, str]] = {
    "length": ("lengths", "positive", "m"),
    "mass": ("masses", "nonnegative", "kg"),
    "width": ("width", "positive", "m"),
    "com": ("com", "finite", "m"),
    "inertia": ("inertia", "positive", "kg m^2"),
    "q_min": ("q_min", "angle_min", "rad"),
    "q_max": ("q_max", "angle_max", "rad"),
    "qd_max": ("qd_max", "positive_or_inf", "rad/s"),
    "tau_max": ("tau_max", "positive_or_inf", "N m"),
    "viscous": ("viscous", "nonnegative", "N m s/rad"),
    "coulomb": ("coulomb", "nonnegative", "N m"),
    "offset": ("offsets", "finite", "rad"),
    "com_across": ("com_across", "finite", "m"),
    "rotor_inertia": ("rotor_inertia", "nonnegative", "kg m^2"),
    "axis_sign": ("axis_sign", "sign", "1"),
}
#: Keys that may be given in degrees instead, with a ``_deg`` suffix.
DEGREE_KEYS = ("q_min", "q_max", "qd_max", "offset")
REQUIRED_LINK_KEYS = ("length", "mass")
DEFAULT_WIDTH = 0.05

_G_EARTH, _G_TOL = 9.8, 0.1


# -- locating a key in the text, for messages ------------------------------------------------
_LINK_HEADER = re.compile(r"^\s*\[\[\s*link\s*\]\]")
_TABLE_HEADER = re.compile(r"^\s*\[")


def _key_line(text: str, key: str, link: int | None) -> int | None:
    """1-based line of ``key`` (inside the ``link``-th ``[[link]]`` table if given), or None."""
    pat = re.compile(rf"^\s*(?:{re.escape(key)}|\"{re.escape(key)}\")\s*=")
    section = -1  # -1: top level before any table; k: inside the k-th [[link]]; None: other table
    current: int | None = -1
    for no, line in enumerate(text.splitlines(), 1):
        if _LINK_HEADER.match(line):
            section += 1
            current = section
            continue
        if _TABLE_HEADER.match(line):
            current = None
            continue
        if pat.match(line) and current == (-1 if link is None else link):
            return no
    return None


def _caller_stacklevel() -> int:
    """The ``stacklevel`` that points a warning at the first frame outside this module."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename == __file__:
        frame, level = frame.f_back, level + 1
    return level


def _link_header_line(text: str, link: int) -> int | None:
    """1-based line of the ``link``-th ``[[link]]`` header, or None."""
    k = -1
    for no, line in enumerate(text.splitlines(), 1):
        if _LINK_HEADER.match(line):
            k += 1
            if k == link:
                return no
    return None


class _Ctx:
    """Where the values come from: the file name and its text (for line numbers)."""

    def __init__(self, source: str, text: str) -> None:
        self.source = source
        self.text = text

    def where(self, key: str, link: int | None) -> str:
        leaf = re.sub(r"\[\d+\]$", "", key.rsplit(".", 1)[-1])  # gravity[1] -> gravity
        line = _key_line(self.text, leaf, link) if key else None
        if line:
            return f" (line {line})"
        header = _link_header_line(self.text, link) if link is not None else None
        return f" (in the [[link]] table at line {header})" if header else ""

    def error(self, message: str, key: str, value: Any = None, *, link: int | None = None,
              cls: type[ConfigError] = ConfigError) -> ConfigError:
        return cls(message + self.where(key, link), source=self.source, key=key, value=value)

    def warn(self, message: str, key: str, *, link: int | None = None) -> None:
        msg = f"{self.source}: {key}: {message}{self.where(key, link)}"
        warnings.warn(msg, RobotFileWarning, stacklevel=_caller_stacklevel())


def _did_you_mean(key: str, known: tuple[str, ...] | list[str]) -> str:
    if key.endswith("_rad") and key[:-4] in known:
        return f"unknown key {key!r}; did you mean {key[:-4]!r}? (radians are the default unit)"
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key {key!r}{hint} Expected one of: {', '.join(known)}"


def _number(ctx: _Ctx, value: Any, rule: str, key: str, unit: str, link: int | None) -> float:
    msg = check_value(value, rule)
    if msg:
        raise ctx.error(f"{msg}; unit {unit}", key, value, link=link, cls=value_error(value))
    return float(value)


def _parse_link(ctx: _Ctx, i: int, table: Any) -> dict[str, float]:
    path = f"link[{i}]"
    if not isinstance(table, dict):
        raise ctx.error(f"expected a table of link parameters, got {table!r}", path, table)
    known = [*LINK_KEYS, *(k + "_deg" for k in DEGREE_KEYS)]
    for key in table:
        if key not in known:
            raise ctx.error(_did_you_mean(key, known), f"{path}.{key}", table[key], link=i, cls=UnknownNameError)
    for key in REQUIRED_LINK_KEYS:
        if key not in table:
            raise ctx.error(
                f"missing required key {key!r} ({LINK_KEYS[key][2]}); this [[link]] table has "
                f"{', '.join(table) or 'no keys'}",
                f"{path}.{key}",
                link=i,
            )
    out: dict[str, float] = {}
    for key, (_, rule, unit) in LINK_KEYS.items():
        deg_key = key + "_deg"
        if key in DEGREE_KEYS and deg_key in table:
            if key in table:
                raise ctx.error(
                    f"both {key} (rad) and {deg_key} (degrees) are given: units are explicit, give one",
                    f"{path}.{deg_key}",
                    table[deg_key],
                    link=i,
                )
            deg = _number(ctx, table[deg_key], rule, f"{path}.{deg_key}", "deg" + unit[3:], i)
            out[key] = math.radians(deg)
        elif key in table:
            out[key] = _number(ctx, table[key], rule, f"{path}.{key}", unit, i)
    if out.get("q_min", -math.inf) > out.get("q_max", math.inf):
        qmin_key = "q_min" if "q_min" in table else "q_min_deg"
        raise ctx.error(
            f"q_min = {out['q_min']!r} rad > q_max = {out['q_max']!r} rad: expected q_min <= q_max",
            f"{path}.{qmin_key}",
            out["q_min"],
            link=i,
        )
    return out


def _parse(data: dict[str, Any], ctx: _Ctx, default_name: str) -> PlanarArm:
    for key in data:
        if key not in TOP_KEYS:
            raise ctx.error(_did_you_mean(key, TOP_KEYS), key, data[key], cls=UnknownNameError)
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ctx.error(f"expected a string, got {name!r} ({type(name).__name__})", "name", name)
    gravity = _parse_gravity(data, ctx)
    base = _parse_base(data, ctx)
    parsed = _parse_links(data, ctx)
    fields = _link_fields(parsed, ctx)
    return build_arm(name, ctx.source, {"gravity": gravity, **base, **fields}, from_text="<string>")


def _parse_gravity(data: dict[str, Any], ctx: _Ctx) -> list[float] | None:
    """``gravity = [gx, gy]`` (m/s^2), with a warning when its norm is neither 0 nor Earth's."""
    if "gravity" not in data:
        return None
    g = data["gravity"]
    if not isinstance(g, list) or len(g) != 2:
        raise ctx.error(f"expected 2 numbers [gx, gy] in m/s^2, got {g!r}", "gravity", g)
    gravity = [_number(ctx, v, "finite", f"gravity[{k}]", "m/s^2", None) for k, v in enumerate(g)]
    norm = math.hypot(*gravity)
    if norm != 0.0 and abs(norm - _G_EARTH) > _G_TOL + 1e-12:  # 1e-12: 9.7 is inside
        ctx.warn(f"|g| = {norm:g} m/s^2 is neither 0 nor Earth's (9.8 +- 0.1); check the units", "gravity")
    return gravity


def _parse_links(data: dict[str, Any], ctx: _Ctx) -> list[dict[str, float]]:
    """The ``[[link]]`` tables, each checked (see :func:`_parse_link`)."""
    links = data.get("link")
    if links is None:
        raise ctx.error("no links: expected at least one [[link]] table", "link")
    if isinstance(links, dict):
        raise ctx.error("expected an array of tables, written [[link]] (double brackets), got [link]", "link")
    if not isinstance(links, list):
        raise ctx.error(f"expected an array of [[link]] tables, got {links!r}", "link", links)
    if not links:
        raise ctx.error("no links: expected at least one [[link]] table", "link", links)
    return [_parse_link(ctx, i, t) for i, t in enumerate(links)]


def _link_fields(parsed: list[dict[str, float]], ctx: _Ctx) -> dict[str, Any]:
    """PlanarArm's per-link arrays, a missing value filled with its default (a CoM off its link warned)."""
    n = len(parsed)
    lengths = np.array([p["length"] for p in parsed])
    masses = np.array([p["mass"] for p in parsed])
    width = np.array([p.get("width", DEFAULT_WIDTH) for p in parsed])
    # Defaults exactly as PlanarArm.from_bars computes them (bitwise).
    com_default = lengths / 2
    inertia_default = bar_inertia(masses, lengths, width)
    inertia_default = np.where(inertia_default > 0, inertia_default, 1e-12)
    fill = {
        "com": com_default,
        "inertia": inertia_default,
        "q_min": -math.inf,
        "q_max": math.inf,
        "qd_max": math.inf,
        "tau_max": math.inf,
        "viscous": 0.0,
        "coulomb": 0.0,
        "offset": 0.0,
        "com_across": 0.0,
        "rotor_inertia": 0.0,
        "axis_sign": 1.0,
    }
    fields: dict[str, Any] = {"lengths": lengths, "masses": masses, "width": width}
    for key, default in fill.items():
        d = np.broadcast_to(default, (n,))
        values = [p[key] if key in p else float(d[i]) for i, p in enumerate(parsed)]
        fields[LINK_KEYS[key][0]] = np.array(values)
    for i, c in enumerate(fields["com"]):
        if not 0.0 <= c <= lengths[i]:
            ctx.warn(
                f"CoM {float(c)!r} m is outside the link: expected 0 <= com <= length = {float(lengths[i])!r} m",
                f"link[{i}].com",
                link=i,
            )
    return fields


def _parse_base(data: dict[str, Any], ctx: _Ctx) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if "base" in data:
        b = data["base"]
        if not isinstance(b, list) or len(b) != 2:
            raise ctx.error(f"expected 2 numbers [x, y] in m, got {b!r}", "base", b)
        out["base_position"] = [_number(ctx, v, "finite", f"base[{k}]", "m", None) for k, v in enumerate(b)]
    if "base_angle" in data:
        out["base_angle"] = _number(ctx, data["base_angle"], "finite", "base_angle", "rad", None)
    return out


# Alike on purpose: robot_from_toml and load_robot share the numpydoc Returns/Raises sections (one error
# contract for text and files), not code.
def robot_from_toml(text: str, *, source: str = "<string>", name: str = "arm") -> PlanarArm:
    """Parse a robot file's text.

    Parameters
    ----------
    text : str
        TOML text in the robot-file format (see the module docstring).
    source : str, optional
        Where the text came from, for messages.
    name : str, optional
        Name used when the text has no ``name`` key.

    Returns
    -------
    PlanarArm

    Raises
    ------
    ConfigError
        Malformed TOML (with the line and column), an unknown key (with a "did you mean"), a
        missing or mistyped value, a value out of range.

    Examples
    --------
    >>> arm = robot_from_toml('name = "pendulum"\\n[[link]]\\nlength = 1.0\\nmass = 2.0\\n')
    >>> arm.n, float(arm.com[0]), arm.name
    (1, 0.5, 'pendulum')
    """
    if not isinstance(text, str):
        raise ArgumentTypeError(
            f"expected the TOML text as a str, got {type(text).__name__} (use load_robot for a file)",
            key="text",
            value=text,
        )
    ctx = _Ctx(source, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"line (\d+)", msg)
        shown = ""
        if m:
            lines = text.splitlines()
            k = int(m.group(1))
            if 1 <= k <= len(lines):
                shown = f"\n    {k} | {lines[k - 1]}"
        raise ConfigError(f"malformed TOML: {msg}{shown}", source=source) from exc
    return _parse(data, ctx, name)


def shipped_robots() -> dict[str, Path]:
    """The robot files shipped with peintre, by name (the file stem).

    Examples
    --------
    >>> "reference" in shipped_robots()
    True
    """
    return {p.stem: p for p in sorted(ROBOTS_DIR.glob("*.toml"))}


# Alike on purpose: the numpydoc Returns/Raises sections of robot_from_toml (text and files, one contract).
def load_robot(path: str | os.PathLike[str], **kwargs: Any) -> PlanarArm:
    """Load a robot file (TOML, URDF or MJCF, told apart by content), or a shipped robot by name.

    Parameters
    ----------
    path : str or path-like
        A TOML robot file, a URDF (``<robot>``) or MJCF (``<mujoco>``) file whatever its suffix, or
        the name of a shipped robot (``"reference"``, see :func:`shipped_robots`) when no such file
        exists.
    **kwargs
        Options of :func:`peintre.urdf.from_urdf` / :func:`peintre.mjcf.from_mjcf` (``tip=``,
        ``gravity=``) for an XML file.

    Returns
    -------
    PlanarArm

    Raises
    ------
    ConfigError
        The file does not exist or cannot be read, or is not a valid robot file; the message names
        the file, the key path and line, the bad value and what was expected.

    Notes
    -----
    Defaults follow :meth:`PlanarArm.from_bars`: ``com = l / 2``, ``I = m (l^2 + w^2) / 12``.

    Examples
    --------
    >>> load_robot(REFERENCE_ROBOT) == PlanarArm.default()
    True
    >>> load_robot("reference").name
    'peintre-4r'
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(f"expected a robot file path or a shipped robot name, got {type(path).__name__}",
                                key="path", value=path)
    p = Path(path)
    if not p.is_file():
        shipped = shipped_robots()
        if isinstance(path, str) and path in shipped:
            p = shipped[path]
        else:
            what = "is a directory" if p.is_dir() else "no such file"
            raise ConfigError(
                f"{what}; expected a TOML robot file or a shipped robot name ({', '.join(shipped)})",
                source=str(path),
            )
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text: {exc}", source=str(p)) from exc
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror or exc}", source=str(p)) from exc
    kind = robot_file_kind(text)
    if kind == "urdf":
        from .urdf import from_urdf

        return from_urdf(p, **kwargs)
    if kind == "mjcf":
        from .mjcf import from_mjcf

        return from_mjcf(p, **kwargs)
    if kind == "xml":
        root = _XML_ROOT.match(text[text.find("<", text.find("?>") + 1 if "?>" in text else 0):])
        raise ConfigError(
            f"XML with root <{root.group(1) if root else '?'}>: expected <robot> (URDF) or <mujoco> (MJCF)",
            source=str(p),
        )
    if kwargs:
        raise ConfigError(
            f"options {', '.join(sorted(kwargs))} apply to URDF/MJCF imports only, not to a TOML robot file",
            source=str(p),
        )
    return robot_from_toml(text, source=str(p), name=p.stem)


_XML_ROOT = re.compile(r"<\s*([A-Za-z_][\w.-]*)")


def robot_file_kind(text: str) -> str:
    """``"urdf"``, ``"mjcf"`` or ``"toml"``: what a robot file's text is, from its content.

    XML (after an optional BOM, ``<?xml ...?>`` declaration and comments) with a ``<robot>`` root is
    URDF, with a ``<mujoco>`` root MJCF; anything else is read as a TOML robot file.

    Examples
    --------
    >>> robot_file_kind('<?xml version="1.0"?>\\n<!-- x -->\\n<robot name="a"/>')
    'urdf'
    >>> robot_file_kind("<mujoco model='m'/>"), robot_file_kind("name = 'a'")
    ('mjcf', 'toml')
    """
    body = text.lstrip("\ufeff \t\r\n")
    while True:
        if body.startswith("<?"):
            end = body.find("?>")
        elif body.startswith("<!--"):
            end = body.find("-->")
        elif body.startswith("<!DOCTYPE"):
            end = body.find(">")
        else:
            break
        if end < 0:
            break
        body = body[end + 2 :].lstrip(">").lstrip()
    m = _XML_ROOT.match(body)
    if m is None:
        return "toml"
    return {"robot": "urdf", "mujoco": "mjcf"}.get(m.group(1), "xml")


# -- writing ---------------------------------------------------------------------------------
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
    >>> robot_from_toml(text) == PlanarArm.default()
    True
    """
    if not isinstance(arm, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm)
    com_default = arm.lengths / 2
    inertia_default = bar_inertia(arm.masses, arm.lengths, arm.width)
    inertia_default = np.where(inertia_default > 0, inertia_default, 1e-12)
    lines = [
        "# peintre robot file: SI units, radians (see peintre.robotfile).",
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
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_robot(PlanarArm.default(), pathlib.Path(d) / "arm.toml")
    ...     load_robot(p) == PlanarArm.default()
    True
    """
    return atomic_write_text(path, robot_to_toml(arm))
