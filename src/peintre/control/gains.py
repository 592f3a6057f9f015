"""Controller gains: from a natural frequency and a damping ratio, or a named preset.

A joint-space PD loop around a joint that sees the inertia ``m_i`` behaves like
``m_i e'' + Kd_i e' + Kp_i e = 0``; choosing ``Kp_i = m_i omega^2`` and ``Kd_i = 2 zeta omega m_i``
gives every joint the same natural frequency ``omega`` and damping ratio ``zeta``. For computed
torque the loop is already unit-inertia (``e'' + Kd e' + Kp e = 0``), so ``m_i = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import finite_vector, joint_array, positive_scalar
from ..dynamics import mass_matrix
from ..errors import ConfigError, ShapeError, UnknownNameError
from ..model import PlanarArm
from ..model_spatial import SpatialArm, check_chain

__all__ = ["Gains", "PRESETS", "INERTIA_MODES", "joint_inertia"]


def _mass(arm: PlanarArm | SpatialArm, q: np.ndarray) -> np.ndarray:
    """M(q) for one configuration (or a batch (B, N)), planar or spatial (:func:`peintre.dynamics.mass_matrix`)."""
    return mass_matrix(arm, np.ascontiguousarray(q, dtype=float))

#: Named gain sets. ``"report"``: the course report's PD/PID gains (very stiff for the light last
#: links of the reference arm at 1 kHz).
PRESETS: dict[str, dict[str, tuple[float, ...]]] = {
    "report": {
        "kp": (10000.0, 5000.0, 2500.0, 1250.0),
        "kd": (500.0, 250.0, 125.0, 62.5),
        "ki": (10000.0, 5000.0, 2500.0, 1250.0),
    },
}

INERTIA_MODES = ("unit", "diagonal", "effective", "bound")


def _vec(x: Any, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    a = finite_vector(a, n, name)
    if np.any(a < 0):
        raise ConfigError(f"expected non-negative gains, got {a.tolist()}", key=name)
    a.setflags(write=False)
    return a


def joint_inertia(arm: PlanarArm, q: Any = None, *, mode: str = "diagonal", samples: int = 256) -> np.ndarray:
    """The inertia each joint sees, used to scale gains.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like, shape (N,), optional
        Reference pose (rad). Default: all zeros (the stretched arm).
    mode : {"unit", "diagonal", "effective", "bound"}
        ``unit``: 1 (acceleration-level gains, for computed torque); ``diagonal``: ``M_ii(q)``;
        ``effective``: ``1 / (M^-1(q))_ii`` (the apparent inertia with the other joints free, never
        more than ``M_ii``); ``bound``: the smallest effective inertia over ``samples`` configurations
        drawn deterministically (plus ``q``), a conservative value for stability.
    samples : int, optional
        Number of configurations for ``bound``.

    Returns
    -------
    ndarray, shape (N,)
        ``m_i`` (kg m^2), or ones for ``unit``.

    Notes
    -----
    ``1 / (M^-1)_ii <= M_ii`` for any symmetric positive definite M.

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> m = joint_inertia(arm, mode="diagonal")
    >>> bool(np.all(joint_inertia(arm, mode="effective") <= m))
    True
    """
    check_chain(arm)
    if mode not in INERTIA_MODES:
        raise UnknownNameError(f"expected one of {', '.join(INERTIA_MODES)}, got {mode!r}", key="inertia")
    n = arm.n
    if mode == "unit":
        return np.ones(n)
    q0 = np.zeros(n) if q is None else joint_array(q, n, "q")
    if mode == "diagonal":
        return np.diagonal(_mass(arm, q0)).copy()
    if mode == "effective":
        return 1.0 / np.diagonal(np.linalg.inv(_mass(arm, q0)))
    rng = np.random.default_rng(12345)
    qs = np.vstack([q0[None, :], rng.uniform(-math.pi, math.pi, (int(samples), n))])
    minv = np.linalg.inv(_mass(arm, qs))
    return np.min(1.0 / np.diagonal(minv, axis1=-2, axis2=-1), axis=0)


@dataclass(frozen=True)
class Gains:
    """Diagonal joint gains ``Kp`` (N m/rad), ``Kd`` (N m s/rad), ``Ki`` (N m/(rad s)).

    For computed torque they are acceleration gains (1/s^2, 1/s, 1/s^3).

    Parameters
    ----------
    kp, kd : array_like, shape (N,)
        Proportional and derivative gains (diagonals).
    ki : array_like, shape (N,), optional
        Integral gains. Default zeros.

    Examples
    --------
    >>> g = Gains.preset("report")
    >>> g.kp.tolist(), g.kd[-1]
    ([10000.0, 5000.0, 2500.0, 1250.0], np.float64(62.5))
    """

    kp: Any
    kd: Any
    ki: Any = None

    def __post_init__(self) -> None:
        kp = np.atleast_1d(np.asarray(self.kp, dtype=float))
        n = kp.shape[-1]
        object.__setattr__(self, "kp", _vec(kp, n, "kp"))
        object.__setattr__(self, "kd", _vec(self.kd, n, "kd"))
        object.__setattr__(self, "ki", _vec(0.0 if self.ki is None else self.ki, n, "ki"))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.kp.shape[0])

    def resized(self, n: int) -> Gains:
        """These gains for ``n`` joints: scalars (all equal) broadcast, otherwise the length must match."""
        if self.n == n:
            return self
        if self.n == 1:
            return Gains(np.full(n, self.kp[0]), np.full(n, self.kd[0]), np.full(n, self.ki[0]))
        raise ShapeError(f"gains are for {self.n} joints, the arm has {n}: expected 1 or {n} values per gain",
                         key="gains", value=self.kp.tolist())

    @classmethod
    def uniform(cls, kp: float, kd: float, ki: float = 0.0, *, n: int = 1) -> Gains:
        """The same gains on every joint (``n = 1`` broadcasts to any arm).

        Examples
        --------
        >>> Gains.uniform(100.0, 20.0, n=2).kd.tolist()
        [20.0, 20.0]
        """
        return cls(np.full(n, float(kp)), np.full(n, float(kd)), np.full(n, float(ki)))

    @classmethod
    def preset(cls, name: str, *, n: int = 4) -> Gains:
        """A named gain set (see :data:`PRESETS`), for an arm of ``n`` joints.

        Examples
        --------
        >>> Gains.preset("report").ki.tolist() == Gains.preset("report").kp.tolist()
        True
        """
        if name not in PRESETS:
            raise UnknownNameError(f"expected one of {', '.join(PRESETS)}, got {name!r}", key="gains", value=name)
        p = PRESETS[name]
        if len(p["kp"]) != n:
            raise ShapeError(
                f"preset {name!r} is for {len(p['kp'])} joints, the arm has {n}: give omega/zeta or kp/kd/ki",
                key="gains", value=name,
            )
        return cls(p["kp"], p["kd"], p["ki"])

    @classmethod
    def from_frequency(
        cls,
        omega: float = 20.0,
        zeta: float = 1.0,
        *,
        arm: PlanarArm | None = None,
        q: Any = None,
        inertia: str = "diagonal",
        integral_ratio: float = 0.1,
    ) -> Gains:
        """Gains that give every joint the natural frequency ``omega`` and damping ratio ``zeta``.

        Parameters
        ----------
        omega : float, optional
            Natural frequency (rad/s). Default 20.
        zeta : float, optional
            Damping ratio. Default 1 (critically damped).
        arm : PlanarArm, optional
            The robot (needed unless ``inertia="unit"``).
        q : array_like, shape (N,), optional
            Pose where the inertia is taken. Default zeros.
        inertia : {"unit", "diagonal", "effective", "bound"}, optional
            How the inertia each joint sees is measured (see :func:`joint_inertia`). ``"unit"`` gives
            acceleration gains for computed torque. Default ``"diagonal"``.
        integral_ratio : float, optional
            ``Ki = integral_ratio * omega * Kp``: the integral acts ``1 / integral_ratio`` times slower
            than the PD loop (for ``zeta = 1`` and ratio 0.1, ``s^3 + 2 s^2 + s + 0.1`` is stable).

        Returns
        -------
        Gains

        Notes
        -----
        ``Kp_i = m_i omega^2``, ``Kd_i = 2 zeta omega m_i``, ``Ki_i = integral_ratio omega Kp_i``.
        With a control period ``h`` the loop stays well inside the stable region of a sampled PD when
        ``2 zeta omega h << 1`` and ``omega h << 1`` (1 kHz and omega = 20: 0.04 and 0.02).

        Examples
        --------
        >>> g = Gains.from_frequency(10.0, 1.0, inertia="unit")
        >>> float(g.kp[0]), float(g.kd[0])
        (100.0, 20.0)
        """
        w = positive_scalar(omega, "omega")
        z = positive_scalar(zeta, "zeta")
        ratio = positive_scalar(integral_ratio, "integral_ratio", allow_zero=True)
        if inertia == "unit" and arm is None:
            m = np.ones(1)
        else:
            if arm is None:
                raise ConfigError(f"inertia={inertia!r} needs the arm", key="arm")
            m = joint_inertia(arm, q, mode=inertia)
        with np.errstate(over="ignore"):
            kp = m * np.float64(w) ** 2
            kd, ki = 2.0 * z * w * m, ratio * w * kp
        if not (np.all(np.isfinite(kp)) and np.all(np.isfinite(kd)) and np.all(np.isfinite(ki))):
            big = float(np.max(m))
            raise ConfigError(f"{w:g} rad/s (zeta = {z:g}) gives gains past the range of a float (Kp = m "
                              f"omega^2 with m up to {big:g} kg m^2): expected omega below "
                              f"{math.sqrt(np.finfo(float).max / big):.3g} rad/s, and far below for a run "
                              "that a sampled controller can follow", key="omega", value=omega)
        return cls(kp, kd, ki)
