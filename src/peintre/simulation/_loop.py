"""The compiled closed loop (numba): plant integrator, divergence guard and built-in controllers.

One call of :func:`run_loop` simulates one robot over the whole run; :func:`run_batch` runs many in
parallel (one worker per thread, each taking the next robot). Both share :func:`plant_advance` (the
fixed-step integrators over one control period), which the Python-controller path also calls, so every
path does the same arithmetic.

Conventions: K = n_ticks + 1 samples at ``t_k = k h`` (h: control period = nsub dt). At each tick the
state is checked, the controller computes a torque (``tcmd``), it is saturated and held over
``[t_k, t_k + h)`` while the plant takes ``nsub`` steps of ``dt``.

Performance (N = 4, RK4, computed torque: ~0.87 us per control tick, against ~1.26 us with the Cholesky
forward dynamics and the numba runtime in the loop; ~0.2 us of the rest is the runtime's reference
counting at the entry and exit of ``control_law``, which allocates nothing and could be ``_nrt=False``
too):

* the plant's forward dynamics is the O(N) articulated-body kernel (``forward_dynamics_aba_k``), faster
  than M + Cholesky at every N; at each tick one kernel gives ``qdd``, the energy of the guard and the
  logged tip from one cos/sin per link (``forward_dynamics_energy_k``);
* everything called in the hot loop that this module owns is compiled with ``_nrt=False`` (no numba
  runtime): :func:`run_loop` only allocates the work arrays and hands them to ``_loop_core``, which
  cannot allocate (numba refuses to compile an allocation there) and pays no reference counting on its
  array arguments and views (each costs a pair of atomic updates per call otherwise: ~180 ns per tick
  for :func:`plant_advance` alone, more on arrays shared by the threads of a batch).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from .._kernels import energy_k, fk_k, forward_dynamics_aba_k, forward_dynamics_energy_k
from ..control._law import KIND_PID, control_law, make_scratch, reference_step, resolve_acc_k
from .guard import first_bad

__all__ = [
    "INTEGRATOR_CODES",
    "VARIABLES",
    "make_stages",
    "plant_advance",
    "rhs",
    "saturate",
    "integral_mask",
    "run_loop",
    "run_batch",
    "batch_logs",
]

INTEGRATOR_CODES = {"rk4": 0, "semi-implicit-euler": 1, "euler": 2}
#: Names of the guarded variables, by code.
VARIABLES = ("q", "qd", "qdd", "tau", "energy")
VAR_Q, VAR_QD, VAR_QDD, VAR_TAU, VAR_E = 0, 1, 2, 3, 4
#: Options of the functions that never allocate (see the module docstring).
_NO_RT = {"cache": True, "_nrt": False}
#: Rows of the per-run work array of :func:`run_loop` (one vector of N each).
_ROWS = ("q", "qd", "z", "zmask", "zq", "qm", "qdm", "tcmd", "tau", "qdd", "qr", "vr", "ar")
_NROWS = len(_ROWS)


@njit(cache=True)
def make_stages(n):  # noqa: ANN001, ANN201
    """Stage arrays of :func:`plant_advance`: ``a1, qs, v2, a2, v3, a3, v4, a4, zs`` (N,) and ``fw`` (N, N+1).

    ``fw`` is the forward dynamics' scratch (the articulated-body and the Cholesky kernels take the same).
    """
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros((n, n + 1)))


@njit(**_NO_RT)
def plant_advance(P, q, qd, z, tau, zq, zmask, has_z, nsub, dt, integ, qdd0,  # noqa: ANN001, ANN201
                  a1, qs, v2, a2, v3, a3, v4, a4, zs, fw):  # noqa: ANN001
    """Advance ``q, qd`` (and the PID integral ``z``) in place by ``nsub`` steps of ``dt``, ``tau`` held.

    ``z' = zmask (zq - q)``. ``qdd0``: the acceleration at the entry state (the caller has it). Stage
    arrays from :func:`make_stages`. Integrators: 0 RK4, 1 semi-implicit Euler (``qd += h qdd;
    q += h qd``), 2 explicit Euler. Forward dynamics: the articulated-body kernel.
    """
    n = q.shape[0]
    h = dt
    for step in range(nsub):
        if step == 0:
            for i in range(n):
                a1[i] = qdd0[i]
        else:
            forward_dynamics_aba_k(P, q, qd, tau, fw, a1)
        if integ == 0:
            for i in range(n):
                zs[i] = zq[i] - q[i]
                qs[i] = q[i] + 0.5 * h * qd[i]
                v2[i] = qd[i] + 0.5 * h * a1[i]
            forward_dynamics_aba_k(P, qs, v2, tau, fw, a2)
            for i in range(n):
                zs[i] += 2.0 * (zq[i] - qs[i])
                qs[i] = q[i] + 0.5 * h * v2[i]
                v3[i] = qd[i] + 0.5 * h * a2[i]
            forward_dynamics_aba_k(P, qs, v3, tau, fw, a3)
            for i in range(n):
                zs[i] += 2.0 * (zq[i] - qs[i])
                qs[i] = q[i] + h * v3[i]
                v4[i] = qd[i] + h * a3[i]
            forward_dynamics_aba_k(P, qs, v4, tau, fw, a4)
            for i in range(n):
                zs[i] += zq[i] - qs[i]
                q[i] += h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
                qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
                if has_z:
                    z[i] += h / 6.0 * zmask[i] * zs[i]
        else:
            for i in range(n):
                if has_z:
                    z[i] += h * zmask[i] * (zq[i] - q[i])
                if integ == 1:
                    qd[i] += h * a1[i]
                    q[i] += h * qd[i]
                else:
                    q[i] += h * qd[i]
                    qd[i] += h * a1[i]


@njit(cache=True)
def rhs(P, x, tau, zq, zmask, has_z, fw, out):  # noqa: ANN001, ANN201
    """``dx/dt`` of the state ``x = (q, qd[, z])`` with ``tau`` held (for the adaptive solvers)."""
    n = tau.shape[0]
    q = x[:n]
    qd = x[n : 2 * n]
    forward_dynamics_aba_k(P, q, qd, tau, fw, out[n : 2 * n])
    for i in range(n):
        out[i] = qd[i]
        if has_z:
            out[2 * n + i] = zmask[i] * (zq[i] - q[i])


@njit(**_NO_RT)
def saturate(tcmd, tau_lim, tau):  # noqa: ANN001, ANN201
    """``tau = clip(tcmd, -tau_lim, tau_lim)``; returns a bit mask of the saturated joints (0: none)."""
    mask = 0
    for i in range(tcmd.shape[0]):
        lim = tau_lim[i]
        v = tcmd[i]
        if v > lim:
            tau[i] = lim
            mask |= 1 << i
        elif v < -lim:
            tau[i] = -lim
            mask |= 1 << i
        else:
            tau[i] = v
    return mask


@njit(**_NO_RT)
def integral_mask(qr, qm, tcmd, tau_lim, aw, zmask):  # noqa: ANN001, ANN201
    """Conditional integration: freeze joint i's integral while saturated and pushed further out."""
    for i in range(qm.shape[0]):
        zmask[i] = 1.0
        if aw:
            e = qr[i] - qm[i]
            if (tcmd[i] > tau_lim[i] and e > 0.0) or (tcmd[i] < -tau_lim[i] and e < 0.0):
                zmask[i] = 0.0


