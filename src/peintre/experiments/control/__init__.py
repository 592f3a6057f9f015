"""The control experiments (questions 10 to 16): regulation, joint tracking, task-space control.

Every experiment simulates the arm (RK4, 1 kHz zero-order hold by default) under one controller and
reports the metrics of its part. Robustness variants are parameters of every experiment:
``payload`` (kg, at the tip of the last link, unknown to the controller's model), ``sensor_noise`` /
``sensor_noise_qd`` (standard deviations of the noise on the measured q (rad) and qd (rad/s), seeded by
``seed``) and ``tau_max`` (N m, a torque limit on every joint).

The joint gains take one of three forms (two together are refused, naming both keys):

- ``omega`` (rad/s) and ``zeta``: a natural frequency and a damping ratio, ``Kp_i = m_i omega^2``,
  ``Kd_i = 2 zeta omega m_i``, ``Ki_i = 0.1 omega Kp_i`` with ``m_i`` the inertia joint i sees at the
  reference pose (1 for computed torque, whose gains are accelerations) — the default, 20 rad/s and 1;
- ``kp``, ``kd`` and optionally ``ki``: one number (every joint) or one per joint;
- ``gains``: a named preset of :data:`peintre.control.gains.PRESETS`; ``"report"`` is the course report's,
  too stiff for the light last links at 1 kHz: that run stops with SimulationDiverged.

The task-space experiments' task gains take the form ``kp_task`` (1/s^2) and ``kd_task`` (1/s), or
``omega_task`` (rad/s) and ``zeta_task`` (``Kp_t = omega_task^2``, ``Kd_t = 2 zeta_task omega_task``).
Whatever the form, the ``parameters`` recorded in ``metrics.json`` hold the ``kp``, ``kd``, ``ki`` arrays
(and ``kp_task``, ``kd_task``) the controller ran with; the forms not used are recorded as null.
One module per family, as the study's parts: :mod:`~peintre.experiments.control.joint_regulation`
(question 10), :mod:`~peintre.experiments.control.joint_tracking` (question 11),
:mod:`~peintre.experiments.control.task_space` (questions 12 to 16); :mod:`~peintre.experiments.control.common`
holds what they share (the plant with the robustness variants, the gain forms, the run and its notes).
Importing this package registers them all, in that order.
"""

from __future__ import annotations

from .. import resolution as _resolution  # noqa: F401  (registers first: `peintre list` keeps its order)
from .common import ControlRun, JointGains
from .common import _gains as _gains  # used by peintre.sweeps (the per-point shortcuts)
from .common import _plant as _plant
from .joint_regulation import REG_Q_D, PIDRegulation, Regulation
from .joint_tracking import TRACK_Q_END, PayloadTracking, Tracking
from .task_space import INNER, TASK_Q_GUESS, OneLayer, TwoLayer
from .task_space import _start_on_circle as _start_on_circle  # used by the HQP experiments

__all__ = ["REG_Q_D", "TRACK_Q_END", "TASK_Q_GUESS", "INNER", "ControlRun", "JointGains", "Regulation", "PIDRegulation",
           "Tracking", "PayloadTracking", "OneLayer", "TwoLayer"]
