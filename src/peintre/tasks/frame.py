"""Spatial tasks: a frame's position, orientation or pose, and one frame relative to another.

Each task reads the arm's compiled frame kinematics (:func:`peintre.frame_pose`, :func:`peintre.frame_jacobian`,
:func:`peintre.kinematics.frame_jdot_qd`: linear rows, then angular, world axes). The orientation error is on
SO(3), by the logarithm map: ``e_R = log(R_d R^T)`` (world axes), never a difference of angles. A planar arm is
taken as its chain in the plane z = 0 (``SpatialArm.from_planar``: frames ``base``, ``link1`` .. ``linkN``,
``tip``), as the frame kinematics take it.

These tasks have no compiled form (the compiled CLIK kernels are planar): they run in the Python engine, as
:func:`peintre.engine.decide` says by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, ConfigError, ShapeError
from ..kinematics import _as_spatial, frame_jacobian, frame_jdot_qd, frame_pose
from .base import Task, TaskForm, check_gain
from .rotations import rotation_matrix, so3_log

__all__ = ["FrameTask", "FramePositionTask", "FrameOrientationTask", "FramePoseTask", "RelativeFrameTask"]


class _HeldPoint:
    """A constant position (m) as a path: ``evaluate(t) -> (p, 0, 0)``."""

    def __init__(self, p: np.ndarray) -> None:
        self.point = p

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape = np.shape(t) + (3,)
        return np.broadcast_to(self.point, shape).copy(), np.zeros(shape), np.zeros(shape)

    def __repr__(self) -> str:
        return f"({', '.join(f'{x:g}' for x in self.point)})"


class _HeldRotation:
    """A constant rotation as a path: ``evaluate(t) -> (R, 0, 0)``."""

    def __init__(self, R: np.ndarray) -> None:
        self.rotation = R

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape = np.shape(t)
        return np.broadcast_to(self.rotation, shape + (3, 3)).copy(), np.zeros(shape + (3,)), np.zeros(shape + (3,))

    def __repr__(self) -> str:
        return f"R(rotvec={np.round(so3_log(self.rotation), 6).tolist()})"


def _position_path(target: Any, key: str) -> Any:
    if callable(getattr(target, "evaluate", None)):
        return target
    try:
        p = np.array(target, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"expected a point (3,) in m or a path with evaluate(t) -> (p, v, a), got "
                                f"{target!r}", key=key, value=target) from exc
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ShapeError(f"expected a finite point of shape (3,) (m), got shape {p.shape}", key=key)
    return _HeldPoint(p)


def _rotation_path(target: Any, key: str) -> Any:
    if callable(getattr(target, "evaluate", None)):
        return target
    return _HeldRotation(rotation_matrix(target, key))


def _pose_paths(target: Any, key: str) -> tuple[Any, Any]:
    """``(position path, orientation path)`` of a pose target: a PosePath-like object or a 4 x 4 transform."""
    pos, rot = getattr(target, "position", None), getattr(target, "orientation", None)
    if callable(getattr(pos, "evaluate", None)) and callable(getattr(rot, "evaluate", None)):
        return pos, rot
    try:
        T = np.array(target, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"expected a 4 x 4 pose or a PosePath, got {target!r}", key=key,
                                value=target) from exc
    if T.shape != (4, 4) or not np.all(np.isfinite(T)) or np.abs(T[3] - (0, 0, 0, 1)).max() > 0:
        raise ShapeError(f"expected a finite 4 x 4 pose (last row 0 0 0 1), got shape {T.shape}", key=key)
    return _HeldPoint(T[:3, 3].copy()), _HeldRotation(rotation_matrix(T[:3, :3], key))


def _duration(*paths: Any) -> float | None:
    ds = [getattr(p, "duration", None) for p in paths]
    ds = [float(d) for d in ds if d is not None]
    return max(ds) if ds else None


def _frame_name(frame: Any, key: str) -> str | None:
    if frame is not None and not isinstance(frame, str):
        raise ArgumentTypeError(f"expected a frame name (str) or None (the tip), got {frame!r}", key=key,
                                value=frame)
    return frame


class FrameTask(Task):
    """The base of the spatial tasks: a named frame of the arm (the tip by default), validated by :meth:`check`.

    It declares no compiled form: the compiled CLIK kernels are planar, so these tasks run in the Python engine
    (:meth:`engine_reason` says so by name).
    """

    label = "frame"
    #: The task's frame (None: the arm's tip).
    frame: str | None = None

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """Declared: none (the compiled CLIK kernels are planar)."""
        del times
        return None

    def engine_reason(self) -> str | None:
        """``"<Class> has no compiled form (...)"``: a spatial task always runs in the Python engine."""
        return f"{type(self).__name__} has no compiled form (the compiled CLIK kernels are planar)"

    def _frames(self) -> tuple[str | None, ...]:
        return (self.frame,)

    def check(self, arm: Any) -> None:
        """Raise an :class:`~peintre.errors.UnknownNameError` naming the known frames if a frame is not ``arm``'s.

        A :class:`~peintre.PlanarArm` is checked as its spatial chain (frames ``base``, ``link1`` .., ``tip``).
        """
        spatial = _as_spatial(arm)
        for name in self._frames():
            if name is not None:
                spatial.frame(name)  # raises UnknownNameError naming arm.frame_names

    @property
    def duration(self) -> float | None:
        """Duration of the task's path (s), when it has one."""
        return _duration(*self._paths())

    def _paths(self) -> tuple[Any, ...]:
        return ()

    def _where(self) -> str:
        return "tip" if self.frame is None else repr(self.frame)

    def _at(self, path: Any, ta: np.ndarray) -> Any:
        """``path.evaluate(ta)``, remembered for the last scalar time of each path: a loop asks the reference and
        the error at the same t (a memo of a function of t alone; no state of the run is kept)."""
        if ta.ndim:
            return path.evaluate(ta)
        memo = self.__dict__.setdefault("_memo", {})
        hit = memo.get(id(path))
        t = float(ta)
        if hit is not None and hit[0] == t:
            return hit[1]
        out = tuple(np.asarray(x, dtype=float) for x in path.evaluate(ta))
        for x in out:
            x.setflags(write=False)  # shared by the calls at this t
        memo[id(path)] = (t, out)
        return out


