"""Compiled control laws (numba), evaluated once per control period inside the simulation loop.

A built-in controller becomes a :class:`ControlSpec` of plain arrays; :func:`control_law` computes
its torque for one state, dispatching over :class:`~peintre._kernels.codes.ControlKind` (every
member has its branch; another value raises :class:`~peintre._kernels.codes.UnknownKind`). The
task-space laws use :func:`resolve_acc_k`, the acceleration-level
redundancy resolution with the closed-form inverse of the 2 x 2 matrix ``J J^T + lambda^2 I``.

Layout of a spec (N joints, K control ticks):

- ``gains`` (3, N): rows Kp, Kd, Ki.
- ``Pm``: the controller's model of the arm, packed by :func:`peintre._kernels.pack_arm`.
- ``jref`` (Kj, 3, N): joint reference ``q_d, qd_d, qdd_d`` at the ticks (``Kj = 1``: constant).
- ``tref`` (Kt, 3, 2): task reference ``r_d, rd_d, rdd_d`` on the half-tick grid ``t = j h / 2``
  (``Kt = 2 K - 1``), or a dummy (1, 3, 2).
- ``fpar`` (8,): task gains ``kp_t, kd_t, k_null, lambda^2`` (one-layer law or two-layer reference).
- ``tau_c`` (N,): the constant torque of :attr:`ControlKind.CONST`.
- ``flags`` (4,) int: ``anti_windup``, ``two_layer``, ``has_integral``, unused.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from .codes import CompiledOnly, ControlKind, UnknownKind
from .kinds import gravity_m, inverse_dynamics_m, is_planar, is_spatial
from .planar_kinematics import fk_k, jac_k, jdot_qd_k

__all__ = [
    "ControlKind",
    "ControlSpec",
    "make_scratch",
    "control_law",
    "ct_acceleration_k",
    "resolve_acc_k",
    "reference_step",
    "generate_reference",
]

# the kinds as plain integers inside the compiled code (numba freezes module globals as constants); alike in
# shape only with loop.py's __all__ and constants
_ZERO = int(ControlKind.ZERO)
_CONST = int(ControlKind.CONST)
_PD = int(ControlKind.PD)
_PID = int(ControlKind.PID)
_PDG = int(ControlKind.PDG)
_FFW = int(ControlKind.FFW)
_CT = int(ControlKind.CT)
_TASK1 = int(ControlKind.TASK1)


class ControlSpec(NamedTuple):
    """Arrays describing a built-in controller for the compiled loop (see the module docstring)."""

    kind: ControlKind
    gains: np.ndarray
    Pm: np.ndarray
    jref: np.ndarray
    tref: np.ndarray
    fpar: np.ndarray
    tau_c: np.ndarray
    tau_lim: np.ndarray
    flags: np.ndarray
    label: str = ""


@njit(cache=True, _nrt=False)  # allocation-free: no reference counting in the hot loop
def resolve_acc_k(P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out):  # noqa: ANN001, ANN201
    """Acceleration-level resolution into ``out`` (N,), with the task reference ``tref[j]`` (3, 2).

    ``qdd = J# (rdd_d + Kd_t (rd_d - J qd) + Kp_t (r_d - f(q)) - Jdot qd) + (I - J# J)(-K_N qd)``
    with ``J# = J^T (J J^T + lambda^2 I)^-1``. Scratch: ``J`` (2, N), ``r`` (2,), ``jdq`` (2,).
    """
    n = q.shape[0]
    jac_k(P, q, J)
    fk_k(P, q, r)
    jdot_qd_k(P, q, qd, jdq)
    jq0 = 0.0
    jq1 = 0.0
    for i in range(n):
        jq0 += J[0, i] * qd[i]
        jq1 += J[1, i] * qd[i]
    # task acceleration command minus J v0 (v0 = -K_N qd, so J v0 = -K_N J qd)
    a0 = tref[j, 2, 0] - jdq[0] + kp_t * (tref[j, 0, 0] - r[0]) + kd_t * (tref[j, 1, 0] - jq0) + k_null * jq0
    a1 = tref[j, 2, 1] - jdq[1] + kp_t * (tref[j, 0, 1] - r[1]) + kd_t * (tref[j, 1, 1] - jq1) + k_null * jq1
    # A = J J^T + lam2 I, closed-form inverse. The one specialised damped inverse of the package, kept on
    # purpose: the general kernel (peintre._kernels.linalg: SVD, rank, diagnostics, allocating) measured
    # ~5.2 us per resolution of a 2 x 4 Jacobian from an njit loop, against ~0.8 us for this whole function
    # (FK, J and Jdot qd included); the task-space loop resolves 4 times per tick. Same value: checked
    # against the public resolver in tests/test_control.py.
    s00 = lam2
    s01 = 0.0
    s11 = lam2
    for i in range(n):
        s00 += J[0, i] * J[0, i]
        s01 += J[0, i] * J[1, i]
        s11 += J[1, i] * J[1, i]
    det = s00 * s11 - s01 * s01
    y0 = (s11 * a0 - s01 * a1) / det
    y1 = (-s01 * a0 + s00 * a1) / det
    # qdd = J^T A^-1 (a - J v0) + v0  ==  J# a + (I - J# J) v0
    for i in range(n):
        out[i] = J[0, i] * y0 + J[1, i] * y1 - k_null * qd[i]


def resolve_acc_m(P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out):  # noqa: ANN001, ANN201
    """:func:`resolve_acc_k` for a planar model (the task-space laws are planar-only: a spatial model raises)."""
    raise CompiledOnly("resolve_acc_m is called from compiled code; from Python call resolve_acc_k")


@overload(resolve_acc_m, jit_options={"cache": True, "_nrt": False})
def _resolve_acc_m(P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out):  # noqa: ANN001, ANN202
    if is_planar(P):
        return lambda P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out: resolve_acc_k(
            P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out)
    if is_spatial(P):
        def impl(P, q, qd, tref, j, kp_t, kd_t, k_null, lam2, J, r, jdq, out):  # noqa: ANN001, ANN202, ARG001
            raise UnknownKind("resolve_acc_m: the task-space laws drive a planar tip; a spatial model has no compiled "
                              "form of them (peintre.simulate refuses them on a SpatialArm)")
        return impl
    return None


@njit(cache=True)
def make_scratch(n):  # noqa: ANN001, ANN201
    """Scratch arrays of the laws for N joints: ``v, g, J (2, N), r (2,), jdq (2,), qs, vs, k2, k3, k4, acc``."""
    return (np.zeros(n), np.zeros(n), np.zeros((2, n)), np.zeros(2), np.zeros(2), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))


@njit(cache=True, _nrt=False)  # allocation-free: no reference counting in the hot loop
def reference_step(Pm, tref, k, fpar, qr, vr, ar, h, qs, vs, k2, k3, k4, acc, J, r, jdq):  # noqa: ANN001, ANN201
    """Advance the two-layer reference (q_d, qd_d, qdd_d) = (qr, vr, ar) from tick k to k+1 (RK4).

    On entry ``ar`` holds ``qdd_d`` at tick k; on exit the arrays hold tick k+1. The task reference is
    read from the half-tick table ``tref`` rows 2k, 2k+1, 2k+2.
    """
    n = qr.shape[0]
    kp_t = fpar[0]
    kd_t = fpar[1]
    k_null = fpar[2]
    lam2 = fpar[3]
    j = 2 * k
    for i in range(n):
        qs[i] = qr[i] + 0.5 * h * vr[i]
        vs[i] = vr[i] + 0.5 * h * ar[i]
    resolve_acc_m(Pm, qs, vs, tref, j + 1, kp_t, kd_t, k_null, lam2, J, r, jdq, k2)
    for i in range(n):
        acc[i] = vs[i]  # v2
        qs[i] = qr[i] + 0.5 * h * vs[i]
        vs[i] = vr[i] + 0.5 * h * k2[i]
    resolve_acc_m(Pm, qs, vs, tref, j + 1, kp_t, kd_t, k_null, lam2, J, r, jdq, k3)
    for i in range(n):
        acc[i] = vr[i] + 2.0 * acc[i] + 2.0 * vs[i]  # v1 + 2 v2 + 2 v3
        qs[i] = qr[i] + h * vs[i]
        vs[i] = vr[i] + h * k3[i]
    resolve_acc_m(Pm, qs, vs, tref, j + 2, kp_t, kd_t, k_null, lam2, J, r, jdq, k4)
    for i in range(n):
        qr[i] = qr[i] + h / 6.0 * (acc[i] + vs[i])
        vr[i] = vr[i] + h / 6.0 * (ar[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    resolve_acc_m(Pm, qr, vr, tref, j + 2, kp_t, kd_t, k_null, lam2, J, r, jdq, ar)


@njit(cache=True, _nrt=False)  # allocation-free: no reference counting in the hot loop
def ct_acceleration_k(gains, qr, vr, ar, q, qd, v):  # noqa: ANN001, ANN201
    """The computed-torque law's acceleration ``v = qdd_d + Kp (q_d - q) + Kd (qd_d - qd)`` into ``v`` (N,)."""
    for i in range(q.shape[0]):
        v[i] = ar[i] + gains[0, i] * (qr[i] - q[i]) + gains[1, i] * (vr[i] - qd[i])


