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
calling anything.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .errors import ConfigError, UnknownNameError

__all__ = ["ENGINES", "EngineChoice", "overridden", "python_reason", "check_engine", "choose_engine"]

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
def python_reason(obj: object, maths: Iterable[str], declared: str = "compiled_form") -> str | None:
    """``"<Class> overrides <method>()"`` when ``obj`` loses its inherited compiled form, else None.

    Examples
    --------
    >>> class Base:
    ...     def compiled_form(self): return "fast"
    ...     def law(self): return 1
    >>> class Mine(Base):
    ...     def law(self): return 2
    >>> python_reason(Mine(), ["law"])
    'Mine overrides law()'
    """
    name = overridden(type(obj), maths, declared)
    return None if name is None else f"{type(obj).__name__} overrides {name}()"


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


@dataclass(frozen=True)
class EngineChoice:
    """The engine that runs, and why (``reason`` is empty when the compiled loop runs)."""

    engine: str
    reason: str = ""

    @property
    def compiled(self) -> bool:
        """True when the compiled loop runs."""
        return self.engine == "compiled"


def choose_engine(engine: str, reasons: Iterable[str], *, what: str = "this run") -> EngineChoice:
    """Pick the engine from the request and the reasons the compiled loop cannot run.

    Parameters
    ----------
    engine : {"auto", "compiled", "python"}
        What the caller asked for.
    reasons : iterable of str
        Why the compiled loop cannot run (empty: it can), e.g. ``"FreezeJoint overrides velocity()"``.
    what : str, optional
        What is being run, for the error message.

    Returns
    -------
    EngineChoice
        ``compiled`` when asked (or ``auto``) and possible; ``python`` otherwise, with the reason.

    Raises
    ------
    ConfigError
        ``engine="compiled"`` while a reason stands: the message names the class and the method.

    Examples
    --------
    >>> choose_engine("auto", [])
    EngineChoice(engine='compiled', reason='')
    >>> choose_engine("auto", ["Mine overrides law()"]).reason
    'Mine overrides law()'
    """
    check_engine(engine)
    why = "; ".join(dict.fromkeys(r for r in reasons if r))
    if engine == "compiled" and why:
        raise ConfigError(f"the compiled engine cannot run {what}: {why}; use engine='auto' or engine='python'",
                          key="engine", value=engine)
    if engine == "python":
        return EngineChoice("python", why or "engine='python' was asked")
    return EngineChoice("python", why) if why else EngineChoice("compiled")
