"""The experiment registry."""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import inspect
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import _display
from ..errors import ConfigError, UnknownNameError
from ..model import PlanarArm
from ..model_spatial import SpatialArm, check_chain
from ..results import Result
from .parameters import Parameters, as_declared, signature_types
from .spatial_setup import spatial_defaults, spatial_study

__all__ = ["Outcome", "Experiment", "experiment", "EXPERIMENTS", "get", "names", "load_all", "check_forms",
           "load_plugin", "PLUGINS_ENV"]

#: Environment variable naming the user's experiment modules (dotted names or ``.py`` files, separated by
#: ``os.pathsep``), imported by :func:`load_all` after the built-in ones.
PLUGINS_ENV = "PEINTRE_PLUGINS"
_PLUGINS_LOADED: set[str] = set()

#: Modules defining experiments, imported by :func:`load_all` (in study order).
#: Parameters holding one value per joint, and joint indices, whose defaults are written for the study's
#: 4-joint arm; :meth:`Experiment.run` adapts those defaults (never a value the user gave) to another N.
JOINT_VECTOR_PARAMS = ("q0", "q_d", "q_start", "q_end", "q_guess", "limit_deg")
JOINT_INDEX_PARAMS = ("band_joints", "target_joints")
#: The joint vectors that are poses (rad): moved inside a file's joint limits when their default is outside.
POSE_PARAMS = ("q0", "q_d", "q_start", "q_end", "q_guess")
DEFAULT_N = 4

EXPERIMENT_MODULES: tuple[str, ...] = (
    "peintre.experiments.resolution",
    "peintre.experiments.free_motion",
    "peintre.experiments.control",
    "peintre.experiments.hqp_runs",
    "peintre.experiments.planning",
)


# Alike in shape only (numpydoc Parameters of a frozen dataclass, as redundancy.resolvers.Inverse's).
@dataclass(frozen=True)
class Outcome:
    """What an experiment yields: its Result, scalar metrics and short notes.

    Parameters
    ----------
    result : Result
        The time series (with ``series`` such as ``r``, ``r_d``, ``task_error``, ``q_d``).
    metrics : mapping of str to float
        Named scalar metrics (SI units), written to ``metrics.json``.
    notes : tuple of str
        Observations worth showing on the report (warnings, what the numbers mean).
    params : mapping of str to object
        The parameters the experiment ran with, every one of them: :meth:`Experiment.run` fills it with
        the defaults, the user's values, the joint vectors adapted to the robot's N and the gains resolved
        to the ``kp``/``kd``/``ki`` arrays used (written to ``metrics.json`` as ``parameters``).
    """

    result: Result
    metrics: Mapping[str, float]
    notes: tuple[str, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)

    def _repr_html_(self) -> str | None:
        """The Outcome in a notebook: notes, metrics with units, parameters (:func:`peintre.display.outcome_html`)."""
        return _display.html(self)


