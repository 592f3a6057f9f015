"""Compiled drivers behind the spatial forms of :mod:`peintre.dynamics` and :mod:`peintre.kinematics`.

Each takes the arm's packed ``P``, its workspace as one flat buffer ``buf`` (>= ``workspace_size(N)``
floats, carved into the kernels' workspace by :func:`workspace_views`, no allocation) and its output, and
none allocates: they are compiled with ``_nrt=False``.

``*_one`` drivers take one state, arrays of shape ``(N,)``: they check that every input has N entries
(``N = P.shape[0] - 1``) and is finite, then call the kernel and return True; otherwise they compute nothing
and return False, and the Python layer takes its validating path, which raises a clear error (as
:mod:`peintre._kernels.batch`). ``inverse_one`` and ``forward_one`` also take the friction ``fr`` (2, N):
viscous then Coulomb coefficients, added to the torque (subtracted from the applied one) as the public
equation has it; ``forward_one``'s buffer holds ``n`` more floats (the net torque).

``*_many`` drivers take validated, broadcast, C-contiguous batches ``(B, N)`` and loop the kernel over the
rows, serially, reusing the one workspace. One driver per kernel: a driver that took the kernel as an
argument could not be cached on disk by numba.
"""

from __future__ import annotations

import math

from numba import njit

from .spatial_dynamics import (
    spatial_aba_w,
    spatial_bias_w,
    spatial_coriolis_w,
    spatial_energy_w,
    spatial_gravity_w,
    spatial_mass_w,
    spatial_rnea_w,
)
from .spatial_kinematics import frame_jacobian_w, frame_jdot_qd_w, frame_pose_w, workspace_views

__all__ = [
    "mass_one",
    "coriolis_one",
    "gravity_one",
    "bias_one",
    "inverse_one",
    "forward_one",
    "energy_one",
    "pose_one",
    "jacobian_one",
    "jdot_qd_one",
    "spatial_mass_many",
    "spatial_coriolis_many",
    "spatial_gravity_many",
    "spatial_bias_many",
    "spatial_rnea_many",
    "spatial_aba_many",
    "spatial_energy_many",
    "frame_pose_many",
    "frame_jacobian_many",
    "frame_jdot_qd_many",
]

_OPTS = {"cache": True, "_nrt": False, "error_model": "numpy"}


@njit(**_OPTS)
def _ok(P, x):  # noqa: ANN001, ANN202
    """x has N = P.shape[0] - 1 entries, all finite."""
    n = P.shape[0] - 1
    if x.shape[0] != n:
        return False
    for i in range(n):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(**_OPTS)
def _friction(fr, qd, i):  # noqa: ANN001, ANN202
    """Joint i's friction torque ``viscous qd + coulomb sign(qd)``."""
    s = 1.0 if qd[i] > 0.0 else (-1.0 if qd[i] < 0.0 else 0.0)
    return fr[0, i] * qd[i] + fr[1, i] * s


# -- one state ---------------------------------------------------------------------------------
@njit(**_OPTS)
def mass_one(P, q, buf, out):  # noqa: ANN001, ANN201
    if not _ok(P, q):
        return False
    spatial_mass_w(P, q, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def coriolis_one(P, q, qd, buf, out):  # noqa: ANN001, ANN201
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    spatial_coriolis_w(P, q, qd, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def gravity_one(P, q, buf, out):  # noqa: ANN001, ANN201
    if not _ok(P, q):
        return False
    spatial_gravity_w(P, q, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def bias_one(P, q, qd, buf, out):  # noqa: ANN001, ANN201
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    spatial_bias_w(P, q, qd, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def inverse_one(P, fr, q, qd, qdd, buf, out):  # noqa: ANN001, ANN201
    if not (_ok(P, q) and _ok(P, qd) and _ok(P, qdd)):
        return False
    spatial_rnea_w(P, q, qd, qdd, workspace_views(buf, q.shape[0]), out)
    for i in range(q.shape[0]):
        out[i] += _friction(fr, qd, i)
    return True


@njit(**_OPTS)
def forward_one(P, fr, q, qd, tau, buf, out):  # noqa: ANN001, ANN201
    """``out = aba(q, qd, tau - friction)``; the net torque is written into ``out`` first (then read)."""
    if not (_ok(P, q) and _ok(P, qd) and _ok(P, tau)):
        return False
    n = q.shape[0]
    ws = workspace_views(buf, n)
    net = buf[buf.shape[0] - n:]  # the buffer's tail, past the workspace: buf holds workspace_size(n) + n
    for i in range(n):
        net[i] = tau[i] - _friction(fr, qd, i)
    spatial_aba_w(P, q, qd, net, ws, out)
    return True


@njit(**_OPTS)
def energy_one(P, q, qd, buf, out):  # noqa: ANN001, ANN201
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    out[0], out[1] = spatial_energy_w(P, q, qd, workspace_views(buf, q.shape[0]))
    return True


@njit(**_OPTS)
def pose_one(P, q, parent, X, buf, out):  # noqa: ANN001, ANN201
    if not _ok(P, q):
        return False
    frame_pose_w(P, q, parent, X, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def jacobian_one(P, q, parent, X, buf, out):  # noqa: ANN001, ANN201
    if not _ok(P, q):
        return False
    frame_jacobian_w(P, q, parent, X, workspace_views(buf, q.shape[0]), out)
    return True


@njit(**_OPTS)
def jdot_qd_one(P, q, qd, parent, X, buf, out):  # noqa: ANN001, ANN201
    if not (_ok(P, q) and _ok(P, qd)):
        return False
    frame_jdot_qd_w(P, q, qd, parent, X, workspace_views(buf, q.shape[0]), out)
    return True


# -- batches -----------------------------------------------------------------------------------
@njit(**_OPTS)
def spatial_mass_many(P, Q, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_mass_w(P, Q[b], ws, out[b])


@njit(**_OPTS)
def spatial_coriolis_many(P, Q, QD, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_coriolis_w(P, Q[b], QD[b], ws, out[b])


@njit(**_OPTS)
def spatial_gravity_many(P, Q, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_gravity_w(P, Q[b], ws, out[b])


@njit(**_OPTS)
def spatial_bias_many(P, Q, QD, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_bias_w(P, Q[b], QD[b], ws, out[b])


@njit(**_OPTS)
def spatial_rnea_many(P, Q, QD, QDD, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_rnea_w(P, Q[b], QD[b], QDD[b], ws, out[b])


@njit(**_OPTS)
def spatial_aba_many(P, Q, QD, TAU, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        spatial_aba_w(P, Q[b], QD[b], TAU[b], ws, out[b])


@njit(**_OPTS)
def spatial_energy_many(P, Q, QD, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        out[b, 0], out[b, 1] = spatial_energy_w(P, Q[b], QD[b], ws)


@njit(**_OPTS)
def frame_pose_many(P, Q, parent, X, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        frame_pose_w(P, Q[b], parent, X, ws, out[b])


@njit(**_OPTS)
def frame_jacobian_many(P, Q, parent, X, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        frame_jacobian_w(P, Q[b], parent, X, ws, out[b])


@njit(**_OPTS)
def frame_jdot_qd_many(P, Q, QD, parent, X, buf, out):  # noqa: ANN001, ANN201
    ws = workspace_views(buf, Q.shape[1])
    for b in range(Q.shape[0]):
        frame_jdot_qd_w(P, Q[b], QD[b], parent, X, ws, out[b])
