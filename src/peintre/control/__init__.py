"""Controllers of the dynamic robot: joint space, task space, gains.

Controllers are small frozen objects of parameters; :func:`peintre.simulate` runs the built-in ones
inside its compiled loop at the control rate (zero-order hold). Each also has its law in Python,
``torque(t, q, qd, state) -> tau`` (:class:`ControlState`), with the same numbers: a subclass that
overrides it runs in the Python loop around the same compiled plant. A user's own Python function
``controller(t, q, qd) -> tau`` works too, through that slower path with the same semantics;
:class:`HQPTaskSpace` is one (a strict hierarchy with torque, acceleration, velocity and position
limits as its first level). :class:`FrameOneLayer`, :class:`FrameTwoLayer` and :class:`FrameHQP` drive a
spatial arm's frame tasks (position and orientation) in the Python loop.
"""

from __future__ import annotations

from .frame_hqp import FrameHQP
from .frame_space import FrameOneLayer, FrameTwoLayer
from .gains import PRESETS, Gains, joint_inertia
from .hqp_task_space import HQPTaskSpace
from .joint_space import (
    DEFAULT_OMEGA,
    PD,
    PID,
    ComputedTorque,
    ConstantTorque,
    JointController,
    PDFeedforward,
    PDGravity,
    ZeroTorque,
    as_gains,
    torque_limits,
)
from .state import ControlState
from .task_space import TaskSpaceOneLayer, TaskSpaceTwoLayer, task_table

# Alike on purpose: a package's __all__ repeats the names of its modules' __all__ (ruff checks re-exports
# against a literal list; one public surface read in one place).
__all__ = [
    "DEFAULT_OMEGA",
    "PRESETS",
    "Gains",
    "joint_inertia",
    "JointController",
    "PD",
    "PID",
    "PDGravity",
    "PDFeedforward",
    "ComputedTorque",
    "ConstantTorque",
    "ZeroTorque",
    "TaskSpaceTwoLayer",
    "TaskSpaceOneLayer",
    "as_gains",
    "torque_limits",
    "task_table",
    "ControlState",
    "HQPTaskSpace",
    "FrameOneLayer",
    "FrameTwoLayer",
    "FrameHQP",
]
