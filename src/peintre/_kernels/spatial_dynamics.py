"""Compiled dynamics of ONE state of a spatial serial chain, equation ``M qdd + C qd + G = tau`` (rigid terms).

Internal: no validation; the packed ``P`` and the world-origin spatial vectors of
:mod:`peintre._kernels.spatial_kinematics`. ``I_i`` is body i's spatial inertia at the world origin,
``S_i`` its joint's motion axis, ``V_i`` its spatial velocity; ``v x`` and ``v x*`` are the motion and force
cross products. Friction is not here (as in Pinocchio's ``rnea``): the public functions add it. The armature
``A_i`` is on the diagonal of ``M`` and in the inverse and forward dynamics (``A_i qdd_i``), as in Pinocchio
and MuJoCo.

Kernels (N joints)::

    spatial_rnea_k(P, q, qd, qdd, out)      out (N,)   M qdd + C qd + G, recursive Newton-Euler, O(N)
    spatial_gravity_k(P, q, out)            out (N,)   G(q)
    spatial_bias_k(P, q, qd, out)           out (N,)   C qd + G
    spatial_mass_k(P, q, out)               out (N, N) M(q), composite rigid bodies, armature on the diagonal
    spatial_coriolis_k(P, q, qd, out)       out (N, N) C(q, qd), Pinocchio's computeCoriolisMatrix convention
    spatial_aba_k(P, q, qd, tau, out)       out (N,)   qdd, articulated bodies, O(N)
    spatial_energy_k(P, q, qd, out)         out (2,)   (T, U): kinetic and potential energy (J)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .spatial_kinematics import force_cross_k, motion_cross_k, motion_k

__all__ = [
    "spatial_rnea_k",
    "spatial_gravity_k",
    "spatial_bias_k",
    "spatial_mass_k",
    "spatial_coriolis_k",
    "spatial_aba_k",
    "spatial_energy_k",
]


@njit(cache=True)
def _skew(c, out, k):  # noqa: ANN001, ANN202
    """``out = k [c]x`` (3, 3)."""
    out[0, 0] = out[1, 1] = out[2, 2] = 0.0
    out[0, 1], out[0, 2] = -k * c[2], k * c[1]
    out[1, 0], out[1, 2] = k * c[2], -k * c[0]
    out[2, 0], out[2, 1] = -k * c[1], k * c[0]


@njit(cache=True)
def _inertias(P, R, p, I6):  # noqa: ANN001, ANN202
    """Each body's spatial inertia at the world origin ``[[Ic + m cx cx^T, m cx], [m cx^T, m 1]]`` (N, 6, 6)."""
    n = R.shape[0]
    c, cx, Ic = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    Ib = np.empty((3, 3))
    for i in range(n):
        m = P[i, 18]
        for a in range(3):
            c[a] = p[i, a] + R[i, a, 0] * P[i, 19] + R[i, a, 1] * P[i, 20] + R[i, a, 2] * P[i, 21]
            for b in range(3):
                Ib[a, b] = P[i, 22 + 3 * a + b]
        Ic[:, :] = R[i] @ Ib @ R[i].T
        _skew(c, cx, m)
        I6[i, 0:3, 0:3] = Ic - cx @ cx / m if m > 0.0 else Ic
        I6[i, 0:3, 3:6] = cx
        I6[i, 3:6, 0:3] = cx.T
        I6[i, 3:6, 3:6] = 0.0
        for a in range(3):
            I6[i, 3 + a, 3 + a] = m


@njit(cache=True)
def _state(P, q, qd):  # noqa: ANN001, ANN202
    n = q.shape[0]
    R, p, S, V = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6))
    motion_k(P, q, qd, R, p, S, V)
    I6 = np.empty((n, 6, 6))
    _inertias(P, R, p, I6)
    return S, V, I6


@njit(cache=True)
def _base_acceleration(P):  # noqa: ANN001, ANN202
    """The base's spatial acceleration ``(0, -g)``: gravity as an upward acceleration of the base."""
    n = P.shape[0] - 1
    a0 = np.zeros(6)
    a0[3:6] = -P[n, 0:3]
    return a0


@njit(cache=True)
def _rnea(P, q, qd, qdd, a0, out):  # noqa: ANN001, ANN202
    n = q.shape[0]
    S, V, I6 = _state(P, q, qd)
    F = np.empty((n, 6))
    a = a0.copy()
    sd, h = np.empty(6), np.empty(6)
    for i in range(n):
        motion_cross_k(V[i], S[i], sd)
        a += S[i] * qdd[i] + sd * qd[i]
        force_cross_k(V[i], I6[i] @ V[i], h)
        F[i] = I6[i] @ a + h
    for i in range(n - 1, -1, -1):
        if i + 1 < n:
            F[i] += F[i + 1]
        out[i] = S[i] @ F[i] + P[i, 31] * qdd[i]


@njit(cache=True)
def spatial_rnea_k(P, q, qd, qdd, out):  # noqa: ANN001, ANN201
    """``out = M qdd + C qd + G``: ``a_i = a_{i-1} + S_i qdd_i + (V_i x S_i) qd_i`` from ``a_0 = (0, -g)``,
    ``F_i = sum_{k >= i} I_k a_k + V_k x* I_k V_k``, ``tau_i = S_i . F_i + A_i qdd_i``."""
    _rnea(P, q, qd, qdd, _base_acceleration(P), out)


@njit(cache=True)
def spatial_gravity_k(P, q, out):  # noqa: ANN001, ANN201
    """``out = G(q)``, the Newton-Euler torques at rest."""
    z = np.zeros(q.shape[0])
    _rnea(P, q, z, z, _base_acceleration(P), out)