@dataclass(frozen=True)
class Experiment:
    """A registered experiment.

    Parameters
    ----------
    name : str
        Kebab-case name, e.g. ``"ik-pinv"``.
    part : str
        Section of the study: ``"kinematics"``, ``"redundancy"``, ``"dynamics"``, ``"regulation"``,
        ``"tracking"``, ``"task-space"``.
    title : str
        One line for the report.
    equation : str
        The method's defining equation (LaTeX-free plain text, shown on the report).
    fn : callable
        ``fn(arm, p) -> Outcome`` with ``p`` a :attr:`params` instance, or ``fn(arm, **params) -> Outcome``.
    defaults : mapping
        The parameters and their defaults (the fields of :attr:`params`, else ``fn``'s keyword-only arguments).
    forms : tuple of tuple of str
        Groups of parameters that are alternative forms of one setting (e.g. ``("omega", "zeta")`` and
        ``("kp", "kd", "ki")`` for the joint gains); a user may set keys of one group of a setting only.
    resolve : callable, optional
        ``resolve(arm, p) -> p``: turns the forms the user wrote into the values the experiment runs with
        (e.g. ``omega``, ``zeta`` into the ``kp``, ``kd``, ``ki`` arrays), for the record.
    params : type, optional
        The experiment's declared parameters (a :class:`~peintre.experiments.parameters.Parameters` dataclass).
    types : mapping
        Each parameter's type (the fields' annotations), against which every value set is checked.
    """

    name: str
    part: str
    title: str
    equation: str
    fn: Callable[..., Outcome]
    defaults: Mapping[str, Any] = field(default_factory=dict)
    forms: tuple[tuple[tuple[str, ...], ...], ...] = ()
    resolve: Callable[[PlanarArm, Any], Any] | None = None
    params: type[Parameters] | None = None
    types: Mapping[str, Any] = field(default_factory=dict)

    def check_names(self, given: Mapping[str, Any], *, source: str | None = None, where: str = "") -> None:
        """Refuse a parameter ``given`` that the experiment does not declare (with "did you mean"), or two forms
        of one setting; ``source`` and ``where`` (the file and the key path of its table) go into the message.

        Examples
        --------
        >>> get("reg-pd").check_names({"omgea": 10})
        Traceback (most recent call last):
        ...
        peintre.errors.UnknownNameError: omgea: unknown parameter 'omgea' for experiment 'reg-pd'; did you mean \
'omega'? (known: control_dt, dt, duration, gains, integrator, kd, ki, kp, omega, payload, q0, q_d, seed, \
sensor_noise, sensor_noise_qd, tau_max, zeta)
        """
        for k in given:
            if k not in self.defaults:
                close = difflib.get_close_matches(k, list(self.defaults), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise UnknownNameError(f"unknown parameter {k!r} for experiment {self.name!r}{hint} "
                                       f"(known: {', '.join(sorted(self.defaults))})", source=source,
                                       key=f"{where}{k}", value=k)
        check_forms(self.forms, given, source=source, where=where)

    def check(self, given: Mapping[str, Any], *, source: str | None = None, where: str = "") -> dict[str, Any]:
        """``given`` parameters checked by name and form (:meth:`check_names`) and by their declared type; the
        checked values (a number given as ``10`` comes back as ``10.0`` for a float field).

        The one check of an experiment's parameters, whoever sets them: ``--set``, a study file, a sweep, the
        Python API (every run binds its parameters through it, :meth:`bind`).

        Examples
        --------
        >>> get("reg-pd").check({"omega": 10})
        {'omega': 10.0}
        >>> get("reg-pd").check({"seed": 1.5})
        Traceback (most recent call last):
        ...
        peintre.errors.ConfigError: seed: expected a whole number >= 0 (a noise seed), got 1.5 (float)
        """
        self.check_names(given, source=source, where=where)
        out = {}
        for k, v in given.items():
            try:
                out[k] = as_declared(k, v, self.types.get(k, Any), self.defaults.get(k))
            except ConfigError as exc:
                raise type(exc)(exc.args[0].split(": ", 1)[-1], source=source, key=f"{where}{k}", value=v) from exc
        return out

    def bind(self, arm: PlanarArm, **params: Any) -> Any:
        """What the experiment runs with, for ``arm``: an instance of :attr:`params` (or, for a user's
        keyword-style experiment, a dict), from the defaults and the user's checked ``params``.

        Joint vectors of the defaults are adapted to ``arm.n`` (:func:`adapt_defaults`); :attr:`resolve` turns
        the forms the user wrote (e.g. ``omega``, ``zeta``) into what runs (the ``kp``, ``kd``, ``ki`` arrays).
        """
        given = self.check(params)
        check_chain(arm)
        full = {**self.defaults, **self.adapted(arm, params), **given}
        bound: Any = self.params.of(full) if self.params is not None else full
        return self.resolve(arm, bound) if self.resolve is not None else bound

    def adapted(self, arm: Any, given: Mapping[str, Any]) -> dict[str, Any]:
        """The defaults adapted to ``arm`` (:func:`adapt_defaults`; on a spatial arm also its secondary joints and
        targets, :func:`~peintre.experiments.spatial_setup.spatial_defaults`), never those in ``given``."""
        out = adapt_defaults(self.defaults, arm.n, given=given, limits=_limits(arm))
        if isinstance(arm, SpatialArm):
            spatial = spatial_defaults(self.name, self.part, arm, self.defaults)
            out.update({k: v for k, v in spatial.items() if k not in given})
        return out

    def parameters(self, arm: PlanarArm, **params: Any) -> dict[str, Any]:
        """Every parameter the experiment runs with, for ``arm``, given the user's ``params`` (see :meth:`bind`).

        Examples
        --------
        >>> from peintre import PlanarArm
        >>> p = get("track-computed-torque").parameters(PlanarArm.default(), omega=10.0)
        >>> p["omega"], p["kp"], p["kd"]
        (10.0, [100.0, 100.0, 100.0, 100.0], [20.0, 20.0, 20.0, 20.0])
        """
        bound = self.bind(arm, **params)
        return bound.record() if isinstance(bound, Parameters) else bound

    def run(self, arm: PlanarArm, **params: Any) -> Outcome:
        """Run with ``params`` overriding the defaults; the Outcome's ``params`` holds what ran."""
        bound = self.bind(arm, **params)
        outcome = self.fn(arm, bound) if self.params is not None else self.fn(arm, **bound)
        notes = tuple(outcome.notes)
        adapted = self.adapted(arm, params)
        if isinstance(arm, SpatialArm):
            notes += (spatial_study(arm).words,)
        if adapted:
            what = ", ".join(f"{k} = {_short(v)}" for k, v in adapted.items())
            notes += (f"the defaults written for the 4-joint reference arm were adapted to this {arm.n}-joint arm "
                      f"(extra joints take the last joint's value; joint 4 maps to the last joint; an angle outside "
                      f"its joint's limits moves 10 % of the range inside): {what}",)
        record = bound.record() if isinstance(bound, Parameters) else bound
        return Outcome(outcome.result, outcome.metrics, notes, {**record, **outcome.params})


def check_forms(forms: Sequence[Sequence[Sequence[str]]], given: Mapping[str, Any], *, source: str | None = None,
                where: str = "") -> None:
    """Refuse ``given`` parameters that set two forms of one setting, naming a key of each.

    Parameters
    ----------
    forms : sequence of settings, each a sequence of forms, each a sequence of parameter names
    given : mapping
        The parameters the user set.
    source, where : str, optional
        The file and the key path of the parameters table, for the message.

    Examples
    --------
    >>> check_forms([[("omega", "zeta"), ("kp", "kd", "ki")]], {"omega": 10.0, "kp": [1.0]})
    Traceback (most recent call last):
    ...
    peintre.errors.ConfigError: omega, kp: two forms of the same gains: set omega/zeta or kp/kd/ki, not both
    """
    for setting in forms:
        used = [next(k for k in form if k in given) for form in setting if any(k in given for k in form)]
        if len(used) > 1:
            choices = " or ".join("/".join(form) for form in setting)
            raise ConfigError(f"two forms of the same gains: set {choices}, not both",
                              source=source, key=", ".join(f"{where}{k}" for k in used[:2]), value=used[:2])


def _limits(arm: Any) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint limits ``(q_min, q_max)`` (rad), which adapted defaults keep inside."""
    return np.asarray(arm.q_min, dtype=float), np.asarray(arm.q_max, dtype=float)


def _short(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in v) + "]"
    return repr(v)


def adapt_defaults(defaults: Mapping[str, Any], n: int, *, given: Mapping[str, Any] = (),
                   limits: tuple[Any, Any] | None = None) -> dict[str, Any]:
    """Joint-vector and joint-index defaults of the 4-joint study, adapted to an ``n``-joint arm and its limits.

    A vector keeps its first ``min(n, 4)`` values and repeats its last one for the extra joints; an index
    ``3`` (q4, the last joint of the reference arm) becomes ``n - 1``. With ``limits = (q_min, q_max)`` (rad), a
    joint angle of a pose (``q0``, ``q_d``, ``q_start``, ``q_end``, ``q_guess``) outside its joint's limits is
    moved inside, to 10 % of the range from the limit it passed. Parameters in ``given`` (set by the user) are
    never touched; for ``n == 4`` with every default inside the limits nothing changes.

    Examples
    --------
    >>> adapt_defaults({"q0": [0.0, -0.5, -0.5, -0.5], "band_joints": [0, 3], "gain": 1.0}, 6)
    {'q0': [0.0, -0.5, -0.5, -0.5, -0.5, -0.5], 'band_joints': [0, 5]}
    >>> adapt_defaults({"q0": [0.0, 1.0, 2.0, 3.0]}, 2)
    {'q0': [0.0, 1.0]}
    >>> adapt_defaults({"q_d": [0.5, 0.5, 0.5, 0.5]}, 2, limits=([-1.0, 1.0], [1.0, 3.0]))
    {'q_d': [0.5, 1.2]}
    """
    out: dict[str, Any] = {}
    for k, v in defaults.items():
        if k in given or not isinstance(v, (list, tuple)):
            continue
        if k in JOINT_VECTOR_PARAMS and len(v) == DEFAULT_N:
            vals = list(v)
            vals = vals[:n] + [vals[-1]] * max(0, n - DEFAULT_N)
            if limits is not None and k in POSE_PARAMS:
                vals = _inside(vals, limits)
            if vals != list(v):
                out[k] = vals
        elif k in JOINT_INDEX_PARAMS and all(isinstance(i, int) for i in v) and n != DEFAULT_N:
            out[k] = [n - 1 if i == DEFAULT_N - 1 else min(i, n - 1) for i in v]
    return out


def _inside(vals: list[float], limits: tuple[Any, Any]) -> list[float]:
    """``vals`` with each angle outside ``[q_min, q_max]`` moved 10 % of the range inside the limit it passed."""
    out = []
    for x, lo, hi in zip(vals, *(np.broadcast_to(np.asarray(b, dtype=float), (len(vals),)) for b in limits),
                         strict=True):
        margin = 0.1 * (hi - lo) if np.isfinite(hi - lo) else 0.0
        out.append(float(lo + margin) if x < lo else float(hi - margin) if x > hi else x)
    return out


EXPERIMENTS: dict[str, Experiment] = {}


def experiment(name: str, *, part: str, title: str, equation: str = "", params: type[Parameters] | None = None,
               forms: tuple[tuple[tuple[str, ...], ...], ...] = (),
               resolve: Callable[[PlanarArm, Any], Any] | None = None) -> Callable:
    """Register an experiment ``name``: ``fn(arm, p) -> Outcome`` with ``p`` an instance of ``params`` (the
    built-in experiments), or ``fn(arm, *, param=default, ...) -> Outcome`` (keyword-only parameters, typed by
    their annotations: a user's experiment).

    ``forms`` (default: ``params.FORMS``) and ``resolve`` are those of :class:`Experiment` (alternative forms of
    a setting, and how they turn into what runs).
    """

    def wrap(fn: Callable[..., Outcome]) -> Callable[..., Outcome]:
        if params is not None:
            defaults, types = params.defaults(), params.types()
        else:
            sig = inspect.signature(fn)
            defaults = {p.name: p.default for p in sig.parameters.values()
                        if p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is not inspect.Parameter.empty}
            types = signature_types(fn)
        if name in EXPERIMENTS:
            raise ConfigError(f"experiment {name!r} registered twice: give each experiment its own name", key="name",
                              value=name)
        EXPERIMENTS[name] = Experiment(name, part, title, equation, fn, defaults,
                                       forms or (params.FORMS if params is not None else ()), resolve, params, types)
        return fn

    return wrap


def load_plugin(ref: str, *, source: str = PLUGINS_ENV) -> None:
    """Import the user's experiment module ``ref``: a dotted module name or a path to a ``.py`` file.

    Its ``@experiment`` decorators register its experiments (once, however often it is named). ``source``
    names where ``ref`` came from in a message (``--plugin`` on the command line, ``$PEINTRE_PLUGINS`` else).

    Raises
    ------
    ConfigError
        No such file or module.
    """
    key = str(Path(ref).resolve()) if ref.endswith(".py") else ref
    if key in _PLUGINS_LOADED:
        return
    if ref.endswith(".py"):
        path = Path(ref)
        if not path.is_file():
            raise ConfigError(f"no experiment file {ref!r} (expected a .py file defining experiments)", key=source,
                              value=ref)
        name = f"peintre_plugin_{path.stem}_{abs(hash(key)) % 10**8}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
        sys.modules[name] = module
        _PLUGINS_LOADED.add(key)
        spec.loader.exec_module(module)  # type: ignore[union-attr]
        return
    try:
        _PLUGINS_LOADED.add(key)
        importlib.import_module(ref)
    except ModuleNotFoundError as exc:
        _PLUGINS_LOADED.discard(key)
        raise ConfigError(f"no experiment module {ref!r} ({exc})", key=source, value=ref) from exc


def load_all() -> dict[str, Experiment]:
    """Import every experiment module (the built-in ones, then those of ``$PEINTRE_PLUGINS``); the registry."""
    for mod in EXPERIMENT_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
    for ref in filter(None, os.environ.get(PLUGINS_ENV, "").split(os.pathsep)):
        load_plugin(ref)
    return EXPERIMENTS


def names() -> list[str]:
    """Names of all registered experiments, in study order."""
    return list(load_all())


def get(name: str) -> Experiment:
    """The experiment called ``name``, or a :class:`ConfigError` with the closest names."""
    reg = load_all()
    if name not in reg:
        close = difflib.get_close_matches(name, list(reg), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UnknownNameError(f"no experiment named {name!r}{hint} (see `peintre list`)", key="experiment", value=name)
    return reg[name]
