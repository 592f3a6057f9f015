"""Task-space control of a spatial arm with orientation: the one-layer and the two-layer schemes.

Both resolve a frame task (:class:`~peintre.tasks.FramePositionTask`, :class:`~peintre.tasks.FrameOrientationTask`,
:class:`~peintre.tasks.FramePoseTask`, :class:`~peintre.tasks.RelativeFrameTask`) at the acceleration level::

    v = J# (a_d + Kd (xd_d - J qd) + Kp e - Jdot qd) + (I - J# J) (-K_N qd)

with ``e`` the task's error (``p_d - p`` in m, ``log(R_d R^T)`` in rad, world axes), ``xd_d, a_d`` its reference
velocity and acceleration (m/s, m/s^2; angular velocity and acceleration, rad/s, rad/s^2), ``J`` its Jacobian
(:func:`peintre.frame_jacobian` rows), ``Jdot qd`` its bias acceleration and ``J# = J^T (J J^T + lambda^2 I)^-1``
(``lambda = 0``: the pseudo-inverse).

- :class:`FrameOneLayer`: ``v`` at the measured state, applied by computed torque
  ``tau = M^(q) v + C^(q, qd) qd + G^(q) + tau_f^(qd)`` (operational-space / resolved-acceleration control).
- :class:`FrameTwoLayer`: ``v`` at the reference state, integrated (RK4 at the control rate) into
  ``q_d, qd_d, qdd_d`` from ``(q0, qd0)``, tracked by a joint controller (computed torque by default).

Neither has a compiled form (the compiled task-space laws are planar): :func:`peintre.simulate` runs them in the
Python loop around the same compiled plant, and :func:`peintre.engine.decide` says so by name.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._kernels import packed
from .._kernels.codes import ControlKind
from .._kernels.control import ControlSpec
from .._validate import positive_scalar
from ..dynamics import inverse_dynamics
from ..errors import ArgumentTypeError, ConfigError
from ..kinematics import frame_pose
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..redundancy.linalg import RCOND
from ..results import Result
from ..tasks.end_effector import EndEffectorTask
from ..tasks.frame import FrameOrientationTask, FramePoseTask, FramePositionTask, FrameTask
from .joint_space import ComputedTorque, JointController, torque_limits
from .state import ControlState

__all__ = ["FrameOneLayer", "FrameTwoLayer", "frame_acceleration", "check_frame_task"]

#: Why these controllers run in the Python loop (what the engine rule reports).
NO_COMPILED_FORM = "has no compiled form (the compiled task-space laws are planar)"


def check_frame_task(task: Any, key: str = "task") -> FrameTask:
    """``task`` if it is a spatial frame task, else a :class:`~peintre.errors.ConfigError` naming the field.

    Examples
    --------
    >>> check_frame_task(FramePositionTask([0.3, 0.0, 0.5])).dim
    3
    """
    if isinstance(task, FrameTask):
        return task
    what = "a planar task (a 2-D tip path)" if isinstance(task, EndEffectorTask) else "not a frame task"
    raise ConfigError(f"{type(task).__name__} is {what}: a spatial arm's task-space controllers take a "
                      "FramePositionTask, FrameOrientationTask, FramePoseTask or RelativeFrameTask",
                      key=key, value=type(task).__name__)


def _check_arm(arm: Any, key: str) -> SpatialArm:
    if not isinstance(arm, SpatialArm):
        kind = "a PlanarArm (use TaskSpaceOneLayer / TaskSpaceTwoLayer)" if isinstance(arm, PlanarArm) else repr(arm)
        raise ArgumentTypeError(f"expected a SpatialArm, got {kind}", key=key, value=type(arm).__name__)
    return arm


def frame_acceleration(model: SpatialArm, task: FrameTask, t: float, q: np.ndarray, qd: np.ndarray, *,
                       kp: float, kd: float, k_null: float, damping: float = 0.0) -> np.ndarray:
    """The resolved acceleration ``v`` (rad/s^2) of the module docstring at ``(t, q, qd)``.

    Parameters
    ----------
    model : SpatialArm
        The controller's model of the arm.
    task : FrameTask
        The task (its error, reference, Jacobian and ``Jdot qd``).
    t : float
        Time (s).
    q, qd : ndarray, shape (N,)
        Joint angles (rad) and velocities (rad/s).
    kp, kd, k_null, damping : float
        ``Kp`` (1/s^2), ``Kd`` (1/s), ``K_N`` (1/s), ``lambda`` (units of the task's rows).

    Returns
    -------
    ndarray, shape (N,)
        ``v = J# (a_d + Kd (xd_d - J qd) + Kp e - Jdot qd) + (I - J# J)(-K_N qd)``.

    Examples
    --------
    >>> import peintre
    >>> from pathlib import Path  # the fixture of the repository's tests, wherever the doctest runs from
    >>> arm = peintre.load_robot(Path(peintre.__file__).parents[2] / "tests/robots/arm6_tool0.urdf", tip="tool0")
    >>> q = np.array([0.1, -0.5, 0.8, 0.0, 0.6, 0.0])
    >>> task = FramePoseTask(peintre.frame_pose(arm, q))
    >>> frame_acceleration(arm, task, 0.0, q, np.zeros(6), kp=100.0, kd=20.0, k_null=10.0).round(9).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    J = np.asarray(task.jacobian(model, q), dtype=float)
    jdqd = np.asarray(task.jacobian_dot_qd(model, q, qd), dtype=float)
    e = np.asarray(task.error(model, t, q), dtype=float)
    _, xd_d, xdd_d = task.reference(t)
    a = np.asarray(xdd_d, float) + kd * (np.asarray(xd_d, float) - J @ qd) + kp * e - jdqd
    if damping > 0.0:
        Jp = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(J.shape[0]), np.eye(J.shape[0]))
    else:
        Jp = np.linalg.pinv(J, rcond=RCOND)  # cut-off relative to the largest singular value
    return Jp @ a + (np.eye(q.shape[0]) - Jp @ J) @ (-k_null * qd)


