"""Strict hierarchies with inequalities (HQP): the study's band, joint limits and torque limits made hard.

- ``ik-hqp-band``: joint speed limits, the circle, then q1 and q4 in +-10 deg as a hard inequality
  (beside ``ik-nullspace``, whose gradient keeps them in the band only part of the time); the speed limits
  make the entry into the band a motion an arm can make;
- ``ik-hqp-limits``: joint position limits (velocity damper) and a joint speed limit as level 0, then
  the circle, q4 = pi/2 and q1 = 0 (the ``ik-priority`` stack);
- ``task-space-hqp-torque``: the task-space circle on the dynamic robot with torque limits at 99 % of
  the unconstrained run's peak (they bind, the circle stays feasible), against clipping the unconstrained
  law's torque; the study's variant at 60 % (gravity alone exceeds the limits: no controller can hold the
  path) ends with status ``warning``: the top task was lost.

A run whose top task gives way on more than :data:`TOP_GIVE_WAY_SHARE` of its samples, or where a level
ended without reaching its optimum (an iteration limit, a failure), carries a warning (status ``warning``).

The kinematic runs use the explicit Euler step at 1 kHz: with it the velocity damper keeps every
sample inside the limits (``K dt <= 1``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..control import FrameHQP, FrameOneLayer, HQPTaskSpace, TaskSpaceOneLayer
from ..dynamics import gravity_vector
from ..errors import ConfigError, ExperimentFailed
from ..metrics.control import task_space_metrics
from ..metrics.resolution import kinematic_metrics
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..redundancy import HierarchicalQP, JointBand, JointLimits, NullSpaceProjection
from ..redundancy.hierarchy import LevelStatus, QPFailed
from ..results import Result
from ..simulation.clik import simulate_kinematic
from ..simulation.closed_loop import simulate
from ..simulation.guard import ControllerFailed
from ..tasks import FramePoseTask, JointRange
from ..trajectory import Circle
from .control import TASK_Q_GUESS, _start_on_circle
from .free_motion import joint_vector
from .registry import Outcome, experiment
from .resolution import STUDY_Q0, _from_base, _joint_tasks, _start
from .spatial_setup import spatial_start, spatial_study, tip_task

__all__ = ["BAND_TOL", "TOP_GIVE_WAY_SHARE", "band_metrics", "limit_metrics", "slack_metrics", "hierarchy_warnings"]

#: A joint within this of its band (rad) counts as inside (the damper approaches the edge from outside
#: exponentially, and the solver's tolerance is 1e-10).
BAND_TOL = 1e-9
#: A level whose slack exceeds this (task units) at a sample has given way there.
GIVE_WAY_TOL = 1e-9
#: A run whose top task gives way on more than this share of its samples has lost it: status ``warning``.
TOP_GIVE_WAY_SHARE = 0.25


def hierarchy_warnings(statuses: Sequence[Sequence[int]], slacks: np.ndarray, top_task: int,
                       label: str) -> tuple[dict[str, float], list[str]]:
    """Status metrics of a run's solves (``level{k}_{status}_fraction``, ``levels_not_optimal_fraction``) and
    its warnings: the top task (level index ``top_task``, from 0) gave way on more than TOP_GIVE_WAY_SHARE of
    the samples, or a level ended without its optimum on some solve.

    Examples
    --------
    >>> m, w = hierarchy_warnings([(0, 1), (0, 1)], np.array([[0.0, 0.5], [0.0, 0.2]]), 1, "the circle")
    >>> m["level2_infeasible_fraction"], w
    (1.0, ['the top task was lost: the circle gave way on 100 % of the samples (more than 25 %)'])
    """
    st = np.asarray(statuses, dtype=np.int64).reshape(len(statuses), -1)
    metrics: dict[str, float] = {}
    for k in range(st.shape[1]):
        for s in LevelStatus:
            frac = float(np.mean(st[:, k] == int(s))) if st.size else 0.0
            if frac > 0.0:
                metrics[f"level{k + 1}_{s.name.lower()}_fraction"] = frac
    bad = np.any(st >= int(LevelStatus.ITERATION_LIMIT), axis=1) if st.size else np.zeros(0, bool)
    metrics["levels_not_optimal_fraction"] = float(bad.mean()) if bad.size else 0.0
    gave = float(np.mean(slacks[:, top_task] > GIVE_WAY_TOL)) if slacks.size else 0.0
    metrics["top_task_give_way_fraction"] = gave
    warnings = []
    if gave > TOP_GIVE_WAY_SHARE:
        warnings.append(f"the top task was lost: {label} gave way on {100 * gave:.0f} % of the samples (more than "
                        f"{100 * TOP_GIVE_WAY_SHARE:.0f} %)")
    if bad.any():
        warnings.append(f"a level of the hierarchy ended without its optimum on {100 * bad.mean():.2g} % of the "
                        "solves (iteration limit or failure; see level*_*_fraction)")
    return metrics, warnings


def _with_warnings(res: Result, warnings: list[str]) -> Result:
    return res.with_meta(warnings=list(res.meta.get("warnings", [])) + warnings) if warnings else res


def _check_positive(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value > 0 and math.isfinite(value)):
        raise ConfigError(f"expected a positive number, got {value!r}", key=key, value=value)
    return float(value)


def slack_metrics(slacks: np.ndarray, labels: Sequence[str]) -> dict[str, float]:
    """``slack_level{k}_max`` and ``slack_level{k}_fraction`` (share of samples above 1e-9) per level.

    Examples
    --------
    >>> m = slack_metrics(np.array([[0.0, 0.5], [0.0, 0.0]]), ["limits", "circle"])
    >>> m["slack_level1_max"], m["slack_level2_max"], m["slack_level2_fraction"]
    (0.0, 0.5, 0.5)
    """
    out: dict[str, float] = {}
    for k in range(slacks.shape[1]):
        s = slacks[:, k]
        out[f"slack_level{k + 1}_max"] = float(s.max()) if s.size else math.nan
        out[f"slack_level{k + 1}_fraction"] = float(np.mean(s > GIVE_WAY_TOL)) if s.size else math.nan
    del labels
    return out


def band_metrics(t: np.ndarray, q: np.ndarray, joints: Sequence[int], half_width: float,
                 task_error: np.ndarray | None = None) -> dict[str, float]:
    """Band fraction overall and after the entry, entry time, and the circle error after it.

    ``band_fraction``: share of samples with every chosen joint within ``half_width + BAND_TOL``;
    ``band_entry_time``: the first such sample (s); ``band_fraction_after_entry``; with ``task_error``,
    ``task_error_max_after_entry`` (m).

    Examples
    --------
    >>> m = band_metrics(np.array([0.0, 1.0, 2.0]), np.array([[0.5], [0.1], [0.0]]), [0], 0.2)
    >>> m["band_fraction"], m["band_entry_time"], m["band_fraction_after_entry"]
    (0.6666666666666666, 1.0, 1.0)
    """
    inside = np.all(np.abs(q[:, list(joints)]) <= half_width + BAND_TOL, axis=1)
    out = {"band_fraction": float(inside.mean())}
    if not inside.any():  # never in the band (a robot too short for the study's circle, say)
        out.update(band_entry_time=math.nan, band_fraction_after_entry=0.0)
        if task_error is not None:
            out["task_error_max_after_entry"] = math.nan
        return out
    i = int(np.argmax(inside))
    out["band_entry_time"] = float(t[i])
    out["band_fraction_after_entry"] = float(inside[i:].mean())
    out["band_excess_after_entry_max"] = float(max(0.0, np.max(np.abs(q[i:, list(joints)]) - half_width)))
    if task_error is not None:
        out["task_error_max_after_entry"] = float(task_error[i:].max())
    return out


def limit_metrics(q: np.ndarray, qd: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                  qd_max: np.ndarray) -> dict[str, float]:
    """Largest excess over the position limits (rad) and the speed limits (rad/s) at any sample.

    ``limit_violation_max`` is the larger of the two (0 when every sample is within its limits).

    Examples
    --------
    >>> m = limit_metrics(np.array([[1.2]]), np.array([[2.0]]), np.array([-1.0]), np.array([1.0]), np.array([3.0]))
    >>> round(m["position_limit_violation_max"], 12), m["speed_limit_violation_max"]
    (0.2, 0.0)
    """
    pos = float(np.max(np.maximum(0.0, np.maximum(q_min - q, q - q_max)), initial=0.0))
    spd = float(np.max(np.maximum(0.0, np.abs(qd) - qd_max), initial=0.0))
    return {"position_limit_violation_max": pos, "speed_limit_violation_max": spd,
            "limit_violation_max": max(pos, spd)}


def _hqp_run(name: str, arm: PlanarArm, tasks: list, q0: np.ndarray, *, dt: float, duration: float,
             solver: str) -> tuple[Result, HierarchicalQP]:
    resolver = HierarchicalQP(solver=solver)
    # compiled (the whole tick: levels, dampers, cascade) with solver="compiled", else the Python loop
    res = simulate_kinematic(arm, tasks, q0, resolver=resolver, dt=dt, duration=duration, integrator="euler")
    # Euler: one solve per sample (the Python loop's step re-evaluates the sample's state from the resolver's cache)
    slacks = np.asarray(resolver.session.slacks, dtype=float)
    if slacks.shape[0] != res.n_samples:
        raise ExperimentFailed(f"{name}: {slacks.shape[0]} solves for {res.n_samples} samples")
    res = res.with_series(**{f"slack_level{k + 1}": slacks[:, k] for k in range(len(tasks))})
    return res.with_meta(experiment=name, hqp_solve_wall_time=resolver.timing()), resolver


def _timing_metrics(timing: dict[str, float]) -> dict[str, float]:
    return {k: v for k, v in timing.items() if k in ("solve_wall_time_mean_us", "solve_wall_time_median_us",
                                                      "solve_wall_time_p99_us", "qp_per_solve_mean")}


def _timing_note(timing: dict[str, float], solver: str, wall_time_s: float) -> str:
    how = {"compiled": "compiled cascade"}.get(solver, f"Python cascade over {solver}")
    return (f"solver: {timing['solves']:.0f} hierarchies solved, {timing['solve_wall_time_median_us']:.1f} us median "
            f"per solve ({timing['solve_wall_time_mean_us']:.1f} us mean, {timing['qp_per_solve_mean']:.2f} QPs each; "
            f"{how}); the whole run {wall_time_s:.3g} s (wall time on a shared machine)")


# The signatures below repeat on purpose: an experiment's keyword-only parameters and their defaults ARE its
# parameter list (the registry reads them for --set, the study TOML and metrics.json).
@experiment("ik-hqp-band", part="redundancy",
            title="Strict hierarchy (HQP): speed limits, the circle, then q1 and q4 in +-10 deg as a hard inequality",
            equation="lex min (||viol(|qd| <= qd_max)||, ||J qd - (rd_d + K e)||, "
                     "||viol(K (-h - q_i) <= qd_i <= K (h - q_i))||), then min ||qd||")
def ik_hqp_band(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 300.0,
                center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
                start: str = "initial-error", q0: Sequence[float] = STUDY_Q0, band_deg: float = 10.0,
                band_joints: Sequence[int] = [0, 3], band_gain: float = 50.0, band_margin: float = 1e-8,
                speed_limit: float = 3.0, compare: bool = True,
                objective_gain: float = 1.0, solver: str = "compiled") -> Outcome:
    """The band as the third level of a strict hierarchy (velocity damper ``band_gain``, 1/s, aiming
    ``band_margin`` rad inside the edges so that the joints enter the band in finite time), below joint speed
    limits ``|qd| <= speed_limit`` (rad/s; inf: none) and the circle: the entry is a motion, not a jump.

    With ``compare`` the null-space projection of ``ik-nullspace`` (RK4, gain 10, ``objective_gain``) is run
    from the same start and its joints are kept as the series ``q_nullspace`` (shown on one figure).
    """
    half = math.radians(_check_positive(band_deg, "band_deg"))
    circle = Circle(center=_from_base(arm, center), radius=radius, duration=duration, timing=timing)
    qs = _start(arm, circle, start, q0)
    vmax = float(speed_limit) if speed_limit == math.inf else _check_positive(speed_limit, "speed_limit")
    tasks = [JointLimits(qd_max=np.full(arm.n, vmax), n=arm.n), tip_task(arm, circle, gain),
             JointBand(list(band_joints), half_width=half, gain=band_gain, margin=band_margin)]
    res, resolver = _hqp_run("ik-hqp-band", arm, tasks, qs, dt=dt, duration=duration, solver=solver)
    res = res.with_meta(band_deg=float(band_deg), band_joints=[int(j) for j in band_joints], start=start,
                        speed_limit=vmax)
    metrics: dict[str, Any] = dict(kinematic_metrics(res, band_joints=list(band_joints), band_deg=band_deg))
    metrics.update(band_metrics(res.t, res.q, band_joints, half, res["task_error"]))
    slacks = np.column_stack([res[f"slack_level{k + 1}"] for k in range(3)])
    metrics.update(slack_metrics(slacks, ["speed limits", "circle", "band"]))
    metrics.update(_timing_metrics(resolver.timing()))
    metrics["speed_max"] = float(np.max(np.abs(res.qd)))
    status_m, warns = hierarchy_warnings(resolver.session.statuses, slacks, 1, "the circle")
    metrics.update(status_m)
    res = _with_warnings(res, warns)
    watched = " and ".join(f"q{int(j) + 1}" for j in band_joints)
    notes = [f"{watched} inside +-{band_deg:g} deg (to {BAND_TOL:g} rad) on {100 * metrics['band_fraction']:.1f} % of "
             f"the samples; from t = {metrics['band_entry_time']:.3g} s (the entry transient from the start "
             f"outside the band) on {100 * metrics['band_fraction_after_entry']:.2f} %",
             f"circle error over the second half {metrics['task_error_max_tracking']:.3g} m at most (goal <= 1e-6 m; "
             f"Euler, 1 kHz, K = {gain:g} 1/s; {metrics['task_error_max_after_entry']:.3g} m from the band entry, "
             f"still in the circle's own transient); the circle gave way on "
             f"{100 * metrics['slack_level2_fraction']:.1f} % of the samples (the speed limit during the approach), "
             f"the band on "
             f"{100 * metrics['slack_level3_fraction']:.1f} % (its approach from outside); joint speeds "
             f"{metrics['speed_max']:.3g} rad/s at most (limit {vmax:g})",
             _timing_note(resolver.timing(), solver, res.meta["wall_time_s"])]
    if compare:
        ns = simulate_kinematic(arm, [tip_task(arm, circle, 10.0)], qs, resolver=NullSpaceProjection(),
                                objectives=[JointRange(list(band_joints), half_width=half, gain=objective_gain)],
                                dt=dt, duration=duration, integrator="rk4")
        ref = band_metrics(ns.t, ns.q, band_joints, half)
        metrics["nullspace_band_fraction"] = ref["band_fraction"]
        metrics["nullspace_band_fraction_after_entry"] = ref["band_fraction_after_entry"]
        res = res.with_series(q_nullspace=ns.q)
        notes.append(f"ik-nullspace from the same start: in the band on {100 * ref['band_fraction']:.1f} % of the "
                     f"samples ({100 * ref['band_fraction_after_entry']:.1f} % after its own entry at "
                     f"t = {ref['band_entry_time']:.3g} s)")
    notes += [f"warning: {w}" for w in res.meta.get("warnings", [])]
    return Outcome(res, metrics, tuple(notes))


def _frame_hqp_run(arm: SpatialArm, q0: np.ndarray, duration: float, ctrl: FrameHQP, dt: float,
                   control_dt: float) -> tuple[Result, str]:
    """The FrameHQP run, and ``""`` or, when its cascade failed at a tick, what the run shows up to there: the
    partial run (with the task's series) and a sentence with the time, the solver's reason and how far the joints
    had gone past their limits (the torque-limited arm that cannot follow drifts into them)."""
    try:
        return _torque_run(arm, q0, duration, ctrl, dt, control_dt), ""
    except ControllerFailed as exc:
        if exc.result is None or not isinstance(exc.__cause__, QPFailed):
            raise
        res, when, why = ctrl.record_run(arm, exc.result), exc.time, str(exc.__cause__)
    lim = limit_metrics(res.q, res.qd, arm.q_min, arm.q_max, arm.qd_max)
    return res, (f"the run stopped at t = {when:.4g} s of {duration:g} s: FrameHQP's cascade failed there ({why}); "
                 f"by then the joints were up to {lim['position_limit_violation_max']:.3g} rad past their position "
                 f"limits and {lim['speed_limit_violation_max']:.3g} rad/s past their speed limits (the arm, held "
                 "under these torque limits, could not follow the path and drifted into them); the numbers above "
                 "are those of the run up to that tick")


@experiment("ik-hqp-limits", part="redundancy",
            title="Strict hierarchy (HQP): joint and speed limits, then the circle, q4 = pi/2, q1 = 0",
            equation="level 0: max(-qd_max, K (q_min - q)) <= qd <= min(qd_max, K (q_max - q)); then the "
                     "ik-priority stack as equalities")
def ik_hqp_limits(arm: PlanarArm, *, duration: float = 10.0, dt: float = 1e-3, gain: float = 1000.0,
                  center: Sequence[float] = [0.5, 0.5], radius: float = 0.5, timing: str = "linear",
                  start: str = "initial-error", q0: Sequence[float] = STUDY_Q0,
                  limit_deg: Sequence[float] = [math.inf, 150.0, 150.0, 150.0], speed_limit: float = 3.0,
                  limit_gain: float = 50.0, target_joints: Sequence[int] = [3, 0],
                  targets: Sequence[float] = [math.pi / 2, 0.0], joint_gain: float = 10.0,
                  solver: str = "compiled") -> Outcome:
    """Limits ``+-limit_deg`` per joint (inf: none) and ``|qd| <= speed_limit`` (rad/s) as the top level.

    The circle's gain ``K = 1 / dt`` makes its Euler step dead-beat (the speed limit bounds the motion).
    """
    lim = np.radians(np.asarray(limit_deg, dtype=float))
    if lim.shape != (arm.n,) or np.any(~(lim > 0)):
        raise ConfigError(f"expected {arm.n} positive limits in degrees (inf for none), got {list(limit_deg)!r}",
                          key="limit_deg", value=list(limit_deg))
    vmax = _check_positive(speed_limit, "speed_limit")
    if limit_gain * dt > 1.0:
        raise ConfigError(f"limit_gain * dt = {limit_gain * dt:g} > 1: the damper would let Euler steps cross the "
                          "limits", key="limit_gain", value=limit_gain)
    if isinstance(arm, SpatialArm):  # the file's own joint and speed limits (speed_limit where it gives none)
        limited = arm.replace(qd_max=np.where(np.isfinite(arm.qd_max), arm.qd_max, vmax))
    else:
        limited = arm.replace(q_min=-lim, q_max=lim, qd_max=np.full(arm.n, vmax))
    circle = Circle(center=_from_base(arm, center), radius=radius, duration=duration, timing=timing)
    qs = _start(limited, circle, start, q0)
    limits = JointLimits.from_arm(limited, gain=limit_gain)
    tasks = [limits, tip_task(arm, circle, gain)] + _joint_tasks(limited, target_joints, targets, joint_gain)
    res, resolver = _hqp_run("ik-hqp-limits", limited, tasks, qs, dt=dt, duration=duration, solver=solver)
    res = res.with_meta(limit_deg=[float(x) for x in limit_deg], speed_limit=vmax, start=start)
    metrics: dict[str, Any] = dict(kinematic_metrics(res, band_joints=[0, arm.n - 1]))  # q1, q4 on the study arm
    metrics.update(limit_metrics(res.q, res.qd, limited.q_min, limited.q_max, limited.qd_max))
    slacks = np.column_stack([res[f"slack_level{k + 1}"] for k in range(len(tasks))])
    metrics.update(slack_metrics(slacks, [t.label for t in tasks]))
    metrics.update(_timing_metrics(resolver.timing()))
    status_m, warns = hierarchy_warnings(resolver.session.statuses, slacks, 1, "the circle")
    metrics.update(status_m)
    res = _with_warnings(res, warns)
    gave = slacks[:, 1] > GIVE_WAY_TOL
    speeds = (f"the file's speed limits ({', '.join(f'{v:.3g}' for v in limited.qd_max)} rad/s)"
              if isinstance(arm, SpatialArm) else f"{vmax:g} rad/s")
    notes = [f"limits: worst excess {metrics['position_limit_violation_max']:.3g} rad over the position limits and "
             f"{metrics['speed_limit_violation_max']:.3g} rad/s over {speeds} at any sample (goal <= 1e-9)"]
    if gave.any():
        when = res.t[gave]
        notes.append(f"the circle gave way on {100 * gave.mean():.1f} % of the samples (t in [{when[0]:.3g}, "
                     f"{when[-1]:.3g}] s), velocity residual up to {slacks[:, 1].max():.3g} m/s: there the limits "
                     "make it infeasible; elsewhere its level is met exactly")
    else:
        notes.append("the circle never gave way: its level is met exactly at every sample")
    after = res.t > (res.t[gave][-1] if gave.any() else 0.0)
    if after.any():
        metrics["task_error_max_after_give_way"] = float(res["task_error"][after].max())
        notes.append(f"tip error after the last give-way: {metrics['task_error_max_after_give_way']:.3g} m at most")
    for k, task in enumerate(tasks[2:], start=3):
        notes.append(f"level {k} (q{task.joint + 1} = {task.target:.4g} rad): gave way on "
                     f"{100 * metrics[f'slack_level{k}_fraction']:.1f} % of the samples (the circle needs it)")
    notes.append(_timing_note(resolver.timing(), solver, res.meta["wall_time_s"]))
    notes += [f"warning: {w}" for w in res.meta.get("warnings", [])]
    return Outcome(res, metrics, tuple(notes))


def _torque_run(arm: PlanarArm, q0: np.ndarray, duration: float, controller: Any, dt: float,
                control_dt: float) -> Result:
    return simulate(arm, q0, None, duration, dt=dt, control_dt=control_dt, controller=controller)


@experiment("task-space-hqp-torque", part="task-space",
            title="Task space as a strict hierarchy: torque limits at 99 % of the peak, then the circle",
            equation="level 0: tau_min - h <= M(q) qdd <= tau_max - h; level 1: J qdd = rdd_d + Kd edot + Kp e "
                     "- Jdot qd; level 2: qdd = -K_N qd; tau = M qdd + h")
def task_space_hqp_torque(arm: PlanarArm, *, center: Sequence[float] = [0.5, 0.5], radius: float = 0.5,
                          duration: float = 10.0, timing: str = "quintic",
                          q_guess: Sequence[float] = TASK_Q_GUESS, kp_task: float = 100.0, kd_task: float = 20.0,
                          k_null: float = 10.0, torque_fraction: float = 0.99, dt: float = 1e-3,
                          control_dt: float = 1e-3, solver: str = "compiled") -> Outcome:
    """The one-layer law's run sets the peak torque per joint; limits are ``torque_fraction`` of it (0.99: they
    bind and the circle stays feasible; 0.6, the study's variant: gravity alone exceeds them, the circle is
    lost and the run ends with status ``warning``)."""
    frac = _check_positive(torque_fraction, "torque_fraction")
    circle = Circle(center=_from_base(arm, center), radius=radius, duration=duration, timing=timing)
    if isinstance(arm, SpatialArm):
        return _spatial_hqp_torque(arm, circle, q_guess, frac, dict(kp=kp_task, kd=kd_task, k_null=k_null), dt,
                                   control_dt)
    q0 = _start_on_circle(arm, circle, q_guess)
    law = dict(kp=kp_task, kd=kd_task, k_null=k_null, model=arm)
    free = _torque_run(arm, q0, duration, TaskSpaceOneLayer(circle, **law), dt, control_dt)
    peak = np.max(np.abs(free.tau), axis=0)
    tau_lim = frac * peak
    ctrl = HQPTaskSpace(circle, model=arm, dt=control_dt, kp=kp_task, kd=kd_task, k_null=k_null, tau_max=tau_lim,
                        solver=solver)
    res = _torque_run(arm, q0, duration, ctrl, dt, control_dt)
    r_d = np.asarray(circle.evaluate(res.t)[0], dtype=float)
    slacks = np.array(ctrl.slacks)
    res = res.with_series(r_d=r_d, task_error=np.linalg.norm(r_d - res["r"], axis=-1),
                          **{f"slack_level{k + 1}": slacks[:, k] for k in range(slacks.shape[1])})
    res = res.with_meta(experiment="task-space-hqp-torque", controller=ctrl.name, tau_limit=tau_lim.tolist(),
                        hqp_solve_wall_time=ctrl.session.timing())
    clipped = _torque_run(arm.replace(tau_max=np.minimum(arm.tau_max, tau_lim)), q0, duration,
                          TaskSpaceOneLayer(circle, **law), dt, control_dt)
    metrics: dict[str, Any] = dict(task_space_metrics(res))
    metrics["torque_violation_max"] = float(np.max(np.abs(res.tau) - tau_lim))
    metrics["torque_violation_max"] = max(0.0, metrics["torque_violation_max"])
    metrics["torque_limit_min"] = float(tau_lim.min())
    metrics["unconstrained_task_error_max"] = float(np.max(free["task_error"]))
    grav = np.abs(gravity_vector(arm, free.q))
    metrics["gravity_share_of_peak_max"] = float(np.max(np.max(grav, axis=0) / peak))
    metrics["gravity_over_limit_fraction"] = float(np.mean(np.any(grav > tau_lim, axis=1)))
    metrics["clipped_task_error_max"] = float(np.max(clipped["task_error"]))
    metrics["clipped_task_error_rms"] = float(np.sqrt(np.mean(clipped["task_error"] ** 2)))
    metrics["clipped_saturated_fraction"] = float(clipped.meta.get("saturated_fraction", 0.0))
    metrics.update(slack_metrics(slacks, ["torque limits", "circle", "null-space damping"]))
    metrics.update(_timing_metrics(ctrl.session.timing()))
    status_m, warns = hierarchy_warnings(ctrl.session.statuses, slacks, 1, "the circle")
    metrics.update(status_m)
    res = _with_warnings(res, warns)
    res = res.with_series(task_error_clipped=clipped["task_error"], tau_clipped=clipped.tau, tau_free=free.tau)
    notes = [f"torque limits {', '.join(f'{x:.3g}' for x in tau_lim)} N m ({100 * frac:g} % of the unconstrained "
             f"run's peak per joint); the HQP torque exceeds them by {metrics['torque_violation_max']:.3g} N m at most "
             "(goal: 0 at every tick, to the solver's tolerance)",
             f"tip error: HQP {metrics['task_error_max']:.3g} m max (RMS {metrics['task_error_rms']:.3g} m), clipped "
             f"one-layer law {metrics['clipped_task_error_max']:.3g} m max (RMS {metrics['clipped_task_error_rms']:.3g}"
             f" m, saturated on {100 * metrics['clipped_saturated_fraction']:.1f} % of the ticks), unconstrained "
             f"{metrics['unconstrained_task_error_max']:.3g} m",
             f"the circle's level gave way on {100 * metrics['slack_level2_fraction']:.1f} % of the ticks (where the "
             "limits cannot produce its acceleration); clipping instead distorts every level at once",
             f"why: the unconstrained peak torque is up to {100 * metrics['gravity_share_of_peak_max']:.0f} % gravity; "
             f"along the unconstrained run gravity alone exceeds these limits on "
             f"{100 * metrics['gravity_over_limit_fraction']:.0f} % of the ticks"
             + (" (none: the limits bind, the circle stays feasible)" if metrics["gravity_over_limit_fraction"] == 0
                else f", so at {100 * frac:g} % no controller can hold that path"),
             _timing_note(ctrl.session.timing(), solver, res.meta["wall_time_s"])]
    notes += [f"warning: {w}" for w in res.meta.get("warnings", [])]
    return Outcome(res, metrics, tuple(notes))


#: On a spatial arm, the share of the file's effort a joint keeps at least in ``task-space-hqp-torque`` (a joint
#: that barely moves in the unconstrained run would get a limit of a few hundredths of a N m, which the self-motion
#: of the others' accelerations already exceeds: the arm then drifts off the path and into its joint limits).
EFFORT_FLOOR = 0.1


def _spatial_hqp_torque(arm: SpatialArm, circle: Circle, q_guess: Any, frac: float, gains: dict[str, float],
                        dt: float, control_dt: float) -> Outcome:
    """``task-space-hqp-torque`` on a spatial arm: the spatial study's pose task (spatial_setup), the one-layer
    frame law's peak torques scaled by ``frac`` (and the file's efforts) as the top level of :class:`FrameHQP`,
    against clipping the one-layer law's torque to the same limits."""
    task = FramePoseTask(spatial_study(arm).path(circle.duration, circle.timing))
    q0 = spatial_start(arm, circle, joint_vector(arm, q_guess, "q_guess"))
    law = dict(gains, model=arm)
    free = _torque_run(arm.replace(tau_max=np.full(arm.n, np.inf)), q0, circle.duration, FrameOneLayer(task, **law),
                       dt, control_dt)
    peak = np.max(np.abs(free.tau), axis=0)
    # the run starts at rest on the path: the peaks of the shoulder and the elbow are their gravity torques, and
    # limits below gravity cannot hold the arm up at all; the share ``frac`` scales what lies above gravity
    grav = np.max(np.abs(gravity_vector(arm, free.q)), axis=0)
    floor = EFFORT_FLOOR * np.where(np.isfinite(arm.tau_max), arm.tau_max, peak)  # a joint that barely moves keeps
    tau_lim = np.minimum(np.maximum(grav + frac * np.maximum(peak - grav, 0.0), floor), arm.tau_max)  # some effort
    ctrl = FrameHQP(task, model=arm, dt=control_dt, tau_max=tau_lim, **gains)
    res, stopped = _frame_hqp_run(arm, q0, circle.duration, ctrl, dt, control_dt)
    clipped = _torque_run(arm.replace(tau_max=tau_lim), q0, circle.duration, FrameOneLayer(task, **law), dt,
                          control_dt)
    hqp = res.meta["hqp"]
    metrics: dict[str, Any] = dict(task_space_metrics(res))
    metrics["torque_violation_max"] = max(0.0, float(np.max(np.abs(res.tau) - tau_lim)))
    metrics["torque_limit_min"] = float(tau_lim.min())
    metrics["unconstrained_task_error_max"] = float(np.max(free["task_error"]))
    metrics["clipped_task_error_max"] = float(np.max(clipped["task_error"]))
    metrics["clipped_task_error_rms"] = float(np.sqrt(np.mean(clipped["task_error"] ** 2)))
    metrics["clipped_saturated_fraction"] = float(clipped.meta.get("saturated_fraction", 0.0))
    metrics["top_task_give_way_fraction"] = float(hqp["task_give_way_fraction"])
    metrics["task_slack_max"] = float(hqp["task_slack_max"])
    gave = res["task_slack"] > GIVE_WAY_TOL if "task_slack" in res else np.zeros(res.n_samples, dtype=bool)
    when = (f" (first at t = {res.t[gave][0]:.3g} s, last at {res.t[gave][-1]:.3g} s)" if gave.any() else "")
    k = res.n_samples  # the whole run, or the ticks before the cascade failed
    res = res.with_series(task_error_clipped=clipped["task_error"][:k], tau_clipped=clipped.tau[:k],
                          tau_free=free.tau[:k])
    res = res.with_meta(experiment="task-space-hqp-torque", tau_limit=tau_lim.tolist())
    notes = [f"torque limits {', '.join(f'{x:.3g}' for x in tau_lim)} N m: per joint the largest gravity torque of "
             f"the unconstrained one-layer run plus {100 * frac:g} % of its peak above it (the run starts at rest: "
             f"the shoulder's and the elbow's peaks are gravity, which a limit below cannot hold), at least "
             f"{100 * EFFORT_FLOOR:g} % and at most 100 % of the file's efforts; the HQP torque exceeds them by "
             f"{metrics['torque_violation_max']:.3g} N m at most (goal: 0 at every tick)",
             f"tip error: HQP {metrics['task_error_max']:.3g} m max, clipped one-layer law "
             f"{metrics['clipped_task_error_max']:.3g} m max (saturated on "
             f"{100 * metrics['clipped_saturated_fraction']:.1f} % of the ticks), unconstrained "
             f"{metrics['unconstrained_task_error_max']:.3g} m",
             f"the pose task (level {ctrl.task_level + 1}) gave way to the limits on {hqp['task_give_way_ticks']} "
             f"control ticks ({100 * metrics['top_task_give_way_fraction']:.1f} %){when}, largest slack "
             f"{metrics['task_slack_max']:.3g}; the levels: {', '.join(hqp['hqp_levels'])}"]
    if stopped:
        notes.append(stopped)
        res = _with_warnings(res, [stopped])
    notes += [f"warning: {w}" for w in res.meta.get("warnings", [])]
    return Outcome(res, metrics, tuple(notes))
