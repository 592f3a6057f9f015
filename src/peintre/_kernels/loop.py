"""The compiled closed loop (numba): one robot's run (:func:`run_loop`) and many in parallel (:func:`run_batch`).

The pieces live by job: the plant over one control period in :mod:`~peintre._kernels.plant`, the steps of
one tick (which the Python loop calls around a user's controller) in :mod:`~peintre._kernels.tick`, the
bundles (:class:`LoopParams`, :class:`LoopLogs`) and the loops here, which re-export the names of both
(``from peintre._kernels.loop import ...``). :func:`run_batch` runs one worker per thread, each taking the
next robot.

Conventions: K = n_ticks + 1 samples at ``t_k = k h`` (h: control period = nsub dt). At each tick the
state is checked, the controller computes a torque (``tcmd``), it is saturated and held over
``[t_k, t_k + h)`` while the plant takes ``nsub`` steps of ``dt``.

Performance (N = 4, RK4, computed torque: ~0.6 us per control tick, ~0.5 us of it the plant's four
forward dynamics, against ~0.76 us before the fused tick and ~1.26 us with the Cholesky forward dynamics
and the numba runtime in the loop):

* the plant's forward dynamics is the O(N) articulated-body kernel (``forward_dynamics_aba_k``), faster
  than M + Cholesky at every N; at each tick one angle pass (one cos/sin per link) gives the energy of
  the guard, the logged tip and the plant's first stage (``forward_dynamics_energy_k``);
* the fused tick of computed torque (:func:`~peintre._kernels.tick.shares_angles`): the law's inverse
  dynamics ``M v + h`` runs at the tick's state, the plant's first RK4 stage too, so both read that one
  angle pass; with the plant's own model and no joint saturated the first stage is the identity
  ``qdd = M^-1 (M v + h - h) = v`` and no solve runs (tests/test_fused_tick.py: the shared pass is bit for
  bit the separate kernels, the identity within 1e-12 of the solve);
* everything called in the hot loop is compiled with ``_nrt=False`` (no numba runtime): :func:`run_loop`
  only allocates the work arrays and hands them to ``_loop_flat``, which cannot allocate (numba refuses
  to compile an allocation there) and pays no reference counting on its array arguments and views (each
  costs a pair of atomic updates per call otherwise: ~180 ns per tick for ``plant_advance`` alone, more on
  arrays shared by the threads of a batch).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from .codes import ControlKind, Integrator, Status
from .control import control_law, ct_acceleration_k, make_scratch, reference_step, resolve_acc_m
from .kinds import (
    aba_from_angles_m,
    bind_m,
    energy_m,
    fd_energy_tip_m,
    inverse_dynamics_angles_m,
    same_dynamics_m,
    shares_angles_m,
    tick_angles_m,
    tip_dim,
    tip_m,
)
from .plant import NO_RT, make_stages, plant_advance, rhs

# the steps of one tick, re-exported (``from peintre._kernels.loop import ...`` as before the split)
from .tick import (
    NO_ANGLES,
    NROWS,
    VAR_E,
    VAR_Q,
    VAR_QD,
    VAR_QDD,
    VAR_TAU,
    VARIABLES,
    TickAngles,
    first_bad,
    integral_mask,
    make_work,
    same_dynamics,
    saturate,
    shares_angles,
    tick_advance,
    tick_apply,
    tick_control,
    tick_finish,
    tick_sense,
    tick_start,
)

# alike on purpose: this module's names and those of plant.py and tick.py it re-exports (their own __all__
# lists them again; ruff checks a re-export against a literal list)
__all__ = [
    "VARIABLES",
    "first_bad",
    "make_stages",
    "plant_advance",
    "rhs",
    "saturate",
    "integral_mask",
    "shares_angles",
    "same_dynamics",
    "TickAngles",
    "NO_ANGLES",
    "LoopParams",
    "LoopLogs",
    "make_logs",
    "loop_params",
    "make_work",
    "tick_start",
    "tick_sense",
    "tick_control",
    "tick_apply",
    "tick_advance",
    "tick_finish",
    "run_loop",
    "run_batch",
    "run_models",
    "NO_MODEL",
    "batch_logs",
    "energy_balance_k",
    "Integrator",
    "Status",
]

#: What a :class:`LoopParams` holds in place of its models when they travel apart (:func:`run_batch`).
NO_MODEL = np.zeros((0, 0))
_PID = int(ControlKind.PID)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
_NROWS = NROWS  # the sweep batch (peintre._kernels.sweep) sizes its work arrays with it


class LoopParams(NamedTuple):
    """What the compiled dynamic loop simulates: the plant, the built-in controller, the grid and the guard."""

    P: object             #: the plant's compiled model (:func:`peintre._kernels.packed`: planar or spatial)
    kind: int             #: :class:`~peintre._kernels.codes.ControlKind`
    gains: np.ndarray     #: (3, N) Kp, Kd, Ki
    Pm: object            #: the controller's model, the same kind
    jref: np.ndarray      #: (Kj, 3, N) joint reference
    tref: np.ndarray      #: (Kt, 3, 2) task reference on the half-tick grid
    fpar: np.ndarray      #: (8,) task gains
    tau_c: np.ndarray     #: (N,) constant torque
    tau_lim: np.ndarray   #: (N,) torque limits
    flags: np.ndarray     #: (4,) int: anti_windup, two_layer, has_integral, unused
    noise: np.ndarray     #: (K, 2N) measurement noise on (q, qd), or (0, 2N)
    n_ticks: int          #: control ticks (K = n_ticks + 1 samples)
    nsub: int             #: plant steps per control period
    dt: float             #: plant step (s)
    integ: int            #: :class:`~peintre._kernels.codes.Integrator`
    max_abs: float        #: the guard's largest magnitude
    e_lim: float          #: the guard's largest energy change (J)
    rec: int              #: log every ``rec`` ticks
    full: int             #: 1: every log; 0: only q, qd, tau (the batch)

class LoopLogs(NamedTuple):
    """What the loop writes (rows as :func:`run_loop` says); ``info`` and ``fout`` likewise."""

    q: np.ndarray       #: (Kr, N)
    qd: np.ndarray      #: (Kr, N)
    qdd: np.ndarray     #: (Kr, N)
    tau: np.ndarray     #: (Kr, N) applied torque
    tcmd: np.ndarray    #: (Kr, N) commanded torque
    energy: np.ndarray  #: (Kr,)
    ref: np.ndarray     #: (Kr, 3, N) q_d, qd_d, qdd_d
    z: np.ndarray       #: (Kr, N) PID integral
    r: np.ndarray       #: (Kr, 2 d) tip and desired tip (d = 2 planar, 3 spatial)
    sat: np.ndarray     #: (N,) int64 saturated samples per joint
    info: np.ndarray    #: (5,) int64
    fout: np.ndarray    #: (4, N)

def make_logs(k: int, n: int, d: int = 2) -> LoopLogs:
    """:class:`LoopLogs` for ``k`` samples of ``n`` joints (every log), a tip of ``d`` coordinates (2 planar, 3
    spatial: ``r`` is (k, 2 d)): ``sat``, ``info``, ``fout`` zeroed, the per-sample logs uninitialised (the loops
    write every row up to the last tick reached, and the Result reads no other; zeroing ~1.6 MB for a 5 s run at
    1 kHz cost ~5 % of the closed loop)."""
    return LoopLogs(np.empty((k, n)), np.empty((k, n)), np.empty((k, n)), np.empty((k, n)), np.empty((k, n)),
                    np.empty(k), np.empty((k, 3, n)), np.empty((k, n)), np.empty((k, 2 * d)),
                    np.zeros(n, dtype=np.int64), np.zeros(5, dtype=np.int64), np.zeros((4, n)))

def loop_params(P: np.ndarray, spec, noise: np.ndarray, n_ticks: int, nsub: int, dt: float,  # noqa: ANN001
                integ: Integrator, max_abs: float, e_lim: float, rec: int = 1, full: bool = True) -> LoopParams:
    """The :class:`LoopParams` of a :class:`~peintre._kernels.control.ControlSpec` (scalars cast once, so
    every call has the same numba signature)."""
    return LoopParams(P, int(spec.kind), spec.gains, spec.Pm, spec.jref, spec.tref, spec.fpar, spec.tau_c,
                      spec.tau_lim, spec.flags, noise, int(n_ticks), int(nsub), float(dt), int(integ),
                      float(max_abs), float(e_lim), int(rec), int(full))

@njit(cache=True, nogil=True)
def run_loop(p, q0, qd0, logs):  # noqa: ANN001, ANN201
    """Simulate one robot with a built-in controller (:class:`LoopParams` ``p``) into :class:`LoopLogs`.

    ``logs.info`` (5,) int: :class:`~peintre._kernels.codes.Status` (COMPLETED or DIVERGED), tick reached
    (K when complete, else the first unhealthy tick), :class:`~peintre._kernels.codes.Variable`, joint,
    number of applied samples with a saturated joint; ``info[1]`` also holds the tick reached while the loop
    runs (it releases the GIL: another thread may poll it for a progress bar). ``p.full = 0`` writes only
    q, qd, tau, at the ticks ``k`` multiple of ``p.rec`` (row ``k // rec``). ``p.full = 1`` writes every log at
    every tick into row ``ceil(k / rec)``: a tick between two recorded ones is overwritten by the next recorded
    one, so rows hold the ticks ``0, rec, 2 rec, ...`` and the last tick reached (``ceil(n_ticks / rec) + 1``
    rows, :func:`peintre.simulation.recording.recorded_rows`). ``r`` (Kr, 4): tip ``r`` and desired tip ``r_d``.
    ``fout`` (4, N): q, qd, tcmd, qdd at the last tick reached (the offending values on divergence;
    ``fout[0, 0]`` the energy change for an energy stop).
    """
    run_models(p, bind_m(p.P), bind_m(p.Pm), q0, qd0, logs)


@njit(cache=True, nogil=True)
def run_models(p, P, Pm, q0, qd0, logs):  # noqa: ANN001, ANN201
    """:func:`run_loop` with the plant ``P`` and the controller's model ``Pm`` given apart from ``p`` (whose own
    are not read), each bound to its run's workspace (:func:`~peintre._kernels.kinds.bind_m`)."""
    W, tip = make_work(q0, qd0)
    _loop_flat(P, p.kind, p.gains, Pm, p.jref, p.tref, p.fpar, p.tau_c, p.tau_lim, p.flags,
               p.noise, p.n_ticks, p.nsub, p.dt, p.integ, p.max_abs, p.e_lim, p.rec, p.full, logs.q, logs.qd, logs.qdd,
               logs.tau, logs.tcmd, logs.energy, logs.ref, logs.z, logs.r, logs.sat, logs.info, logs.fout, W, tip,
               make_scratch(q0.shape[0]), make_stages(q0.shape[0]))

