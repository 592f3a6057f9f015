"""The spatial robot model: :class:`SpatialArm`, a serial chain in 3-D, frozen parameters (never a state).

A chain of N one-degree-of-freedom joints (revolute about any axis, limited or continuous, or prismatic),
each moving one rigid body. Fixed joints are merged into the body they hang from (parallel-axis theorem)
before the arm is built, so the chain holds moving joints only; its frames of interest (every link's
frame and named tool frames such as ``tool0``) remember where each merged link sat.

Frames and conventions (those of URDF and Pinocchio):

- ``placements[i]`` places joint i's frame in the frame of body i-1 at ``q = 0`` (body -1 is the base,
  itself placed in the world by ``base``). Body i's frame is joint i's frame after the joint's motion:
  a rotation by ``q_i`` about ``axes[i]`` (revolute) or a translation by ``q_i`` along it (prismatic).
- Body i's mass sits at ``coms[i]`` (in its frame) with the inertia ``inertias[i]`` about that centre
  of mass, in the body's axes.
- ``armature[i]`` is the reflected rotor inertia of joint i, added to ``M_ii`` only (MuJoCo's and
  Pinocchio's ``armature``); ``viscous`` and ``coulomb`` are the joint's friction.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validate import body_physics, refuse_complex
from .errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError
from .model import PlanarArm, check_value, value_error

__all__ = ["Frame", "SpatialArm"]

_ORTHO_TOL = 1e-9  # |R^T R - I| above which a placement's rotation is refused
#: The per-joint scalar fields: the rule each value obeys and its default.
JOINT_FIELDS: dict[str, tuple[str, float]] = {
    "armature": ("nonnegative", 0.0),
    "viscous": ("nonnegative", 0.0),
    "coulomb": ("nonnegative", 0.0),
    "q_min": ("angle_min", -math.inf),
    "q_max": ("angle_max", math.inf),
    "qd_max": ("positive_or_inf", math.inf),
    "tau_max": ("positive_or_inf", math.inf),
}


@dataclass(frozen=True, eq=False)
class Frame:
    """A frame of interest fixed to one body of a chain.

    Parameters
    ----------
    name : str
        Its name (a link of the file, or a tool frame such as ``tool0``).
    parent : int
        The body it is fixed to: joint index ``0 .. N-1``, or ``-1`` for the base.
    placement : array_like, shape (4, 4)
        Its pose in the parent body's frame (homogeneous transform, m).

    Examples
    --------
    >>> Frame("tool0", 5, np.eye(4)).parent
    5
    """

    name: str
    parent: int
    placement: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "placement", _pose(self.placement, f"frame {self.name!r}"))


def _pose(value: Any, key: str) -> np.ndarray:
    """``value`` as a read-only rigid transform (4, 4), or a ConfigError naming ``key``."""
    refuse_complex(value, key)
    try:
        T = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"expected a 4 x 4 transform, got {value!r}", key=key, value=value) from exc
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ShapeError(f"expected a finite 4 x 4 transform, got shape {T.shape}", key=key)
    R = T[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > _ORTHO_TOL or np.linalg.det(R) < 0 or np.abs(T[3] - (0, 0, 0, 1)).max() > 0:
        raise ConfigError(f"expected a rigid transform (rotation orthonormal to {_ORTHO_TOL:g}, det +1, last row "
                          f"0 0 0 1), got |R^T R - I| = {err:.3g}", key=key, value=T.tolist())
    T.setflags(write=False)
    return T


def _stack(value: Any, n: int, tail: tuple[int, ...], key: str, what: str) -> np.ndarray:
    """``value`` as a finite float array of shape ``(n, *tail)``, or an error naming ``key``."""
    refuse_complex(value, key)
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"expected {what}, got {value!r}", key=key, value=value) from exc
    if a.shape != (n, *tail):
        raise ShapeError(f"expected shape {(n, *tail)} ({what}, one per joint), got {a.shape}", key=key)
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"expected finite numbers ({what}), got {a.tolist()}", key=key)
    return a


def _jsonable(x: Any) -> Any:
    """A number for JSON: ``inf``/``-inf`` as strings (JSON has no infinity), bools as 0/1."""
    if isinstance(x, bool):
        return float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class SpatialArm:
    """Parameters of an N-joint serial chain in 3-D (SI units, radians). Holds no state.

    Parameters
    ----------
    placements : array_like, shape (N, 4, 4)
        Joint i's frame in the frame of body i-1 at ``q = 0`` (body -1: the base frame) (m).
    axes : array_like, shape (N, 3)
        Each joint's axis in its own frame (normalised here; a zero axis is refused).
    prismatic : array_like of bool, shape (N,)
        True for a prismatic joint (``q_i`` in m, along the axis), False for a revolute one (rad).
    masses : array_like, shape (N,)
        Body masses (kg).
    coms : array_like, shape (N, 3)
        Centres of mass in the bodies' frames (m).
    inertias : array_like, shape (N, 3, 3)
        Inertia tensors about the centres of mass, in the bodies' axes (kg m^2): symmetric, positive
        semi-definite, principal moments obeying the triangle inequality.
    joint_names, link_names : sequence of str, length N
        The joints and the bodies they move, in chain order.
    base : array_like, shape (4, 4), optional
        The base frame in the world (m). Default the identity.
    gravity : array_like, shape (3,), optional
        Gravity acceleration in the world (m/s^2). Default ``(0, 0, -9.81)``.
    armature, viscous, coulomb : array_like, shape (N,), optional
        Rotor inertia (kg m^2, or kg for a prismatic joint), viscous (N m s/rad) and Coulomb (N m)
        friction. Default 0.
    q_min, q_max, qd_max, tau_max : array_like, shape (N,), optional
        Position, velocity and effort limits. Default unlimited (a continuous joint).
    frames : sequence of Frame, optional
        Tool frames (``tool0``, a flange, a fingertip), each fixed to a body. Every link's own frame (and
        the base's, ``base_name``) is a frame too, without being listed.
    tip : str, optional
        The frame that :func:`peintre.kinematics.frame_pose` and ``frame_jacobian`` use by default.
        Default the last tool frame, else the last link.
    base_name : str, optional
        The name of the base frame. Default ``"base"``.
    name, source : str, optional
        A label, and where the parameters come from (a robot file's name).
    notes : sequence of str, optional
        What an importer did to the file's tree (the joints it locked, the links it merged).

    Examples
    --------
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> arm.n, arm.joint_names[0], arm.tip
    (4, 'joint1', 'tip')
    """

    placements: np.ndarray = field(repr=False, metadata={"unit": "m"})
    axes: np.ndarray = field(repr=False, metadata={"unit": "1"})
    prismatic: np.ndarray = field(repr=False, metadata={"unit": "1"})
    masses: np.ndarray = field(repr=False, metadata={"unit": "kg"})
    coms: np.ndarray = field(repr=False, metadata={"unit": "m"})
    inertias: np.ndarray = field(repr=False, metadata={"unit": "kg m^2"})
    joint_names: tuple[str, ...] = ()
    link_names: tuple[str, ...] = ()
    base: np.ndarray = field(default=None, repr=False, metadata={"unit": "m"})  # type: ignore[assignment]
    gravity: np.ndarray = field(default=None, repr=False, metadata={"unit": "m/s^2"})  # type: ignore[assignment]
    armature: np.ndarray = field(default=None, repr=False, metadata={"unit": "kg m^2"})  # type: ignore[assignment]
    viscous: np.ndarray = field(default=None, repr=False, metadata={"unit": "N m s/rad"})  # type: ignore[assignment]
    coulomb: np.ndarray = field(default=None, repr=False, metadata={"unit": "N m"})  # type: ignore[assignment]
    q_min: np.ndarray = field(default=None, repr=False, metadata={"unit": "rad"})  # type: ignore[assignment]
    q_max: np.ndarray = field(default=None, repr=False, metadata={"unit": "rad"})  # type: ignore[assignment]
    qd_max: np.ndarray = field(default=None, repr=False, metadata={"unit": "rad/s"})  # type: ignore[assignment]
    tau_max: np.ndarray = field(default=None, repr=False, metadata={"unit": "N m"})  # type: ignore[assignment]
    frames: tuple[Frame, ...] = ()
    tip: str = ""
    base_name: str = "base"
    name: str = "arm"
    source: str = ""
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = self._check_chain()
        self._check_names(n)  # first: the other checks name the joint or the link
        self._check_bodies(n)
        self._check_joint_fields(n)

    # -- the checks of the constructor ----------------------------------------------------------
    def _set(self, key: str, value: Any) -> None:
        object.__setattr__(self, key, value)

    def _check_chain(self) -> int:
        try:
            n = len(self.placements)
        except TypeError:
            raise ConfigError(f"expected N 4 x 4 transforms, got {self.placements!r}", key="placements") from None
        if n < 1:
            raise ConfigError("expected at least one joint, got 0", key="placements")
        poses = [_pose(T, f"placements[{i}]") for i, T in enumerate(self.placements)]
        self._set("placements", _frozen(np.stack(poses)))
        axes = _stack(self.axes, n, (3,), "axes", "joint axes")
        norms = np.linalg.norm(axes, axis=1)
        for i in np.nonzero(norms < 1e-12)[0]:
            raise ConfigError("expected a non-zero axis, got (0, 0, 0)", key=f"axes[{int(i)}]")
        self._set("axes", _frozen(axes / norms[:, None]))
        pris = np.asarray(self.prismatic)
        if pris.shape != (n,) or pris.dtype != bool:
            raise ConfigError(f"expected {n} booleans (True for a prismatic joint), got {self.prismatic!r}",
                              key="prismatic", value=self.prismatic)
        self._set("prismatic", _frozen(pris.copy()))
        return n

    def _check_bodies(self, n: int) -> None:
        masses = _stack(self.masses, n, (), "masses", "body masses (kg)")
        coms = _stack(self.coms, n, (3,), "coms", "centres of mass (m)")
        inertias = _stack(self.inertias, n, (3, 3), "inertias", "inertia tensors about the CoM (kg m^2)")
        for i in range(n):
            bad = body_physics(float(masses[i]), inertias[i])
            if bad:
                raise value_error(masses[i])(bad, key=f"body {i} ({self._link(i)})", value=float(masses[i]))
        inertias = 0.5 * (inertias + np.swapaxes(inertias, 1, 2))
        for key, arr in (("masses", masses), ("coms", coms), ("inertias", inertias)):
            self._set(key, _frozen(arr))
        g = _stack([0.0, 0.0, -9.81] if self.gravity is None else self.gravity, 3, (), "gravity", "(gx, gy, gz) m/s^2")
        self._set("gravity", _frozen(g))
        self._set("base", _pose(np.eye(4) if self.base is None else self.base, "base"))

    def _link(self, i: int) -> str:
        names = tuple(self.link_names)
        return names[i] if i < len(names) else f"link {i}"

    def _check_joint_fields(self, n: int) -> None:
        for key, (rule, default) in JOINT_FIELDS.items():
            raw = getattr(self, key)
            raw = np.full(n, default) if raw is None else raw
            refuse_complex(raw, key)
            try:
                arr = np.array(raw, dtype=float).reshape(-1) if np.ndim(raw) else np.full(n, float(raw))
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"expected numbers, got {raw!r}", key=key, value=raw) from exc
            if arr.shape != (n,):
                raise ShapeError(f"expected {n} values (one per joint), got {arr.shape[0]}", key=key)
            for i, v in enumerate(arr):
                msg = check_value(float(v), rule)
                if msg:
                    raise value_error(v)(msg, key=f"{key}[{i}] (joint {self._joint(i)})", value=float(v))
            self._set(key, _frozen(arr))
        for i in np.nonzero(self.q_min > self.q_max)[0]:
            raise ConfigError(f"q_min = {self.q_min[i]} > q_max = {self.q_max[i]}: expected q_min <= q_max",
                              key=f"q_min[{int(i)}] (joint {self._joint(int(i))})", value=float(self.q_min[i]))

    def _joint(self, i: int) -> str:
        names = tuple(self.joint_names)
        return repr(names[i]) if i < len(names) else str(i)

    def _check_names(self, n: int) -> None:
        joints = tuple(self.joint_names) or tuple(f"joint{i + 1}" for i in range(n))
        links = tuple(self.link_names) or tuple(f"link{i + 1}" for i in range(n))
        for key, names in (("joint_names", joints), ("link_names", links)):
            if len(names) != n or not all(isinstance(s, str) and s for s in names):
                raise ConfigError(f"expected {n} non-empty names (one per joint), got {list(names)!r}", key=key)
        self._set("joint_names", joints)
        self._set("link_names", links)
        frames = tuple(self.frames)
        for f in frames:
            if not isinstance(f, Frame):
                raise ArgumentTypeError(f"expected Frame objects, got {type(f).__name__}", key="frames", value=f)
            if not (isinstance(f.parent, (int, np.integer)) and -1 <= f.parent < n):
                raise ConfigError(f"frame {f.name!r}: parent {f.parent!r}: expected a body index -1 .. {n - 1}",
                                  key="frames", value=f.parent)
        self._set("frames", frames)
        every = [self.base_name, *links, *(f.name for f in frames)]
        dup = sorted({s for s in every if every.count(s) > 1})
        if dup:
            raise ConfigError(f"frame names must be unique (base, links, tool frames); repeated: {', '.join(dup)}",
                              key="frames", value=dup)
        tip = self.tip or (frames[-1].name if frames else links[-1])
        if tip not in every:
            raise UnknownNameError(f"no frame {tip!r}; the frames are {', '.join(every)}", key="tip", value=tip)
        self._set("tip", tip)
        self._set("notes", tuple(self.notes))

    # -- what callers read ------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """The number of joints N.

        Examples
        --------
        >>> SpatialArm.from_planar(PlanarArm.default()).n
        4
        """
        return int(self.placements.shape[0])

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Every frame that :func:`peintre.kinematics.frame_pose` knows: the base, each link, each tool frame.

        Examples
        --------
        >>> SpatialArm.from_planar(PlanarArm.from_bars([1.0], [1.0])).frame_names
        ('base', 'link1', 'tip')
        """
        return (self.base_name, *self.link_names, *(f.name for f in self.frames))

    def frame(self, name: str | None = None) -> tuple[int, np.ndarray]:
        """``(parent body, placement in it)`` of the frame ``name`` (the tip when None).

        Parameters
        ----------
        name : str, optional
            A name of :attr:`frame_names`.

        Returns
        -------
        parent : int
            The body index (``-1`` for the base).
        placement : ndarray, shape (4, 4)
            The frame's pose in that body's frame.

        Examples
        --------
        >>> parent, X = SpatialArm.from_planar(PlanarArm.from_bars([1.0], [1.0])).frame("tip")
        >>> parent, X[:3, 3].tolist()
        (0, [1.0, 0.0, 0.0])
        """
        name = self.tip if name is None else name
        if name == self.base_name:
            return -1, np.eye(4)
        if name in self.link_names:
            return self.link_names.index(name), np.eye(4)
        for f in self.frames:
            if f.name == name:
                return int(f.parent), f.placement
        raise UnknownNameError(f"no frame {name!r}; the frames are {', '.join(self.frame_names)}",
                               key="frame", value=name)

    @property
    def reach(self) -> float:
        """An upper bound of the tip's distance from the first joint (m): the lengths of the offsets between
        consecutive joints (prismatic joints at their upper limit, when finite) plus the tip frame's offset.

        Examples
        --------
        >>> SpatialArm.from_planar(PlanarArm.default()).reach
        2.0
        """
        offsets = float(np.linalg.norm(self.placements[1:, :3, 3], axis=1).sum())
        travel = np.where(self.prismatic, np.abs(np.where(np.isfinite(self.q_max), self.q_max, 0.0)), 0.0)
        parent, X = self.frame(None)
        return offsets + float(travel.sum()) + (float(np.linalg.norm(X[:3, 3])) if parent >= 0 else 0.0)

    @property
    def is_planar(self) -> bool:
        """True if every joint is revolute and all axes are parallel in the world at ``q = 0``.

        Examples
        --------
        >>> SpatialArm.from_planar(PlanarArm.default()).is_planar
        True
        """
        if self.prismatic.any():
            return False
        R = self.base[:3, :3].copy()
        world = []
        for T, a in zip(self.placements, self.axes, strict=True):
            R = R @ T[:3, :3]
            world.append(R @ a)
        return bool(all(np.linalg.norm(np.cross(world[0], w)) < 1e-9 for w in world))

    def summary(self) -> str:
        """The chain as text: each joint (kind, world axis at ``q = 0``, limits, armature, friction), the joints
        locked and the links merged by the importer (the notes), the frames.

        Examples
        --------
        >>> print(SpatialArm.from_planar(PlanarArm.from_bars([1.0], [2.0])).summary().splitlines()[1])
        1 joint, 2 kg; base frame 'base', tip 'tip'
        """
        lines = [f"SpatialArm {self.name!r}" + (f" from {self.source}" if self.source else ""),
                 f"{self.n} joint{'s' if self.n > 1 else ''}, {float(self.masses.sum()):.6g} kg; "
                 f"base frame {self.base_name!r}, tip {self.tip!r}",
                 "  #  joint                kind       axis (world, q = 0)       q_min     q_max    qd_max   "
                 "tau_max  armature  viscous  coulomb"]
        R = self.base[:3, :3].copy()
        for i in range(self.n):
            R = R @ self.placements[i][:3, :3]
            axis = " ".join(f"{v:+.3f}" for v in R @ self.axes[i])
            kind = "prismatic" if self.prismatic[i] else "revolute"
            nums = " ".join(f"{float(getattr(self, k)[i]):9.4g}" for k in ("q_min", "q_max", "qd_max", "tau_max",
                                                                             "armature", "viscous", "coulomb"))
            lines.append(f"{i + 1:3d}  {self.joint_names[i]:<20} {kind:<10} {axis:<24} {nums}")
        lines += [f"note: {note}" for note in self.notes]
        lines.append("frames: " + ", ".join(self.frame_names))
        return "\n".join(lines)

    def replace(self, **changes: Any) -> SpatialArm:
        """A copy with some fields changed (validated again).

        Examples
        --------
        >>> arm = SpatialArm.from_planar(PlanarArm.default()).replace(viscous=[0.1] * 4)
        >>> arm.viscous.tolist()
        [0.1, 0.1, 0.1, 0.1]
        """
        return dataclasses.replace(self, **changes)

    def with_payload(self, mass: float, *, frame: str | None = None) -> SpatialArm:
        """A copy with a point mass at a frame's origin (the tip by default), added to the body that frame is
        fixed to.

        Parameters
        ----------
        mass : float
            Payload mass (kg), >= 0.
        frame : str, optional
            A name of :attr:`frame_names` on a moving body. Default the tip.

        Notes
        -----
        The body's CoM moves to ``c' = (m c + m_p d) / (m + m_p)`` and its inertia about ``c'`` is
        ``I_c + m S(c - c') + m_p S(d - c')``, ``S(x) = |x|^2 1 - x x^T`` (parallel axes), ``d`` the frame's origin
        in the body.

        Examples
        --------
        >>> arm = SpatialArm.from_planar(PlanarArm.default()).with_payload(0.5)
        >>> float(arm.masses[-1]), arm.coms[-1].round(6).tolist()
        (1.5, [0.133333, 0.0, 0.0])
        """
        msg = check_value(mass, "nonnegative")
        if msg:
            raise value_error(mass)(msg, key="payload", value=mass)
        body, X = self.frame(frame)
        if body < 0:
            raise ConfigError(f"the frame {frame or self.tip!r} is fixed to the base: a payload there does not move",
                              key="frame", value=frame or self.tip)
        m, c, d = float(self.masses[body]), self.coms[body], X[:3, 3]
        mt = m + float(mass)
        if mt <= 0:
            return self

        def shift(x: np.ndarray) -> np.ndarray:
            return float(x @ x) * np.eye(3) - np.outer(x, x)

        c_new = (m * c + float(mass) * d) / mt
        masses, coms, inertias = self.masses.copy(), self.coms.copy(), self.inertias.copy()
        inertias[body] = self.inertias[body] + m * shift(c - c_new) + float(mass) * shift(d - c_new)
        masses[body], coms[body] = mt, c_new
        return self.replace(masses=masses, coms=coms, inertias=inertias, name=f"{self.name}+{float(mass):g}kg")

    def to_dict(self) -> dict[str, Any]:
        """The arm as plain JSON-able data (lists, strings; ``inf`` limits as ``"inf"``), for a Result's file.

        Examples
        --------
        >>> arm = SpatialArm.from_planar(PlanarArm.default())
        >>> SpatialArm.from_dict(arm.to_dict()).placements.tolist() == arm.placements.tolist()
        True
        """
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                out[f.name] = [_jsonable(x) for x in v.reshape(-1).tolist()] + [list(v.shape)]
            elif f.name == "frames":
                out[f.name] = [[fr.name, fr.parent, fr.placement.reshape(-1).tolist()] for fr in v]
            else:
                out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SpatialArm:
        """The arm :meth:`to_dict` wrote (validated again)."""
        kw: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name not in data:
                continue
            v = data[f.name]
            if f.name == "frames":
                kw[f.name] = tuple(Frame(name, int(parent), np.reshape(np.array(flat, dtype=float), (4, 4)))
                                   for name, parent, flat in v)
            elif isinstance(v, list) and v and isinstance(v[-1], list):  # an array: its values, then its shape
                kw[f.name] = np.array([float(x) for x in v[:-1]]).reshape(v[-1])
            elif isinstance(v, list):
                kw[f.name] = tuple(v)
            else:
                kw[f.name] = v
        kw["prismatic"] = np.asarray(kw["prismatic"]) > 0.5
        return cls(**kw)

    # -- constructors ---------------------------------------------------------------------------
    @classmethod
    def from_planar(cls, arm: PlanarArm) -> SpatialArm:
        """The same chain as a spatial one: joints about z, the plane z = 0, the tip frame at the last link's end.

        The planar model knows only the inertia about z; the other principal moments are set to half of it
        (a flat body), which no planar motion reads.

        Parameters
        ----------
        arm : PlanarArm

        Returns
        -------
        SpatialArm
            Same dynamics and tip position in the plane z = 0; ``q`` means the same.

        Examples
        --------
        >>> sp = SpatialArm.from_planar(PlanarArm.from_bars([1.0, 0.5], [1.0, 1.0]))
        >>> sp.placements[1][:3, 3].tolist(), sp.axes[0].tolist()
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        """
        if not isinstance(arm, PlanarArm):
            raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm)
        n = arm.n
        placements = np.tile(np.eye(4), (n, 1, 1))
        for i in range(n):
            c, s = math.cos(arm.offsets[i]), math.sin(arm.offsets[i])
            placements[i, :2, :2] = ((c, -s), (s, c))
            placements[i, 0, 3] = arm.lengths[i - 1] if i else 0.0
        base = np.eye(4)
        c, s = math.cos(arm.base_angle), math.sin(arm.base_angle)
        base[:2, :2] = ((c, -s), (s, c))
        base[:2, 3] = arm.base_position
        axes = np.zeros((n, 3))
        axes[:, 2] = arm.axis_sign
        tip = np.eye(4)
        tip[0, 3] = arm.lengths[-1]
        return cls(
            placements=placements, axes=axes, prismatic=np.zeros(n, dtype=bool), masses=arm.masses,
            coms=np.column_stack([arm.com, arm.com_across, np.zeros(n)]),
            inertias=[np.diag([0.5 * i, 0.5 * i, i]) for i in arm.inertia], base=base,
            gravity=(*arm.gravity, 0.0), armature=arm.rotor_inertia, viscous=arm.viscous, coulomb=arm.coulomb,
            q_min=arm.q_min, q_max=arm.q_max, qd_max=arm.qd_max, tau_max=arm.tau_max,
            joint_names=tuple(f"joint{i + 1}" for i in range(n)), link_names=tuple(f"link{i + 1}" for i in range(n)),
            frames=(Frame("tip", n - 1, tip),), name=arm.name, source=arm.source,
        )


def check_chain(arm: Any, name: str = "arm") -> None:
    """Raise :class:`~peintre.errors.ArgumentTypeError` unless ``arm`` is a PlanarArm or a SpatialArm.

    Examples
    --------
    >>> check_chain({"n": 4})
    Traceback (most recent call last):
    ...
    peintre.errors.ArgumentTypeError: arm: expected a PlanarArm or a SpatialArm, got dict
    """
    if not isinstance(arm, (PlanarArm, SpatialArm)):
        raise ArgumentTypeError(f"expected a PlanarArm or a SpatialArm, got {type(arm).__name__}", key=name,
                                value=arm)
