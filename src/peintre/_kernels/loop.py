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
  runtime): :func:`run_loop` only allocates the work arrays and hands them to ``_loop_flat``, which
  cannot allocate (numba refuses to compile an allocation there) and pays no reference counting on its
  array arguments and views (each costs a pair of atomic updates per call otherwise: ~180 ns per tick
  for :func:`plant_advance` alone, more on arrays shared by the threads of a batch).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from .articulated import forward_dynamics_aba_k, forward_dynamics_energy_k
from .codes import ControlKind, Integrator, Status, UnknownKind, Variable
from .control import control_law, make_scratch, reference_step, resolve_acc_k
from .dynamics import energy_k
from .kinematics import fk_k

__all__ = [
    "VARIABLES",
    "first_bad",
    "make_stages",
    "plant_advance",
    "rhs",
    "saturate",
    "integral_mask",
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
    "batch_logs",
]

#: Names of the guarded variables, by :class:`~peintre._kernels.codes.Variable`.
VARIABLES = tuple(v.name.lower() for v in Variable)
VAR_Q, VAR_QD, VAR_QDD, VAR_TAU, VAR_E = (int(v) for v in Variable)
_RK4 = int(Integrator.RK4)
_SIE = int(Integrator.SEMI_IMPLICIT_EULER)
_EULER = int(Integrator.EULER)
_PID = int(ControlKind.PID)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
#: Options of the functions that never allocate (see the module docstring).
_NO_RT = {"cache": True, "_nrt": False}
#: Rows of the per-run work array of :func:`run_loop` (one vector of N each).
_ROWS = ("q", "qd", "z", "zmask", "zq", "qm", "qdm", "tcmd", "tau", "qdd", "qr", "vr", "ar")
_NROWS = len(_ROWS)


@njit(cache=True)
def first_bad(x, max_abs):  # noqa: ANN001, ANN201
    """Index of the first entry of ``x`` that is NaN, infinite or above ``max_abs`` in magnitude, else -1."""
    for i in range(x.shape[0]):
        if not (abs(x[i]) <= max_abs):
            return i
    return -1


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
    arrays from :func:`make_stages`. ``integ``: :class:`~peintre._kernels.codes.Integrator` RK4,
    SEMI_IMPLICIT_EULER (``qd += h qdd; q += h qd``) or EULER; another value raises
    :class:`~peintre._kernels.codes.UnknownKind`. Forward dynamics: the articulated-body kernel.
    """
    n = q.shape[0]
    h = dt
    if integ != _RK4 and integ != _SIE and integ != _EULER:
        raise UnknownKind("plant_advance: integ is not an Integrator (RK4, SEMI_IMPLICIT_EULER, EULER)")
    for step in range(nsub):
        if step == 0:
            for i in range(n):
                a1[i] = qdd0[i]
        else:
            forward_dynamics_aba_k(P, q, qd, tau, fw, a1)
        if integ == _RK4:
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
                if integ == _SIE:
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


class LoopParams(NamedTuple):
    """What the compiled dynamic loop simulates: the plant, the built-in controller, the grid and the guard."""

    P: np.ndarray         #: the plant, packed (see :mod:`peintre._kernels`)
    kind: int             #: :class:`~peintre._kernels.codes.ControlKind`
    gains: np.ndarray     #: (3, N) Kp, Kd, Ki
    Pm: np.ndarray        #: the controller's model, packed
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
    r: np.ndarray       #: (Kr, 4) tip and desired tip
    sat: np.ndarray     #: (N,) int64 saturated samples per joint
    info: np.ndarray    #: (5,) int64
    fout: np.ndarray    #: (4, N)


def make_logs(k: int, n: int) -> LoopLogs:
    """Zeroed :class:`LoopLogs` for ``k`` samples of ``n`` joints (every log)."""
    return LoopLogs(np.zeros((k, n)), np.zeros((k, n)), np.zeros((k, n)), np.zeros((k, n)), np.zeros((k, n)),
                    np.zeros(k), np.zeros((k, 3, n)), np.zeros((k, n)), np.zeros((k, 4)),
                    np.zeros(n, dtype=np.int64), np.zeros(5, dtype=np.int64), np.zeros((4, n)))


def loop_params(P: np.ndarray, spec, noise: np.ndarray, n_ticks: int, nsub: int, dt: float,  # noqa: ANN001
                integ: Integrator, max_abs: float, e_lim: float, rec: int = 1, full: bool = True) -> LoopParams:
    """The :class:`LoopParams` of a :class:`~peintre._kernels.control.ControlSpec` (scalars cast once, so
    every call has the same numba signature)."""
    return LoopParams(P, int(spec.kind), spec.gains, spec.Pm, spec.jref, spec.tref, spec.fpar, spec.tau_c,
                      spec.tau_lim, spec.flags, noise, int(n_ticks), int(nsub), float(dt), int(integ),
                      float(max_abs), float(e_lim), int(rec), int(full))


@njit(cache=True)
def make_work(q0, qd0):  # noqa: ANN001, ANN201
    """The per-run work array ``W`` (13, N) (rows ``_ROWS``: q, qd from the start, zmask = 1) and ``tip`` (2,)."""
    n = q0.shape[0]
    W = np.zeros((_NROWS, n))
    for i in range(n):
        W[0, i] = q0[i]
        W[1, i] = qd0[i]
        W[3, i] = 1.0  # zmask
    return W, np.zeros(2)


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
    W, tip = make_work(q0, qd0)
    _loop_flat(p.P, p.kind, p.gains, p.Pm, p.jref, p.tref, p.fpar, p.tau_c, p.tau_lim, p.flags, p.noise, p.n_ticks,
               p.nsub, p.dt, p.integ, p.max_abs, p.e_lim, p.rec, p.full, logs.q, logs.qd, logs.qdd, logs.tau,
               logs.tcmd, logs.energy, logs.ref, logs.z, logs.r, logs.sat, logs.info, logs.fout, W, tip,
               make_scratch(q0.shape[0]), make_stages(q0.shape[0]))


@njit(**_NO_RT)
def tick_start(p, W, scratch):  # noqa: ANN001, ANN201
    """Before tick 0: the two-layer reference's start (``qr, vr = q, qd``; ``ar`` resolved); returns ``E(0)``."""
    n = W.shape[1]
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    if p.flags[1]:
        for i in range(n):
            W[10, i] = W[0, i]
            W[11, i] = W[1, i]
        resolve_acc_k(p.Pm, W[10], W[11], p.tref, 0, p.fpar[0], p.fpar[1], p.fpar[2], p.fpar[3], J, r2, jdq, W[12])
    ke, pe = energy_k(p.P, W[0], W[1])
    return ke + pe


