"""Rigid-body dynamics of a serial arm (Lagrange form), fast and broadcasting over batch axes ``(..., N)``.

The arm is a :class:`~peintre.PlanarArm` or a :class:`~peintre.model_spatial.SpatialArm`; each function
dispatches on the model's kind here, at the boundary (a spatial arm runs :mod:`peintre._spatial`, its
kernels the spatial recursions: composite rigid bodies, Newton-Euler, articulated bodies, and a Coriolis
matrix in Pinocchio's ``computeCoriolisMatrix`` convention, Christoffel-consistent). The equation of motion is

    ``M(q) qdd + C(q, qd) qd + G(q) + tau_f(qd) = tau``

with ``M`` the joint-space inertia matrix (symmetric positive definite), ``C`` the Coriolis matrix in
Christoffel form (so ``Mdot - 2 C`` is skew-symmetric), ``G = dU/dq`` the gravity torque and ``tau_f`` the
joint friction (viscous + Coulomb) that opposes the motion.

Every function validates its inputs (shapes, finiteness), then runs compiled kernels
(:mod:`peintre._kernels`): composite rigid bodies for ``M`` (O(N^2)), recursive Newton-Euler for
``C qd + G`` and the inverse dynamics (O(N)), a Cholesky solve for the forward dynamics. A single state
``(N,)`` takes a fast path of about a microsecond; a batch ``(..., N)`` is looped in compiled code.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _spatial
from ._kernels import FAST_MISS as _FAST_MISS
from ._kernels import Entry
from ._kernels import arm_params as _arm
from ._kernels.batch import (
    bias_many,
    bias_one,
    coriolis_many,
    coriolis_one,
    energy_many,
    energy_one,
    forward_many,
    forward_one,
    friction_many,
    friction_one,
    gravity_many,
    gravity_one,
    inverse_many,
    inverse_one,
    mass_many,
    mass_one,
)
from ._validate import broadcast, joint_array
from .kinematics import com_jacobians
from .model import PlanarArm
from .model_spatial import SpatialArm

__all__ = [
    "mass_matrix",
    "mass_matrix_dot",
    "coriolis_matrix",
    "gravity_vector",
    "bias_forces",
    "friction_torque",
    "inverse_dynamics",
    "forward_dynamics",
    "kinetic_energy",
    "potential_energy",
    "total_energy",
]

_F64 = np.float64
_F64D = np.dtype(_F64)  #: the fast paths take float64 arrays only (ints, complex: the checked path)
_arr = np.ascontiguousarray
_KEY = "_peintre_packed"  # the cache of peintre._kernels.packed_n on the arm instance
# The single-state drivers, called without numba's dispatch (see peintre._kernels.Entry): the fast path of
# each public function below is written out in it on purpose (one shared helper would add a Python call,
# ~0.1 us, to calls of ~1 us), as in peintre.kinematics.
_MASS, _CORIOLIS = Entry(mass_one, 1, -2), Entry(coriolis_one, 1, 1, -2)
_GRAVITY, _BIAS, _FRICTION = Entry(gravity_one, 1, -1), Entry(bias_one, 1, 1, -1), Entry(friction_one, 1, -1)
_INVERSE, _FORWARD = Entry(inverse_one, 1, 1, 1, -1), Entry(forward_one, 1, 1, 1, -2, -1)
_ENERGY = Entry(energy_one, 1, 1, -1)


def _slow(n: int, named: tuple[tuple[str, Any], ...]) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """Validate (clear errors), broadcast, and flatten the batch: arrays ``(B, N)`` and the batch shape."""
    arrs = broadcast(*((name, joint_array(v, n, name)) for name, v in named))
    shape = arrs[0].shape[:-1]
    return [np.ascontiguousarray(a).reshape(-1, n) for a in arrs], shape


def mass_matrix(arm: PlanarArm | SpatialArm, q: Any) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)``.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
        The robot.
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N, N)
        ``M`` (kg m^2), symmetric positive definite; independent of ``q_1``.

    Notes
    -----
    ``M = sum_i m_i Jc_i^T Jc_i + I_i Jw_i^T Jw_i`` with ``Jc_i`` the CoM Jacobian of link i and ``Jw_i =
    [1 .. 1 0 .. 0]`` (i ones), i.e. ``M_jk = sum_{i >= max(j, k)} m_i Jc_i[:, j] . Jc_i[:, k] + I_i``.
    Computed by composite rigid bodies: ``M_jk = Ic_k + (p_k - p_j) . h_k`` (``j <= k``) with ``Ic_k`` and
    ``h_k`` the inertia and first moment of links ``k..N`` about joint k.

    Examples
    --------
    >>> arm = PlanarArm([1.0], [3.0], [0.5], [0.25])  # rod about its end: m l^2 / 3
    >>> mass_matrix(arm, [0.3]).tolist()
    [[1.0]]
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.mass_matrix(arm, q)
    try:  # fast path: one (N,) state of a cached arm, a single compiled call (written out on purpose: _KEY)
        P, n = arm.__dict__[_KEY]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty((n, n))
            if _MASS.call(P, Q, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q,), shape = _slow(n, (("q", q),))
    out = np.empty((Q.shape[0], n, n))
    mass_many(P, Q, out)
    return out.reshape((*shape, n, n))


def coriolis_matrix(arm: PlanarArm | SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """Coriolis and centrifugal matrix ``C(q, qd)`` in Christoffel form.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s), broadcast together.

    Returns
    -------
    ndarray, shape (..., N, N)
        ``C`` (kg m^2 / s); ``C qd`` is the velocity-product torque (N m).

    Notes
    -----
    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``, which for the planar chain equals
    ``sum_l m_l Jc_l^T Jcdot_l``. Hence ``Mdot = C + C^T`` and ``Mdot - 2 C`` is skew-symmetric;
    ``C(q, 0) = 0``.

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> C = coriolis_matrix(arm, [0.1, 0.2, 0.3, 0.4], [1.0, -1.0, 0.5, 2.0])
    >>> S = mass_matrix_dot(arm, [0.1, 0.2, 0.3, 0.4], [1.0, -1.0, 0.5, 2.0]) - 2 * C
    >>> bool(np.abs(S + S.T).max() < 1e-12)
    True
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.coriolis_matrix(arm, q, qd)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty((n, n))
            if _CORIOLIS.call(P, Q, QD, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q, QD), shape = _slow(n, (("q", q), ("qd", qd)))
    out = np.empty((Q.shape[0], n, n))
    coriolis_many(P, Q, QD, out)
    return out.reshape((*shape, n, n))


