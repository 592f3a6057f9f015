"""The whole closed-loop inverse kinematics run with a strict hierarchy, and one control tick of the
acceleration-level hierarchy (internal; :mod:`peintre.redundancy.hqp_resolver` and
:mod:`peintre.control.hqp_task_space`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .cascade import I_DAMPING, I_RANK, I_SIGMA_MAX, I_SIGMA_MIN, N_INFO, CascadeOut, Packed, cascade
from .clik import HUGE, _all_below, _task_rows
from .clock import ticks
from .codes import Integrator, Status
from .planar_dynamics import bias_k, friction_k, mass_k
from .planar_kinematics import fk_k, jac_k, jdot_qd_k

__all__ = ["EqRows", "HQPParams", "HQPLogs", "hqp_loop", "torque_tick", "cascade_out"]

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
    damping: np.ndarray  #: (L,) per-level damping (the level's units; 0: none)
    rcond: float
    warm: bool           #: start each solve from the previous one (its points and active sets)


class HQPLogs(NamedTuple):
    """What the loop writes at each of the K samples."""

    q: np.ndarray       #: (K, N)
    qd: np.ndarray      #: (K, N)
    diag: np.ndarray    #: (K, L, 6) per level: slack norm, sigma_min of J_k Z, rank, damping, cond, 0
    err: np.ndarray     #: (K, L) task error norms
    slack: np.ndarray   #: (K, L) slack norms
    ticks: np.ndarray   #: (K,) int64 clock ticks (:data:`~peintre._kernels.clock.TICK_SECONDS`) of the solve
    qps: np.ndarray     #: (K,) int64 QPs of the sample's solve
    status: np.ndarray  #: (K, L) int64 :class:`~peintre._kernels.cascade.LevelStatus` of each level
    tick: np.ndarray    #: (1,) int64 the step reached (for a progress display)


@njit(cache=True)
def cascade_out(n, L, mA, mC):  # pragma: no cover - compiled
    """A zeroed :class:`~peintre._kernels.cascade.CascadeOut` for L levels, mA / mC rows, N unknowns."""
    return CascadeOut(np.zeros(n), np.zeros((L, n)), np.zeros(L), np.zeros(mA), np.zeros(mC),
                      np.zeros(mC, dtype=np.int64), np.zeros(mC), np.zeros((L, N_INFO)), np.zeros(L, dtype=np.int64),
                      np.zeros((L, mC), dtype=np.int64))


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
def level_diag(out, diag):  # pragma: no cover - compiled
    """The resolver's diagnostics per level from a cascade's output: slack norm, the smallest singular value
    of ``J_k Z_{k-1}`` (inf for an inequality level), its rank, the damping, ``sigma_max / sigma_min`` (1 for
    an inequality level), 0."""
    for k in range(out.slack.shape[0]):
        smin, smax = out.info[k, I_SIGMA_MIN], out.info[k, I_SIGMA_MAX]
        diag[k, 0] = out.slack[k]
        diag[k, 1], diag[k, 2], diag[k, 3] = smin, out.info[k, I_RANK], out.info[k, I_DAMPING]
        if smin == math.inf:
            diag[k, 4] = 1.0
        else:
            diag[k, 4] = smax / smin if smin > 0.0 else (math.inf if smax > 0.0 else math.nan)
        diag[k, 5] = 0.0


@njit(cache=True)
def _hqp_solve(p, q, idx, ws, log_k, logs):  # pragma: no cover - compiled
    """``qd = f(t_idx, q)``: the levels and the cascade; with ``log_k >= 0`` the sample's logs. Returns
    ``(qd, status)``."""
    x, Jee, P, err_eq, err, centers, use, out = ws
    n = q.shape[0]
    L = p.eq_of.shape[0]
    _hqp_levels(p, q, idx, x, Jee, P.A, P.b, P.C, P.lo, P.up, err_eq, err)
    c0 = ticks()
    failed, nqp = cascade(P, centers, use, p.rcond, out, p.warm and use[0])
    c1 = ticks()
    qd = out.x.copy()
    if p.warm:
        for k in range(L):
            use[k] = True
            for j in range(n):
                centers[k, j] = out.saved[k, j]
    if log_k >= 0:
        logs.ticks[log_k] = c1 - c0
        logs.qps[log_k] = nqp
        for k in range(L):
            logs.slack[log_k, k] = out.slack[k]
            logs.err[log_k, k] = err[k]
            logs.status[log_k, k] = out.status[k]
        level_diag(out, logs.diag[log_k])
    return qd, failed


@njit(cache=True)
def hqp_loop(p, q0, dt, nsteps, integ, logs):  # pragma: no cover - compiled
    """Integrate ``qd = f(t, q)`` (the strict hierarchy at each evaluation) from ``q0`` over ``nsteps``.

    ``integ``: :class:`~peintre._kernels.codes.Integrator` RK4 or EULER. Returns ``(samples, status,
    failed)``: ``status`` a :class:`~peintre._kernels.codes.Status`; ``failed`` True when a level's QP
    failed at the last sample (``logs.status`` says which; the run stopped there).
    """
    n = q0.shape[0]
    L = p.eq_of.shape[0]
    mA, mC = p.ka[L], p.kc[L]
    has_a = np.zeros(L, dtype=np.bool_)
    has_c = np.zeros(L, dtype=np.bool_)
    for k in range(L):
        has_a[k] = p.eq_of[k] >= 0
        has_c[k] = not has_a[k]
    P = Packed(np.zeros((mA, n)), np.zeros(mA), p.ka, has_a, np.zeros((mC, n)), np.zeros(mC), np.zeros(mC), p.kc,
               has_c, p.damping)
    ws = (np.empty(3), np.empty((3, n)), P, np.zeros(max(1, p.eq.kinds.shape[0])), np.zeros(L), np.zeros((L, n)),
          np.zeros(L, dtype=np.bool_), cascade_out(n, L, mA, mC))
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
        if st:
            return k, _COMPLETED, True
        for j in range(n):
            logs.qd[k, j] = k1[j]
        if not _all_below(k1, HUGE):
            return k, _VEL_DIVERGED, False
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
            if st or st3 or st4:
                return k + 1, _COMPLETED, True
        if not _all_below(q, HUGE):
            for j in range(n):
                logs.q[k + 1, j] = q[j]
            return k + 1, _DIVERGED, False
    return nsteps + 1, _COMPLETED, False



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
def torque_tick(P, q, qd, r, rd, rdd, gains, lim, margin_rel, rcond, warm, tau, slack, lstat):  # pragma: no cover
    """One tick of the torque-level hierarchy on ``qdd``; writes ``tau`` (N,), ``slack`` (3,) and the levels'
    :class:`~peintre._kernels.cascade.LevelStatus` ``lstat`` (3,).

    Level 0 ``tau_min - h <= M qdd <= tau_max - h`` (tightened by ``margin_rel (1 + tau_max + |h|)``) and
    the joint bounds of :func:`_qdd_bounds`; level 1 ``J qdd = rdd + kd (rd - J qd) + kp (r - f(q)) - Jdot qd``;
    level 2 ``qdd = -k_null qd``; ``tau = M qdd + h`` with ``h = C qd + G + tau_f``. ``gains`` = (kp, kd,
    k_null, h); ``lim`` (5, N) = tau_max, qdd_max, qd_max, q_min, q_max (inf: no limit; the torque rows of
    a joint without a torque limit are then unbounded by construction, never ``-inf + inf``); ``warm`` =
    (centers (3, N), use (3,), out) carried between ticks (``out`` a :func:`cascade_out` (N, 3, 2 + N, 2N)).
    Returns ``(failed, qp_solves)``.
    """
    n = q.shape[0]
    kp, kd, kn, h = gains[0], gains[1], gains[2], gains[3]
    centers, use, out = warm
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
        if math.isfinite(lim[0, i]):
            margin = margin_rel * (1.0 + lim[0, i] + abs(hb[i]))
            lo[i] = -lim[0, i] + margin - hb[i]
            up[i] = lim[0, i] - margin - hb[i]
        else:
            lo[i], up[i] = -math.inf, math.inf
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
    failed, nqp = cascade(Packed(A, b, ka, has_a, C, lo, up, kc, has_c, np.zeros(3)), centers, use, rcond, out,
                          use[0])
    qdd = out.x
    for k in range(3):
        use[k] = True
        slack[k] = out.slack[k]
        lstat[k] = out.status[k]
        for j in range(n):
            centers[k, j] = out.saved[k, j]
    for i in range(n):
        s = hb[i]
        for j in range(n):
            s += M[i, j] * qdd[j]
        tau[i] = s
    return failed, nqp

