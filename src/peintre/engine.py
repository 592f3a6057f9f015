"""Which engine runs an object: the compiled form it declares, or its Python methods.

Every resolver, task, objective and controller declares its compiled form with a method
``compiled_form(...)`` (the parameters the compiled loop runs) or declares that it has none (the method
returns ``None``). The rule for a subclass:

- it inherits the compiled form of the nearest class of its ancestry that *declares* ``compiled_form``
  (defines it in its own body), as long as it does not override the maths that form stands for (a
  resolver's ``velocity``, a task's ``level``, an objective's ``gradient``, a controller's ``torque``...);
- once it overrides one of them without declaring a compiled form of its own, the inherited form would
  run some other code than the user's, so it has none: the object runs through the Python path, with the
  same semantics (same zero-order hold, same integrators, same Result), and ``Result.meta`` says why
  (``engine_reason``, e.g. ``"FreezeJoint overrides velocity()"``).

Overrides are found by comparing class attributes (``type(obj).velocity is not Owner.velocity``), never by
calling anything. A compiled form is honoured only when it is the object's own: a class that borrows
``compiled_form`` (or ``spec``) from a built-in without deriving from it runs in Python, named.

:func:`decide` is the one rule every loop, the batch, the sweeps and the pre-flight ask: for the objects of a
run (controller, resolver, tasks, objectives) and its integrator, which engine runs and, object by object,
which form of it (:class:`Part`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from .errors import ConfigError, UnknownNameError

__all__ = ["ENGINES", "EngineChoice", "Form", "Part", "overridden", "python_reason", "check_engine",
           "verdict", "decide"]

#: The values of the ``engine`` argument of the simulators.
ENGINES = ("auto", "compiled", "python")


def _owner(cls: type, declared: str) -> type:
    """The nearest class of ``cls``'s ancestry whose body defines ``declared``."""
    return next((c for c in cls.__mro__ if declared in vars(c)), object)


def overridden(cls: type, maths: Iterable[str], declared: str = "compiled_form") -> str | None:
    """The first of ``maths`` that ``cls`` defines differently from the class that declared its compiled form.

    Parameters
    ----------
    cls : type
        The class of the object about to run.
    maths : iterable of str
        Names of the methods the compiled form stands for (e.g. ``("velocity", "resolve")``).
    declared : str, optional
        Name of the method that declares a compiled form. Default ``"compiled_form"``.

    Returns
    -------
    str or None
        The name of the overridden method, or None when the inherited compiled form still describes ``cls``.

    Examples
    --------
    >>> class Base:
    ...     def compiled_form(self): return "fast"
    ...     def law(self): return 1
    >>> class Mine(Base):
    ...     def law(self): return 2
    >>> overridden(Mine, ["law"]), overridden(Base, ["law"])
    ('law', None)
    """
    owner = _owner(cls, declared)
    for name in maths:
        if getattr(cls, name, None) is not getattr(owner, name, None):
            return name
    return None


# Alike on purpose: this doctest and overridden()'s define the same Base/Mine classes, so that each
# example reads and runs alone.
def _borrowed_from(cls: type, fn: Any) -> str | None:
    """The class name ``fn`` was written in when that class is not in ``cls``'s ancestry, else None."""
    fn = getattr(fn, "__func__", fn)
    home, _, _ = getattr(fn, "__qualname__", "").rpartition(".")
    if not home or home.endswith("<locals>"):
        return None  # a function written outside any class body: the user's own
    module = getattr(fn, "__module__", None)
    if any(c.__qualname__ == home and c.__module__ == module for c in cls.__mro__):
        return None
    return home.rpartition(".")[2]


def python_reason(obj: object, maths: Iterable[str], declared: str = "compiled_form") -> str | None:
    """Why ``obj`` has no compiled form of its own, else None.

    ``"<Class> overrides <method>()"`` when it changes the maths of the form it inherits; ``"<Class> declares
    no <declared>()"`` when it has none; ``"<Class> borrows <declared>() from <Owner>"`` when its class took the
    method from a class it does not derive from (the form would describe the other class's law).

    Examples
    --------
    >>> class Base:
    ...     def compiled_form(self): return "fast"
    ...     def law(self): return 1
    >>> class Mine(Base):
    ...     def law(self): return 2
    >>> python_reason(Mine(), ["law"])
    'Mine overrides law()'
    >>> class Borrower:
    ...     compiled_form = Base.compiled_form
    >>> python_reason(Borrower(), [])
    'Borrower borrows compiled_form() from Base without deriving from it'
    """
    cls = type(obj)
    owner = _owner(cls, declared)
    if owner is object:
        return f"{cls.__name__} declares no {declared}()"
    origin = _borrowed_from(cls, vars(owner)[declared])
    if origin is not None:
        return f"{cls.__name__} borrows {declared}() from {origin} without deriving from it"
    name = overridden(cls, maths, declared)
    return None if name is None else f"{cls.__name__} overrides {name}()"


def check_engine(engine: object) -> str:
    """``engine`` if it is one of :data:`ENGINES`, else a :class:`ConfigError` naming it.

    Examples
    --------
    >>> check_engine("auto")
    'auto'
    """
    if not isinstance(engine, str) or engine not in ENGINES:
        raise UnknownNameError(f"expected one of {', '.join(ENGINES)}, got {engine!r}", key="engine", value=engine)
    return engine


