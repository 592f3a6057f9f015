"""The two CLIK engines behind :func:`peintre.simulation.kinematic.simulate_kinematic` (internal).

The compiled engine integrates the built-in tasks and objectives in one numba loop (fixed-step RK4 or
Euler); the Python engine takes any task or objective and also the adaptive integrators.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp

from .._kernels import packed
from .._kernels.clik import HUGE, ClikLogs, ClikParams, clik_loop
from .._kernels.codes import Integrator, Status, TaskKind
from .._kernels.linalg import N_DIAG
from ..tasks.base import Objective, Task
from ..tasks.end_effector import EndEffectorTask
from ..tasks.joint import JointTask
from ..tasks.objectives import JointLimitDistance, JointRange, Manipulability
from .integrators import _SCIPY_NAMES, ADAPTIVE, euler_step, rk4_step

__all__ = ["HUGE", "compilable", "run_compiled", "run_python"]


# ------------------------------------------------------------------------------------------------
# compiled engine (the loop is peintre._kernels.clik.clik_loop)
# ------------------------------------------------------------------------------------------------
def compilable(tasks: Sequence[Task], objectives: Sequence[Objective]) -> bool:
    return all(type(t) in (EndEffectorTask, JointTask) for t in tasks) and all(
        type(o) in (JointRange, Manipulability, JointLimitDistance) for o in objectives
    )


def run_compiled(arm, tasks, objectives, resolver, q0, t_grid, dt, integrator: Integrator):
    n = arm.n
    L = len(tasks)
    nsteps = t_grid.shape[0] - 1
    half = np.arange(2 * nsteps + 1) * (dt / 2.0)
    kinds = np.zeros(L, dtype=np.int64)
    jidx = np.zeros(L, dtype=np.int64)
    targets = np.zeros(L)
    gains = np.array([t.gain for t in tasks], dtype=float)
    rdes = np.zeros((L, half.shape[0], 2))
    vdes = np.zeros((L, half.shape[0], 2))
    for k, task in enumerate(tasks):
        if isinstance(task, JointTask):
            kinds[k], jidx[k], targets[k] = TaskKind.JOINT, task.joint, task.target
        else:
            kinds[k] = TaskKind.EE_POSITION if task.orientation is None else TaskKind.EE_POSE
            targets[k] = 0.0 if task.orientation is None else task.orientation
            r, rd, _ = task.trajectory.evaluate(half)
            rdes[k], vdes[k] = np.asarray(r, float).reshape(-1, 2), np.asarray(rd, float).reshape(-1, 2)
    starts = np.concatenate([[0], np.cumsum([t.dim for t in tasks])]).astype(np.int64)
    obj_a, obj_b = np.zeros(n), np.zeros(n)
    man_gain = lim_gain = 0.0
    for obj in objectives:
        if isinstance(obj, JointRange):
            a, b = obj.weights(n)
            obj_a += obj.gain * a
            obj_b += obj.gain * b
        elif isinstance(obj, Manipulability):
            man_gain += obj.gain
        else:
            lim_gain += obj.gain
    method, lam, eps, rcond, sw_cond, sw_lam = resolver.kernel_params(L)
    K = t_grid.shape[0]
    params = ClikParams(packed(arm), kinds, jidx, targets, gains, starts, rdes, vdes, int(method), lam, eps,
                        float(rcond), float(sw_cond), float(sw_lam), obj_a, obj_b, float(man_gain), float(lim_gain),
                        np.ascontiguousarray(arm.q_min, dtype=float), np.ascontiguousarray(arm.q_max, dtype=float))
    logs = ClikLogs(np.zeros((K, n)), np.zeros((K, n)), np.zeros((K, L, N_DIAG)), np.zeros((K, L)))
    done, status = clik_loop(params, q0, float(dt), nsteps, int(integrator), logs)
    return logs.q, logs.qd, logs.diag, logs.err, int(done), Status(status)


# ------------------------------------------------------------------------------------------------
# Python engine
# ------------------------------------------------------------------------------------------------
def _python_rhs(arm, tasks, objectives, resolver):
    def evaluate(t: float, q: np.ndarray, errors: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        levels = [task.level(arm, t, q) for task in tasks]
        qd0 = np.zeros(arm.n)
        for obj in objectives:
            qd0 = qd0 + obj.null_velocity(arm, q)
        qd, diag = resolver.velocity(levels, qd0=qd0)
        if not errors:
            return qd, diag, None
        errs = np.array([float(np.linalg.norm(task.error(arm, t, q))) for task in tasks])
        return qd, diag, errs

    return evaluate


def run_python(arm, tasks, objectives, resolver, q0, t_grid, dt, integrator, rtol, atol):
    evaluate = _python_rhs(arm, tasks, objectives, resolver)
    K, n, L = t_grid.shape[0], arm.n, len(tasks)
    out_q, out_qd = np.zeros((K, n)), np.zeros((K, n))
    out_diag, out_err = np.zeros((K, L, N_DIAG)), np.zeros((K, L))

    def f(t: float, q: np.ndarray) -> np.ndarray:
        return evaluate(t, q, False)[0]

    def sample(k: int, q: np.ndarray) -> np.ndarray:
        qd, diag, errs = evaluate(float(t_grid[k]), q)
        out_q[k], out_qd[k], out_diag[k], out_err[k] = q, qd, diag, errs
        return qd

    message = ""
    if integrator in ADAPTIVE:
        def huge(t: float, q: np.ndarray) -> float:
            return HUGE - float(np.max(np.abs(q)))

        huge.terminal = True  # type: ignore[attr-defined]
        sol = solve_ivp(f, (float(t_grid[0]), float(t_grid[-1])), q0, method=_SCIPY_NAMES[integrator],
                        t_eval=t_grid, rtol=rtol, atol=atol, events=huge)
        done = sol.y.shape[1]
        for k in range(done):
            qd = sample(k, sol.y[:, k].copy())
            if not np.all(np.abs(qd) < HUGE):
                return out_q, out_qd, out_diag, out_err, k, Status.VELOCITY_DIVERGED, message
        if sol.status == 1:  # the state grew beyond HUGE (a terminal event)
            out_q[min(done, K - 1)] = sol.y_events[0][0]
            return out_q, out_qd, out_diag, out_err, min(done, K - 1), Status.DIVERGED, message
        if not sol.success:
            message = f"{integrator} failed: {sol.message}"
            return out_q, out_qd, out_diag, out_err, done, Status.INTEGRATION_FAILED, message
        return out_q, out_qd, out_diag, out_err, done, Status.COMPLETED, message
    step = rk4_step if integrator == "rk4" else euler_step
    q = q0.copy()
    for k in range(K):
        qd = sample(k, q)
        if not np.all(np.abs(qd) < HUGE):
            return out_q, out_qd, out_diag, out_err, k, Status.VELOCITY_DIVERGED, message
        if k == K - 1:
            break
        q = step(f, float(t_grid[k]), q, dt)
        if not np.all(np.abs(q) < HUGE):
            out_q[k + 1] = q
            return out_q, out_qd, out_diag, out_err, k + 1, Status.DIVERGED, message
    return out_q, out_qd, out_diag, out_err, K, Status.COMPLETED, message


# ------------------------------------------------------------------------------------------------
# the public function
# ------------------------------------------------------------------------------------------------
