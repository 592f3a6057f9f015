"""The compiled sweep batch: many closed-loop runs, each with its own plant, gains, limits, start and noise,
and their metrics computed inside the batch (numba).

Each worker thread of :func:`sweep_batch` owns the logs of ONE run (``K = n_ticks + 1`` rows of q, qd, tau):
it runs a point with exactly the loop of :func:`peintre.simulate` (the same ``_loop_flat``, so the same bits;
logging q, qd, tau only, as :func:`peintre.simulate_batch`), reduces the logs to the metrics of the
experiment, and reuses them for its next point. Memory is ``threads x K x 3N`` doubles, whatever the
number of points; no trajectory leaves the batch. Joint-space controllers only (the joint reference is
the table ``jref``; a two-layer scheme integrates its own).

Metric columns (:data:`METRICS`, rad, m, N m, s), as :mod:`peintre.metrics.control` computes them from a
Result (means and sums compensated, so they agree with numpy's pairwise sums to ~1e-16 relative):

==================== ===================================================================
joint_error_max      ``max_{t,i} |q_d,i - q_i|``
joint_error_rms      ``sqrt(mean (q_d - q)^2)`` over samples and joints
task_error_max       ``max_t ||r_d - r||``, ``r_d = f(q_d)``
torque_peak          ``max_{t,i} |tau_i|``
torque_rms           ``sqrt(mean tau^2)``
steady_state_error   ``||q_d(T) - q(T)||``
settling_time        first sample after the last one outside the 2 % band (1e-3 rad at least) of q(T); inf
                     if the run stays inside for less than its last 10 % (``SETTLED_HOLD``)
overshoot            ``max(0, max_{t,i} (q_i - q_i(T)) sign(s_i) / |s_i|)``, ``s = q_d - q(0)``, ``|s_i| >= 1e-6``
saturated_fraction   control periods with a saturated joint / number of periods
==================== ===================================================================

A diverged run gets NaN metrics (its status is in ``infos``, as for :func:`peintre.simulate_batch`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .codes import Status
from .control import make_scratch
from .kinds import bind_m, model_at, tip_dim, tip_m
from .loop import _NROWS, _fetch_add, _loop_flat, make_stages

__all__ = ["METRICS", "WANT_TASK", "WANT_SETTLING", "want_mask", "sweep_batch", "run_metrics"]

METRICS = ("joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms",
           "steady_state_error", "settling_time", "overshoot", "saturated_fraction")
_NMET = len(METRICS)
_COMPLETED = int(Status.COMPLETED)
#: Bits of ``want`` (see :func:`run_metrics`).
WANT_TASK = 1
WANT_SETTLING = 2
#: :data:`peintre.metrics.control.SETTLED_HOLD` (a kernel imports no metric module): the share of the run spent
#: inside the band at the end for a settling to count.
SETTLED_HOLD = 0.1


def want_mask(metrics: tuple[str, ...] | list[str]) -> int:
    """The ``want`` bits for the metric names ``metrics``.

    Examples
    --------
    >>> want_mask(["task_error_max", "torque_peak"]) == WANT_TASK
    True
    """
    settling = WANT_SETTLING if {"settling_time", "overshoot"} & set(metrics) else 0
    return (WANT_TASK if "task_error_max" in metrics else 0) | settling


@njit(cache=True)
def _add(s, c, x):  # noqa: ANN001, ANN202
    """Neumaier compensated addition: returns the new ``(sum, compensation)``."""
    t = s + x
    if abs(s) >= abs(x):
        c += (s - t) + x
    else:
        c += (x - t) + s
    return t, c


@njit(cache=True)
def run_metrics(P, Q, TAU, jref, K, h, nsat, want, tip, tip_d, out):  # noqa: ANN001, ANN201
    """Reduce the logs of one complete run (rows ``0..K-1``) to the :data:`METRICS` in ``out``.

    ``want``: a bit mask of the costlier metrics to compute (:data:`WANT_TASK`: the tip error, two tip
    positions per sample, ~10 % of a tick; :data:`WANT_SETTLING`: settling time and overshoot, two more
    passes over the logs); those not wanted are NaN.

    ``q_d`` at tick k is the joint reference ``jref[min(k, Kj - 1), 0]`` (as the loop reads it); the tips
    ``f(q)`` and ``f(q_d)`` come from the model kind's tip (``tip_m``), bit for bit the tip the loop computes.
    ``tip``, ``tip_d``: (3,).
    """
    n = Q.shape[1]
    kj = jref.shape[0]
    task = want & WANT_TASK
    jmax = 0.0
    tmax = 0.0
    tpk = 0.0
    js, jc, ts, tc = 0.0, 0.0, 0.0, 0.0
    for k in range(K):
        qd_k = jref[min(k, kj - 1), 0]
        e2 = 0.0
        t2 = 0.0
        for i in range(n):
            e = qd_k[i] - Q[k, i]
            jmax = max(jmax, abs(e))
            e2 += e * e
            tpk = max(tpk, abs(TAU[k, i]))
            t2 += TAU[k, i] * TAU[k, i]
        js, jc = _add(js, jc, e2)  # one compensated addition per sample
        ts, tc = _add(ts, tc, t2)
        if task:
            tip_m(P, Q[k], tip)
            tip_m(P, qd_k, tip_d)
            tmax = max(tmax, _distance(tip, tip_d, tip_dim(P)))
    m = K * n
    out[0] = jmax
    out[1] = math.sqrt((js + jc) / m)
    out[2] = tmax if task else math.nan
    out[3] = tpk
    out[4] = math.sqrt((ts + tc) / m)
    last = K - 1
    q_end = jref[min(last, kj - 1), 0]
    sse = 0.0
    for i in range(n):
        d = q_end[i] - Q[last, i]
        sse += d * d
    out[5] = math.sqrt(sse)
    out[6] = _settling(Q, K, h) if want & WANT_SETTLING else math.nan
    out[7] = _overshoot(Q, q_end, K) if want & WANT_SETTLING else math.nan
    out[8] = nsat / max(K - 1, 1)


@njit(cache=True)
def _distance(a, b, d):  # noqa: ANN001, ANN202
    """``||b - a||`` over the first ``d`` coordinates (``hypot`` in the plane, as the Result's task error)."""
    if d == 2:
        return math.hypot(b[0] - a[0], b[1] - a[1])
    return math.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2)


