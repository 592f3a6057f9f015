"""Joint-space controllers: PD, PID (anti-windup), PD + gravity, PD + feedforward, computed torque.

Each controller is a small frozen object of parameters with two forms of one law: its compiled form
(:meth:`JointController.compiled_form`, the arrays of :meth:`JointController.spec` that the compiled loop
runs) and its Python law :meth:`JointController.torque` ``(t, q, qd, state) -> tau``, which gives the same
numbers. The simulator evaluates the law once per control period, with the torque held in between
(zero-order hold). A subclass that overrides ``torque`` runs in the Python loop (:mod:`peintre.engine`).
With ``e = q_d - q`` and ``edot = qd_d - qd``:

=================  =====================================================================================
PD                 ``tau = Kp e + Kd edot``
PID                ``tau = Kp e + Kd edot + Ki z``, ``z' = e`` (integrated by the simulator; frozen per
                   joint while saturated and pushed further out: conditional-integration anti-windup)
PDGravity          ``tau = Kp e + Kd edot + G^(q)``
PDFeedforward      ``tau = M^(q_d) qdd_d + C^(q_d, qd_d) qd_d + G^(q_d) + tau_f^(qd_d) + Kp e + Kd edot``
ComputedTorque     ``tau = M^(q) (qdd_d + Kp e + Kd edot) + C^(q, qd) qd + G^(q) + tau_f^(qd)``
=================  =====================================================================================

``^`` marks the controller's model of the arm (``model``; default: the simulated arm itself), so a
model that differs from the plant (a payload it does not know, a wrong mass) can be studied. The
applied torque is ``clip(tau, -tau_max, tau_max)`` with the arm's torque limits (and the controller's
own ``tau_max`` if tighter).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._kernels import packed
from .._kernels.codes import ControlKind
from .._kernels.control import ControlSpec
from .._validate import finite_vector
from ..engine import python_reason
from ..errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError
from ..model import PlanarArm
from .gains import Gains
from .law import law_torque
from .state import ControlState

__all__ = [
    "DEFAULT_OMEGA",
    "JointController",
    "PD",
    "PID",
    "PDGravity",
    "PDFeedforward",
    "ComputedTorque",
    "ConstantTorque",
    "ZeroTorque",
    "as_gains",
    "torque_limits",
]

#: Default natural frequency (rad/s) of the joint loops (damping ratio 1): stable at 1 kHz.
DEFAULT_OMEGA = 20.0


def _per_joint(name: str, v: Any, n: int) -> np.ndarray:
    """A gain given as one number or one per joint, as an (n,) array (clear error otherwise)."""
    try:
        return np.broadcast_to(np.asarray(v, float), (n,))
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a number or {n} numbers (one per joint), got {v!r}",
                          key="gains", value=v) from exc


def as_gains(gains: Any, n: int) -> Gains:
    """Gains for ``n`` joints from a :class:`Gains`, a preset name, a ``(kp, kd[, ki])`` tuple or a dict.

    Examples
    --------
    >>> as_gains((100.0, 20.0), 3).kp.tolist()
    [100.0, 100.0, 100.0]
    >>> as_gains("report", 4).kd.tolist()
    [500.0, 250.0, 125.0, 62.5]
    """
    if isinstance(gains, Gains):
        g = gains
    elif isinstance(gains, str):
        g = Gains.preset(gains, n=n)
    elif isinstance(gains, dict):
        unknown = set(gains) - {"kp", "kd", "ki"}
        if unknown:
            raise UnknownNameError(f"unknown gain keys {sorted(unknown)}: expected kp, kd, ki", key="gains")
        g = Gains(*(_per_joint(k, gains.get(k, 0.0), n) for k in ("kp", "kd", "ki")))
    elif isinstance(gains, (tuple, list)) and len(gains) in (2, 3):
        g = Gains(*(_per_joint(k, v, n) for k, v in zip(("kp", "kd", "ki"), gains, strict=False)))
    else:
        raise ArgumentTypeError(
            f"expected Gains, a preset name, (kp, kd[, ki]) or a dict, got {gains!r}", key="gains"
        )
    return g.resized(n)


def torque_limits(arm: PlanarArm, tau_max: Any = None) -> np.ndarray:
    """The applied-torque limits (N m): the arm's ``tau_max``, tightened by ``tau_max`` if given.

    Examples
    --------
    >>> torque_limits(PlanarArm.default(), 50.0).tolist()
    [50.0, 50.0, 50.0, 50.0]
    """
    lim = np.array(arm.tau_max, dtype=float)
    if tau_max is not None:
        extra = np.broadcast_to(np.asarray(tau_max, dtype=float), lim.shape)
        if np.any(np.isnan(extra)) or np.any(extra <= 0):
            raise ConfigError(f"expected positive torque limits, got {tau_max!r}", key="tau_max")
        lim = np.minimum(lim, extra)
    return lim


def _reference_table(reference: Any, times: np.ndarray, n: int) -> np.ndarray:
    """``(q_d, qd_d, qdd_d)`` at ``times``, shape (K, 3, N), or (1, 3, N) for a constant target."""
    if reference is None:
        raise ConfigError("this controller needs a reference (a target q_d or a trajectory)", key="reference")
    if hasattr(reference, "evaluate"):
        table = np.empty((times.shape[0], 3, n))
        for j, (name, a) in enumerate(zip(("q_d", "qd_d", "qdd_d"), reference.evaluate(times), strict=True)):
            a = np.asarray(a, dtype=float)
            if a.shape != (times.shape[0], n):
                rows = a.ndim == 2 and a.shape[0] == times.shape[0]
                got = f"{a.shape[-1]} joint values" if rows else f"shape {a.shape}"
                raise ShapeError(f"reference {name}: expected shape ({times.shape[0]}, {n}), one value per joint of "
                                 f"the {n}-joint arm, got {got} ({type(reference).__name__})")
            table[:, j] = a
        if not np.isfinite(table).all():
            bad = ("q_d", "qd_d", "qdd_d")[int(np.argwhere(~np.isfinite(table))[0][1])]
            raise ShapeError(f"reference {bad}: holds non-finite values")
        return table
    q_d = finite_vector(reference, n, "reference")
    table = np.zeros((1, 3, n))
    table[0, 0] = q_d
    return table


def _start(reference: Any, n: int) -> np.ndarray | None:
    if reference is None:
        return None
    if hasattr(reference, "evaluate"):
        return np.asarray(reference.evaluate(np.zeros(1))[0], dtype=float)[0]
    return finite_vector(reference, n, "reference")


@dataclass(frozen=True)
class JointController:
    """Base of the joint-space controllers (see the module docstring for the laws).

    Parameters
    ----------
    reference : array_like, shape (N,), or trajectory, optional
        The target ``q_d`` (rad; regulation: ``qd_d = qdd_d = 0``) or any object with
        ``evaluate(t) -> (q_d, qd_d, qdd_d)`` of shapes (K, N) (e.g. :class:`~peintre.JointSpline`),
        sampled exactly at the control ticks. ``None`` only inside a two-layer task-space scheme.
    gains : Gains, str, tuple or dict, optional
        Default: natural frequency :data:`DEFAULT_OMEGA` and damping ratio 1 scaled by the inertia each
        joint sees at the start of the reference (``M_ii``), or unit inertia for computed torque.
    model : PlanarArm, optional
        The controller's model of the arm. Default: the simulated arm (an exact model).
    tau_max : float or array_like, shape (N,), optional
        Torque limits (N m) tighter than the arm's own.
    """

    reference: Any = None
    gains: Any = None
    model: PlanarArm | None = None
    tau_max: Any = None

    kind: ClassVar[ControlKind] = ControlKind.PD
    name: ClassVar[str] = "joint"
    #: How default gains are scaled: by the joint inertia ("diagonal") or not ("unit").
    default_inertia: ClassVar[str] = "diagonal"

    def with_reference(self, reference: Any) -> JointController:
        """A copy tracking another reference."""
        return dataclasses.replace(self, reference=reference)

    def model_for(self, arm: PlanarArm) -> PlanarArm:
        """The arm model the law uses (the controller's own, or ``arm``)."""
        model = self.model if self.model is not None else arm
        if model.n != arm.n:
            raise ConfigError(f"the controller's model has {model.n} joints, the arm has {arm.n}", key="model")
        return model

    def resolved_gains(self, arm: PlanarArm, q_ref: Any = None) -> Gains:
        """The gains in use for ``arm`` (defaults computed at ``q_ref``, else the reference start)."""
        if self.gains is not None:
            return as_gains(self.gains, arm.n)
        model = self.model_for(arm)
        q0 = _start(self.reference, arm.n) if q_ref is None else np.asarray(q_ref, dtype=float)
        g = Gains.from_frequency(DEFAULT_OMEGA, 1.0, arm=model, q=q0, inertia=self.default_inertia)
        return g.resized(arm.n)

    #: The methods the compiled form stands for: a subclass overriding one of them runs in Python.
    MATHS: ClassVar[tuple[str, ...]] = ("torque",)

    def compiled_form(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec | None:
        """The :meth:`spec` the compiled loop runs, or None when a subclass redefined :meth:`torque`."""
        return None if self.engine_reason() else self.spec(arm, times, q0, qd0)

    def engine_reason(self) -> str | None:
        """Why this controller runs in Python (e.g. ``"MyPD overrides torque()"``), or None."""
        return python_reason(self, self.MATHS)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """The controller's law (N m, before saturation) at time ``t`` (s): the compiled law of its ``kind``.

        PD ``Kp e + Kd edot``; PID ``+ Ki z``; PD + G ``+ G^(q)``; PD + feedforward
        ``M^(q_d) qdd_d + C^(q_d, qd_d) qd_d + G^(q_d) + tau_f^(qd_d) + Kp e + Kd edot``; computed torque
        ``M^(q) (qdd_d + Kp e + Kd edot) + C^(q, qd) qd + G^(q) + tau_f^(qd)`` (``e = q_d - q``, the model's hat).
        This is one call of :func:`peintre._kernels.control.control_law`, the law the compiled loop runs: a
        subclass that calls ``super().torque(...)`` gets the built-in law, not a copy of it.

        Parameters
        ----------
        t : float
            Time (s) of the control tick.
        q, qd : ndarray, shape (N,)
            Measured joint angles (rad) and velocities (rad/s).
        state : ControlState
            The reference, the integral, the gains and the model at this tick.

        Returns
        -------
        ndarray, shape (N,)

        Examples
        --------
        >>> import peintre
        >>> s = ControlState.start(peintre.PlanarArm.default(), np.array([[2.0] * 4, [1.0] * 4, [0.0] * 4]))
        >>> PD([0.0] * 4).torque(0.0, np.full(4, 0.5), np.ones(4), s).tolist()
        [-2.0, -2.0, -2.0, -2.0]
        """
        del t
        return law_torque(self.kind, state, q, qd)  # the compiled law itself: one transcription

    def spec(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """Arrays for the loops (reference tabulated at ``times``, the control ticks)."""
        del qd0
        g = self.resolved_gains(arm, None if self.reference is not None else q0)
        table = (
            _reference_table(self.reference, times, arm.n)
            if self.reference is not None
            else np.zeros((1, 3, arm.n))
        )
        return ControlSpec(
            kind=self.kind,
            gains=np.ascontiguousarray(np.stack([g.kp, g.kd, g.ki])),
            Pm=packed(self.model_for(arm)),
            jref=table,
            tref=np.zeros((1, 3, 2)),
            fpar=np.zeros(8),
            tau_c=np.zeros(arm.n),
            tau_lim=torque_limits(arm, self.tau_max),
            flags=np.array([0, 0, int(self.kind == ControlKind.PID), 0], dtype=np.int64),
            label=self.name,
        )


@dataclass(frozen=True)
class PD(JointController):
    """PD control ``tau = Kp (q_d - q) + Kd (qd_d - qd)``; under gravity it leaves an error ``~ Kp^-1 G``.

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> ctrl = PD([0.0, 0.0, 0.0, 0.0], gains=(100.0, 20.0))
    >>> ctrl.resolved_gains(arm).kp.tolist()
    [100.0, 100.0, 100.0, 100.0]
    """

    kind: ClassVar[ControlKind] = ControlKind.PD
    name: ClassVar[str] = "pd"


@dataclass(frozen=True)
class PID(JointController):
    """PID control ``tau = Kp e + Kd edot + Ki z`` with ``z' = e`` integrated by the simulator.

    Parameters
    ----------
    anti_windup : bool, optional
        Conditional integration: joint i's integral stops while its torque is saturated and the error
        pushes it further out. Default True.

    Examples
    --------
    >>> PID([0.0], gains=(1.0, 1.0, 1.0)).anti_windup
    True
    """

    anti_windup: bool = True

    kind: ClassVar[ControlKind] = ControlKind.PID
    name: ClassVar[str] = "pid"

    def spec(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        s = super().spec(arm, times, q0, qd0)
        return s._replace(flags=np.array([int(bool(self.anti_windup)), 0, 1, 0], dtype=np.int64))


@dataclass(frozen=True)
class PDGravity(JointController):
    """PD plus gravity compensation ``tau = Kp e + Kd edot + G^(q)``: no steady-state error.

    Examples
    --------
    >>> PDGravity([0.0, 0.0]).name
    'pd-gravity'
    """

    kind: ClassVar[ControlKind] = ControlKind.PDG
    name: ClassVar[str] = "pd-gravity"


@dataclass(frozen=True)
class PDFeedforward(JointController):
    """PD plus the model's inverse dynamics along the reference.

    ``tau = M^(q_d) qdd_d + C^(q_d, qd_d) qd_d + G^(q_d) + tau_f^(qd_d) + Kp e + Kd edot``: the
    feedforward uses the desired state only (never a mix of q_d and q).

    Examples
    --------
    >>> PDFeedforward([0.0]).name
    'pd-feedforward'
    """

    kind: ClassVar[ControlKind] = ControlKind.FFW
    name: ClassVar[str] = "pd-feedforward"


@dataclass(frozen=True)
class ComputedTorque(JointController):
    """Feedback linearisation ``tau = M^(q) (qdd_d + Kp e + Kd edot) + C^(q, qd) qd + G^(q) + tau_f^(qd)``.

    With an exact model the error obeys ``e'' + Kd e' + Kp e = 0``, so the gains are accelerations
    (1/s^2, 1/s): the default is ``Kp = omega^2``, ``Kd = 2 omega`` with ``omega = DEFAULT_OMEGA``.

    Examples
    --------
    >>> import peintre
    >>> ComputedTorque([0.0] * 4).resolved_gains(peintre.PlanarArm.default()).kp.tolist()
    [400.0, 400.0, 400.0, 400.0]
    """

    kind: ClassVar[ControlKind] = ControlKind.CT
    name: ClassVar[str] = "computed-torque"
    default_inertia: ClassVar[str] = "unit"


@dataclass(frozen=True)
class ConstantTorque:
    """A constant joint torque ``tau`` (N m), e.g. ``G(q*)`` to hold the arm at ``q*``.

    Examples
    --------
    >>> ConstantTorque([1.0, 2.0]).tau.tolist()
    [1.0, 2.0]
    """

    tau: Any
    tau_max: Any = None
    name: ClassVar[str] = "constant"

    def __post_init__(self) -> None:
        try:
            tau = np.atleast_1d(np.asarray(self.tau, float))
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"tau: expected joint torques in N m (numbers), got {self.tau!r}") from exc
        object.__setattr__(self, "tau", finite_vector(tau, None, "tau"))

    MATHS: ClassVar[tuple[str, ...]] = ("torque",)

    def compiled_form(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec | None:
        """The :meth:`spec` the compiled loop runs, or None when a subclass redefined :meth:`torque`."""
        return None if self.engine_reason() else self.spec(arm, times, q0, qd0)

    def engine_reason(self) -> str | None:
        """Why this controller runs in Python, or None."""
        return python_reason(self, self.MATHS)

    def model_for(self, arm: PlanarArm) -> PlanarArm:
        """The arm itself (a constant torque has no model)."""
        return arm

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, state: ControlState) -> np.ndarray:
        """The Python law: ``tau`` whatever the state (N m).

        Examples
        --------
        >>> ConstantTorque([1.0, 2.0]).torque(0.0, np.zeros(2), np.zeros(2), None).tolist()
        [1.0, 2.0]
        """
        del t, q, qd, state
        return np.array(self.tau, dtype=float)

    def spec(self, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> ControlSpec:
        """Arrays for the loops."""
        del times, q0, qd0
        if self.tau.shape != (arm.n,):
            raise ShapeError(f"tau: expected shape ({arm.n},) for a {arm.n}-joint arm, got {self.tau.shape}")
        allzero = not np.any(self.tau)
        return ControlSpec(
            kind=ControlKind.ZERO if allzero else ControlKind.CONST,
            gains=np.zeros((3, arm.n)),
            Pm=packed(arm),
            jref=np.zeros((1, 3, arm.n)),
            tref=np.zeros((1, 3, 2)),
            fpar=np.zeros(8),
            tau_c=np.array(self.tau, dtype=float),
            tau_lim=torque_limits(arm, self.tau_max),
            flags=np.zeros(4, dtype=np.int64),
            label="zero" if allzero else self.name,
        )


def ZeroTorque(n: int) -> ConstantTorque:  # noqa: N802
    """No actuation: ``tau = 0`` on ``n`` joints.

    Examples
    --------
    >>> ZeroTorque(2).tau.tolist()
    [0.0, 0.0]
    """
    return ConstantTorque(np.zeros(n))
