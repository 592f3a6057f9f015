"""Question 6: plan the joint motion on the path with K = 0, then check the plan by integrating it.

``ik-plan`` starts on the circle (position IK for its first point), resolves ``qd = J# rd_d`` with no
feedback (K = 0) and integrates it with RK4: whatever separates ``f(q(t))`` from ``r_d(t)`` is the
integration's drift, since nothing corrects it. The check integrates the same plan again with explicit
Euler at the same step (series ``task_error_euler``) — the first-order method drifts visibly — and, as
the course report did, with the discrete correction ``q <- q + J# (r_d(t_{k+1}) - f(q))`` every
``report_step`` = 1 s as in the report (metric ``drift_max_discrete``), which is no integration of ``qd``
but a position-level step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..kinematics import forward_kinematics, frame_pose, jacobian
from ..metrics.resolution import kinematic_metrics
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..redundancy import PseudoInverse
from ..simulation.clik import simulate_kinematic
from ..tasks import Task
from .registry import Outcome, experiment
from .resolution import STUDY_Q0, _circle, _start
from .spatial_setup import tip_task

__all__ = ["discrete_correction", "task_correction"]


def discrete_correction(arm: PlanarArm, r_d: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """The course report's update ``q_{k+1} = q_k + J#(q_k) (r_d[k+1] - f(q_k))`` along ``r_d`` (K, 2).

    A Newton step on the position at each sample: not an integration of ``qd``, but what the report's
    "dt = 1 s, q = q + dq" amounts to.

    Parameters
    ----------
    arm : PlanarArm
    r_d : ndarray, shape (K, 2)
        Desired tip positions (m).
    q0 : ndarray, shape (N,)
        Start (rad).

    Returns
    -------
    ndarray, shape (K, N)
        The joint angles (rad), ``q[0] = q0``.

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> q = discrete_correction(arm, forward_kinematics(arm, np.zeros((3, 4))), np.zeros(4))
    >>> float(np.abs(q).max())
    0.0
    """
    q = np.empty((r_d.shape[0], q0.shape[0]))
    q[0] = q0
    for k in range(r_d.shape[0] - 1):
        e = r_d[k + 1] - forward_kinematics(arm, q[k])
        q[k + 1] = q[k] + np.linalg.pinv(jacobian(arm, q[k])) @ e
    return q


def task_correction(arm: SpatialArm, task: Task, times: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """:func:`discrete_correction` on a task's own error: ``q_{k+1} = q_k + J#(q_k) e(t_{k+1}, q_k)`` at ``times``.

    Parameters
    ----------
    arm : SpatialArm
    task : Task
        E.g. the spatial study's pose task (``e`` 6 rows: position (m), orientation by the log map (rad)).
    times : ndarray, shape (K,)
        The samples (s).
    q0 : ndarray, shape (N,)

    Returns
    -------
    ndarray, shape (K, N)
        ``q[0] = q0``.

    Examples
    --------
    >>> import peintre
    >>> from peintre.tasks import FramePositionTask
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> task = FramePositionTask(peintre.frame_pose(arm, np.zeros(4))[:3, 3])
    >>> float(np.abs(task_correction(arm, task, np.array([0.0, 1.0]), np.zeros(4))).max())
    0.0
    """
    q = np.empty((times.shape[0], q0.shape[0]))
    q[0] = q0
    for k in range(times.shape[0] - 1):
        q[k + 1] = q[k] + np.linalg.pinv(task.jacobian(arm, q[k])) @ task.error(arm, float(times[k + 1]), q[k])
    return q


@experiment("ik-plan", part="redundancy",
            title="Planning with K = 0 from a start on the path, then the integrated check (question 6)",
            equation="qd = J# rd_d (K = 0), q(t) = q(0) + int qd dt; drift = ||r_d(t) - f(q(t))||")
def ik_plan(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, center: Sequence[float] = [0.5, 0.5],
            radius: float = 0.5, timing: str = "linear", q0: Sequence[float] = STUDY_Q0,
            integrator: str = "rk4", check_integrator: str = "euler", report_step: float = 1.0) -> Outcome:
    """Open-loop planning on the circle, started on it by position IK from the guess ``q0``.

    The plan is integrated with ``integrator`` (RK4); the check integrates it again with
    ``check_integrator`` at the same ``dt``, and the report's discrete correction every ``report_step`` s.
    """
    circle = _circle(list(center), radius, duration, timing)
    qs = _start(arm, circle, "on-path", q0)
    task = tip_task(arm, circle, 0.0)
    res = simulate_kinematic(arm, [task], qs, resolver=PseudoInverse(), dt=dt, integrator=integrator)
    check = simulate_kinematic(arm, [task], qs, resolver=PseudoInverse(), dt=dt, integrator=check_integrator)
    res = res.with_series(task_error_euler=check["task_error"])
    res = res.with_meta(experiment="ik-plan", start="on-path", q0=[float(x) for x in qs],
                        check_integrator=check_integrator, report_step=float(report_step))
    k = max(1, int(round(report_step / dt)))
    r_coarse = res["r_d"][::k]
    if isinstance(arm, SpatialArm):  # the same Newton step on the pose task's error (position and orientation)
        disc = task_correction(arm, task, res.t[::k], qs)
        drift_disc = np.linalg.norm(r_coarse - frame_pose(arm, disc)[:, :3, 3], axis=-1)
    else:
        disc = discrete_correction(arm, r_coarse, qs)
        drift_disc = np.linalg.norm(r_coarse - forward_kinematics(arm, disc), axis=-1)
    metrics = kinematic_metrics(res)
    e = res["task_error"]
    metrics["start_error"] = float(e[0])
    metrics["drift_max"] = float(np.max(np.abs(e - e[0])))
    metrics["drift_max_check"] = float(np.max(np.abs(check["task_error"] - e[0])))
    metrics["drift_max_discrete"] = float(drift_disc.max())
    notes = (
        f"K = 0, no feedback: the tip stays on the circle only as well as the integration is exact; the start "
        f"is {metrics['start_error']:.3g} m off (the IK's residual), then {integrator} at dt = {dt:g} s drifts by "
        f"{metrics['drift_max']:.3g} m at most over one turn, {check_integrator} at the same step by "
        f"{metrics['drift_max_check']:.3g} m",
        f"the course report's update q <- q + J# (r_d - f(q)) every {report_step:g} s leaves the tip up to "
        f"{metrics['drift_max_discrete']:.3g} m from the circle at its samples: a position-level step, not an "
        "integration of qd",
        f"after one closed turn ||q(T) - q(0)|| = {metrics['cyclicity']:.3g} rad",
    ) + tuple(f"warning: {w}" for w in res.meta.get("warnings", []))
    return Outcome(res, metrics, notes)

