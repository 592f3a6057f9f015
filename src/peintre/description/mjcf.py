"""MJCF import (MuJoCo's XML) of a planar chain of hinge joints, through the optional ``mujoco`` package.

MuJoCo's own compiler reads the file (default classes, ``childclass``, ``angle="degree"``, inertia from
the geoms, ``fusestatic`` ...), so peintre sees exactly the model MuJoCo simulates: per body its pose in
the parent, mass, CoM and principal inertia; per joint its type, anchor, axis, range, damping,
``frictionloss`` and ``armature``. The chain runs from the world to the tip (``tip=``: a site or a
body): every joint on it must be a hinge, all axes parallel (see :mod:`peintre.description.chain3d` for the
reduction to the plane). Bodies without joints welded to a link are merged into it (as MuJoCo
does); bodies and joints outside the chain that hang from the world or from the fixed base (a
target, a cart, props) are left out with a note naming them; a jointed body hanging from a link is a
branch and is refused.

``mujoco`` is imported only when an MJCF file is read; without it the error says how to install it.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._validate import body_physics
from ..errors import ArgumentTypeError, ConfigError
from ..model import PlanarArm
from .chain3d import (
    Body,
    ImportedRobot,
    MovingJoint,
    _compose,
    build_arm,
    inertia_floor,
    plane_gravity,
    reduce_chain,
    transform,
)

__all__ = ["MjcfWarning", "from_mjcf", "read_mjcf"]


MJCF_STRING = "<mjcf string>"  #: the source named for MJCF given as text


class MjcfWarning(UserWarning):
    """Something of an MJCF file that peintre left out or reinterpreted (a note)."""


def _mujoco(source: str) -> Any:
    try:
        import mujoco
    except ImportError as exc:
        raise ConfigError(
            "reading MJCF needs the 'mujoco' package, which is not installed: pip install mujoco "
            "(or pip install 'peintre[test]')",
            source=source,
        ) from exc
    return mujoco


def _load(path_or_xml: str | os.PathLike[str]) -> tuple[Any, str, Any]:
    if isinstance(path_or_xml, str) and path_or_xml.lstrip().startswith("<"):
        source = MJCF_STRING
        mj = _mujoco(source)
        loader = lambda: mj.MjModel.from_xml_string(path_or_xml)  # noqa: E731
    elif isinstance(path_or_xml, (str, os.PathLike)):
        p = Path(path_or_xml)
        source = str(p)
        if not p.is_file():
            raise ConfigError("no such MJCF file" if not p.exists() else "is not a file", source=source)
        mj = _mujoco(source)
        loader = lambda: mj.MjModel.from_xml_path(str(p))  # noqa: E731
    else:
        raise ArgumentTypeError(f"expected MJCF text or a file path, got {type(path_or_xml).__name__}",
                                key="path_or_xml", value=path_or_xml)
    _check_inertials(path_or_xml if source == MJCF_STRING else Path(path_or_xml), source)
    try:
        model = loader()
    except ValueError as exc:  # MuJoCo's compiler: the message has the element and line
        raise ConfigError(f"MuJoCo cannot compile it: {str(exc).strip()}", source=source) from None
    return mj, source, model


def _check_inertials(text_or_path: str | Path, source: str) -> None:
    """The inertials the file writes (``diaginertia``, ``fullinertia``) checked by the rules of every robot file
    (:func:`peintre._validate.body_physics`), with the same words as for URDF; inertia that MuJoCo computes
    from geoms is physical by construction. A file that is not XML is left to MuJoCo's message."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text_or_path) if isinstance(text_or_path, str) else ET.parse(text_or_path).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return
    for i, body in enumerate(root.iter("body")):
        el = body.find("inertial")
        if el is None:
            continue
        where = f"body {body.get('name') or i!r}"
        try:
            mass = float(el.get("mass", "nan"))
            diag, full = el.get("diaginertia"), el.get("fullinertia")
            if full is not None:
                xx, yy, zz, xy, xz, yz = (float(v) for v in full.split())
                ten = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
            elif diag is not None:
                ten = np.diag([float(v) for v in diag.split()])
            else:
                continue
        except ValueError:
            continue  # not numbers, or not 3 / 6 of them: MuJoCo names it
        impossible = body_physics(mass, ten) if np.isfinite(mass) else None
        if impossible:
            raise ConfigError(f"<inertial>: {impossible}", source=source, key=where, value=ten.tolist())


def _quat_matrix(mj: Any, quat: np.ndarray) -> np.ndarray:
    if np.array_equal(quat, [1.0, 0.0, 0.0, 0.0]):
        return np.eye(3)
    R = np.empty(9)
    mj.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)


