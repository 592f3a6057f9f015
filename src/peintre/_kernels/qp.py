"""A dense QP solver for the small problems of a control tick (internal; used by :mod:`.cascade`).

:func:`qp_gi` is a Goldfarb-Idnani dual active-set method (the algorithm of quadprog: Goldfarb and Idnani
1983, "A numerically stable dual method for solving strictly convex quadratic programs"), written for N + m_k
variables and a few tens of rows, with the small dense linear algebra it and the cascade need.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from .linalg import svd_small

__all__ = ["CascadeStatus", "qp_gi", "VIOL_TOL", "DEP_TOL"]

#: A row counts as violated by the QP's iterate beyond this, relative to ``|bound| + sum |g_j x_j|`` (the
#: size of the terms of the row's value: no absolute part, so that a scaled problem decides alike).
VIOL_TOL = 1e-14
#: A new row is linearly dependent on the active rows when the part of ``J' n`` outside them is below this
#: (relative to ``|J' n|``).
DEP_TOL = 1e-13


class CascadeStatus(IntEnum):
    """How a compiled solve ended."""

    SOLVED = 0
    INFEASIBLE = 1   #: a QP's hard rows have no solution
    NOT_CONVEX = 2   #: a QP's Hessian is not positive definite (Cholesky failed)
    MAX_ITER = 3     #: the active-set iterations did not end (cycling on round-off)


_SOLVED = int(CascadeStatus.SOLVED)
_INFEASIBLE = int(CascadeStatus.INFEASIBLE)
_NOT_CONVEX = int(CascadeStatus.NOT_CONVEX)
_MAX_ITER = int(CascadeStatus.MAX_ITER)


# -- small dense linear algebra ----------------------------------------------------------------------------
@njit(cache=True)
def _mm(A, B):  # pragma: no cover - compiled
    m, k = A.shape
    n = B.shape[1]
    out = np.zeros((m, n))
    for i in range(m):
        for j in range(k):
            a = A[i, j]
            if a != 0.0:
                for c in range(n):
                    out[i, c] += a * B[j, c]
    return out


# _mv (A x) and _mtv (A' x) are alike in shape only: two loops over A in the two orders.
@njit(cache=True)
def _mv(A, x):  # pragma: no cover - compiled
    m, k = A.shape
    out = np.zeros(m)
    for i in range(m):
        s = 0.0
        for j in range(k):
            s += A[i, j] * x[j]
        out[i] = s
    return out


@njit(cache=True)
def _mtv(A, x):  # pragma: no cover - compiled
    """``A' x``."""
    m, k = A.shape
    out = np.zeros(k)
    for i in range(m):
        xi = x[i]
        for j in range(k):
            out[j] += A[i, j] * xi
    return out


@njit(cache=True)
def _lin(a, alpha, b):  # pragma: no cover - compiled
    """``a + alpha b`` (a new vector; loops, not array expressions: they cost compile time)."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = a[i] + alpha * b[i]
    return out


@njit(cache=True)
def _cat(a, b):  # pragma: no cover - compiled
    out = np.empty(a.shape[0] + b.shape[0])
    for i in range(a.shape[0]):
        out[i] = a[i]
    for i in range(b.shape[0]):
        out[a.shape[0] + i] = b[i]
    return out


@njit(cache=True)
def _rows(A, B):  # pragma: no cover - compiled
    """``A`` over ``B`` (same number of columns)."""
    out = np.empty((A.shape[0] + B.shape[0], A.shape[1]))
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i, j] = A[i, j]
    for i in range(B.shape[0]):
        for j in range(A.shape[1]):
            out[A.shape[0] + i, j] = B[i, j]
    return out


@njit(cache=True)
def _norm(x):  # pragma: no cover - compiled
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return math.sqrt(s)


@njit(cache=True)
def _svd(A):  # pragma: no cover - compiled
    """Thin SVD ``A = U diag(s) V'`` (one-sided Jacobi, :func:`~peintre._kernels.linalg.svd_small`)."""
    m, p = A.shape
    if m == 0 or p == 0:
        return np.zeros((m, 0)), np.zeros(0), np.zeros((p, 0))
    return svd_small(A)


@njit(cache=True)
def _pinv_solve(U, s, V, r, rtol):  # pragma: no cover - compiled
    """``A^+ r`` from the thin SVD ``A = U diag(s) V'``, the singular values below ``rtol * s_max`` cut off."""
    m, p = U.shape[0], V.shape[0]
    y = np.zeros(p)
    if s.shape[0] == 0:
        return y
    tol = rtol * s[0]
    for k in range(s.shape[0]):
        if s[k] > tol:
            c = 0.0
            for i in range(m):
                c += U[i, k] * r[i]
            c /= s[k]
            for j in range(p):
                y[j] += c * V[j, k]
    return y


