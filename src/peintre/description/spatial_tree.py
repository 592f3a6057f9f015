"""A robot file's kinematic tree, read by a format's reader (URDF, MJCF), made into a
:class:`~peintre.model_spatial.SpatialArm`: the chain from the base to the tip, the rest locked.

The chain's moving joints are those on the path from the root link to the tip link. Every other moving
joint is locked at zero and its subtree merged (parallel-axis theorem) into the chain's body it hangs from,
as Pinocchio's ``buildReducedModel`` does; fixed joints are merged the same way. Each link keeps a frame:
a chain body's own frame, or a tool frame placed in the body it was merged into. The locked joints are
named in the arm's notes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, UnknownNameError, locate
from ..model_spatial import Frame, SpatialArm
from .chain3d import Body

__all__ = ["TreeJoint", "Tree", "spatial_arm", "is_planar_tree"]

MOVING_KINDS = ("revolute", "continuous", "prismatic")


@dataclass
class TreeJoint:
    """One joint of a file's tree, at ``q = 0``."""

    name: str
    kind: str  #: revolute, continuous, prismatic, fixed, or the format's name of a joint not modelled (free, ...)
    parent: str  #: parent link
    child: str  #: child link
    placement: np.ndarray  #: (4, 4) the child link's frame in the parent link's frame
    axis: np.ndarray  #: (3,) in the child link's frame
    fields: dict[str, float] = field(default_factory=dict)  #: q_min, q_max, viscous, coulomb, armature, ...


@dataclass
class Tree:
    """A file's links (their bodies in their own frames), joints and root, and where it came from."""

    source: str
    root: str
    bodies: dict[str, Body]
    joints: list[TreeJoint]
    notes: list[str] = field(default_factory=list)

    def children(self, link: str) -> list[TreeJoint]:
        return [j for j in self.joints if j.parent == link]

    def leaves(self) -> list[str]:
        parents = {j.parent for j in self.joints}
        return [lk for lk in self.bodies if lk not in parents and lk != self.root]

    def path_to(self, tip: str) -> list[TreeJoint]:
        by_child = {j.child: j for j in self.joints}
        path = []
        link = tip
        while link in by_child:
            path.append(by_child[link])
            link = by_child[link].parent
        return path[::-1]


def _world_axes(tree: Tree) -> dict[str, tuple[str, np.ndarray]]:
    """Each moving joint's ``(kind, axis in the root's frame at q = 0)``."""
    pose = {tree.root: np.eye(4)}
    out = {}
    stack = [tree.root]
    while stack:
        link = stack.pop()
        for j in tree.children(link):
            pose[j.child] = pose[link] @ j.placement
            if j.kind in MOVING_KINDS:
                out[j.name] = (j.kind, pose[j.child][:3, :3] @ j.axis)
            stack.append(j.child)
    return out


def is_planar_tree(tree: Tree, tip: str | None) -> bool:
    """True if the file is a planar chain: what decides between a :class:`~peintre.PlanarArm` and a
    :class:`SpatialArm` (what the file holds, never its name).

    With ``tip``, the moving joints of the chain to it must all be revolute with parallel axes. Without it,
    the revolute joints of the whole tree must have parallel axes (a slider or a free body off the arm, as
    in a scene, does not make the arm spatial: the planar reader leaves them out, named).
    """
    axes = _world_axes(tree)
    if tip is not None and tip in tree.bodies:
        names = {j.name for j in tree.path_to(tip)}
        axes = {k: v for k, v in axes.items() if k in names}
        if any(kind == "prismatic" for kind, _ in axes.values()):
            return False
    units = [a / np.linalg.norm(a) for kind, a in axes.values() if kind != "prismatic"]
    return all(np.linalg.norm(np.cross(units[0], u)) < 1e-9 for u in units)


def _choose_tip(tree: Tree, tip: str | None) -> str:
    if tip is not None:
        if tip not in tree.bodies:
            raise UnknownNameError(f"no link {tip!r}; the links are {', '.join(tree.bodies)}",
                                   source=tree.source, key="tip", value=tip)
        return tip
    leaves = tree.leaves()
    if len(leaves) != 1:
        raise ConfigError(f"the tree has {len(leaves)} leaves ({', '.join(leaves)}): choose the chain with tip=NAME",
                          source=tree.source, key="tip")
    tree.notes.append(f"tip: {leaves[0]!r}, the only leaf of the tree")
    return leaves[0]


