"""peintre — redundant planar robot arms: kinematics, redundancy resolution, dynamics, control.

Examples
--------
>>> import peintre
>>> arm = peintre.PlanarArm.default()
>>> peintre.forward_kinematics(arm, [0.0, 0.0, 0.0, 0.0]).tolist()
[2.0, 0.0]
"""

from __future__ import annotations

from . import display  # noqa: F401 (registers the notebook HTML of PlanarArm, Result and Outcome)
from .control import (
    PD,
    PID,
    ComputedTorque,
    ConstantTorque,
    Gains,
    PDFeedforward,
    PDGravity,
    TaskSpaceOneLayer,
    TaskSpaceTwoLayer,
)
from .description import (
    REFERENCE_ROBOT,
    RobotFileWarning,
    load_robot,
    robot_from_toml,
    robot_to_toml,
    save_robot,
    shipped_robots,
)
from .description.urdf import UrdfWarning, from_urdf, save_urdf, to_urdf
from .dynamics import (
    bias_forces,
    coriolis_matrix,
    forward_dynamics,
    friction_torque,
    gravity_vector,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    mass_matrix_dot,
    potential_energy,
    total_energy,
)
from .errors import (
    ConfigError,
    ExperimentFailed,
    IntegrationFailed,
    PeintreError,
    ShapeError,
    SimulationDiverged,
)
from .ik import IKResult, solve_ik
from .kinematics import (
    com_jacobians,
    com_positions,
    forward_kinematics,
    frame_jacobian,
    frame_jdot_qd,
    frame_pose,
    jacobian,
    jacobian_dot,
    jacobian_dot_qd,
    joint_positions,
    link_transforms,
    manipulability,
    singular_values,
)
from .metrics import kinematic_metrics
from .model import PlanarArm, bar_inertia
from .model_spatial import Frame, SpatialArm
from .redundancy import (
    Diagnostics,
    HierarchicalQP,
    Inverse,
    NullSpaceProjection,
    PseudoInverse,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
    dls,
    make_resolver,
    nullspace_projector,
    pinv,
    variable_damping,
)
from .results import Result
from .simulation.batch import BatchResult, simulate_batch
from .simulation.clik import simulate_kinematic
from .simulation.closed_loop import simulate
from .simulation.guard import ControllerFailed
from .sweeps import sweep
from .tasks import (
    CustomObjective,
    EndEffectorTask,
    FrameOrientationTask,
    FramePoseTask,
    FramePositionTask,
    JointLimitDistance,
    JointRange,
    JointTask,
    Manipulability,
    RelativeFrameTask,
)
from .tasks.paths3d import Circle3D, HeldOrientation, Line3D, PosePath, Slerp, Spline3D
from .trajectory import Circle, JointSpline, Line, Polyline, TimingLaw

__version__ = "0.1.0"

__all__ = [
    "BatchResult",
    "Circle",
    "ComputedTorque",
    "ConfigError",
    "ConstantTorque",
    "ControllerFailed",
    "CustomObjective",
    "Diagnostics",
    "EndEffectorTask",
    "ExperimentFailed",
    "Gains",
    "IKResult",
    "IntegrationFailed",
    "Inverse",
    "JointLimitDistance",
    "JointRange",
    "JointSpline",
    "JointTask",
    "Line",
    "Manipulability",
    "NullSpaceProjection",
    "PD",
    "PDFeedforward",
    "PDGravity",
    "PID",
    "PeintreError",
    "PlanarArm",
    "SpatialArm",
    "Frame",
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
    "Polyline",
    "PseudoInverse",
    "REFERENCE_ROBOT",
    "Result",
    "RobotFileWarning",
    "ShapeError",
    "SimulationDiverged",
    "SingularityRobustPriority",
    "TaskAugmentation",
    "TaskPriority",
    "HierarchicalQP",
    "TaskSpaceOneLayer",
    "TaskSpaceTwoLayer",
    "TimingLaw",
    "UrdfWarning",
    "bar_inertia",
    "bias_forces",
    "com_jacobians",
    "com_positions",
    "coriolis_matrix",
    "dls",
    "forward_dynamics",
    "forward_kinematics",
    "frame_jacobian",
    "frame_jdot_qd",
    "frame_pose",
    "friction_torque",
    "from_urdf",
    "gravity_vector",
    "inverse_dynamics",
    "jacobian",
    "jacobian_dot",
    "jacobian_dot_qd",
    "joint_positions",
    "kinematic_metrics",
    "kinetic_energy",
    "link_transforms",
    "load_robot",
    "make_resolver",
    "manipulability",
    "mass_matrix",
    "mass_matrix_dot",
    "nullspace_projector",
    "pinv",
    "potential_energy",
    "robot_from_toml",
    "robot_to_toml",
    "save_robot",
    "save_urdf",
    "shipped_robots",
    "simulate",
    "simulate_batch",
    "simulate_kinematic",
    "sweep",
    "singular_values",
    "solve_ik",
    "to_urdf",
    "total_energy",
    "variable_damping",
    "__version__",
]