@njit(cache=True)
def _complement(V, r):  # pragma: no cover - compiled
    """An orthonormal basis (p, p - r) of the complement of the first r (orthonormal) columns of ``V``
    (Householder QR of those columns: the last p - r columns of Q)."""
    p = V.shape[0]
    W = np.empty((p, r))
    for i in range(p):
        for j in range(r):
            W[i, j] = V[i, j]
    Q = np.eye(p)
    v = np.empty(p)
    for j in range(r):
        nx = 0.0
        for i in range(j, p):
            nx += W[i, j] * W[i, j]
        nx = math.sqrt(nx)
        alpha = -nx if W[j, j] >= 0.0 else nx
        vv = 0.0
        for i in range(j, p):
            v[i] = W[i, j]
        v[j] -= alpha
        for i in range(j, p):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        for c in range(j, r):
            t = 0.0
            for i in range(j, p):
                t += v[i] * W[i, c]
            t *= 2.0 / vv
            for i in range(j, p):
                W[i, c] -= t * v[i]
        for row in range(p):
            t = 0.0
            for i in range(j, p):
                t += Q[row, i] * v[i]
            t *= 2.0 / vv
            for i in range(j, p):
                Q[row, i] -= t * v[i]
    out = np.empty((p, p - r))
    for i in range(p):
        for j in range(p - r):
            out[i, j] = Q[i, r + j]
    return out


@njit(cache=True)
def _inv_chol_t(H, J):  # pragma: no cover - compiled
    """``J = L^{-T}`` with ``H = L L^T``; False if ``H`` is not positive definite."""
    n = H.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not (s > 0.0):
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
    for i in range(n):
        for j in range(n):
            J[i, j] = 0.0
    for c in range(n):  # column c of L^{-1} is row c of J
        for i in range(c, n):
            t = 1.0 if i == c else 0.0
            for k in range(c, i):
                t -= L[i, k] * J[c, k]
            J[c, i] = t / L[i, i]
    return True


# -- the Goldfarb-Idnani dual active-set QP --------------------------------------------------------------
@njit(cache=True)
def _row_value(G, i, sign, x):  # pragma: no cover - compiled
    s = 0.0
    a = 0.0
    for j in range(x.shape[0]):
        t = G[i, j] * x[j]
        s += t
        a += abs(t)
    return sign * s, a


@njit(cache=True)
def _add_row(J, R, d, q):  # pragma: no cover - compiled
    """Rotate ``J`` so that ``d = J' n`` has zeros below entry q; the new column q of R is ``d[:q+1]``."""
    n = J.shape[0]
    for j in range(n - 1, q, -1):
        if d[j] == 0.0:
            continue
        h = math.hypot(d[j - 1], d[j])
        c, s = d[j - 1] / h, d[j] / h
        d[j - 1], d[j] = h, 0.0
        for i in range(n):
            a, b = J[i, j - 1], J[i, j]
            J[i, j - 1] = c * a + s * b
            J[i, j] = -s * a + c * b
    for i in range(q + 1):
        R[i, q] = d[i]


@njit(cache=True)
def _drop_row(J, R, act, u, q, k):  # pragma: no cover - compiled
    """Remove active row k of q; restore R upper triangular by rotations (applied to J's columns too)."""
    n = J.shape[0]
    for j in range(k, q - 1):
        act[j] = act[j + 1]
        u[j] = u[j + 1]
        for i in range(j + 2):
            R[i, j] = R[i, j + 1]
    for i in range(n):
        R[i, q - 1] = 0.0
    for j in range(k, q - 1):
        a, b = R[j, j], R[j + 1, j]
        if b == 0.0:
            continue
        h = math.hypot(a, b)
        c, s = a / h, b / h
        for col in range(j, q - 1):
            a2, b2 = R[j, col], R[j + 1, col]
            R[j, col] = c * a2 + s * b2
            R[j + 1, col] = -s * a2 + c * b2
        R[j + 1, j] = 0.0
        for i in range(n):
            a3, b3 = J[i, j], J[i, j + 1]
            J[i, j] = c * a3 + s * b3
            J[i, j + 1] = -s * a3 + c * b3
    return q - 1