class _Mj:
    """The compiled model's tree, with names."""

    def __init__(self, mj: Any, model: Any, source: str) -> None:
        self.mj, self.m, self.source = mj, model, source
        self.parent = [int(p) for p in model.body_parentid]
        self.children: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
        for b in range(1, model.nbody):
            self.children[self.parent[b]].append(b)
        self.joints_of: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
        for j in range(model.njnt):
            self.joints_of[int(model.jnt_bodyid[j])].append(j)

    def name(self, kind: str, i: int) -> str:
        obj = getattr(self.m, kind)(i)
        return obj.name or f"{kind} {i}"

    def placement(self, b: int) -> np.ndarray:
        return transform(_quat_matrix(self.mj, self.m.body_quat[b]), np.array(self.m.body_pos[b], dtype=float))

    def body(self, b: int) -> Body:
        R = _quat_matrix(self.mj, self.m.body_iquat[b])
        inertia = np.diag(np.array(self.m.body_inertia[b], dtype=float))
        return Body(float(self.m.body_mass[b]), np.array(self.m.body_ipos[b], dtype=float), R @ inertia @ R.T)

    def subtree(self, b: int) -> list[int]:
        out = [b]
        for c in self.children[b]:
            out += self.subtree(c)
        return out

    def welded(self, b: int, stop: int | None) -> Body:
        """Body ``b`` with its jointless descendants (not through ``stop``), in ``b``'s frame."""
        acc = self.body(b)
        for c in self.children[b]:
            if c == stop:
                continue
            if self.joints_of[c]:
                names = ", ".join(repr(self.name("joint", j)) for j in self.joints_of[c])
                raise ConfigError(
                    f"(joints {names}) hangs from the link {self.name('body', b)!r}: a branch that moves mass the "
                    "arm does not model; expected a serial chain to the tip (choose the last link's site or body)",
                    source=self.source,
                    key=f"body {self.name('body', c)!r}",
                )
            acc = acc.plus(self.welded(c, None).moved(self.placement(c)))
        return acc


def _tip(t: _Mj, tip: str | None, notes: list[str]) -> tuple[int, np.ndarray, str]:
    """``(body, point in the body frame, name)`` of the tip."""
    m, mj = t.m, t.mj
    if tip is not None:
        sid = mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, tip)
        if sid >= 0:
            return int(m.site_bodyid[sid]), np.array(m.site_pos[sid], dtype=float), tip
        bid = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, tip)
        if bid >= 0:
            return bid, np.zeros(3), tip
        sites = [t.name("site", i) for i in range(m.nsite)]
        raise ConfigError(
            f"tip={tip!r}: no such site or body; expected one of the sites {', '.join(sites) or '(none)'} or a body",
            source=t.source,
            key="tip",
            value=tip,
        )
    hinge_bodies = [b for b in range(m.nbody) if any(m.jnt_type[j] == mj.mjtJoint.mjJNT_HINGE for j in t.joints_of[b])]
    if not hinge_bodies:
        raise ConfigError("no hinge joint: expected a chain of at least one", source=t.source)
    last = max(hinge_bodies, key=lambda b: len(_path(t, b)))
    welded = [b for b in t.subtree(last) if all(not t.joints_of[x] for x in _path(t, b)[len(_path(t, last)) :])]
    sites = [s for s in range(m.nsite) if int(m.site_bodyid[s]) in welded]
    if sites:
        s = sites[0]
        others = f" (also on it: {', '.join(repr(t.name('site', x)) for x in sites[1:])})" if len(sites) > 1 else ""
        notes.append(f"no tip= given: took site {t.name('site', s)!r} as the tip{others}")
        b = int(m.site_bodyid[s])
        return b, np.array(m.site_pos[s], dtype=float), t.name("site", s)
    leaves = [b for b in welded if b != last]
    if leaves:
        notes.append(f"no tip= given: took body {t.name('body', leaves[-1])!r} as the tip")
        return leaves[-1], np.zeros(3), t.name("body", leaves[-1])
    com = np.array(m.body_ipos[last], dtype=float)
    if np.linalg.norm(com - m.jnt_pos[t.joints_of[last][0]]) > 1e-9:
        notes.append(f"no tip= given and no site: took the centre of mass of body {t.name('body', last)!r} as the tip")
        return last, com, t.name("body", last)
    raise ConfigError(
        f"cannot tell where the tip is: body {t.name('body', last)!r} has no site and no welded child; "
        "expected tip=NAME (a site or a body)",
        source=t.source,
    )


