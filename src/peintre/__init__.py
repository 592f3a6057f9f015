"""peintre — redundant planar robot arms: kinematics, redundancy resolution, dynamics, control.

Examples
--------
>>> import peintre
>>> arm = peintre.PlanarArm.default()
>>> peintre.forward_kinematics(arm, [0.0, 0.0, 0.0, 0.0]).tolist()
[2.0, 0.0]
"""

from __future__ import annotations

from .errors import (
    ConfigError,
    ExperimentFailed,
    IntegrationFailed,
    PeintreError,
    ShapeError,
    SimulationDiverged,
)
from .kinematics import (
    com_jacobians,
    com_positions,
    forward_kinematics,
    jacobian,
    jacobian_dot,
    jacobian_dot_qd,
    joint_positions,
    link_transforms,
    manipulability,
    singular_values,
)
from .model import PlanarArm, bar_inertia
from .results import Result
from .trajectory import Circle, JointSpline, Line, Polyline, TimingLaw

# -- robot files (robotfile.py, urdf.py) --
# -- dynamics (dynamics.py) --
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
# -- simulation (simulate/) --
from .simulate.batch import BatchResult, simulate_batch
from .simulate.dynamic import simulate
from .simulate.guard import ControllerFailed
# -- redundancy and tasks (redundancy/, tasks/) --
from .ik import IKResult, solve_ik
from .metrics import kinematic_metrics
from .redundancy import (
    Diagnostics,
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
from .simulate.kinematic import simulate_kinematic
from .tasks import CustomObjective, EndEffectorTask, JointLimitDistance, JointRange, JointTask, Manipulability
# -- control (control/) --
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

__version__ = "0.1.0"
