"""Compiled kinematics kernels of the planar chain (one state, allocation-free).

See :mod:`peintre._kernels` for the packed-parameter layout ``P`` and the conventions: ``theta_i =
sum_{j <= i} (q_j + P[8, j])`` (joint offsets, the base angle folded into ``P[8, 0]``), the base joint
at ``P[11, :2]``.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["fk_k", "jac_k", "jdot_qd_k"]


@njit(cache=True, fastmath=False, _nrt=False)
def fk_k(P, q, out):
    """Tip position ``r = p_0 + sum_i l_i (cos theta_i, sin theta_i)`` into ``out`` (2,)."""
    n = q.shape[0]
    th = 0.0
    x = P[11, 0]
    y = P[11, 1]
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        li = P[0, i]
        x += li * math.cos(th)
        y += li * math.sin(th)
    out[0] = x
    out[1] = y


@njit(cache=True, fastmath=False, _nrt=False)
def jac_k(P, q, out):
    """Tip Jacobian into ``out`` (2, N): ``J_k = s_k sum_{i >= k} l_i (-sin theta_i, cos theta_i)``."""
    n = q.shape[0]
    th = 0.0
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        li = P[0, i]
        out[0, i] = -li * math.sin(th)
        out[1, i] = li * math.cos(th)
    # suffix sums in registers, each column times its axis sign (1.0 on the reference arm: exact); the same
    # backward pass stands in the articulated-body kernel on purpose (one pass in registers per kernel)
    sx = out[0, n - 1]
    sy = out[1, n - 1]
    out[0, n - 1] = P[12, n - 1] * sx
    out[1, n - 1] = P[12, n - 1] * sy
    for i in range(n - 2, -1, -1):
        sx += out[0, i]
        sy += out[1, i]
        out[0, i] = P[12, i] * sx
        out[1, i] = P[12, i] * sy


@njit(cache=True, fastmath=False, _nrt=False)
def jdot_qd_k(P, q, qd, out):
    """``Jdot qd = -sum_i l_i thetadot_i^2 (cos theta_i, sin theta_i)`` into ``out`` (2,)."""
    n = q.shape[0]
    th = 0.0
    om = 0.0
    x = 0.0
    y = 0.0
    # the angle and speed sums recur in the dynamics kernels on purpose: each kernel makes one pass in registers
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        om += P[12, i] * qd[i]
        w = P[0, i] * om * om
        x -= w * math.cos(th)
        y -= w * math.sin(th)
    out[0] = x
    out[1] = y