def gravity_vector(arm: PlanarArm | SpatialArm, q: Any) -> np.ndarray:
    """Gravity torque ``G(q) = dU/dq``.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N)
        ``G`` (N m): the torque that holds the arm still at ``q``.

    Notes
    -----
    ``U = -sum_i m_i g . p_ci`` (``= sum m_i g y_ci`` for gravity ``(0, -g)``), so
    ``G_k = -sum_{i >= k} m_i (p_ci - p_k) x g`` (2-D cross product).

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0], [2.0])  # horizontal rod: m g l / 2
    >>> gravity_vector(arm, [0.0]).round(6).tolist()
    [9.81]
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.gravity_vector(arm, q)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty(n)
            if _GRAVITY.call(P, Q, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q,), shape = _slow(n, (("q", q),))
    out = np.empty(Q.shape)
    gravity_many(P, Q, out)
    return out.reshape((*shape, n))


def bias_forces(arm: PlanarArm | SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """Bias torque ``C(q, qd) qd + G(q)`` (no friction): the torque needed for ``qdd = 0``.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (..., N)
        ``C qd + G`` (N m).

    Notes
    -----
    Recursive Newton-Euler with ``qdd = 0`` and the base accelerated by ``-g``: O(N).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> q = [0.1, 0.2, 0.3, 0.4]
    >>> bool(np.allclose(bias_forces(arm, q, [0, 0, 0, 0]), gravity_vector(arm, q)))
    True
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.bias_forces(arm, q, qd)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(n)
            if _BIAS.call(P, Q, QD, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q, QD), shape = _slow(n, (("q", q), ("qd", qd)))
    out = np.empty(Q.shape)
    bias_many(P, Q, QD, out)
    return out.reshape((*shape, n))


