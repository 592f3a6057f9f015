"""Reading a URDF file as a spatial chain: its tree of links and joints, then the chain to the tip
(:func:`peintre.description.spatial_tree.spatial_arm`).

Every joint type of URDF is read: revolute, continuous and prismatic joints move; fixed joints are merged;
a floating or planar joint off the chain is locked at zero like any other joint off the chain (one on the
chain is refused). Limits, ``<dynamics damping friction>`` and inertials are read by the same code as
the planar reader (:mod:`peintre.description.urdf.parse`); visual and collision geometry is ignored.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ...model_spatial import SpatialArm
from ..spatial_tree import Tree, TreeJoint, spatial_arm
from .parse import _gravity, _joint_fields, _read, _Reader, _root, _rotor_inertias, _Urdf

__all__ = ["urdf_tree", "spatial_from_urdf"]


def urdf_tree(path_or_xml: str | os.PathLike[str], gravity: Any = None) -> tuple[Tree, str, np.ndarray]:
    """The URDF's tree (links' bodies in their frames, joints at ``q = 0``), the ``<robot name>`` and gravity.

    Parameters
    ----------
    path_or_xml : str or path-like
        A URDF file, or URDF text (a string starting with ``<``).
    gravity : array_like, shape (3,), optional
        See :func:`spatial_from_urdf`.

    Returns
    -------
    tree : Tree
    name : str
    gravity : ndarray, shape (3,)
        In the root link's frame (m/s^2).
    """
    text, source = _read(path_or_xml)
    rd = _Reader(source)
    root = _root(rd, text)
    doc = _Urdf(rd, root)
    notes: list[str] = []
    own = root.find("peintre")  # a file peintre wrote: its gravity in the plane z = 0 and its rotor inertias
    g3, g2 = _gravity(rd, gravity, own)
    if g2 is not None and own is None:
        raise rd.error(f"gravity = {gravity!r}: expected 3 numbers (m/s^2) in the root link's frame", "gravity")
    rotor = _rotor_inertias(rd, own)
    joints = []
    for el in root.findall("joint"):
        jname = el.get("name", "?")
        where = f"joint {jname!r}"
        kind = el.get("type", "")
        fields = _joint_fields(rd, el, notes, own=own is not None) if kind in ("revolute", "continuous", "prismatic") \
            else {}
        fields["armature"] = rotor.get(jname, 0.0)
        axis = np.array(rd.triple(el.find("axis"), "xyz", where, "1 0 0"))
        if kind != "fixed" and not axis.any():
            raise rd.error("<axis xyz='0 0 0'>: expected a non-zero axis", where)
        parent = el.find("parent").get("link", "")  # type: ignore[union-attr]
        joints.append(TreeJoint(jname, kind, parent, doc.child(el), doc.origin(el, where), axis, fields))
    bodies = {lk: doc.body(lk) for lk in doc.links}
    g = np.array([*g2, 0.0]) if g3 is None else g3
    return Tree(source, doc.root, bodies, joints, notes), root.get("name", "arm"), g


def spatial_from_urdf(path_or_xml: str | os.PathLike[str], *, tip: str | None = None, gravity: Any = None,
                      name: str | None = None) -> SpatialArm:
    """Import the chain from a URDF's root link to ``tip`` as a :class:`~peintre.model_spatial.SpatialArm`.

    Parameters
    ----------
    path_or_xml : str or path-like
        A URDF file, or URDF text.
    tip : str, optional
        The last link of the chain; default the tree's only leaf (several leaves are refused, named).
    gravity : array_like, shape (3,), optional
        Gravity in the root link's frame (m/s^2). Default ``(0, 0, -9.81)`` (as Pinocchio and Gazebo), or
        the ``<peintre gravity>`` of a file peintre wrote (in its plane z = 0).
    name : str, optional
        The arm's name; default the ``<robot name>``.

    Returns
    -------
    SpatialArm
        ``q`` is the file's joint coordinates (``q = 0`` the file's zero pose). Its notes name the joints
        locked off the chain.

    Examples
    --------
    >>> from peintre.description.urdf import to_urdf
    >>> from peintre import PlanarArm
    >>> arm = spatial_from_urdf(to_urdf(PlanarArm.default()))
    >>> arm.n, arm.tip, arm.is_planar
    (4, 'tip', True)
    """
    tree, robot, g = urdf_tree(path_or_xml, gravity)
    return spatial_arm(tree, tip, name=robot if name is None else name, gravity=g)
