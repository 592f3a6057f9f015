"""Inequality tasks for strict hierarchies: joint limits with a velocity damper and joint speed limits
(:class:`JointLimits`), and a joint-range band as a hard inequality (:class:`JointBand`).

With the explicit Euler step ``q+ = q + dt qd`` and ``K dt <= 1`` the damper keeps ``q`` inside its
limits at every sample whenever the limit level is feasible: ``q+ - q_max <= (1 - K dt)(q - q_max) <= 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from ..engine import python_reason
from ..errors import ConfigError
from ..model import PlanarArm
from ..tasks.base import Task, check_gain
from ..tasks.objectives import TEN_DEGREES, JointRange
from .hierarchy import Level

__all__ = ["InequalityTask", "JointLimits", "JointBand", "BoundsForm", "TIGHTEN"]


#: Hard bounds that must hold at every sample (speed, torque) are tightened by this relative amount, far
#: above the solver's rounding (~1e-12 relative) and far below any physical meaning.
TIGHTEN = 1e-10


def _per_joint(value: Any, n: int, key: str) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if a.shape != (n,) or np.any(np.isnan(a)):
        raise ConfigError(f"expected a number or {n} numbers (one per joint), got {value!r}", key=key, value=value)
    return a.astype(float)


class BoundsForm(NamedTuple):
    """What the compiled HQP loop runs for an inequality task (see :meth:`InequalityTask.bounds_form`).

    Per chosen joint: the damper's position bounds ``lower, upper`` (rad, +-inf: none) with the gain
    (1/s), the speed limit ``speed`` (rad/s, already tightened; inf: none) and the bounds ``error_lower,
    error_upper`` the task's error is measured from (rad).
    """

    joints: np.ndarray
    gain: float
    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    error_lower: np.ndarray
    error_upper: np.ndarray


class InequalityTask(Task):
    """A task whose level is a set of inequalities on the joint velocity (a :class:`Level`).

    Its ``error`` is the violation of the position bounds (rad): 0 inside them. A subclass runs in the
    compiled HQP loop only through :meth:`bounds_form`, which the built-in ones declare; one that
    overrides :attr:`BOUNDS_MATHS` without declaring its own runs in Python (:mod:`peintre.engine`).
    """

    joints: tuple[int, ...] = ()
    #: The methods the compiled form stands for.
    BOUNDS_MATHS = ("level", "value", "jacobian", "error", "bounds", "speed")

    def bounds_form(self) -> BoundsForm | None:
        """The parameters of the compiled HQP loop, or None (this class declares none)."""
        return None

    def bounds_reason(self) -> str | None:
        """Why this task has no compiled form (e.g. ``"Mine overrides level()"``), or None."""
        return python_reason(self, self.BOUNDS_MATHS, declared="bounds_form")

    def _form(self, lower: np.ndarray, upper: np.ndarray, speed: np.ndarray) -> BoundsForm | None:
        if self.bounds_reason():
            return None
        elo, ehi = self.bounds()
        return BoundsForm(np.asarray(self.joints, dtype=np.int64), float(self.gain), np.asarray(lower, float),
                          np.asarray(upper, float), np.asarray(speed, float), np.asarray(elo, float),
                          np.asarray(ehi, float))

    @property
    def dim(self) -> int:
        return len(self.joints)

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        return np.asarray(q, dtype=float)[..., list(self.joints)]

    def jacobian(self, arm: PlanarArm, q: Any) -> np.ndarray:
        rows = np.zeros((len(self.joints), arm.n))
        rows[np.arange(len(self.joints)), list(self.joints)] = 1.0
        return np.broadcast_to(rows, np.shape(q)[:-1] + rows.shape).copy()

    def jacobian_dot_qd(self, arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
        return np.zeros(np.shape(q)[:-1] + (len(self.joints),))

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        z = np.zeros(np.shape(t) + (len(self.joints),))
        return z, z, z

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Position bounds ``(low, high)`` (rad) of the chosen joints."""
        raise NotImplementedError

    def speed(self) -> np.ndarray:
        """Speed limits (rad/s) of the chosen joints (inf: none)."""
        return np.full(len(self.joints), math.inf)

    def error(self, arm: PlanarArm, t: Any, q: Any) -> np.ndarray:
        x = self.value(arm, q)
        lo, hi = self.bounds()
        return np.maximum(0.0, np.maximum(lo - x, x - hi))

    def level(self, arm: PlanarArm, t: float, q: Any) -> Level:  # type: ignore[override]
        """``Level(C = S, lower, upper)`` with ``S`` selecting the joints and the damped bounds (rad/s)."""
        x = self.value(arm, q)
        lo, hi = self.bounds()
        vmax = self.speed() * (1.0 - TIGHTEN)  # rounding in the solver never reaches the limit itself
        with np.errstate(invalid="ignore"):
            upper = np.minimum(vmax, np.where(np.isfinite(hi), self.gain * (hi - x), math.inf))
            lower = np.maximum(-vmax, np.where(np.isfinite(lo), self.gain * (lo - x), -math.inf))
        # beyond a limit the return speed never exceeds the speed limit
        upper = np.maximum(upper, -vmax)
        lower = np.minimum(lower, vmax)
        return Level.trusted(C=self.jacobian(arm, q), lower=lower, upper=upper)


