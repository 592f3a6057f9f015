"""Compiled kinematics of ONE state of a spatial serial chain (:class:`peintre.model_spatial.SpatialArm`).

Internal: no validation. Every quantity is in the world frame, and the spatial vectors (Featherstone's
Plücker coordinates) are taken at the world origin, angular part first: a motion ``(w, v_O)`` is the
angular velocity and the velocity of the body point at the world origin; a force ``(n_O, f)`` the moment
about the origin and the force. With everything in one frame, the recursions need no change of
coordinates between bodies. The kernels allocate their small scratch arrays (unlike the planar ones).

Packed parameters
-----------------
``P = pack_spatial(arm)``, float64 C-contiguous, shape ``(N + 1, ROW)``; row i (joint i)::

    0:9    rotation of joint i's placement in body i-1 (row-major; the base composed into row 0)
    9:12   its translation (m)
    12:15  the joint's angular axis (the unit axis if revolute, else 0), in its frame
    15:18  the joint's linear axis (the unit axis if prismatic, else 0), in its frame
    18     body mass (kg);  19:22  CoM in the body frame (m);  22:31  inertia about the CoM (row-major)
    31     armature (kg m^2)

row N: ``0:3`` gravity (m/s^2). A joint is a rotation by ``q`` about its angular axis followed by a
translation ``q`` times its linear axis: one of the two is zero, so no kind code is read.

Kernels::

    motion_k(P, q, qd, R, p, S, V)          body rotations R (N, 3, 3), origins p (N, 3), world motion
                                            axes S (N, 6) and body velocities V (N, 6)
    frame_pose_k(P, q, parent, X, out)      out (4, 4): the pose of frame X fixed to body ``parent``
    frame_jacobian_k(P, q, parent, X, out)  out (6, N): d(origin)/dq then angular, world axes
    frame_jdot_qd_k(P, q, qd, parent, X, out)
                                            out (6,): Jdot qd, the frame's classical acceleration at qdd = 0
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["ROW", "pack_spatial", "motion_k", "frame_pose_k", "frame_jacobian_k", "frame_jdot_qd_k"]

ROW = 32


def pack_spatial(arm) -> np.ndarray:  # noqa: ANN001
    """Pack a :class:`~peintre.model_spatial.SpatialArm` into ``P`` (see the module doc).

    Parameters
    ----------
    arm : SpatialArm

    Returns
    -------
    ndarray, shape (N + 1, 32)
        Read-only, float64, C-contiguous.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre.model_spatial import SpatialArm
    >>> P = pack_spatial(SpatialArm.from_planar(PlanarArm.default()))
    >>> P.shape, P[1, 9:12].tolist(), P[4, :3].tolist()
    ((5, 32), [0.8, 0.0, 0.0], [0.0, -9.81, 0.0])
    """
    n = arm.n
    P = np.zeros((n + 1, ROW))
    for i in range(n):
        T = arm.base @ arm.placements[0] if i == 0 else arm.placements[i]
        P[i, 0:9] = T[:3, :3].reshape(-1)
        P[i, 9:12] = T[:3, 3]
        col = 15 if arm.prismatic[i] else 12
        P[i, col:col + 3] = arm.axes[i]
        P[i, 18] = arm.masses[i]
        P[i, 19:22] = arm.coms[i]
        P[i, 22:31] = arm.inertias[i].reshape(-1)
        P[i, 31] = arm.armature[i]
    P[n, 0:3] = arm.gravity
    P.setflags(write=False)
    return P


@njit(cache=True)
def _axis_rotation(P, i, qi, K):  # noqa: ANN001, ANN202
    """``K = Rot(axis_i, qi)`` (Rodrigues), the identity for a zero angular axis (a prismatic joint)."""
    kx, ky, kz = P[i, 12], P[i, 13], P[i, 14]
    c, s = math.cos(qi), math.sin(qi)
    if kx == 0.0 and ky == 0.0 and kz == 0.0:
        c, s = 1.0, 0.0
    t = 1.0 - c
    K[0, 0] = c + t * kx * kx
    K[0, 1] = t * kx * ky - s * kz
    K[0, 2] = t * kx * kz + s * ky
    K[1, 0] = t * kx * ky + s * kz
    K[1, 1] = c + t * ky * ky
    K[1, 2] = t * ky * kz - s * kx
    K[2, 0] = t * kx * kz - s * ky
    K[2, 1] = t * ky * kz + s * kx
    K[2, 2] = c + t * kz * kz


@njit(cache=True)
def _cross(a, b, out):  # noqa: ANN001, ANN202
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0], out[1], out[2] = x, y, z


@njit(cache=True)
def motion_cross_k(v, m, out):  # noqa: ANN001, ANN201
    """``out = v x m`` for motion vectors (angular first): ``(w x a, u x a + w x b)``."""
    t = np.empty(3)
    _cross(v[0:3], m[0:3], out[0:3])
    _cross(v[3:6], m[0:3], t)
    _cross(v[0:3], m[3:6], out[3:6])
    out[3:6] += t


@njit(cache=True)
def force_cross_k(v, f, out):  # noqa: ANN001, ANN201
    """``out = v x* f`` for a motion ``v`` and a force ``f``: ``(w x n + u x f, w x f)``."""
    t = np.empty(3)
    _cross(v[0:3], f[0:3], out[0:3])
    _cross(v[3:6], f[3:6], t)
    out[0:3] += t
    _cross(v[0:3], f[3:6], out[3:6])


@njit(cache=True)
def motion_k(P, q, qd, R, p, S, V):  # noqa: ANN001, ANN201
    """Body rotations ``R``, origins ``p``, world motion axes ``S`` and spatial velocities ``V`` of every body.

    Joint i's frame in the world is ``Rj = R_{i-1} Rplace_i`` at ``p_{i-1} + R_{i-1} pplace_i``; body i is
    ``R_i = Rj Rot(axis, q_i)`` at that point plus ``Rj d q_i`` (``d`` the linear axis). Its motion axis is
    ``S_i = (Rj a, p_i x Rj a + Rj d)`` and ``V_i = V_{i-1} + S_i qd_i``.
    """
    n = q.shape[0]
    Rprev = np.eye(3)
    pprev = np.zeros(3)
    Rj, K, t = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    for i in range(n):
        for a in range(3):
            for b in range(3):
                Rj[a, b] = Rprev[a, 0] * P[i, b] + Rprev[a, 1] * P[i, 3 + b] + Rprev[a, 2] * P[i, 6 + b]
        _axis_rotation(P, i, q[i], K)
        for a in range(3):
            p[i, a] = pprev[a]
            S[i, a] = 0.0
            S[i, 3 + a] = 0.0
            for b in range(3):
                R[i, a, b] = Rj[a, 0] * K[0, b] + Rj[a, 1] * K[1, b] + Rj[a, 2] * K[2, b]
                p[i, a] += Rprev[a, b] * P[i, 9 + b] + Rj[a, b] * P[i, 15 + b] * q[i]
                S[i, a] += Rj[a, b] * P[i, 12 + b]
                S[i, 3 + a] += Rj[a, b] * P[i, 15 + b]
        _cross(p[i], S[i, 0:3], t)
        for a in range(3):
            S[i, 3 + a] += t[a]
        for a in range(6):
            V[i, a] = (V[i - 1, a] if i else 0.0) + S[i, a] * qd[i]
        Rprev = R[i]
        pprev = p[i]


@njit(cache=True)
def _frame_world(R, p, parent, X, out):  # noqa: ANN001, ANN202
    """``out = T_parent @ X`` (4, 4), with the base's pose folded into body 0 (parent -1: X itself)."""
    out[:, :] = 0.0
    out[3, 3] = 1.0
    if parent < 0:
        out[:, :] = X
        return
    for a in range(3):
        out[a, 3] = p[parent, a]
        for b in range(3):
            out[a, b] = R[parent, a, 0] * X[0, b] + R[parent, a, 1] * X[1, b] + R[parent, a, 2] * X[2, b]
            out[a, 3] += R[parent, a, b] * X[b, 3]


