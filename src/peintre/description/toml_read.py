"""Reading a TOML robot file: every key checked against :data:`LINK_KEYS` and the rules of
:func:`peintre.model.check_value`, every error naming the file, the key path, its line and the value;
a legal but suspicious value gives a :class:`RobotFileWarning` (see :mod:`peintre.description`)."""

from __future__ import annotations

import difflib
import math
import os
import re
import sys
import tomllib
import warnings
from typing import Any

import numpy as np

from .._validate import some_mass
from ..errors import ArgumentTypeError, ConfigError, UnknownNameError
from ..model import PlanarArm, bar_inertia, check_value, value_error
from .chain3d import build_arm

__all__ = ["RobotFileWarning", "robot_from_toml", "TOP_KEYS", "LINK_KEYS", "DEGREE_KEYS"]

_HERE = os.path.dirname(__file__)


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
    """The ``stacklevel`` that points a warning at the first frame outside this package."""
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.dirname(frame.f_code.co_filename) == _HERE:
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


def _parse_link(ctx: _Ctx, i: int, table: Any, last: bool = False) -> dict[str, float]:
    """One ``[[link]]`` table, checked; the ``last`` link may have a length of 0 (the tip at its joint)."""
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
            rule = "nonnegative" if key == "length" and last else rule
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
    return [_parse_link(ctx, i, t, last=i == len(links) - 1) for i, t in enumerate(links)]


def _link_fields(parsed: list[dict[str, float]], ctx: _Ctx) -> dict[str, Any]:
    """PlanarArm's per-link arrays, a missing value filled with its default (a CoM off its link warned)."""
    n = len(parsed)
    lengths = np.array([p["length"] for p in parsed])
    masses = np.array([p["mass"] for p in parsed])
    massless = some_mass(masses)  # the rule of every robot file (URDF and MJCF too)
    if massless:
        raise ctx.error(massless, "link[*].mass", masses.tolist())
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
