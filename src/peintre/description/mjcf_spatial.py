"""Reading an MJCF file as a spatial chain, through MuJoCo's compiler: its tree of bodies, joints and
sites, then the chain to the tip (:func:`peintre.description.spatial_tree.spatial_arm`).

MuJoCo compiles the defaults, the ``childclass``, the units and the inertia from the geoms; this reader
reads the compiled model. A body with one hinge or slide joint is a moving link whose frame is moved to
the joint's anchor (``pos`` of the joint; the body's frame when the anchor is at its origin, the usual
case); a body without joints is welded to its parent; a free, ball or multi-joint body off the chain is
locked at zero like every joint off the chain (a mocap target, a free object) and named in the notes.
Sites are frames of the body they sit on. ``armature`` becomes the armature, ``damping`` the viscous and
``frictionloss`` the Coulomb friction, a limited ``range`` the position limits.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..model_spatial import SpatialArm
from .chain3d import Body, transform
from .mjcf import _load, _Mj, _quat_matrix
from .spatial_tree import Tree, TreeJoint, spatial_arm

__all__ = ["mjcf_tree", "spatial_from_mjcf"]

_KINDS = {0: "free", 1: "ball", 2: "prismatic", 3: "revolute"}  # mjtJoint: FREE, BALL, SLIDE, HINGE


def _anchor(t: _Mj, b: int) -> np.ndarray:
    """The anchor of body ``b``'s one hinge or slide joint in its frame (zero otherwise): its link frame's origin."""
    js = t.joints_of[b]
    if len(js) == 1 and int(t.m.jnt_type[js[0]]) in (2, 3):
        return np.array(t.m.jnt_pos[js[0]], dtype=float)
    return np.zeros(3)


def _joint(t: _Mj, b: int, shift: np.ndarray) -> TreeJoint:
    """The tree joint that carries body ``b`` from its parent (whose link frame is shifted by ``shift``)."""
    m = t.m
    js = t.joints_of[b]
    placement = transform(np.eye(3), -shift) @ t.placement(b) @ transform(np.eye(3), _anchor(t, b))
    parent, child = t.name("body", t.parent[b]), t.name("body", b)
    if not js:
        return TreeJoint(f"{child} (welded)", "fixed", parent, child, placement, np.zeros(3))
    kinds = [_KINDS[int(m.jnt_type[j])] for j in js]
    names = " + ".join(t.name("joint", j) for j in js)
    if len(js) > 1:
        return TreeJoint(names, " + ".join(kinds), parent, child, placement, np.zeros(3))
    j = js[0]
    dof = int(m.jnt_dofadr[j])
    fields = {"armature": float(m.dof_armature[dof]), "viscous": float(m.dof_damping[dof]),
              "coulomb": float(m.dof_frictionloss[dof])}
    if m.jnt_limited[j]:
        fields["q_min"], fields["q_max"] = (float(v) for v in m.jnt_range[j])
    return TreeJoint(names, kinds[0], parent, child, placement, np.array(m.jnt_axis[j], dtype=float), fields)


def mjcf_tree(path_or_xml: str | os.PathLike[str]) -> tuple[Tree, str, np.ndarray]:
    """The compiled model's tree (bodies and sites as links), the ``<mujoco model>`` and the gravity (3,).

    Parameters
    ----------
    path_or_xml : str or path-like
        An MJCF file, or MJCF text.
    """
    mj, source, model = _load(path_or_xml)
    t = _Mj(mj, model, source)
    bodies, joints = {}, []
    for b in range(model.nbody):
        shift = _anchor(t, b)
        bodies[t.name("body", b)] = t.body(b).moved(transform(np.eye(3), -shift))
        if b:
            joints.append(_joint(t, b, _anchor(t, t.parent[b])))
    for s in range(model.nsite):
        b = int(model.site_bodyid[s])
        X = transform(_quat_matrix(mj, model.site_quat[s]), np.array(model.site_pos[s], dtype=float))
        name = t.name("site", s)
        bodies[name] = Body.empty()
        joints.append(TreeJoint(f"{name} (site)", "fixed", t.name("body", b), name,
                                transform(np.eye(3), -_anchor(t, b)) @ X, np.zeros(3)))
    notes = [f"link {t.name('body', b)!r}: its frame is at its joint's anchor {_anchor(t, b).tolist()}"
             for b in range(model.nbody) if _anchor(t, b).any()]
    return Tree(source, t.name("body", 0), bodies, joints, notes), _model_name(model), np.array(model.opt.gravity)


def _model_name(model) -> str:  # noqa: ANN001
    return model.names[: model.names.find(b"\0")].decode() or "arm"


def spatial_from_mjcf(path_or_xml: str | os.PathLike[str], *, tip: str | None = None, gravity: Any = None,
                      name: str | None = None) -> SpatialArm:
    """Import the chain from an MJCF's world body to ``tip`` (a body or a site) as a
    :class:`~peintre.model_spatial.SpatialArm`.

    Parameters
    ----------
    path_or_xml : str or path-like
        An MJCF file, or MJCF text.
    tip : str, optional
        The body or site at the end of the chain; default the tree's only leaf (several are refused, named).
    gravity : array_like, shape (3,), optional
        Gravity in the world (m/s^2); default the model's ``<option gravity>``.
    name : str, optional
        The arm's name; default the ``<mujoco model>``.

    Returns
    -------
    SpatialArm
        ``q`` is MuJoCo's ``qpos`` of the chain's joints; gravity the model's ``<option gravity>``.

    Examples
    --------
    >>> xml = '''<mujoco model="p"><worldbody><body><joint axis="0 1 0" armature="0.1"/>
    ...   <geom type="sphere" pos="0 0 -1" size="0.05" mass="2"/>
    ...   <body pos="0 0 -1"><joint axis="1 0 0"/><geom type="sphere" pos="0 0 -1" size="0.05" mass="1"/>
    ...   </body></body></worldbody></mujoco>'''
    >>> arm = spatial_from_mjcf(xml)
    >>> arm.n, float(arm.armature[0]), arm.is_planar
    (2, 0.1, False)
    """
    tree, model_name, g = mjcf_tree(path_or_xml)
    return spatial_arm(tree, tip, name=model_name if name is None else name, gravity=g if gravity is None else gravity)