@njit(cache=True)
def run_loop(  # noqa: ANN201, PLR0913
    P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise,  # noqa: ANN001
    q0, qd0, n_ticks, nsub, dt, integ, max_abs, e_lim, rec, full,  # noqa: ANN001
    Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, info, fout,  # noqa: ANN001
):
    """Simulate one robot with a built-in controller; write the logs; report the status in ``info``.

    ``info`` (5,) int: status (0 ok, 1 diverged), tick reached (K when complete, else the first
    unhealthy tick), variable code, joint, number of applied samples with a saturated joint.
    Logs are written every ``rec`` ticks (row ``k // rec``); ``full = 0`` writes only Q, QD, TAU;
    ``R`` (K, 4): tip ``r`` and desired tip ``r_d``. ``fout`` (4, N): q, qd, tcmd, qdd at the last tick
    reached (the offending values on divergence; ``fout[0, 0]`` the energy change for an energy stop).
    """
    n = q0.shape[0]
    W = np.zeros((_NROWS, n))
    for i in range(n):
        W[0, i] = q0[i]
        W[1, i] = qd0[i]
        W[3, i] = 1.0  # zmask
    _loop_core(P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise, n_ticks, nsub, dt, integ, max_abs,
               e_lim, rec, full, Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, info, fout, W, np.zeros(2), make_scratch(n),
               make_stages(n))