def _path(t: _Mj, b: int) -> list[int]:
    """Bodies from the world's child down to ``b``."""
    out = []
    while b != 0:
        out.append(b)
        b = t.parent[b]
    return out[::-1]


# Alike on purpose: read_urdf/from_urdf and read_mjcf/from_mjcf take the same keywords (tip=, gravity=,
# name=) with the same numpydoc text, since load_robot passes them to either; the shared work is in chain3d.
def read_mjcf(
    path_or_xml: str | os.PathLike[str],
    *,
    tip: str | None = None,
    gravity: Any = None,
    name: str | None = None,
) -> ImportedRobot:
    """Import a planar chain of hinges from MJCF, with the plane, the tip and notes (see :func:`from_mjcf`).

    Examples
    --------
    >>> xml = '''<mujoco><worldbody><body name="a"><joint name="j" axis="0 1 0"/>
    ...   <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" mass="1"/>
    ...   <site name="tip" pos="0 0 -0.5"/></body></worldbody></mujoco>'''
    >>> robot = read_mjcf(xml)
    >>> robot.arm.n, robot.tip, round(float(robot.arm.lengths[0]), 12)
    (1, 'tip', 0.5)
    """
    mj, source, model = _load(path_or_xml)
    t = _Mj(mj, model, source)
    notes: list[str] = []
    tip_body, tip_point, tip_name = _tip(t, tip, notes)
    path = _path(t, tip_body)
    jbodies = [b for b in path if t.joints_of[b]]
    if not jbodies:
        raise ConfigError(f"no joint between the world and the tip {tip_name!r}: expected hinges", source=source)
    for b in jbodies:
        js = t.joints_of[b]
        kinds = [int(model.jnt_type[j]) for j in js]
        if len(js) > 1 or kinds[0] != mj.mjtJoint.mjJNT_HINGE:
            names = ", ".join(
                f"{t.name('joint', j)!r} ({mj.mjtJoint(k).name[6:].lower()})" for j, k in zip(js, kinds, strict=True)
            )
            raise ConfigError(
                f"joints {names} on the chain to the tip: expected one hinge per body (a planar revolute chain)",
                source=source,
                key=f"body {t.name('body', b)!r}",
            )
    _note_left_out(t, path, jbodies[0], notes)
    joints = _moving_joints(t, path, jbodies, notes)
    base = np.eye(4)
    for b in path[: path.index(jbodies[0])]:
        base = _compose(base, t.placement(b))
    anchor = np.array(model.jnt_pos[t.joints_of[jbodies[-1]][0]], dtype=float)
    tip_T = np.eye(4)
    for b in path[path.index(jbodies[-1]) + 1 :]:
        tip_T = _compose(tip_T, t.placement(b))
    tip_xyz = tip_T[:3, :3] @ tip_point + tip_T[:3, 3] - anchor
    g3, g2 = _gravity(source, model, gravity)
    red = reduce_chain(source, base, joints, tip_xyz, tip_name, g3, g2)
    notes += red.notes
    refs = np.array([float(model.qpos0[model.jnt_qposadr[t.joints_of[b][0]]]) for b in jbodies])
    red.fields["offsets"] = red.fields["offsets"] - refs  # type: ignore[operator]
    if refs.any():
        notes.append("joint ref (qpos0) values moved into the zero offsets: q = 0 is MuJoCo's qpos = 0")
    inertia_floor(red.fields, joints, notes)
    model_name = str(getattr(model, "names", b"")[:].split(b"\x00", 1)[0].decode() or "arm")
    arm = build_arm(model_name if name is None else name, source, red.fields, from_text=MJCF_STRING)
    return ImportedRobot(arm, red.plane, tip_name, tuple(j.name for j in joints), tuple(notes))


def _moving_joints(t: _Mj, path: list[int], jbodies: list[int], notes: list[str]) -> list[MovingJoint]:
    m = t.m
    out: list[MovingJoint] = []
    prev_anchor = np.zeros(3)
    for k, b in enumerate(jbodies):
        j = t.joints_of[b][0]
        anchor = np.array(m.jnt_pos[j], dtype=float)
        # the link frame: the body frame moved to the joint anchor
        placement = np.eye(4)
        placement[:3, 3] = -prev_anchor
        start = path.index(jbodies[k - 1]) + 1 if k else path.index(b)
        for bb in path[start : path.index(b) + 1]:
            placement = _compose(placement, t.placement(bb))
        placement = _compose(placement, transform(np.eye(3), anchor))
        body = _welded_chain(t, path, b, jbodies[k + 1] if k + 1 < len(jbodies) else None)
        body = body.moved(transform(np.eye(3), -anchor))
        fields = {
            "viscous": float(m.dof_damping[m.jnt_dofadr[j]]),
            "coulomb": float(m.dof_frictionloss[m.jnt_dofadr[j]]),
            "rotor_inertia": float(m.dof_armature[m.jnt_dofadr[j]]),
        }
        if m.jnt_limited[j]:
            fields["q_min"], fields["q_max"] = (float(v) for v in m.jnt_range[j])
        out.append(MovingJoint(t.name("joint", j), t.name("body", b), placement, np.array(m.jnt_axis[j], dtype=float),
                               body, fields))
        prev_anchor = anchor
    return out


