"""Forward and differential kinematics of a serial arm, broadcasting over batch axes ``(..., N)``.

The frame functions (:func:`frame_pose`, :func:`frame_jacobian`, :func:`frame_jdot_qd`) take either kind of
model, a :class:`~peintre.model_spatial.SpatialArm` or a :class:`~peintre.PlanarArm` (as the same chain in
the plane z = 0); the others are the planar chain's closed forms.

With the absolute angles ``theta_i = beta + (q_1 + o_1) + ... + (q_i + o_i)`` (base angle ``beta``,
joint offsets ``o_i``; both zero on the reference arm) the tip is
``r = b + sum_i l_i (cos theta_i, sin theta_i)`` (base position ``b``) and column k of the Jacobian is
``J_k = sum_{i >= k} l_i (-sin theta_i, cos theta_i)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _spatial
from ._kernels import FAST_MISS as _FAST_MISS
from ._kernels import Entry
from ._kernels import arm_params as _packed
from ._kernels.batch import fk_one, jac_one, jdot_qd_one
from ._validate import broadcast, joint_array
from .model import PlanarArm, check_arm
from .model_spatial import SpatialArm

_F64 = np.float64
_F64D = np.dtype(_F64)  #: the fast paths take float64 arrays only (ints, complex: the checked path)
_arr = np.ascontiguousarray
#: The single-state drivers, called without numba's dispatch (inputs made C float64 and 1-D by the caller).
_FK, _JAC, _JDQ = Entry(fk_one, 1, -1), Entry(jac_one, 1, -2), Entry(jdot_qd_one, 1, 1, -1)

__all__ = [
    "forward_kinematics",
    "joint_positions",
    "com_positions",
    "link_transforms",
    "jacobian",
    "jacobian_dot",
    "jacobian_dot_qd",
    "com_jacobians",
    "manipulability",
    "singular_values",
    "frame_pose",
    "frame_jacobian",
    "frame_jdot_qd",
]




def _check_arm(arm: Any) -> None:
    check_arm(arm)


def _angles(arm: PlanarArm, q: Any, name: str = "q") -> tuple[np.ndarray, np.ndarray]:
    _check_arm(arm)
    qa = joint_array(q, arm.n, name)
    return qa, _theta(arm, qa)


def _theta(arm: PlanarArm, qa: np.ndarray) -> np.ndarray:
    """Absolute link angles ``theta_i = beta + sum_{j <= i} (s_j q_j + o_j)`` of joint arrays ``(..., N)``."""
    if arm.is_reference_form:
        return np.cumsum(qa, axis=-1)
    shift = arm.offsets.copy()
    shift[0] += arm.base_angle
    return np.cumsum(arm.axis_sign * qa + shift, axis=-1)


def forward_kinematics(arm: PlanarArm, q: Any, *, orientation: bool = False) -> np.ndarray:
    """Tip position (and orientation) of the arm.

    Parameters
    ----------
    arm : PlanarArm
        The robot.
    q : array_like, shape (..., N)
        Joint angles (rad).
    orientation : bool, optional
        Append the tip angle ``phi = q_1 + ... + q_N`` (rad).

    Returns
    -------
    ndarray, shape (..., 2) or (..., 3)
        ``(x, y)`` in m, or ``(x, y, phi)``.

    Notes
    -----
    ``r = b + sum_i l_i (cos theta_i, sin theta_i)``, ``theta_i = beta + sum_{j <= i} (q_j + o_j)``
    (the tip angle ``phi`` is ``theta_N``).

    Examples
    --------
    >>> forward_kinematics(PlanarArm.default(), [0, 0, 0, 0]).tolist()
    [2.0, 0.0]
    """
    if not orientation:
        # fast path: one state, one compiled call (under a microsecond). The single-state fast paths of this
        # module and of peintre.dynamics are written out in each function on purpose: a shared helper would
        # add a Python call (~0.1 us) to calls that take ~1 us.
        try:
            P, _ = _packed(arm)
            Q = _arr(q)
            if Q.ndim == 1 and Q.dtype is _F64D:
                out = np.empty(2)
                if _FK.call(P, Q, out):
                    return out
        except _FAST_MISS:
            pass
    _, th = _angles(arm, q)
    x = np.sum(arm.lengths * np.cos(th), axis=-1) + arm.base_position[0]
    y = np.sum(arm.lengths * np.sin(th), axis=-1) + arm.base_position[1]
    parts = [x, y] + ([th[..., -1]] if orientation else [])
    return np.stack(parts, axis=-1)


def joint_positions(arm: PlanarArm, q: Any) -> np.ndarray:
    """Positions of the base, every joint and the tip.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N + 1, 2)
        Row 0 is the base joint (``base_position``), row i the origin of joint i+1, row N the tip (m).

    Examples
    --------
    >>> joint_positions(PlanarArm.default(), [0, 0, 0, 0])[:, 0].round(6).tolist()
    [0.0, 0.8, 1.4, 1.8, 2.0]
    """
    _, th = _angles(arm, q)
    seg = np.stack([arm.lengths * np.cos(th), arm.lengths * np.sin(th)], axis=-1)
    zero = np.zeros(seg.shape[:-2] + (1, 2))
    return np.cumsum(np.concatenate([zero, seg], axis=-2), axis=-2) + arm.base_position


def com_positions(arm: PlanarArm, q: Any) -> np.ndarray:
    """Positions of the links' centres of mass.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N, 2)
        CoM of each link (m): ``p_ci = p_i + c_i (cos theta_i, sin theta_i) + d_i (-sin theta_i,
        cos theta_i)`` (``c_i`` = ``com``, ``d_i`` = ``com_across``).

    Examples
    --------
    >>> com_positions(PlanarArm.default(), [0, 0, 0, 0])[:, 0].round(6).tolist()
    [0.4, 1.1, 1.6, 1.9]
    """
    _, th = _angles(arm, q)
    joints = joint_positions(arm, q)[..., :-1, :]
    c, s = np.cos(th), np.sin(th)
    d = arm.com_across
    off = np.stack([arm.com * c - d * s, arm.com * s + d * c], axis=-1)
    return joints + off


def link_transforms(arm: PlanarArm, q: Any) -> np.ndarray:
    """Homogeneous transforms between consecutive frames (the report's T01, T12, ...).

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N + 1, 4, 4)
        ``T[i]`` for i < N is ``T_{i,i+1} = Trans_x(l_i) Rot_z(q_{i+1} + o_{i+1})``: the pose of frame
        i+1 (attached to link i+1 at its joint) in frame i; ``T[0] = Trans(b) Rot_z(beta + q_1 + o_1)``
        places frame 1 in the world (base position ``b`` and angle ``beta``, zero on the reference arm).
        ``T[N]`` is ``Trans_x(l_N)``, the tip frame in frame N. Their product is the tip pose in the
        world.

    Examples
    --------
    >>> T = link_transforms(PlanarArm.default(), [0.1, 0.2, 0.3, 0.4])
    >>> tip = np.linalg.multi_dot(list(T))
    >>> bool(np.allclose(tip[:2, 3], forward_kinematics(PlanarArm.default(), [0.1, 0.2, 0.3, 0.4])))
    True
    """
    _check_arm(arm)
    qa = joint_array(q, arm.n, "q")
    n = arm.n
    shift = np.concatenate([[arm.base_position[0]], arm.lengths])  # translation before each rotation
    rel = qa * arm.axis_sign + arm.offsets
    rel[..., 0] += arm.base_angle
    c, s = np.cos(rel), np.sin(rel)
    T = np.zeros(qa.shape[:-1] + (n + 1, 4, 4))
    T[..., :, 2, 2] = 1.0
    T[..., :, 3, 3] = 1.0
    T[..., :n, 0, 0] = c
    T[..., :n, 0, 1] = -s
    T[..., :n, 1, 0] = s
    T[..., :n, 1, 1] = c
    T[..., n, 0, 0] = 1.0
    T[..., n, 1, 1] = 1.0
    T[..., :, 0, 3] = shift
    T[..., 0, 1, 3] = arm.base_position[1]
    return T


# (the arm/q entries of the docstrings recur in every public function on purpose: numpydoc, each its own)
def jacobian(arm: PlanarArm, q: Any, *, orientation: bool = False) -> np.ndarray:
    """Analytic Jacobian of the tip position (and orientation).

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).
    orientation : bool, optional
        Append the orientation row ``[s_1, ..., s_N]`` (the axis signs, 1 on the reference arm).

    Returns
    -------
    ndarray, shape (..., 2, N) or (..., 3, N)
        ``J = dr/dq`` (m/rad; the orientation row is dimensionless).

    Notes
    -----
    ``J_k = sum_{i >= k} l_i (-sin theta_i, cos theta_i)``: a reversed cumulative sum.

    Examples
    --------
    >>> jacobian(PlanarArm.default(), [0, 0, 0, 0]).round(6).tolist()
    [[0.0, 0.0, 0.0, 0.0], [2.0, 1.2, 0.6, 0.2]]
    """
    if not orientation:
        try:  # fast path: one state, one compiled call (written out on purpose: see forward_kinematics)
            P, n = _packed(arm)
            Q = _arr(q)
            if Q.ndim == 1 and Q.dtype is _F64D:
                out = np.empty((2, n))
                if _JAC.call(P, Q, out):
                    return out
        except _FAST_MISS:
            pass
    _, th = _angles(arm, q)
    sx = -arm.lengths * np.sin(th)
    sy = arm.lengths * np.cos(th)
    jx = np.flip(np.cumsum(np.flip(sx, -1), -1), -1) * arm.axis_sign
    jy = np.flip(np.cumsum(np.flip(sy, -1), -1), -1) * arm.axis_sign
    rows = [jx, jy] + ([np.broadcast_to(arm.axis_sign, jx.shape).copy()] if orientation else [])
    return np.stack(rows, axis=-2)


def jacobian_dot(arm: PlanarArm, q: Any, qd: Any, *, orientation: bool = False) -> np.ndarray:
    """Time derivative of the Jacobian along a motion.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).
    qd : array_like, shape (..., N)
        Joint velocities (rad/s).
    orientation : bool, optional
        Append the (zero) orientation row.

    Returns
    -------
    ndarray, shape (..., 2, N) or (..., 3, N)
        ``dJ/dt`` (m/(rad s)).

    Notes
    -----
    ``Jdot_k = sum_{i >= k} l_i (-cos theta_i, -sin theta_i) thetadot_i``.

    Examples
    --------
    >>> jacobian_dot(PlanarArm.default(), [0, 0, 0, 0], [1, 0, 0, 0])[0].round(6).tolist()
    [-2.0, -1.2, -0.6, -0.2]
    """
    qa, th = _angles(arm, q)
    qda = joint_array(qd, arm.n, "qd")
    th, qda = broadcast(("q", th), ("qd", qda))
    thd = np.cumsum(qda * arm.axis_sign, axis=-1)
    sx = -arm.lengths * np.cos(th) * thd
    sy = -arm.lengths * np.sin(th) * thd
    jx = np.flip(np.cumsum(np.flip(sx, -1), -1), -1) * arm.axis_sign
    jy = np.flip(np.cumsum(np.flip(sy, -1), -1), -1) * arm.axis_sign
    rows = [jx, jy] + ([np.zeros_like(jx)] if orientation else [])
    return np.stack(rows, axis=-2)


def jacobian_dot_qd(arm: PlanarArm, q: Any, qd: Any) -> np.ndarray:
    """The product ``Jdot(q, qd) qd``: the tip acceleration when ``qdd = 0``.

    Parameters
    ----------
    arm : PlanarArm
    q, qd : array_like, shape (..., N)
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    ndarray, shape (..., 2)
        ``Jdot qd = -sum_i l_i thetadot_i^2 (cos theta_i, sin theta_i)`` (m/s^2).

    Examples
    --------
    >>> jacobian_dot_qd(PlanarArm.default(), [0, 0, 0, 0], [1, 0, 0, 0]).round(6).tolist()
    [-2.0, 0.0]
    """
    try:  # fast path: one state, one compiled call (written out on purpose: see forward_kinematics)
        P, _ = _packed(arm)
        Q, QD = _arr(q), _arr(qd)
        if Q.ndim == QD.ndim == 1 and Q.dtype is QD.dtype is _F64D:
            out = np.empty(2)
            if _JDQ.call(P, Q, QD, out):
                return out
    except _FAST_MISS:
        pass
    _, th = _angles(arm, q)
    qda = joint_array(qd, arm.n, "qd")
    th, qda = broadcast(("q", th), ("qd", qda))
    thd2 = np.cumsum(qda * arm.axis_sign, axis=-1) ** 2
    return -np.stack(
        [np.sum(arm.lengths * thd2 * np.cos(th), -1), np.sum(arm.lengths * thd2 * np.sin(th), -1)], -1
    )


def com_jacobians(arm: PlanarArm, q: Any) -> np.ndarray:
    """Jacobians of the links' centres of mass.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).

    Returns
    -------
    ndarray, shape (..., N, 2, N)
        ``Jc[i] = d p_ci / dq``; column k is zero for k > i.

    Examples
    --------
    >>> com_jacobians(PlanarArm.default(), [0, 0, 0, 0])[1].round(6).tolist()
    [[0.0, 0.0, 0.0, 0.0], [1.1, 0.3, 0.0, 0.0]]
    """
    _, th = _angles(arm, q)
    n = arm.n
    # a[i, j]: lever of link j in the CoM of link i (l_j for j < i, c_i for j == i, 0 after)
    a = np.tril(np.broadcast_to(arm.lengths, (n, n)), -1) + np.diag(arm.com)
    b = np.diag(arm.com_across)  # the CoM across link i moves with theta_i only
    c, s = np.cos(th)[..., None, :], np.sin(th)[..., None, :]
    sx = -a * s - b * c
    sy = a * c - b * s
    jx = np.flip(np.cumsum(np.flip(sx, -1), -1), -1) * arm.axis_sign
    jy = np.flip(np.cumsum(np.flip(sy, -1), -1), -1) * arm.axis_sign
    return np.stack([jx, jy], axis=-2)


# (singular_values and manipulability document the same parameters: numpydoc, each public function its own)
def singular_values(arm: PlanarArm, q: Any, *, orientation: bool = False) -> np.ndarray:
    """Singular values of the Jacobian, largest first.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).
    orientation : bool, optional
        Use the 3 x N Jacobian.

    Returns
    -------
    ndarray, shape (..., M)
        ``sigma_1 >= ... >= sigma_M >= 0``.

    Examples
    --------
    >>> float(singular_values(PlanarArm.default(), [0, 0, 0, 0])[-1]) < 1e-12
    True
    """
    return np.linalg.svd(jacobian(arm, q, orientation=orientation), compute_uv=False)


# (manipulability and singular_values document the same parameters: numpydoc, each public function its own)
def manipulability(arm: PlanarArm, q: Any, *, orientation: bool = False) -> np.ndarray:
    """Yoshikawa manipulability ``w = sqrt(det(J J^T))``, the product of singular values.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (..., N)
        Joint angles (rad).
    orientation : bool, optional
        Use the 3 x N Jacobian.

    Returns
    -------
    ndarray, shape (...)
        ``w >= 0`` (m^2 for the position task); 0 at a singularity.

    Examples
    --------
    >>> float(manipulability(PlanarArm.default(), [0, 0, 0, 0]))
    0.0
    """
    return np.prod(singular_values(arm, q, orientation=orientation), axis=-1)


_TWIN = "_peintre_spatial_twin"  # the SpatialArm of a PlanarArm, cached on the (frozen) planar instance


def _as_spatial(arm: PlanarArm | SpatialArm) -> SpatialArm:
    """``arm`` itself if spatial, else its planar chain as a :class:`SpatialArm` (cached), else ArgumentTypeError."""
    if type(arm) is SpatialArm:
        return arm
    check_arm(arm)
    try:
        return arm.__dict__[_TWIN]
    except KeyError:
        twin = SpatialArm.from_planar(arm)
        object.__setattr__(arm, _TWIN, twin)
        return twin


def frame_pose(arm: PlanarArm | SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """World pose of a frame of the arm (the tip by default).

    Parameters
    ----------
    arm : SpatialArm or PlanarArm
        The robot (a planar arm is its chain in the plane z = 0, with the frames ``base``, ``link1`` ..
        ``linkN`` and ``tip``).
    q : array_like, shape (..., N)
        Joint positions (rad, or m for a prismatic joint).
    frame : str, optional
        A name of ``arm.frame_names``; default ``arm.tip``.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        The homogeneous transform ``T = [[R, p], [0, 1]]`` of the frame in the world (m).

    Notes
    -----
    ``T = B X_1 J_1(q_1) X_2 J_2(q_2) ... X_k J_k(q_k) F`` with ``B`` the base pose, ``X_i`` joint i's
    placement, ``J_i`` its motion (a rotation about, or a translation along, its axis) and ``F`` the frame's
    placement in body k.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0])
    >>> frame_pose(arm, [np.pi / 2, 0.0])[:3, 3].round(12).tolist()
    [0.0, 2.0, 0.0]
    """
    return _spatial.frame_pose(_as_spatial(arm), q, frame)


def frame_jacobian(arm: PlanarArm | SpatialArm, q: Any, frame: str | None = None) -> np.ndarray:
    """Jacobian of a frame (the tip by default): its origin's velocity, then its angular velocity, in world axes.

    Parameters
    ----------
    arm : SpatialArm or PlanarArm
    q : array_like, shape (..., N)
        Joint positions (rad, or m).
    frame : str, optional
        A name of ``arm.frame_names``; default ``arm.tip``.

    Returns
    -------
    ndarray, shape (..., 6, N)
        ``J`` with ``(pdot, omega) = J qd``: rows 0..2 in m/rad (m/s per rad/s), rows 3..5 dimensionless;
        Pinocchio's ``LOCAL_WORLD_ALIGNED`` Jacobian.

    Notes
    -----
    Column j of a joint below the frame's body: ``(a_j x (p - o_j), a_j)`` for a revolute joint of world axis
    ``a_j`` through ``o_j``, ``(a_j, 0)`` for a prismatic one; zero for the joints beyond the frame.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0])
    >>> frame_jacobian(arm, [0.0, 0.0])[[1, 5]].tolist()  # y velocity, z angular velocity
    [[2.0, 1.0], [1.0, 1.0]]
    """
    return _spatial.frame_jacobian(_as_spatial(arm), q, frame)


def frame_jdot_qd(arm: PlanarArm | SpatialArm, q: Any, qd: Any, frame: str | None = None) -> np.ndarray:
    """``Jdot(q, qd) qd`` of a frame: its acceleration when ``qdd = 0``.

    Parameters
    ----------
    arm : SpatialArm or PlanarArm
    q, qd : array_like, shape (..., N)
        Joint positions (rad, or m) and velocities (rad/s, or m/s), broadcast together.
    frame : str, optional
        A name of ``arm.frame_names``; default ``arm.tip``.

    Returns
    -------
    ndarray, shape (..., 6)
        The classical linear acceleration of the frame's origin (m/s^2), then the angular acceleration
        (rad/s^2), world axes, at ``qdd = 0``.

    Notes
    -----
    ``(pddot, omegadot) = J qdd + Jdot qd``, with :func:`frame_jacobian`'s ``J``.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0], [1.0])
    >>> frame_jdot_qd(arm, [0.0], [2.0])[:3].round(12).tolist()  # centripetal: -l w^2 along x
    [-4.0, 0.0, 0.0]
    """
    return _spatial.frame_jdot_qd(_as_spatial(arm), q, qd, frame)
