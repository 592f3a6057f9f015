"""The compiled cascade of strict hierarchies (internal; :mod:`peintre.redundancy.hierarchy` validates).

The same cascade as :func:`peintre.redundancy.hierarchy.solve_hierarchy` (same branches, same tolerances,
same SVD elimination of the equalities, same proximal iterations on singular levels), with its QPs solved
by :func:`qp_gi`, a dense Goldfarb-Idnani dual active-set method (the algorithm of quadprog: Goldfarb and
Idnani 1983, "A numerically stable dual method for solving strictly convex quadratic programs"), written
for the small problems of a control tick (N + m_k variables, a few tens of rows).

Levels are passed packed: equality rows ``A`` (mA, N), ``b`` (mA,) with offsets ``ka`` (L + 1,) and
inequality rows ``C`` (mC, N), ``lo``, ``up`` (mC,) with offsets ``kc`` (L + 1,); ``has_a`` / ``has_c``
(L,) say whether a level holds each part (a part may have zero rows).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .clik import HUGE, _all_below, _task_rows
from .codes import Integrator, Status
from .dynamics import bias_k, friction_k, mass_k
from .kinematics import fk_k, jac_k, jdot_qd_k
from .linalg import svd_small

__all__ = ["CascadeStatus", "EqRows", "HQPParams", "HQPLogs", "cascade", "qp_gi", "hqp_loop", "cycles_now",
           "torque_tick", "PROX_MU", "PROX_TOL", "PROX_MAX", "ACTIVE_TOL", "RELAX_TOL"]

#: Proximal weight relative to the level's Hessian scale, and the stopping test of the iterations.
PROX_MU = 1e-6
PROX_TOL = 1e-10
PROX_MAX = 60
#: A bound within this of the solution counts as active (relative to 1 + |bound|).
ACTIVE_TOL = 1e-9
#: A level's relaxed bounds are widened by this (relative to 1 + |C x|) so that rounding never makes
#: the levels below infeasible; far below the 1e-9 to which the slacks are reported.
RELAX_TOL = 1e-12
#: A row counts as violated by the QP's iterate beyond this, relative to ``1 + |bound| + sum |g_j x_j|``.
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


#: Machine epsilon (numpy's least-squares cut-off is ``eps max(m, n) s_max``).
_EPS = 2.220446049250313e-16
_SOLVED = int(CascadeStatus.SOLVED)
_INFEASIBLE = int(CascadeStatus.INFEASIBLE)
_NOT_CONVEX = int(CascadeStatus.NOT_CONVEX)
_MAX_ITER = int(CascadeStatus.MAX_ITER)
_EULER = int(Integrator.EULER)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
_VEL_DIVERGED = int(Status.VELOCITY_DIVERGED)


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
def _lstsq(U, s, V, r):  # pragma: no cover - compiled
    """Least-norm least squares ``A^+ r`` with numpy's default cut-off ``eps max(m, n) s_max``."""
    m, p = U.shape[0], V.shape[0]
    y = np.zeros(p)
    if s.shape[0] == 0:
        return y
    tol = _EPS * max(m, p) * s[0]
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
            if s < -VIOL_TOL * (1.0 + abs(lo[i]) + a) and s < best:
                best, p = s, i
        if math.isfinite(up[i]) and not is_act[m + i]:
            v, a = _row_value(G, i, -1.0, x)
            s = v + up[i]
            if s < -VIOL_TOL * (1.0 + abs(up[i]) + a) and s < best:
                best, p = s, m + i
    return p


