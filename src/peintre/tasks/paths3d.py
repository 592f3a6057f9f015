"""Paths in 3-D with analytic derivatives, vectorised over time (the spatial counterparts of
:mod:`peintre.trajectory`).

Positions: :class:`Circle3D` (a circle in any plane), :class:`Line3D`, :class:`Spline3D` (a C2 cubic spline
through points); each ``evaluate(t)`` returns position (m), velocity (m/s) and acceleration (m/s^2), each
``t.shape + (3,)``. Orientations: :class:`HeldOrientation` and :class:`Slerp`; each ``evaluate(t)`` returns the
rotation ``R`` (``t.shape + (3, 3)``), the angular velocity and the angular acceleration in world axes
(rad/s, rad/s^2, ``t.shape + (3,)``). :class:`PosePath` joins one of each. Before 0 and after T a path holds
its end point at rest, as :mod:`peintre.trajectory`'s do; the timing laws are :class:`~peintre.TimingLaw`'s.

This module lives in the tasks room (rank 4, as :mod:`peintre.trajectory`), beside the tasks that read it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import finite_vector, positive_scalar, real_number
from ..errors import ConfigError, ShapeError, UnknownNameError
from ..trajectory import TimingLaw, _times, circle_phase, on_circle
from .rotations import rotation_matrix, so3_exp, so3_log

__all__ = ["Circle3D", "Line3D", "Spline3D", "HeldOrientation", "Slerp", "PosePath"]


def _timing(timing: str | TimingLaw) -> TimingLaw:
    return timing if isinstance(timing, TimingLaw) else TimingLaw(timing)


def _unit(v: Any, key: str) -> np.ndarray:
    a = finite_vector(v, 3, key)
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise ConfigError(f"expected a non-zero vector, got {a.tolist()}", key=key, value=a.tolist())
    return a / norm


@dataclass(frozen=True)
class Circle3D:
    """A circle in any plane, ``r(t) = c + R (cos phi(t) u + sin phi(t) v)``.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre c (m).
    radius : float
        Radius R (m).
    duration : float
        T (s).
    normal : array_like, shape (3,), optional
        The plane's normal n (normalised here); the circle turns counter-clockwise about it. Then ``u`` is
        the world z axis projected on the plane (the world x axis when ``|n . z| > 0.9``), ``v = n x u``.
    axes : pair of array_like, shape (3,) each, optional
        The in-plane axes ``(u, v)`` instead of ``normal`` (orthogonal to 1e-9, normalised here; ``n = u x v``).
    phi0 : float, optional
        Start angle (rad) from ``u``. Default 0.
    turns : float, optional
        Number of turns. Default 1.
    timing : str or TimingLaw, optional
        Law of ``phi(t) = phi0 + 2 pi turns s(t / T)``. Default ``"linear"``.

    Notes
    -----
    ``rdot = R phidot (-sin phi u + cos phi v)``,
    ``rddot = R phiddot (-sin phi u + cos phi v) - R phidot^2 (cos phi u + sin phi v)``.

    Examples
    --------
    >>> c = Circle3D((0.5, 0.0, 0.5), 0.1, 4.0, axes=((0, 1, 0), (0, 0, 1)))  # the plane x = 0.5
    >>> r, rd, rdd = c.evaluate([0.0, 1.0])
    >>> r.round(12).tolist(), rd[0].round(6).tolist()
    ([[0.5, 0.1, 0.5], [0.5, 0.0, 0.6]], [0.0, 0.0, 0.15708])
    """

    center: Any
    radius: float
    duration: float
    normal: Any = None
    axes: Any = None
    phi0: float = 0.0
    turns: float = 1.0
    timing: Any = "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_vector(self.center, 3, "center"))
        positive_scalar(self.radius, "radius")
        positive_scalar(self.duration, "duration")
        positive_scalar(self.turns, "turns")
        if not math.isfinite(real_number(self.phi0, "phi0")):
            raise ShapeError(f"phi0: expected a finite angle (rad), got {self.phi0!r}")
        if (self.normal is None) == (self.axes is None):
            raise ConfigError("give the plane by its normal or by its two in-plane axes (one of them)", key="normal")
        if self.normal is not None:
            n = _unit(self.normal, "normal")
            ref = np.array([1.0, 0.0, 0.0]) if abs(n[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
            u = ref - (ref @ n) * n
            u /= np.linalg.norm(u)
            v = np.cross(n, u)
        else:
            try:
                u_, v_ = self.axes
            except (TypeError, ValueError) as exc:
                raise ShapeError(f"expected two vectors (u, v), got {self.axes!r}", key="axes") from exc
            u, v = _unit(u_, "axes[0]"), _unit(v_, "axes[1]")
            if abs(float(u @ v)) > 1e-9:
                raise ConfigError(f"expected orthogonal in-plane axes, got u . v = {float(u @ v):.3g}",
                                  key="axes")
            n = np.cross(u, v)
        for name, a in (("normal", n), ("u", u), ("v", v)):
            a.setflags(write=False)
            object.__setattr__(self, f"_{name}", a)
        object.__setattr__(self, "timing", _timing(self.timing))

    @property
    def plane(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(u, v, n)``: the in-plane axes and the normal (unit vectors, shape (3,) each)."""
        return self._u, self._v, self._normal  # type: ignore[attr-defined]

    @property
    def closed(self) -> bool:
        """True when the path ends where it starts (a whole number of turns)."""
        return float(self.turns).is_integer()

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (3,)``."""
        t = _times(t)
        phi, phid, phidd = circle_phase(self.timing, t, self.duration, self.turns, self.phi0)
        u, v, _ = self.plane
        c, sn = np.cos(phi)[..., None], np.sin(phi)[..., None]
        return on_circle(self.center, self.radius, c * u + sn * v, -sn * u + c * v, phid, phidd)


@dataclass(frozen=True)
class Line3D:
    """A straight segment ``r(t) = p0 + (p1 - p0) s(t / T)``.

    Parameters
    ----------
    start, end : array_like, shape (3,)
        End points (m).
    duration : float
        T (s).
    timing : str or TimingLaw, optional
        Default ``"quintic"`` (rest to rest).

    Notes
    -----
    ``rdot = (p1 - p0) s' / T``, ``rddot = (p1 - p0) s'' / T^2``.

    Examples
    --------
    >>> r, rd, rdd = Line3D((0, 0, 0), (0, 0, 1), 2.0).evaluate([1.0])
    >>> r.tolist(), rd.tolist()
    ([[0.0, 0.0, 0.5]], [[0.0, 0.0, 0.9375]])
    """

    start: Any
    end: Any
    duration: float
    timing: Any = "quintic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_vector(self.start, 3, "start"))
        object.__setattr__(self, "end", finite_vector(self.end, 3, "end"))
        positive_scalar(self.duration, "duration")
        object.__setattr__(self, "timing", _timing(self.timing))

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (3,)``."""
        t = _times(t)
        T = float(self.duration)
        s, sd, sdd = self.timing.evaluate(t / T)
        d = self.end - self.start
        return self.start + s[..., None] * d, (sd / T)[..., None] * d, (sdd / T**2)[..., None] * d


