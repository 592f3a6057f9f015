"""The whole closed-loop inverse kinematics run with a strict hierarchy, and one control tick of the
acceleration-level hierarchy (internal; :mod:`peintre.redundancy.hqp` and :mod:`peintre.control.hqp`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .cascade import cascade
from .clik import HUGE, _all_below, _task_rows
from .codes import Integrator, Status
from .linalg import svd_small
from .planar_dynamics import bias_k, friction_k, mass_k
from .planar_kinematics import fk_k, jac_k, jdot_qd_k
from .qp import _SOLVED

__all__ = ["EqRows", "HQPParams", "HQPLogs", "hqp_loop", "cycles_now", "torque_tick"]

_EULER = int(Integrator.EULER)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
_VEL_DIVERGED = int(Status.VELOCITY_DIVERGED)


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

