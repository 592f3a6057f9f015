"""Compiled kernels of the built-in tasks and objectives (internal; inputs are trusted).

They are built on the one forward-kinematics and Jacobian kernels (:func:`~peintre._kernels.planar_kinematics.fk_k`,
:func:`~peintre._kernels.planar_kinematics.jac_k`) and the packed parameters ``P``, so a general arm gives the same
tip here as in :mod:`peintre.kinematics`. The ``*_k`` forms are allocation-free (the compiled CLIK loop calls
them); :func:`fk_jac` allocates its outputs for the tasks' single-configuration Python path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .planar_kinematics import fk_k, jac_k

__all__ = ["pose_jac_k", "fk_jac", "manipulability_grad_k", "manipulability_grad", "limit_barrier_grad_k"]

_NO_RT = {"cache": True, "_nrt": False}


@njit(**_NO_RT)
def pose_jac_k(P, q, x, J):  # pragma: no cover - compiled
    """Tip pose ``x = (x, y, phi)`` (3,) and its Jacobian ``J`` (3, N) (last row the axis signs), in place.

    ``phi = theta_N = sum_i (s_i q_i + o_i)`` (the base angle in ``o_1``; ``sum_i q_i`` on the reference
    arm); ``x[:2]`` and ``J[:2]`` are :func:`fk_k` and :func:`jac_k`.
    """
    n = q.shape[0]
    fk_k(P, q, x)
    jac_k(P, q, J)
    phi = 0.0
    for i in range(n):
        phi += P[12, i] * q[i] + P[8, i]
        J[2, i] = P[12, i]
    x[2] = phi


@njit(cache=True)
def fk_jac(P, q):  # pragma: no cover - compiled
    """Tip pose ``(x, y, phi)`` (3,) and its Jacobian (3, N): :func:`pose_jac_k` into new arrays."""
    x = np.empty(3)
    J = np.empty((3, q.shape[0]))
    pose_jac_k(P, q, x, J)
    return x, J


@njit(**_NO_RT)
def manipulability_grad_k(P, q, J, grad):  # pragma: no cover - compiled
    """``w = sqrt(det(J J^T))`` of the position Jacobian (returned) and ``dw/dq`` into ``grad`` (N,).

    ``J`` (>= 2, N) is scratch (the tip Jacobian from :func:`jac_k` on exit). ``grad`` is 0 where ``w = 0``.
    With ``J[:, j] = (-S_j, C_j)`` (suffix sums of the link vectors), ``dJ_j/dq_k = -(C_m, S_m)``,
    ``m = max(j, k)``, and ``dA/dq_k = H_k J^T + J H_k^T``.
    """
    n = q.shape[0]
    jac_k(P, q, J)
    a = 0.0
    b = 0.0
    d = 0.0
    for j in range(n):
        sj = -J[0, j] * P[12, j]  # the chain's own columns: J J^T does not see the axis signs
        cj = J[1, j] * P[12, j]
        a += sj * sj
        b -= sj * cj
        d += cj * cj
    det = a * d - b * b
    if det <= 0.0:
        for k in range(n):
            grad[k] = 0.0
        return 0.0
    w = math.sqrt(det)
    for k in range(n):
        da = 0.0
        db = 0.0
        dd = 0.0
        for j in range(n):
            mj = j if j > k else k
            hx = -J[1, mj] * P[12, mj]
            hy = J[0, mj] * P[12, mj]
            jx = J[0, j] * P[12, j]
            jy = J[1, j] * P[12, j]
            da += 2.0 * hx * jx
            db += hx * jy + hy * jx
            dd += 2.0 * hy * jy
        grad[k] = P[12, k] * ((da * d + a * dd - 2.0 * b * db) / (2.0 * w))  # d/dq_k = s_k d/d(s_k q_k)
    return w


@njit(cache=True)
def manipulability_grad(P, q):  # pragma: no cover - compiled
    """``(w, dw/dq)``: :func:`manipulability_grad_k` into new arrays."""
    grad = np.empty(q.shape[0])
    w = manipulability_grad_k(P, q, np.empty((2, q.shape[0])), grad)
    return w, grad


@njit(**_NO_RT)
def limit_barrier_grad_k(q, qmin, qmax, g):  # pragma: no cover - compiled
    """Gradient of ``H = sum_i (qmax - qmin)^2 / (4 (qmax - q)(q - qmin))`` over joints with finite limits,
    into ``g`` (N,)."""
    n = q.shape[0]
    for i in range(n):
        g[i] = 0.0
        lo = qmin[i]
        hi = qmax[i]
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            continue
        u = hi - q[i]
        v = q[i] - lo
        g[i] = (hi - lo) ** 2 * (2.0 * q[i] - hi - lo) / (4.0 * u * u * v * v)
