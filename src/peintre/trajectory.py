"""Trajectories with analytic derivatives, vectorised over time.

Task-space paths (:class:`Circle`, :class:`Line`, :class:`Polyline`) follow a timing law
``s(t / T)`` in [0, 1] (:class:`TimingLaw`); joint-space splines (:class:`JointSpline`) go from
``q0`` to ``q1`` in time T. Every ``evaluate(t)`` returns position, velocity and acceleration;
before 0 and after T the trajectory holds its end points at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validate import finite_vector, positive_scalar, real_number, refuse_complex
from .errors import ConfigError, ShapeError, UnknownNameError

__all__ = ["TimingLaw", "Circle", "Line", "Polyline", "JointSpline", "TIMING_LAWS", "circle_phase", "on_circle"]

TIMING_LAWS = ("linear", "cubic", "quintic", "trapezoidal")


def _check_choice(value: str, choices: tuple[str, ...], key: str) -> str:
    if value not in choices:
        raise UnknownNameError(f"expected one of {', '.join(choices)}, got {value!r}", key=key, value=value)
    return value


def _times(t: Any, name: str = "t") -> np.ndarray:
    """``t`` as a float array of finite times, or a :class:`ShapeError` naming it (no silent NaN)."""
    try:
        a = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected times in s (a number or an array of numbers), got {t!r}") from exc
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: holds a non-finite time: {a.tolist() if a.ndim else float(a)}")
    return a


#: How far past the ends of [0, 1] a normalised time is still the end of the path (rounding of ``k dt``).
TAU_ROUND = 1e-12


@dataclass(frozen=True)
class TimingLaw:
    """A normalised timing law ``s(tau)``, ``tau = t / T`` in [0, 1], ``s(0) = 0``, ``s(1) = 1``.

    Parameters
    ----------
    kind : {"linear", "cubic", "quintic", "trapezoidal"}
        ``linear``: ``s = tau`` (constant speed); ``cubic``: ``3 tau^2 - 2 tau^3``;
        ``quintic``: ``10 tau^3 - 15 tau^4 + 6 tau^5`` (rest to rest, zero end accelerations);
        ``trapezoidal``: constant acceleration, cruise, constant deceleration.
    blend : float, optional
        For ``trapezoidal``: the fraction of T spent accelerating (0 < blend <= 0.5). Default 0.25.

    Examples
    --------
    >>> s, sd, sdd = TimingLaw("quintic").evaluate(np.array([0.0, 0.5, 1.0]))
    >>> s.tolist(), sd.tolist()
    ([0.0, 0.5, 1.0], [0.0, 1.875, 0.0])
    """

    kind: str = "linear"
    blend: float = 0.25

    def __post_init__(self) -> None:
        _check_choice(self.kind, TIMING_LAWS, "timing")
        if not (0.0 < real_number(self.blend, "blend") <= 0.5):
            raise ConfigError(f"expected 0 < blend <= 0.5, got {self.blend!r}", key="blend", value=self.blend)

    def evaluate(self, tau: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``s, ds/dtau, d2s/dtau2`` at ``tau`` (clipped to [0, 1], at rest outside).

        ``tau`` within ``TAU_ROUND`` of the ends counts as inside: a time ``t_k + dt`` that lands a rounding
        error past T (an integrator's last stage) is the path's end, still moving, not its rest after it.
        """
        tau = _times(tau, "tau")
        x = np.clip(tau, 0.0, 1.0)
        inside = (tau >= -TAU_ROUND) & (tau <= 1.0 + TAU_ROUND)
        if self.kind == "linear":
            s, sd, sdd = x, np.ones_like(x), np.zeros_like(x)
            # A constant-speed law is not at rest at its ends; outside [0, 1] it holds.
        elif self.kind == "cubic":
            # 3 x^2 - 2 x^3, 6 x - 6 x^2, 6 - 12 x (in Horner form: fewer operations over long time grids)
            x2 = x * x
            s, sd, sdd = x2 * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x), 6.0 - 12.0 * x
        elif self.kind == "quintic":
            # 10 x^3 - 15 x^4 + 6 x^5, 30 x^2 (1 - x)^2, 60 x (1 - x)(1 - 2 x)
            x2 = x * x
            u = 1.0 - x
            s = x2 * x * (10.0 + x * (6.0 * x - 15.0))
            sd = 30.0 * x2 * u * u
            sdd = 60.0 * x * u * (1.0 - 2.0 * x)
        else:
            b = float(self.blend)
            a = 1.0 / (b * (1.0 - b))  # peak acceleration so that s(1) = 1
            v = a * b
            s = np.where(
                x < b, 0.5 * a * x**2, np.where(x <= 1 - b, v * (x - b / 2), 1 - 0.5 * a * (1 - x) ** 2)
            )
            sd = np.where(x < b, a * x, np.where(x <= 1 - b, v, a * (1 - x)))
            sdd = np.where(x < b, a, np.where(x <= 1 - b, 0.0, -a))
        if inside.all():
            return s, sd, sdd
        return s, np.where(inside, sd, 0.0), np.where(inside, sdd, 0.0)


