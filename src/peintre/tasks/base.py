"""The two abstractions of this room: a :class:`Task` (a level for the resolvers) and an :class:`Objective`
(a cost whose gradient drives the null space).
"""

from __future__ import annotations

import abc
import math
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..model import PlanarArm, value_error

__all__ = ["Task", "Objective", "check_gain"]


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
