"""An experiment's parameters, declared once: a frozen dataclass whose fields (name, type, default) are the keys
of a study file, of ``peintre run --set``, of a sweep, of ``peintre list --json`` and of ``metrics.json``.

A built-in experiment is ``fn(arm, p)`` with ``p`` an instance of its :class:`Parameters` subclass, and reads
``p.omega``, ``p.duration``: a key of a study file reaches the loop by its name, and a reader can follow it. Values
are checked against the field's type as they come in (:meth:`Parameters.of`): ``duration = "1"`` or
``seed = 1.5`` are refused by name, never taken for what they are not.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from .._validate import seed_value
from ..errors import ConfigError, ShapeError

__all__ = ["Parameters", "Seed", "as_declared", "type_name", "signature_types", "scalar_type"]

_NUMBER = (int, float, np.integer, np.floating)

class Seed(int):
    """The declared type of a noise seed: a whole number >= 0 (what :func:`numpy.random.default_rng` takes); an
    integral float (``2.0``, as a file may write it) is taken as that whole number. A field typed ``Seed`` is
    checked by :func:`peintre._validate.seed_value` (its values are plain ints).

    Examples
    --------
    >>> as_declared("seed", 2.0, Seed), type_name(Seed)
    (2, 'seed')
    """


@dataclasses.dataclass(frozen=True)
class Parameters:
    """Base of the experiments' parameter structures (frozen dataclasses; every field has a default).

    Examples
    --------
    >>> @dataclasses.dataclass(frozen=True)
    ... class Demo(Parameters):
    ...     duration: float = 1.0
    ...     seed: int = 0
    ...     q0: tuple[float, ...] = (0.0, 0.5)
    >>> p = Demo.of({"duration": 2, "q0": [0.1, 0.2]})
    >>> p.duration, p.q0, p.record()["q0"]
    (2.0, (0.1, 0.2), [0.1, 0.2])
    >>> Demo.of({"seed": 1.5})
    Traceback (most recent call last):
    ...
    peintre.errors.ConfigError: seed: expected an integer, got 1.5 (float)
    """

    #: Field names whose value may be set in one of several forms (see :class:`~peintre.experiments.Experiment`).
    FORMS: ClassVar[tuple[tuple[tuple[str, ...], ...], ...]] = ()

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """``{name: default}`` of every field, as plain values (tuples as lists)."""
        return {f.name: _plain(f.default) for f in dataclasses.fields(cls)}

    @classmethod
    def types(cls) -> dict[str, Any]:
        """``{name: type}`` of every field (the resolved annotations)."""
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}

    @classmethod
    def of(cls, values: Mapping[str, Any]) -> Parameters:
        """An instance from ``values`` (the defaults for the fields not given), each value checked by its type."""
        hints = cls.types()
        unknown = [k for k in values if k not in hints]
        if unknown:
            raise ConfigError(f"unknown parameter (expected one of {', '.join(hints)})", key=unknown[0],
                              value=values[unknown[0]])
        return cls(**{k: as_declared(k, v, hints[k]) for k, v in values.items()})

    def record(self) -> dict[str, Any]:
        """Every field and its value, as plain values for ``metrics.json`` (tuples as lists)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def replace(self, **changes: Any) -> Parameters:
        """A copy with ``changes`` (checked by type)."""
        hints = self.types()
        return dataclasses.replace(self, **{k: as_declared(k, v, hints[k]) for k, v in changes.items()})


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def type_name(hint: Any) -> str:
    """A short readable name of a type hint, for ``peintre list --json`` and messages.

    Examples
    --------
    >>> type_name(float), type_name(tuple[float, ...]), type_name(int | None)
    ('float', 'list of float', 'int or null')
    """
    if hint is Any:
        return "any"
    if hint is Seed:
        return "seed"
    if hint is type(None):
        return "null"
    args = typing.get_args(hint)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(type_name(a) for a in args)
    if origin in (tuple, list, Sequence):
        return f"list of {type_name(args[0])}" if args else "list"
    return getattr(hint, "__name__", str(hint))


