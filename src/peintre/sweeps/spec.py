"""The sweep specification (TOML): its keys, types and names (the values are probed by
:func:`peintre.sweeps.preflight.probe`).

::

    experiment = "track-computed-torque"   # a sweepable control experiment (see SWEEPABLE)
    design = "grid"                        # "grid", "random" (seeded: samples, seed) or "latin"
    metrics = ["joint_error_max", "joint_error_rms", "torque_peak", "diverged"]
    # optional: samples = 1000, seed = 0, chunk_size = 500, robot = "arm.toml" (tip = "tool0" for a URDF/MJCF),
    #           noise_seeds = "shared" (every point uses the experiment's seed) or "per-point"
    [fixed]                                # parameters held at a value other than the default
    duration = 1.0
    [factors]                              # any parameter the experiment takes
    omega = [10.0, 20.0, 40.0]             # levels (grid; random/latin draw among them)
    payload = { linspace = [0.0, 1.0, 5] } # grid helpers: linspace, logspace (start, stop, count)
    # random / latin: payload = { uniform = [0.0, 2.0] }, sensor_noise = { loguniform = [1e-5, 1e-2] },
    #                 seed = { integers = [0, 1000] } (low inclusive, high exclusive)
    [report]                               # optional: the heat map's axes and colour
    x = "omega"
    y = "payload"
    metric = "joint_error_max"
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._kernels import packed
from .._validate import seed_value
from ..errors import ConfigError
from ..experiments.parameters import Seed, as_declared, scalar_type, type_name
from ..experiments.registry import JOINT_VECTOR_PARAMS
from ..model import PlanarArm
from .binding import EXTRA_METRICS, PART_METRICS, binding

__all__ = ["SweepSpec", "Factor", "read_spec", "read_spec_file", "DESIGNS", "DISTRIBUTIONS"]

DESIGNS = ("grid", "random", "latin")
#: Ranges of the random and latin designs; grid helpers.
DISTRIBUTIONS = ("uniform", "loguniform", "integers")
GRID_HELPERS = ("linspace", "logspace")
_TOP = ("experiment", "design", "metrics", "samples", "seed", "chunk_size", "robot", "tip", "noise_seeds", "fixed",
        "factors", "report")
NOISE_SEEDS = ("shared", "per-point")


@dataclass(frozen=True)
class Factor:
    """One swept parameter: its ``levels`` (a list) or a ``distribution`` over ``[low, high]``."""

    name: str
    levels: tuple[Any, ...] | None = None
    distribution: str | None = None
    low: float = math.nan
    high: float = math.nan


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep specification (see the module docstring for the TOML form)."""

    experiment: str
    design: str
    metrics: tuple[str, ...]
    factors: tuple[Factor, ...]
    fixed: Mapping[str, Any] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    chunk_size: int | None = None
    noise_seeds: str = "shared"
    report: Mapping[str, str] = field(default_factory=dict)
    arm: PlanarArm = field(default_factory=PlanarArm.default)
    source: str = "<spec>"

    @property
    def names(self) -> tuple[str, ...]:
        """The factor names, in spec order."""
        return tuple(f.name for f in self.factors)

    def digest(self) -> str:
        """A hash of what the results depend on (not the chunking, not the report's axes)."""
        body = {k: getattr(self, k) for k in ("experiment", "design", "metrics", "samples", "seed", "noise_seeds")}
        body["fixed"] = dict(self.fixed)
        body["factors"] = [[f.name, f.levels, f.distribution, f.low, f.high] for f in self.factors]
        model = packed(self.arm)  # a planar array, or a spatial plant's arrays (its friction, its tip frame)
        blob = model.tobytes() if isinstance(model, np.ndarray) else b"".join(
            np.ascontiguousarray(x, dtype=float).tobytes() for x in (model.P, model.friction, model.tip_X,
                                                                    float(model.tip_parent)))
        body["arm"] = [self.arm.name, hashlib.sha256(blob).hexdigest()]
        return hashlib.sha256(json.dumps(body, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def read_spec_file(path: str | Path) -> SweepSpec:
    """Read a sweep TOML file into a :class:`SweepSpec` (its keys and types checked; :func:`peintre.sweeps.load_spec`
    also probes its values)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError as exc:
        raise ConfigError("no such sweep file", source=str(p)) from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot be read as a sweep file (a TOML text file): {exc}", source=str(p)) from exc
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", source=str(p)) from exc
    robot = data.get("robot")
    if isinstance(robot, str) and not Path(robot).is_absolute():
        data["robot"] = str(p.parent / robot)
    return read_spec(data, source=str(p))


def _err(source: str, key: str, msg: str, value: Any = None) -> ConfigError:
    return ConfigError(msg, source=source, key=key, value=value)


def read_spec(data: Mapping[str, Any] | SweepSpec, *, source: str = "<spec>") -> SweepSpec:
    """A sweep given as a mapping (the parsed TOML) as a :class:`SweepSpec`: its keys, types and names checked
    (:func:`peintre.sweeps.parse_spec` also probes its values before any work).

    Examples
    --------
    >>> s = read_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"],
    ...                 "factors": {"omega": [10.0, 20.0], "payload": [0.0, 0.5, 1.0]}})
    >>> s.design, s.names
    ('grid', ('omega', 'payload'))
    """
    if isinstance(data, SweepSpec):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"expected a table, got {type(data).__name__}", source=source)
    for k in data:
        if k not in _TOP:
            raise _err(source, k, f"unknown key (expected one of {', '.join(_TOP)})", k)
    if "experiment" not in data:
        raise _err(source, "experiment", "missing: name the control experiment to sweep")
    arm = _arm(data.get("robot"), source, data.get("tip"))
    try:
        b = binding(_typed(source, "experiment", data["experiment"], str), arm)
    except ConfigError as exc:
        raise _err(source, "experiment", str(exc).split(": ", 1)[-1], data["experiment"]) from exc
    design = _typed(source, "design", data.get("design", "grid"), str)
    if design not in DESIGNS:
        raise _err(source, "design", f"expected one of {', '.join(DESIGNS)}, got {design!r}", design)
    metrics = _metrics(source, data.get("metrics"), b.part)
    fixed = _fixed(source, data.get("fixed", {}), b)
    factors = _factors(source, data.get("factors"), b, design)
    clash = sorted(set(fixed) & {f.name for f in factors})
    if clash:
        raise _err(source, f"fixed.{clash[0]}", "is both fixed and a factor")
    samples = _typed(source, "samples", data.get("samples", 0), int)
    if design != "grid" and samples < 1:
        raise _err(source, "samples", f"a {design} design needs samples >= 1, got {samples}", samples)
    if design == "grid" and "samples" in data:
        raise _err(source, "samples", "a grid design takes no samples (its size is the product of the levels)")
    chunk = data.get("chunk_size")
    if chunk is not None and _typed(source, "chunk_size", chunk, int) < 1:
        raise _err(source, "chunk_size", f"expected a positive integer, got {chunk}", chunk)
    noise_seeds = _typed(source, "noise_seeds", data.get("noise_seeds", "shared"), str)
    if noise_seeds not in NOISE_SEEDS:
        raise _err(source, "noise_seeds", f"expected one of {', '.join(NOISE_SEEDS)}, got {noise_seeds!r}")
    if noise_seeds == "per-point" and "seed" in {f.name for f in factors}:
        raise _err(source, "noise_seeds", "'per-point' seeds and a seed factor exclude each other")
    report = _report(source, data.get("report", {}), factors, metrics)
    spec = SweepSpec(experiment=b.name, design=design, metrics=metrics, factors=factors, fixed=fixed,
                     samples=samples, seed=seed_value(_typed(source, "seed", data.get("seed", 0), int), source=source),
                     chunk_size=chunk,
                     noise_seeds=noise_seeds, report=report, arm=arm, source=source)
    return spec


def _arm(robot: Any, source: str, tip: Any = None) -> PlanarArm:
    if robot is None:
        if tip is not None:
            raise _err(source, "tip", "applies to a URDF/MJCF robot file only: give robot = FILE", tip)
        return PlanarArm.default()
    from ..description import load_robot

    try:
        path = _typed(source, "robot", robot, str)
        return load_robot(path) if tip is None else load_robot(path, tip=_typed(source, "tip", tip, str))
    except ConfigError as exc:  # the robot file's own words, after the spec file and its key
        if exc.source == source:
            raise
        raise ConfigError(str(exc), source=source, key="robot", value=robot) from exc


def _typed(source: str, key: str, value: Any, kind: type) -> Any:
    ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok:
        raise _err(source, key, f"expected {kind.__name__}, got {type(value).__name__} {value!r}", value)
    return float(value) if kind is float else value


def _metrics(source: str, metrics: Any, part: str) -> tuple[str, ...]:
    known = PART_METRICS[part] + EXTRA_METRICS
    if metrics is None:
        return PART_METRICS[part] + ("diverged",)
    if not isinstance(metrics, list) or not metrics:
        raise _err(source, "metrics", f"expected a non-empty list of metric names among {', '.join(known)}")
    for m in metrics:
        if m not in known:
            raise _err(source, "metrics", f"unknown metric {m!r} for a {part} experiment (known: "
                                          f"{', '.join(known)})", m)
    return tuple(dict.fromkeys(metrics))


def check_value(source: str, key: str, name: str, value: Any, hint: Any, n: int) -> Any:
    """``value`` for parameter ``name`` as its declared type ``hint`` holds it (a joint vector: ``n`` numbers, one
    per joint), or a ConfigError naming the spec file and ``key``; lists come back as lists."""
    try:
        v = as_declared(name, value, hint)
    except ConfigError as exc:  # the same class (a NaN is a ShapeError), named after the spec file and key
        raise type(exc)(str(exc.args[0]).split(": ", 1)[-1], source=source, key=key, value=value) from exc
    if isinstance(v, tuple):
        if name in JOINT_VECTOR_PARAMS and len(v) != n:
            raise _err(source, key, f"expected a list of {n} numbers (one per joint), got {value!r}", value)
        return list(v)
    return v


def _param(source: str, key: str, name: str, b: Any) -> Any:
    """The declared type of parameter ``name`` of the binding ``b``, or a ConfigError naming it."""
    if name not in b.defaults:
        import difflib

        close = difflib.get_close_matches(name, list(b.defaults), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _err(source, key, f"{b.name!r} has no parameter {name!r}{hint} (known: "
                                f"{', '.join(sorted(b.defaults))})", name)
    return b.types[name]


def _fixed(source: str, fixed: Any, b: Any) -> dict[str, Any]:
    if not isinstance(fixed, Mapping):
        raise _err(source, "fixed", "expected a table of parameter = value")
    return {k: check_value(source, f"fixed.{k}", k, v, _param(source, f"fixed.{k}", k, b), b.arm.n)
            for k, v in fixed.items()}


def _factors(source: str, factors: Any, b: Any, design: str) -> tuple[Factor, ...]:
    if not isinstance(factors, Mapping) or not factors:
        raise _err(source, "factors", "expected a table with at least one factor (parameter = levels or range)")
    return tuple(_factor(source, f"factors.{k}", k, v, b, design) for k, v in factors.items())


def _factor(source: str, key: str, name: str, v: Any, b: Any, design: str) -> Factor:
    hint = scalar_type(_param(source, key, name, b))
    n = b.arm.n
    if isinstance(v, list):
        if not v:
            raise _err(source, key, "empty list of levels", v)
        return Factor(name, levels=tuple(check_value(source, f"{key}[{i}]", name, x, hint, n)
                                         for i, x in enumerate(v)))
    if not (isinstance(v, Mapping) and len(v) == 1):
        raise _err(source, key, "expected a list of levels or one of { uniform | loguniform | integers | linspace "
                                "| logspace = [...] }", v)
    (kind, args), = v.items()
    if kind in GRID_HELPERS:
        return _grid_helper(source, f"{key}.{kind}", name, kind, args, hint)
    if kind not in DISTRIBUTIONS:
        raise _err(source, key, f"unknown range {kind!r} (expected {', '.join(DISTRIBUTIONS + GRID_HELPERS)})", kind)
    if design == "grid":
        raise _err(source, f"{key}.{kind}", "a grid design takes levels (or linspace/logspace), not a range")
    hint = int if hint is Seed else hint  # a seed ranges over whole numbers
    if hint not in (int, float) or (kind == "integers") != (hint is int):
        raise _err(source, f"{key}.{kind}", f"a {kind} range does not fit {name!r} (of type {type_name(hint)})")
    if not (isinstance(args, list) and len(args) == 2 and all(isinstance(a, (int, float)) for a in args)):
        raise _err(source, f"{key}.{kind}", "expected [low, high]", args)
    lo, hi = float(args[0]), float(args[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise _err(source, f"{key}.{kind}", f"empty range [{lo:g}, {hi:g}]: expected finite low < high", args)
    if kind == "integers" and name == "seed" and lo < 0:
        raise _err(source, f"{key}.{kind}", f"noise seeds are whole numbers >= 0, got low = {lo:g}", args)
    if kind == "loguniform" and lo <= 0:
        raise _err(source, f"{key}.{kind}", f"a loguniform range needs low > 0, got {lo:g}", args)
    return Factor(name, distribution=kind, low=lo, high=hi)


def _grid_helper(source: str, key: str, name: str, kind: str, args: Any, hint: Any) -> Factor:
    import numpy as np

    if hint is not float:
        raise _err(source, key, f"{kind} makes float levels; {name!r} is of type {type_name(hint)}")
    if not (isinstance(args, list) and len(args) == 3 and isinstance(args[2], int) and args[2] >= 1
            and all(isinstance(a, (int, float)) for a in args[:2])):
        raise _err(source, key, "expected [start, stop, count >= 1]", args)
    if kind == "logspace" and not (args[0] > 0 and args[1] > 0):
        raise _err(source, key, "logspace needs positive start and stop", args)
    fn = np.linspace if kind == "linspace" else np.geomspace
    return Factor(name, levels=tuple(float(x) for x in fn(float(args[0]), float(args[1]), args[2])))


def _report(source: str, report: Any, factors: tuple[Factor, ...], metrics: tuple[str, ...]) -> dict[str, str]:
    if not isinstance(report, Mapping):
        raise _err(source, "report", "expected a table (x, y, metric)")
    names = [f.name for f in factors]
    for k, v in report.items():
        if k not in ("x", "y", "metric"):
            raise _err(source, f"report.{k}", "unknown key (expected x, y, metric)")
        allowed = metrics if k == "metric" else names
        if v not in allowed:
            raise _err(source, f"report.{k}", f"expected one of {', '.join(allowed)}, got {v!r}", v)
    return dict(report)


#: A factor with more levels is probed at its first, last, smallest and largest (a linspace of 1e5 levels).
