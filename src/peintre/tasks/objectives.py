"""Objectives for the null space, each with an analytic gradient: ``qd0 = -k0 grad H(q)``.

- :class:`JointRange`: keep chosen joints near a centre (the study's +-10 degree band on q1 and q4);
- :class:`Manipulability`: maximise ``w = sqrt(det(J J^T))`` (cost ``-w``);
- :class:`JointLimitDistance`: stay away from the arm's joint limits (a barrier);
- :class:`CustomObjective`: a gradient the user supplies.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._kernels import packed
from .._kernels.batch import limit_barrier_grad_many, manipulability_grad_many
from .._validate import joint_array
from ..errors import ConfigError, OutOfRangeError
from ..kinematics import _theta
from ..model import PlanarArm
from .base import Objective, ObjectiveForm, check_gain

#: The study's band half-width (rad).
TEN_DEGREES = math.radians(10.0)

__all__ = ["JointRange", "Manipulability", "JointLimitDistance", "CustomObjective", "null_space_velocity"]


def _per_joint(value: Any, k: int, key: str, *, positive: bool) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (k,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if a.shape != (k,):
        raise ConfigError(f"expected a number or {k} numbers (one per chosen joint), got {value!r}", key=key)
    if not np.all(np.isfinite(a)) or (positive and np.any(a <= 0)):
        rule = "positive finite" if positive else "finite"
        raise ConfigError(f"expected {rule} numbers, got {value!r}", key=key, value=value)
    return a.astype(float)


class JointRange(Objective):
    """Keep chosen joints inside a band around a centre.

    Parameters
    ----------
    joints : sequence of int
        Joint indices (0-based), e.g. ``[0, 3]`` for q1 and q4.
    center : float or sequence of float, optional
        Centre of each band (rad). Default 0.
    half_width : float or sequence of float, optional
        Half-width of each band (rad). Default 10 degrees.
    gain : float, optional
        ``k0`` (rad^2/s: the null-space velocity is ``-k0 (q_i - c_i) / h_i^2``). Default 0.1.

    Notes
    -----
    ``H(q) = 1/2 sum_i ((q_i - c_i) / h_i)^2``, ``dH/dq_i = (q_i - c_i) / h_i^2`` (angles not wrapped).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> obj = JointRange([0, 3], half_width=0.5)
    >>> obj.gradient(PlanarArm.default(), [0.5, 1.0, 1.0, -0.25]).tolist()
    [2.0, 0.0, 0.0, -1.0]
    """

    label = "joint-range"

    def __init__(self, joints: Sequence[int], *, center: Any = 0.0, half_width: Any = TEN_DEGREES,
                 gain: float = 0.1):
        js = list(joints) if not isinstance(joints, (int, np.integer)) else [joints]
        if not js or any(isinstance(j, bool) or not isinstance(j, (int, np.integer)) or j < 0 for j in js):
            raise ConfigError(f"expected joint indices >= 0, got {joints!r}", key="joints", value=joints)
        if len(set(js)) != len(js):
            raise ConfigError(f"a joint is listed twice: {joints!r}", key="joints", value=joints)
        self.joints = tuple(int(j) for j in js)
        self.center = _per_joint(center, len(js), "center", positive=False)
        self.half_width = _per_joint(half_width, len(js), "half_width", positive=True)
        self.gain = check_gain(gain)

    def check(self, arm: PlanarArm) -> None:
        bad = [j for j in self.joints if j >= arm.n]
        if bad:
            raise OutOfRangeError(f"joint index {bad[0]} is out of range for a {arm.n}-joint arm", key="joints",
                                  value=bad[0])

    def compiled_form(self, n: int) -> ObjectiveForm | None:
        """``qd0 = k0 (b - a q)`` for the compiled CLIK loop (None if overridden)."""
        if self.engine_reason():
            return None
        a, b = self.weights(n)
        return ObjectiveForm(self.gain * a, self.gain * b)

    def weights(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)`` of shape (N,) with ``grad H = a q - b`` (``a_i = 1 / h_i^2``, ``b_i = c_i / h_i^2``)."""
        a = np.zeros(n)
        b = np.zeros(n)
        idx = list(self.joints)
        a[idx] = 1.0 / self.half_width**2
        b[idx] = self.center / self.half_width**2
        return a, b

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        self.check(arm)
        qa = joint_array(q, arm.n, "q")
        z = (qa[..., list(self.joints)] - self.center) / self.half_width
        return 0.5 * np.sum(z**2, axis=-1)

    def gradient(self, arm: PlanarArm, q: Any) -> np.ndarray:
        self.check(arm)
        qa = joint_array(q, arm.n, "q")
        a, b = self.weights(arm.n)
        return a * qa - b