#: The end conditions of :class:`Spline3D` (scipy's ``CubicSpline`` ``bc_type``).
SPLINE_ENDS = ("clamped", "natural", "not-a-knot")


@dataclass(frozen=True)
class Spline3D:
    """A C2 cubic spline through points, ``r(t_k) = p_k`` (scipy's ``CubicSpline``).

    Parameters
    ----------
    points : array_like, shape (K, 3)
        The points passed through (m), K >= 2.
    duration : float
        T (s): the last point's time.
    times : array_like, shape (K,), optional
        The times of the points (s), strictly increasing from 0 to ``duration``. Default evenly spaced.
    ends : {"clamped", "natural", "not-a-knot"}, optional
        End conditions: ``clamped`` starts and ends at rest (zero velocity), ``natural`` with zero
        acceleration. Default ``"clamped"``.

    Notes
    -----
    A cubic on each interval, continuous with its first and second derivatives at the points; ``evaluate``
    returns the spline and its analytic first and second derivatives. Outside ``[0, T]`` it holds the end
    points at rest.

    Examples
    --------
    >>> s = Spline3D([(0, 0, 0), (1, 1, 0), (2, 0, 1)], 2.0)
    >>> r, rd, rdd = s.evaluate([0.0, 1.0, 2.0])
    >>> r.round(12).tolist(), rd[0].tolist()
    ([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 1.0]], [0.0, 0.0, 0.0])
    """

    points: Any
    duration: float
    times: Any = None
    ends: str = "clamped"

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline  # imported when a spline is built (scipy is heavy at import)

        try:
            P = np.array(self.points, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"expected (K, 3) numbers, got {self.points!r}", key="points") from exc
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2 or not np.all(np.isfinite(P)):
            raise ShapeError(f"expected a finite (K, 3) array with K >= 2, got shape {P.shape}", key="points")
        T = positive_scalar(self.duration, "duration")
        if self.ends not in SPLINE_ENDS:
            raise UnknownNameError(f"expected one of {', '.join(SPLINE_ENDS)}, got {self.ends!r}", key="ends",
                                   value=self.ends)
        tk = np.linspace(0.0, T, P.shape[0]) if self.times is None else finite_vector(self.times, P.shape[0], "times")
        if abs(tk[0]) > 0 or abs(tk[-1] - T) > 1e-12 * T or np.any(np.diff(tk) <= 0):
            raise ConfigError(f"expected strictly increasing times from 0 to duration = {T:g} s, got "
                              f"{tk.tolist()}", key="times")
        P.setflags(write=False)
        object.__setattr__(self, "points", P)
        object.__setattr__(self, "times", tk)
        bc = "clamped" if self.ends == "clamped" else ("natural" if self.ends == "natural" else "not-a-knot")
        if P.shape[0] == 2 and bc == "not-a-knot":
            bc = "natural"  # two points: a straight line either way
        object.__setattr__(self, "_spline", CubicSpline(tk, P, axis=0, bc_type=bc))

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (3,)``."""
        t = _times(t)
        T = float(self.duration)
        x = np.clip(t, 0.0, T)
        sp = self._spline  # type: ignore[attr-defined]
        inside = ((t >= 0.0) & (t <= T))[..., None]
        return sp(x), np.where(inside, sp(x, 1), 0.0), np.where(inside, sp(x, 2), 0.0)


@dataclass(frozen=True)
class HeldOrientation:
    """A constant orientation ``R(t) = R0`` (angular velocity and acceleration zero).

    Parameters
    ----------
    rotation : array_like, shape (3, 3)
        The rotation matrix held (world axes).
    duration : float, optional
        T (s), when the path has one (read by :func:`peintre.simulate_kinematic` as a default duration).

    Examples
    --------
    >>> R, w, wd = HeldOrientation(np.eye(3)).evaluate([0.0, 1.0])
    >>> R.shape, w.tolist()
    ((2, 3, 3), [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    """

    rotation: Any
    duration: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation", rotation_matrix(self.rotation, "rotation"))
        if self.duration is not None:
            positive_scalar(self.duration, "duration")

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``R`` (``t.shape + (3, 3)``), angular velocity and acceleration (``t.shape + (3,)``, zero)."""
        t = _times(t)
        R = np.broadcast_to(self.rotation, t.shape + (3, 3)).copy()
        return R, np.zeros(t.shape + (3,)), np.zeros(t.shape + (3,))


@dataclass(frozen=True)
class Slerp:
    """The shortest rotation from ``R0`` to ``R1``: ``R(t) = exp(s(t / T) [w]x) R0``, ``w = log(R1 R0^T)``.

    Parameters
    ----------
    start, end : array_like, shape (3, 3)
        The rotations ``R0`` and ``R1`` (world axes).
    duration : float
        T (s).
    timing : str or TimingLaw, optional
        Default ``"quintic"`` (rest to rest); ``"linear"`` turns at the constant angular speed ``|w| / T``.

    Notes
    -----
    A turn about one fixed world axis ``w / |w|`` (spherical linear interpolation):
    ``omega = w s' / T``, ``omegadot = w s'' / T^2`` (world axes). ``|w| <= pi``; for a half turn
    (``|w| = pi``) the axis is one of the two of :func:`~peintre.tasks.rotations.so3_log`.

    Examples
    --------
    >>> R1 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # a quarter turn about z
    >>> R, w, wd = Slerp(np.eye(3), R1, 1.0, timing="linear").evaluate([0.5])
    >>> w.round(12).tolist()
    [[0.0, 0.0, 1.570796326795]]
    """

    start: Any
    end: Any
    duration: float
    timing: Any = "quintic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", rotation_matrix(self.start, "start"))
        object.__setattr__(self, "end", rotation_matrix(self.end, "end"))
        positive_scalar(self.duration, "duration")
        object.__setattr__(self, "timing", _timing(self.timing))
        w = so3_log(self.end @ self.start.T)
        w.setflags(write=False)
        object.__setattr__(self, "_w", w)

    @property
    def rotation_vector(self) -> np.ndarray:
        """``w = log(R1 R0^T)`` (rad, world axes), shape (3,)."""
        return self._w  # type: ignore[attr-defined]

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``R`` (``t.shape + (3, 3)``), angular velocity (rad/s) and acceleration (rad/s^2) (``t.shape + (3,)``)."""
        t = _times(t)
        T = float(self.duration)
        s, sd, sdd = self.timing.evaluate(t / T)
        w = self.rotation_vector
        R = so3_exp(s[..., None] * w) @ self.start
        return R, (sd / T)[..., None] * w, (sdd / T**2)[..., None] * w


@dataclass(frozen=True)
class PosePath:
    """A pose path: a position path and an orientation path run together.

    Parameters
    ----------
    position : object with ``evaluate(t) -> (p, v, a)``
        E.g. :class:`Circle3D`; each ``t.shape + (3,)`` (m, m/s, m/s^2).
    orientation : object with ``evaluate(t) -> (R, omega, omegadot)``
        E.g. :class:`HeldOrientation`, :class:`Slerp`; ``R`` of ``t.shape + (3, 3)``, the others (rad/s,
        rad/s^2, world axes) ``t.shape + (3,)``.

    Notes
    -----
    ``evaluate(t)`` gives the pose ``T = [[R, p], [0, 1]]`` and the twist ``(v, omega)`` and its derivative
    ``(a, omegadot)``, the row order of :func:`peintre.frame_jacobian` (linear, then angular).

    Examples
    --------
    >>> path = PosePath(Line3D((0, 0, 0), (0, 0, 1), 2.0), HeldOrientation(np.eye(3)))
    >>> T, twist, acc = path.evaluate(1.0)
    >>> T[:3, 3].tolist(), twist.tolist(), path.duration
    ([0.0, 0.0, 0.5], [0.0, 0.0, 0.9375, 0.0, 0.0, 0.0], 2.0)
    """

    position: Any
    orientation: Any

    def __post_init__(self) -> None:
        for key in ("position", "orientation"):
            if not callable(getattr(getattr(self, key), "evaluate", None)):
                raise ConfigError(f"expected a path with evaluate(t), got {getattr(self, key)!r}", key=key)

    @property
    def duration(self) -> float | None:
        """The longer of the two paths' durations (s), or None when neither has one."""
        ds = [getattr(p, "duration", None) for p in (self.position, self.orientation)]
        ds = [float(d) for d in ds if d is not None]
        return max(ds) if ds else None

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose (``t.shape + (4, 4)``, m), twist (m/s then rad/s) and its derivative, ``t.shape + (6,)``."""
        t = _times(t)
        p, v, a = (np.asarray(x, dtype=float) for x in self.position.evaluate(t))
        R, w, wd = (np.asarray(x, dtype=float) for x in self.orientation.evaluate(t))
        T = np.zeros(t.shape + (4, 4))
        T[..., :3, :3] = R
        T[..., :3, 3] = p
        T[..., 3, 3] = 1.0
        return T, np.concatenate([v, w], -1), np.concatenate([a, wd], -1)

