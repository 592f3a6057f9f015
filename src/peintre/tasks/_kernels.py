"""Compiled kernels of the built-in tasks and objectives (internal; inputs are trusted).

They mirror :mod:`peintre.kinematics` for one configuration ``q`` (N,), without batching or checks, for
the compiled CLIK loop and for the tasks' fast single-configuration path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def fk_jac(lengths, q):  # pragma: no cover - compiled
    """Tip pose ``(x, y, phi)`` (3,) and its Jacobian (3, N) (last row all ones)."""
    n = q.shape[0]
    cx = np.empty(n)
    sy = np.empty(n)
    th = 0.0
    for i in range(n):
        th += q[i]
        cx[i] = lengths[i] * math.cos(th)
        sy[i] = lengths[i] * math.sin(th)
    r = np.empty(3)
    J = np.empty((3, n))
    ax = 0.0
    ay = 0.0
    for i in range(n - 1, -1, -1):
        ax += cx[i]
        ay += sy[i]
        J[0, i] = -ay
        J[1, i] = ax
        J[2, i] = 1.0
    r[0] = ax
    r[1] = ay
    r[2] = th
    return r, J


@njit(cache=True)
def manipulability_grad(lengths, q):  # pragma: no cover - compiled
    """``w = sqrt(det(J J^T))`` of the position Jacobian and ``dw/dq`` (N,) (0 where ``w = 0``)."""
    n = q.shape[0]
    cx = np.empty(n)
    sy = np.empty(n)
    th = 0.0
    for i in range(n):
        th += q[i]
        cx[i] = lengths[i] * math.cos(th)
        sy[i] = lengths[i] * math.sin(th)
    C = np.empty(n)  # suffix sums: C[j] = sum_{i >= j} l_i cos(theta_i)
    S = np.empty(n)
    ax = 0.0
    ay = 0.0
    for i in range(n - 1, -1, -1):
        ax += cx[i]
        ay += sy[i]
        C[i] = ax
        S[i] = ay
    # J[:, j] = (-S[j], C[j]); A = J J^T
    a = 0.0
    b = 0.0
    d = 0.0
    for j in range(n):
        a += S[j] * S[j]
        b -= S[j] * C[j]
        d += C[j] * C[j]
    det = a * d - b * b
    grad = np.zeros(n)
    if det <= 0.0:
        return 0.0, grad
    w = math.sqrt(det)
    # dA/dq_k = H_k J^T + J H_k^T with H_k[:, j] = -(C[m], S[m]), m = max(j, k)
    for k in range(n):
        da = 0.0
        db = 0.0
        dd = 0.0
        for j in range(n):
            mj = j if j > k else k
            hx = -C[mj]
            hy = -S[mj]
            jx = -S[j]
            jy = C[j]
            da += 2.0 * hx * jx
            db += hx * jy + hy * jx
            dd += 2.0 * hy * jy
        ddet = da * d + a * dd - 2.0 * b * db
        grad[k] = ddet / (2.0 * w)
    return w, grad


@njit(cache=True)
def limit_barrier_grad(q, qmin, qmax):  # pragma: no cover - compiled
    """Gradient of ``H = sum_i (qmax - qmin)^2 / (4 (qmax - q)(q - qmin))`` over joints with finite limits."""
    n = q.shape[0]
    g = np.zeros(n)
    for i in range(n):
        lo = qmin[i]
        hi = qmax[i]
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            continue
        u = hi - q[i]
        v = q[i] - lo
        g[i] = (hi - lo) ** 2 * (2.0 * q[i] - hi - lo) / (4.0 * u * u * v * v)
    return g
