"""The two abstractions of this room: a :class:`Task` (a level for the resolvers) and an :class:`Objective`
(a cost whose gradient drives the null space).
"""

from __future__ import annotations

import abc
import math
from typing import Any, NamedTuple

import numpy as np

from ..engine import python_reason
from ..errors import ConfigError
from ..model import PlanarArm, value_error

__all__ = ["Task", "Objective", "TaskForm", "ObjectiveForm", "TASK_KINDS", "check_gain"]

#: The task kinds the compiled CLIK loop knows.
TASK_KINDS = ("ee-position", "ee-pose", "joint")


class TaskForm(NamedTuple):
    """What the compiled CLIK loop runs for one task (see :meth:`Task.compiled_form`).

    Parameters
    ----------
    kind : str
        One of :data:`TASK_KINDS`: the tip position, the tip position and orientation, or one joint.
    gain : float
        The CLIK gain K (1/s).
    joint : int
        The joint of a ``"joint"`` task (0-based).
    target : float
        The joint target of a ``"joint"`` task, or the tip orientation of an ``"ee-pose"`` task (rad).
    r, rd : ndarray, shape (T, 2), optional
        The tip position (m) and velocity (m/s) references at the given times (end-effector tasks).
    """

    kind: str
    gain: float
    joint: int = 0
    target: float = 0.0
    r: np.ndarray | None = None
    rd: np.ndarray | None = None


class ObjectiveForm(NamedTuple):
    """What the compiled CLIK loop runs for one objective: ``qd0 = b - a q + k_w grad w - k_l grad H_l``.

    Parameters
    ----------
    a, b : ndarray, shape (N,)
        The linear part (1/s and rad/s): a quadratic cost such as :class:`~peintre.tasks.JointRange`.
    manipulability : float
        ``k_w`` of the manipulability gradient kernel (0: none).
    limits : float
        ``k_l`` of the joint-limit barrier gradient kernel (0: none).
    """

    a: np.ndarray
    b: np.ndarray
    manipulability: float = 0.0
    limits: float = 0.0


def check_gain(value: Any, key: str = "gain") -> float:
    """Return ``value`` as a non-negative finite float, or raise a :class:`ConfigError` naming ``key``.

    Examples
    --------
    >>> check_gain(10)
    10.0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"expected a non-negative number, got {value!r}", key=key, value=value)
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise value_error(v)(f"expected a non-negative finite number, got {value!r}", key=key, value=value)
    return v


class Task(abc.ABC):
    """A task ``x(q)`` in R^m with a reference ``x_d(t)``, resolved by closed-loop inverse kinematics.

    Velocity level (a level ``(J, v)`` for the resolvers): ``J(q) qd = xd_d(t) + K e``,
    ``e = x_d(t) - x(q)``. Acceleration level: ``J qdd = xdd_d + Kd (xd_d - J qd) + Kp e - Jdot qd``.

    Subclasses give :attr:`dim`, :meth:`value`, :meth:`jacobian`, :meth:`jacobian_dot_qd` and
    :meth:`reference`; :meth:`error` may be overridden (e.g. to wrap angles).
    """

    #: Feedback gain K (1/s).
    gain: float = 0.0
    #: Short label, used in result metadata.
    label: str = "task"
    #: The methods a compiled form stands for: a subclass overriding one of them runs in Python.
    MATHS = ("level", "value", "jacobian", "error", "reference")

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """The parameters the compiled CLIK loop runs at ``times`` (s), or None: a Python task has none.

        The built-in tasks declare theirs; a subclass overriding one of :attr:`MATHS` without declaring
        its own loses it (see :mod:`peintre.engine`) and runs in the Python loop.
        """
        del times
        return None

    def engine_reason(self) -> str | None:
        """Why this task runs in Python (e.g. ``"ElbowTask overrides value()"``), or None."""
        return python_reason(self, self.MATHS)

    @property
    @abc.abstractmethod
    def dim(self) -> int:
        """Task dimension m."""

    @abc.abstractmethod
    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """Task value ``x(q)``, shape (..., m)."""

    @abc.abstractmethod
    def jacobian(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """Task Jacobian ``dx/dq``, shape (..., m, N)."""

    @abc.abstractmethod
    def jacobian_dot_qd(self, arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
        """``Jdot(q, qd) qd``, shape (..., m)."""

    @abc.abstractmethod
    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired value, velocity and acceleration at times ``t``: each of shape ``t.shape + (m,)``."""

    def check(self, arm: PlanarArm) -> None:  # noqa: B027 - optional hook
        """Raise a :class:`ConfigError` if the task does not fit ``arm`` (default: nothing to check)."""

    def error(self, arm: PlanarArm, t: Any, q: Any) -> np.ndarray:
        """Task error ``e = x_d(t) - x(q)``, shape (..., m)."""
        return self.reference(t)[0] - self.value(arm, q)

    def level(self, arm: PlanarArm, t: float, q: Any) -> tuple[np.ndarray, np.ndarray]:
        """The velocity-level pair ``(J, xd_d + K e)`` at one time and configuration."""
        _, xd, _ = self.reference(t)
        return self.jacobian(arm, q), xd + self.gain * self.error(arm, t, q)

    def acceleration_level(
        self, arm: PlanarArm, t: float, q: Any, qd: Any, *, kp: float, kd: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The acceleration-level triple ``(J, Jdot qd, xdd_d + Kd (xd_d - J qd) + Kp e)``.

        Parameters
        ----------
        arm : PlanarArm
        t : float
            Time (s).
        q, qd : array_like, shape (N,)
            Joint angles (rad) and velocities (rad/s).
        kp, kd : float
            Task-space stiffness (1/s^2) and damping (1/s) gains.

        Returns
        -------
        tuple
            What :meth:`peintre.redundancy.Resolver.resolve_acceleration` takes for one level.
        """
        _, xd, xdd = self.reference(t)
        J = self.jacobian(arm, q)
        qda = np.asarray(qd, dtype=float)
        ref = xdd + kd * (xd - J @ qda) + kp * self.error(arm, t, q)
        return J, self.jacobian_dot_qd(arm, q, qda), ref


class Objective(abc.ABC):
    """A scalar cost ``H(q)`` minimised in the null space: ``qd0 = -k0 grad H(q)``.

    Subclasses give :meth:`value` and :meth:`gradient` (analytic); ``gain`` is ``k0``.
    """

    gain: float = 1.0
    label: str = "objective"
    #: The methods a compiled form stands for: a subclass overriding one of them runs in Python.
    MATHS = ("gradient", "null_velocity")

    def compiled_form(self, n: int) -> ObjectiveForm | None:
        """The parameters the compiled CLIK loop runs for ``n`` joints, or None: a Python objective has none."""
        del n
        return None

    def engine_reason(self) -> str | None:
        """Why this objective runs in Python (e.g. ``"Mine overrides gradient()"``), or None."""
        return python_reason(self, self.MATHS)

    @abc.abstractmethod
    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """Cost ``H(q)``, shape (...)."""

    @abc.abstractmethod
    def gradient(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """``grad H(q)``, shape (..., N)."""

    def check(self, arm: PlanarArm) -> None:  # noqa: B027 - optional hook
        """Raise a :class:`ConfigError` if the objective does not fit ``arm``."""

    def null_velocity(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """``-k0 grad H(q)``, shape (..., N) (rad/s)."""
        return -self.gain * self.gradient(arm, q)
