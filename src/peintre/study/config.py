"""Studies as data: a TOML file listing experiments and their parameters.

Format::

    title = "The redundant painter arm"
    robot = "my_arm.toml"          # optional; a robot file (relative to this file) for every experiment

    [[experiment]]
    name = "ik-pinv"               # a registered experiment (see `peintre list`)
    id = "ik-pinv"                 # optional: folder name, unique (default: name)
    title = "..."                  # optional: overrides the experiment's title on the report
    [experiment.params]            # optional: overrides of the experiment's defaults
    gain = 10.0

The joint gains of a control experiment take one of three forms, never two at once::

    omega = 15.0                   # natural frequency (rad/s) and damping ratio, scaled by the joint inertia
    zeta = 0.9
    # or
    kp = [400.0, 300.0, 200.0, 100.0]   # per joint (or one number for every joint), N m/rad
    kd = [40.0, 30.0, 20.0, 10.0]       # N m s/rad
    ki = 0.0                            # N m/(rad s), optional
    # or
    gains = "report"               # a named preset (peintre.control.gains.PRESETS)

and the task gains of a task-space experiment ``kp_task``/``kd_task`` or ``omega_task``/``zeta_task``.
``metrics.json`` records the parameters each experiment ran with (``parameters``), gains as arrays.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ConfigError, ShapeError, UnknownNameError
from ..experiments import registry

__all__ = ["StudySpec", "ExperimentSpec", "load_study", "default_study_path", "parse_study", "parse_override"]

_TOP_KEYS = ("title", "robot", "experiment", "description")
_EXP_KEYS = ("name", "id", "title", "params")
_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment of a study: a registered name, a unique id and parameter overrides."""

    name: str
    id: str
    params: dict[str, Any] = field(default_factory=dict)
    title: str | None = None


@dataclass(frozen=True)
class StudySpec:
    """A whole study: its title, an optional robot file and the experiments in order."""

    title: str
    experiments: tuple[ExperimentSpec, ...]
    robot: Path | None = None
    source: str = "<study>"
    description: str = ""


def default_study_path() -> Path:
    """The study that ships with peintre (every experiment of docs/study.md)."""
    return Path(str(resources.files("peintre.study") / "default_study.toml"))


def _unknown(key: str, known: tuple[str, ...] | list[str], where: str, source: str) -> ConfigError:
    close = difflib.get_close_matches(key, list(known), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return UnknownNameError(
        f"unknown key {key!r}{hint} (expected one of: {', '.join(known)})", source=source, key=where, value=key
    )


def _check_param_value(value: Any, source: str, key: str) -> None:
    if isinstance(value, float) and value != value:
        raise ShapeError("expected a number, got nan", source=source, key=key, value=value)
    if isinstance(value, dict):
        raise ConfigError(
            f"expected a number, string, boolean or list, got a table {value!r}", source=source, key=key, value=value
        )


def parse_study(data: dict[str, Any], *, source: str = "<study>", base: Path | None = None) -> StudySpec:
    """Validate a parsed study table and return a :class:`StudySpec`.

    Every experiment name and parameter is checked against the registry, with "did you mean" hints.

    Examples
    --------
    >>> parse_study({"titel": "t"})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    peintre.errors.UnknownNameError: <study>: titel: unknown key 'titel'; did you mean 'title'? ...
    """
    for k in data:
        if k not in _TOP_KEYS:
            raise _unknown(k, _TOP_KEYS, k, source)
    title = data.get("title", "peintre study")
    if not isinstance(title, str):
        raise ConfigError(f"expected a string, got {title!r}", source=source, key="title", value=title)
    robot = data.get("robot")
    robot_path = None
    if robot is not None:
        if not isinstance(robot, str):
            raise ConfigError(f"expected a path string, got {robot!r}", source=source, key="robot", value=robot)
        robot_path = Path(robot) if base is None or Path(robot).is_absolute() else base / robot
    exps = data.get("experiment", [])
    if not isinstance(exps, list) or not exps:
        raise ConfigError("expected at least one [[experiment]] table", source=source, key="experiment")
    reg = registry.load_all()
    specs: list[ExperimentSpec] = []
    seen: set[str] = set()
    for i, e in enumerate(exps):
        specs.append(_experiment_spec(e, f"experiment[{i}]", reg, source, seen))
    desc = data.get("description", "")
    return StudySpec(title=title, experiments=tuple(specs), robot=robot_path, source=source, description=str(desc))


def _experiment_spec(e: Any, where: str, reg: dict[str, registry.Experiment], source: str,
                     seen: set[str]) -> ExperimentSpec:
    """One ``[[experiment]]`` table checked: its keys, the name (with "did you mean"), the id (unique among
    ``seen``, to which it is added), the params and the title."""
    if not isinstance(e, dict):
        raise ConfigError(f"expected a table, got {e!r}", source=source, key=where, value=e)
    for k in e:
        if k not in _EXP_KEYS:
            raise _unknown(k, _EXP_KEYS, f"{where}.{k}", source)
    name = e.get("name")
    if not isinstance(name, str):
        raise ConfigError(
            f"expected an experiment name (string), got {name!r}", source=source, key=f"{where}.name", value=name
        )
    if name not in reg:
        close = difflib.get_close_matches(name, list(reg), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UnknownNameError(f"no experiment named {name!r}{hint}", source=source, key=f"{where}.name",
                               value=name)
    eid = e.get("id", name)
    if not isinstance(eid, str) or not _ID.match(eid):
        raise ConfigError(
            f"expected a folder-safe id (letters, digits, . _ -), got {eid!r}",
            source=source,
            key=f"{where}.id",
            value=eid,
        )
    if eid in seen:
        raise ConfigError(
            f"id {eid!r} is used twice: give each experiment a unique id",
            source=source,
            key=f"{where}.id",
            value=eid,
        )
    seen.add(eid)
    params = e.get("params", {})
    if not isinstance(params, dict):
        raise ConfigError(f"expected a table, got {params!r}", source=source, key=f"{where}.params")
    for k, v in params.items():
        _check_param_value(v, source, f"{where}.params.{k}")
    reg[name].check_names(params, source=source, where=f"{where}.params.")  # types: when it binds
    t = e.get("title")
    if t is not None and not isinstance(t, str):
        raise ConfigError(f"expected a string, got {t!r}", source=source, key=f"{where}.title", value=t)
    return ExperimentSpec(name=name, id=eid, params=dict(params), title=t)


def load_study(path: str | Path | None = None) -> StudySpec:
    """Read a study TOML file (default: the shipped study) with errors naming the file and key."""
    p = default_study_path() if path is None else Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such study file", source=str(p)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read the study file: {exc.strerror}", source=str(p)) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"is not a text file (not UTF-8 at byte {exc.start}): expected a study TOML file",
                          source=str(p)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"malformed TOML: {exc}", source=str(p)) from None
    return parse_study(data, source=str(p), base=p.parent)


def parse_override(text: str) -> tuple[str, Any]:
    """Parse a ``key=value`` override from the command line; the value is read as TOML.

    Examples
    --------
    >>> parse_override("gain=10")
    ('gain', 10)
    >>> parse_override("q0=[0.1, 0.2]")
    ('q0', [0.1, 0.2])
    >>> parse_override("integrator=rk4")
    ('integrator', 'rk4')
    """
    if "=" not in text:
        raise ConfigError(f"expected key=value, got {text!r}", source="--set", value=text)
    key, raw = (s.strip() for s in text.split("=", 1))
    if not key:
        raise ConfigError(f"expected key=value, got {text!r}", source="--set", value=text)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word is a string
    return key, value