@njit(cache=True)
def qp_gi(H, f, G, lo, up, x):  # pragma: no cover - compiled
    """``x = argmin 1/2 x'Hx + f'x`` subject to ``lo <= G x <= up`` (H positive definite; +-inf: no bound).

    Goldfarb-Idnani: start from the unconstrained minimum, add the most violated row, step in the primal
    and the dual spaces, drop rows whose multiplier would turn negative. ``J = L^{-T} Q`` and the upper
    triangular ``R`` (``J' N = [R; 0]`` for the active normals ``N``) are updated by Givens rotations.
    Returns a :class:`CascadeStatus`.
    """
    n = H.shape[0]
    m = G.shape[0]
    J = np.empty((n, n))
    if not _inv_chol_t(H, J):
        return _NOT_CONVEX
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
            return _SOLVED
        sign = 1.0 if p < m else -1.0
        row = p if p < m else p - m
        bp = lo[row] if p < m else -up[row]
        for j in range(n):
            nv[j] = sign * G[row, j]
        uplus = 0.0
        while True:
            it += 1
            if it > it_max:
                return _MAX_ITER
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
                return _INFEASIBLE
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


@njit(cache=True)
def _qp_scaled(H, f, G, lo, up, out):  # pragma: no cover - compiled
    """:func:`qp_gi` on rows scaled to unit norm (the same feasible set, better numerics)."""
    m, n = G.shape
    Gs = np.empty((m, n))
    los = np.empty(m)
    ups = np.empty(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += G[i, j] * G[i, j]
        s = math.sqrt(s)
        if not (s > 0.0):
            s = 1.0
        for j in range(n):
            Gs[i, j] = G[i, j] / s
        los[i] = lo[i] / s
        ups[i] = up[i] / s
    return qp_gi(H, f, Gs, los, ups, out)


@njit(cache=True)
def _inside(G, lo, up, y):  # pragma: no cover - compiled
    for i in range(G.shape[0]):
        s = 0.0
        for j in range(y.shape[0]):
            s += G[i, j] * y[j]
        if not (s >= lo[i] and s <= up[i]):
            return False
    return True


@njit(cache=True)
def _finite_rows(G, lo, up):  # pragma: no cover - compiled
    """The rows with at least one finite bound."""
    keep = np.zeros(G.shape[0], dtype=np.bool_)
    for i in range(G.shape[0]):
        keep[i] = math.isfinite(lo[i]) or math.isfinite(up[i])
    m = 0
    for i in range(G.shape[0]):
        m += keep[i]
    Gk, lk, uk = np.empty((m, G.shape[1])), np.empty(m), np.empty(m)
    r = 0
    for i in range(G.shape[0]):
        if keep[i]:
            for j in range(G.shape[1]):
                Gk[r, j] = G[i, j]
            lk[r], uk[r] = lo[i], up[i]
            r += 1
    return Gk, lk, uk


@njit(cache=True)
def _reduced(Gh, hlo, hup, nh, xp, Z):  # pragma: no cover - compiled
    Gz = _mm(Gh[:nh], Z)
    shift = _mv(Gh[:nh], xp)
    return Gz, _lin(hlo[:nh], -1.0, shift), _lin(hup[:nh], -1.0, shift)


@njit(cache=True)
def _project(Gz, glo, gup, Cz, clo, cup, yc, count):  # pragma: no cover - compiled
    """An inequality-only level: the point nearest ``yc`` meeting it exactly; ``(y, ok, status)``."""
    G = _rows(Gz, Cz)
    lo = _cat(glo, clo)
    up = _cat(gup, cup)
    G, lo, up = _finite_rows(G, lo, up)
    if _inside(G, lo, up, yc):
        return yc, True, _SOLVED
    count[0] += 1
    p = yc.shape[0]
    y = np.empty(p)
    st = _qp_scaled(np.eye(p), _lin(np.zeros(p), -1.0, yc), G, lo, up, y)
    if st == _INFEASIBLE:
        return yc, False, _SOLVED
    return y, st == _SOLVED, st


@njit(cache=True)
def _level_qp(Ar, sv, rr, Gz, glo, gup, Cz, clo, cup, yc, rcond, count):  # pragma: no cover - compiled
    """``min 1/2 |Ar y - rr|^2 + 1/2 |w|^2`` s.t. the hard rows and ``clo <= Cz y - w <= cup``; ``(y, w, st)``."""
    me, p = Ar.shape
    mi = Cz.shape[0]
    nh = Gz.shape[0]
    G = np.zeros((nh + mi, p + mi))
    for i in range(nh):
        for j in range(p):
            G[i, j] = Gz[i, j]
    for i in range(mi):
        for j in range(p):
            G[nh + i, j] = Cz[i, j]
        G[nh + i, p + i] = -1.0
    lo = _cat(glo, clo)
    up = _cat(gup, cup)
    G, lo, up = _finite_rows(G, lo, up)
    AtA = _mm(Ar.T.copy(), Ar)
    full = False
    if me >= p:
        full = sv[p - 1] > rcond * max(1.0, sv[0])
    mu = 0.0
    if not full:
        big = 0.0
        for i in range(p):
            for j in range(p):
                big = max(big, abs(AtA[i, j]))
        mu = PROX_MU * max(1.0, big)
    H = np.zeros((p + mi, p + mi))
    for i in range(p):
        for j in range(p):
            H[i, j] = AtA[i, j]
        H[i, i] += mu
    for i in range(mi):
        H[p + i, p + i] = 1.0
    g0 = _mtv(Ar, rr)
    f = np.zeros(p + mi)
    z = np.zeros(p + mi)
    y = yc.copy()
    st = _SOLVED
    for _ in range(PROX_MAX):
        for j in range(p):
            f[j] = -g0[j] - mu * y[j]
        st = _qp_scaled(H, f, G, lo, up, z)
        count[0] += 1
        if st != _SOLVED:
            return y, z[p:].copy(), st
        step = 0.0
        for j in range(p):
            step += (z[j] - y[j]) ** 2
            y[j] = z[j]
        if mu == 0.0 or math.sqrt(step) <= PROX_TOL * (1.0 + _norm(y)):
            break
    return y, z[p:].copy(), st


@njit(cache=True)
def _restrict(s, V, Z, Gh, hlo, hup, nh, rcond):  # pragma: no cover - compiled
    """``Z <- Z N`` (N: the null space of ``Ar = U diag(s) V'``); drop the hard rows now constant over the
    remaining set; returns ``(Z, nh)``."""
    tol = rcond * max(1.0, s[0]) if s.shape[0] else 0.0
    rank = np.int64(0)
    for k in range(s.shape[0]):
        if s[k] > tol:
            rank += 1
    Zn = _mm(Z, _complement(V, rank))
    if nh == 0:
        return Zn, nh
    GZ = _mm(Gh[:nh], Zn)
    live = np.int64(0)
    for i in range(nh):
        if _norm(GZ[i]) > rcond * max(1.0, _norm(Gh[i])):
            if live != i:
                Gh[live] = Gh[i]
                hlo[live] = hlo[i]
                hup[live] = hup[i]
            live += 1
    return Zn, live


@njit(cache=True)
def _level(k, A, b, ka, has_a, C, clo_all, cup_all, kc, has_c, center, use_center, xp, Z, Gh, hlo, hup, nh,
           rcond, count):  # pragma: no cover - compiled
    """Level k of the cascade: updates ``xp`` in place; returns ``(Z, nh, status)``."""
    n, p = Z.shape
    if p == 0:
        return Z, nh, _SOLVED
    A_k = A[ka[k]:ka[k + 1]]
    me = A_k.shape[0]
    C_k = C[kc[k]:kc[k + 1]]
    mi = C_k.shape[0]
    Ar = _mm(A_k, Z)
    rr = _lin(b[ka[k]:ka[k + 1]], -1.0, _mv(A_k, xp))
    Gz, glo, gup = _reduced(Gh, hlo, hup, nh, xp, Z)
    U, sv, V = _svd(Ar)
    yc = _mtv(Z, _lin(center, -1.0, xp)) if use_center else np.zeros(p)
    w = np.zeros(mi)
    st = _SOLVED
    done = False
    y = yc
    if not has_c[k] and nh == 0:
        y = _lstsq(U, sv, V, rr)
        done = True
    if not done and not has_a[k]:
        ci = _mv(C_k, xp)
        y, ok, st = _project(Gz, glo, gup, _mm(C_k, Z), _lin(clo_all[kc[k]:kc[k + 1]], -1.0, ci),
                             _lin(cup_all[kc[k]:kc[k + 1]], -1.0, ci), yc, count)
        if st != _SOLVED:
            return Z, nh, st
        done = ok
    if not done and not has_c[k]:
        y = _lin(yc, 1.0, _lstsq(U, sv, V, _lin(rr, -1.0, _mv(Ar, yc))))
        done = _inside(Gz, glo, gup, y)
    if not done:
        ci = _mv(C_k, xp)
        y, w, st = _level_qp(Ar, sv, rr, Gz, glo, gup, _mm(C_k, Z), _lin(clo_all[kc[k]:kc[k + 1]], -1.0, ci),
                             _lin(cup_all[kc[k]:kc[k + 1]], -1.0, ci), yc, rcond, count)
        if st != _SOLVED:
            return Z, nh, st
    dx = _mv(Z, y)
    for j in range(n):
        xp[j] += dx[j]
    if has_c[k]:
        for i in range(mi):
            Gh[nh + i] = C_k[i]
            hlo[nh + i] = clo_all[kc[k] + i] + min(w[i], 0.0)
            hup[nh + i] = cup_all[kc[k] + i] + max(w[i], 0.0)
        nh += mi
    if me:
        Z, nh = _restrict(sv, V, Z, Gh, hlo, hup, nh, rcond)
    g = _mv(Gh[:nh], xp)
    for i in range(nh):  # keep xp inside the hard rows despite rounding: the QPs below stay feasible
        pad = RELAX_TOL * (1.0 + abs(g[i]))
        hlo[i] = min(hlo[i], g[i] - pad)
        hup[i] = max(hup[i], g[i] + pad)
    return Z, nh, _SOLVED


@njit(cache=True)
def _least_norm(xp, Z, Gh, hlo, hup, nh, count):  # pragma: no cover - compiled
    p = Z.shape[1]
    if p == 0:
        return xp.copy(), _SOLVED
    Gz, glo, gup = _reduced(Gh, hlo, hup, nh, xp, Z)
    zx = _mtv(Z, xp)
    y = _lin(np.zeros(p), -1.0, zx)
    if not _inside(Gz, glo, gup, y):
        y = np.empty(p)
        G, lo, up = _finite_rows(Gz, glo, gup)
        st = _qp_scaled(np.eye(p), zx, G, lo, up, y)
        count[0] += 1
        if st != _SOLVED:
            return xp.copy(), st
    return _lin(xp, 1.0, _mv(Z, y)), _SOLVED


@njit(cache=True)
def _report(A, b, ka, C, clo, cup, kc, x, slack, res, vio, active):  # pragma: no cover - compiled
    """Per level: residuals ``A x - b``, violations ``max(0, lo - C x, C x - up)``, slack norms, active rows."""
    L = ka.shape[0] - 1
    ra = _mv(A, x)
    rc = _mv(C, x)
    for i in range(A.shape[0]):
        res[i] = ra[i] - b[i]
    for i in range(C.shape[0]):
        c = rc[i]
        vio[i] = max(0.0, max(clo[i] - c, c - cup[i]))
        blo = clo[i] if math.isfinite(clo[i]) else 0.0
        bup = cup[i] if math.isfinite(cup[i]) else 0.0
        at_lo = abs(c - clo[i]) <= ACTIVE_TOL * (1.0 + abs(blo))
        active[i] = at_lo or abs(c - cup[i]) <= ACTIVE_TOL * (1.0 + abs(bup)) or vio[i] > 0.0
    for k in range(L):
        s = 0.0
        for i in range(ka[k], ka[k + 1]):
            s += res[i] * res[i]
        for i in range(kc[k], kc[k + 1]):
            s += vio[i] * vio[i]
        slack[k] = math.sqrt(s)


@njit(cache=True)
def cascade(A, b, ka, has_a, C, clo, cup, kc, has_c, centers, use_center, rcond, x, saved, slack, res, vio,
            active):  # pragma: no cover - compiled
    """Solve the packed hierarchy (see the module docstring); writes ``x`` (N,), ``saved`` (L, N) (each
    level's point, the next warm start), ``slack`` (L,), ``res`` (mA,), ``vio`` (mC,), ``active`` (mC,).

    Returns ``(status, qp_solves)``; ``status`` a :class:`CascadeStatus`.
    """
    n = x.shape[0]
    L = ka.shape[0] - 1
    xp = np.zeros(n)
    Z = np.eye(n)
    mc = C.shape[0]
    Gh = np.zeros((mc, n))
    hlo = np.zeros(mc)
    hup = np.zeros(mc)
    nh = np.int64(0)  # not the literal 0: numba would compile a second variant of every callee for it
    count = np.zeros(1, dtype=np.int64)
    for k in range(L):
        Z, nh, st = _level(k, A, b, ka, has_a, C, clo, cup, kc, has_c, centers[k], use_center[k], xp, Z, Gh, hlo,
                           hup, nh, rcond, count)
        if st != _SOLVED:
            return st, count[0]
        for j in range(n):
            saved[k, j] = xp[j]
    xl, st = _least_norm(xp, Z, Gh, hlo, hup, nh, count)
    for j in range(n):
        x[j] = xl[j]
    _report(A, b, ka, C, clo, cup, kc, x, slack, res, vio, active)
    return st, count[0]


# -- the whole closed-loop inverse kinematics run with a strict hierarchy ---------------------------------
class EqRows(NamedTuple):
    """The equality levels of the compiled HQP loop, in the form of the CLIK loop's task rows
    (:func:`peintre._kernels.clik._task_rows` builds them; E equality levels, H half-ticks)."""

    P: np.ndarray        #: packed arm (see :mod:`peintre._kernels`)
    kinds: np.ndarray    #: (E,) int64, :class:`~peintre._kernels.codes.TaskKind`
    jidx: np.ndarray     #: (E,) int64, the joint of a joint task
    targets: np.ndarray  #: (E,) joint target or tip orientation (rad)
    gains: np.ndarray    #: (E,) task gains K (1/s)
    starts: np.ndarray   #: (E + 1,) int64 row offsets
    rdes: np.ndarray     #: (E, H, 2) desired tip position on the half-tick grid (m)
    vdes: np.ndarray     #: (E, H, 2) desired tip velocity (m/s)


class HQPParams(NamedTuple):
    """What the compiled HQP loop simulates (L levels; mC inequality rows, on the joints)."""

    eq: EqRows           #: the equality levels
    eq_of: np.ndarray    #: (L,) int64 the level's index in ``eq``, -1 for an inequality level
    ka: np.ndarray       #: (L + 1,) int64 equality row offsets per level
    kc: np.ndarray       #: (L + 1,) int64 inequality row offsets per level
    gains: np.ndarray    #: (L,) the damper gain of an inequality level (1/s)
    bj: np.ndarray       #: (mC,) int64 the joint of each inequality row
    blo: np.ndarray      #: (mC,) damper's lower position bound (rad; -inf: none)
    bhi: np.ndarray      #: (mC,) damper's upper position bound (rad; +inf: none)
    bv: np.ndarray       #: (mC,) speed limit (rad/s, tightened; inf: none)
    elo: np.ndarray      #: (mC,) the bounds the level's error is measured from (rad)
    ehi: np.ndarray      #: (mC,)
    rcond: float
    warm: bool           #: start each solve from the previous one


class HQPLogs(NamedTuple):
    """What the loop writes at each of the K samples."""

    q: np.ndarray       #: (K, N)
    qd: np.ndarray      #: (K, N)
    diag: np.ndarray    #: (K, L, 6) per level: slack norm, sigma_min, rank, 0, cond, 0
    err: np.ndarray     #: (K, L) task error norms
    slack: np.ndarray   #: (K, L) slack norms
    cycles: np.ndarray  #: (K,) int64 processor cycles of the sample's cascade solve
    qps: np.ndarray     #: (K,) int64 QPs of the sample's solve
    tick: np.ndarray    #: (1,) int64 the step reached (for a progress display)


@intrinsic
def _cycles(typingctx):  # pragma: no cover - compiled
    """The processor's cycle counter (``llvm.readcyclecounter``); converted to seconds by the caller."""
    del typingctx

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


@njit(cache=True)
def cycles_now():  # pragma: no cover - compiled
    """The cycle counter read from compiled code (to calibrate :attr:`HQPLogs.cycles` against a clock)."""
    return _cycles()


@njit(cache=True)
def _hqp_levels(p, q, idx, x, Jee, A, b, C, lo, up, err_eq, err):  # pragma: no cover - compiled
    """Fill the packed levels at half-tick ``idx`` and configuration ``q``; task errors into ``err``."""
    n = q.shape[0]
    if p.eq.kinds.shape[0]:
        _task_rows(p.eq, q, idx, x, Jee, A, b, err_eq)
    for k in range(p.eq_of.shape[0]):
        if p.eq_of[k] >= 0:
            err[k] = err_eq[p.eq_of[k]]
            continue
        e2 = 0.0
        for i in range(p.kc[k], p.kc[k + 1]):
            j = p.bj[i]
            xj = q[j]
            for c in range(n):
                C[i, c] = 0.0
            C[i, j] = 1.0
            vm = p.bv[i]
            hi = p.gains[k] * (p.bhi[i] - xj) if math.isfinite(p.bhi[i]) else math.inf
            lw = p.gains[k] * (p.blo[i] - xj) if math.isfinite(p.blo[i]) else -math.inf
            up[i] = max(min(vm, hi), -vm)  # beyond a limit the return speed never exceeds the speed limit
            lo[i] = min(max(-vm, lw), vm)
            v = max(0.0, max(p.elo[i] - xj, xj - p.ehi[i]))
            e2 += v * v
        err[k] = math.sqrt(e2)


@njit(cache=True)
def _level_diag(p, A, slack, diag):  # pragma: no cover - compiled
    """The resolver's diagnostics per level (as :meth:`HierarchicalQP.velocity` writes them)."""
    n = A.shape[1]
    for k in range(p.eq_of.shape[0]):
        diag[k, 0] = slack[k]
        diag[k, 3] = 0.0
        diag[k, 5] = 0.0
        if p.eq_of[k] < 0:
            diag[k, 1], diag[k, 2], diag[k, 4] = math.inf, p.kc[k + 1] - p.kc[k], 1.0
            continue
        rows = A[p.ka[k]:p.ka[k + 1]]
        s = svd_small(rows)[1]
        sig = s[s.shape[0] - 1] if rows.shape[0] <= n else 0.0
        rank = 0
        for v in s:
            if v > p.rcond * max(1.0, s[0]):
                rank += 1
        diag[k, 1], diag[k, 2] = sig, rank
        diag[k, 4] = s[0] / sig if sig > 0.0 else math.inf


@njit(cache=True)
def _hqp_solve(p, q, idx, ws, log_k, logs):  # pragma: no cover - compiled
    """``qd = f(t_idx, q)``: the levels and the cascade; with ``log_k >= 0`` the sample's logs. Returns
    ``(qd, status)``."""
    x, Jee, A, b, C, lo, up, err_eq, err, has_a, has_c, centers, use, saved, slack, res, vio, act = ws
    n = q.shape[0]
    L = p.eq_of.shape[0]
    _hqp_levels(p, q, idx, x, Jee, A, b, C, lo, up, err_eq, err)
    qd = np.empty(n)
    c0 = _cycles()
    st, nqp = cascade(A, b, p.ka, has_a, C, lo, up, p.kc, has_c, centers, use, p.rcond, qd, saved, slack, res,
                      vio, act)
    c1 = _cycles()
    if p.warm:
        for k in range(L):
            use[k] = True
            for j in range(n):
                centers[k, j] = saved[k, j]
    if log_k >= 0:
        logs.cycles[log_k] = c1 - c0
        logs.qps[log_k] = nqp
        for k in range(L):
            logs.slack[log_k, k] = slack[k]
            logs.err[log_k, k] = err[k]
        _level_diag(p, A, slack, logs.diag[log_k])
    return qd, st


@njit(cache=True)
def hqp_loop(p, q0, dt, nsteps, integ, logs):  # pragma: no cover - compiled
    """Integrate ``qd = f(t, q)`` (the strict hierarchy at each evaluation) from ``q0`` over ``nsteps``.

    ``integ``: :class:`~peintre._kernels.codes.Integrator` RK4 or EULER. Returns ``(samples, status,
    cascade_status)``: ``status`` a :class:`~peintre._kernels.codes.Status`, ``cascade_status`` a
    :class:`CascadeStatus` (not SOLVED: the run stopped at that sample).
    """
    n = q0.shape[0]
    L = p.eq_of.shape[0]
    mA, mC = p.ka[L], p.kc[L]
    has_a = np.zeros(L, dtype=np.bool_)
    has_c = np.zeros(L, dtype=np.bool_)
    for k in range(L):
        has_a[k] = p.eq_of[k] >= 0
        has_c[k] = not has_a[k]
    ws = (np.empty(3), np.empty((3, n)), np.zeros((mA, n)), np.zeros(mA), np.zeros((mC, n)), np.zeros(mC),
          np.zeros(mC), np.zeros(max(1, p.eq.kinds.shape[0])), np.zeros(L), has_a, has_c, np.zeros((L, n)),
          np.zeros(L, dtype=np.bool_),
          np.zeros((L, n)), np.zeros(L), np.zeros(mA), np.zeros(mC), np.zeros(mC, dtype=np.bool_))
    q = q0.copy()
    qs = np.empty(n)
    acc = np.empty(n)
    h = dt
    # The Euler / RK4 step below repeats the CLIK loop's (_kernels/clik.py) on purpose: the right-hand side
    # here returns a solver status, which the CLIK's does not; tests/test_hierarchy.py checks the two loops
    # give the same trajectory on an equality-only hierarchy.
    for k in range(nsteps + 1):
        logs.tick[0] = k
        for j in range(n):
            logs.q[k, j] = q[j]
        k1, st = _hqp_solve(p, q, 2 * k, ws, k, logs)
        if st != _SOLVED:
            return k, _COMPLETED, st
        for j in range(n):
            logs.qd[k, j] = k1[j]
        if not _all_below(k1, HUGE):
            return k, _VEL_DIVERGED, _SOLVED
        if k == nsteps:
            break
        if integ == _EULER:
            for i in range(n):
                q[i] += h * k1[i]
        else:
            for i in range(n):
                qs[i] = q[i] + 0.5 * h * k1[i]
            k2, st = _hqp_solve(p, qs, 2 * k + 1, ws, -1, logs)
            for i in range(n):
                qs[i] = q[i] + 0.5 * h * k2[i]
                acc[i] = k1[i] + 2.0 * k2[i]
            k3, st3 = _hqp_solve(p, qs, 2 * k + 1, ws, -1, logs)
            for i in range(n):
                qs[i] = q[i] + h * k3[i]
                acc[i] += 2.0 * k3[i]
            k4, st4 = _hqp_solve(p, qs, 2 * k + 2, ws, -1, logs)
            for i in range(n):
                q[i] += (h / 6.0) * (acc[i] + k4[i])
            for s in (st, st3, st4):
                if s != _SOLVED:
                    return k + 1, _COMPLETED, s
        if not _all_below(q, HUGE):
            for j in range(n):
                logs.q[k + 1, j] = q[j]
            return k + 1, _DIVERGED, _SOLVED
    return nsteps + 1, _COMPLETED, _SOLVED



# -- one control tick of the acceleration-level hierarchy (peintre.control.HQPTaskSpace) ---------------------
@njit(cache=True)
def _qdd_bounds(q, qd, qdd_max, qd_max, q_min, q_max, h, lo, up):  # pragma: no cover - compiled
    """Bounds on ``qdd``: acceleration, ``|qd + h qdd| <= qd_max``, ``q_min <= q + h qd + h^2/2 qdd <= q_max``."""
    for i in range(q.shape[0]):
        a = max(max(-qdd_max[i], (-qd_max[i] - qd[i]) / h), 2.0 * (q_min[i] - q[i] - h * qd[i]) / h**2)
        b = min(min(qdd_max[i], (qd_max[i] - qd[i]) / h), 2.0 * (q_max[i] - q[i] - h * qd[i]) / h**2)
        lo[i] = -math.inf if math.isnan(a) else a
        up[i] = math.inf if math.isnan(b) else b


@njit(cache=True)
def torque_tick(P, q, qd, r, rd, rdd, gains, lim, margin_rel, rcond, warm, tau, slack):  # pragma: no cover
    """One tick of the torque-level hierarchy on ``qdd``; writes ``tau`` (N,) and ``slack`` (3,).

    Level 0 ``tau_min - h <= M qdd <= tau_max - h`` (tightened by ``margin_rel (1 + tau_max + |h|)``) and
    the joint bounds of :func:`_qdd_bounds`; level 1 ``J qdd = rdd + kd (rd - J qd) + kp (r - f(q)) - Jdot qd``;
    level 2 ``qdd = -k_null qd``; ``tau = M qdd + h`` with ``h = C qd + G + tau_f``. ``gains`` = (kp, kd,
    k_null, h); ``lim`` (5, N) = tau_max, qdd_max, qd_max, q_min, q_max; ``warm`` = (centers (3, N), use
    (3,), saved (3, N)) carried between ticks. Returns ``(status, qp_solves)``.
    """
    n = q.shape[0]
    kp, kd, kn, h = gains[0], gains[1], gains[2], gains[3]
    centers, use, saved = warm
    M = np.empty((n, n))
    mass_k(P, q, M)
    hb = np.empty(n)
    fr = np.empty(n)
    bias_k(P, q, qd, hb)
    friction_k(P, qd, fr)
    lo = np.empty(2 * n)
    up = np.empty(2 * n)
    _qdd_bounds(q, qd, lim[1], lim[2], lim[3], lim[4], h, lo[n:], up[n:])
    C = np.zeros((2 * n, n))
    for i in range(n):
        hb[i] += fr[i]
        margin = margin_rel * (1.0 + lim[0, i] + abs(hb[i]))
        lo[i] = -lim[0, i] + margin - hb[i]
        up[i] = lim[0, i] - margin - hb[i]
        for j in range(n):
            C[i, j] = M[i, j]
        C[n + i, i] = 1.0
    A = np.zeros((2 + n, n))
    b = np.empty(2 + n)
    x = np.empty(2)
    J = np.empty((2, n))
    jd = np.empty(2)
    fk_k(P, q, x)
    jac_k(P, q, J)
    jdot_qd_k(P, q, qd, jd)
    for a in range(2):
        jq = 0.0
        for j in range(n):
            A[a, j] = J[a, j]
            jq += J[a, j] * qd[j]
        b[a] = rdd[a] + kd * (rd[a] - jq) + kp * (r[a] - x[a]) - jd[a]
    for i in range(n):
        A[2 + i, i] = 1.0
        b[2 + i] = -kn * qd[i]
    ka = np.array([0, 0, 2, 2 + n], dtype=np.int64)
    kc = np.array([0, 2 * n, 2 * n, 2 * n], dtype=np.int64)
    has_a = np.array([False, True, True])
    has_c = np.array([True, False, False])
    qdd = np.empty(n)
    st, nqp = cascade(A, b, ka, has_a, C, lo, up, kc, has_c, centers, use, rcond, qdd, saved, slack,
                      np.empty(2 + n), np.empty(2 * n), np.zeros(2 * n, dtype=np.bool_))
    for k in range(3):
        use[k] = True
        for j in range(n):
            centers[k, j] = saved[k, j]
    for i in range(n):
        s = hb[i]
        for j in range(n):
            s += M[i, j] * qdd[j]
        tau[i] = s
    return st, nqp
