"""The two CLIK engines behind :func:`peintre.simulation.kinematic.simulate_kinematic` (internal).

The compiled engine integrates the built-in tasks and objectives in one numba loop (fixed-step RK4 or
Euler); the Python engine takes any task or objective and also the adaptive integrators.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ..engine import overridden
from ..errors import ConfigError
from ..redundancy import _kernels as RK
from ..redundancy.resolvers import Resolver
from ..tasks import _kernels as TK
from ..tasks.base import Objective, ObjectiveForm, Task, TaskForm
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


#: The compiled loop's code of each task kind (an unknown kind raises, nothing falls through).
_KIND_CODES = {"ee-position": _EE_POS, "ee-pose": _EE_POSE, "joint": _JOINT}


class CompiledForms(NamedTuple):
    """The declared compiled forms of one run's resolver, tasks and objectives."""

    resolver: tuple
    tasks: list[TaskForm]
    objectives: list[ObjectiveForm]


def compiled_forms(arm, tasks: Sequence[Task], objectives: Sequence[Objective], resolver: Resolver,
                   half: np.ndarray) -> tuple[CompiledForms | None, list[str]]:
    """The compiled forms (references on the half-step grid ``half``), or None and why not."""
    reasons: list[str] = []
    rform = resolver.compiled_form(len(tasks))
    if rform is None:
        reasons.append(resolver.engine_reason() or f"{type(resolver).__name__} has no compiled form")
    tforms = []
    for task in tasks:
        form = task.compiled_form(half)
        if form is None:
            reasons.append(task.engine_reason() or f"{type(task).__name__} has no compiled form")
        elif form.kind not in _KIND_CODES:
            raise ConfigError(f"{type(task).__name__}.compiled_form() returned the kind {form.kind!r}; the "
                              f"compiled loop knows {', '.join(_KIND_CODES)}", key="tasks", value=form.kind)
        tforms.append(form)
    oforms = []
    for obj in objectives:
        form = obj.compiled_form(arm.n)
        if form is None:
            reasons.append(obj.engine_reason() or f"{type(obj).__name__} has no compiled form")
        oforms.append(form)
    return (None, reasons) if reasons else (CompiledForms(rform, tforms, oforms), reasons)


def _run_compiled(arm, forms: CompiledForms, q0, t_grid, dt, scheme):
    n = arm.n
    tasks = forms.tasks
    L = len(tasks)
    nsteps = t_grid.shape[0] - 1
    kinds = np.array([_KIND_CODES[t.kind] for t in tasks], dtype=np.int64)
    jidx = np.array([t.joint for t in tasks], dtype=np.int64)
    targets = np.array([t.target for t in tasks], dtype=float)
    gains = np.array([t.gain for t in tasks], dtype=float)
    rdes = np.zeros((L, 2 * nsteps + 1, 2))
    vdes = np.zeros((L, 2 * nsteps + 1, 2))
    for k, task in enumerate(tasks):
        if task.r is not None:
            rdes[k], vdes[k] = task.r, task.rd
    starts = np.concatenate([[0], np.cumsum([1 if t.kind == "joint" else 2 + (t.kind == "ee-pose")
                                             for t in tasks])]).astype(np.int64)
    obj_a, obj_b = np.zeros(n), np.zeros(n)
    man_gain = lim_gain = 0.0
    for obj in forms.objectives:
        obj_a += obj.a
        obj_b += obj.b
        man_gain += obj.manipulability
        lim_gain += obj.limits
    method, lam, eps, rcond, sw_cond, sw_lam = forms.resolver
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
def _checked(value, shape: tuple[int, ...], what: str, key: str) -> np.ndarray:
    """A user method's return value as a float array of ``shape``, or a ConfigError naming the method."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{what} returned {value!r}, not numbers", key=key) from exc
    if a.shape != shape:
        raise ConfigError(f"{what} returned shape {a.shape}, expected {shape}", key=key)
    return a


def _python_rhs(arm, tasks, objectives, resolver):
    # a subclass that redefines resolve() but not velocity() is called through resolve()
    by_resolve = overridden(type(resolver), ("resolve",)) and not overridden(type(resolver), ("velocity",))

    n, L = arm.n, len(tasks)
    rname = f"{type(resolver).__name__}.{'resolve' if by_resolve else 'velocity'}()"

    def evaluate(t: float, q: np.ndarray, errors: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        levels = [task.level(arm, t, q) for task in tasks]
        qd0 = np.zeros(n)
        for obj in objectives:
            qd0 = qd0 + _checked(obj.null_velocity(arm, q), (n,), f"{type(obj).__name__}.null_velocity()", "objectives")
        if by_resolve:
            qd, d = resolver.resolve(levels, qd0=qd0)
            diag = d.as_array(L)
        else:
            qd, diag = resolver.velocity(levels, qd0=qd0)
        qd = _checked(qd, (n,), f"{rname} (the joint velocity)", "resolver")
        diag = _checked(diag, (L, RK.N_DIAG), f"{rname} (the diagnostics)", "resolver")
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