def _welded_chain(t: _Mj, path: list[int], b: int, next_jointed: int | None) -> Body:
    """Body ``b`` with the jointless bodies of the path after it (up to the next jointed one) and theirs."""
    if next_jointed is None:
        return t.welded(b, None)
    acc = Body.empty()
    T = np.eye(4)
    i = path.index(b)
    while True:
        nxt = path[i + 1]
        acc = acc.plus(t.welded(path[i], nxt).moved(T))
        if nxt == next_jointed:
            return acc
        T = _compose(T, t.placement(nxt))
        i += 1


def _note_left_out(t: _Mj, path: list[int], first: int, notes: list[str]) -> None:
    """Name the bodies that hang from the world or the fixed base and are not part of the arm."""
    base_bodies = [0, *path[: path.index(first)]]
    left = []
    for b in base_bodies:
        for c in t.children[b]:
            if c in path:
                continue
            sub = t.subtree(c)
            jn = [t.name("joint", j) for x in sub for j in t.joints_of[x]]
            mocap = bool(t.m.body_mocapid[c] >= 0)
            if jn or mocap:
                what = f"joints {', '.join(map(repr, jn))}" if jn else "mocap"
                left.append(f"{t.name('body', c)!r} ({what})")
    if left:
        notes.append(f"left out, not part of the arm: bodies {', '.join(left)}")


def _gravity(source: str, model: Any, gravity: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
    if gravity is None:
        return np.array(model.opt.gravity, dtype=float), None
    return plane_gravity(gravity, source, "the world frame")


# Alike on purpose: read_urdf/from_urdf and read_mjcf/from_mjcf take the same keywords (tip=, gravity=,
# name=) with the same numpydoc text, since load_robot passes them to either; the shared work is in chain3d.
def from_mjcf(
    path_or_xml: str | os.PathLike[str],
    *,
    tip: str | None = None,
    gravity: Any = None,
    name: str | None = None,
) -> PlanarArm:
    """Import a planar arm from an MJCF file (or text) through MuJoCo's compiler.

    Parameters
    ----------
    path_or_xml : str or path-like
        An MJCF file, or MJCF text (a string starting with ``<``).
    tip : str, optional
        A site or body name: the tip. Default: the first site on the last jointed body (or its welded
        children), else its last welded child body; a :class:`MjcfWarning` names it.
    gravity : array_like, shape (3,) or (2,), optional
        Gravity (m/s^2) in the world frame (3 values, projected into the plane) or in the plane
        (2 values). Default: the model's ``<option gravity>`` (MuJoCo's default ``(0, 0, -9.81)``).
    name : str, optional
        The arm's name. Default: the ``<mujoco model>``.

    Returns
    -------
    PlanarArm
        Joint angles are MuJoCo's ``qpos`` of the hinges; ``armature`` becomes the rotor inertia,
        ``damping`` the viscous and ``frictionloss`` the Coulomb friction, a limited ``range`` the
        joint limits.

    Raises
    ------
    ConfigError
        ``mujoco`` not installed; MuJoCo cannot compile the file (its message); a joint on the chain
        that is not a hinge, two joints in a body, non-parallel axes, a jointed body hanging from a
        link (a branch); the tip not found.

    Examples
    --------
    >>> xml = '''<mujoco model="p"><worldbody><body><joint axis="0 -1 0" armature="0.1"/>
    ...   <geom type="sphere" pos="0 0 -1" size="0.05" mass="2"/></body></worldbody></mujoco>'''
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     arm = from_mjcf(xml)
    >>> round(float(arm.rotor_inertia[0]), 12), round(float(arm.masses[0]), 12)
    (0.1, 2.0)
    """
    robot = read_mjcf(path_or_xml, tip=tip, gravity=gravity, name=name)
    for note in robot.notes:
        warnings.warn(f"{robot.arm.source or MJCF_STRING}: {note}", MjcfWarning, stacklevel=2)
    return robot.arm
