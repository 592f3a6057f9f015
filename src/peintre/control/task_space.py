"""Task-space control of the dynamic robot: the two-layer and the one-layer schemes.

Both use the acceleration-level redundancy resolution (docs/study.md section 9)::

    qdd* = J# (rdd_d + Kd_t (rd_d - J qd) + Kp_t (r_d - f(q)) - Jdot qd) + (I - J# J) (-K_N qd)

with ``J# = J^T (J J^T + lambda^2 I)^-1`` (``lambda = 0``: the pseudo-inverse of the full-rank 2 x N
Jacobian); the null-space damping ``-K_N qd`` keeps the self-motion from drifting.

- :class:`TaskSpaceTwoLayer`: ``qdd*`` is evaluated on the reference state ``(q_d, qd_d)`` and
  integrated (RK4 at the control rate, inside the compiled loop) into ``q_d, qd_d, qdd_d``, which feed
  any joint controller (computed torque by default).
- :class:`TaskSpaceOneLayer`: ``qdd*`` is evaluated on the measured state ``(q, qd)`` and applied by
  computed torque ``tau = M^(q) qdd* + C^(q, qd) qd + G^(q) + tau_f^(qd)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._kernels import packed
from .._kernels.codes import ControlKind
from .._kernels.control import ControlSpec, generate_reference
from .._validate import positive_scalar
from ..dynamics import inverse_dynamics
from ..engine import python_reason
from ..errors import ConfigError, ShapeError
from ..model import PlanarArm
from .joint_space import ComputedTorque, JointController, torque_limits
from .law import law_torque, resolved_acceleration
from .state import ControlState

__all__ = ["TaskSpaceTwoLayer", "TaskSpaceOneLayer", "task_table"]


def task_table(path: Any, times: np.ndarray) -> np.ndarray:
    """``(r_d, rd_d, rdd_d)`` on the half-tick grid of ``times`` (uniform), shape (2K - 1, 3, 2).

    Examples
    --------
    >>> import peintre
    >>> task_table(peintre.Circle(), np.array([0.0, 1.0])).shape
    (3, 3, 2)
    """
    if not hasattr(path, "evaluate"):
        raise ConfigError(f"expected a task path with evaluate(t) (Circle, Line, ...), got {path!r}", key="path")
    k = times.shape[0]
    h = (times[1] - times[0]) if k > 1 else 0.0
    t_half = times[0] + 0.5 * h * np.arange(2 * k - 1)
    parts = [np.asarray(a, dtype=float) for a in path.evaluate(t_half)]
    for name, a in zip(("r_d", "rd_d", "rdd_d"), parts, strict=True):
        if a.shape != (2 * k - 1, 2):
            raise ShapeError(f"path {name}: expected shape ({2 * k - 1}, 2), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ShapeError(f"path {name}: holds non-finite values")
    return np.ascontiguousarray(np.stack(parts, axis=1))


def _task_fpar(kp: float, kd: float, k_null: float, damping: float) -> np.ndarray:
    fpar = np.zeros(8)
    fpar[0] = positive_scalar(kp, "kp", allow_zero=True)
    fpar[1] = positive_scalar(kd, "kd", allow_zero=True)
    fpar[2] = positive_scalar(k_null, "k_null", allow_zero=True)
    fpar[3] = positive_scalar(damping, "damping", allow_zero=True) ** 2
    return fpar


@dataclass(frozen=True)
class _TaskBase:
    path: Any = None
    kp: float = 100.0
    kd: float = 20.0
    k_null: float = 10.0
    damping: float = 0.0
    model: PlanarArm | None = None
    tau_max: Any = None

    name: ClassVar[str] = "task"
    #: The methods the compiled form stands for: a subclass overriding one of them runs in Python.
    MATHS: ClassVar[tuple[str, ...]] = ("torque", "acceleration")

    def model_for(self, arm: PlanarArm) -> PlanarArm:
        """The controller's model of the arm (default ``arm``)."""
        model = self.model if self.model is not None else arm
        if model.n != arm.n:
            raise ConfigError(f"the controller's model has {model.n} joints, the arm has {arm.n}", key="model")
        return model

    def compiled_form(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec | None:
        """The spec the compiled loop runs (each scheme's ``spec``), or None when a subclass redefined the law."""
        return None if self.engine_reason() else self.spec(arm, times, q0, qd0)  # type: ignore[attr-defined]

    def engine_reason(self) -> str | None:
        """Why this controller runs in Python (e.g. ``"MyTask overrides torque()"``), or None."""
        return python_reason(self, self.MATHS)

    def acceleration(self, model: PlanarArm, q: np.ndarray, qd: np.ndarray, tip_ref: np.ndarray) -> np.ndarray:
        """The resolved acceleration ``qdd*`` (rad/s^2) of the module docstring at ``(q, qd)``: one call of the
        compiled kernel the loops run (:func:`peintre.control.law.resolved_acceleration`).

        Parameters
        ----------
        model : PlanarArm
            The controller's model.
        q, qd : ndarray, shape (N,)
            Joint angles (rad) and velocities (rad/s).
        tip_ref : ndarray, shape (3, 2)
            Rows ``r_d`` (m), ``rd_d`` (m/s), ``rdd_d`` (m/s^2): the tip reference at this instant.

        Returns
        -------
        ndarray, shape (N,)
            ``qdd* = J# (rdd_d + Kd_t (rd_d - J qd) + Kp_t (r_d - f(q)) - Jdot qd) + (I - J# J)(-K_N qd)``
            with ``J# = J^T (J J^T + lambda^2 I)^-1``.

        Examples
        --------
        >>> import peintre
        >>> arm = peintre.PlanarArm.default()
        >>> q, qd = np.array([0.1, 0.2, 0.3, 0.4]), np.zeros(4)
        >>> ref = np.stack([peintre.forward_kinematics(arm, q), np.zeros(2), np.zeros(2)])
        >>> TaskSpaceOneLayer(peintre.Circle()).acceleration(arm, q, qd, ref).round(12).tolist()  # at rest on it
        [0.0, 0.0, 0.0, 0.0]
        """
        return resolved_acceleration(model, q, qd, tip_ref, self.kp, self.kd, self.k_null, self.damping)


@dataclass(frozen=True)
class TaskSpaceTwoLayer(_TaskBase):
    """Acceleration-level resolution integrated into a joint reference, tracked by a joint controller.

    Parameters
    ----------
    path : Circle, Line, Polyline or any object with ``evaluate(t) -> (r, rd, rdd)``
        The tip trajectory (m).
    kp, kd : float, optional
        Task gains ``Kp_t`` (1/s^2) and ``Kd_t`` (1/s) of the reference generator. Default 100, 20.
    k_null : float, optional
        Null-space damping ``K_N`` (1/s). Default 10.
    damping : float, optional
        Damped least squares ``lambda`` (m); 0 uses the exact pseudo-inverse.
    inner : JointController, optional
        The joint controller that tracks ``q_d, qd_d, qdd_d``. Default :class:`ComputedTorque` with its
        default gains.
    model : PlanarArm, optional
        The controller's model (for the reference generator and, unless ``inner`` has its own, the
        inner law). Default: the simulated arm.
    tau_max : float or array_like, optional
        Tighter torque limits (N m).

    Notes
    -----
    The reference starts at the robot's initial state, ``q_d(0) = q0``, ``qd_d(0) = qd0``; its task error
    then converges with ``e'' + Kd_t e' + Kp_t e = 0``.

    Examples
    --------
    >>> import peintre
    >>> TaskSpaceTwoLayer(peintre.Circle()).inner_controller().name
    'computed-torque'
    """

    inner: JointController | None = None

    name: ClassVar[str] = "task-two-layer"
    #: The law is the inner controller's, on the reference that :meth:`acceleration` generates.
    MATHS: ClassVar[tuple[str, ...]] = ("torque", "acceleration")
    compiled_form = _TaskBase.compiled_form  # declared: the compiled loop runs this torque()

    def engine_reason(self) -> str | None:
        """Why this scheme runs in Python: its own ``torque`` or its inner controller's reason, or None."""
        return python_reason(self, self.MATHS) or self.inner_controller().engine_reason()

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """The inner controller's Python law on the generated reference ``state.q_d, qd_d, qdd_d`` (N m)."""
        return self.inner_controller().torque(t, q, qd, state)

    def inner_controller(self) -> JointController:
        """The joint controller in use."""
        inner = self.inner if self.inner is not None else ComputedTorque()
        if inner.model is None and self.model is not None:
            inner = dataclasses.replace(inner, model=self.model)
        if self.tau_max is not None and inner.tau_max is None:
            inner = dataclasses.replace(inner, tau_max=self.tau_max)
        return inner

    def reference(self, arm: PlanarArm, times: Any, q0: Any, qd0: Any = None) -> np.ndarray:
        """The joint reference ``(q_d, qd_d, qdd_d)`` the scheme generates at ``times`` (uniform ticks).

        Parameters
        ----------
        arm : PlanarArm
        times : array_like, shape (K,)
            Control ticks ``k h`` (s).
        q0, qd0 : array_like, shape (N,)
            Start of the reference (rad, rad/s); ``qd0=None``: at rest.

        Returns
        -------
        ndarray, shape (K, 3, N)
            The same numbers the simulation loop produces (RK4 at the control rate).

        Examples
        --------
        >>> import peintre
        >>> arm = peintre.PlanarArm.default()
        >>> ref = TaskSpaceTwoLayer(peintre.Circle()).reference(arm, [0.0, 0.001], [0.1, 0.2, 0.3, 0.4])
        >>> ref.shape
        (2, 3, 4)
        """
        t = np.asarray(times, dtype=float)
        qa = np.ascontiguousarray(np.asarray(q0, dtype=float))
        qda = np.zeros(arm.n) if qd0 is None else np.ascontiguousarray(np.asarray(qd0, dtype=float))
        if qa.shape != (arm.n,) or qda.shape != (arm.n,):
            raise ShapeError(f"q0, qd0: expected shape ({arm.n},), got {qa.shape} and {qda.shape}")
        out = np.zeros((t.shape[0], 3, arm.n))
        h = float(t[1] - t[0]) if t.shape[0] > 1 else 0.0
        generate_reference(packed(self.model_for(arm)), task_table(self.path, t),
                           _task_fpar(self.kp, self.kd, self.k_null, self.damping), qa, qda, t.shape[0] - 1, h, out)
        return out

    def spec(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """Arrays for the compiled loop: the inner law with the online reference flag set."""
        inner = self.inner_controller().with_reference(None)
        s = inner.spec(arm, times, q0, qd0)
        if not np.array_equal(packed(self.model_for(arm)), s.Pm):
            raise ConfigError("the two-layer scheme and its inner controller must share one model", key="model")
        flags = s.flags.copy()
        flags[1] = 1
        return s._replace(
            tref=task_table(self.path, times),
            fpar=_task_fpar(self.kp, self.kd, self.k_null, self.damping),
            flags=flags,
            label=f"{self.name}({s.label})",
        )


@dataclass(frozen=True)
class TaskSpaceOneLayer(_TaskBase):
    """Computed torque on the acceleration resolved from the measured state.

    ``tau = M^(q) qdd* + C^(q, qd) qd + G^(q) + tau_f^(qd)`` with ``qdd*`` from the module docstring,
    evaluated at ``(q, qd)``.

    Parameters
    ----------
    path, kp, kd, k_null, damping, model, tau_max
        As for :class:`TaskSpaceTwoLayer`.

    Examples
    --------
    >>> import peintre
    >>> TaskSpaceOneLayer(peintre.Circle(), kp=400.0, kd=40.0).kp
    400.0
    """

    name: ClassVar[str] = "task-one-layer"
    compiled_form = _TaskBase.compiled_form  # declared: the compiled loop runs this torque() and acceleration()

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """``tau = M^(q) qdd* + C^(q, qd) qd + G^(q) + tau_f^(qd)``, ``qdd*`` by :meth:`acceleration` (N m)."""
        del t
        if type(self).acceleration is TaskSpaceOneLayer.acceleration:
            return law_torque(ControlKind.TASK1, state, q, qd)  # the compiled law itself: one transcription
        # the user's acceleration law, completed by the model's inverse dynamics (the loops' own kernel)
        return inverse_dynamics(state.model, q, qd, self.acceleration(state.model, q, qd, state.tref[2 * state.k]))

    def spec(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """Arrays for the compiled loop."""
        del q0, qd0
        n = arm.n
        return ControlSpec(
            kind=ControlKind.TASK1,
            gains=np.zeros((3, n)),
            Pm=packed(self.model_for(arm)),
            jref=np.zeros((1, 3, n)),
            tref=task_table(self.path, times),
            fpar=_task_fpar(self.kp, self.kd, self.k_null, self.damping),
            tau_c=np.zeros(n),
            tau_lim=torque_limits(arm, self.tau_max),
            flags=np.zeros(4, dtype=np.int64),
            label=self.name,
        )
