"""Joint task: one joint angle goes to (and holds) a target."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ConfigError, OutOfRangeError
from ..model import PlanarArm
from .base import Task, TaskForm, check_gain

__all__ = ["JointTask"]


class JointTask(Task):
    """Drive joint ``q_i`` to a constant target: ``J = e_i^T``, ``v = K (q_target - q_i)``.

    Parameters
    ----------
    joint : int
        Joint index i (0-based: 0 is the base joint q1).
    target : float
        Target angle (rad).
    gain : float, optional
        Feedback gain K (1/s). Default 10.

    Notes
    -----
    ``x(q) = q_i``, ``J = [0 ... 1 ... 0]``, ``e = q_target - q_i`` (not wrapped: the joint goes to this
    very angle).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> J, v = JointTask(3, 1.0, gain=2.0).level(PlanarArm.default(), 0.0, [0.0, 0.0, 0.0, 0.5])
    >>> J.tolist(), v.tolist()
    ([[0.0, 0.0, 0.0, 1.0]], [1.0])
    """

    label = "joint"

    def __init__(self, joint: int, target: float, *, gain: float = 10.0):
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or joint < 0:
            raise ConfigError(f"expected a joint index >= 0, got {joint!r}", key="joint", value=joint)
        if isinstance(target, bool) or not isinstance(target, (int, float, np.floating)) or not math.isfinite(
            target
        ):
            raise ConfigError(f"expected an angle in rad, got {target!r}", key="target", value=target)
        self.joint = int(joint)
        self.target = float(target)
        self.gain = check_gain(gain)
        self.label = f"q{self.joint + 1}"

    @property
    def dim(self) -> int:
        return 1

    def check(self, arm: PlanarArm) -> None:
        if self.joint >= arm.n:
            raise OutOfRangeError(
                f"joint index {self.joint} is out of range for a {arm.n}-joint arm (expected 0..{arm.n - 1})",
                key="joint",
                value=self.joint,
            )

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """The joint, its target and the gain, for the compiled CLIK loop (None if overridden)."""
        del times
        return None if self.engine_reason() else TaskForm("joint", self.gain, joint=self.joint, target=self.target)

    def value(self, arm: PlanarArm, q: Any) -> np.ndarray:
        self.check(arm)
        return np.asarray(q, dtype=float)[..., self.joint : self.joint + 1]

    def jacobian(self, arm: PlanarArm, q: Any) -> np.ndarray:
        self.check(arm)
        qa = np.asarray(q, dtype=float)
        J = np.zeros(qa.shape[:-1] + (1, arm.n))
        J[..., 0, self.joint] = 1.0
        return J

    def jacobian_dot_qd(self, arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
        return np.zeros(np.asarray(q, dtype=float).shape[:-1] + (1,))

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape = np.shape(t) + (1,)
        return np.full(shape, self.target), np.zeros(shape), np.zeros(shape)

    def __repr__(self) -> str:
        return f"JointTask({self.joint}, {self.target:g}, gain={self.gain:g})"