class JointLimits(InequalityTask):
    """Joint position limits (with a velocity damper) and joint speed limits, as one inequality level.

    Parameters
    ----------
    q_min, q_max : float or array_like, shape (N,)
        Position limits (rad); +-inf for none.
    qd_max : float or array_like, shape (N,), optional
        Speed limits (rad/s). Default inf.
    gain : float, optional
        Damper gain ``K`` (1/s): ``K (q_min - q) <= qd <= K (q_max - q)``. With Euler steps of ``dt``,
        ``K dt <= 1`` keeps every sample inside the limits. Default 50.
    n : int, optional
        Number of joints (when every limit is a scalar). Default: from the arrays, else 4.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> lim = JointLimits(-1.0, 1.0, qd_max=3.0, gain=10.0, n=4)
    >>> lev = lim.level(PlanarArm.default(), 0.0, [0.9, 0.0, 0.0, 0.0])
    >>> lev.lower.round(6).tolist(), lev.upper.round(6).tolist()
    ([-3.0, -3.0, -3.0, -3.0], [1.0, 3.0, 3.0, 3.0])
    """

    label = "joint limits"

    def __init__(self, q_min: Any = -math.inf, q_max: Any = math.inf, *, qd_max: Any = math.inf,
                 gain: float = 50.0, n: int | None = None):
        sizes = [np.size(v) for v in (q_min, q_max, qd_max) if np.ndim(v)]
        n = n if n is not None else (sizes[0] if sizes else 4)
        self.q_min = _per_joint(q_min, n, "q_min")
        self.q_max = _per_joint(q_max, n, "q_max")
        self.qd_max = _per_joint(qd_max, n, "qd_max")
        if np.any(self.q_min > self.q_max):
            raise ConfigError("expected q_min <= q_max on every joint", key="q_min", value=self.q_min.tolist())
        if np.any(self.qd_max < 0):
            raise ConfigError("expected non-negative speed limits", key="qd_max", value=self.qd_max.tolist())
        self.gain = check_gain(gain)
        self.joints = tuple(range(n))

    @classmethod
    def from_arm(cls, arm: PlanarArm, *, gain: float = 50.0) -> JointLimits:
        """The arm's own ``q_min, q_max, qd_max``."""
        return cls(arm.q_min, arm.q_max, qd_max=arm.qd_max, gain=gain, n=arm.n)

    def check(self, arm: PlanarArm) -> None:
        if arm.n != len(self.joints):
            raise ConfigError(f"joint limits for {len(self.joints)} joints on a {arm.n}-joint arm", key="q_min")

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q_min, self.q_max

    def speed(self) -> np.ndarray:
        return self.qd_max

    def bounds_form(self) -> BoundsForm | None:
        """The limits, the damper and the tightened speed limits, for the compiled HQP loop.

        Examples
        --------
        >>> f = JointLimits(-1.0, 1.0, qd_max=3.0, n=2).bounds_form()
        >>> f.upper.tolist(), bool(f.speed[0] < 3.0), f.gain
        ([1.0, 1.0], True, 50.0)
        """
        return self._form(self.q_min, self.q_max, self.qd_max * (1.0 - TIGHTEN))

    def __repr__(self) -> str:
        return (f"JointLimits(q_min={self.q_min.tolist()}, q_max={self.q_max.tolist()}, "
                f"qd_max={self.qd_max.tolist()}, gain={self.gain:g})")


