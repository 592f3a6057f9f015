"""A serial chain of parallel revolute joints in 3-D, reduced to a :class:`~peintre.model.PlanarArm`.

Internal, shared by the URDF and MJCF importers. They describe the chain at ``q = 0`` as a base frame,
then per moving joint the placement of its (child) link frame in the previous link frame, its axis in
that frame and the link's rigid body (fixed descendants already merged), and the tip point in the last
link frame. :func:`reduce_chain` checks that the axes are parallel and expresses everything in the
plane perpendicular to them:

* the plane normal ``n`` is the first joint's axis; a joint whose axis points the other way gets
  ``axis_sign = -1`` (the joint coordinates stay the file's);
* the in-plane basis ``(e1, e2)``: ``e2`` against gravity's in-plane part if it has one (so a pendulum
  hangs down in the drawings), else ``e1`` along the base frame's x (or y) projected;
* link i's length is the in-plane distance from joint i to joint i+1 (to the tip for the last link)
  and its direction sets the zero offsets: ``offsets_0 = theta_0(q=0)``, ``offsets_i = theta_i(q=0) -
  theta_{i-1}(q=0)``, so an origin across the link becomes a longer link turned by an offset; the CoM
  is then expressed along and across that direction. Offsets along the axis do not change planar
  motion and are dropped.
* the inertia about the axis through the CoM is ``n^T I n`` (products of inertia included).

Everything is computed from relative vectors in each link's frame, so a chain already in the x-y plane
with zero rotations (peintre's own export) comes back bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import some_mass
from ..errors import ConfigError
from ..model import LINK_FIELDS, PlanarArm

__all__ = [
    "Body",
    "ImportedRobot",
    "MovingJoint",
    "Plane",
    "build_arm",
    "inertia_floor",
    "plane_gravity",
    "reduce_chain",
    "rpy_matrix",
    "transform",
]

_PARALLEL_TOL = 1e-9  # |a_i x n| above which two axes are not parallel


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw rotation ``Rz(y) Ry(p) Rx(r)`` (3, 3); exact identity for zeros."""
    if r == 0.0 and p == 0.0 and y == 0.0:
        return np.eye(3)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The homogeneous 4 x 4 transform of a rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def _compose(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A B`` for 4 x 4 transforms, exact when either rotation is the identity."""
    if np.array_equal(A[:3, :3], np.eye(3)):
        out = B.copy()
        out[:3, 3] = A[:3, 3] + B[:3, 3] if A[:3, 3].any() else B[:3, 3]
        return out
    return A @ B


@dataclass
class Body:
    """A rigid body in a link frame: mass (kg), CoM (3,) (m) and inertia (3, 3) about the CoM (kg m^2)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @staticmethod
    def empty() -> Body:
        return Body(0.0, np.zeros(3), np.zeros((3, 3)))

    def moved(self, T: np.ndarray) -> Body:
        """The body expressed in the frame in which ``T`` places its own frame."""
        if np.array_equal(T, np.eye(4)):
            return self
        R = T[:3, :3]
        return Body(self.mass, R @ self.com + T[:3, 3], R @ self.inertia @ R.T)

    def plus(self, other: Body) -> Body:
        """The two bodies as one (parallel-axis theorem); ``self`` unchanged if ``other`` is massless."""
        if other.mass == 0.0 and not other.inertia.any():
            return self
        if self.mass == 0.0 and not self.inertia.any():
            return other
        m = self.mass + other.mass
        c = (self.mass * self.com + other.mass * other.com) / m if m > 0 else self.com

        def shifted(b: Body) -> np.ndarray:
            d = b.com - c
            return b.inertia + b.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))

        return Body(m, c, shifted(self) + shifted(other))


@dataclass
class MovingJoint:
    """One revolute joint at ``q = 0``, as an importer read it."""

    name: str
    link: str  #: its child link (or body)
    placement: np.ndarray  #: (4, 4) child link frame in the previous link frame (or the base frame)
    axis: np.ndarray  #: (3,) in the child link frame
    body: Body  #: the child link with its fixed descendants, in the child link frame
    fields: dict[str, float] = field(default_factory=dict)  #: q_min, q_max, viscous, ... if known


