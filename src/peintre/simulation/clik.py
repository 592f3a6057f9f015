"""Kinematic simulation (closed-loop inverse kinematics, CLIK): integrate ``qd = resolver(levels(t, q))``.

Two engines give the same numbers: a compiled loop (fixed-step RK4 or Euler, built-in tasks and
objectives; the whole 10 s circle at 1 kHz in a few milliseconds) and a Python loop (any
:class:`~peintre.tasks.Task` or :class:`~peintre.tasks.Objective`, and the adaptive integrators).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._kernels import linalg as RK
from .._kernels.clock import run_clock
from .._kernels.codes import Integrator, Status
from .._validate import joint_array
from ..engine import ENGINES, check_engine, decide
from ..errors import ArgumentTypeError, ConfigError, IntegrationFailed, SimulationDiverged, UnknownNameError
from ..kinematics import forward_kinematics, frame_jacobian, frame_pose, manipulability
from ..model import PlanarArm
from ..model_spatial import SpatialArm
from ..redundancy.resolvers import PseudoInverse, Resolver, TaskPriority
from ..results import Result, RunFinding, handed_over, record_findings
from ..tasks.base import Objective, Task
from ..tasks.end_effector import EndEffectorTask
from ..tasks.frame import FrameOrientationTask, FramePoseTask, FramePositionTask
from ..tasks.joint import JointTask
from ..tasks.objectives import JointLimitDistance, Manipulability
from .clik_forms import HUGE, compiled_forms, kinematic_parts, run_compiled, run_python
from .guard import limit_findings
from .integrators import ADAPTIVE, check_integrator
from .plan import preflight_kinematic
from .progress import watch
from .recording import check_record_every, recorded_rows, recorded_ticks, thinning_warning

__all__ = ["simulate_kinematic", "KINEMATIC_INTEGRATORS", "ENGINES"]

KINEMATIC_INTEGRATORS = ("rk4", "euler") + ADAPTIVE
#: Largest ``K dt`` accepted by the fixed-step integrators (the explicit Euler loop diverges at 2).
MAX_GAIN_STEP = 2.0
#: A level whose smallest singular value falls below this is reported in the warnings.
SINGULAR_SIGMA = 1e-3
#: Why a spatial arm runs in the Python engine (the engine rule's wording, :func:`peintre.engine.decide`).
SPATIAL_REASON = "a SpatialArm runs in the Python engine (the compiled CLIK kernels are planar)"



def _as_tasks(tasks: Any, arm: PlanarArm) -> list[Task]:
    try:
        seq = [tasks] if isinstance(tasks, Task) else list(tasks)
    except TypeError:  # one object that is no Task (a Circle, a number): named, with what to pass instead
        hint = (f": a {type(tasks).__name__} is a trajectory, not a task; wrap it in one, e.g. EndEffectorTask(path)"
                if hasattr(tasks, "evaluate") else "")
        raise ArgumentTypeError(f"expected a Task or a sequence of Tasks, got {tasks!r}{hint}", key="tasks",
                                value=tasks) from None
    if not seq:
        raise ConfigError("expected at least one task", key="tasks")
    for k, task in enumerate(seq):
        if not isinstance(task, Task):
            raise ArgumentTypeError(f"expected a Task, got {task!r}", key=f"tasks[{k}]", value=task)
        if isinstance(arm, SpatialArm) and isinstance(task, EndEffectorTask):
            raise ArgumentTypeError(
                f"tasks[{k}]: EndEffectorTask is planar (a tip in the plane, the angle q1 + ... + qN) and the arm "
                "is a SpatialArm; use FramePositionTask, FrameOrientationTask or FramePoseTask (peintre.tasks)",
                key=f"tasks[{k}]", value=task)
        task.check(arm)
    return seq


def _as_objectives(objectives: Any, arm: PlanarArm) -> list[Objective]:
    seq = [objectives] if isinstance(objectives, Objective) else list(objectives or ())
    for k, obj in enumerate(seq):
        if not isinstance(obj, Objective):
            raise ArgumentTypeError(f"expected an Objective, got {obj!r}", key=f"objectives[{k}]", value=obj)
        if isinstance(arm, SpatialArm) and isinstance(obj, Manipulability):
            raise ArgumentTypeError(
                f"objectives[{k}]: Manipulability's gradient is the planar tip's (a planar kernel) and the arm is a "
                "SpatialArm; use a CustomObjective with your gradient, JointRange or JointLimitDistance",
                key=f"objectives[{k}]", value=obj)
        obj.check(arm)
    return seq


def _level_label(task: Task) -> str:
    if isinstance(task, JointTask):
        return f"q{task.joint + 1} = {task.target:.4g} rad"
    return str(getattr(task, "label", type(task).__name__))


def _first_time(t: np.ndarray, mask: np.ndarray) -> float:
    return float(t[np.argmax(mask)])


# (its keywords engine/record_every and its docstring's opening stand in simulate too: one vocabulary on purpose)
def simulate_kinematic(
    arm: PlanarArm,
    tasks: Task | Sequence[Task],
    q0: Any,
    *,
    resolver: Resolver | None = None,
    objectives: Objective | Sequence[Objective] = (),
    duration: float | None = None,
    dt: float = 1e-3,
    integrator: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    engine: str = "auto",
    record_every: int = 1,
) -> Result:
    """Integrate closed-loop inverse kinematics over a trajectory.

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
        A :class:`~peintre.SpatialArm` runs in the Python engine (the compiled CLIK kernels are planar; the
        engine rule says so by name, and ``engine="compiled"`` is refused), with the spatial tasks of
        :mod:`peintre.tasks.frame`, the joint-space ones (:class:`~peintre.tasks.JointTask`,
        :class:`~peintre.redundancy.JointLimits`, :class:`~peintre.redundancy.JointBand`) and the user's; the
        planar :class:`~peintre.tasks.EndEffectorTask` and :class:`~peintre.tasks.Manipulability` are refused
        on it by name.
    tasks : Task or sequence of Task
        Levels, highest priority first (the first is usually an :class:`~peintre.tasks.EndEffectorTask`, or a
        :class:`~peintre.tasks.FramePoseTask` on a spatial arm). Each carries its CLIK gain K.
    q0 : array_like, shape (N,)
        Initial configuration (rad).
    resolver : Resolver, optional
        Default :class:`~peintre.redundancy.PseudoInverse` for one task, :class:`~peintre.redundancy.TaskPriority`
        for several.
    objectives : Objective or sequence of Objective, optional
        Null-space objectives: ``qd0 = -sum_j k0_j grad H_j(q)`` is projected by the resolver.
    duration : float, optional
        Simulated time T (s); default the first task's trajectory duration. A whole number of steps.
    dt : float, optional
        Step of the fixed-step integrators and sampling period of the output (s). Default 1e-3.
    integrator : {"rk4", "euler", "dop853", "rk45", "radau", "lsoda"}, optional
        Default ``"rk4"``; the adaptive ones use ``rtol`` and ``atol`` and are sampled every ``dt``.
    rtol, atol : float, optional
        Tolerances of the adaptive integrators.
    engine : {"auto", "compiled", "python"}, optional
        ``auto`` uses the compiled loop when the integrator is fixed-step and the resolver, every task and
        every objective declare a compiled form (:mod:`peintre.engine`: a subclass that overrides
        ``velocity``, ``level``, ``gradient``... has none), else the Python loop; both engines give the same
        numbers. ``compiled`` refuses, naming the class and the method, what has no compiled form.
    record_every : int, optional
        Record one step in ``record_every`` (and always the first and the last): the steps ``0, r, 2r, ...``
        and ``T / dt``. The run is the same (the rows are exactly those of ``record_every = 1``, in both
        engines); only the memory of the records shrinks (the desired path on the half steps stays). The
        divergence check and ``status`` stay exact (every step is checked). Computed from the recorded
        samples, so approximate (what happens between two of them is missed): ``sigma_min_min``,
        ``cond_max``, the singularity, joint-limit and speed-limit warnings, the "unreliable integration"
        check (it compares the motion between two samples with the speeds at both ends) and every metric
        computed later from the Result. A run that diverges keeps the samples recorded before the step
        ``r`` that contains the divergence. Default 1.

    Returns
    -------
    Result
        ``t`` (K,), ``q``, ``qd`` (K, N), and series ``r``, ``r_d`` (K, 2) (m), ``task_error`` (K,) (m),
        ``level2_error``, ``level3_error``, ... (one per lower level), ``sigma_min``, ``cond`` (of the
        matrices actually inverted), ``damping``, ``manipulability``, and for a resolver that inverts one
        matrix per level (priority) ``sigma_min_level1``, ``cond_level1``, ... (that level's matrix);
        meta ``integrator``, ``dt``, ``K``, ``method``, ``engine`` (``"compiled"`` or ``"python"``),
        ``engine_reason`` (why Python, e.g. ``"FreezeJoint overrides velocity()"``; empty when compiled),
        ``warnings``, ``sigma_min_min``, ``cond_max``, ``success``, ``message``, ``record_every``,
        ``wall_time_s`` (the run),
        ``compile_time_s`` (kernels compiled/loaded).
        On a :class:`~peintre.SpatialArm`: ``r`` (K, 3) is the tip frame's origin (m); ``r_d`` (K, 3) and
        ``task_error`` (K,) (m) come from the first :class:`~peintre.tasks.FramePositionTask` or
        :class:`~peintre.tasks.FramePoseTask` on the tip, ``orientation_error`` (K,) (rad, ``|log(R_d R^T)|``)
        from the first orientation or pose task on the tip, and ``manipulability`` is that of the tip's
        position Jacobian (3 x N).
        ``warnings`` report singular matrices, steps that crossed a singularity, and joints outside their
        position or speed limits (a kinematic run does not enforce them).

    Raises
    ------
    ConfigError
        Bad arguments, ``K dt >= 2`` with a fixed-step integrator (the discrete loop would be unstable), or a
        :class:`~peintre.tasks.JointLimitDistance` objective with ``q0`` not strictly inside the limits.
    SimulationDiverged
        Non-finite or huge joint angles or speeds; carries the partial result.
    IntegrationFailed
        An adaptive integrator failed; carries the partial result.

    Notes
    -----
    ``qd = resolver([(J_k(q), xd_k(t) + K_k (x_k(t) - x_k(q)))], qd0(q))``; for one task and the
    pseudo-inverse, ``qd = J# (rd_d + K e)``, and the error obeys ``edot = -K e``.

    Examples
    --------
    >>> from peintre import Circle, PlanarArm
    >>> from peintre.tasks import EndEffectorTask
    >>> from peintre.ik import solve_ik
    >>> arm, circle = PlanarArm.default(), Circle((0.5, 0.5), 0.5, 1.0)
    >>> q0 = solve_ik(arm, circle.evaluate(0.0)[0], [0.5] * 4).q
    >>> res = simulate_kinematic(arm, EndEffectorTask(circle, gain=10.0), q0, dt=1e-3)
    >>> res.n_samples, bool(res["task_error"].max() < 1e-6)
    (1001, True)
    """
    wall0 = run_clock()
    if not isinstance(arm, (PlanarArm, SpatialArm)):
        raise ArgumentTypeError(f"expected a PlanarArm or a SpatialArm, got {type(arm).__name__}", key="arm",
                                value=arm)
    task_list = _as_tasks(tasks, arm)
    obj_list = _as_objectives(objectives, arm)
    qa = joint_array(q0, arm.n, "q0").reshape(arm.n).astype(float).copy()
    if any(isinstance(o, JointLimitDistance) for o in obj_list):
        bad = np.nonzero(np.isfinite(arm.q_min) & np.isfinite(arm.q_max) & ((qa <= arm.q_min) | (qa >= arm.q_max)))[0]
        if bad.size:
            i = int(bad[0])
            raise ConfigError(
                f"q0[{i}] = {qa[i]:.6g} rad is not strictly inside its limits [{arm.q_min[i]:g}, {arm.q_max[i]:g}] "
                "rad: the joint-limit objective is a barrier defined only inside them; start inside the limits "
                "(e.g. from solve_ik(..., limits=True))", key="q0", value=float(qa[i]))
    if resolver is None:
        resolver = PseudoInverse() if len(task_list) == 1 else TaskPriority()
    if not isinstance(resolver, Resolver):
        raise ArgumentTypeError(f"expected a Resolver, got {resolver!r}", key="resolver", value=resolver)
    resolver.check_levels(len(task_list))
    if obj_list and resolver.name == "pinv" and type(resolver) is PseudoInverse:
        pass  # a pseudo-inverse with objectives is null-space projection; accepted as such
    if resolver.name == "nullspace" and not obj_list:
        raise ConfigError("null-space projection needs at least one objective", key="objectives")
    check_integrator(integrator)
    if integrator not in KINEMATIC_INTEGRATORS:
        raise UnknownNameError(f"expected one of {', '.join(KINEMATIC_INTEGRATORS)} for a kinematic run, got "
                          f"{integrator!r}", key="integrator", value=integrator)
    check_engine(engine)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (dt > 0 and math.isfinite(dt)):
        raise ConfigError(f"expected a positive step in s, got {dt!r}", key="dt", value=dt)
    if duration is None:
        durations = [getattr(t, "duration", None) for t in task_list]
        durations = [d for d in durations if d is not None]
        if not durations:
            raise ConfigError("no task has a trajectory duration; pass duration", key="duration")
        duration = durations[0]
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
        duration > 0 and math.isfinite(duration)
    ):
        raise ConfigError(f"expected a positive duration in s, got {duration!r}", key="duration", value=duration)
    nsteps = int(round(duration / dt))
    if nsteps < 1 or abs(nsteps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ConfigError(f"duration {duration!r} s is not a whole number of steps dt = {dt!r} s",
                          key="duration", value=duration)
    gains = [t.gain for t in task_list]
    kdt = max(gains) * dt
    fixed = integrator in ("rk4", "euler")
    if fixed and kdt >= MAX_GAIN_STEP:
        raise ConfigError(
            f"K dt = {kdt:g} >= {MAX_GAIN_STEP:g}: with the largest gain K = {max(gains):g} 1/s and dt = {dt:g} s "
            f"the discrete loop (error ratio 1 - K dt per Euler step) is unstable; use K < {MAX_GAIN_STEP / dt:g} "
            "1/s or a smaller dt", key="gain", value=max(gains))
    # before any allocation (the engine is chosen below: the plan assumes the compiled loop for a fixed step)
    rec = check_record_every(record_every)
    adaptive = [] if fixed else [f"the adaptive integrator {integrator!r} runs in Python"]
    if isinstance(arm, SpatialArm):
        adaptive.insert(0, SPATIAL_REASON)
    parts = kinematic_parts(resolver, task_list, obj_list)
    choice = decide(engine, parts, runs_python=adaptive, what="this kinematic run")  # the engine rule
    pre = preflight_kinematic(arm, task_list, qa, nsteps, dt, choice=choice,
                              record_every=rec) + thinning_warning(nsteps, rec, "steps")
    t_grid = np.arange(nsteps + 1) * dt
    forms = None
    if choice.compiled:
        forms, reasons = compiled_forms(arm, task_list, obj_list, resolver, np.arange(2 * nsteps + 1) * (dt / 2.0))
        if forms is None:  # a declared compiled_form() that returned None for this run
            choice = decide(engine, parts, runs_python=reasons, what="this kinematic run")
    message = ""
    tick = np.zeros(1, dtype=np.int64)  # the step reached, written by the loop at every step
    with watch("simulate_kinematic", nsteps, "steps") as bar:
        bar.attach(lambda: tick[0])
        if choice.compiled:
            out = run_compiled(arm, forms, qa, t_grid, dt, Integrator.from_label(integrator), rec, tick)
            out_q, out_qd, out_diag, out_err, done, status = out
        else:
            out_q, out_qd, out_diag, out_err, done, status, message = run_python(
                arm, task_list, obj_list, resolver, qa, t_grid, dt, integrator, rtol, atol, rec, tick)
    result = _assemble(arm, task_list, obj_list, resolver, t_grid, out_q, out_qd, out_diag, out_err, done,
                       integrator=integrator, dt=dt, engine=choice, rtol=rtol, atol=atol, wall0=wall0, rec=rec)
    record_findings(result.meta, [RunFinding("preflight", w) for w in pre])
    if status is Status.INTEGRATION_FAILED:
        raise IntegrationFailed(message, result=result.with_meta(success=False, message=message))
    if status in (Status.DIVERGED, Status.VELOCITY_DIVERGED):
        var = "q" if status is Status.DIVERGED else "qd"
        row = recorded_rows(done, rec) - 1  # the row the diverging step was written into
        arr = out_q[row] if status is Status.DIVERGED else out_qd[row]
        j = int(np.argmax(~(np.abs(arr) < HUGE)))
        when = float(t_grid[done])
        msg = (f"kinematic run diverged at t = {when:g} s: {var}[{j}] = {arr[j]:.3g} (non-finite or beyond "
               f"{HUGE:g}); the resolver met a singularity it cannot cross: use damped least squares, "
               "smaller gains or a smaller dt")
        raise SimulationDiverged(msg, result=result.with_meta(success=False, message=msg), time=when,
                                 variable=var, joint=j)
    return result


def _assemble(arm, tasks, objectives, resolver, t_grid, out_q, out_qd, out_diag, out_err, done, *, integrator,
              dt, engine, rtol, atol, wall0, rec=1) -> Result:
    k = max(done, 1) if done else 0
    # a complete run: every recorded row; one stopped early: the rows no later step wrote into
    last = k - 1 if done == t_grid.shape[0] else (k - 1) // rec * rec
    ticks = recorded_ticks(last, rec)
    k = ticks.shape[0]
    t, q, qd = t_grid[ticks], out_q[:k], out_qd[:k]
    diag, err = out_diag[:k], out_err[:k]
    L = len(tasks)
    if isinstance(arm, SpatialArm):
        series, first_ee = _spatial_series(arm, tasks, t, q)
    else:
        series = {"r": forward_kinematics(arm, q)}
        first_ee = next((task for task in tasks if isinstance(task, EndEffectorTask)), None)
    if isinstance(first_ee, EndEffectorTask):
        r_d = np.asarray(first_ee.reference(t)[0], dtype=float)[..., :2].reshape(k, 2)
        series["r_d"] = r_d
        series["task_error"] = np.linalg.norm(r_d - series["r"], axis=-1)
        if first_ee.orientation is not None:
            phi = forward_kinematics(arm, q, orientation=True)[:, 2]  # theta_N of the general chain
            series["orientation_error"] = np.abs((first_ee.orientation - phi + np.pi) % (2 * np.pi) - np.pi)
    for lev in range(L):
        if lev == 0 and first_ee is tasks[0]:
            continue
        series[f"level{lev + 1}_error"] = err[:, lev]
    rows = diag[:, :1] if resolver.name in ("pinv", "nullspace", "augmented") else diag
    sigma = rows[:, :, RK.D_SIGMA].min(axis=1)
    cond = rows[:, :, RK.D_COND].max(axis=1)
    series["sigma_min"] = sigma
    series["cond"] = cond
    series["damping"] = rows[:, :, RK.D_DAMPING].max(axis=1)
    if rows.shape[1] > 1:  # one matrix inverted per level: its own conditioning
        for lev in range(rows.shape[1]):
            series[f"sigma_min_level{lev + 1}"] = rows[:, lev, RK.D_SIGMA]
            series[f"cond_level{lev + 1}"] = rows[:, lev, RK.D_COND]
    if not isinstance(arm, SpatialArm):
        series["manipulability"] = manipulability(arm, q)
    found: list[RunFinding] = []
    if k:
        for lev in range(rows.shape[1]):
            s = rows[:, lev, RK.D_SIGMA]
            if s.min() < SINGULAR_SIGMA:
                what = {"augmented": "J_A", "pinv": "J", "nullspace": "J"}.get(
                    resolver.name, f"the matrix inverted at level {lev + 1}")
                when = float(t[np.argmin(s)])
                found.append(RunFinding(
                    "singular", f"singular: sigma_min of {what} fell to {s.min():.3g} at t = {when:g} s (below "
                    f"{SINGULAR_SIGMA:g} on {100 * np.mean(s < SINGULAR_SIGMA):.1f} % of the samples)",
                    time=when, value=float(s.min()), threshold=SINGULAR_SIGMA))
        if resolver.name == "augmented":
            over = cond > resolver.warn_cond
            if over.any():
                what = "switched to damped least squares" if resolver.switch_to_dls else "kept the pseudo-inverse"
                found.append(RunFinding(
                    "algorithmic-singularity",
                    f"algorithmic singularity: cond(J_A) exceeded {resolver.warn_cond:g} on {100 * over.mean():.1f} % "
                    f"of the samples (first at t = {_first_time(t, over):g} s, max {cond.max():.3g}); {what}",
                    time=_first_time(t, over), value=float(cond.max()), threshold=float(resolver.warn_cond)))
        if k > 1:
            found += _jump_findings(t, q, qd, rec)
        found += limit_findings(arm.q_min, arm.q_max, t, q)
        fast = np.abs(qd) > arm.qd_max
        if fast.any():
            j = int(np.argmax(fast.any(axis=0)))
            when = _first_time(t, fast[:, j])
            found.append(RunFinding("speed-limit", f"joint {j} exceeded its speed limit {arm.qd_max[j]:g} rad/s "
                                    f"(first at t = {when:g} s)", time=when, joint=j,
                                    value=float(np.abs(qd[:, j]).max()), threshold=float(arm.qd_max[j])))
    meta: dict[str, Any] = {
        "integrator": integrator,
        "dt": float(dt),
        "K": float(tasks[0].gain),
        "gains": [float(x.gain) for x in tasks],
        "method": resolver.name,
        "resolver": resolver.describe(),
        "tasks": [repr(x) for x in tasks],
        "objectives": [f"{o.label} (k0 = {o.gain:g})" for o in objectives],
        "engine": engine.engine,
        "engine_reason": engine.reason,
        "engine_parts": [part.describe() for part in engine.parts],
        "duration": float(t_grid[-1]),
        "record_every": rec,
        "warnings": [],
        "findings": [],
        "sigma_min_min": float(sigma.min()) if k else math.nan,
        "cond_max": float(cond.max()) if k else math.nan,
        "success": done == t_grid.shape[0],
        "message": "completed" if done == t_grid.shape[0] else f"stopped after {done} of {t_grid.shape[0]} samples",
        **wall0.meta(),  # wall_time_s (the run) and compile_time_s (kernels compiled or loaded)
    }
    if L > 1:
        meta["level_labels"] = [_level_label(x) for x in tasks[1:]]
        meta["level_unit"] = "rad" if all(isinstance(x, JointTask) for x in tasks[1:]) else "task units"
    if integrator in ADAPTIVE:
        meta.update(rtol=float(rtol), atol=float(atol))
    record_findings(meta, found)
    t, q, qd = handed_over(t, q, qd)  # the loop's own rows: the Result takes them without a copy
    return Result(t=t, q=q, qd=qd, series=series, meta=meta, arm=arm)


def _jump_findings(t: np.ndarray, q: np.ndarray, qd: np.ndarray, rec: int) -> list[RunFinding]:
    """An "unreliable integration" finding when a joint moved far more in one step than its sampled speed says
    (a singularity was crossed): the step's time, the joint, its speed over the step and the sampled one."""
    step = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]
    sampled = np.maximum(np.abs(qd[:-1]), np.abs(qd[1:]))
    jump = step > 10.0 * sampled + 1.0
    if not jump.any():
        return []
    i, j = np.unravel_index(int(np.argmax(np.where(jump, step, 0.0))), step.shape)
    msg = (f"unreliable integration: q{j + 1} moved {step[i, j] * (t[i + 1] - t[i]):.3g} rad in one "
           f"{'step' if rec == 1 else 'recorded interval'} at t = {t[i]:g} s (a speed of {step[i, j]:.3g} rad/s, "
           f"while the sampled speed was {sampled[i, j]:.3g} rad/s) on {int(jump.any(axis=1).sum())} steps: a "
           "singularity was crossed; use damped least squares or a smaller dt")
    return [RunFinding("unreliable-integration", msg, time=float(t[i]), joint=int(j), value=float(step[i, j]),
                       threshold=float(10.0 * sampled[i, j] + 1.0))]


