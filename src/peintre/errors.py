"""Exceptions of peintre.

Every error peintre raises derives from :class:`PeintreError`; each subclass also inherits
the matching built-in exception, so ``except ValueError`` keeps working for callers that do
not know peintre. Errors carry the data needed to debug them as attributes.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "PeintreError",
    "ConfigError",
    "ShapeError",
    "SimulationDiverged",
    "IntegrationFailed",
    "ExperimentFailed",
    "RunTooLarge",
    "Infeasible",
]


class PeintreError(Exception):
    """Root of every exception raised by peintre."""


class ConfigError(PeintreError, ValueError):
    """Invalid configuration: a robot file, a study file, a parameter or a CLI option.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    source : str, optional
        The file (or ``"<argument>"``) the value came from.
    key : str, optional
        The key path, e.g. ``link[2].mass``.
    value : object, optional
        The offending value.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        key: str | None = None,
        value: Any = None,
    ) -> None:
        self.source = source
        self.key = key
        self.value = value
        prefix = ""
        if source:
            prefix += f"{source}: "
        if key:
            prefix += f"{key}: "
        super().__init__(prefix + message)


class ShapeError(PeintreError, ValueError):
    """An array argument has the wrong shape, or holds NaN / inf."""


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