def friction_torque(arm: PlanarArm | SpatialArm, qd: Any) -> np.ndarray:
    """Joint friction torque, which opposes the motion.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    qd : array_like, shape (..., N)
        Joint velocities (rad/s).

    Returns
    -------
    ndarray, shape (..., N)
        ``tau_f`` (N m), on the same side of the equation as ``G``.

    Notes
    -----
    ``tau_f = viscous qd + coulomb sign(qd)`` with ``sign(0) = 0``.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0], viscous=[0.5, 0.5], coulomb=[0.1, 0.1])
    >>> friction_torque(arm, [2.0, -1.0]).tolist()
    [1.1, -0.6]
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.friction_torque(arm, qd)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        QD = _arr(qd)
        if QD.ndim == 1 and QD.dtype is _F64D:
            out = np.empty(n)
            if _FRICTION.call(P, QD, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (QD,), shape = _slow(n, (("qd", qd),))
    out = np.empty(QD.shape)
    friction_many(P, QD, out)
    return out.reshape((*shape, n))


def inverse_dynamics(arm: PlanarArm | SpatialArm, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """Joint torques that produce the acceleration ``qdd`` at the state ``(q, qd)``.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd, qdd : array_like, shape (..., N)
        Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2), broadcast together.

    Returns
    -------
    ndarray, shape (..., N)
        ``tau`` (N m).

    Notes
    -----
    ``tau = M(q) qdd + C(q, qd) qd + G(q) + tau_f(qd)``, by recursive Newton-Euler (O(N)): forward pass
    ``a_{i+1} = a_i + l_i (alpha_i z x u_i - omega_i^2 u_i)`` from ``a_1 = -g``, backward pass
    ``f_i = f_{i+1} + m_i a_ci``, ``n_i = n_{i+1} + l_i u_i x f_{i+1} + c_i u_i x m_i a_ci + I_i alpha_i``.

    Examples
    --------
    >>> arm = PlanarArm([1.0], [3.0], [0.5], [0.25], gravity=(0.0, 0.0))
    >>> inverse_dynamics(arm, [0.0], [0.0], [2.0]).tolist()  # (m l^2 / 3) qdd
    [2.0]
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.inverse_dynamics(arm, q, qd, qdd)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q, QD, QDD = _arr(q), _arr(qd), _arr(qdd)
        if Q.ndim == QD.ndim == QDD.ndim == 1 and Q.dtype is QD.dtype is QDD.dtype is _F64D:
            out = np.empty(n)
            if _INVERSE.call(P, Q, QD, QDD, out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q, QD, QDD), shape = _slow(n, (("q", q), ("qd", qd), ("qdd", qdd)))
    out = np.empty(Q.shape)
    inverse_many(P, Q, QD, QDD, out)
    return out.reshape((*shape, n))


def forward_dynamics(arm: PlanarArm | SpatialArm, q: Any, qd: Any, tau: Any) -> np.ndarray:
    """Joint accelerations under the torques ``tau`` at the state ``(q, qd)``.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).
    tau : array_like, shape (..., N)
        Joint torques (N m). All three broadcast together.

    Returns
    -------
    ndarray, shape (..., N)
        ``qdd`` (rad/s^2).

    Notes
    -----
    ``qdd = M(q)^-1 (tau - C(q, qd) qd - G(q) - tau_f(qd))``, solved with a Cholesky factorisation of
    ``M`` (never an explicit inverse).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> q = [-0.8, -0.8, -0.8, -0.8]
    >>> forward_dynamics(arm, q, [0, 0, 0, 0], gravity_vector(arm, q)).round(12).tolist()  # held still
    [0.0, 0.0, 0.0, 0.0]
    """
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.forward_dynamics(arm, q, qd, tau)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q, QD, TAU = _arr(q), _arr(qd), _arr(tau)
        if Q.ndim == QD.ndim == TAU.ndim == 1 and Q.dtype is QD.dtype is TAU.dtype is _F64D:
            out = np.empty(n)
            if _FORWARD.call(P, Q, QD, TAU, np.empty((n, n + 1)), out):
                return out
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q, QD, TAU), shape = _slow(n, (("q", q), ("qd", qd), ("tau", tau)))
    out = np.empty(Q.shape)
    forward_many(P, Q, QD, TAU, np.empty((n, n + 1)), out)
    return out.reshape((*shape, n))


def _energies(arm: PlanarArm | SpatialArm, q: Any, qd: Any) -> tuple[np.ndarray, np.ndarray]:
    if type(arm) is SpatialArm:  # the model's kind, at the boundary
        return _spatial.energies(arm, q, qd)
    try:  # the single-state fast path, written out in each function on purpose (see _KEY above)
        P, n = arm.__dict__[_KEY]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(2)
            if _ENERGY.call(P, Q, QD, out):
                return out[0], out[1]
    except _FAST_MISS:
        pass
    P, n = _arm(arm)
    (Q, QD), shape = _slow(n, (("q", q), ("qd", qd)))
    kin, pot = np.empty(Q.shape[0]), np.empty(Q.shape[0])
    energy_many(P, Q, QD, kin, pot)
    return kin.reshape(shape), pot.reshape(shape)


