"""Compiled drivers behind :mod:`peintre.dynamics`: check the inputs, loop a kernel over the states.

Each driver takes C-contiguous float64 arrays of shape ``(N,)`` (one state: the fast path of the public
functions) or ``(B, N)`` (a batch, already broadcast), and ``out`` arrays of the matching shape. It first
checks that every input has the same shape, that its last axis is N, and that every value is finite;
if not it computes nothing and returns False, and the Python layer raises a clear error (or takes its
slow, broadcasting path). ``N`` is ``arm.n``, passed explicitly because ``P`` has ``max(N, 2)`` columns.

The drivers are serial: one kernel evaluation costs 30 to 150 ns for N = 4, so a batch of 10^4 states
takes about a millisecond and threads would not pay for their start-up on a few shared cores.
"""

from __future__ import annotations

import math

from numba import njit

from .dynamics import (
    bias_k,
    coriolis_k,
    energy_k,
    forward_dynamics_k,
    friction_k,
    gravity_k,
    inverse_dynamics_k,
    mass_k,
)

__all__ = [
    "mass_batch",
    "coriolis_batch",
    "gravity_batch",
    "bias_batch",
    "friction_batch",
    "inverse_batch",
    "forward_batch",
    "energy_batch",
]

_OPTS = {"cache": True, "fastmath": False, "_nrt": False}


@njit(**_OPTS)
def _good(n, x):
    """Last axis N and every value finite."""
    if x.shape[x.ndim - 1] != n:
        return False
    f = x.reshape(x.size)
    for i in range(f.shape[0]):
        if not math.isfinite(f[i]):
            return False
    return True


@njit(**_OPTS)
def mass_batch(P, n, Q, O):
    """``O[b] = M(Q[b])``; O has shape ``Q.shape + (N,)``."""
    if not _good(n, Q):
        return False
    qf = Q.reshape(Q.size)
    of = O.reshape(O.size)
    nn = n * n
    for b in range(qf.shape[0] // n):
        mass_k(P, qf[b * n : (b + 1) * n], of[b * nn : (b + 1) * nn].reshape((n, n)))
    return True


@njit(**_OPTS)
def coriolis_batch(P, n, Q, QD, O):
    """``O[b] = C(Q[b], QD[b])``."""
    if not (Q.shape == QD.shape and _good(n, Q) and _good(n, QD)):
        return False
    qf = Q.reshape(Q.size)
    vf = QD.reshape(QD.size)
    of = O.reshape(O.size)
    nn = n * n
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        coriolis_k(P, qf[s], vf[s], of[b * nn : (b + 1) * nn].reshape((n, n)))
    return True


@njit(**_OPTS)
def gravity_batch(P, n, Q, O):
    """``O[b] = G(Q[b])``."""
    if not _good(n, Q):
        return False
    qf = Q.reshape(Q.size)
    of = O.reshape(O.size)
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        gravity_k(P, qf[s], of[s])
    return True


@njit(**_OPTS)
def bias_batch(P, n, Q, QD, O):
    """``O[b] = C(Q[b], QD[b]) QD[b] + G(Q[b])``."""
    if not (Q.shape == QD.shape and _good(n, Q) and _good(n, QD)):
        return False
    qf = Q.reshape(Q.size)
    vf = QD.reshape(QD.size)
    of = O.reshape(O.size)
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        bias_k(P, qf[s], vf[s], of[s])
    return True


@njit(**_OPTS)
def friction_batch(P, n, QD, O):
    """``O[b] = tau_f(QD[b])``."""
    if not _good(n, QD):
        return False
    vf = QD.reshape(QD.size)
    of = O.reshape(O.size)
    for b in range(vf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        friction_k(P, vf[s], of[s])
    return True


@njit(**_OPTS)
def inverse_batch(P, n, Q, QD, QDD, O):
    """``O[b] = M qdd + C qd + G + tau_f`` at state b."""
    if not (Q.shape == QD.shape == QDD.shape and _good(n, Q) and _good(n, QD) and _good(n, QDD)):
        return False
    qf = Q.reshape(Q.size)
    vf = QD.reshape(QD.size)
    af = QDD.reshape(QDD.size)
    of = O.reshape(O.size)
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        inverse_dynamics_k(P, qf[s], vf[s], af[s], of[s])
    return True


@njit(**_OPTS)
def forward_batch(P, n, Q, QD, TAU, work, O):
    """``O[b] = M^-1 (tau - C qd - G - tau_f)`` at state b; ``work`` is one (N, N + 1) scratch."""
    if not (Q.shape == QD.shape == TAU.shape and _good(n, Q) and _good(n, QD) and _good(n, TAU)):
        return False
    qf = Q.reshape(Q.size)
    vf = QD.reshape(QD.size)
    tf = TAU.reshape(TAU.size)
    of = O.reshape(O.size)
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        forward_dynamics_k(P, qf[s], vf[s], tf[s], work, of[s])
    return True


@njit(**_OPTS)
def energy_batch(P, n, Q, QD, K, U):
    """``K[b], U[b]``: kinetic and potential energy (J) at state b (K, U of shape ``Q.shape[:-1]``)."""
    if not (Q.shape == QD.shape and _good(n, Q) and _good(n, QD)):
        return False
    qf = Q.reshape(Q.size)
    vf = QD.reshape(QD.size)
    kf = K.reshape(K.size)
    uf = U.reshape(U.size)
    for b in range(qf.shape[0] // n):
        s = slice(b * n, (b + 1) * n)
        kin, pot = energy_k(P, qf[s], vf[s])
        kf[b] = kin
        uf[b] = pot
    return True
