"""The two CLIK engines behind :func:`peintre.simulation.kinematic.simulate_kinematic` (internal).

The compiled engine integrates the built-in tasks and objectives in one numba loop (fixed-step RK4 or
Euler); the Python engine takes any task or objective and also the adaptive integrators.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ..redundancy import _kernels as RK
from ..tasks import _kernels as TK
from ..tasks.base import Objective, Task
from ..tasks.end_effector import EndEffectorTask
from ..tasks.joint import JointTask
from ..tasks.objectives import JointLimitDistance, JointRange, Manipulability
from .integrators import _SCIPY_NAMES, ADAPTIVE, euler_step, rk4_step

#: Joint angles or speeds beyond this magnitude stop the run (SimulationDiverged).
HUGE = 1e10

_EE_POS, _EE_POSE, _JOINT = 0, 1, 2


# ------------------------------------------------------------------------------------------------
# compiled engine
# ------------------------------------------------------------------------------------------------
@njit(cache=True)
def _rhs(lengths, q, idx, kinds, jidx, targets, gains, starts, rdes, vdes, method, lam, eps, rcond,
         sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax, diag, err):  # pragma: no cover
    n = q.shape[0]
    L = kinds.shape[0]
    m = starts[L]
    x, Jee = TK.fk_jac(lengths, q)
    J = np.zeros((m, n))
    v = np.zeros(m)
    for k in range(L):
        a = starts[k]
        if kinds[k] == _JOINT:
            i = jidx[k]
            e = targets[k] - q[i]
            J[a, i] = 1.0
            v[a] = gains[k] * e
            err[k] = abs(e)
        else:
            ex = rdes[k, idx, 0] - x[0]
            ey = rdes[k, idx, 1] - x[1]
            for j in range(n):
                J[a, j] = Jee[0, j]
                J[a + 1, j] = Jee[1, j]
            v[a] = vdes[k, idx, 0] + gains[k] * ex
            v[a + 1] = vdes[k, idx, 1] + gains[k] * ey
            e2 = ex * ex + ey * ey
            if kinds[k] == _EE_POSE:
                ephi = targets[k] - x[2]
                ephi = (ephi + math.pi) % (2.0 * math.pi) - math.pi
                for j in range(n):
                    J[a + 2, j] = 1.0
                v[a + 2] = gains[k] * ephi
                e2 += ephi * ephi
            err[k] = math.sqrt(e2)
    qd0 = obj_b - obj_a * q
    if man_gain != 0.0:
        _, g = TK.manipulability_grad(lengths, q)
        qd0 = qd0 + man_gain * g
    if lim_gain != 0.0:
        qd0 = qd0 - lim_gain * TK.limit_barrier_grad(q, qmin, qmax)
    return RK.resolve(J, v, starts, qd0, method, lam, eps, rcond, sw_cond, sw_lam, diag)


@njit(cache=True)
def _loop(lengths, q0, dt, nsteps, scheme, kinds, jidx, targets, gains, starts, rdes, vdes, method, lam, eps,
          rcond, sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax,
          out_q, out_qd, out_diag, out_err):  # pragma: no cover
    L = kinds.shape[0]
    q = q0.copy()
    dg = np.zeros((L, 6))
    er = np.zeros(L)
    h = dt
    for k in range(nsteps + 1):
        out_q[k] = q
        k1 = _rhs(lengths, q, 2 * k, kinds, jidx, targets, gains, starts, rdes, vdes, method, lam, eps, rcond,
                  sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax, out_diag[k], out_err[k])
        out_qd[k] = k1
        bad = False
        for j in range(q.shape[0]):
            if not (abs(k1[j]) < 1e10):
                bad = True
        if bad:
            return k, 1
        if k == nsteps:
            break
        if scheme == 0:
            q = q + h * k1
        else:
            k2 = _rhs(lengths, q + 0.5 * h * k1, 2 * k + 1, kinds, jidx, targets, gains, starts, rdes, vdes,
                      method, lam, eps, rcond, sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax,
                      dg, er)
            k3 = _rhs(lengths, q + 0.5 * h * k2, 2 * k + 1, kinds, jidx, targets, gains, starts, rdes, vdes,
                      method, lam, eps, rcond, sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax,
                      dg, er)
            k4 = _rhs(lengths, q + h * k3, 2 * k + 2, kinds, jidx, targets, gains, starts, rdes, vdes,
                      method, lam, eps, rcond, sw_cond, sw_lam, obj_a, obj_b, man_gain, lim_gain, qmin, qmax,
                      dg, er)
            q = q + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        for j in range(q.shape[0]):
            if not (abs(q[j]) < 1e10):
                out_q[k + 1] = q
                return k + 1, 0
    return nsteps + 1, -1


def _compilable(tasks: Sequence[Task], objectives: Sequence[Objective]) -> bool:
    return all(type(t) in (EndEffectorTask, JointTask) for t in tasks) and all(
        type(o) in (JointRange, Manipulability, JointLimitDistance) for o in objectives
    )


def _run_compiled(arm, tasks, objectives, resolver, q0, t_grid, dt, scheme):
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
            kinds[k], jidx[k], targets[k] = _JOINT, task.joint, task.target
        else:
            kinds[k] = _EE_POS if task.orientation is None else _EE_POSE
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
    out_q, out_qd = np.zeros((K, n)), np.zeros((K, n))
    out_diag, out_err = np.zeros((K, L, RK.N_DIAG)), np.zeros((K, L))
    done, bad = _loop(np.ascontiguousarray(arm.lengths), q0, dt, nsteps, scheme, kinds, jidx, targets, gains,
                      starts, rdes, vdes, method, lam, eps, rcond, sw_cond, sw_lam, obj_a, obj_b, man_gain,
                      lim_gain, np.ascontiguousarray(arm.q_min), np.ascontiguousarray(arm.q_max),
                      out_q, out_qd, out_diag, out_err)
    return out_q, out_qd, out_diag, out_err, int(done), int(bad)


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


def _run_python(arm, tasks, objectives, resolver, q0, t_grid, dt, integrator, rtol, atol):
    evaluate = _python_rhs(arm, tasks, objectives, resolver)
    K, n, L = t_grid.shape[0], arm.n, len(tasks)
    out_q, out_qd = np.zeros((K, n)), np.zeros((K, n))
    out_diag, out_err = np.zeros((K, L, RK.N_DIAG)), np.zeros((K, L))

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
                return out_q, out_qd, out_diag, out_err, k, 1, message
        if sol.status == 1:  # the state grew beyond HUGE (a terminal event)
            out_q[min(done, K - 1)] = sol.y_events[0][0]
            return out_q, out_qd, out_diag, out_err, min(done, K - 1), 0, message
        if not sol.success:
            return out_q, out_qd, out_diag, out_err, done, 2, f"{integrator} failed: {sol.message}"
        return out_q, out_qd, out_diag, out_err, done, -1, message
    step = rk4_step if integrator == "rk4" else euler_step
    q = q0.copy()
    for k in range(K):
        qd = sample(k, q)
        if not np.all(np.abs(qd) < HUGE):
            return out_q, out_qd, out_diag, out_err, k, 1, message
        if k == K - 1:
            break
        q = step(f, float(t_grid[k]), q, dt)
        if not np.all(np.abs(q) < HUGE):
            out_q[k + 1] = q
            return out_q, out_qd, out_diag, out_err, k + 1, 0, message
    return out_q, out_qd, out_diag, out_err, K, -1, message


# ------------------------------------------------------------------------------------------------
# the public function
# ------------------------------------------------------------------------------------------------
