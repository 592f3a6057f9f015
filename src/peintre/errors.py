"""Exceptions of peintre.

Every error peintre raises derives from :class:`PeintreError`; each subclass also inherits
the matching built-in exception, so ``except ValueError`` keeps working for callers that do
not know peintre. Errors carry the data needed to debug them as attributes.

The family, by the mistake (the same mistake gets the same class in every room)::

    PeintreError
    ├── ConfigError (ValueError)            a value that is not acceptable: a file, a key, a parameter
    │   ├── ShapeError                      an array of the wrong shape, or a NaN / inf anywhere
    │   ├── UnknownNameError (KeyError)     a name that is not known: experiment, preset, series, ...
    │   ├── OutOfRangeError (IndexError)    an index past the end: a joint of the arm, a frame
    │   ├── OutputPathError (OSError)       a file or folder to write that cannot be written
    │   └── DamagedFile (OSError)           a file peintre wrote earlier that is truncated or damaged
    ├── ArgumentTypeError (TypeError)       an argument of the wrong type (e.g. not a PlanarArm)
    ├── SimulationDiverged (RuntimeError)   a run blew up; carries the partial result
    ├── IntegrationFailed (RuntimeError)    an adaptive integrator gave up
    ├── ExperimentFailed (RuntimeError)     an experiment of a study could not produce its result
    └── RenderFailed (RuntimeError)         an external renderer (ffmpeg) failed to write a file

Examples
--------
>>> try:
...     raise UnknownNameError("no preset 'stif'", key="gains", value="stif")
... except KeyError as exc:
...     print(exc, isinstance(exc, ValueError))
gains: no preset 'stif' True
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "PeintreError",
    "ConfigError",
    "ShapeError",
    "UnknownNameError",
    "OutOfRangeError",
    "OutputPathError",
    "DamagedFile",
    "ArgumentTypeError",
    "SimulationDiverged",
    "IntegrationFailed",
    "ExperimentFailed",
    "RenderFailed",
    "RunTooLarge",
    "Infeasible",
]


def _located(message: str, source: str | None, key: str | None) -> str:
    """``"source: key: message"`` (either prefix only when given)."""
    prefix = f"{source}: " if source else ""
    prefix += f"{key}: " if key else ""
    return prefix + message


def locate(exc: PeintreError, source: str | None) -> PeintreError:
    """``exc`` named after the file ``source`` it came from, if it names no file yet (its message gains the
    ``"source: "`` prefix); returned for ``raise locate(exc, path) from None`` or a bare ``raise``.

    Examples
    --------
    >>> str(locate(ConfigError("expected int", key="seed"), "sweep.toml"))
    'sweep.toml: seed: expected int'
    """
    if source and not exc.source and exc.args and isinstance(exc.args[0], str):
        exc.source = source
        exc.args = (f"{source}: {exc.args[0]}", *exc.args[1:])
    return exc


class PeintreError(Exception):
    """Root of every exception raised by peintre.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    source : str, optional
        The file (or ``"--set"``, ``"<argument>"``) the value came from.
    key : str, optional
        The argument or key path, e.g. ``arm``, ``link[2].mass``.
    value : object, optional
        The offending value.
    """

    def __init__(self, message: str = "", *, source: str | None = None, key: str | None = None,
                 value: Any = None) -> None:
        self.source = source
        self.key = key
        self.value = value
        super().__init__(_located(message, source, key))


class ConfigError(PeintreError, ValueError):
    """Invalid configuration: a robot file, a study file, a parameter or a CLI option.

    Takes ``message`` and the keyword-only ``source``, ``key`` and ``value`` of :class:`PeintreError`;
    the message reads ``"source: key: message"``.
    """


class ShapeError(ConfigError):
    """An array argument has the wrong shape, or holds NaN / inf (a number that is NaN included).

    Takes the same ``source``, ``key`` and ``value`` as :class:`ConfigError`, of which it is a kind:
    ``except ConfigError`` catches every bad value, ``except ShapeError`` the shapes and non-finite ones.
    """


class UnknownNameError(ConfigError, KeyError):
    """A name that is not known: an experiment, a preset, an integrator, a series of a Result, ...

    A :class:`ConfigError` (so a ``ValueError``) and a ``KeyError``; the message lists the known names.
    """

    __str__ = Exception.__str__  # not KeyError's repr-quoted message


class OutOfRangeError(ConfigError, IndexError):
    """An index past the end: a joint index on an arm with fewer joints, a frame of an animation.

    A :class:`ConfigError` (so a ``ValueError``) and an ``IndexError``.
    """


class OutputPathError(ConfigError, OSError):
    """A path to write to that cannot be written: a file where a folder is expected (or the reverse), a
    read-only or immutable folder, a path under a file. Raised before anything is written.

    A :class:`ConfigError` (a bad value of an option such as ``--out``; the CLI exits 2) and an ``OSError``
    (what a Python user catches around a write). ``source`` names the option (``--out``) or argument.
    """

    __str__ = Exception.__str__  # the located message, not OSError's "[Errno ...]" form


class DamagedFile(ConfigError, OSError):
    """A file that peintre wrote earlier (a ``data.npz``, a sweep's chunk) that is truncated or damaged.

    A :class:`ConfigError` (the CLI exits 2) and an ``OSError``; ``source`` names the file.
    """

    __str__ = Exception.__str__


class ArgumentTypeError(PeintreError, TypeError):
    """An argument of the wrong type (e.g. an arm that is not a :class:`~peintre.PlanarArm`).

    Takes the ``source``, ``key`` and ``value`` of :class:`PeintreError`.
    """


class SimulationDiverged(PeintreError, RuntimeError):
    """A simulation produced NaN, inf, a huge state or an energy blow-up.

    Attributes
    ----------
    result : Result or None
        The partial result up to the last healthy sample (nothing is lost).
    time : float
        Simulated time (s) at which the divergence was detected.
    variable : str
        ``"q"``, ``"qd"``, ``"qdd"``, ``"tau"`` or ``"energy"``.
    joint : int or None
        Index (0-based) of the offending joint, when it applies.
    """

    def __init__(
        self,
        message: str,
        *,
        result: Any = None,
        time: float = float("nan"),
        variable: str = "",
        joint: int | None = None,
    ) -> None:
        self.result = result
        self.time = time
        self.variable = variable
        self.joint = joint
        super().__init__(message)


class IntegrationFailed(PeintreError, RuntimeError):
    """An adaptive integrator could not meet its tolerance; carries the solver's message."""

    def __init__(self, message: str, *, result: Any = None) -> None:
        self.result = result
        super().__init__(message)


class ExperimentFailed(PeintreError, RuntimeError):
    """An experiment of a study failed; the others still run."""


class RenderFailed(PeintreError, RuntimeError):
    """An external renderer (the ffmpeg of ``imageio-ffmpeg``) failed; the message carries its output."""


class RunTooLarge(ConfigError):
    """A run would take more steps or memory than allowed; refused before anything is allocated.

    Attributes
    ----------
    plan : RunPlan
        The estimate (:class:`peintre.simulation.plan.RunPlan`): steps, samples, bytes per series.
    """

    def __init__(self, message: str, *, plan: Any = None, key: str | None = None, value: Any = None) -> None:
        self.plan = plan
        super().__init__(message, key=key, value=value)


class Infeasible(ConfigError):
    """A run that cannot succeed (a path out of reach, a target outside the joint limits, an unstable
    sampled loop, a target the torque limits cannot hold); refused before it starts.

    Attributes
    ----------
    findings : tuple of Finding
        What the checks found (:class:`peintre.simulation.plan.Finding`), the refusals first.
    """

    def __init__(self, message: str, *, findings: tuple = (), key: str | None = None) -> None:
        self.findings = findings
        super().__init__(message, key=key)