class Form(StrEnum):
    """Which form of an object runs: its compiled form inside the compiled loop, one compiled call per control
    tick from the Python loop (the HQP controller), or its Python methods."""

    COMPILED = "compiled"
    TICK = "compiled tick"
    PYTHON = "python"


@dataclass(frozen=True)
class Part:
    """One object of a run and the form of it that runs (``reason``: why not the compiled one)."""

    role: str
    name: str
    form: Form
    reason: str = ""

    def describe(self) -> str:
        """``"controller PD: compiled"``, ``"task 1 MyTask: python (MyTask overrides level())"``."""
        why = f" ({self.reason})" if self.reason else ""
        return f"{self.role} {self.name}: {self.form.value}{why}"


@dataclass(frozen=True)
class EngineChoice:
    """The engine that runs, and why (``reason`` is empty when the compiled loop runs); ``parts``: the form of
    each object of the run."""

    engine: str
    reason: str = ""
    parts: tuple[Part, ...] = ()

    @property
    def compiled(self) -> bool:
        """True when the compiled loop runs."""
        return self.engine == "compiled"


#: How an object declares its compiled form, and the method that says why it has none: an inequality level of
#: the compiled HQP loop declares ``bounds_form``; every other resolver, task, objective and controller
#: ``compiled_form`` (checked in this order).
DECLARATIONS = (("bounds_form", "bounds_reason"), ("compiled_form", "engine_reason"))


def _name(obj: Any) -> str:
    return getattr(obj, "__name__", None) or type(obj).__name__


def verdict(obj: Any, role: str) -> Part:
    """The form of ``obj`` that runs (:class:`Part`), by the rule of this module.

    An object with ``compiled_tick()`` (the HQP controller) runs one compiled call per tick when it says so; an
    object that declares its own ``compiled_form`` (``bounds_form``: :data:`DECLARATIONS`) runs it unless its
    ``engine_reason()`` (``bounds_reason()``, or an override of its ``MATHS``) says otherwise; anything else (a
    plain callable, an object without a declared form, a borrowed form) runs in Python, named.

    Examples
    --------
    >>> verdict(lambda t, q, qd: q, "controller").describe()
    "controller <lambda>: python (the controller '<lambda>' is a Python callable)"
    """
    name = _name(obj)
    tick = getattr(obj, "compiled_tick", None)
    if callable(tick):
        if tick():
            return Part(role, name, Form.TICK, f"{name} runs one compiled tick per control period from the Python loop")
        return Part(role, name, Form.PYTHON, python_reason(obj, getattr(obj, "MATHS", ()), "compiled_tick")
                    or f"{name} runs its Python tick")
    if not hasattr(type(obj), "compiled_form") and callable(obj) and not hasattr(obj, "torque"):
        return Part(role, name, Form.PYTHON, f"the {role} {name!r} is a Python callable")
    declared, reason_of = next(((d, r) for d, r in DECLARATIONS if hasattr(type(obj), d)), DECLARATIONS[-1])
    own = python_reason(obj, (), declared)
    if own is None:
        reason_of = getattr(obj, reason_of, None)
        own = reason_of() if callable(reason_of) else python_reason(obj, getattr(obj, "MATHS", ()), declared)
    return Part(role, name, Form.PYTHON, own) if own else Part(role, name, Form.COMPILED)


def decide(engine: str, parts: Sequence[tuple[str, Any]], *, runs_python: Sequence[str] = (),
           what: str = "this run") -> EngineChoice:
    """The engine of a run of ``parts`` (``(role, object)`` pairs), and the form of each object.

    Parameters
    ----------
    engine : {"auto", "compiled", "python"}
        What the caller asked for.
    parts : sequence of (str, object)
        The run's objects with their role: ``("controller", pd)``, ``("resolver", r)``, ``("task 1", t)``...
    runs_python : sequence of str, optional
        Other reasons the compiled loop cannot run (e.g. an adaptive integrator).
    what : str, optional
        What is being run, for the error message.

    Returns
    -------
    EngineChoice
        ``compiled`` when every object runs compiled and nothing else stands in the way (and the caller did not
        ask for Python); the reasons otherwise; ``parts`` holds every object's :class:`Part`.

    Raises
    ------
    ConfigError
        ``engine="compiled"`` while a reason stands: the message names the class and the method.

    Examples
    --------
    >>> class Law:
    ...     def compiled_form(self): return "fast"
    >>> decide("auto", [("controller", Law())])
    EngineChoice(engine='compiled', reason='', parts=(Part(role='controller', name='Law', form=<Form.COMPILED: \
'compiled'>, reason=''),))
    >>> decide("auto", [("controller", print)]).reason
    "the controller 'print' is a Python callable"
    """
    verdicts = tuple(verdict(obj, role) for role, obj in parts)
    choice = _pick(engine, [*runs_python, *(p.reason for p in verdicts if p.form is not Form.COMPILED)], what)
    return EngineChoice(choice.engine, choice.reason, verdicts)


def _pick(engine: str, reasons: Iterable[str], what: str) -> EngineChoice:
    """The engine from the request and the reasons the compiled loop cannot run (see :func:`decide`)."""
    check_engine(engine)
    why = "; ".join(dict.fromkeys(r for r in reasons if r))
    if engine == "compiled" and why:
        raise ConfigError(f"the compiled engine cannot run {what}: {why}; use engine='auto' or engine='python'",
                          key="engine", value=engine)
    if engine == "python":
        return EngineChoice("python", why or "engine='python' was asked")
    return EngineChoice("python", why) if why else EngineChoice("compiled")
