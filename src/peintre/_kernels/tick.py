"""One control tick of the dynamic loop, in steps (numba): sense, control, apply, advance, finish.

The Python loop (:func:`peintre.simulation.python_loop.run_python`) calls these steps around a user's
controller; the compiled loop (:func:`peintre._kernels.loop.run_loop`) runs the same steps written out
in one function (tests/test_kernel_roof.py checks both give the same Result bit for bit). Here too: the
guard (:func:`first_bad`), the torque limits (:func:`saturate`), the PID's anti-windup
(:func:`integral_mask`) and the fused tick of the computed-torque law (:func:`shares_angles`: the law's
inverse dynamics and the plant's first stage share one angle pass).

The work array ``W`` (13, N) of a run holds, by row: ``q, qd, z, zmask, zq, qm, qdm, tcmd, tau, qdd, qr,
vr, ar`` (the state, the PID integral, its mask and target, the measured state, the commanded and the
applied torque, the acceleration, the joint reference).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .codes import ControlKind, Status, Variable
from .control import control_law, ct_acceleration_k, reference_step, resolve_acc_m
from .kinds import (
    aba_from_angles_m,
    energy_m,
    fd_energy_tip_m,
    inverse_dynamics_angles_m,
    same_dynamics,
    same_dynamics_m,
    shares_angles,
    shares_angles_m,
    tick_angles_m,
    tip_dim,
    tip_m,
)
from .plant import NO_RT, plant_advance

__all__ = [
    "VARIABLES",
    "NROWS",
    "first_bad",
    "saturate",
    "integral_mask",
    "shares_angles",
    "same_dynamics",
    "TickAngles",
    "NO_ANGLES",
    "make_work",
    "tick_start",
    "tick_sense",
    "tick_control",
    "tick_apply",
    "tick_advance",
    "tick_finish",
]

#: Names of the guarded variables, by :class:`~peintre._kernels.codes.Variable`.
VARIABLES = tuple(v.name.lower() for v in Variable)
VAR_Q, VAR_QD, VAR_QDD, VAR_TAU, VAR_E = (int(v) for v in Variable)
_PID = int(ControlKind.PID)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
#: Rows of the per-run work array ``W`` (one vector of N each).
ROWS = ("q", "qd", "z", "zmask", "zq", "qm", "qdm", "tcmd", "tau", "qdd", "qr", "vr", "ar")
NROWS = len(ROWS)


@njit(cache=True)
def first_bad(x, max_abs):  # noqa: ANN001, ANN201
    """Index of the first entry of ``x`` that is NaN, infinite or above ``max_abs`` in magnitude, else -1."""
    for i in range(x.shape[0]):
        if not (abs(x[i]) <= max_abs):
            return i
    return -1

@njit(**NO_RT)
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

@njit(**NO_RT)
def integral_mask(qr, qm, tcmd, tau_lim, aw, zmask):  # noqa: ANN001, ANN201
    """Conditional integration: freeze joint i's integral while saturated and pushed further out."""
    for i in range(qm.shape[0]):
        zmask[i] = 1.0
        if aw:
            e = qr[i] - qm[i]
            if (tcmd[i] > tau_lim[i] and e > 0.0) or (tcmd[i] < -tau_lim[i] and e < 0.0):
                zmask[i] = 0.0

class TickAngles(NamedTuple):
    """What :func:`tick_control` hands :func:`tick_apply` when the law and the plant share the angle pass."""

    shared: bool  #: the angles of ``q`` are in ``fw[:, :2]`` (:func:`shares_angles`)
    exact: bool   #: and the law's model is the plant (:func:`same_dynamics`): ``qdd`` holds the law's ``v``
    kin: float    #: kinetic energy at the tick (J)
    pot: float    #: potential energy at the tick (J)
    om: float     #: absolute angular velocity of the last link (rad/s)

#: No shared angle pass (a Python controller, or a law that does not share).
NO_ANGLES = TickAngles(False, False, 0.0, 0.0, 0.0)