@dataclass(frozen=True)
class Plane:
    """The plane of motion in the file's base frame: origin-free basis ``e1, e2`` and normal ``n``."""

    e1: np.ndarray
    e2: np.ndarray
    normal: np.ndarray

    def project(self, v: np.ndarray) -> np.ndarray:
        """In-plane coordinates ``(v . e1, v . e2)`` of a vector or point (..., 3)."""
        v = np.asarray(v, dtype=float)
        return np.stack([v @ self.e1, v @ self.e2], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def choose_plane(normal: np.ndarray, gravity: np.ndarray | None) -> Plane:
    """The in-plane basis (see the module doc); exactly ``x, y`` for the normal ``+z`` without gravity."""
    n = normal
    if gravity is not None:
        gp = gravity - (gravity @ n) * n
        if np.linalg.norm(gp) > 1e-9 * max(np.linalg.norm(gravity), 1.0):
            e2 = _unit(-gp)
            return Plane(np.cross(e2, n), e2, n)
    if np.array_equal(n, [0.0, 0.0, 1.0]):
        return Plane(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), n)
    p = np.array([1.0, 0.0, 0.0]) - n[0] * n  # the base x projected, or y if x is the normal
    if not np.linalg.norm(p) > 1e-6:
        p = np.array([0.0, 1.0, 0.0]) - n[1] * n
    e1 = _unit(p)
    return Plane(e1, np.cross(n, e1), n)


def _wrap(a: float) -> float:
    """An angle in (-pi, pi]; exact for angles already inside."""
    if -math.pi < a <= math.pi:
        return a
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@dataclass
class Reduced:
    """What :func:`reduce_chain` gives: PlanarArm fields, the plane, gravity's in-plane part, notes."""

    fields: dict[str, object]
    plane: Plane
    notes: list[str]


def reduce_chain(
    source: str,
    base: np.ndarray,
    joints: list[MovingJoint],
    tip: np.ndarray,
    tip_name: str,
    gravity: np.ndarray | None,
    gravity_plane: np.ndarray | None = None,
) -> Reduced:
    """Reduce a chain of parallel revolute joints to planar-arm fields (see the module doc).

    ``base`` (4, 4) places the first joint's parent frame in the file's base frame; ``tip`` (3,) is the
    tip point in the last link frame; ``gravity`` (3,) is in the base frame, or ``gravity_plane`` (2,)
    is already in the plane (peintre's own files).
    """
    if not joints:
        raise ConfigError("no revolute or continuous joint: expected a chain of at least one", source=source)
    R_parent = base[:3, :3]
    pos_parent = base[:3, 3]
    rots, origins = [], []
    for j in joints:
        R = R_parent @ j.placement[:3, :3] if not np.array_equal(j.placement[:3, :3], np.eye(3)) else R_parent
        rots.append(R)
        origins.append(R_parent @ j.placement[:3, 3])
        R_parent = R
    axes = [_unit(R @ j.axis) for R, j in zip(rots, joints, strict=True)]
    n = axes[0]
    for j, a in zip(joints, axes, strict=True):
        if np.linalg.norm(np.cross(a, n)) > _PARALLEL_TOL:
            raise ConfigError(
                f"axis {_fmt(a)} is not parallel to joint {joints[0].name!r} axis {_fmt(n)} "
                "(in the base frame): expected parallel axes (a planar chain)",
                source=source,
                key=f"joint {j.name!r}",
            )
    notes: list[str] = []
    if gravity_plane is not None:
        plane = choose_plane(n, None)
        g2 = np.asarray(gravity_plane, dtype=float)
    else:
        plane = choose_plane(n, gravity)
        g2 = plane.project(gravity)
        along = float(gravity @ n)
        if abs(along) > 1e-12:
            notes.append(
                f"gravity {_fmt(gravity)} m/s^2 has {along:.6g} m/s^2 along the joint axes: it does no work "
                f"(the plane keeps {_fmt(g2)})"
            )
    base_xy = plane.project(pos_parent + origins[0])
    fields = _planar_fields(source, joints, rots, origins, tip, tip_name, plane, base_xy, g2)
    fields["axis_sign"] = np.array([1.0 if a @ n > 0 else -1.0 for a in axes])
    if fields["lengths"][-1] == 0.0:
        notes.append(f"the tip {tip_name!r} is at joint {joints[-1].name!r}: the last link has length 0 (its mass "
                     "and inertia are kept; the dynamics need no tip)")
    return Reduced(fields, plane, notes)


