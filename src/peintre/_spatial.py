"""The spatial forms of the public kinematics and dynamics: a :class:`~peintre.model_spatial.SpatialArm` given
to :func:`peintre.dynamics.mass_matrix` and its siblings is handed here, at the boundary.

Each function has a fast path for one valid float64 state ``(N,)``: a single compiled call
(:mod:`peintre._kernels.spatial_batch` ``*_one``, entered without numba's dispatch) that checks the sizes and
finiteness and runs the kernel in the arm's workspace. Anything else (a batch, a list of ints, a wrong shape,
a non-finite value) takes the validating path: the joint arrays are validated and broadcast (``(..., N)``,
as the planar forms) and the batch driver runs. The joint friction is added where the public equation has
it (``inverse_dynamics``, ``forward_dynamics``): the kernels hold the rigid-body terms only, as Pinocchio's
``rnea`` and ``aba``.

The arm's workspace is cached on the (frozen) instance with its packed parameters, so calls on one arm
share it: that is safe because the compiled drivers hold the GIL (they are not ``nogil``), so two threads
never run them at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._kernels import FAST_MISS as _FAST_MISS
from ._kernels import spatial_batch as sb
from ._kernels.spatial_kinematics import pack_spatial, workspace_size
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
_FAST = "_peintre_spatial_fast"  # (P, n, buf, friction (2, n), {frame name: (parent, X)}) on the instance
_F64D = np.dtype(np.float64)
_arr = np.ascontiguousarray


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


def _fast(arm: SpatialArm) -> tuple:
    """The arm's fast-path tuple ``(P, n, buf, fr, frames)``, made once and cached on it."""
    try:
        return arm.__dict__[_FAST]
    except KeyError:
        n = arm.n
        fr = np.ascontiguousarray(np.stack([arm.viscous, arm.coulomb]), dtype=np.float64)
        fast = (packed_spatial(arm), n, np.zeros(workspace_size(n) + n), fr, {})
        object.__setattr__(arm, _FAST, fast)
        return fast


class _Entry:
    """A ``*_one`` driver's compiled entry point for its one signature, called without numba's dispatch (as
    :class:`peintre._kernels.Entry`): ``P`` (read-only float64 C 2-D), then for each code a float64
    C-contiguous array of that many dimensions (negative: an output, aligned), or ``0``: an int64.

    The entry point does NOT check types: callers pass ``P`` and the buffers of :func:`_fast`, inputs made by
    ``np.ascontiguousarray`` and checked to be 1-D float64, and outputs they allocated.
    """

    __slots__ = ("call", "_dispatcher", "_codes")

    def __init__(self, dispatcher: Any, *codes: int) -> None:
        self._dispatcher = dispatcher
        self._codes = codes
        self.call = self._first

    def _first(self, *args: Any) -> bool:
        from numba import types

        sig = (types.Array(types.float64, 2, "C", readonly=True),) + tuple(
            types.int64 if d == 0 else types.Array(types.float64, abs(d), "C", aligned=d < 0)
            for d in self._codes)
        self.call = self._dispatcher.compile(sig)
        return self.call(*args)


# inputs 1, the buffer -1 (and the friction 2), outputs negative
_MASS, _CORIOLIS = _Entry(sb.mass_one, 1, -1, -2), _Entry(sb.coriolis_one, 1, 1, -1, -2)
_GRAVITY, _BIAS = _Entry(sb.gravity_one, 1, -1, -1), _Entry(sb.bias_one, 1, 1, -1, -1)
_INVERSE, _FORWARD = _Entry(sb.inverse_one, 2, 1, 1, 1, -1, -1), _Entry(sb.forward_one, 2, 1, 1, 1, -1, -1)
_ENERGY = _Entry(sb.energy_one, 1, 1, -1, -1)
_POSE, _JACOBIAN = _Entry(sb.pose_one, 1, 0, 2, -1, -2), _Entry(sb.jacobian_one, 1, 0, 2, -1, -2)
_JDOT = _Entry(sb.jdot_qd_one, 1, 1, 0, 2, -1, -1)


def _batch(arm: SpatialArm, named: tuple[tuple[str, Any], ...]) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """Validate (clear errors), broadcast, and flatten the joint arrays: ``(B, N)`` each, and the batch shape."""
    n = arm.n
    arrs = broadcast(*((name, joint_array(v, n, name)) for name, v in named))
    return [np.ascontiguousarray(a).reshape(-1, n) for a in arrs], arrs[0].shape[:-1]


def _run(arm: SpatialArm, driver: Any, named: tuple[tuple[str, Any], ...], tail: tuple[int, ...],
         *extra: Any) -> np.ndarray:
    """The validating path: run the batch ``driver`` over the broadcast joint arrays, shape ``(..., *tail)``."""
    flat, shape = _batch(arm, named)
    out = np.empty((flat[0].shape[0], *tail))
    P, _, buf, _, _ = _fast(arm)
    driver(P, *flat, *extra, buf, out)
    return out.reshape(*shape, *tail)


def mass_matrix(arm: SpatialArm, q: Any) -> np.ndarray:
    """``M(q)`` (..., N, N); see :func:`peintre.dynamics.mass_matrix`."""
    try:  # fast path: one (N,) float64 state, a single compiled call (written out in each function on purpose)
        P, n, buf, _, _ = arm.__dict__[_FAST]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty((n, n))
            if _MASS.call(P, Q, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.spatial_mass_many, (("q", q),), (arm.n, arm.n))