@njit(cache=True)
def make_work(q0, qd0):  # noqa: ANN001, ANN201
    """The per-run work array ``W`` (13, N) (rows :data:`ROWS`: q, qd from the start, zmask = 1) and ``tip`` (3,)
    (a planar tip uses its first two entries)."""
    n = q0.shape[0]
    W = np.zeros((NROWS, n))
    for i in range(n):
        W[0, i] = q0[i]
        W[1, i] = qd0[i]
        W[3, i] = 1.0  # zmask
    return W, np.zeros(3)

@njit(**NO_RT)
def tick_start(p, W, scratch):  # noqa: ANN001, ANN201
    """Before tick 0: the two-layer reference's start (``qr, vr = q, qd``; ``ar`` resolved); returns ``E(0)``."""
    n = W.shape[1]
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    if p.flags[1]:
        for i in range(n):
            W[10, i] = W[0, i]
            W[11, i] = W[1, i]
        resolve_acc_m(p.Pm, W[10], W[11], p.tref, 0, p.fpar[0], p.fpar[1], p.fpar[2], p.fpar[3], J, r2, jdq, W[12])
    ke, pe = energy_m(p.P, W[0], W[1])
    return ke + pe

@njit(**NO_RT)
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

@njit(**NO_RT)
def tick_control(p, k, W, scratch, fw, tip):  # noqa: ANN001, ANN201
    """The built-in control law of tick k: ``tcmd`` from the measured state (the Python loop may call
    its own controller instead). Returns the :class:`TickAngles` for :func:`tick_apply` (when
    :func:`shares_angles`: the angle pass into ``fw``, the tip into ``tip``)."""
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = scratch
    if shares_angles_m(p.kind, p.P, p.Pm, p.noise):
        kin, pot, om = tick_angles_m(p.P, W[0], W[1], fw, tip)
        ct_acceleration_k(p.gains, W[10], W[11], W[12], W[5], W[6], W[9])  # v, in qdd's row (see tick_apply)
        inverse_dynamics_angles_m(p.Pm, fw, W[6], W[9], W[7])
        return TickAngles(True, same_dynamics_m(p.P, p.Pm), kin, pot, om)
    control_law(p.kind, p.gains, p.Pm, W[10], W[11], W[12], p.tref, p.fpar, p.tau_c, k, W[5], W[6], W[2], W[7],
                v, g, J, r2, jdq)
    return NO_ANGLES

@njit(**NO_RT)
def tick_apply(p, logs, k, W, tip, fw, e0, angles):  # noqa: ANN001, ANN201
    """After ``tcmd``: guard, saturate, count, ``qdd`` and the energy (one forward-dynamics kernel, or its
    solve alone after the shared angle pass of :class:`TickAngles` ``angles``), guard, log. Returns
    ``(variable, joint, energy)``, ``variable = -1`` if healthy."""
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
    if angles.shared:
        if not (angles.exact and mask == 0):  # else qdd = M^-1 (M v + h - h) = v, already in W[9]
            aba_from_angles_m(p.P, W[1], W[8], fw, W[9], angles.om)
        ke, pe = angles.kin, angles.pot
    else:
        ke, pe = fd_energy_tip_m(p.P, W[0], W[1], W[8], fw, W[9], tip)  # one cos/sin per link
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

@njit(**NO_RT)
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
    d = tip_dim(p.P)  # the tip and the desired tip: (x, y) planar, (x, y, z) spatial
    for a in range(d):
        logs.r[row, a] = tip[a]
    if p.tref.shape[0] > 1:
        logs.r[row, 2] = p.tref[2 * k, 0, 0]
        logs.r[row, 3] = p.tref[2 * k, 0, 1]
    else:
        tip_m(p.P, W[10], tip)
        for a in range(d):
            logs.r[row, d + a] = tip[a]

@njit(**NO_RT)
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

@njit(**NO_RT)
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
