"""The compiled cascade of strict hierarchies: the one definition of the law (internal;
:mod:`peintre.redundancy.hierarchy` validates and wraps it).

Levels come packed (:class:`Packed`): equality rows ``A`` (mA, N), ``b`` (mA,) with offsets ``ka`` (L + 1,),
inequality rows ``C`` (mC, N), ``lo``, ``up`` (mC,) with offsets ``kc`` (L + 1,), ``has_a`` / ``has_c`` (L,)
(whether a level holds each part) and ``damping`` (L,) (the damped variant, in the level's units).

Every decision is relative to a level's own scale: each level is first divided by its largest row norm
``s_k``, so that a level scaled by any positive factor gives the same arithmetic up to one rounding.
Level k, on the remaining set ``x = xp + Z y`` (``Z`` orthonormal) with the hard rows of the levels above:

* the thin SVD ``A_k Z = U S V'`` gives the rank ``r`` (``sigma > rcond * max row norm``), the smallest
  singular value (the algorithmic singularity) and coordinates in which the level's objective is the
  identity: ``y = V_1 S^-1 e + V_2 t``, ``1/2 |A_k Z y - r_k|^2 = 1/2 |e - U_1' r_k|^2 + const``;
* its QP in ``(e, t, w)`` (``w``: the inequality rows' slack) has a Hessian singular only in ``t``; it is
  solved by proximal-point iterations on ``t`` alone (``+ 1/2 |t - t_j|^2``, each a positive-definite QP
  solved by :func:`~peintre._kernels.qp.qp_gi`), each followed by an exact solve on the active set the
  QP returned (the ``polish``: an equality-constrained least squares, then the KKT conditions checked:
  primal feasibility, multipliers' signs). A polish that passes ends the level exactly; otherwise the
  iterations go on, and at :data:`ACTIVE_SET_MAX` the level ends with status ``ITERATION_LIMIT``, never silently;
* the warm start of the next tick is the point of each level and the active set its polish accepted: a
  polish on the previous active set that passes answers the level with no QP at all;
* the level's inequalities then become hard rows with their bounds relaxed by ``w`` (the optimal violation
  is unique), and ``Z <- Z V_2``. The least-norm ``x`` over the final set is one more QP.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numba import njit

from .qp import _SOLVED, _cat, _complement, _lin, _mm, _mtv, _mv, _norm, _pinv_solve, _svd, qp_gi

__all__ = ["cascade", "Packed", "CascadeOut", "LevelStatus", "ACTIVE_SET_MAX", "PROX_MU", "RELAX_TOL", "ILL_BAND",
           "SLACK_RTOL", "I_RANK", "I_SIGMA_MIN", "I_SIGMA_MAX", "I_SCALE", "I_QPS", "I_DAMPING", "N_INFO"]

#: The active-set steps of a level whose QP is singular end with ITERATION_LIMIT after this many.
ACTIVE_SET_MAX = 200
#: The proximal weight on ``t`` in the level's first QP (the objective is the identity in ``e`` and ``w``):
#: small, so that its active set is usually already an optimal one; a diagonal Hessian so conditioned is
#: still factored exactly.
PROX_MU = 1e-8
#: A singular value of ``A_k Z`` within this factor of the rank cut-off makes the level ILL_POSED.
ILL_BAND = 10.0
#: A level whose slack is above this, relative to its scale at ``x``, is INFEASIBLE (it gave way).
SLACK_RTOL = 1e-9
#: After each level the hard bounds are widened to contain the point with this margin, relative to
#: ``|G_i| |x|`` (~100 times the rounding of a row's value; far below the reported 1e-9).
RELAX_TOL = 1e-13
#: The polish's tolerance on the KKT conditions (relative to the size of the gradient's terms).
KKT_TOL = 1e-9
#: A row dropped for a negative multiplier that blocks the next step within this fraction of it was dropped
#: on rounding: the point before the drop is a KKT point (no cycling on degenerate vertices).
DROP_STEP = 1e-9
#: The polish's tolerance on a row's feasibility (relative to ``|bound| + sum |g_j z_j|``).
FEAS_TOL = 1e-12

#: Columns of the per-level information ``info`` (L, N_INFO).
I_RANK, I_SIGMA_MIN, I_SIGMA_MAX, I_SCALE, I_QPS, I_DAMPING = 0, 1, 2, 3, 4, 5
N_INFO = 6


class LevelStatus(IntEnum):
    """How one level of a hierarchy ended (the worst first: a later member outranks an earlier one)."""

    SOLVED = 0           #: its optimum reached, and the level is met (slack <= SLACK_RTOL of its scale)
    INFEASIBLE = 1       #: its optimum reached, but the level cannot be met below the levels above
    ILL_POSED = 2        #: a singular value of J_k Z_{k-1} lies within ILL_BAND of the rank cut-off
    ITERATION_LIMIT = 3  #: the proximal iterations hit ACTIVE_SET_MAX: x meets the levels above, not this optimum
    FAILED = 4           #: a QP failed (Cholesky, cycling or rounding made its hard rows infeasible)
    NOT_REACHED = 5      #: a level above failed; this one was not solved


_ST_SOLVED = int(LevelStatus.SOLVED)
_ST_INFEASIBLE = int(LevelStatus.INFEASIBLE)
_ST_ILL = int(LevelStatus.ILL_POSED)
_ST_ITER = int(LevelStatus.ITERATION_LIMIT)
_ST_FAILED = int(LevelStatus.FAILED)
_ST_NOT_REACHED = int(LevelStatus.NOT_REACHED)


class Packed(NamedTuple):
    """A hierarchy as the cascade reads it (see the module docstring)."""

    A: np.ndarray
    b: np.ndarray
    ka: np.ndarray
    has_a: np.ndarray
    C: np.ndarray
    lo: np.ndarray
    up: np.ndarray
    kc: np.ndarray
    has_c: np.ndarray
    damping: np.ndarray


class CascadeOut(NamedTuple):
    """What the cascade writes (L levels, mA equality rows, mC inequality rows, N unknowns)."""

    x: np.ndarray        #: (N,) the solution
    saved: np.ndarray    #: (L, N) each level's point (the next warm start)
    slack: np.ndarray    #: (L,) slack norms, in the level's units
    res: np.ndarray      #: (mA,) ``A x - b``
    vio: np.ndarray      #: (mC,) ``max(0, lo - C x, C x - up)``
    active: np.ndarray   #: (mC,) int64: -1 at the lower bound, +1 at the upper bound, 0 free (the solver's)
    mult: np.ndarray     #: (mC,) multipliers of each row in its own level's QP (level's objective units)
    info: np.ndarray     #: (L, N_INFO) rank, sigma_min, sigma_max of A_k Z, scale s_k, QPs, damping
    status: np.ndarray   #: (L,) int64 LevelStatus
    warm_act: np.ndarray  #: (L, mC) int64 the active set each level's QP accepted (the next warm start)


class _Hard(NamedTuple):
    """The hard rows carried down the cascade (normalised by their level's scale)."""

    G: np.ndarray    #: (mC, N)
    lo: np.ndarray   #: (mC,)
    up: np.ndarray   #: (mC,)
    gid: np.ndarray  #: (mC,) int64 the row's index in the packed C


@njit(cache=True)
def _qp(H, f, G, lo, up, z, act, u):  # pragma: no cover - compiled
    """:func:`qp_gi` on rows scaled to unit norm; the multipliers ``u[:q]`` are returned for the rows as given."""
    m, n = G.shape
    Gs = np.empty((m, n))
    los = np.empty(m)
    ups = np.empty(m)
    nrm = np.empty(m)
    for i in range(m):
        s = _norm(G[i])
        if not (s > 0.0):
            s = 1.0
        nrm[i] = s
        for j in range(n):
            Gs[i, j] = G[i, j] / s
        los[i] = lo[i] / s
        ups[i] = up[i] / s
    st, q = qp_gi(H, f, Gs, los, ups, z, act, u)
    for j in range(q):
        a = act[j]
        u[j] /= nrm[a if a < m else a - m]
    return st, q


@njit(cache=True)
def _system(Gz, glo, gup, Cz, clo, cup, T, with_w):  # pragma: no cover - compiled
    """The rows of a QP in ``z = (T^-1 y, w)``: hard rows ``Gz T``, level rows ``Cz T - w`` (``with_w``) or
    ``Cz T``; only rows with a finite bound. Returns ``G, lo, up, src`` (``src``: the row's index among the
    hard rows then the level's rows)."""
    nh, mi = Gz.shape[0], Cz.shape[0]
    nz = T.shape[1] + (mi if with_w else 0)
    GT = _mm(Gz, T)
    CT = _mm(Cz, T)
    lo_all = _cat(glo, clo)
    up_all = _cat(gup, cup)
    m = 0
    for i in range(nh + mi):
        if math.isfinite(lo_all[i]) or math.isfinite(up_all[i]):
            m += 1
    G = np.zeros((m, nz))
    lo = np.empty(m)
    up = np.empty(m)
    src = np.empty(m, dtype=np.int64)
    r = 0
    for i in range(nh + mi):
        if not (math.isfinite(lo_all[i]) or math.isfinite(up_all[i])):
            continue
        for j in range(T.shape[1]):
            G[r, j] = GT[i, j] if i < nh else CT[i - nh, j]
        if with_w and i >= nh:
            G[r, T.shape[1] + i - nh] = -1.0
        lo[r], up[r], src[r] = lo_all[i], up_all[i], i
        r += 1
    return G, lo, up, src


@njit(cache=True)
def _feasible(G, lo, up, z, tol):  # pragma: no cover - compiled
    """Every row within ``tol`` (relative to ``|bound| + sum |g_j z_j|``) of its bounds."""
    for i in range(G.shape[0]):
        s, a = 0.0, 0.0
        for j in range(z.shape[0]):
            t = G[i, j] * z[j]
            s += t
            a += abs(t)
        if math.isfinite(lo[i]) and s < lo[i] - tol * (abs(lo[i]) + a):
            return False
        if math.isfinite(up[i]) and s > up[i] + tol * (abs(up[i]) + a):
            return False
    return True


@njit(cache=True)
def _eqp(G, lo, up, act, q, D, d):  # pragma: no cover - compiled
    """``min 1/2 |D z - d|^2`` (D diagonal) with the rows ``act[:q]`` (codes of :func:`qp_gi`) at their bounds,
    solved exactly by the null-space method on SVDs (least-norm where the objective is flat; dependent rows
    allowed). Returns ``(z, lam, scale)``: the minimiser, the multipliers (>= 0 at an optimum) and the size of
    the gradient's terms (what the KKT tolerances are relative to)."""
    m, nz = G.shape
    Ga = np.empty((q, nz))
    ba = np.empty(q)
    for j in range(q):
        a = act[j]
        row, sg = (a, 1.0) if a < m else (a - m, -1.0)
        for c in range(nz):
            Ga[j, c] = sg * G[row, c]
        ba[j] = lo[row] if a < m else -up[row]
    z0 = np.zeros(nz)
    N = np.eye(nz)
    Ug, sg_, Vg = _svd(Ga)
    rg = 0
    for j in range(sg_.shape[0]):
        if sg_[j] > 1e-12 * sg_[0]:
            rg += 1
    if q:
        z0 = _pinv_solve(Ug, sg_, Vg, ba, 1e-12)
        N = _complement(Vg, rg)
    M = np.empty((nz, N.shape[1]))
    rhs = np.empty(nz)
    for i in range(nz):
        rhs[i] = d[i] - D[i] * z0[i]
        for j in range(N.shape[1]):
            M[i, j] = D[i] * N[i, j]
    sv = np.zeros(N.shape[1])
    if N.shape[1]:
        Um, sm, Vm = _svd(M)
        sv = _pinv_solve(Um, sm, Vm, rhs, 1e-14)
    z = _lin(z0, 1.0, _mv(N, sv))
    g = np.empty(nz)
    scale = 0.0
    for i in range(nz):
        g[i] = D[i] * (D[i] * z[i] - d[i])
        scale += abs(D[i] * d[i]) + abs(D[i] * D[i] * z[i])
    lam = np.zeros(q)
    if q:
        proj = _mtv(Vg, g)  # lam = Ug S^-1 Vg' g: the least-squares solution of Ga' lam = g
        for j in range(q):
            c = 0.0
            for i in range(rg):
                c += Ug[j, i] * proj[i] / sg_[i]
            lam[j] = c
    return z, lam, scale


@njit(cache=True)
def _most_negative(G, act, q, D, d, z, lam):  # pragma: no cover - compiled
    """The active row whose multiplier is significantly negative (its index in ``act[:q]``, -1 if none).

    Significance is judged where the objective is isotropic (coordinates ``D_i z_i``): a row's multiplier is
    weighed by the row's norm there, ``rho_j = |(a_ji / D_i)_{D_i > 0}|``, against the size of the objective's
    terms. In the plain coordinates a direction of small weight ``D_i`` (a small singular value of the level)
    makes the multiplier of a row that holds its residual away from zero tiny, however large that residual.
    """
    m, nz = G.shape
    size = 0.0
    for i in range(nz):
        size += abs(d[i]) + abs(D[i] * z[i])
    worst, j = -KKT_TOL * size, -1
    for k in range(q):
        a = act[k]
        row = a if a < m else a - m
        rho = 0.0
        for i in range(nz):
            if D[i] > 0.0:
                rho += (G[row, i] / D[i]) ** 2
        v = lam[k] * math.sqrt(rho)
        if v < worst:
            worst, j = v, k
    return j


@njit(cache=True)
def _kkt(G, lo, up, act, q, D, d, z, lam):  # pragma: no cover - compiled
    """:func:`_eqp` on ``act[:q]``; True, with ``z`` and ``lam[:q]`` written, when its minimiser satisfies the
    KKT conditions of the whole QP (every row feasible, no significantly negative multiplier; stationarity
    holds by construction of the null-space solve)."""
    zn, ln, scale = _eqp(G, lo, up, act, q, D, d)
    if not _feasible(G, lo, up, zn, FEAS_TOL) or _most_negative(G, act, q, D, d, zn, ln) >= 0:
        return False
    for i in range(zn.shape[0]):
        z[i] = zn[i]
    for j in range(q):
        lam[j] = ln[j]
    return True


@njit(cache=True)
def _ratio(G, lo, up, z, p, act, q):  # pragma: no cover - compiled
    """The longest step ``alpha <= 1`` along ``p`` that keeps the rows not in ``act[:q]`` feasible, and the code
    of the row that blocks it (-1: none)."""
    m = G.shape[0]
    inw = np.zeros(2 * m, dtype=np.bool_)
    for j in range(q):
        inw[act[j]] = True
    alpha, blk = 1.0, -1
    for i in range(m):
        gz, gp = 0.0, 0.0
        for c in range(z.shape[0]):
            gz += G[i, c] * z[c]
            gp += G[i, c] * p[c]
        if gp < 0.0 and math.isfinite(lo[i]) and not inw[i] and not inw[m + i]:
            a = max(0.0, (lo[i] - gz) / gp)
            if a < alpha:
                alpha, blk = a, i
        elif gp > 0.0 and math.isfinite(up[i]) and not inw[m + i] and not inw[i]:
            a = max(0.0, (up[i] - gz) / gp)
            if a < alpha:
                alpha, blk = a, m + i
    return alpha, blk


@njit(cache=True)
def _active_set(G, lo, up, act, q, D, d, z, lam, count):  # pragma: no cover - compiled
    """A primal active-set method from a feasible ``z`` whose rows ``act[:q]`` are at their bounds: step to the
    minimiser on the active rows (:func:`_eqp`) until a row blocks (it joins), drop a row whose multiplier is
    negative, stop at a KKT point. Exact on a singular objective (the steps are least-norm). Returns
    ``(q, converged)`` (not converged after ACTIVE_SET_MAX steps)."""
    dropped = -1
    keep_act = act.copy()
    keep_lam = lam.copy()
    keep_q = q
    for _ in range(ACTIVE_SET_MAX):
        count[1] += 1
        zc, ln, _ = _eqp(G, lo, up, act, q, D, d)
        p = _lin(zc, -1.0, z)
        alpha, blk = _ratio(G, lo, up, z, p, act, q)
        if blk >= 0 and blk == dropped and alpha <= DROP_STEP:
            # the row just dropped blocks at once (a step of 1e-9 of the way or less): its negative multiplier
            # was rounding, and the point was a KKT point
            for i in range(keep_q):
                act[i], lam[i] = keep_act[i], keep_lam[i]
            return keep_q, True
        for i in range(z.shape[0]):
            z[i] += alpha * p[i]
        if blk >= 0 and alpha < 1.0:
            act[q] = blk
            q += 1
            dropped = -1
            continue
        j = _most_negative(G, act, q, D, d, z, ln)
        if j < 0:
            for i in range(q):
                lam[i] = ln[i]
            return q, True
        for i in range(q):
            keep_act[i], keep_lam[i] = act[i], ln[i]
        keep_q, dropped = q, act[j]
        for i in range(j, q - 1):
            act[i] = act[i + 1]
        q -= 1
    return q, False


@njit(cache=True)
def _codes_from(warm_row, src, gids, lo, up):  # pragma: no cover - compiled
    """The active set (codes of :func:`qp_gi`) that ``warm_row`` (per packed row: -1 lower, +1 upper) names
    among a QP's rows (``src`` into ``gids``)."""
    m = src.shape[0]
    act = np.empty(m + 1, dtype=np.int64)
    q = 0
    for r in range(m):
        w = warm_row[gids[src[r]]]
        if w < 0 and math.isfinite(lo[r]):
            act[q] = r
            q += 1
        elif w > 0 and math.isfinite(up[r]):
            act[q] = m + r
            q += 1
    return act, q


@njit(cache=True)
def _note_active(act, q, m, src, gids, lam, scale, out, k, nh, own):  # pragma: no cover - compiled
    """Write a QP's active set into ``out.active`` (its rows), ``out.warm_act[k]`` and, for the level's own
    rows (``src >= nh``) when ``own``, the multipliers (``lam`` times the level's scale ``scale``)."""
    for r in range(src.shape[0]):
        g = gids[src[r]]
        out.active[g] = 0
        out.warm_act[k, g] = 0
        if own and src[r] >= nh:
            out.mult[g] = 0.0
    for j in range(q):
        a = act[j]
        r, sg = (a, -1) if a < m else (a - m, 1)
        g = gids[src[r]]
        out.active[g] = sg
        out.warm_act[k, g] = sg
        if own and src[r] >= nh:
            out.mult[g] = -sg * lam[j] * scale


@njit(cache=True)
def _ls_range(U, s, V, r, rr, lam2, p):  # pragma: no cover - compiled
    """``sum_{i<r} V_i sigma_i / (sigma_i^2 + lam2) U_i' rr`` (the damped least squares of the range part)."""
    y = np.zeros(p)
    for i in range(r):
        c = 0.0
        for a in range(U.shape[0]):
            c += U[a, i] * rr[a]
        c *= s[i] / (s[i] * s[i] + lam2)
        for j in range(p):
            y[j] += c * V[j, i]
    return y


@njit(cache=True)
def _null_part(V2, yc):  # pragma: no cover - compiled
    return _mv(V2, _mtv(V2, yc))


@njit(cache=True)
def _level_qp(e_hat, h_e, T, V2, Gz, glo, gup, Cz, clo, cup, yc, gids, nh, k, scale, out, use_warm, count):
    # pragma: no cover - compiled
    """The level's QP in ``z = (u, t, w)`` (see the module docstring): ``1/2 u' diag(h_e) u - e_hat' u
    + 1/2 |w|^2``, ``y = T (u, t)``; returns ``(z, status)``."""
    r = e_hat.shape[0]
    p = T.shape[0]
    nt = p - r
    mi = Cz.shape[0]
    G, lo, up, src = _system(Gz, glo, gup, Cz, clo, cup, T, True)
    m = G.shape[0]
    nz = p + mi
    D = np.zeros(nz)
    d = np.zeros(nz)
    H = np.zeros((nz, nz))
    f = np.zeros(nz)
    for i in range(r):
        D[i] = math.sqrt(h_e[i])
        d[i] = e_hat[i] / D[i]
        H[i, i] = h_e[i]
        f[i] = -e_hat[i]
    for i in range(nt):
        H[r + i, r + i] = PROX_MU
    for i in range(mi):
        D[p + i] = 1.0
        H[p + i, p + i] = 1.0
    z = np.zeros(nz)
    lam = np.zeros(nz + 2 * m + 1)
    t_j = _mtv(V2, yc)
    if use_warm:
        act, q = _codes_from(out.warm_act[k], src, gids, lo, up)
        if q <= nz and _kkt(G, lo, up, act, q, D, d, z, lam):
            _note_active(act, q, m, src, gids, lam, scale, out, k, nh, True)
            return z, _ST_SOLVED
    act = np.empty(nz + 2 * m + 1, dtype=np.int64)
    for i in range(nt):
        f[r + i] = -PROX_MU * t_j[i]
    st, q = _qp(H, f, G, lo, up, z, act, lam)
    count[0] += 1
    if st != _SOLVED:
        return z, _ST_FAILED
    if nt == 0:  # strictly convex: the QP's answer is exact
        _note_active(act, q, m, src, gids, lam, scale, out, k, nh, True)
        return z, _ST_SOLVED
    # the small proximal term on t made it strictly convex; from its feasible point and active set, the
    # active-set steps reach the exact minimiser of the singular QP
    q, ok = _active_set(G, lo, up, act, q, D, d, z, lam, count)
    _note_active(act, q, m, src, gids, lam, scale, out, k, nh, True)
    return z, _ST_SOLVED if ok else _ST_ITER


@njit(cache=True)
def _nearest(Gz, glo, gup, Cz, clo, cup, yc, gids, nh, k, out, count):  # pragma: no cover - compiled
    """An inequality-only level: the point nearest ``yc`` meeting it exactly (one strictly convex QP, exact);
    ``(y, met, status)``."""
    p = yc.shape[0]
    G, lo, up, src = _system(Gz, glo, gup, Cz, clo, cup, np.eye(p), False)
    if _feasible(G, lo, up, yc, 0.0):
        return yc, True, _ST_SOLVED
    y = np.empty(p)
    act = np.empty(p + 1, dtype=np.int64)
    u = np.empty(p + 1)
    st, q = _qp(np.eye(p), _lin(np.zeros(p), -1.0, yc), G, lo, up, y, act, u)
    count[0] += 1
    if st == 1:  # INFEASIBLE: the level cannot be met; its own QP minimises the violation
        return yc, False, _ST_SOLVED
    if st != _SOLVED:
        return yc, False, _ST_FAILED
    _note_active(act, q, G.shape[0], src, gids, u, 0.0, out, k, nh, True)
    return y, True, _ST_SOLVED


@njit(cache=True)
def _safe_norm(x):  # pragma: no cover - compiled
    """``|x|`` without overflow or underflow (scaled by the largest entry first)."""
    big = 0.0
    for v in x:
        big = max(big, abs(v))
    if big == 0.0 or not math.isfinite(big):
        return big
    s = 0.0
    for v in x:
        s += (v / big) ** 2
    return big * math.sqrt(s)


@njit(cache=True)
def _normalised(P, k):  # pragma: no cover - compiled
    """Level k divided by its largest row norm ``s``: ``(s, A, b, C, lo, up)``."""
    s = 0.0
    for i in range(P.ka[k], P.ka[k + 1]):
        s = max(s, _safe_norm(P.A[i]))
    for i in range(P.kc[k], P.kc[k + 1]):
        s = max(s, _safe_norm(P.C[i]))
    if not (s > 0.0):
        s = 1.0
    a0, a1, c0, c1 = P.ka[k], P.ka[k + 1], P.kc[k], P.kc[k + 1]
    return s, P.A[a0:a1] / s, P.b[a0:a1] / s, P.C[c0:c1] / s, P.lo[c0:c1] / s, P.up[c0:c1] / s


@njit(cache=True)
def _rank(s, tol, info_k, ill):  # pragma: no cover - compiled
    """The rank at cut-off ``tol``; True in ``ill[0]`` when a singular value lies within ILL_BAND of it."""
    r = 0
    for v in s:
        if v > tol:
            r += 1
        if tol / ILL_BAND < v <= tol * ILL_BAND:
            ill[0] = True
    info_k[I_RANK] = r
    return r


@njit(cache=True)
def _level(P, k, center, use_center, xp, Z, hard, nh, rcond, out, use_warm, count):  # pragma: no cover
    """Level k of the cascade: updates ``xp`` and the hard rows in place; returns ``(Z, nh, status)``."""
    n, p = Z.shape
    sk, An, bn, Cn, lon, upn = _normalised(P, k)
    lam2 = (P.damping[k] / sk) ** 2
    info = out.info[k]
    info[I_SCALE], info[I_DAMPING] = sk, P.damping[k]
    info[I_SIGMA_MIN] = info[I_SIGMA_MAX] = math.inf  # no equalities: no singular value (neutral for a min)
    me, mi = An.shape[0], Cn.shape[0]
    if p == 0:
        if me:
            info[I_SIGMA_MIN] = info[I_SIGMA_MAX] = 0.0
        return Z, nh, _ST_SOLVED
    Ar = _mm(An, Z)
    rr = _lin(bn, -1.0, _mv(An, xp))
    U, s, V = _svd(Ar)
    ill = np.zeros(1, dtype=np.bool_)
    big = 0.0
    for i in range(me):
        big = max(big, _norm(An[i]))
    r = _rank(s, rcond * big, info, ill) if me else 0
    if me:
        info[I_SIGMA_MIN] = s[s.shape[0] - 1] * sk
        info[I_SIGMA_MAX] = s[0] * sk
    V2 = _complement(V, r) if me else np.eye(p)
    Gz = _mm(hard.G[:nh], Z)
    shift = _mv(hard.G[:nh], xp)
    glo, gup = _lin(hard.lo[:nh], -1.0, shift), _lin(hard.up[:nh], -1.0, shift)
    ci = _mv(Cn, xp)
    Cz, clo, cup = _mm(Cn, Z), _lin(lon, -1.0, ci), _lin(upn, -1.0, ci)
    yc = _mtv(Z, _lin(center, -1.0, xp)) if use_center else np.zeros(p)
    gids = np.empty(nh + mi, dtype=np.int64)
    for i in range(nh):
        gids[i] = hard.gid[i]
    for i in range(mi):
        gids[nh + i] = P.kc[k] + i
    c0 = count[0]
    w = np.zeros(mi)
    st = _ST_SOLVED
    done = False
    y = yc
    if not P.has_a[k]:
        y, done, st = _nearest(Gz, glo, gup, Cz, clo, cup, yc, gids, nh, k, out, count)
    elif mi == 0:
        y = _lin(_null_part(V2, yc), 1.0, _ls_range(U, s, V, r, rr, lam2, p))
        done = _feasible(Gz, glo, gup, y, 0.0)
    if st == _ST_SOLVED and not done:
        h_e = np.empty(r)
        e_hat = np.empty(r)
        T = np.empty((p, p))
        for i in range(r):
            h_e[i] = s[i] * s[i] + lam2
            c = 0.0
            for a in range(me):
                c += U[a, i] * rr[a]
            e_hat[i] = s[i] * c
            for j in range(p):
                T[j, i] = V[j, i]
        for i in range(p - r):
            for j in range(p):
                T[j, r + i] = V2[j, i]
        z, st = _level_qp(e_hat, h_e, T, V2, Gz, glo, gup, Cz, clo, cup, yc, gids, nh, k, sk, out, use_warm, count)
        y = _mv(T, z[:p])
        w = z[p:]
    if st == _ST_FAILED:
        return Z, nh, st
    if done and count[0] == c0 and _norm(y) > 0.0:  # moved with no QP: no row is active by the solver's word
        for i in range(nh + mi):
            out.active[gids[i]] = 0
    dx = _mv(Z, y)
    for j in range(n):
        xp[j] += dx[j]
    for i in range(mi):
        hard.G[nh + i] = Cn[i]
        hard.lo[nh + i] = lon[i] + min(w[i], 0.0)
        hard.up[nh + i] = upn[i] + max(w[i], 0.0)
        hard.gid[nh + i] = P.kc[k] + i
    nh += mi
    if me:
        Z, nh = _restrict(Z, V2, hard, nh, rcond)
    _pad(hard, nh, xp)
    if st == _ST_SOLVED and ill[0]:
        st = _ST_ILL
    return Z, nh, st


@njit(cache=True)
def _restrict(Z, V2, hard, nh, rcond):  # pragma: no cover - compiled
    """``Z <- Z V_2``; the hard rows now constant over the remaining set leave the QPs (their value is fixed,
    their active flag stays the one of the QP that last held them). Returns ``(Z, nh)``."""
    Zn = _mm(Z, V2)
    GZ = _mm(hard.G[:nh], Zn)
    live = np.int64(0)
    for i in range(nh):
        if _norm(GZ[i]) > rcond * _norm(hard.G[i]):
            if live != i:
                hard.G[live] = hard.G[i]
                hard.lo[live], hard.up[live], hard.gid[live] = hard.lo[i], hard.up[i], hard.gid[i]
            live += 1
    return Zn, live


@njit(cache=True)
def _pad(hard, nh, xp):  # pragma: no cover - compiled
    """Widen the hard bounds to contain ``xp`` with a margin of RELAX_TOL relative to ``|G_i| |xp|`` (the size
    of the rounding of any row's value near ``xp``): ``y = 0`` is then strictly feasible in every QP below (a
    vertex where more rows meet than the remaining freedom would otherwise leave an empty set after rounding)."""
    nx = _norm(xp)
    for i in range(nh):
        g = 0.0
        for j in range(xp.shape[0]):
            g += hard.G[i, j] * xp[j]
        pad = RELAX_TOL * _norm(hard.G[i]) * nx
        hard.lo[i] = min(hard.lo[i], g - pad)
        hard.up[i] = max(hard.up[i], g + pad)


@njit(cache=True)
def _least_norm(xp, Z, hard, nh, out, count):  # pragma: no cover - compiled
    """``x = argmin |x|`` over the final set (one strictly convex QP when hard rows remain); ``(x, status)``."""
    p = Z.shape[1]
    if p == 0:
        return xp.copy(), _ST_SOLVED
    Gz = _mm(hard.G[:nh], Z)
    shift = _mv(hard.G[:nh], xp)
    zx = _mtv(Z, xp)
    y = _lin(np.zeros(p), -1.0, zx)
    if nh:
        G, lo, up, src = _system(Gz, _lin(hard.lo[:nh], -1.0, shift), _lin(hard.up[:nh], -1.0, shift),
                                 np.zeros((0, p)), np.zeros(0), np.zeros(0), np.eye(p), False)
        act = np.empty(p + 1, dtype=np.int64)
        u = np.empty(p + 1)
        st, q = _qp(np.eye(p), zx, G, lo, up, y, act, u)
        count[0] += 1
        if st != _SOLVED:
            return xp.copy(), _ST_FAILED
        for r in range(src.shape[0]):
            out.active[hard.gid[src[r]]] = 0
        for j in range(q):
            a = act[j]
            out.active[hard.gid[src[a if a < G.shape[0] else a - G.shape[0]]]] = -1 if a < G.shape[0] else 1
    return _lin(xp, 1.0, _mv(Z, y)), _ST_SOLVED


@njit(cache=True)
def _report(P, out):  # pragma: no cover - compiled
    """Per level: residuals, violations, slack norms; a met level's status becomes INFEASIBLE when its slack
    exceeds SLACK_RTOL of its scale at ``x`` (``|A| |x| + |b| + |C| |x| + |the bounds nearest C x|``). The
    sums of squares are taken on the level divided by its scale ``s_k`` (no overflow at any scale)."""
    L = P.ka.shape[0] - 1
    x = out.x
    ra = _mv(P.A, x)
    rc = _mv(P.C, x)
    nx = _safe_norm(x)
    for k in range(L):
        sk = out.info[k, I_SCALE]
        if not (sk > 0.0):
            sk = 1.0
        s2, sc = 0.0, 0.0
        for i in range(P.ka[k], P.ka[k + 1]):
            out.res[i] = ra[i] - P.b[i]
            s2 += (out.res[i] / sk) ** 2
            sc += (_safe_norm(P.A[i]) / sk * nx + abs(P.b[i]) / sk) ** 2
        for i in range(P.kc[k], P.kc[k + 1]):
            c = rc[i]
            v = max(0.0, max(P.lo[i] - c, c - P.up[i]))
            out.vio[i] = v
            s2 += (v / sk) ** 2
            near = min(max(c, P.lo[i]), P.up[i])
            sc += (_safe_norm(P.C[i]) / sk * nx + abs(near) / sk) ** 2
            if v > 0.0 and out.active[i] == 0:
                out.active[i] = -1 if c < P.lo[i] else 1
        out.slack[k] = sk * math.sqrt(s2)
        if out.status[k] == _ST_SOLVED and math.sqrt(s2) > SLACK_RTOL * math.sqrt(sc):
            out.status[k] = _ST_INFEASIBLE


@njit(cache=True)
def cascade(P, centers, use_center, rcond, out, use_warm):  # pragma: no cover - compiled
    """Solve the packed hierarchy ``P`` (:class:`Packed`) into ``out`` (:class:`CascadeOut`).

    ``centers`` (L, N), ``use_center`` (L,): the warm start's point per level; ``use_warm``: also try the
    active sets in ``out.warm_act`` first. ``rcond``: the rank cut-off relative to a level's largest row.
    Returns ``(failed, qp_solves)``: ``failed`` is True when a level ended FAILED (``out.status`` says which;
    the levels below are NOT_REACHED and ``x`` is the point reached).
    """
    n = out.x.shape[0]
    L = P.ka.shape[0] - 1
    xp = np.zeros(n)
    Z = np.eye(n)
    mc = P.C.shape[0]
    hard = _Hard(np.zeros((mc, n)), np.zeros(mc), np.zeros(mc), np.zeros(mc, dtype=np.int64))
    nh = np.int64(0)  # not the literal 0: numba would compile a second variant of every callee for it
    count = np.zeros(2, dtype=np.int64)  # QPs, active-set steps
    for i in range(mc):
        out.active[i] = 0
        out.mult[i] = 0.0
    for k in range(L):
        out.status[k] = _ST_NOT_REACHED
        out.info[k, I_QPS] = 0.0
    failed = False
    for k in range(L):
        c0 = count[0]
        Z, nh, st = _level(P, k, centers[k], use_center[k], xp, Z, hard, nh, rcond, out, use_warm, count)
        out.info[k, I_QPS] = count[0] - c0
        out.status[k] = st
        for j in range(n):
            out.saved[k, j] = xp[j]
        if st == _ST_FAILED:
            failed = True
            break
    if failed:
        for j in range(n):
            out.x[j] = xp[j]
    else:
        xl, st = _least_norm(xp, Z, hard, nh, out, count)
        for j in range(n):
            out.x[j] = xl[j]
        if st == _ST_FAILED:
            failed = True
            out.status[L - 1] = _ST_FAILED
    _report(P, out)
    return failed, count[0]