@njit(cache=True)
def _settling(Q, K, h):  # noqa: ANN001, ANN202
    """:func:`peintre.metrics.control.settling_time` around q(T) (band 0.02, atol 1e-3 rad, hold 10 %)."""
    n = Q.shape[1]
    last_out = -1
    for k in range(K):
        for i in range(n):
            y = Q[K - 1, i]
            tol = max(0.02 * abs(y - Q[0, i]), 1e-3)
            if abs(y - Q[k, i]) > tol:
                last_out = k
                break
    if last_out == K - 1:
        return math.inf
    if (K - 1 - (last_out + 1)) < SETTLED_HOLD * (K - 1):
        return math.inf  # inside the band for less than SETTLED_HOLD of the run: not seen to settle
    if last_out < 0:
        return 0.0
    return (last_out + 1) * h


@njit(cache=True)
def _overshoot(Q, q_end, K):  # noqa: ANN001, ANN202
    """:func:`peintre.metrics.control.overshoot` beyond q(T), steps ``q_d(T) - q(0)``."""
    n = Q.shape[1]
    best = -math.inf
    moving = False
    for i in range(n):
        s = q_end[i] - Q[0, i]
        if abs(s) < 1e-6:
            continue
        moving = True
        sg = 1.0 if s > 0 else -1.0
        for k in range(K):
            best = max(best, (Q[k, i] - Q[K - 1, i]) * sg / abs(s))
    if not moving:
        return 0.0
    return max(0.0, best)


@njit(cache=True, parallel=True)
def sweep_batch(  # noqa: ANN201, PLR0913
    kind, Pm, tref, fpar, tau_c, flags,  # noqa: ANN001
    Ps, G, TL, Q0, QD0, jrefs, jidx, noises, nidx, elims,  # noqa: ANN001
    n_ticks, nsub, dt, integ, max_abs, want, OUT, infos, n_workers,  # noqa: ANN001
):
    """Run the B points of a sweep and write their metrics ``OUT`` (B, len(METRICS)) and status ``infos`` (B, 5).

    Per point b: plant ``Ps[b]`` (packed planar arms (B, rows, cols), or the stacked
    :class:`~peintre._kernels.kinds.SpatialPlants` of a spatial arm: :func:`~peintre._kernels.kinds.model_at`),
    gains ``G[b]`` (3, N), applied-torque limits ``TL[b]``,
    start ``Q0[b], QD0[b]``, joint reference ``jrefs[jidx[b]]``, noise table ``noises[nidx[b]]`` (none if
    ``nidx[b] < 0``), energy-guard limit ``elims[b]`` (J); ``want``: see :func:`run_metrics`. Shared:
    the controller kind, its model ``Pm`` and the fixed arrays of its ControlSpec. ``infos`` as
    :func:`peintre._kernels.loop.run_loop` writes it (must be zeros on entry). Workers take the next
    point from an atomic counter (see ``run_batch``).
    """
    nb = Q0.shape[0]
    n = Q0.shape[1]
    K = n_ticks + 1
    h = nsub * dt
    counter = np.zeros(1, dtype=np.int64)
    for _w in prange(n_workers):
        Q = np.zeros((K, n))
        QD = np.zeros((K, n))
        TAU = np.zeros((K, n))
        QDD = np.zeros((1, n))  # full = 0: the loop writes Q, QD, TAU only (as simulate_batch)
        TCMD = np.zeros((1, n))
        E = np.zeros(1)
        REF = np.zeros((1, 3, n))
        Z = np.zeros((1, n))
        R = np.zeros((1, 6))
        tip_d = np.zeros(3)
        SAT = np.zeros(n, dtype=np.int64)
        fout = np.zeros((4, n))
        W = np.zeros((_NROWS, n))
        tip = np.zeros(3)
        none = np.zeros((0, 2 * n))
        scratch = make_scratch(n)
        stages = make_stages(n)
        Pm_run = bind_m(Pm)  # the controller's model on this worker's own workspace
        while True:
            b = _fetch_add(counter, 1)
            if b >= nb:
                break
            W[:] = 0.0
            SAT[:] = 0
            for i in range(n):
                W[0, i] = Q0[b, i]
                W[1, i] = QD0[b, i]
                W[3, i] = 1.0  # zmask
            noise = noises[nidx[b]] if nidx[b] >= 0 else none
            P = bind_m(model_at(Ps, b))
            _loop_flat(P, kind, G[b], Pm_run, jrefs[jidx[b]], tref, fpar, tau_c, TL[b], flags, noise, n_ticks, nsub,
                       dt, integ, max_abs, elims[b], 1, 0, Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, infos[b], fout, W,
                       tip, scratch, stages)
            if infos[b, 0] != _COMPLETED:
                for j in range(_NMET):
                    OUT[b, j] = math.nan
            else:
                run_metrics(P, Q, TAU, jrefs[jidx[b]], K, h, infos[b, 4], want, tip, tip_d, OUT[b])