@njit(cache=True)
def frame_pose_k(P, q, parent, X, out):  # noqa: ANN001, ANN201
    """The world pose (4, 4) of the frame placed by ``X`` in body ``parent`` (``-1``: the base, X in the world)."""
    n = q.shape[0]
    R, p, S, V = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6))
    motion_k(P, q, q, R, p, S, V)
    _frame_world(R, p, parent, X, out)


@njit(cache=True)
def frame_jacobian_k(P, q, parent, X, out):  # noqa: ANN001, ANN201
    """``out (6, N)``: the velocity of the frame's origin (rows 0..2) and its angular velocity, world axes."""
    n = q.shape[0]
    R, p, S, V = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6))
    motion_k(P, q, q, R, p, S, V)
    T = np.empty((4, 4))
    _frame_world(R, p, parent, X, T)
    out[:, :] = 0.0
    t = np.empty(3)
    for j in range(parent + 1):
        _cross(S[j, 0:3], T[0:3, 3], t)  # v_point = v_O + w x point
        for a in range(3):
            out[a, j] = S[j, 3 + a] + t[a]
            out[3 + a, j] = S[j, a]


@njit(cache=True)
def frame_jdot_qd_k(P, q, qd, parent, X, out):  # noqa: ANN001, ANN201
    """``out (6,)``: ``Jdot qd``, the classical acceleration of the frame's origin and its angular one at qdd = 0."""
    n = q.shape[0]
    R, p, S, V = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6))
    motion_k(P, q, qd, R, p, S, V)
    T = np.empty((4, 4))
    _frame_world(R, p, parent, X, T)
    acc = np.zeros(6)
    sd = np.empty(6)
    for j in range(parent + 1):
        motion_cross_k(V[j], S[j], sd)
        acc += sd * qd[j]
    out[:] = 0.0
    if parent < 0:
        return
    v = V[parent]
    t, vp, u = np.empty(3), np.empty(3), np.empty(3)
    _cross(acc[0:3], T[0:3, 3], t)
    _cross(v[0:3], T[0:3, 3], vp)
    vp += v[3:6]
    _cross(v[0:3], vp, u)
    for a in range(3):
        out[a] = acc[3 + a] + t[a] + u[a]
        out[3 + a] = acc[a]