def _spatial_series(arm: SpatialArm, tasks: Sequence[Task], t: np.ndarray,
                    q: np.ndarray) -> tuple[dict[str, np.ndarray], Task | None]:
    """The tip's records of a spatial run: ``r`` (K, 3) (m); with a position or pose task on the tip, ``r_d``
    (K, 3) and ``task_error`` (K,) (m) of the first such task; with an orientation or pose task on the tip,
    ``orientation_error`` (K,) (rad, ``|log(R_d R^T)|``) of the first; ``manipulability`` (K,) of the tip's
    position Jacobian (3 x N, m^3 when N >= 3: ``sqrt(det(J_v J_v^T))``). Returns the tip task recorded as
    ``task_error`` (its level's own error is then not repeated)."""
    def on_tip(task: Task, kinds: tuple[type, ...]) -> bool:
        return isinstance(task, kinds) and task.frame in (None, arm.tip)

    if not q.shape[0]:
        return {"r": np.zeros((0, 3)), "manipulability": np.zeros(0)}, None
    series: dict[str, np.ndarray] = {"r": frame_pose(arm, q)[..., :3, 3]}
    first = next((x for x in tasks if on_tip(x, (FramePositionTask, FramePoseTask))), None)
    if first is not None:
        e = np.asarray(first.error(arm, t, q), dtype=float)[:, :3]
        series["r_d"] = series["r"] + e
        series["task_error"] = np.linalg.norm(e, axis=-1)
    rot = next((x for x in tasks if on_tip(x, (FrameOrientationTask, FramePoseTask))), None)
    if rot is not None:
        e = np.asarray(rot.error(arm, t, q), dtype=float)[:, -3:]
        series["orientation_error"] = np.linalg.norm(e, axis=-1)
    Jv = frame_jacobian(arm, q)[..., :3, :]
    series["manipulability"] = np.prod(np.linalg.svd(Jv, compute_uv=False), axis=-1)
    return series, first