class FramePositionTask(FrameTask):
    """A frame's origin follows a point or a path (3 rows, world axes).

    Parameters
    ----------
    target : array_like, shape (3,), or object with ``evaluate(t) -> (p, v, a)``
        A fixed point (m), or a path such as :class:`~peintre.tasks.paths3d.Circle3D` (m, m/s, m/s^2, each
        ``t.shape + (3,)``).
    frame : str, optional
        A name of ``arm.frame_names``; default the arm's tip.
    gain : float, optional
        CLIK gain K (1/s). Default 10.

    Notes
    -----
    ``x(q) = p(q)``, the frame's origin in the world; ``J = J_v`` (rows 0..2 of :func:`peintre.frame_jacobian`);
    ``Jdot qd`` the origin's acceleration at ``qdd = 0``; ``e = p_d(t) - p(q)``, the level ``J qd = v_d + K e``.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> task = FramePositionTask([1.0, 1.0, 0.0], gain=2.0)
    >>> J, v = task.level(PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0]), 0.0, [0.0, 0.0])
    >>> J.shape, v.round(12).tolist()
    ((3, 2), [-2.0, 2.0, 0.0])
    """

    label = "frame-position"

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """Declared: none (the compiled CLIK kernels are planar)."""
        del times
        return None

    def __init__(self, target: Any, *, frame: str | None = None, gain: float = 10.0):
        self.path = _position_path(target, "target")
        self.frame = _frame_name(frame, "frame")
        self.gain = check_gain(gain)

    @property
    def dim(self) -> int:
        return 3

    def _paths(self) -> tuple[Any, ...]:
        return (self.path,)

    def value(self, arm: Any, q: Any) -> np.ndarray:
        """The frame's origin ``p(q)`` (m), shape (..., 3)."""
        return frame_pose(arm, q, self.frame)[..., :3, 3]

    def jacobian(self, arm: Any, q: Any) -> np.ndarray:
        """``dp/dq``, shape (..., 3, N)."""
        return frame_jacobian(arm, q, self.frame)[..., :3, :]

    def jacobian_dot_qd(self, arm: Any, q: Any, qd: Any) -> np.ndarray:
        """``Jdot qd`` (m/s^2), shape (..., 3)."""
        return frame_jdot_qd(arm, q, qd, self.frame)[..., :3]

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = (np.asarray(x, dtype=float) for x in self._at(self.path, np.asarray(t, dtype=float)))
        return p, v, a

    def __repr__(self) -> str:
        return f"FramePositionTask({self.path!r}, frame={self._where()}, gain={self.gain:g})"


