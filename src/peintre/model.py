"""The robot model: :class:`PlanarArm`, a frozen set of parameters (never a state).

A serial planar chain of N revolute joints, all axes along +z, moving in the x-y plane. The base
joint sits at ``base_position`` and link ``i`` points at the absolute angle

    ``theta_i = base_angle + (q_0 + offsets_0) + ... + (q_i + offsets_i)``

(the links need not be collinear at ``q = 0``). Link i's frame is at joint i with its x axis along
the link: joint i+1 is at ``l_i`` along x, the centre of mass at ``(com_i, com_across_i)``. The
reference arm of the study has a base at the origin, no offsets, CoMs on the links and no rotor
inertia.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _display
from ._validate import refuse_complex
from .errors import ArgumentTypeError, ConfigError, ShapeError

__all__ = ["PlanarArm", "bar_inertia", "check_value", "check_arm", "value_error"]

#: Per-link array fields, with the rule each value obeys and its default.
LINK_FIELDS: dict[str, tuple[str, float | None]] = {
    "lengths": ("positive", None),
    "masses": ("nonnegative", None),
    "com": ("finite", None),
    "inertia": ("positive", None),
    "com_across": ("finite", 0.0),
    "offsets": ("finite", 0.0),
    "rotor_inertia": ("nonnegative", 0.0),
    "axis_sign": ("sign", 1.0),
    "width": ("positive", 0.05),
    "q_min": ("angle_min", -math.inf),
    "q_max": ("angle_max", math.inf),
    "qd_max": ("positive_or_inf", math.inf),
    "tau_max": ("positive_or_inf", math.inf),
    "viscous": ("nonnegative", 0.0),
    "coulomb": ("nonnegative", 0.0),
}

_RULE_TEXT = {
    "positive": "a positive finite number",
    "nonnegative": "a non-negative finite number",
    "finite": "a finite number",
    "positive_or_inf": "a positive number (or inf for no limit)",
    "angle_min": "a finite angle in radians (or -inf for no limit)",
    "angle_max": "a finite angle in radians (or inf for no limit)",
    "sign": "+1 or -1",
}


def value_error(value: Any) -> type[ConfigError]:
    """The class of the error for a refused value: :class:`ShapeError` for a NaN or an inf, else ConfigError.

    A NaN gets the same class wherever it is given (an array, a scalar parameter, a robot file).

    Examples
    --------
    >>> value_error(float("nan")).__name__, value_error(-1.0).__name__, value_error("a").__name__
    ('ShapeError', 'ConfigError', 'ConfigError')
    """
    try:
        finite = bool(np.all(np.isfinite(np.asarray(value, dtype=float))))
    except (TypeError, ValueError):
        return ConfigError
    return ConfigError if finite else ShapeError


def check_value(value: Any, rule: str) -> str | None:
    """Return ``None`` if ``value`` obeys ``rule``, else a text saying what was expected.

    Parameters
    ----------
    value : object
        The value to check (a number is expected; ``bool`` is refused).
    rule : str
        One of ``"positive"``, ``"nonnegative"``, ``"finite"``, ``"positive_or_inf"``,
        ``"angle_min"``, ``"angle_max"``, ``"sign"``.

    Examples
    --------
    >>> check_value(0.5, "positive") is None
    True
    >>> check_value(-1.0, "positive")
    'expected a positive finite number, got -1.0'
    """
    expected = "expected " + _RULE_TEXT[rule]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return f"{expected}, got {value!r} ({type(value).__name__})"
    v = float(value)
    if math.isnan(v):
        return f"{expected}, got nan"
    ok = {
        "positive": math.isfinite(v) and v > 0,
        "nonnegative": math.isfinite(v) and v >= 0,
        "finite": math.isfinite(v),
        "positive_or_inf": v > 0,
        "angle_min": math.isfinite(v) or v == -math.inf,
        "angle_max": math.isfinite(v) or v == math.inf,
        "sign": v in (1.0, -1.0),
    }[rule]
    return None if ok else f"{expected}, got {value!r}"


def bar_inertia(mass: Any, length: Any, width: Any) -> np.ndarray:
    """Inertia about the centre of mass, about z, of uniform rectangular bars.

    Parameters
    ----------
    mass, length, width : array_like, shape (...)
        Mass (kg), length (m) and width (m) of each bar.

    Returns
    -------
    ndarray, shape (...)
        ``I_zz`` (kg m^2).

    Notes
    -----
    ``I = m (l^2 + w^2) / 12``.

    Examples
    --------
    >>> float(bar_inertia(12.0, 1.0, 0.0))
    1.0
    """
    m, l, w = (np.asarray(a, dtype=float) for a in (mass, length, width))
    return m * (l**2 + w**2) / 12.0


@dataclass(frozen=True, eq=False)
class PlanarArm:
    """Parameters of an N-link planar arm (SI units, radians). Holds no state.

    Parameters
    ----------
    lengths : array_like, shape (N,)
        Link lengths l_i (m), joint i to joint i+1 (the last: joint N to the tip), positive; the last may be 0
        (the tip at the last joint, as a file whose last link carries no tool point).
    masses : array_like, shape (N,)
        Link masses m_i (kg).
    com : array_like, shape (N,)
        Distance of each link's centre of mass from its joint, along the link (m).
    inertia : array_like, shape (N,)
        Inertia of each link about the joint-parallel axis through its centre of mass (kg m^2).
    com_across : array_like, shape (N,), optional
        Distance of each centre of mass from the link's line, across it (m; positive to the left
        of the link, along ``z x u_i``). Default 0.
    offsets : array_like, shape (N,), optional
        Joint zero offsets (rad): link i is at ``q_i + offsets_i`` from link i-1. Default 0.
    rotor_inertia : array_like, shape (N,), optional
        Reflected rotor (motor) inertia of each joint (kg m^2), added to ``M_ii`` only (as MuJoCo's
        ``armature``: no gyroscopic coupling). Default 0.
    axis_sign : array_like, shape (N,), optional
        +1 if joint i turns about +z, -1 if about -z (a file's axis opposite to the others): link i
        then turns by ``axis_sign_i q_i``. Default +1.
    width : array_like, shape (N,), optional
        Bar width (m), for drawing and URDF geometry. Default 0.05.
    q_min, q_max : array_like, shape (N,), optional
        Joint position limits (rad). Default unlimited.
    qd_max : array_like, shape (N,), optional
        Joint speed limits (rad/s). Default unlimited.
    tau_max : array_like, shape (N,), optional
        Joint torque limits (N m). Default unlimited.
    gravity : array_like, shape (2,), optional
        Gravity acceleration in the plane (m/s^2). Default ``(0, -9.81)``: a vertical plane.
    viscous, coulomb : array_like, shape (N,), optional
        Viscous (N m s/rad) and Coulomb (N m) joint friction. Default 0.
    base_position : array_like, shape (2,), optional
        Position of joint 0 in the plane (m). Default ``(0, 0)``.
    base_angle : float, optional
        Angle of the base frame's x axis (rad), added to link 0's angle. Default 0.
    name : str, optional
        A label.
    source : str, optional
        Where the parameters come from (a robot file's name), ``""`` if built in code. Not part of
        equality.

    Notes
    -----
    Every numeric field carries its unit in the dataclass metadata (``field.metadata["unit"]``, ``"1"``
    for a pure number), for tables built generically from :func:`dataclasses.fields`.

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> arm.n, float(arm.lengths.sum())
    (4, 2.0)
    """

    lengths: np.ndarray = field(metadata={"unit": "m"})
    masses: np.ndarray = field(metadata={"unit": "kg"})
    com: np.ndarray = field(metadata={"unit": "m"})
    inertia: np.ndarray = field(metadata={"unit": "kg m^2"})
    width: np.ndarray = field(default=None, metadata={"unit": "m"})  # type: ignore[assignment]
    q_min: np.ndarray = field(default=None, metadata={"unit": "rad"})  # type: ignore[assignment]
    q_max: np.ndarray = field(default=None, metadata={"unit": "rad"})  # type: ignore[assignment]
    qd_max: np.ndarray = field(default=None, metadata={"unit": "rad/s"})  # type: ignore[assignment]
    tau_max: np.ndarray = field(default=None, metadata={"unit": "N m"})  # type: ignore[assignment]
    gravity: np.ndarray = field(default=None, metadata={"unit": "m/s^2"})  # type: ignore[assignment]
    viscous: np.ndarray = field(default=None, metadata={"unit": "N m s/rad"})  # type: ignore[assignment]
    coulomb: np.ndarray = field(default=None, metadata={"unit": "N m"})  # type: ignore[assignment]
    name: str = "arm"
    com_across: np.ndarray = field(default=None, metadata={"unit": "m"})  # type: ignore[assignment]
    offsets: np.ndarray = field(default=None, metadata={"unit": "rad"})  # type: ignore[assignment]
    rotor_inertia: np.ndarray = field(default=None, metadata={"unit": "kg m^2"})  # type: ignore[assignment]
    axis_sign: np.ndarray = field(default=None, metadata={"unit": "1"})  # type: ignore[assignment]
    base_position: np.ndarray = field(default=None, metadata={"unit": "m"})  # type: ignore[assignment]
    base_angle: float = field(default=0.0, metadata={"unit": "rad"})
    source: str = ""

    def __post_init__(self) -> None:
        for key in LINK_FIELDS:  # complex numbers refused, never made real
            refuse_complex(getattr(self, key), key)
        try:
            n = len(np.atleast_1d(np.asarray(self.lengths, dtype=float)))
        except (TypeError, ValueError) as exc:
            raise ConfigError(
                f"expected an array of numbers, got {self.lengths!r}", key="lengths"
            ) from exc
        if n < 1:
            raise ConfigError("expected at least one link, got 0", key="lengths")
        for key, (rule, default) in LINK_FIELDS.items():
            raw = getattr(self, key)
            if raw is None:
                if default is None:
                    raise ConfigError("is required", key=key)
                raw = np.full(n, default)
            try:
                arr = np.array(raw, dtype=float).reshape(-1) if np.ndim(raw) else np.full(n, float(raw))
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"expected numbers, got {raw!r}", key=key, value=raw) from exc
            if arr.shape != (n,):
                raise ConfigError(
                    f"expected {n} values (one per link, as many as lengths), got {arr.shape[0]}",
                    key=key,
                    value=raw,
                )
            for i, v in enumerate(arr):
                msg = check_value(float(v), "nonnegative" if key == "lengths" and i == n - 1 else rule)
                if msg:
                    raise value_error(v)(msg, key=f"{key}[{i}]", value=float(v))
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        bad = np.nonzero(self.q_min > self.q_max)[0]
        if bad.size:
            i = int(bad[0])
            raise ConfigError(
                f"q_min = {self.q_min[i]} > q_max = {self.q_max[i]}: expected q_min <= q_max",
                key=f"q_min[{i}]",
                value=float(self.q_min[i]),
            )
        self._set_pair("gravity", (0.0, -9.81), "(gx, gy) in m/s^2")
        self._check_base()
        for key in ("name", "source"):
            if not isinstance(getattr(self, key), str):
                raise ConfigError(f"expected a string, got {getattr(self, key)!r}", key=key, value=getattr(self, key))

    def _set_pair(self, key: str, default: tuple[float, float], what: str) -> None:
        """Check the 2-vector field ``key`` (``default`` when None) and freeze it as an array."""
        v = getattr(self, key)
        v = default if v is None else v
        try:
            arr = np.array(v, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"expected 2 numbers, got {v!r}", key=key, value=v) from exc
        if arr.shape != (2,) or not np.all(np.isfinite(arr)):
            raise ConfigError(f"expected 2 finite numbers {what}, got {v!r}", key=key, value=v)
        arr.setflags(write=False)
        object.__setattr__(self, key, arr)

    def _check_base(self) -> None:
        self._set_pair("base_position", (0.0, 0.0), "(x, y) in m")
        msg = check_value(self.base_angle, "finite")
        if msg:
            raise ConfigError(msg + " (rad)", key="base_angle", value=self.base_angle)
        object.__setattr__(self, "base_angle", float(self.base_angle))

    @property
    def is_reference_form(self) -> bool:
        """True if the base is at the origin, no offsets, CoMs on the links and no rotor inertia.

        Examples
        --------
        >>> PlanarArm.default().is_reference_form
        True
        """
        return bool(
            not self.base_position.any()
            and self.base_angle == 0.0
            and not self.offsets.any()
            and not self.com_across.any()
            and not self.rotor_inertia.any()
            and bool(np.all(self.axis_sign == 1.0))
        )

    # -- constructors ---------------------------------------------------------------------
    @classmethod
    def default(cls) -> PlanarArm:
        """The reference arm of the study: 4 uniform bars, 0.8/0.6/0.4/0.2 m, 4/3/2/1 kg, w = 0.05 m.

        Examples
        --------
        >>> PlanarArm.default().masses.tolist()
        [4.0, 3.0, 2.0, 1.0]
        """
        return cls.from_bars([0.8, 0.6, 0.4, 0.2], [4.0, 3.0, 2.0, 1.0], width=0.05, name="peintre-4r")

    @classmethod
    def from_bars(
        cls,
        lengths: Any,
        masses: Any,
        width: Any = 0.05,
        **kwargs: Any,
    ) -> PlanarArm:
        """An arm of uniform rectangular bars: CoM at mid-length, ``I = m (l^2 + w^2) / 12``.

        Parameters
        ----------
        lengths, masses : array_like, shape (N,)
            Link lengths (m) and masses (kg).
        width : float or array_like, shape (N,)
            Bar widths (m).
        **kwargs
            Any other :class:`PlanarArm` field (limits, gravity, friction, name).

        Examples
        --------
        >>> arm = PlanarArm.from_bars([1.0], [12.0], width=0.1)
        >>> float(arm.com[0]), round(float(arm.inertia[0]), 12)
        (0.5, 1.01)
        """
        arrays = []
        for key, value in (("lengths", lengths), ("masses", masses), ("width", width)):
            refuse_complex(value, key)
            try:
                arrays.append(np.atleast_1d(np.asarray(value, dtype=float)))
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"expected numbers, got {value!r}", key=key, value=value) from exc
        l_arr, m_arr, width = arrays
        if l_arr.shape != m_arr.shape:
            raise ConfigError(
                f"lengths has {l_arr.size} values but masses has {m_arr.size}: expected one per link",
                key="masses",
                value=masses,
            )
        try:
            w_arr = np.broadcast_to(width, l_arr.shape).copy()
        except ValueError:
            raise ConfigError(f"width has {width.size} values for {l_arr.size} links: expected one number or one per "
                              "link", key="width", value=width.tolist()) from None
        inertia = bar_inertia(m_arr, l_arr, w_arr)
        # A massless bar has no inertia; keep it tiny but positive so M stays definite.
        inertia = np.where(inertia > 0, inertia, 1e-12)
        return cls(lengths=l_arr, masses=m_arr, com=l_arr / 2, inertia=inertia, width=w_arr, **kwargs)

    # -- derived --------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints N."""
        return int(self.lengths.shape[0])

    @property
    def reach(self) -> float:
        """Sum of the link lengths (m): the radius of the workspace."""
        return float(self.lengths.sum())

    def replace(self, **changes: Any) -> PlanarArm:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_payload(self, mass: float, *, offset: float | None = None) -> PlanarArm:
        """A copy with a point mass added to the last link (at its tip by default).

        Parameters
        ----------
        mass : float
            Payload mass (kg), >= 0.
        offset : float, optional
            Distance of the payload from the last joint along the link (m). Default: the tip.

        Notes
        -----
        The last link's CoM moves to ``(m c + m_p d) / (m + m_p)`` and its inertia about the new
        CoM follows the parallel-axis theorem.

        Examples
        --------
        >>> arm = PlanarArm.default().with_payload(0.5)
        >>> float(arm.masses[-1])
        1.5
        """
        msg = check_value(mass, "nonnegative")
        if msg:
            raise value_error(mass)(msg, key="payload", value=mass)
        d = float(self.lengths[-1] if offset is None else offset)
        m, c, i_c = float(self.masses[-1]), float(self.com[-1]), float(self.inertia[-1])
        mt = m + mass
        if mt <= 0:
            return self
        e = float(self.com_across[-1])
        c_new = (m * c + mass * d) / mt
        e_new = m * e / mt
        i_new = i_c + m * ((c - c_new) ** 2 + (e - e_new) ** 2) + mass * ((d - c_new) ** 2 + e_new**2)
        masses, com, inertia = self.masses.copy(), self.com.copy(), self.inertia.copy()
        across = self.com_across.copy()
        masses[-1], com[-1], inertia[-1], across[-1] = mt, c_new, i_new, e_new
        return self.replace(
            masses=masses, com=com, inertia=inertia, com_across=across, name=f"{self.name}+{mass:g}kg"
        )

    # -- value semantics ------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PlanarArm):
            return NotImplemented
        return (
            self.name == other.name
            and self.base_angle == other.base_angle
            and all(
                np.array_equal(getattr(self, k), getattr(other, k))
                for k in (*LINK_FIELDS, "gravity", "base_position")
            )
        )

    __hash__ = None  # type: ignore[assignment]

    def _repr_html_(self) -> str | None:
        """The arm in a notebook: a drawing at q = 0 and its parameter table (:func:`peintre.display.arm_html`)."""
        return _display.html(self)

    def __repr__(self) -> str:
        def fmt(a: np.ndarray) -> str:
            return "[" + ", ".join(f"{v:.6g}" for v in a) + "]"

        lines = [f"PlanarArm(name={self.name!r}, n={self.n},"]
        for key in LINK_FIELDS:
            lines.append(f"    {key}={fmt(getattr(self, key))},")
        lines.append(f"    gravity={fmt(self.gravity)},")
        lines.append(f"    base_position={fmt(self.base_position)}, base_angle={self.base_angle:.6g},")
        lines.append(f"    source={self.source!r})")
        return "\n".join(lines)


def check_arm(arm: Any, name: str = "arm") -> None:
    """Refuse anything but a :class:`PlanarArm` with an :class:`~peintre.errors.ArgumentTypeError` naming it.

    Every room refuses a non-arm through this one check, so the mistake gets the same class and words.

    Examples
    --------
    >>> check_arm({"n": 4})
    Traceback (most recent call last):
    ...
    peintre.errors.ArgumentTypeError: arm: expected a PlanarArm, got dict
    """
    if not isinstance(arm, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key=name, value=arm)
