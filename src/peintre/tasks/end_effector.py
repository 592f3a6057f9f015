"""End-effector task: the tip follows a trajectory (position, optionally a fixed orientation)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._kernels import packed
from .._kernels.objectives import fk_jac
from ..errors import ConfigError
from ..kinematics import forward_kinematics, jacobian, jacobian_dot_qd
from ..model import PlanarArm
from .base import Task, TaskForm, check_gain

__all__ = ["EndEffectorTask", "wrap_angle"]


def wrap_angle(a: Any) -> np.ndarray:
    """Wrap angles to ``[-pi, pi)`` (rad).

    Examples
    --------
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


class EndEffectorTask(Task):
    """The tip position (and optionally its orientation) follows a trajectory.

    Parameters
    ----------
    trajectory : object with ``evaluate(t) -> (r, rd, rdd)``
        E.g. :class:`peintre.Circle`; positions (m), velocities (m/s), accelerations (m/s^2), each
        ``t.shape + (2,)``.
    gain : float, optional
        CLIK gain K (1/s). Default 10.
    orientation : float, optional
        If given, also hold the tip angle ``phi = q_1 + ... + q_N`` at this value (rad): m = 3.

    Notes
    -----
    ``x(q) = f(q)`` (m = 2) or ``(f(q), phi(q))`` (m = 3); ``e = x_d - x`` with the angle error wrapped
    to ``[-pi, pi)``; the level is ``J(q) qd = rd_d(t) + K e``.

    Examples
    --------
    >>> from peintre import Circle, PlanarArm
    >>> task = EndEffectorTask(Circle((0.5, 0.5), 0.5, 10.0), gain=5.0)
    >>> J, v = task.level(PlanarArm.default(), 0.0, [0.0, 0.0, 0.0, 0.0])
    >>> J.shape, v.round(4).tolist()
    ((2, 4), [-7.1858, 0.0])
    """

    label = "end-effector"

    def __init__(self, trajectory: Any, *, gain: float = 10.0, orientation: float | None = None):
        if not callable(getattr(trajectory, "evaluate", None)):
            raise ConfigError(
                f"expected a trajectory with evaluate(t) -> (r, rd, rdd), got {trajectory!r}", key="trajectory"
            )
        self.trajectory = trajectory
        self.gain = check_gain(gain)
        if orientation is not None:
            if isinstance(orientation, bool) or not isinstance(orientation, (int, float)) or not math.isfinite(
                orientation
            ):
                raise ConfigError(f"expected an angle in rad, got {orientation!r}", key="orientation")
            orientation = float(orientation)
        self.orientation = orientation

    @property
    def dim(self) -> int:
        return 2 if self.orientation is None else 3

    @property
    def duration(self) -> float | None:
        """Duration of the trajectory (s), when it has one."""
        d = getattr(self.trajectory, "duration", None)
        return None if d is None else float(d)

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """The tip references at ``times`` and the gain, for the compiled CLIK loop (None if overridden)."""
        if self.engine_reason():
            return None
        r, rd, _ = self.trajectory.evaluate(np.asarray(times, dtype=float))
        kind = "ee-position" if self.orientation is None else "ee-pose"
        return TaskForm(kind, self.gain, target=0.0 if self.orientation is None else self.orientation,
                        r=np.asarray(r, float).reshape(-1, 2), rd=np.asarray(rd, float).reshape(-1, 2))

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        return forward_kinematics(arm, q, orientation=self.orientation is not None)

    def jacobian(self, arm: PlanarArm, q: Any) -> np.ndarray:
        return jacobian(arm, q, orientation=self.orientation is not None)

    def jacobian_dot_qd(self, arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
        a = jacobian_dot_qd(arm, q, qd)
        if self.orientation is None:
            return a
        return np.concatenate([a, np.zeros(a.shape[:-1] + (1,))], axis=-1)

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, rd, rdd = (np.asarray(x, dtype=float) for x in self.trajectory.evaluate(np.asarray(t, dtype=float)))
        if self.orientation is None:
            return r, rd, rdd
        phi = np.full(r.shape[:-1] + (1,), self.orientation)
        zero = np.zeros_like(phi)
        return (np.concatenate([r, phi], -1), np.concatenate([rd, zero], -1), np.concatenate([rdd, zero], -1))

    def error(self, arm: PlanarArm, t: Any, q: Any) -> np.ndarray:
        e = self.reference(t)[0] - self.value(arm, q)
        if self.orientation is not None:
            e[..., 2] = wrap_angle(e[..., 2])
        return e

    def level(self, arm: PlanarArm, t: float, q: Any) -> tuple[np.ndarray, np.ndarray]:
        qa = np.asarray(q, dtype=float)
        if qa.shape != (arm.n,) or self._python_maths():
            return super().level(arm, t, q)
        x, J = fk_jac(packed(arm), qa)
        r_d, rd_d, _ = self.trajectory.evaluate(np.asarray(float(t)))
        m = self.dim
        e = np.empty(m)
        v = np.empty(m)
        e[:2] = np.asarray(r_d, dtype=float).reshape(2) - x[:2]
        v[:2] = np.asarray(rd_d, dtype=float).reshape(2)
        if m == 3:
            e[2] = float(wrap_angle(self.orientation - x[2]))
            v[2] = 0.0
        return J[:m].copy(), v + self.gain * e

    def _python_maths(self) -> bool:
        """True when a subclass redefines a part of the level (then :meth:`level` calls those methods)."""
        cls = type(self)
        return any(getattr(cls, m) is not getattr(EndEffectorTask, m) for m in ("value", "jacobian", "error",
                                                                               "reference"))

    def __repr__(self) -> str:
        extra = "" if self.orientation is None else f", orientation={self.orientation:g}"
        return f"EndEffectorTask({self.trajectory!r}, gain={self.gain:g}{extra})"