def _timing(timing: str | TimingLaw) -> TimingLaw:
    return timing if isinstance(timing, TimingLaw) else TimingLaw(timing)


def circle_phase(timing: TimingLaw, t: np.ndarray, duration: float, turns: float,
                 phi0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A circle's angle and its derivatives: ``phi = phi0 + 2 pi turns s(t / T)`` (rad, rad/s, rad/s^2).

    Examples
    --------
    >>> phi, phid, _ = circle_phase(TimingLaw("linear"), np.array([0.0, 1.0]), 2.0, 1.0, 0.0)
    >>> phi.round(6).tolist(), phid.round(6).tolist()
    ([0.0, 3.141593], [3.141593, 3.141593])
    """
    T = float(duration)
    s, sd, sdd = timing.evaluate(t / T)
    span = 2 * math.pi * float(turns)
    return phi0 + span * s, span * sd / T, span * sdd / T**2


def on_circle(center: Any, radius: float, radial: np.ndarray, tangent: np.ndarray, phid: np.ndarray,
              phidd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``r = c + R e_r``, ``rd = R phid e_t``, ``rdd = R phidd e_t - R phid^2 e_r`` from the unit radial and tangent
    directions ``e_r``, ``e_t`` (``t.shape + (d,)``) of a circle of centre ``c`` and radius ``R`` (m), in 2-D or 3-D.

    Examples
    --------
    >>> r, rd, _ = on_circle(np.zeros(2), 2.0, np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]), np.ones(1), np.zeros(1))
    >>> r.tolist(), rd.tolist()
    ([[2.0, 0.0]], [[0.0, 2.0]])
    """
    R = float(radius)
    return (center + R * radial, R * phid[..., None] * tangent,
            R * phidd[..., None] * tangent - R * (phid**2)[..., None] * radial)


@dataclass(frozen=True)
class Circle:
    """A circle in the plane, ``r(t) = c + R (cos phi(t), sin phi(t))``.

    Parameters
    ----------
    center : array_like, shape (2,)
        Centre c (m). Study default ``(0.5, 0.5)``.
    radius : float
        Radius R (m). Study default 0.5.
    duration : float
        T (s). Study default 10.
    phi0 : float, optional
        Start angle (rad). Default ``-pi/2`` (the bottom of the circle).
    turns : float, optional
        Number of turns (negative or ``direction=-1`` for clockwise). Default 1.
    direction : {1, -1}, optional
        Counter-clockwise (1) or clockwise (-1).
    timing : str or TimingLaw, optional
        Law of ``phi(t) = phi0 + 2 pi turns direction s(t / T)``. Default ``"linear"``.

    Notes
    -----
    ``rdot = R phidot (-sin phi, cos phi)``,
    ``rddot = R phiddot (-sin phi, cos phi) - R phidot^2 (cos phi, sin phi)``.

    Examples
    --------
    >>> c = Circle((0.5, 0.5), 0.5, 10.0)
    >>> r, rd, rdd = c.evaluate([0.0])
    >>> r.round(6).tolist()
    [[0.5, 0.0]]
    """

    center: Any = (0.5, 0.5)
    radius: float = 0.5
    duration: float = 10.0
    phi0: float = -math.pi / 2
    turns: float = 1.0
    direction: int = 1
    timing: Any = "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_vector(self.center, 2, "center"))
        positive_scalar(self.radius, "radius")
        positive_scalar(self.duration, "duration")
        positive_scalar(self.turns, "turns")
        if not np.isfinite(real_number(self.phi0, "phi0")):
            raise ShapeError(f"phi0: expected a finite angle (rad), got {self.phi0!r}")
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise ConfigError(f"expected 1 or -1, got {self.direction!r}", key="direction")
        object.__setattr__(self, "timing", _timing(self.timing))

    @property
    def closed(self) -> bool:
        """True when the path ends where it starts (a whole number of turns)."""
        return float(self.turns).is_integer()

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (2,)``."""
        t = _times(t)
        phi, phid, phidd = circle_phase(self.timing, t, self.duration, self.turns * self.direction, self.phi0)
        u = np.stack([np.cos(phi), np.sin(phi)], -1)
        v = np.stack([-np.sin(phi), np.cos(phi)], -1)
        return on_circle(self.center, self.radius, u, v, phid, phidd)


@dataclass(frozen=True)
class Line:
    """A straight segment ``r(t) = p0 + (p1 - p0) s(t / T)``.

    Parameters
    ----------
    start, end : array_like, shape (2,)
        End points (m).
    duration : float
        T (s).
    timing : str or TimingLaw, optional
        Default ``"quintic"`` (rest to rest).

    Examples
    --------
    >>> r, rd, rdd = Line((0, 0), (1, 0), 2.0).evaluate([1.0])
    >>> r.tolist(), rd.tolist()
    ([[0.5, 0.0]], [[0.9375, 0.0]])
    """

    start: Any = (1.0, 0.0)
    end: Any = (1.0, 1.0)
    duration: float = 5.0
    timing: Any = "quintic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_vector(self.start, 2, "start"))
        object.__setattr__(self, "end", finite_vector(self.end, 2, "end"))
        positive_scalar(self.duration, "duration")
        object.__setattr__(self, "timing", _timing(self.timing))

    closed = False

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (2,)``."""
        t = _times(t)
        T = float(self.duration)
        s, sd, sdd = self.timing.evaluate(t / T)
        d = self.end - self.start
        return (
            self.start + s[..., None] * d,
            (sd / T)[..., None] * d,
            (sdd / T**2)[..., None] * d,
        )


@dataclass(frozen=True)
class Polyline:
    """Waypoints joined by straight segments, each rest to rest with its own timing law.

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Waypoints (m), K >= 2.
    duration : float
        Total time T (s), shared among segments in proportion to their lengths.
    timing : str or TimingLaw, optional
        Law of every segment. Default ``"quintic"``.

    Examples
    --------
    >>> p = Polyline([(0, 0), (1, 0), (1, 1)], 2.0)
    >>> p.evaluate([1.0])[0].tolist()
    [[1.0, 0.0]]
    """

    points: Any = ((1.0, 0.0), (1.0, 1.0))
    duration: float = 5.0
    timing: Any = "quintic"
    _segments: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        refuse_complex(self.points, "points")
        try:
            pts = np.asarray(self.points, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"expected at least 2 finite (x, y) points, got {self.points!r}", key="points") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
            raise ConfigError(f"expected at least 2 finite (x, y) points, got {self.points!r}", key="points")
        T = positive_scalar(self.duration, "duration")
        lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(lengths == 0):
            raise ConfigError("two consecutive waypoints coincide", key="points")
        times = T * np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()
        segs = tuple(
            (times[i], Line(pts[i], pts[i + 1], times[i + 1] - times[i], self.timing))
            for i in range(len(lengths))
        )
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "_segments", segs)

    @property
    def closed(self) -> bool:
        return bool(np.allclose(self.points[0], self.points[-1]))

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2), each of shape ``t.shape + (2,)``."""
        t = _times(t)
        starts = np.array([s for s, _ in self._segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        out = [np.zeros(t.shape + (2,)) for _ in range(3)]
        for i, (t0, seg) in enumerate(self._segments):
            mask = idx == i
            if np.any(mask):
                for o, v in zip(out, seg.evaluate(t[mask] - t0), strict=True):
                    o[mask] = v
        return out[0], out[1], out[2]


JOINT_PROFILES = ("cubic", "quintic", "trapezoidal")


@dataclass(frozen=True)
class JointSpline:
    """A rest-to-rest joint trajectory ``q(t) = q0 + (q1 - q0) s(t / T)``.

    Parameters
    ----------
    q0, q1 : array_like, shape (N,)
        Start and end configurations (rad).
    duration : float
        T (s).
    profile : {"cubic", "quintic", "trapezoidal"}, optional
        Cubic and quintic polynomials, or a trapezoidal velocity profile with parabolic blends
        (the report's "quadratic spline"). Default ``"quintic"``.
    blend : float, optional
        Acceleration fraction of T for ``trapezoidal``. Default 0.25.

    Examples
    --------
    >>> sp = JointSpline([0, 0], [1, 2], 2.0, "cubic")
    >>> q, qd, qdd = sp.evaluate([1.0])
    >>> q.tolist(), qd.tolist()
    ([[0.5, 1.0]], [[0.75, 1.5]])
    """

    q0: Any
    q1: Any
    duration: float = 5.0
    profile: str = "quintic"
    blend: float = 0.25

    def __post_init__(self) -> None:
        q0 = finite_vector(self.q0, None, "q0")
        q1 = finite_vector(self.q1, q0.shape[0], "q1")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "q1", q1)
        positive_scalar(self.duration, "duration")
        _check_choice(self.profile, JOINT_PROFILES, "profile")
        TimingLaw(self.profile, self.blend)

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions (rad), velocities (rad/s), accelerations (rad/s^2): ``t.shape + (N,)``."""
        t = _times(t)
        T = float(self.duration)
        s, sd, sdd = TimingLaw(self.profile, self.blend).evaluate(t / T)
        d = self.q1 - self.q0
        return self.q0 + s[..., None] * d, (sd / T)[..., None] * d, (sdd / T**2)[..., None] * d
