"""The two CLIK engines behind :func:`peintre.simulation.clik.simulate_kinematic` (internal).

The compiled engine integrates the built-in tasks and objectives in one numba loop (fixed-step RK4 or
Euler); the Python engine takes any task or objective and also the adaptive integrators.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from .._kernels import packed
from .._kernels.clik import HUGE, ClikLogs, ClikParams, clik_loop
from .._kernels.codes import Integrator, Status, TaskKind
from .._kernels.linalg import N_DIAG
from ..engine import overridden
from ..errors import ConfigError
from ..redundancy.hqp_resolver import HQPForm, HQPRun, hqp_run_form
from ..redundancy.resolvers import Resolver
from ..tasks.base import Objective, ObjectiveForm, Task, TaskForm
from .integrators import _SCIPY_NAMES, ADAPTIVE, euler_step, rk4_step
from .recording import recorded_rows

__all__ = ["HUGE", "CompiledForms", "kinematic_parts", "compiled_forms", "run_compiled", "run_python"]


# ------------------------------------------------------------------------------------------------
# compiled engine (the loop is peintre._kernels.clik.clik_loop)
# ------------------------------------------------------------------------------------------------
#: The compiled loop's code of each task kind (an unknown kind raises, nothing falls through).
_KIND_CODES = {"ee-position": TaskKind.EE_POSITION, "ee-pose": TaskKind.EE_POSE, "joint": TaskKind.JOINT}


class CompiledForms(NamedTuple):
    """The declared compiled forms of one run's resolver, tasks and objectives."""

    resolver: tuple
    tasks: list[TaskForm]
    objectives: list[ObjectiveForm]


def kinematic_parts(resolver: Resolver, tasks: Sequence[Task],
                    objectives: Sequence[Objective]) -> list[tuple[str, Any]]:
    """The objects of a kinematic run with their roles, for the engine rule (:func:`peintre.engine.decide`)."""
    return ([("resolver", resolver)] + [(f"task {k + 1}", t) for k, t in enumerate(tasks)]
            + [(f"objective {k + 1}", o) for k, o in enumerate(objectives)])


def compiled_forms(arm, tasks: Sequence[Task], objectives: Sequence[Objective], resolver: Resolver,
                   half: np.ndarray) -> tuple[CompiledForms | None, list[str]]:
    """The compiled forms (references on the half-step grid ``half``), or None and why not."""
    reasons: list[str] = []
    rform = resolver.compiled_form(len(tasks))
    if isinstance(rform, HQPForm):  # a strict hierarchy: its own compiled loop (peintre._kernels.strict_hierarchy)
        return hqp_run_form(arm, tasks, objectives, rform, half)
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


def run_compiled(arm, forms: CompiledForms | HQPRun, q0, t_grid, dt, integrator: Integrator, rec: int = 1,
                 tick=None):
    if isinstance(forms, HQPRun):
        return forms.run(arm, q0, t_grid, dt, integrator, rec, tick)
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
    params = ClikParams(packed(arm), kinds, jidx, targets, gains, starts, rdes, vdes, int(method), lam, eps,
                        float(rcond), float(sw_cond), float(sw_lam), obj_a, obj_b, float(man_gain), float(lim_gain),
                        np.ascontiguousarray(arm.q_min, dtype=float), np.ascontiguousarray(arm.q_max, dtype=float),
                        int(rec))
    kr = recorded_rows(K - 1, rec)
    logs = ClikLogs(np.zeros((kr, n)), np.zeros((kr, n)), np.zeros((kr, L, N_DIAG)), np.zeros((kr, L)),
                    np.zeros(1, dtype=np.int64) if tick is None else tick)
    done, status = clik_loop(params, q0, float(dt), nsteps, int(integrator), logs)
    return logs.q, logs.qd, logs.diag, logs.err, int(done), Status(status)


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
        diag = _checked(diag, (L, N_DIAG), f"{rname} (the diagnostics)", "resolver")
        if not errors:
            return qd, diag, None
        errs = np.array([float(np.linalg.norm(task.error(arm, t, q))) for task in tasks])
        return qd, diag, errs

    return evaluate


def run_python(arm, tasks, objectives, resolver, q0, t_grid, dt, integrator, rtol, atol, rec=1, tick=None):
    """The Python engine: rows and ``tick`` (1,) (the step reached) as the compiled loop writes them."""
    evaluate = _python_rhs(arm, tasks, objectives, resolver)
    K, n, L = t_grid.shape[0], arm.n, len(tasks)
    kr = recorded_rows(K - 1, rec)
    out_q, out_qd = np.zeros((kr, n)), np.zeros((kr, n))
    out_diag, out_err = np.zeros((kr, L, N_DIAG)), np.zeros((kr, L))
    tick = np.zeros(1, dtype=np.int64) if tick is None else tick

    def row(k: int) -> int:
        return (k + rec - 1) // rec

    def f(t: float, q: np.ndarray) -> np.ndarray:
        return evaluate(t, q, False)[0]

    def sample(k: int, q: np.ndarray) -> np.ndarray:
        qd, diag, errs = evaluate(float(t_grid[k]), q)
        out_q[row(k)], out_qd[row(k)], out_diag[row(k)], out_err[row(k)] = q, qd, diag, errs
        tick[0] = k
        return qd

    message = ""
    if integrator in ADAPTIVE:
        def huge(t: float, q: np.ndarray) -> float:
            return HUGE - float(np.max(np.abs(q)))

        huge.terminal = True  # type: ignore[attr-defined]
        from scipy.integrate import solve_ivp  # imported when an adaptive run needs it (~0.4 s at import)

        sol = solve_ivp(f, (float(t_grid[0]), float(t_grid[-1])), q0, method=_SCIPY_NAMES[integrator],
                        t_eval=t_grid, rtol=rtol, atol=atol, events=huge)
        done = sol.y.shape[1]
        for k in range(done):
            qd = sample(k, sol.y[:, k].copy())
            if not np.all(np.abs(qd) < HUGE):
                return out_q, out_qd, out_diag, out_err, k, Status.VELOCITY_DIVERGED, message
        if sol.status == 1:  # the state grew beyond HUGE (a terminal event)
            out_q[row(min(done, K - 1))] = sol.y_events[0][0]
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
            out_q[row(k + 1)] = q
            return out_q, out_qd, out_diag, out_err, k + 1, Status.DIVERGED, message
    return out_q, out_qd, out_diag, out_err, K, Status.COMPLETED, message


# ------------------------------------------------------------------------------------------------
# the public function
# ------------------------------------------------------------------------------------------------