def _segments(tree: Tree, chain: list[TreeJoint]) -> dict[str, tuple[int, np.ndarray]]:
    """Each link's ``(chain body, placement in it)``: the walk from the root, locking every joint off the chain."""
    on_chain = {id(j): k for k, j in enumerate(chain)}
    where: dict[str, tuple[int, np.ndarray]] = {tree.root: (-1, np.eye(4))}
    stack = [tree.root]
    while stack:
        link = stack.pop()
        seg, X = where[link]
        for j in tree.children(link):
            if id(j) in on_chain:
                where[j.child] = (on_chain[id(j)], np.eye(4))
            else:
                if j.kind != "fixed":
                    tree.notes.append(f"joint {j.name!r} ({j.kind}) is off the chain: locked at zero, link "
                                      f"{j.child!r} merged into {_body_name(tree, chain, seg)!r}")
                where[j.child] = (seg, X @ j.placement)
            stack.append(j.child)
    return where


def _body_name(tree: Tree, chain: list[TreeJoint], seg: int) -> str:
    return tree.root if seg < 0 else chain[seg].child


def spatial_arm(tree: Tree, tip: str | None, *, name: str, gravity: np.ndarray | None = None) -> SpatialArm:
    """The :class:`SpatialArm` of the chain from ``tree``'s root to ``tip`` (the only leaf when None).

    Parameters
    ----------
    tree : Tree
        The file's tree as its reader made it.
    tip : str, optional
        The link at the end of the chain; without it, the tree's only leaf (several are refused, named).
    name : str
        The arm's label.
    gravity : ndarray, shape (3,), optional
        Gravity in the world (m/s^2); default ``(0, 0, -9.81)``.

    Returns
    -------
    SpatialArm
        Its notes name the tip chosen and every joint locked.
    """
    tip = _choose_tip(tree, tip)
    path = tree.path_to(tip)
    chain = [j for j in path if j.kind != "fixed"]
    for j in chain:
        if j.kind not in MOVING_KINDS:
            raise ConfigError(f"joint {j.name!r} is of type {j.kind!r} on the chain to {tip!r}: expected "
                              f"{', '.join(MOVING_KINDS)} or fixed", source=tree.source, key=f"joint {j.name!r}")
    if not chain:
        raise ConfigError(f"no moving joint between {tree.root!r} and {tip!r}", source=tree.source, key="tip")
    where = _segments(tree, chain)
    bodies = [Body.empty() for _ in chain]
    frames = []
    for link, (seg, X) in where.items():
        if seg >= 0:
            bodies[seg] = bodies[seg].plus(tree.bodies[link].moved(X))
        if link != tree.root and not (seg >= 0 and link == chain[seg].child):
            frames.append(Frame(link, seg, X))
    placements = []
    for k, j in enumerate(chain):
        seg, X = where[j.parent]
        if seg != k - 1:
            raise ConfigError(f"joint {j.name!r}: its parent {j.parent!r} is not on the chain", source=tree.source)
        placements.append(X @ j.placement)
    n = len(chain)
    per_joint = {key: [j.fields.get(key, default) for j in chain]
                 for key, default in (("armature", 0.0), ("viscous", 0.0), ("coulomb", 0.0), ("q_min", -np.inf),
                                      ("q_max", np.inf), ("qd_max", np.inf), ("tau_max", np.inf))}
    try:
        return SpatialArm(
            placements=np.array(placements), axes=np.array([j.axis for j in chain]),
            prismatic=np.array([j.kind == "prismatic" for j in chain], dtype=bool),
            masses=np.array([b.mass for b in bodies]), coms=np.array([b.com for b in bodies]),
            inertias=np.array([b.inertia for b in bodies]).reshape(n, 3, 3),
            joint_names=tuple(j.name for j in chain), link_names=tuple(j.child for j in chain),
            frames=tuple(frames), tip=tip, base_name=tree.root, gravity=gravity, name=name, source=tree.source,
            notes=tuple(tree.notes), **per_joint,
        )
    except ConfigError as exc:
        raise locate(exc, tree.source) from None