@njit(**_NO_RT)
def _loop_core(  # noqa: ANN202, PLR0913
    P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise,  # noqa: ANN001
    n_ticks, nsub, dt, integ, max_abs, e_lim, rec, full,  # noqa: ANN001
    Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, info, fout, W, tip, scratch, stages,  # noqa: ANN001
):
    """The loop of :func:`run_loop`, allocation-free: ``W`` (13, N) holds the state and the per-tick vectors
    (rows ``_ROWS``: q, qd on entry, zmask = 1), ``tip`` (2,), the scratch tuples of
    :func:`~peintre.control._law.make_scratch` and :func:`make_stages`."""
    n = W.shape[1]
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    a1, qs, v2, a2, v3, a3, v4, a4, zs, fw = stages
    q = W[0]
    qd = W[1]
    z = W[2]
    zmask = W[3]
    zq = W[4]
    qm = W[5]
    qdm = W[6]
    tcmd = W[7]
    tau = W[8]
    qdd = W[9]
    qr = W[10]
    vr = W[11]
    ar = W[12]
    aw = flags[0]
    two_layer = flags[1]
    task = tref.shape[0] > 1
    has_z = kind == KIND_PID
    has_noise = noise.shape[0] > 0
    kj = jref.shape[0]
    h = nsub * dt
    if two_layer:
        for i in range(n):
            qr[i] = q[i]
            vr[i] = qd[i]
        resolve_acc_k(Pm, qr, vr, tref, 0, fpar[0], fpar[1], fpar[2], fpar[3], J, r2, jdq, ar)
    ke0, pe0 = energy_k(P, q, qd)
    e0 = ke0 + pe0
    en = e0
    status = 0
    var = -1
    joint = -1
    nsat = 0
    k = 0
    while k <= n_ticks:
        if not two_layer:
            kk = min(k, kj - 1)
            for i in range(n):
                qr[i] = jref[kk, 0, i]
                vr[i] = jref[kk, 1, i]
                ar[i] = jref[kk, 2, i]
        b = first_bad(q, max_abs)
        if b >= 0:
            status, var, joint = 1, VAR_Q, b
            break
        b = first_bad(qd, max_abs)
        if b >= 0:
            status, var, joint = 1, VAR_QD, b
            break
        for i in range(n):
            if has_noise:
                qm[i] = q[i] + noise[k, i]
                qdm[i] = qd[i] + noise[k, n + i]
            else:
                qm[i] = q[i]
                qdm[i] = qd[i]
        control_law(kind, gains, Pm, qr, vr, ar, tref, fpar, tau_c, k, qm, qdm, z, tcmd, v, g, J, r2, jdq)
        b = first_bad(tcmd, max_abs)
        if b >= 0:
            status, var, joint = 1, VAR_TAU, b
            break
        mask = saturate(tcmd, tau_lim, tau)
        if mask != 0 and k < n_ticks:
            nsat += 1
            for i in range(n):
                if mask & (1 << i):
                    SAT[i] += 1
        ke, pe = forward_dynamics_energy_k(P, q, qd, tau, fw, qdd, tip)  # qdd, energy, tip: one cos/sin per link
        b = first_bad(qdd, max_abs)
        if b >= 0:
            status, var, joint = 1, VAR_QDD, b
            break
        en = ke + pe
        if not (abs(en - e0) <= e_lim):
            status, var, joint = 1, VAR_E, -1
            break
        if k % rec == 0:
            row = k // rec
            for i in range(n):
                Q[row, i] = q[i]
                QD[row, i] = qd[i]
                TAU[row, i] = tau[i]
            if full:
                E[row] = en
                for i in range(n):
                    QDD[row, i] = qdd[i]
                    TCMD[row, i] = tcmd[i]
                    Z[row, i] = z[i]
                    REF[row, 0, i] = qr[i]
                    REF[row, 1, i] = vr[i]
                    REF[row, 2, i] = ar[i]
                R[row, 0] = tip[0]
                R[row, 1] = tip[1]
                if task:
                    R[row, 2] = tref[2 * k, 0, 0]
                    R[row, 3] = tref[2 * k, 0, 1]
                else:
                    fk_k(P, qr, tip)
                    R[row, 2] = tip[0]
                    R[row, 3] = tip[1]
        if k == n_ticks:
            k += 1
            break
        if has_z:
            integral_mask(qr, qm, tcmd, tau_lim, aw, zmask)
            for i in range(n):
                zq[i] = qr[i] - (qm[i] - q[i])
        plant_advance(P, q, qd, z, tau, zq, zmask, has_z, nsub, dt, integ, qdd, a1, qs, v2, a2, v3, a3, v4, a4,
                      zs, fw)
        if two_layer:
            reference_step(Pm, tref, k, fpar, qr, vr, ar, h, rs, vs, k2, k3, k4, acc, J, r2, jdq)
        k += 1
    for i in range(n):
        fout[0, i] = q[i]
        fout[1, i] = qd[i]
        fout[2, i] = tcmd[i]
        fout[3, i] = qdd[i]
    if var == VAR_E:
        fout[0, 0] = en - e0
    info[0] = status
    info[1] = k
    info[2] = var
    info[3] = joint
    info[4] = nsat


