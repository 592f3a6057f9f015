"""Tasks (levels for the resolvers) and objectives (costs minimised in the null space).

- :class:`EndEffectorTask`: the tip follows a trajectory (orientation optional);
- :class:`JointTask`: one joint goes to a target;
- spatial tasks (:mod:`~peintre.tasks.frame`): :class:`FramePositionTask`, :class:`FrameOrientationTask`
  (the error on SO(3), ``log(R_d R^T)``), :class:`FramePoseTask`, :class:`RelativeFrameTask`, and the 3-D
  paths they follow (:mod:`~peintre.tasks.paths3d`: :class:`Circle3D`, :class:`Line3D`, :class:`Spline3D`,
  :class:`HeldOrientation`, :class:`Slerp`, :class:`PosePath`);
- objectives with analytic gradients: :class:`JointRange` (the study's +-10 degree band),
  :class:`Manipulability`, :class:`JointLimitDistance`, :class:`CustomObjective`.
"""

from __future__ import annotations

from .base import Objective, ObjectiveForm, Task, TaskForm
from .end_effector import EndEffectorTask, wrap_angle
from .frame import FrameOrientationTask, FramePoseTask, FramePositionTask, FrameTask, RelativeFrameTask
from .joint import JointTask
from .objectives import CustomObjective, JointLimitDistance, JointRange, Manipulability, null_space_velocity
from .paths3d import Circle3D, HeldOrientation, Line3D, PosePath, Slerp, Spline3D
from .rotations import so3_exp, so3_log

__all__ = [
    "Task",
    "Objective",
    "EndEffectorTask",
    "JointTask",
    "FrameTask",
    "FramePositionTask",
    "FrameOrientationTask",
    "FramePoseTask",
    "RelativeFrameTask",
    "Circle3D",
    "Line3D",
    "Spline3D",
    "HeldOrientation",
    "Slerp",
    "PosePath",
    "so3_exp",
    "so3_log",
    "JointRange",
    "Manipulability",
    "JointLimitDistance",
    "CustomObjective",
    "null_space_velocity",
    "wrap_angle",
    "TaskForm",
    "ObjectiveForm",
]
