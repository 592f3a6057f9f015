"""The compiled cascade of strict hierarchies (internal; :mod:`peintre.redundancy.hierarchy` validates).

The same cascade as :func:`peintre.redundancy.hierarchy.solve_hierarchy` (same branches, same tolerances,
same SVD elimination of the equalities, same proximal iterations on singular levels), with its QPs solved
by :func:`peintre._kernels.qp.qp_gi`.

Levels are passed packed: equality rows ``A`` (mA, N), ``b`` (mA,) with offsets ``ka`` (L + 1,) and
inequality rows ``C`` (mC, N), ``lo``, ``up`` (mC,) with offsets ``kc`` (L + 1,); ``has_a`` / ``has_c``
(L,) say whether a level holds each part (a part may have zero rows).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .qp import (
    _INFEASIBLE,
    _SOLVED,
    ACTIVE_TOL,
    _cat,
    _complement,
    _lin,
    _lstsq,
    _mm,
    _mtv,
    _mv,
    _norm,
    _rows,
    _svd,
    qp_gi,
)

__all__ = ["cascade", "PROX_MU", "PROX_TOL", "PROX_MAX", "RELAX_TOL"]

#: Proximal weight relative to the level's Hessian scale, and the stopping test of the iterations.
PROX_MU = 1e-6
PROX_TOL = 1e-10
PROX_MAX = 60
#: A level's relaxed bounds are widened by this (relative to 1 + |C x|) so that rounding never makes
#: the levels below infeasible; far below the 1e-9 to which the slacks are reported.
RELAX_TOL = 1e-12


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