@njit(**_NO_RT)
def tick_sense(p, k, W):  # noqa: ANN001, ANN201
    """Start of tick k: the joint reference into ``qr, vr, ar`` (unless two-layer), the guard on ``q, qd``
    and the measured ``qm, qdm`` (with noise). Returns ``(variable, joint)``, ``variable = -1`` if healthy."""
    n = W.shape[1]
    if not p.flags[1]:
        kk = min(k, p.jref.shape[0] - 1)
        for i in range(n):
            W[10, i] = p.jref[kk, 0, i]
            W[11, i] = p.jref[kk, 1, i]
            W[12, i] = p.jref[kk, 2, i]
    b = first_bad(W[0], p.max_abs)
    if b >= 0:
        return VAR_Q, b
    b = first_bad(W[1], p.max_abs)
    if b >= 0:
        return VAR_QD, b
    has_noise = p.noise.shape[0] > 0
    for i in range(n):
        if has_noise:
            W[5, i] = W[0, i] + p.noise[k, i]
            W[6, i] = W[1, i] + p.noise[k, n + i]
        else:
            W[5, i] = W[0, i]
            W[6, i] = W[1, i]
    return -1, -1


@njit(**_NO_RT)
def tick_control(p, k, W, scratch):  # noqa: ANN001, ANN201
    """The built-in control law of tick k: ``tcmd`` from the measured state (the Python loop may call
    its own controller instead)."""
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    control_law(p.kind, p.gains, p.Pm, W[10], W[11], W[12], p.tref, p.fpar, p.tau_c, k, W[5], W[6], W[2], W[7],
                v, g, J, r2, jdq)