@njit(**NO_RT)
def _loop_flat(  # noqa: ANN202, PLR0913
    P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise,  # noqa: ANN001
    n_ticks, nsub, dt, integ, max_abs, e_lim, rec, full,  # noqa: ANN001
    Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, info, fout, W, tip, scratch, stages,  # noqa: ANN001
):
    """The loop of :func:`run_loop`: the ticks of :mod:`~peintre._kernels.tick` written out in one function, on
    the unpacked bundles (measured: calling the tick functions, each taking the bundles by value, made the
    closed loop ~25 % slower; the sweep batch calls this function too). The Python loop calls the tick
    functions themselves; tests/test_kernel_roof.py checks that both give the same Result bit for bit.
    Allocation-free."""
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
    has_z = kind == _PID
    has_noise = noise.shape[0] > 0
    kj = jref.shape[0]
    h = nsub * dt
    share = shares_angles_m(kind, P, Pm, noise)
    exact = share and same_dynamics_m(P, Pm)
    d = tip_dim(P)
    kin = 0.0
    pot = 0.0
    om = 0.0
    if two_layer:
        for i in range(n):
            qr[i] = q[i]
            vr[i] = qd[i]
        resolve_acc_m(Pm, qr, vr, tref, 0, fpar[0], fpar[1], fpar[2], fpar[3], J, r2, jdq, ar)
    ke0, pe0 = energy_m(P, q, qd)
    e0 = ke0 + pe0
    en = e0
    status = _COMPLETED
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
            status, var, joint = _DIVERGED, VAR_Q, b
            break
        b = first_bad(qd, max_abs)
        if b >= 0:
            status, var, joint = _DIVERGED, VAR_QD, b
            break
        for i in range(n):
            if has_noise:
                qm[i] = q[i] + noise[k, i]
                qdm[i] = qd[i] + noise[k, n + i]
            else:
                qm[i] = q[i]
                qdm[i] = qd[i]
        if share:  # the law's inverse dynamics and the plant's first stage: one angle pass (see tick_control)
            kin, pot, om = tick_angles_m(P, q, qd, fw, tip)
            ct_acceleration_k(gains, qr, vr, ar, qm, qdm, qdd)  # v, in qdd (see below)
            inverse_dynamics_angles_m(Pm, fw, qdm, qdd, tcmd)
        else:
            control_law(kind, gains, Pm, qr, vr, ar, tref, fpar, tau_c, k, qm, qdm, z, tcmd, v, g, J, r2, jdq)
        b = first_bad(tcmd, max_abs)
        if b >= 0:
            status, var, joint = _DIVERGED, VAR_TAU, b
            break
        mask = saturate(tcmd, tau_lim, tau)
        if mask != 0 and k < n_ticks:
            nsat += 1
            for i in range(n):
                if mask & (1 << i):
                    SAT[i] += 1
        if share:
            if not (exact and mask == 0):  # else the plant's first stage is qdd = M^-1 (M v + h - h) = v, in qdd
                aba_from_angles_m(P, qd, tau, fw, qdd, om)
            ke, pe = kin, pot
        else:
            ke, pe = fd_energy_tip_m(P, q, qd, tau, fw, qdd, tip)  # qdd, energy, tip (planar: one cos/sin per link)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            status, var, joint = _DIVERGED, VAR_QDD, b
            break
        en = ke + pe
        if not (abs(en - e0) <= e_lim):
            status, var, joint = _DIVERGED, VAR_E, -1
            break
        info[1] = k  # the tick reached, read by a progress bar while the loop runs (run_loop is nogil)
        if full or k % rec == 0:
            row = (k + rec - 1) // rec  # full logs: written ahead into the next recorded row (see run_loop)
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
                for a in range(d):
                    R[row, a] = tip[a]
                if task:
                    R[row, 2] = tref[2 * k, 0, 0]
                    R[row, 3] = tref[2 * k, 0, 1]
                else:
                    tip_m(P, qr, tip)
                    for a in range(d):
                        R[row, d + a] = tip[a]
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