def scalar_type(hint: Any) -> Any:
    """The one type an optional hint holds besides None (``float | None`` -> ``float``), else ``hint``.

    Examples
    --------
    >>> scalar_type(float | None), scalar_type(int)
    (<class 'float'>, <class 'int'>)
    """
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        others = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(others) == 1:
            return others[0]
    return hint


def _fail(key: str, value: Any, expected: str) -> ConfigError:
    number = isinstance(value, _NUMBER) and not isinstance(value, bool)
    got = f"{value!r} ({type(value).__name__})" if number else f"the {type(value).__name__} {value!r}"
    return ConfigError(f"expected {expected}, got {got}", key=key, value=value)


def as_declared(key: str, value: Any, hint: Any, default: Any = None) -> Any:
    """``value`` as the type ``hint`` holds (float, int, str, bool, :data:`Seed`, a tuple of them, an optional or
    a union), or a :class:`~peintre.errors.ConfigError` naming ``key``, the value and what was expected (with
    the ``default``, when given, as an example).

    Numbers stay numbers (a string is refused, NaN too); an integer field takes integers only (``1.5`` and
    ``True`` are refused); a seed a whole number >= 0; a list field takes a list or tuple of its item type and
    returns a tuple.

    Examples
    --------
    >>> as_declared("omega", 10, float), as_declared("q0", [0, 1], tuple[float, ...])
    (10.0, (0.0, 1.0))
    >>> as_declared("duration", "1", float, 5.0)
    Traceback (most recent call last):
    ...
    peintre.errors.ConfigError: duration: expected a number (like the default 5.0), got the str '1'
    """
    if hint is Any:
        return value
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        for option in (a for a in args if a is not type(None)):
            try:
                return as_declared(key, value, option)
            except ShapeError:
                raise  # a NaN: the number is the mistake, not its type
            except ConfigError:
                continue
        raise _fail(key, value, type_name(hint))
    if origin in (tuple, list, Sequence):
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
            raise _fail(key, value, type_name(hint))
        item = args[0] if args else Any
        return tuple(as_declared(f"{key}[{i}]", v, item) for i, v in enumerate(value))
    return _scalar(key, value, hint, default)


def _scalar(key: str, value: Any, hint: Any, default: Any = None) -> Any:
    like = f" (like the default {default!r})" if default is not None else ""
    if hint is Seed:
        return seed_value(value, key)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, _NUMBER):
            raise _fail(key, value, f"a number{like or ' (float)'}")
        if np.isnan(value):
            raise ShapeError(f"expected a number, got {value!r}", key=key, value=value)
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise _fail(key, value, "an integer")
        return int(value)
    if hint is bool:
        if not isinstance(value, (bool, np.bool_)):
            raise _fail(key, value, f"true or false{like}")
        return bool(value)
    if hint is str:
        if not isinstance(value, str):
            raise _fail(key, value, f"a name{like}" if like else "a string")
        return value
    return value  # another type (a user's): handed on as given


def signature_types(fn: Callable[..., Any]) -> dict[str, Any]:
    """The keyword-only parameters of a user's experiment function ``fn(arm, *, a=1.0, ...)`` and their types
    (annotations; the type of the default where there is none, ``Any`` for a None default).

    Examples
    --------
    >>> def mine(arm, *, gain: float = 1.0, steps=10, label=None): ...
    >>> {k: type_name(v) for k, v in signature_types(mine).items()}
    {'gain': 'float', 'steps': 'int', 'label': 'any'}
    """
    try:
        hints = typing.get_type_hints(fn)
    except (NameError, TypeError):  # annotations that do not resolve: the defaults' types
        hints = {}
    out = {}
    for p in inspect.signature(fn).parameters.values():
        if p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is not inspect.Parameter.empty:
            guess = Any if p.default is None else (tuple[float, ...] if isinstance(p.default, (list, tuple))
                                                  else type(p.default))
            out[p.name] = hints.get(p.name, guess)
    return out
