"""The named codes shared by every compiled loop (kinematic, dynamic, batch) and its Python side.

Each is an :class:`enum.IntEnum`: the compiled code compares against its members (numba freezes them as
integer constants), the Python side passes ``int(member)`` (one numba signature) and turns a returned
status back into a member. A compiled dispatch over one of these kinds lists every member and raises
:class:`UnknownKind` (naming the enum and its members) for any other value; no dispatch has a
fall-through default branch.

Examples
--------
>>> Integrator.from_label("semi-implicit-euler") is Integrator.SEMI_IMPLICIT_EULER
True
>>> ControlKind.CT.label, int(Status.DIVERGED)
('computed-torque', 1)
"""

from __future__ import annotations

from enum import IntEnum

from ..errors import PeintreError

__all__ = ["Integrator", "Status", "ControlKind", "ResolveMethod", "TaskKind", "Variable", "UnknownKind",
           "CompiledOnly"]


class Integrator(IntEnum):
    """Fixed-step integrators of the compiled loops (the adaptive ones run through scipy)."""

    RK4 = 0
    SEMI_IMPLICIT_EULER = 1
    EULER = 2

    @property
    def label(self) -> str:
        """The user-facing name (``"rk4"``, ``"semi-implicit-euler"``, ``"euler"``)."""
        return self.name.lower().replace("_", "-")

    @classmethod
    def from_label(cls, label: str) -> Integrator:
        """The member named ``label`` (a :class:`KeyError` for a name that has no compiled form)."""
        return _INTEGRATORS[label]


class Status(IntEnum):
    """How a compiled loop ended."""

    COMPLETED = 0
    #: A state, command, acceleration or the energy left the healthy range (the guard stopped the run).
    DIVERGED = 1
    #: The kinematic loop's joint velocity was not finite / huge (the resolver failed).
    VELOCITY_DIVERGED = 2
    #: An adaptive solver (scipy) failed (Python loops only).
    INTEGRATION_FAILED = 3


class ControlKind(IntEnum):
    """The built-in control laws of :func:`peintre._kernels.control.control_law`."""

    ZERO = 0
    CONST = 1
    PD = 2
    PID = 3
    PDG = 4
    FFW = 5
    CT = 6
    TASK1 = 7

    @property
    def label(self) -> str:
        """The name shown on a report."""
        return _CONTROL_LABELS[self]


class ResolveMethod(IntEnum):
    """The redundancy-resolution recursions of :func:`peintre._kernels.linalg.resolve`."""

    AUGMENTED = 0
    PRIORITY = 1
    ROBUST = 2


class TaskKind(IntEnum):
    """The built-in task rows of the compiled CLIK loop."""

    EE_POSITION = 0
    EE_POSE = 1
    JOINT = 2


class Variable(IntEnum):
    """The variable a divergence guard stopped on."""

    Q = 0
    QD = 1
    QDD = 2
    TAU = 3
    ENERGY = 4


class UnknownKind(PeintreError, RuntimeError):
    """A compiled dispatch met a kind it has no branch for (an internal error, named)."""


class CompiledOnly(PeintreError, TypeError):
    """A name of the compiled loops (:mod:`peintre._kernels.kinds`) was called from Python: it exists only as a
    numba overload; its message names the function to call from Python instead."""


_INTEGRATORS = {m.label: m for m in Integrator}
_CONTROL_LABELS = {
    ControlKind.ZERO: "zero",
    ControlKind.CONST: "constant",
    ControlKind.PD: "pd",
    ControlKind.PID: "pid",
    ControlKind.PDG: "pd-gravity",
    ControlKind.FFW: "pd-feedforward",
    ControlKind.CT: "computed-torque",
    ControlKind.TASK1: "task-one-layer",
}