@njit(cache=True)
def spatial_bias_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """``out = C(q, qd) qd + G(q)``, the Newton-Euler torques at ``qdd = 0``."""
    _rnea(P, q, qd, np.zeros(q.shape[0]), _base_acceleration(P), out)


@njit(cache=True)
def spatial_mass_k(P, q, out):  # noqa: ANN001, ANN201
    """``out = M(q)``: ``M_jk = S_j . Ic_k S_k`` (``j <= k``), ``Ic_k = sum_{i >= k} I_i``; ``A_k`` added to M_kk."""
    n = q.shape[0]
    S, _, I6 = _state(P, q, q)
    Ic = np.zeros((6, 6))
    for k in range(n - 1, -1, -1):
        Ic += I6[k]
        f = Ic @ S[k]
        for j in range(k + 1):
            out[j, k] = S[j] @ f
            out[k, j] = out[j, k]
        out[k, k] += P[k, 31]


@njit(cache=True)
def _coriolis_tensor(I, v, B):  # noqa: ANN001, ANN202
    """``B = 1/2 (v x* I + (I v) xbar - I (v x))``, with ``(f xbar) m = m x* f`` (Echeandia and Wensing, 2021)."""
    e = np.zeros(6)
    col, t, h = np.empty(6), np.empty(6), np.empty(6)
    Iv = I @ v
    for k in range(6):
        e[:] = 0.0
        e[k] = 1.0
        force_cross_k(v, I[:, k], col)  # (v x* I) e_k
        force_cross_k(e, Iv, h)  # (I v) xbar e_k = e_k x* (I v)
        motion_cross_k(v, e, t)  # (v x) e_k
        B[:, k] = 0.5 * (col + h - I @ t)


@njit(cache=True)
def spatial_coriolis_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """``out = C(q, qd) = sum_i J_i^T (I_i Jdot_i + B_i J_i)``, so that ``C qd + G`` is the bias and ``Mdot = C + C^T``.

    ``J_i`` stacks the motion axes of the joints below body i, ``Jdot_i`` their derivatives ``V_j x S_j``;
    with composites ``Ic_m = sum_{i >= m} I_i`` and ``Bc_m = sum_{i >= m} B_i``,
    ``C_jk = S_j . (Ic_m Sdot_k + Bc_m S_k)``, ``m = max(j, k)``.
    """
    n = q.shape[0]
    S, V, I6 = _state(P, q, qd)
    Sd = np.empty((n, 6))
    for k in range(n):
        motion_cross_k(V[k], S[k], Sd[k])
    Ic, Bc, B = np.zeros((6, 6)), np.zeros((6, 6)), np.empty((6, 6))
    for m in range(n - 1, -1, -1):
        Ic += I6[m]
        _coriolis_tensor(I6[m], V[m], B)
        Bc += B
        fm = Ic @ Sd[m] + Bc @ S[m]  # column m, rows j <= m
        gm = Ic @ S[m]  # row m, columns k < m: S_m . (Ic Sdot_k + Bc S_k)
        hm = Bc.T @ S[m]
        for j in range(m + 1):
            out[j, m] = S[j] @ fm
        for k in range(m):
            out[m, k] = gm @ Sd[k] + hm @ S[k]


@njit(cache=True)
def spatial_aba_k(P, q, qd, tau, out):  # noqa: ANN001, ANN201
    """``out = qdd = M^-1 (tau - C qd - G)`` by Featherstone's articulated-body algorithm, in world coordinates.

    Backward: ``U_i = IA_i S_i``, ``D_i = S_i . U_i + A_i``, ``u_i = tau_i - S_i . pA_i``; the parent gains
    ``IA_i - U_i U_i^T / D_i`` and ``pA_i + Ia c_i + U_i u_i / D_i`` (``c_i = (V_i x S_i) qd_i``). Forward:
    ``qdd_i = (u_i - U_i . (a_{i-1} + c_i)) / D_i`` from ``a_0 = (0, -g)``.
    """
    n = q.shape[0]
    S, V, IA = _state(P, q, qd)
    pA, c, U = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    D, u = np.empty(n), np.empty(n)
    for i in range(n):
        force_cross_k(V[i], IA[i] @ V[i], pA[i])
        motion_cross_k(V[i], S[i], c[i])
        c[i] *= qd[i]
    for i in range(n - 1, -1, -1):
        U[i] = IA[i] @ S[i]
        D[i] = S[i] @ U[i] + P[i, 31]
        u[i] = tau[i] - S[i] @ pA[i]
        if i > 0:
            Ia = IA[i] - np.outer(U[i], U[i]) / D[i]
            IA[i - 1] += Ia
            pA[i - 1] += pA[i] + Ia @ c[i] + U[i] * (u[i] / D[i])
    a = _base_acceleration(P)
    for i in range(n):
        a = a + c[i]
        out[i] = (u[i] - U[i] @ a) / D[i]
        a = a + S[i] * out[i]


@njit(cache=True)
def spatial_energy_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """``out = (T, U)``: ``T = sum_i 1/2 V_i . I_i V_i + 1/2 A_i qd_i^2``, ``U = -sum_i m_i g . c_i`` (J)."""
    n = q.shape[0]
    R, p, S, V = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6))
    motion_k(P, q, qd, R, p, S, V)
    I6 = np.empty((n, 6, 6))
    _inertias(P, R, p, I6)
    kin = pot = 0.0
    for i in range(n):
        kin += 0.5 * (V[i] @ (I6[i] @ V[i]) + P[i, 31] * qd[i] * qd[i])
        for a in range(3):  # the centre of mass c_i = p_i + R_i com_i
            c = p[i, a] + R[i, a, 0] * P[i, 19] + R[i, a, 1] * P[i, 20] + R[i, a, 2] * P[i, 21]
            pot -= P[i, 18] * P[n, a] * c
    out[0], out[1] = kin, pot