def _gains(kp: float, kd: float, k_null: float, damping: float) -> None:
    for key, val in (("kp", kp), ("kd", kd), ("k_null", k_null), ("damping", damping)):
        positive_scalar(val, key, allow_zero=True)


def _tip_name(arm: SpatialArm) -> str:
    return str(getattr(arm, "tip", "") or arm.frame_names[-1])


def task_series(arm: SpatialArm, task: FrameTask, t: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
    """The task's series on a run's samples: ``frame_error`` (K, dim); for a position or pose task ``task_error``
    (K,) (m, ``|p_d - p|``) and, on the tip, ``r_d`` (K, 3); for an orientation or pose task ``orientation_error``
    (K,) (rad, ``|log(R_d R^T)|``).

    Examples
    --------
    >>> import peintre
    >>> from pathlib import Path  # the fixture of the repository's tests, wherever the doctest runs from
    >>> arm = peintre.load_robot(Path(peintre.__file__).parents[2] / "tests/robots/arm6_tool0.urdf", tip="tool0")
    >>> q = np.zeros((2, 6))
    >>> s = task_series(arm, FramePoseTask(peintre.frame_pose(arm, q[0])), np.array([0.0, 1.0]), q)
    >>> sorted(s), s["task_error"].tolist()
    (['frame_error', 'orientation_error', 'r_d', 'task_error'], [0.0, 0.0])
    """
    err = np.asarray(task.error(arm, t, q), dtype=float)
    out = {"frame_error": err}
    on_tip = task.frame is None or task.frame == _tip_name(arm)
    if isinstance(task, (FramePositionTask, FramePoseTask)):
        out["task_error"] = np.linalg.norm(err[:, :3], axis=1)
        if on_tip:
            out["r_d"] = frame_pose(arm, q, task.frame)[:, :3, 3] + err[:, :3]
    if isinstance(task, (FrameOrientationTask, FramePoseTask)):
        out["orientation_error"] = np.linalg.norm(err[:, -3:], axis=1)
    return out


@dataclass(frozen=True)
class _FrameBase:
    task: Any
    kp: float = 100.0
    kd: float = 20.0
    k_null: float = 10.0
    damping: float = 0.0
    model: SpatialArm | None = None
    tau_max: Any = None

    name: ClassVar[str] = "frame"

    def __post_init__(self) -> None:
        check_frame_task(self.task)
        _gains(self.kp, self.kd, self.k_null, self.damping)
        if self.model is not None:
            _check_arm(self.model, "model")

    def compiled_form(self, arm: SpatialArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> None:
        """Declared: none (the compiled task-space laws are planar)."""
        del arm, times, q0, qd0

    def engine_reason(self) -> str:
        """``"<Class> has no compiled form (...)"``: the reason the engine rule gives for the Python loop."""
        return f"{type(self).__name__} {NO_COMPILED_FORM}"

    def model_for(self, arm: SpatialArm) -> SpatialArm:
        """The controller's model of the arm (default ``arm``), with the task's frames checked on it."""
        _check_arm(arm, "arm")
        model = self.model if self.model is not None else arm
        if model.n != arm.n:
            raise ConfigError(f"the controller's model has {model.n} joints, the arm has {arm.n}", key="model")
        self.task.check(model)  # an unknown frame: UnknownNameError naming the model's frames
        return model

    def acceleration(self, model: SpatialArm, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The resolved acceleration ``v`` (rad/s^2) at ``(t, q, qd)``: :func:`frame_acceleration`."""
        return frame_acceleration(model, self.task, t, q, qd, kp=self.kp, kd=self.kd, k_null=self.k_null,
                                  damping=self.damping)

    def record_run(self, arm: SpatialArm, res: Result) -> Result:
        """The Result with the task's series (:func:`task_series`) on its samples; ``simulate`` calls it."""
        return res.with_series(**task_series(arm, self.task, res.t, res.q))


@dataclass(frozen=True)
class FrameOneLayer(_FrameBase):
    """Resolved-acceleration computed torque of a frame task on the measured state (operational space control).

    Parameters
    ----------
    task : FramePositionTask, FrameOrientationTask, FramePoseTask or RelativeFrameTask
        The task and its path (its own ``gain`` is not used: the gains are the controller's).
    kp, kd : float, optional
        Task gains ``Kp`` (1/s^2) and ``Kd`` (1/s). Default 100, 20.
    k_null : float, optional
        Null-space damping ``K_N`` (1/s). Default 10.
    damping : float, optional
        Damped least squares ``lambda`` (units of the task's rows); 0: the pseudo-inverse. Default 0.
    model : SpatialArm, optional
        The controller's model (M, C, G, friction, kinematics). Default: the simulated arm.
    tau_max : float or array_like, shape (N,), optional
        Torque limits tighter than the arm's (N m), applied by the loop's saturation.

    Notes
    -----
    ``tau = M^(q) v + C^(q, qd) qd + G^(q) + tau_f^(qd)``, ``v = J# (a_d + Kd (xd_d - J qd) + Kp e - Jdot qd) +
    (I - J# J)(-K_N qd)`` (module docstring), computed as ``inverse_dynamics(model, q, qd, v)``. With an exact
    model and no saturation the task error obeys ``e'' + Kd e' + Kp e = 0`` (position rows exactly; orientation
    rows to first order in ``e``).

    Examples
    --------
    >>> import peintre
    >>> from pathlib import Path  # the fixture of the repository's tests, wherever the doctest runs from
    >>> arm = peintre.load_robot(Path(peintre.__file__).parents[2] / "tests/robots/arm6_tool0.urdf", tip="tool0")
    >>> q = np.array([0.1, -0.5, 0.8, 0.0, 0.6, 0.0])
    >>> ctrl = FrameOneLayer(FramePoseTask(peintre.frame_pose(arm, q)))
    >>> tau = ctrl.torque(0.0, q, np.zeros(6), ControlState.start(arm, np.zeros((3, 6))))
    >>> bool(np.allclose(tau, peintre.gravity_vector(arm, q)))  # at rest on the target: gravity only
    True
    """

    name: ClassVar[str] = "frame-one-layer"

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """``tau = M^(q) v + C^(q, qd) qd + G^(q) + tau_f^(qd)`` (N m, before saturation), ``state.model`` the model.

        Parameters
        ----------
        t : float
            Time (s).
        q, qd : ndarray, shape (N,)
            Measured joint angles (rad) and velocities (rad/s).
        state : ControlState
            The loop's state (only its ``model`` is read).

        Returns
        -------
        ndarray, shape (N,)
        """
        model = state.model
        qa, qda = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return inverse_dynamics(model, qa, qda, self.acceleration(model, t, qa, qda))

    def spec(self, arm: SpatialArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """What the Python loop needs: the model and the torque limits (the law itself is :meth:`torque`)."""
        del times, q0, qd0
        n = arm.n
        # ZERO: the compiled law is never called (the Python loop calls torque()), as for any Python controller
        return ControlSpec(kind=ControlKind.ZERO, gains=np.zeros((3, n)), Pm=packed(self.model_for(arm)),
                           jref=np.zeros((1, 3, n)), tref=np.zeros((1, 3, 2)), fpar=np.zeros(8), tau_c=np.zeros(n),
                           tau_lim=torque_limits(arm, self.tau_max), flags=np.zeros(4, dtype=np.int64),
                           label=self.name)


@dataclass(frozen=True)
class FrameTwoLayer(_FrameBase):
    """A frame task's resolved acceleration integrated into a joint reference, tracked by a joint controller.

    Parameters
    ----------
    task, kp, kd, k_null, damping, model, tau_max
        As for :class:`FrameOneLayer` (here the gains shape the reference generator).
    inner : JointController, optional
        The joint controller that tracks ``q_d, qd_d, qdd_d`` (its ``reference`` is replaced). Default
        :class:`~peintre.control.ComputedTorque` with its default gains.

    Notes
    -----
    ``qdd_d = v(t, q_d, qd_d)`` (the module's law on the reference state), integrated by RK4 at the control rate
    from ``q_d(0) = q0``, ``qd_d(0) = qd0`` (the stages read the task at ``t_k``, ``t_k + h/2``, ``t_k + h``), so
    the reference's task error obeys ``e'' + Kd e' + Kp e = 0``; the reference depends on the start only, so it
    is generated before the run (:meth:`reference`) and the inner law tracks it in the Python loop.

    Examples
    --------
    >>> import peintre
    >>> from pathlib import Path  # the fixture of the repository's tests, wherever the doctest runs from
    >>> arm = peintre.load_robot(Path(peintre.__file__).parents[2] / "tests/robots/arm6_tool0.urdf", tip="tool0")
    >>> q0 = np.array([0.1, -0.5, 0.8, 0.0, 0.6, 0.0])
    >>> ctrl = FrameTwoLayer(FramePositionTask(peintre.frame_pose(arm, q0)[:3, 3] + [0.0, 0.0, 0.05]))
    >>> ref = ctrl.reference(arm, np.arange(3) * 1e-3, q0)
    >>> ref.shape, ctrl.inner_controller().name
    ((3, 3, 6), 'computed-torque')
    """

    inner: JointController | None = None

    name: ClassVar[str] = "frame-two-layer"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.inner is not None and not isinstance(self.inner, JointController):
            raise ArgumentTypeError(f"expected a joint controller (PD, ComputedTorque, ...), got {self.inner!r}",
                                    key="inner", value=type(self.inner).__name__)

    def inner_controller(self) -> JointController:
        """The joint controller in use (the scheme's model and torque limits unless it has its own)."""
        inner = self.inner if self.inner is not None else ComputedTorque()
        if inner.model is None and self.model is not None:
            inner = dataclasses.replace(inner, model=self.model)
        if self.tau_max is not None and inner.tau_max is None:
            inner = dataclasses.replace(inner, tau_max=self.tau_max)
        return inner.with_reference(None)

    def reference(self, arm: SpatialArm, times: Any, q0: Any, qd0: Any = None) -> np.ndarray:
        """The joint reference ``(q_d, qd_d, qdd_d)`` at ``times`` (uniform control ticks, s).

        Parameters
        ----------
        arm : SpatialArm
        times : array_like, shape (K,)
            Control ticks ``k h`` (s).
        q0, qd0 : array_like, shape (N,)
            Start of the reference (rad, rad/s); ``qd0=None``: at rest.

        Returns
        -------
        ndarray, shape (K, 3, N)
            Rows ``q_d`` (rad), ``qd_d`` (rad/s), ``qdd_d`` (rad/s^2) at each tick.
        """
        model = self.model_for(arm)
        t = np.asarray(times, dtype=float)
        qr = np.array(q0, dtype=float)
        vr = np.zeros(arm.n) if qd0 is None else np.array(qd0, dtype=float)
        h = float(t[1] - t[0]) if t.shape[0] > 1 else 0.0
        out = np.zeros((t.shape[0], 3, arm.n))
        ar = self.acceleration(model, float(t[0]), qr, vr)
        for k in range(t.shape[0]):
            out[k] = qr, vr, ar
            if k == t.shape[0] - 1:
                break
            tk = float(t[k])
            v2 = vr + 0.5 * h * ar
            k2 = self.acceleration(model, tk + 0.5 * h, qr + 0.5 * h * vr, v2)
            v3 = vr + 0.5 * h * k2
            k3 = self.acceleration(model, tk + 0.5 * h, qr + 0.5 * h * v2, v3)
            v4 = vr + h * k3
            k4 = self.acceleration(model, tk + h, qr + h * v3, v4)
            qr = qr + h / 6.0 * (vr + 2.0 * v2 + 2.0 * v3 + v4)
            vr = vr + h / 6.0 * (ar + 2.0 * k2 + 2.0 * k3 + k4)
            ar = self.acceleration(model, float(t[k + 1]), qr, vr)
        return out

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """The inner controller's law on the generated reference ``state.q_d, qd_d, qdd_d`` (N m)."""
        return self.inner_controller().torque(t, q, qd, state)

    def spec(self, arm: SpatialArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """The inner law's arrays, its joint reference the one :meth:`reference` generates at ``times``."""
        inner = self.inner_controller()
        if inner.model is not None and self.model is not None and inner.model is not self.model:
            raise ConfigError("the two-layer scheme and its inner controller must share one model", key="model")
        s = inner.spec(arm, times, q0, qd0)
        return s._replace(jref=self.reference(arm, times, q0, qd0), label=f"{self.name}({s.label})")

    def record_run(self, arm: SpatialArm, res: Result) -> Result:
        """The task's series (:func:`task_series`: ``r_d`` the task's, as for the planar schemes); the tip of the
        joint reference in ``r_ref`` and the inner loop's tracking error ``|r_ref - r|`` in ``tracking_error``."""
        extra = {}
        if "r_d" in res.series:  # the loop recorded the tip of q_d there
            extra = {"r_ref": res.series["r_d"],
                     "tracking_error": np.linalg.norm(res.series["r_d"] - res.series["r"], axis=1)}
        return res.with_series(**extra, **task_series(arm, self.task, res.t, res.q))