@njit(cache=True, _nrt=False)  # allocation-free: no reference counting in the hot loop
def control_law(kind, gains, Pm, qr, vr, ar, tref, fpar, tau_c, k, q, qd, z, tau, v, g, J, r, jdq):  # noqa: ANN001, ANN201, PLR0913
    """Torque of a built-in controller into ``tau`` (N,), before saturation.

    ``qr, vr, ar`` (N,): ``q_d, qd_d, qdd_d`` at this tick; ``z`` (N,): the PID integral of ``q_d - q``;
    scratch ``v, g`` (N,), ``J`` (2, N), ``r, jdq`` (2,). Shared inputs are indexed, never sliced.
    """
    n = q.shape[0]
    if kind == _ZERO:
        for i in range(n):
            tau[i] = 0.0
        return
    if kind == _CONST:
        for i in range(n):
            tau[i] = tau_c[i]
        return
    if kind == _PD or kind == _PID or kind == _PDG:
        for i in range(n):
            tau[i] = gains[0, i] * (qr[i] - q[i]) + gains[1, i] * (vr[i] - qd[i])
        if kind == _PID:
            for i in range(n):
                tau[i] += gains[2, i] * z[i]
        elif kind == _PDG:
            gravity_m(Pm, q, g)
            for i in range(n):
                tau[i] += g[i]
        return
    if kind == _FFW:
        # tau = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d) + Kp e + Kd edot
        inverse_dynamics_m(Pm, qr, vr, ar, tau)
        for i in range(n):
            tau[i] += gains[0, i] * (qr[i] - q[i]) + gains[1, i] * (vr[i] - qd[i])
        return
    if kind == _CT:
        ct_acceleration_k(gains, qr, vr, ar, q, qd, v)
    elif kind == _TASK1:  # computed torque on the resolved acceleration
        resolve_acc_m(Pm, q, qd, tref, 2 * k, fpar[0], fpar[1], fpar[2], fpar[3], J, r, jdq, v)
    else:
        raise UnknownKind("control_law: the kind is not a ControlKind (ZERO, CONST, PD, PID, PDG, FFW, CT, TASK1)")
    # tau = M(q) v + C(q, qd) qd + G(q) (+ the model's friction)
    inverse_dynamics_m(Pm, q, qd, v, tau)


@njit(cache=True)
def generate_reference(Pm, tref, fpar, q0, qd0, n_ticks, h, out):  # noqa: ANN001, ANN201
    """The two-layer joint reference at every tick into ``out`` (n_ticks + 1, 3, N), as the loop makes it."""
    n = q0.shape[0]
    v, g, J, r, jdq, qs, vs, k2, k3, k4, acc = make_scratch(n)
    qr = q0.copy()
    vr = qd0.copy()
    ar = np.zeros(n)
    resolve_acc_m(Pm, qr, vr, tref, 0, fpar[0], fpar[1], fpar[2], fpar[3], J, r, jdq, ar)
    for k in range(n_ticks + 1):
        for i in range(n):
            out[k, 0, i] = qr[i]
            out[k, 1, i] = vr[i]
            out[k, 2, i] = ar[i]
        if k < n_ticks:
            reference_step(Pm, tref, k, fpar, qr, vr, ar, h, qs, vs, k2, k3, k4, acc, J, r, jdq)
