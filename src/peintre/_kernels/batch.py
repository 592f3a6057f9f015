"""Compiled drivers behind :mod:`peintre.dynamics`: one checked state, or a loop over a batch.

``*_one`` drivers take one state, arrays of shape ``(N,)``: they check that every input has N entries
(``N = P.shape[1]``, so they refuse one-link arms, whose P has a padding column: those take the batch
path) and is finite, then call the kernel and return True; otherwise they compute nothing and return
False, and the Python layer takes its validating path, which raises a clear error. This keeps the
fast path of a public call at one numba dispatch.

``*_many`` drivers take validated, broadcast, C-contiguous batches ``(B, N)`` (and outputs ``(B, N)``
or ``(B, N, N)``) and loop the kernel over the rows. They are serial: one kernel evaluation costs 30 to
180 ns for N = 4, so a batch of 10^4 states takes about a millisecond and threads would not pay for
their start-up on a few shared cores.
"""

from __future__ import annotations

import math

from numba import njit

from .objectives import limit_barrier_grad_k, manipulability_grad_k
from .planar_dynamics import (
    bias_k,
    coriolis_k,
    energy_k,
    forward_dynamics_k,
    friction_k,
    gravity_k,
    inverse_dynamics_k,
    mass_k,
)
from .planar_kinematics import fk_k, jac_k, jdot_qd_k

_OPTS = {"cache": True, "fastmath": False, "_nrt": False}


@njit(**_OPTS)
def _ok(P, x):
    """x has N = P.shape[1] entries, all finite."""
    n = P.shape[1]
    if x.shape[0] != n:
        return False
    for i in range(n):
        if not math.isfinite(x[i]):
            return False
    return True


# -- one state ---------------------------------------------------------------------------------
# Alike in shape only: one small validated driver per quantity, each compiled for its own kernel (a driver
# that takes the kernel as an argument cannot be cached on disk by numba).
@njit(**_OPTS)
def fk_one(P, q, out):
    if not _ok(P, q):
        return False
    fk_k(P, q, out)
    return True


@njit(**_OPTS)
def jac_one(P, q, out):
    if not _ok(P, q):
        return False
    jac_k(P, q, out)
    return True


@njit(**_OPTS)
def jdot_qd_one(P, q, qd, out):
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    jdot_qd_k(P, q, qd, out)
    return True


@njit(**_OPTS)
def mass_one(P, q, out):
    if not _ok(P, q):
        return False
    mass_k(P, q, out)
    return True


@njit(**_OPTS)
def coriolis_one(P, q, qd, out):
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    coriolis_k(P, q, qd, out)
    return True


@njit(**_OPTS)
def gravity_one(P, q, out):
    if not _ok(P, q):
        return False
    gravity_k(P, q, out)
    return True


@njit(**_OPTS)
def bias_one(P, q, qd, out):
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    bias_k(P, q, qd, out)
    return True


@njit(**_OPTS)
def friction_one(P, qd, out):
    if not _ok(P, qd):
        return False
    friction_k(P, qd, out)
    return True


@njit(**_OPTS)
def inverse_one(P, q, qd, qdd, out):
    if not (_ok(P, q) and _ok(P, qd) and _ok(P, qdd)):
        return False
    inverse_dynamics_k(P, q, qd, qdd, out)
    return True


@njit(**_OPTS)
def forward_one(P, q, qd, tau, work, out):
    if not (_ok(P, q) and _ok(P, qd) and _ok(P, tau)):
        return False
    forward_dynamics_k(P, q, qd, tau, work, out)
    return True


@njit(**_OPTS)
def energy_one(P, q, qd, out):
    """``out[0], out[1] = T, U``."""
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    kin, pot = energy_k(P, q, qd)
    out[0] = kin
    out[1] = pot
    return True


# -- validated batches (B, N) ------------------------------------------------------------------
@njit(**_OPTS)
def mass_many(P, Q, O):
    for b in range(Q.shape[0]):
        mass_k(P, Q[b], O[b])


@njit(**_OPTS)
def coriolis_many(P, Q, QD, O):
    for b in range(Q.shape[0]):
        coriolis_k(P, Q[b], QD[b], O[b])


@njit(**_OPTS)
def gravity_many(P, Q, O):
    for b in range(Q.shape[0]):
        gravity_k(P, Q[b], O[b])


@njit(**_OPTS)
def bias_many(P, Q, QD, O):
    for b in range(Q.shape[0]):
        bias_k(P, Q[b], QD[b], O[b])


@njit(**_OPTS)
def friction_many(P, QD, O):
    for b in range(QD.shape[0]):
        friction_k(P, QD[b], O[b])


@njit(**_OPTS)
def inverse_many(P, Q, QD, QDD, O):
    for b in range(Q.shape[0]):
        inverse_dynamics_k(P, Q[b], QD[b], QDD[b], O[b])


@njit(**_OPTS)
def forward_many(P, Q, QD, TAU, work, O):
    """``work`` is one (N, N + 1) scratch, reused for every state."""
    for b in range(Q.shape[0]):
        forward_dynamics_k(P, Q[b], QD[b], TAU[b], work, O[b])


@njit(**_OPTS)
def energy_many(P, Q, QD, K, U):
    for b in range(Q.shape[0]):
        kin, pot = energy_k(P, Q[b], QD[b])
        K[b] = kin
        U[b] = pot


@njit(**_OPTS)
def manipulability_grad_many(P, Q, J, O):
    """``dw/dq`` of :func:`~peintre._kernels.objectives.manipulability_grad_k` for each state; ``J`` (2, N)
    one scratch, reused."""
    for b in range(Q.shape[0]):
        manipulability_grad_k(P, Q[b], J, O[b])


@njit(**_OPTS)
def limit_barrier_grad_many(Q, qmin, qmax, O):
    """The joint-limit barrier's gradient (:func:`~peintre._kernels.objectives.limit_barrier_grad_k`) for each
    state."""
    for b in range(Q.shape[0]):
        limit_barrier_grad_k(Q[b], qmin, qmax, O[b])
