"""URDF export and import of planar arms (for Pinocchio, MuJoCo, ROS tools and viewers).

Export (:func:`to_urdf`): a ``base_link``, one link per bar (``link1`` ... ``linkN``) drawn as a box
``l x w x w`` along its x-axis, revolute joints about z (``joint1`` ... ``jointN``) with origin
``(l_{i-1}, 0, 0)`` in the parent link frame, and a massless ``tip`` link fixed at ``(l_N, 0, 0)``.
Each link's inertial frame sits at ``(com, 0, 0)``; its inertia is that of a square-section bar:
``ixx = m w^2 / 6`` (about the bar's own axis), ``iyy = izz = I`` (the arm's inertia about the CoM).
Joints with finite position limits are ``revolute``, the others ``continuous``; friction is written
as ``<dynamics damping="viscous" friction="coulomb"/>``.

peintre's own ``<peintre gravity="gx gy">`` element keeps the gravity in the plane and, per joint,
``<joint name=... rotor_inertia=...>`` the rotor inertia (URDF has neither; other readers ignore the
element). The zero offsets are the joint origins' yaw (the base angle added to the first), the base
position the first joint's origin, the CoM across the link the inertial origin's y.

URDF has no infinity (urdfdom, used by Pinocchio, refuses ``inf``), so a missing limit of a joint
that has one (for example ``tau_max = inf`` on a revolute joint) is written as the largest double,
``1.7976931348623157e+308``, which :func:`from_urdf` reads back as ``inf``. Gravity is not part of
URDF: peintre writes it in its own element; for other files :func:`from_urdf` takes it as a keyword
(default ``(0, 0, -9.81)`` in the base frame).

Import (:func:`from_urdf`, :func:`read_urdf`) accepts planar serial chains of revolute/continuous
joints with parallel axes, from any tool, and refuses anything else with an error naming the joints.

The package has one module per job: :mod:`~peintre.description.urdf.export` writes the text,
:mod:`~peintre.description.urdf.parse` reads the document (numbers, links, joints, limits),
:mod:`~peintre.description.urdf.chain` finds the chain to the tip and reduces it to a
:class:`~peintre.model.PlanarArm` (through :mod:`peintre.description.chain3d`, shared with MJCF).
"""

from __future__ import annotations

from ..chain3d import ImportedRobot
from .chain import UrdfWarning, from_urdf, read_urdf
from .export import DBL_MAX as DBL_MAX  # the number written for "no limit"
from .export import MUJOCO_COMPILER as MUJOCO_COMPILER
from .export import save_urdf, to_urdf

__all__ = ["UrdfWarning", "ImportedRobot", "to_urdf", "save_urdf", "from_urdf", "read_urdf"]