class FrameOrientationTask(FrameTask):
    """A frame's orientation follows a rotation or an orientation path (3 rows, world axes).

    Parameters
    ----------
    target : array_like, shape (3, 3), or object with ``evaluate(t) -> (R, omega, omegadot)``
        A fixed rotation, or a path such as :class:`~peintre.tasks.paths3d.Slerp` (``R`` of ``t.shape + (3,
        3)``; angular velocity and acceleration in world axes, rad/s and rad/s^2).
    frame : str, optional
        A name of ``arm.frame_names``; default the arm's tip.
    gain : float, optional
        CLIK gain K (1/s). Default 10.

    Notes
    -----
    ``e = log(R_d(t) R(q)^T)`` (rad, world axes; :func:`~peintre.tasks.rotations.so3_log`, robust near 0 and
    pi); ``J = J_omega`` (rows 3..5 of :func:`peintre.frame_jacobian`: ``omega = J qd``); ``Jdot qd`` the
    angular acceleration at ``qdd = 0``; the level ``J qd = omega_d + K e``, under which ``e`` decays as
    ``edot = -K e`` to first order. :meth:`value` is the rotation vector ``log(R(q))`` (a chart, for records:
    ``J`` is the angular-velocity Jacobian, not its derivative) and :meth:`reference` gives ``log(R_d)``.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> half = np.diag([-1.0, -1.0, 1.0])  # a half turn about z
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0])
    >>> FrameOrientationTask(half).error(arm, 0.0, [np.pi / 2, 0.0]).round(12).tolist()
    [0.0, 0.0, 1.570796326795]
    """

    label = "frame-orientation"

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """Declared: none (the compiled CLIK kernels are planar)."""
        del times
        return None

    def __init__(self, target: Any, *, frame: str | None = None, gain: float = 10.0):
        self.path = _rotation_path(target, "target")
        self.frame = _frame_name(frame, "frame")
        self.gain = check_gain(gain)

    @property
    def dim(self) -> int:
        return 3

    def _paths(self) -> tuple[Any, ...]:
        return (self.path,)

    def rotation(self, arm: Any, q: Any) -> np.ndarray:
        """The frame's rotation ``R(q)`` (world axes), shape (..., 3, 3)."""
        return frame_pose(arm, q, self.frame)[..., :3, :3]

    def value(self, arm: Any, q: Any) -> np.ndarray:
        """The rotation vector ``log(R(q))`` (rad), shape (..., 3)."""
        return so3_log(self.rotation(arm, q))

    def jacobian(self, arm: Any, q: Any) -> np.ndarray:
        """The angular-velocity Jacobian ``J_omega`` (world axes), shape (..., 3, N)."""
        return frame_jacobian(arm, q, self.frame)[..., 3:, :]

    def jacobian_dot_qd(self, arm: Any, q: Any, qd: Any) -> np.ndarray:
        """``Jdot qd`` (rad/s^2), shape (..., 3)."""
        return frame_jdot_qd(arm, q, qd, self.frame)[..., 3:]

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``log(R_d(t))``, ``omega_d(t)``, ``omegadot_d(t)``, each ``t.shape + (3,)``."""
        R, w, wd = (np.asarray(x, dtype=float) for x in self._at(self.path, np.asarray(t, dtype=float)))
        return so3_log(R), w, wd

    def error(self, arm: Any, t: Any, q: Any) -> np.ndarray:
        """``log(R_d(t) R(q)^T)`` (rad, world axes), shape (..., 3)."""
        Rd = np.asarray(self._at(self.path, np.asarray(t, dtype=float))[0], dtype=float)
        R = self.rotation(arm, q)
        return so3_log(Rd @ np.swapaxes(R, -1, -2))

    def __repr__(self) -> str:
        return f"FrameOrientationTask({self.path!r}, frame={self._where()}, gain={self.gain:g})"


class FramePoseTask(FrameTask):
    """A frame's pose follows a pose or a pose path: 6 rows, position then orientation (world axes).

    Parameters
    ----------
    target : array_like, shape (4, 4), or :class:`~peintre.tasks.paths3d.PosePath`
        A fixed pose ``[[R, p], [0, 1]]`` (m), or a path with ``position`` and ``orientation`` paths.
    frame : str, optional
        A name of ``arm.frame_names``; default the arm's tip.
    gain : float, optional
        CLIK gain K (1/s), on both parts. Default 10.

    Notes
    -----
    ``e = (p_d - p, log(R_d R^T))`` (m, rad); ``J`` is :func:`peintre.frame_jacobian` (6 x N, the same row
    order), ``Jdot qd`` is :func:`peintre.kinematics.frame_jdot_qd`; the level ``J qd = (v_d, omega_d) + K e``.
    :meth:`value` is ``(p, log(R))``, :meth:`reference` ``(p_d, log(R_d))`` and the twist and its derivative.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0])
    >>> task = FramePoseTask(np.eye(4))
    >>> task.dim, task.error(arm, 0.0, [0.0, 0.0]).round(12).tolist()
    (6, [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    """

    label = "frame-pose"

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """Declared: none (the compiled CLIK kernels are planar)."""
        del times
        return None

    def __init__(self, target: Any, *, frame: str | None = None, gain: float = 10.0):
        self.position, self.orientation = _pose_paths(target, "target")
        self.frame = _frame_name(frame, "frame")
        self.gain = check_gain(gain)

    @property
    def dim(self) -> int:
        return 6

    def _paths(self) -> tuple[Any, ...]:
        return (self.position, self.orientation)

    def value(self, arm: Any, q: Any) -> np.ndarray:
        """``(p(q), log(R(q)))`` (m, rad), shape (..., 6)."""
        T = frame_pose(arm, q, self.frame)
        return np.concatenate([T[..., :3, 3], so3_log(T[..., :3, :3])], -1)

    def jacobian(self, arm: Any, q: Any) -> np.ndarray:
        """:func:`peintre.frame_jacobian`, shape (..., 6, N)."""
        return frame_jacobian(arm, q, self.frame)

    def jacobian_dot_qd(self, arm: Any, q: Any, qd: Any) -> np.ndarray:
        """:func:`peintre.kinematics.frame_jdot_qd`, shape (..., 6)."""
        return frame_jdot_qd(arm, q, qd, self.frame)

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p_d, log(R_d))``, ``(v_d, omega_d)``, ``(a_d, omegadot_d)``, each ``t.shape + (6,)``."""
        ta = np.asarray(t, dtype=float)
        p, v, a = (np.asarray(x, dtype=float) for x in self._at(self.position, ta))
        R, w, wd = (np.asarray(x, dtype=float) for x in self._at(self.orientation, ta))
        return np.concatenate([p, so3_log(R)], -1), np.concatenate([v, w], -1), np.concatenate([a, wd], -1)

    def error(self, arm: Any, t: Any, q: Any) -> np.ndarray:
        """``(p_d - p, log(R_d R^T))`` (m, rad), shape (..., 6)."""
        ta = np.asarray(t, dtype=float)
        p_d = np.asarray(self._at(self.position, ta)[0], dtype=float)
        R_d = np.asarray(self._at(self.orientation, ta)[0], dtype=float)
        T = frame_pose(arm, q, self.frame)
        return np.concatenate([p_d - T[..., :3, 3], so3_log(R_d @ np.swapaxes(T[..., :3, :3], -1, -2))], -1)

    def __repr__(self) -> str:
        return (f"FramePoseTask(position={self.position!r}, orientation={self.orientation!r}, "
                f"frame={self._where()}, gain={self.gain:g})")


class RelativeFrameTask(FrameTask):
    """Frame A's position and/or orientation expressed in frame B (both frames of the arm).

    Parameters
    ----------
    frame : str or None
        Frame A (None: the arm's tip).
    relative_to : str
        Frame B.
    position : array_like, shape (3,), or object with ``evaluate(t) -> (p, v, a)``, optional
        A's origin in B's frame (m, B's axes), fixed or a path.
    rotation : array_like, shape (3, 3), or object with ``evaluate(t) -> (R, omega, omegadot)``, optional
        A's rotation in B, ``R_B^T R_A`` (the angular velocity of a path in B's axes). At least one of the two.
    gain : float, optional
        CLIK gain K (1/s). Default 10.

    Notes
    -----
    With ``d = p_A - p_B``: ``x_p = R_B^T d``; ``J_p = R_B^T (J_vA - J_vB + [d]x J_wB)``;
    ``Jdot qd_p = R_B^T (dddot - wdot_B x d - 2 w_B x ddot + w_B x (w_B x d))`` with ``ddot = J_vA qd - J_vB qd``
    and ``dddot`` the difference of the origins' accelerations at ``qdd = 0``. ``R_rel = R_B^T R_A``,
    ``Rdot_rel = [w_rel]x R_rel`` with ``w_rel = R_B^T (w_A - w_B) = J_r qd``, ``J_r = R_B^T (J_wA - J_wB)``,
    ``Jdot qd_r = R_B^T (wdot_A - wdot_B - w_B x (w_A - w_B))``; the errors are ``p_d - x_p`` and
    ``log(R_d R_rel^T)`` (B's axes). Rows: position (3) then orientation (3), as given.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = PlanarArm.from_bars([1.0, 1.0], [1.0, 1.0])
    >>> task = RelativeFrameTask("tip", relative_to="link2", position=[1.0, 0.0, 0.0])
    >>> task.dim, task.value(arm, [0.3, 0.0]).round(12).tolist()
    (3, [1.0, 0.0, 0.0])
    """

    label = "relative-frame"

    def compiled_form(self, times: np.ndarray) -> TaskForm | None:
        """Declared: none (the compiled CLIK kernels are planar)."""
        del times
        return None

    def __init__(self, frame: str | None, *, relative_to: str, position: Any = None, rotation: Any = None,
                 gain: float = 10.0):
        self.frame = _frame_name(frame, "frame")
        if not isinstance(relative_to, str):
            raise ArgumentTypeError(f"expected a frame name (str), got {relative_to!r}",
                                    key="relative_to", value=relative_to)
        self.relative_to = relative_to
        if position is None and rotation is None:
            raise ConfigError("give position=, rotation= or both (what of frame A to hold in frame B)",
                              key="position")
        self.position = None if position is None else _position_path(position, "position")
        self.rotation = None if rotation is None else _rotation_path(rotation, "rotation")
        self.gain = check_gain(gain)

    @property
    def dim(self) -> int:
        return 3 * ((self.position is not None) + (self.rotation is not None))

    def _frames(self) -> tuple[str | None, ...]:
        return (self.frame, self.relative_to)

    def _paths(self) -> tuple[Any, ...]:
        return tuple(p for p in (self.position, self.rotation) if p is not None)

    def _parts(self, arm: Any, q: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        Ta, Tb = frame_pose(arm, q, self.frame), frame_pose(arm, q, self.relative_to)
        return Ta[..., :3, 3], Ta[..., :3, :3], Tb[..., :3, 3], Tb[..., :3, :3]

    def relative_pose(self, arm: Any, q: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(R_B^T (p_A - p_B), R_B^T R_A)``: A's origin (m) and rotation in B, shapes (..., 3) and (..., 3, 3)."""
        pa, Ra, pb, Rb = self._parts(arm, q)
        RbT = np.swapaxes(Rb, -1, -2)
        return (RbT @ (pa - pb)[..., None])[..., 0], RbT @ Ra

    def value(self, arm: Any, q: Any) -> np.ndarray:
        """A's origin in B (m) and/or ``log(R_B^T R_A)`` (rad), shape (..., dim)."""
        p, R = self.relative_pose(arm, q)
        out = ([p] if self.position is not None else []) + ([so3_log(R)] if self.rotation is not None else [])
        return np.concatenate(out, -1)

    def jacobian(self, arm: Any, q: Any) -> np.ndarray:
        """``(J_p; J_r)`` of the Notes, shape (..., dim, N)."""
        pa, _, pb, Rb = self._parts(arm, q)
        Ja, Jb = frame_jacobian(arm, q, self.frame), frame_jacobian(arm, q, self.relative_to)
        RbT = np.swapaxes(Rb, -1, -2)
        out = []
        if self.position is not None:
            d = pa - pb
            cross = np.cross(d[..., None, :], np.swapaxes(Jb[..., 3:, :], -1, -2))  # d x (column of J_wB)
            out.append(RbT @ (Ja[..., :3, :] - Jb[..., :3, :] + np.swapaxes(cross, -1, -2)))
        if self.rotation is not None:
            out.append(RbT @ (Ja[..., 3:, :] - Jb[..., 3:, :]))
        return np.concatenate(out, -2)

    def jacobian_dot_qd(self, arm: Any, q: Any, qd: Any) -> np.ndarray:
        """``Jdot qd`` of the Notes (m/s^2, rad/s^2), shape (..., dim)."""
        pa, _, pb, Rb = self._parts(arm, q)
        qda = np.asarray(qd, dtype=float)
        Ja, Jb = frame_jacobian(arm, q, self.frame), frame_jacobian(arm, q, self.relative_to)
        aa, ab = frame_jdot_qd(arm, q, qda, self.frame), frame_jdot_qd(arm, q, qda, self.relative_to)
        va, vb = (Ja @ qda[..., None])[..., 0], (Jb @ qda[..., None])[..., 0]
        wb = vb[..., 3:]
        RbT = np.swapaxes(Rb, -1, -2)
        out = []
        if self.position is not None:
            d, dd, ddd = pa - pb, va[..., :3] - vb[..., :3], aa[..., :3] - ab[..., :3]
            acc = ddd - np.cross(ab[..., 3:], d) - 2.0 * np.cross(wb, dd) + np.cross(wb, np.cross(wb, d))
            out.append((RbT @ acc[..., None])[..., 0])
        if self.rotation is not None:
            dw = va[..., 3:] - wb
            out.append((RbT @ (aa[..., 3:] - ab[..., 3:] - np.cross(wb, dw))[..., None])[..., 0])
        return np.concatenate(out, -1)

    def reference(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The targets in B (``log(R_d)`` for a rotation), their velocities and accelerations: ``t.shape + (dim,)``."""
        ta = np.asarray(t, dtype=float)
        parts = []
        if self.position is not None:
            parts.append(tuple(np.asarray(x, dtype=float) for x in self._at(self.position, ta)))
        if self.rotation is not None:
            R, w, wd = (np.asarray(x, dtype=float) for x in self._at(self.rotation, ta))
            parts.append((so3_log(R), w, wd))
        return tuple(np.concatenate([p[i] for p in parts], -1) for i in range(3))  # type: ignore[return-value]

    def error(self, arm: Any, t: Any, q: Any) -> np.ndarray:
        """``p_d - R_B^T (p_A - p_B)`` and/or ``log(R_d (R_B^T R_A)^T)``, shape (..., dim)."""
        ta = np.asarray(t, dtype=float)
        p, R = self.relative_pose(arm, q)
        out = []
        if self.position is not None:
            out.append(np.asarray(self._at(self.position, ta)[0], dtype=float) - p)
        if self.rotation is not None:
            Rd = np.asarray(self._at(self.rotation, ta)[0], dtype=float)
            out.append(so3_log(Rd @ np.swapaxes(R, -1, -2)))
        return np.concatenate(out, -1)

    def __repr__(self) -> str:
        what = ", ".join(f"{k}={v!r}" for k, v in (("position", self.position), ("rotation", self.rotation))
                         if v is not None)
        return (f"RelativeFrameTask({self._where()}, relative_to={self.relative_to!r}, {what}, "
                f"gain={self.gain:g})")