@njit(cache=True)
def _most_violated(G, lo, up, x, is_act):  # pragma: no cover - compiled
    """The inactive row (index ``i`` for ``G_i x >= lo_i``, ``m + i`` for ``-G_i x >= -up_i``) violated most."""
    m = G.shape[0]
    best, p = 0.0, -1
    for i in range(m):
        if math.isfinite(lo[i]) and not is_act[i]:
            v, a = _row_value(G, i, 1.0, x)
            s = v - lo[i]
            if s < -VIOL_TOL * (abs(lo[i]) + a) and s < best:
                best, p = s, i
        if math.isfinite(up[i]) and not is_act[m + i]:
            v, a = _row_value(G, i, -1.0, x)
            s = v + up[i]
            if s < -VIOL_TOL * (abs(up[i]) + a) and s < best:
                best, p = s, m + i
    return p


@njit(cache=True)
def qp_gi(H, f, G, lo, up, x, act_out, u_out):  # pragma: no cover - compiled
    """``x = argmin 1/2 x'Hx + f'x`` subject to ``lo <= G x <= up`` (H positive definite; +-inf: no bound).

    Goldfarb-Idnani: start from the unconstrained minimum, add the most violated row, step in the primal
    and the dual spaces, drop rows whose multiplier would turn negative. ``J = L^{-T} Q`` and the upper
    triangular ``R`` (``J' N = [R; 0]`` for the active normals ``N``) are updated by Givens rotations.
    Writes the final active set into ``act_out[:q]`` (``i`` for the lower bound of row i, ``m + i`` for its
    upper bound) and its multipliers (>= 0) into ``u_out[:q]`` (both of length >= n + 1).
    Returns ``(status, q)``: a :class:`CascadeStatus` and the size of the active set.
    """
    n = H.shape[0]
    m = G.shape[0]
    J = np.empty((n, n))
    if not _inv_chol_t(H, J):
        return _NOT_CONVEX, 0
    t = _mtv(J, f)
    xu = _mv(J, t)
    for i in range(n):
        x[i] = -xu[i]
    R = np.zeros((n, n))
    act = np.zeros(n + 1, dtype=np.int64)
    u = np.zeros(n + 1)
    is_act = np.zeros(2 * m, dtype=np.bool_)
    nv = np.empty(n)
    d = np.empty(n)
    z = np.empty(n)
    r = np.empty(n)
    q = 0
    it_max = 10 * (n + 2 * m) + 50
    it = 0
    while True:
        p = _most_violated(G, lo, up, x, is_act)
        if p < 0:
            for j in range(q):
                act_out[j], u_out[j] = act[j], u[j]
            return _SOLVED, q
        sign = 1.0 if p < m else -1.0
        row = p if p < m else p - m
        bp = lo[row] if p < m else -up[row]
        for j in range(n):
            nv[j] = sign * G[row, j]
        uplus = 0.0
        while True:
            it += 1
            if it > it_max:
                return _MAX_ITER, 0
            for j in range(n):  # d = J' n
                s = 0.0
                for i in range(n):
                    s += J[i, j] * nv[i]
                d[j] = s
            d2 = 0.0
            dall = 0.0
            for j in range(n):
                dall += d[j] * d[j]
                if j >= q:
                    d2 += d[j] * d[j]
            for i in range(n):  # z = J2 d2 (primal direction)
                s = 0.0
                for j in range(q, n):
                    s += J[i, j] * d[j]
                z[i] = s
            for j in range(q - 1, -1, -1):  # r = R^{-1} d1 (dual direction)
                s = d[j]
                for c in range(j + 1, q):
                    s -= R[j, c] * r[c]
                r[j] = s / R[j, j]
            t1, k = math.inf, -1
            for j in range(q):
                if r[j] > 0.0 and u[j] / r[j] < t1:
                    t1, k = u[j] / r[j], j
            t2 = math.inf
            if d2 > DEP_TOL * DEP_TOL * dall and d2 > 0.0:
                s = 0.0
                for i in range(n):
                    s += nv[i] * x[i]
                t2 = max(0.0, -(s - bp) / d2)
            if t1 == math.inf and t2 == math.inf:
                return _INFEASIBLE, 0
            if t2 == math.inf:  # a step in the dual space only
                for j in range(q):
                    u[j] -= t1 * r[j]
                uplus += t1
                is_act[act[k]] = False
                q = _drop_row(J, R, act, u, q, k)
                continue
            step = min(t1, t2)
            for i in range(n):
                x[i] += step * z[i]
            for j in range(q):
                u[j] -= step * r[j]
            uplus += step
            if t2 <= t1:
                _add_row(J, R, d, q)
                act[q], u[q] = p, uplus
                is_act[p] = True
                q += 1
                break
            is_act[act[k]] = False
            q = _drop_row(J, R, act, u, q, k)