@njit(**NO_RT)
def energy_balance_k(E, TAU, Q, k):  # noqa: ANN001, ANN201
    """``max_j |E_j - E_0 - W_j|`` over the first ``k`` rows of the logs, ``W_j = sum_{i < j} tau_i . (q_{i+1} -
    q_i)`` the work of the torques held over each period (J).

    The arithmetic of numpy's ``cumsum(sum(tau[:-1] * diff(q), axis=1))`` (sums in order), so the same bits
    (tests/test_fused_tick.py), without its five (K, N) temporaries. NaN propagates.
    """
    n = Q.shape[1]
    w = 0.0
    worst = 0.0
    e0 = E[0]
    for j in range(k):
        if j > 0:
            s = TAU[j - 1, 0] * (Q[j, 0] - Q[j - 1, 0])
            for i in range(1, n):
                s += TAU[j - 1, i] * (Q[j, i] - Q[j - 1, i])
            w += s
        d = abs((E[j] - e0) - w)
        if d > worst or d != d:  # a NaN stays (as numpy's max)
            worst = d
    return worst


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
def run_batch(p, P, Pm, q0s, qd0s, Qb, QDb, TAUb, SATb, infos, n_workers):  # noqa: ANN001, ANN201
    """:func:`run_loop` over robots ``b`` in parallel (logs Q, QD, TAU every ``p.rec`` ticks; ``p.full = 0``,
    ``p.noise`` (0, 2N)), the plant ``P`` and the controller's model ``Pm`` given apart (numba's parallel loop
    cannot take a spatial model nested in ``p``; ``p``'s own are not read: :data:`NO_MODEL` there). Each robot
    runs on models bound to a workspace of its own.

    ``n_workers`` workers (``prange``, one per thread) take the next robot from a shared atomic counter
    as soon as they finish one: a worker on a core shared with another process simply runs fewer
    robots (a static split waits for the slowest share). Rows after a robot's divergence are zeroed
    (``Qb, QDb, TAUb`` may come uninitialised from :func:`batch_logs`); ``SATb``, ``infos`` must be zeros.
    """
    nb = q0s.shape[0]
    n = q0s.shape[1]
    kr = Qb.shape[1]
    counter = np.zeros(1, dtype=np.int64)
    rec = p.rec
    for _w in prange(n_workers):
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
            logs = LoopLogs(Qb[b], QDb[b], qdd_d, TAUb[b], tcmd_d, e_d, ref_d, z_d, r_d, SATb[b], infos[b], f_d)
            run_models(p, bind_m(P), bind_m(Pm), q0s[b], qd0s[b], logs)
            if infos[b, 0] != 0:
                for row in range((infos[b, 1] + rec - 1) // rec, kr):
                    for i in range(n):
                        Qb[b, row, i] = 0.0
                        QDb[b, row, i] = 0.0
                        TAUb[b, row, i] = 0.0