@njit(**_NO_RT)
def tick_apply(p, logs, k, W, tip, fw, e0):  # noqa: ANN001, ANN201
    """After ``tcmd``: guard, saturate, count, ``qdd`` and the energy (one forward-dynamics kernel), guard,
    log. Returns ``(variable, joint, energy)``, ``variable = -1`` if healthy."""
    n = W.shape[1]
    b = first_bad(W[7], p.max_abs)
    if b >= 0:
        return VAR_TAU, b, 0.0
    mask = saturate(W[7], p.tau_lim, W[8])
    if mask != 0 and k < p.n_ticks:
        logs.info[4] += 1
        for i in range(n):
            if mask & (1 << i):
                logs.sat[i] += 1
    ke, pe = forward_dynamics_energy_k(p.P, W[0], W[1], W[8], fw, W[9], tip)  # one cos/sin per link
    b = first_bad(W[9], p.max_abs)
    if b >= 0:
        return VAR_QDD, b, 0.0
    en = ke + pe
    if not (abs(en - e0) <= p.e_lim):
        return VAR_E, -1, en
    logs.info[1] = k  # the tick reached (a progress bar reads it)
    if p.full or k % p.rec == 0:
        _log(p, logs, (k + p.rec - 1) // p.rec, k, W, tip, en)
    return -1, -1, en


@njit(**_NO_RT)
def _log(p, logs, row, k, W, tip, en):  # noqa: ANN001, ANN202
    n = W.shape[1]
    for i in range(n):
        logs.q[row, i] = W[0, i]
        logs.qd[row, i] = W[1, i]
        logs.tau[row, i] = W[8, i]
    if not p.full:
        return
    logs.energy[row] = en
    for i in range(n):
        logs.qdd[row, i] = W[9, i]
        logs.tcmd[row, i] = W[7, i]
        logs.z[row, i] = W[2, i]
        logs.ref[row, 0, i] = W[10, i]
        logs.ref[row, 1, i] = W[11, i]
        logs.ref[row, 2, i] = W[12, i]
    logs.r[row, 0] = tip[0]
    logs.r[row, 1] = tip[1]
    if p.tref.shape[0] > 1:
        logs.r[row, 2] = p.tref[2 * k, 0, 0]
        logs.r[row, 3] = p.tref[2 * k, 0, 1]
    else:
        fk_k(p.P, W[10], tip)
        logs.r[row, 2] = tip[0]
        logs.r[row, 3] = tip[1]


@njit(**_NO_RT)
def tick_advance(p, k, W, scratch, stages, plant):  # noqa: ANN001, ANN201
    """End of tick k: the PID integral's mask and target, the plant over one period (``plant = False``:
    the caller integrates it, as the adaptive solvers do) and the two-layer reference step."""
    n = W.shape[1]
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    a1, qs, v2, a2, v3, a3, v4, a4, zs, fw = stages
    has_z = p.kind == _PID
    if has_z:
        integral_mask(W[10], W[5], W[7], p.tau_lim, p.flags[0], W[3])
        for i in range(n):
            W[4, i] = W[10, i] - (W[5, i] - W[0, i])
    if plant:
        plant_advance(p.P, W[0], W[1], W[2], W[8], W[4], W[3], has_z, p.nsub, p.dt, p.integ, W[9], a1, qs, v2, a2,
                      v3, a3, v4, a4, zs, fw)
    if p.flags[1]:
        reference_step(p.Pm, p.tref, k, p.fpar, W[10], W[11], W[12], p.nsub * p.dt, rs, vs, k2, k3, k4, acc, J, r2,
                       jdq)


@njit(**_NO_RT)
def tick_finish(logs, W, k, var, joint, en, e0):  # noqa: ANN001, ANN201
    """``logs.info`` and ``logs.fout`` after the last tick reached (``var = -1``: completed)."""
    n = W.shape[1]
    for i in range(n):
        logs.fout[0, i] = W[0, i]
        logs.fout[1, i] = W[1, i]
        logs.fout[2, i] = W[7, i]
        logs.fout[3, i] = W[9, i]
    if var == VAR_E:
        logs.fout[0, 0] = en - e0
    logs.info[0] = _COMPLETED if var < 0 else _DIVERGED
    logs.info[1] = k
    logs.info[2] = var
    logs.info[3] = joint


@njit(**_NO_RT)
def _loop_flat(  # noqa: ANN202, PLR0913
    P, kind, gains, Pm, jref, tref, fpar, tau_c, tau_lim, flags, noise,  # noqa: ANN001
    n_ticks, nsub, dt, integ, max_abs, e_lim, rec, full,  # noqa: ANN001
    Q, QD, QDD, TAU, TCMD, E, REF, Z, R, SAT, info, fout, W, tip, scratch, stages,  # noqa: ANN001
):
    """The loop of :func:`run_loop`: the ticks of this module written out in one function, on the unpacked
    bundles (measured: calling the tick functions, each taking the bundles by value, made the closed loop
    ~25 % slower). The Python loop calls the tick functions themselves; tests/test_kernel_roof.py checks
    that both give the same Result bit for bit. Allocation-free."""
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
    if two_layer:
        for i in range(n):
            qr[i] = q[i]
            vr[i] = qd[i]
        resolve_acc_k(Pm, qr, vr, tref, 0, fpar[0], fpar[1], fpar[2], fpar[3], J, r2, jdq, ar)
    ke0, pe0 = energy_k(P, q, qd)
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
        ke, pe = forward_dynamics_energy_k(P, q, qd, tau, fw, qdd, tip)  # qdd, energy, tip: one cos/sin per link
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
def run_batch(p, q0s, qd0s, Qb, QDb, TAUb, SATb, infos, n_workers):  # noqa: ANN001, ANN201
    """:func:`run_loop` over robots ``b`` in parallel (logs Q, QD, TAU every ``p.rec`` ticks; ``p.full = 0``,
    ``p.noise`` (0, 2N)).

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
            run_loop(p, q0s[b], qd0s[b], LoopLogs(Qb[b], QDb[b], qdd_d, TAUb[b], tcmd_d, e_d, ref_d, z_d, r_d, SATb[b],
                                                  infos[b], f_d))
            if infos[b, 0] != 0:
                for row in range((infos[b, 1] + rec - 1) // rec, kr):
                    for i in range(n):
                        Qb[b, row, i] = 0.0
                        QDb[b, row, i] = 0.0
                        TAUb[b, row, i] = 0.0