def _planar_fields(source, joints, rots, origins, tip, tip_name, plane, base_xy, g2) -> dict[str, object]:
    nj = len(joints)
    seg = [plane.project(origins[i + 1]) for i in range(nj - 1)] + [plane.project(rots[-1] @ tip)]
    ends = [j.name for j in joints[1:]] + [tip_name]
    lengths, theta = [], []
    for i, d in enumerate(seg):
        length = math.hypot(float(d[0]), float(d[1]))
        if not length > 1e-12 and i == nj - 1:  # the tip at the last joint: a last link of zero length, which
            lengths.append(0.0)                 # continues the direction of the link before it
            theta.append(theta[-1] if theta else 0.0)
            continue
        if not length > 1e-12:
            raise ConfigError(
                f"joint {joints[i].name!r} and {ends[i]!r} are at the same point of the plane: expected a "
                "link of positive length (merge the joints, or choose another tip)",
                source=source,
                key=f"joint {joints[i].name!r}",
            )
        lengths.append(length)
        theta.append(math.atan2(float(d[1]), float(d[0])))
    offsets = [theta[0]] + [_wrap(theta[i] - theta[i - 1]) for i in range(1, nj)]
    com, across, inertia, masses = [], [], [], []
    for i, j in enumerate(joints):
        b = j.body
        cp = plane.project(rots[i] @ b.com)
        c, s = math.cos(theta[i]), math.sin(theta[i])
        com.append(float(cp[0] * c + cp[1] * s))
        across.append(float(cp[1] * c - cp[0] * s) + 0.0)
        Iw = b.inertia if np.array_equal(rots[i], np.eye(3)) else rots[i] @ b.inertia @ rots[i].T
        inertia.append(float(plane.normal @ Iw @ plane.normal))
        masses.append(float(b.mass))
    fields: dict[str, object] = {
        "lengths": np.array(lengths),
        "masses": np.array(masses),
        "com": np.array(com),
        "com_across": np.array(across),
        "inertia": np.array(inertia),
        "offsets": np.array(offsets),
        "base_position": base_xy,
        "gravity": g2,
    }
    keys = sorted({k for j in joints for k in j.fields})
    for k in keys:
        fields[k] = np.array([j.fields.get(k, _FIELD_DEFAULT[k]) for j in joints])
    return fields


#: A joint field an importer did not read takes PlanarArm's default (no limit, no friction, ...).
_FIELD_DEFAULT = {k: d for k, (_, d) in LINK_FIELDS.items() if d is not None}


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in v) + ")"


# -- what both importers (URDF and MJCF) do after the reduction ----------------------------------------
@dataclass(frozen=True)
class ImportedRobot:
    """What an importer read: the arm, the plane it moves in, the tip frame, the joints and notes.

    Parameters
    ----------
    arm : PlanarArm
        The planar arm; ``arm.source`` names the file.
    plane : Plane
        The plane of motion in the file's base frame: in-plane unit axes ``e1``, ``e2`` and the
        normal (the joints' axis), each shape (3,). A point ``p`` of the file is at
        ``plane.project(p)`` in the arm's plane.
    tip : str
        The link, frame, site or body taken as the tip.
    joints : tuple of str
        The file's names of the arm's joints, base first.
    notes : tuple of str
        What the importer reinterpreted or left out (also given as warnings by ``from_urdf``).
    """

    arm: PlanarArm
    plane: Plane
    tip: str
    joints: tuple[str, ...]
    notes: tuple[str, ...]


def plane_gravity(gravity: Any, source: str, frame: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A user's ``gravity=``: ``(g in the base frame, None)`` for 3 numbers, ``(None, g in the plane)`` for 2.

    ``frame`` names the base frame in the message (``"the world frame"``, ``"the file's base frame"``).
    """
    try:
        g = np.array(gravity, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        g = np.array([math.nan])
    if g.shape == (2,):
        return None, g
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ConfigError(
            f"expected 3 finite numbers (in {frame}) or 2 (in the plane), in m/s^2, got {gravity!r}",
            source=source,
            key="gravity",
            value=gravity,
        )
    return g, None


def inertia_floor(fields: dict[str, Any], joints: list[MovingJoint], notes: list[str]) -> None:
    """A link with no inertia about the axis gets 1e-12 kg m^2 (M stays definite), with a note."""
    inertia = fields["inertia"]
    for i, v in enumerate(inertia):
        if not v > 0:
            if v < -1e-12:
                raise ConfigError(
                    f"inertia about the joint axis {v!r} kg m^2 < 0: expected a physical inertia tensor",
                    key=f"link {joints[i].link!r}",
                )
            inertia[i] = 1e-12
            notes.append(f"link {joints[i].link!r} has no inertia about the joint axis: 1e-12 kg m^2 used")


def build_arm(name: str, source: str, fields: dict[str, Any], *, from_text: str) -> PlanarArm:
    """The PlanarArm of the reduced fields; ``arm.source`` is ``source`` unless it is ``from_text``
    (the label of text given inline). An error keeps PlanarArm's message and gains the source."""
    massless = some_mass(fields["masses"])  # the rule of every robot file (TOML too)
    if massless:
        raise ConfigError(f"{massless} (the links of the chain, fixed children merged)", source=source,
                          key="mass", value=list(fields["masses"]))
    try:
        return PlanarArm(name=name, source="" if source == from_text else source, **fields)
    except ConfigError as exc:  # e.g. a bad gravity argument: keep the message, add the source
        msg = str(exc).removeprefix(f"{exc.key}: ") if exc.key else str(exc)
        raise ConfigError(msg, source=source, key=exc.key, value=exc.value) from exc