@intrinsic
def _fetch_add(typingctx, counter, value):  # noqa: ANN001, ANN202, ARG001
    """``old = counter[0]; counter[0] += value`` atomically (int64 array, int64); returns ``old``."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64 and value == types.int64):
        return None

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.atomic_rmw("add", arr.data, args[1], "seq_cst")

    return types.int64(counter, types.int64), codegen


@njit(cache=True)
def batch_logs(nb, kr, n):  # noqa: ANN001, ANN201
    """Uninitialised logs ``Q, QD, TAU`` (B, Kr, N) for :func:`run_batch`, which writes every row.

    Allocated by numba rather than numpy: numpy asks the kernel for transparent huge pages on arrays
    above 4 MB, and where none are available (as on the benchmark machines) the first write of the
    ~100 MB of a 1000-robot batch then stalls for 0.1-0.2 s in page compaction, against ~20 ms for
    plain pages, spread over the workers that first touch them.
    """
    return np.empty((nb, kr, n)), np.empty((nb, kr, n)), np.empty((nb, kr, n))


@njit(cache=True, parallel=True)
def run_batch(  # noqa: ANN201
    P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags,  # noqa: ANN001
    q0s, qd0s, n_ticks, nsub, dt, integ, max_abs, e_lim, rec,  # noqa: ANN001
    Qb, QDb, TAUb, SATb, infos, n_workers,  # noqa: ANN001
):
    """:func:`run_loop` over robots ``b`` in parallel (logs Q, QD, TAU every ``rec`` ticks).

    ``n_workers`` workers (``prange``, one per thread) take the next robot from a shared atomic counter
    as soon as they finish one: a worker on a core shared with another process simply runs fewer
    robots (a static split waits for the slowest share). Rows after a robot's divergence are zeroed
    (``Qb, QDb, TAUb`` may come uninitialised from :func:`batch_logs`); ``SATb``, ``infos`` must be zeros.
    """
    nb = q0s.shape[0]
    n = q0s.shape[1]
    kr = Qb.shape[1]
    counter = np.zeros(1, dtype=np.int64)
    for _w in prange(n_workers):
        noise = np.zeros((0, 2 * n))
        qdd_d = np.zeros((1, n))
        tcmd_d = np.zeros((1, n))
        e_d = np.zeros(1)
        ref_d = np.zeros((1, 3, n))
        z_d = np.zeros((1, n))
        r_d = np.zeros((1, 4))
        f_d = np.zeros((4, n))
        while True:
            b = _fetch_add(counter, 1)
            if b >= nb:
                break
            run_loop(P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise,
                     q0s[b], qd0s[b], n_ticks, nsub, dt, integ, max_abs, e_lim, rec, 0,
                     Qb[b], QDb[b], qdd_d, TAUb[b], tcmd_d, e_d, ref_d, z_d, r_d, SATb[b], infos[b], f_d)
            if infos[b, 0] != 0:
                for row in range((infos[b, 1] + rec - 1) // rec, kr):
                    for i in range(n):
                        Qb[b, row, i] = 0.0
                        QDb[b, row, i] = 0.0
                        TAUb[b, row, i] = 0.0