def coriolis_matrix(arm: SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """``C(q, qd)`` (..., N, N); see :func:`peintre.dynamics.coriolis_matrix`."""
    try:
        P, n, buf, _, _ = arm.__dict__[_FAST]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty((n, n))
            if _CORIOLIS.call(P, Q, QD, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.spatial_coriolis_many, (("q", q), ("qd", qd)), (arm.n, arm.n))


def gravity_vector(arm: SpatialArm, q: Any) -> np.ndarray:
    """``G(q)`` (..., N); see :func:`peintre.dynamics.gravity_vector`."""
    try:
        P, n, buf, _, _ = arm.__dict__[_FAST]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty(n)
            if _GRAVITY.call(P, Q, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.spatial_gravity_many, (("q", q),), (arm.n,))


def bias_forces(arm: SpatialArm, q: Any, qd: Any) -> np.ndarray:
    """``C qd + G`` (..., N); see :func:`peintre.dynamics.bias_forces`."""
    try:
        P, n, buf, _, _ = arm.__dict__[_FAST]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(n)
            if _BIAS.call(P, Q, QD, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.spatial_bias_many, (("q", q), ("qd", qd)), (arm.n,))


def friction_torque(arm: SpatialArm, qd: Any) -> np.ndarray:
    """``viscous qd + coulomb sign(qd)`` (..., N); see :func:`peintre.dynamics.friction_torque`."""
    qda = joint_array(qd, arm.n, "qd")
    return arm.viscous * qda + arm.coulomb * np.sign(qda)


def inverse_dynamics(arm: SpatialArm, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """``M qdd + C qd + G + tau_f`` (..., N); see :func:`peintre.dynamics.inverse_dynamics`."""
    try:
        P, n, buf, fr, _ = arm.__dict__[_FAST]
        Q, QD, QDD = _arr(q), _arr(qd), _arr(qdd)
        if Q.ndim == QD.ndim == QDD.ndim == 1 and Q.dtype is QD.dtype is QDD.dtype is _F64D:
            out = np.empty(n)
            if _INVERSE.call(P, fr, Q, QD, QDD, buf, out):
                return out
    except _FAST_MISS:
        pass
    rigid = _run(arm, sb.spatial_rnea_many, (("q", q), ("qd", qd), ("qdd", qdd)), (arm.n,))
    return rigid + friction_torque(arm, qd)


def forward_dynamics(arm: SpatialArm, q: Any, qd: Any, tau: Any) -> np.ndarray:
    """``M^-1 (tau - C qd - G - tau_f)`` (..., N), articulated bodies; see :func:`peintre.dynamics.forward_dynamics`."""
    try:
        P, n, buf, fr, _ = arm.__dict__[_FAST]
        Q, QD, TAU = _arr(q), _arr(qd), _arr(tau)
        if Q.ndim == QD.ndim == TAU.ndim == 1 and Q.dtype is QD.dtype is TAU.dtype is _F64D:
            out = np.empty(n)
            if _FORWARD.call(P, fr, Q, QD, TAU, buf, out):
                return out
    except _FAST_MISS:
        pass
    net = joint_array(tau, arm.n, "tau") - friction_torque(arm, qd)
    return _run(arm, sb.spatial_aba_many, (("q", q), ("qd", qd), ("tau", net)), (arm.n,))


def energies(arm: SpatialArm, q: Any, qd: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(T, U)``, each of shape ``(...)``: kinetic and potential energy (J)."""
    try:
        P, n, buf, _, _ = arm.__dict__[_FAST]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(2)
            if _ENERGY.call(P, Q, QD, buf, out):
                return out[..., 0], out[..., 1]
    except _FAST_MISS:
        pass
    out = _run(arm, sb.spatial_energy_many, (("q", q), ("qd", qd)), (2,))
    return out[..., 0], out[..., 1]


def _frame(arm: SpatialArm, frame: str | None) -> tuple[int, np.ndarray]:
    """``(parent, X)`` for the kernels: a base frame's placement composed with the base pose; cached by name
    (an unknown name raises UnknownNameError here, listing the known ones)."""
    frames = _fast(arm)[4]
    try:
        return frames[frame]
    except (KeyError, TypeError):  # not seen yet, or not a name (arm.frame says so)
        pass
    parent, X = arm.frame(frame)
    pair = (parent, np.array(arm.base @ X if parent < 0 else X, dtype=np.float64, order="C"))
    frames[frame] = pair  # a known name: a str, or None for the tip
    return pair


def frame_pose(arm: SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """The frame's world pose (..., 4, 4); see :func:`peintre.kinematics.frame_pose`."""
    try:
        P, n, buf, _, frames = arm.__dict__[_FAST]
        parent, X = frames[frame]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty((4, 4))
            if _POSE.call(P, Q, parent, X, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.frame_pose_many, (("q", q),), (4, 4), *_frame(arm, frame))


def frame_jacobian(arm: SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """The frame's Jacobian (..., 6, N); see :func:`peintre.kinematics.frame_jacobian`."""
    try:
        P, n, buf, _, frames = arm.__dict__[_FAST]
        parent, X = frames[frame]
        Q = _arr(q)
        if Q.ndim == 1 and Q.dtype is _F64D:
            out = np.empty((6, n))
            if _JACOBIAN.call(P, Q, parent, X, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.frame_jacobian_many, (("q", q),), (6, arm.n), *_frame(arm, frame))


def frame_jdot_qd(arm: SpatialArm, q: Any, qd: Any, frame: str | None = None) -> np.ndarray:
    """``Jdot qd`` of the frame (..., 6); see :func:`peintre.kinematics.frame_jdot_qd`."""
    try:
        P, n, buf, _, frames = arm.__dict__[_FAST]
        parent, X = frames[frame]
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(6)
            if _JDOT.call(P, Q, QD, parent, X, buf, out):
                return out
    except _FAST_MISS:
        pass
    return _run(arm, sb.frame_jdot_qd_many, (("q", q), ("qd", qd)), (6,), *_frame(arm, frame))