def kinetic_energy(arm: PlanarArm | SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """Kinetic energy of the arm.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (...)
        ``T`` (J); a numpy float64 scalar for a single state.

    Notes
    -----
    ``T = sum_i 1/2 m_i |v_ci|^2 + 1/2 I_i omega_i^2 = 1/2 qd^T M(q) qd``.

    Examples
    --------
    >>> arm = PlanarArm([1.0], [3.0], [0.5], [0.25])
    >>> float(kinetic_energy(arm, [0.0], [2.0]))  # 1/2 (m l^2 / 3) w^2
    2.0
    """
    return _energies(arm, q, qd)[0]


def potential_energy(arm: PlanarArm | SpatialArm, q: Any) -> np.ndarray:
    """Gravitational potential energy of the arm (zero at the base height).

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (...)
        ``U`` (J).

    Notes
    -----
    ``U = -sum_i m_i g . p_ci`` (``= sum m_i g y_ci`` for gravity ``(0, -g)``), so that ``G = dU/dq``.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0], [2.0])
    >>> float(potential_energy(arm, [np.pi / 2]).round(12))  # m g l / 2, pointing up
    9.81
    """
    if type(arm) is not SpatialArm:
        _arm(arm)
    qa = joint_array(q, arm.n, "q")
    return _energies(arm, qa, np.zeros(qa.shape))[1]


def total_energy(arm: PlanarArm | SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """Total mechanical energy ``T + U`` (J), conserved without torque and friction.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (...)
        ``E = T + U`` (J).

    Notes
    -----
    See :func:`kinetic_energy` and :func:`potential_energy`.

    Examples
    --------
    >>> arm = PlanarArm([1.0], [3.0], [0.5], [0.25])
    >>> float(total_energy(arm, [0.0], [2.0]))
    2.0
    """
    kin, pot = _energies(arm, q, qd)
    return kin + pot


def mass_matrix_dot(arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
    """Time derivative of the inertia matrix along the motion, analytic.

    Parameters
    ----------
    arm : PlanarArm (a planar chain only: its closed form)
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (..., N, N)
        ``Mdot = dM/dt = sum_k dM/dq_k qd_k`` (kg m^2 / s).

    Notes
    -----
    ``Mdot = sum_i m_i (Jcdot_i^T Jc_i + Jc_i^T Jcdot_i)`` with
    ``Jcdot_i[:, k] = -sum_{j=k..i} a_ij omega_j (cos theta_j, sin theta_j)`` (``a_ij = l_j`` for
    ``j < i``, ``c_i`` for ``j = i``), plus ``d_i omega_i (sin theta_i, -cos theta_i)`` for a CoM
    ``d_i`` across the link (the rotor inertia is constant). Plain numpy, independent of the compiled kernels
    (so it can check
    them: ``Mdot - 2 C`` skew-symmetric).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> bool(np.allclose(mass_matrix_dot(arm, [0.1, 0.2, 0.3, 0.4], [0, 0, 0, 0]), 0))
    True
    """
    _arm(arm)
    qa = joint_array(q, arm.n, "q")
    qda = joint_array(qd, arm.n, "qd")
    qa, qda = broadcast(("q", qa), ("qd", qda))
    n = arm.n
    shift = arm.offsets.copy()
    shift[0] += arm.base_angle
    th = np.cumsum(qa * arm.axis_sign + shift, axis=-1)
    om = np.cumsum(qda * arm.axis_sign, axis=-1)
    lever = np.tril(np.broadcast_to(arm.lengths, (n, n)), -1) + np.diag(arm.com)
    across = np.diag(arm.com_across)
    co, so = (np.cos(th) * om)[..., None, :], (np.sin(th) * om)[..., None, :]
    sx = -lever * co + across * so
    sy = -lever * so - across * co
    jdx = np.flip(np.cumsum(np.flip(sx, -1), -1), -1)
    jdy = np.flip(np.cumsum(np.flip(sy, -1), -1), -1)
    jcdot = np.stack([jdx, jdy], axis=-2) * arm.axis_sign  # (..., N, 2, N), columns in the joints' coordinates
    jc = com_jacobians(arm, qa)
    half = np.einsum("i,...iak,...iaj->...kj", arm.masses, jcdot, jc)
    return half + np.swapaxes(half, -1, -2)
