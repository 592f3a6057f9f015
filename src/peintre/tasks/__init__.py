"""Tasks (levels for the resolvers) and objectives (costs minimised in the null space).

- :class:`EndEffectorTask`: the tip follows a trajectory (orientation optional);
- :class:`JointTask`: one joint goes to a target;
- objectives with analytic gradients: :class:`JointRange` (the study's +-10 degree band),
  :class:`Manipulability`, :class:`JointLimitDistance`, :class:`CustomObjective`.
"""

from __future__ import annotations

from .base import Objective, ObjectiveForm, Task, TaskForm
from .end_effector import EndEffectorTask, wrap_angle
from .joint import JointTask
from .objectives import CustomObjective, JointLimitDistance, JointRange, Manipulability, null_space_velocity

__all__ = [
    "Task",
    "Objective",
    "EndEffectorTask",
    "JointTask",
    "JointRange",
    "Manipulability",
    "JointLimitDistance",
    "CustomObjective",
    "null_space_velocity",
    "wrap_angle",
    "TaskForm",
    "ObjectiveForm",
]