class Manipulability(Objective):
    """Maximise the manipulability of the tip position: cost ``H = -w(q)``, ``w = sqrt(det(J J^T))``.

    Parameters
    ----------
    gain : float, optional
        ``k0`` (1/(m^2 s)). Default 1.

    Notes
    -----
    ``dw/dq_k = w tr((J J^T)^-1 (dJ/dq_k) J^T)``; for the planar arm ``dJ_j/dq_k =
    -s_j s_k sum_{i >= max(j, k)} l_i (cos theta_i, sin theta_i)`` (``s`` the axis signs). At an exact
    singularity (``w = 0``) the gradient is set to 0.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> g = Manipulability().gradient(PlanarArm.default(), [0.3, 0.5, 0.5, 0.5])
    >>> g.shape
    (4,)
    """

    label = "manipulability"

    def __init__(self, *, gain: float = 1.0):
        self.gain = check_gain(gain)

    def compiled_form(self, n: int) -> ObjectiveForm | None:
        """The manipulability gradient kernel with gain ``k0`` (None if overridden)."""
        return None if self.engine_reason() else ObjectiveForm(np.zeros(n), np.zeros(n), manipulability=self.gain)

    @staticmethod
    def _sums(arm: PlanarArm, q: Any) -> tuple[np.ndarray, np.ndarray]:
        qa = joint_array(q, arm.n, "q")
        th = _theta(arm, qa)  # the general chain's absolute angles (offsets, base angle, axis signs)
        C = np.flip(np.cumsum(np.flip(arm.lengths * np.cos(th), -1), -1), -1)
        S = np.flip(np.cumsum(np.flip(arm.lengths * np.sin(th), -1), -1), -1)
        return C, S

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        C, S = self._sums(arm, q)
        det = np.sum(S**2, -1) * np.sum(C**2, -1) - np.sum(S * C, -1) ** 2
        return -np.sqrt(np.maximum(det, 0.0))

    def gradient(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """``dH/dq = -dw/dq``, shape (..., N), by the compiled kernel the CLIK loop runs (one transcription)."""
        qa = joint_array(q, arm.n, "q")
        flat = np.ascontiguousarray(qa.reshape(-1, arm.n))
        out = np.empty_like(flat)
        manipulability_grad_many(packed(arm), flat, np.empty((2, arm.n)), out)
        return -out.reshape(qa.shape)


class JointLimitDistance(Objective):
    """Stay away from the arm's joint limits (a barrier that is 1 at mid-range and infinite at a limit).

    Parameters
    ----------
    gain : float, optional
        ``k0`` (rad^2/s). Default 0.01.

    Notes
    -----
    ``H(q) = sum_i (q_max,i - q_min,i)^2 / (4 (q_max,i - q_i)(q_i - q_min,i))`` over the joints with
    finite limits (Zghal, Dubey and Euler); ``dH/dq_i = (q_max - q_min)^2 (2 q_i - q_max - q_min) /
    (4 (q_max - q_i)^2 (q_i - q_min)^2)``. Defined strictly inside the limits.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = PlanarArm.default().replace(q_min=[-1.0] * 4, q_max=[1.0] * 4)
    >>> float(JointLimitDistance().value(arm, [0.0, 0.0, 0.0, 0.0]))
    4.0
    """

    label = "joint-limits"

    def __init__(self, *, gain: float = 0.01):
        self.gain = check_gain(gain)

    def compiled_form(self, n: int) -> ObjectiveForm | None:
        """The joint-limit barrier gradient kernel with gain ``k0`` (None if overridden)."""
        return None if self.engine_reason() else ObjectiveForm(np.zeros(n), np.zeros(n), limits=self.gain)

    def check(self, arm: PlanarArm) -> None:
        if not np.any(np.isfinite(arm.q_min) & np.isfinite(arm.q_max)):
            raise ConfigError("the arm has no finite joint limits to stay away from", key="q_min")

    def _parts(self, arm: PlanarArm, q: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        qa = joint_array(q, arm.n, "q")
        fin = np.isfinite(arm.q_min) & np.isfinite(arm.q_max) & (arm.q_max > arm.q_min)
        lo = np.where(fin, arm.q_min, -1.0)
        hi = np.where(fin, arm.q_max, 1.0)
        return qa, lo, hi, fin

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        qa, lo, hi, fin = self._parts(arm, q)
        h = (hi - lo) ** 2 / (4 * (hi - qa) * (qa - lo))
        return np.sum(np.where(fin, h, 0.0), axis=-1)

    def gradient(self, arm: PlanarArm, q: Any) -> np.ndarray:
        """``dH/dq``, shape (..., N) (0 on joints without finite limits), by the compiled kernel the CLIK loop
        runs (one transcription)."""
        qa = joint_array(q, arm.n, "q")
        flat = np.ascontiguousarray(qa.reshape(-1, arm.n))
        out = np.empty_like(flat)
        limit_barrier_grad_many(flat, np.ascontiguousarray(arm.q_min, dtype=float),
                                np.ascontiguousarray(arm.q_max, dtype=float), out)
        return out.reshape(qa.shape)


class CustomObjective(Objective):
    """An objective given by the user's gradient (and optionally value).

    Parameters
    ----------
    gradient : callable
        ``gradient(arm, q) -> (N,)`` for one configuration ``q`` (N,).
    value : callable, optional
        ``value(arm, q) -> float``.
    gain : float, optional
        ``k0``. Default 1.
    label : str, optional

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> obj = CustomObjective(lambda arm, q: 2 * q, gain=0.5)
    >>> obj.null_velocity(PlanarArm.default(), np.ones(4)).tolist()
    [-1.0, -1.0, -1.0, -1.0]
    """

    def __init__(self, gradient: Callable[[PlanarArm, np.ndarray], Any], *,
                 value: Callable[[PlanarArm, np.ndarray], Any] | None = None, gain: float = 1.0,
                 label: str = "custom"):
        if not callable(gradient):
            raise ConfigError(f"expected a callable gradient(arm, q), got {gradient!r}", key="gradient")
        self._gradient = gradient
        self._value = value
        self.gain = check_gain(gain)
        self.label = str(label)

    def compiled_form(self, n: int) -> None:
        """Declared: none (the gradient is the user's Python function)."""
        del n

    def engine_reason(self) -> str | None:
        """A user's gradient function has no compiled form: always the Python loop."""
        return "CustomObjective has no compiled form (its gradient is a Python function)"

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        if self._value is None:
            raise ConfigError("this custom objective was given no value function", key="value")
        qa = joint_array(q, arm.n, "q")
        return np.asarray(self._value(arm, qa), dtype=float)

    def gradient(self, arm: PlanarArm, q: Any) -> np.ndarray:
        qa = joint_array(q, arm.n, "q")
        g = np.asarray(self._gradient(arm, qa), dtype=float)
        if g.shape != qa.shape or not np.all(np.isfinite(g)):
            raise ConfigError(
                f"the custom gradient returned shape {g.shape} (or non-finite values); expected finite {qa.shape}",
                key="gradient",
            )
        return g


def null_space_velocity(arm: PlanarArm, q: Any, objectives: Sequence[Objective]) -> np.ndarray:
    """Sum of ``-k0_j grad H_j(q)`` over the objectives, shape (..., N) (rad/s).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> objs = [JointRange([0], half_width=1.0, gain=1.0)]
    >>> null_space_velocity(PlanarArm.default(), [0.1, 0.0, 0.0, 0.0], objs).tolist()
    [-0.1, -0.0, -0.0, -0.0]
    """
    qa = joint_array(q, arm.n, "q")
    out = np.zeros(qa.shape)
    for obj in objectives:
        out = out + obj.null_velocity(arm, qa)
    return out