class JointBand(InequalityTask):
    """Chosen joints inside a band ``|q_i - c_i| <= h_i`` as a hard inequality (velocity damper).

    Parameters
    ----------
    joints : sequence of int
        Joint indices (0-based), e.g. ``[0, 3]`` for q1 and q4.
    center, half_width : float or sequence of float, optional
        Band centre and half-width (rad). Default 0 and 10 degrees.
    gain : float, optional
        Damper gain ``K`` (1/s): ``K (c - h + m - q) <= qd <= K (c + h - m - q)``; outside the band the
        joint returns at least at ``K`` times its distance. Default 10.
    margin : float, optional
        ``m`` (rad): the damper aims this far inside the edges, so that a joint starting outside enters
        the band in finite time instead of approaching its edge asymptotically. Default 0.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> band = JointBand([0], half_width=0.1, gain=10.0)
    >>> lev = band.level(PlanarArm.default(), 0.0, [0.3, 0.0, 0.0, 0.0])
    >>> lev.lower.round(12).tolist(), lev.upper.round(12).tolist()
    ([-4.0], [-2.0])
    """

    label = "joint band"

    def __init__(self, joints: Sequence[int], *, center: Any = 0.0, half_width: Any = TEN_DEGREES,
                 gain: float = 10.0, margin: float = 0.0):
        rng = JointRange(joints, center=center, half_width=half_width)
        self.joints, self.center, self.half_width = rng.joints, rng.center, rng.half_width
        self.gain = check_gain(gain)
        self.margin = check_gain(margin, "margin")
        if np.any(self.margin >= self.half_width):
            raise ConfigError(f"expected a margin below the half-width, got {margin!r}", key="margin", value=margin)
        names = ", ".join(f"q{j + 1}" for j in self.joints)
        self.label = f"{names} in +-{math.degrees(float(np.max(self.half_width))):.3g} deg (hard)"

    @classmethod
    def from_objective(cls, objective: JointRange, *, gain: float = 10.0) -> JointBand:
        """The band of a :class:`~peintre.tasks.JointRange` objective, made a hard inequality."""
        return cls(objective.joints, center=objective.center, half_width=objective.half_width, gain=gain)

    def check(self, arm: PlanarArm) -> None:
        JointRange(self.joints).check(arm)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.center - self.half_width, self.center + self.half_width

    def error(self, arm: PlanarArm, t: Any, q: Any) -> np.ndarray:
        x = self.value(arm, q)
        return np.maximum(0.0, np.abs(x - self.center) - self.half_width)

    def bounds_form(self) -> BoundsForm | None:
        """The band narrowed by the margin (the damper's aim), for the compiled HQP loop.

        Examples
        --------
        >>> f = JointBand([0, 3], half_width=0.2, margin=0.05).bounds_form()
        >>> f.joints.tolist(), f.lower.round(12).tolist(), f.error_upper.round(12).tolist()
        ([0, 3], [-0.15, -0.15], [0.2, 0.2])
        """
        h = self.half_width - self.margin
        return self._form(self.center - h, self.center + h, np.full(len(self.joints), math.inf))

    def level(self, arm: PlanarArm, t: float, q: Any) -> Level:  # type: ignore[override]
        x = np.asarray(q, dtype=float)[list(self.joints)]
        h = self.half_width - self.margin
        return Level.trusted(C=self.jacobian(arm, q), lower=self.gain * (self.center - h - x),
                             upper=self.gain * (self.center + h - x))

    def __repr__(self) -> str:
        return (f"JointBand(joints={list(self.joints)}, center={self.center.tolist()}, "
                f"half_width={self.half_width.tolist()}, gain={self.gain:g}, margin={self.margin:g})")

