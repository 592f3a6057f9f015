"""The spatial forms of the public kinematics and dynamics: a :class:`~peintre.model_spatial.SpatialArm` given
to :func:`peintre.dynamics.mass_matrix` and its siblings is handed here, at the boundary.

Each function validates and broadcasts its joint arrays (``(..., N)``, as the planar forms), runs the
compiled batch driver of its kernel (:mod:`peintre._kernels.spatial_batch`) and adds the joint friction
where the public equation has it (``inverse_dynamics``, ``forward_dynamics``): the kernels hold the
rigid-body terms only, as Pinocchio's ``rnea`` and ``aba``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ._kernels import spatial_batch as sb
from ._kernels.spatial_kinematics import pack_spatial
from ._validate import broadcast, joint_array
from .model_spatial import SpatialArm

__all__ = [
    "packed_spatial",
    "mass_matrix",
    "coriolis_matrix",
    "gravity_vector",
    "bias_forces",
    "friction_torque",
    "inverse_dynamics",
    "forward_dynamics",
    "energies",
    "frame_pose",
    "frame_jacobian",
    "frame_jdot_qd",
]

_ATTR = "_peintre_spatial_packed"


def packed_spatial(arm: SpatialArm) -> np.ndarray:
    """The packed parameters of ``arm`` (:func:`~peintre._kernels.spatial_kinematics.pack_spatial`), cached on it.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> packed_spatial(arm) is packed_spatial(arm)
    True
    """
    try:
        return arm.__dict__[_ATTR]
    except KeyError:
        P = pack_spatial(arm)
        object.__setattr__(arm, _ATTR, P)
        return P


def _run(arm: SpatialArm, driver: Callable[..., None], named: tuple[tuple[str, Any], ...], tail: tuple[int, ...],
         *extra: Any) -> np.ndarray:
    """Validate and broadcast the joint arrays ``named``, run ``driver`` over the batch, shape ``(..., *tail)``."""
    n = arm.n
    if all(type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (n,) for _, v in named) \
            and all(np.isfinite(v).all() for _, v in named):  # one state, already valid: no broadcasting
        one = np.empty((1, *tail))
        driver(packed_spatial(arm), *(np.ascontiguousarray(v).reshape(1, n) for _, v in named), *extra, one)
        return one[0]
    arrs = broadcast(*((name, joint_array(v, n, name)) for name, v in named))
    shape = arrs[0].shape[:-1]
    flat = [np.ascontiguousarray(a).reshape(-1, n) for a in arrs]
    out = np.empty((flat[0].shape[0], *tail))
    driver(packed_spatial(arm), *flat, *extra, out)
    return out.reshape(*shape, *tail)


def mass_matrix(arm: SpatialArm, q: Any) -> np.ndarray:
    """``M(q)`` (..., N, N); see :func:`peintre.dynamics.mass_matrix`."""
    return _run(arm, sb.spatial_mass_many, (("q", q),), (arm.n, arm.n))


def coriolis_matrix(arm: SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """``C(q, qd)`` (..., N, N); see :func:`peintre.dynamics.coriolis_matrix`."""
    return _run(arm, sb.spatial_coriolis_many, (("q", q), ("qd", qd)), (arm.n, arm.n))


def gravity_vector(arm: SpatialArm, q: Any) -> np.ndarray:
    """``G(q)`` (..., N); see :func:`peintre.dynamics.gravity_vector`."""
    return _run(arm, sb.spatial_gravity_many, (("q", q),), (arm.n,))


def bias_forces(arm: SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """``C qd + G`` (..., N); see :func:`peintre.dynamics.bias_forces`."""
    return _run(arm, sb.spatial_bias_many, (("q", q), ("qd", qd)), (arm.n,))


def friction_torque(arm: SpatialArm, qd: Any) -> np.ndarray:
    """``viscous qd + coulomb sign(qd)`` (..., N); see :func:`peintre.dynamics.friction_torque`."""
    qda = joint_array(qd, arm.n, "qd")
    return arm.viscous * qda + arm.coulomb * np.sign(qda)


def inverse_dynamics(arm: SpatialArm, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """``M qdd + C qd + G + tau_f`` (..., N); see :func:`peintre.dynamics.inverse_dynamics`."""
    rigid = _run(arm, sb.spatial_rnea_many, (("q", q), ("qd", qd), ("qdd", qdd)), (arm.n,))
    return rigid + friction_torque(arm, qd)


def forward_dynamics(arm: SpatialArm, q: Any, qd: Any, tau: Any) -> np.ndarray:
    """``M^-1 (tau - C qd - G - tau_f)`` (..., N), articulated bodies; see :func:`peintre.dynamics.forward_dynamics`."""
    t = joint_array(tau, arm.n, "tau")
    net = t - friction_torque(arm, qd)
    return _run(arm, sb.spatial_aba_many, (("q", q), ("qd", qd), ("tau", net)), (arm.n,))


def energies(arm: SpatialArm, q: Any, qd: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(T, U)``, each of shape ``(...)``: kinetic and potential energy (J)."""
    out = _run(arm, sb.spatial_energy_many, (("q", q), ("qd", qd)), (2,))
    return out[..., 0], out[..., 1]


def _frame(arm: SpatialArm, frame: str | None) -> tuple[int, np.ndarray]:
    """``(parent, X)`` for the kernels: a base frame's placement composed with the base pose."""
    parent, X = arm.frame(frame)
    return parent, np.ascontiguousarray(arm.base @ X if parent < 0 else X)


def frame_pose(arm: SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """The frame's world pose (..., 4, 4); see :func:`peintre.kinematics.frame_pose`."""
    return _run(arm, sb.frame_pose_many, (("q", q),), (4, 4), *_frame(arm, frame))


def frame_jacobian(arm: SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """The frame's Jacobian (..., 6, N); see :func:`peintre.kinematics.frame_jacobian`."""
    return _run(arm, sb.frame_jacobian_many, (("q", q),), (6, arm.n), *_frame(arm, frame))


def frame_jdot_qd(arm: SpatialArm, q: Any, qd: Any, frame: str | None = None) -> np.ndarray:
    """``Jdot qd`` of the frame (..., 6); see :func:`peintre.kinematics.frame_jdot_qd`."""
    return _run(arm, sb.frame_jdot_qd_many, (("q", q), ("qd", qd)), (6,), *_frame(arm, frame))
