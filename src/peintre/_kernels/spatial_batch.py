"""Compiled batch drivers behind the spatial forms of :mod:`peintre.dynamics` and :mod:`peintre.kinematics`.

Each ``*_many`` takes validated, broadcast, C-contiguous batches ``(B, N)`` and loops its kernel over the
rows, serially (as :mod:`peintre._kernels.batch`). One driver per kernel: a driver that took the kernel as
an argument could not be cached on disk by numba.
"""

from __future__ import annotations

from numba import njit

from .spatial_dynamics import (
    spatial_aba_k,
    spatial_bias_k,
    spatial_coriolis_k,
    spatial_energy_k,
    spatial_gravity_k,
    spatial_mass_k,
    spatial_rnea_k,
)
from .spatial_kinematics import frame_jacobian_k, frame_jdot_qd_k, frame_pose_k

__all__ = [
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


@njit(cache=True)
def spatial_mass_many(P, Q, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_mass_k(P, Q[b], out[b])


@njit(cache=True)
def spatial_coriolis_many(P, Q, QD, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_coriolis_k(P, Q[b], QD[b], out[b])


@njit(cache=True)
def spatial_gravity_many(P, Q, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_gravity_k(P, Q[b], out[b])


@njit(cache=True)
def spatial_bias_many(P, Q, QD, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_bias_k(P, Q[b], QD[b], out[b])


@njit(cache=True)
def spatial_rnea_many(P, Q, QD, QDD, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_rnea_k(P, Q[b], QD[b], QDD[b], out[b])


@njit(cache=True)
def spatial_aba_many(P, Q, QD, TAU, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_aba_k(P, Q[b], QD[b], TAU[b], out[b])


@njit(cache=True)
def spatial_energy_many(P, Q, QD, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        spatial_energy_k(P, Q[b], QD[b], out[b])


@njit(cache=True)
def frame_pose_many(P, Q, parent, X, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        frame_pose_k(P, Q[b], parent, X, out[b])


@njit(cache=True)
def frame_jacobian_many(P, Q, parent, X, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        frame_jacobian_k(P, Q[b], parent, X, out[b])


@njit(cache=True)
def frame_jdot_qd_many(P, Q, QD, parent, X, out):  # noqa: ANN001, ANN201
    for b in range(Q.shape[0]):
        frame_jdot_qd_k(P, Q[b], QD[b], parent, X, out[b])
