"""The built-in control laws evaluated from Python: one call of the compiled kernel that the loops run.

A controller's Python ``torque(t, q, qd, state)`` is what the Python engine calls (and what a user's subclass
reaches through ``super().torque(...)``). For the built-in laws it is the compiled law itself,
:func:`peintre._kernels.control.control_law` (and, for the task-space reference,
:func:`peintre._kernels.control.resolve_acc_k`): each law is written once, in the kernel; the tests check
it against its equation with an independent reference (Pinocchio's dynamics, numpy's linear algebra).
"""

from __future__ import annotations

import numpy as np

from .._kernels import packed
from .._kernels.codes import ControlKind
from .._kernels.control import control_law, make_scratch, resolve_acc_k
from ..model import PlanarArm
from .state import ControlState

__all__ = ["law_torque", "resolved_acceleration"]


def law_torque(kind: ControlKind, state: ControlState, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The torque (N m, before saturation) of the built-in law ``kind`` at the measured ``q``, ``qd``.

    Parameters
    ----------
    kind : ControlKind
        The law (PD, PID, PD + G, PD + feedforward, computed torque, the one-layer task-space law).
    state : ControlState
        The gains, the controller's model, the reference and integral of this tick, the task parameters.
    q, qd : ndarray, shape (N,)
        Measured joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (N,)

    Examples
    --------
    >>> import peintre
    >>> s = ControlState.start(peintre.PlanarArm.default(), np.array([[2.0] * 4, [1.0] * 4, [0.0] * 4]))
    >>> law_torque(ControlKind.PD, s, np.full(4, 0.5), np.ones(4)).tolist()  # Kp (0 - 0.5) + Kd (0 - 1)
    [-2.0, -2.0, -2.0, -2.0]
    """
    qa, qda = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float)
    v, g, J, r, jdq, *_ = make_scratch(qa.shape[0])
    tau = np.zeros(qa.shape[0])
    gains = np.ascontiguousarray(np.stack([state.kp, state.kd, state.ki]))
    control_law(int(kind), gains, state.Pm, state.q_d, state.qd_d, state.qdd_d, state.tref, state.fpar,
                state.tau_c, int(state.k), qa, qda, state.z, tau, v, g, J, r, jdq)
    return tau


def resolved_acceleration(model: PlanarArm, q: np.ndarray, qd: np.ndarray, tip_ref: np.ndarray, kp: float,
                          kd: float, k_null: float, damping: float) -> np.ndarray:
    """``qdd* = J# (rdd_d + Kd (rd_d - J qd) + Kp (r_d - f(q)) - Jdot qd) + (I - J# J)(-K_N qd)`` (rad/s^2),
    ``J# = J^T (J J^T + damping^2 I)^-1``, by the compiled kernel the loops run.

    ``tip_ref`` (3, 2): rows ``r_d`` (m), ``rd_d`` (m/s), ``rdd_d`` (m/s^2).

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> q = np.array([0.1, 0.2, 0.3, 0.4])
    >>> ref = np.stack([peintre.forward_kinematics(arm, q), np.zeros(2), np.zeros(2)])
    >>> resolved_acceleration(arm, q, np.zeros(4), ref, 100.0, 20.0, 10.0, 0.0).round(12).tolist()  # at rest
    [0.0, 0.0, 0.0, 0.0]
    """
    qa, qda = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float)
    n = qa.shape[0]
    _, _, J, r, jdq, *_ = make_scratch(n)
    out = np.zeros(n)
    table = np.ascontiguousarray(np.asarray(tip_ref, dtype=float).reshape(1, 3, 2))
    resolve_acc_k(packed(model), qa, qda, table, 0, float(kp), float(kd), float(k_null), float(damping) ** 2, J, r,
                  jdq, out)
    return out
