"""The compiled closed-loop inverse kinematics (CLIK) loop: built-in tasks and objectives, fixed-step RK4
or explicit Euler (internal; :func:`peintre.simulation.kinematic.simulate_kinematic` validates).

The loop takes three named bundles: :class:`ClikParams` (what is simulated), the start and grid, and
:class:`ClikLogs` (what it writes). Each evaluation of ``qd = f(t, q)`` stacks the task rows with the one
tip-pose kernel (:func:`~peintre._kernels.objectives.pose_jac_k`, built on ``fk_k``/``jac_k``), adds the
objectives' null-space velocity and resolves with the one resolver kernel
(:func:`~peintre._kernels.linalg.resolve`) that the public resolvers run.

Compile time: the loop and its right-hand side are written with explicit index loops into buffers
allocated once (no array expressions, no slicing copies), which keeps numba's compilation of the first
run of ``peintre run ik-pinv`` in a fresh environment to a few seconds.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import literally, njit, types
from numba.extending import overload

from .codes import Integrator, ResolveMethod, Status, TaskKind, UnknownKind
from .linalg import AUGMENTED, N_DIAG, PRIORITY, ROBUST, resolve_augmented, resolve_priority, resolve_robust
from .objectives import limit_barrier_grad_k, manipulability_grad_k, pose_jac_k

__all__ = ["ClikParams", "ClikLogs", "clik_loop", "HUGE"]

#: Joint angles or speeds beyond this magnitude stop the run (SimulationDiverged).
HUGE = 1e10

_EE_POS = int(TaskKind.EE_POSITION)
_EE_POSE = int(TaskKind.EE_POSE)
_JOINT = int(TaskKind.JOINT)
_RK4 = int(Integrator.RK4)
_EULER = int(Integrator.EULER)
_COMPLETED = int(Status.COMPLETED)
_DIVERGED = int(Status.DIVERGED)
_VEL_DIVERGED = int(Status.VELOCITY_DIVERGED)


class ClikParams(NamedTuple):
    """What the compiled CLIK loop simulates (L tasks, m stacked rows, N joints, H half-ticks)."""

    P: np.ndarray        #: packed arm (see :mod:`peintre._kernels`)
    kinds: np.ndarray    #: (L,) int64, :class:`TaskKind`
    jidx: np.ndarray     #: (L,) int64, the joint of a joint task
    targets: np.ndarray  #: (L,) the joint target (rad) or the tip orientation (rad)
    gains: np.ndarray    #: (L,) task gains K (1/s)
    starts: np.ndarray   #: (L + 1,) int64 row offsets of the levels
    rdes: np.ndarray     #: (L, H, 2) desired tip position on the half-tick grid (m)
    vdes: np.ndarray     #: (L, H, 2) desired tip velocity (m/s)
    method: int          #: :class:`~peintre._kernels.codes.ResolveMethod`
    lam: np.ndarray      #: (L,) damping per level
    eps: np.ndarray      #: (L,) variable-damping threshold per level
    rcond: float
    sw_cond: float
    sw_lam: float
    obj_a: np.ndarray    #: (N,) joint-range objective: ``qd0 = obj_b - obj_a q``
    obj_b: np.ndarray    #: (N,)
    man_gain: float      #: manipulability objective gain
    lim_gain: float      #: joint-limit-distance objective gain
    qmin: np.ndarray     #: (N,) joint limits (rad)
    qmax: np.ndarray     #: (N,)
    rec: int = 1         #: record every ``rec`` steps (and the last); see :func:`_clik_loop`


class ClikLogs(NamedTuple):
    """What the loop writes at each of the Kr recorded samples (``Kr = ceil(nsteps / rec) + 1``)."""

    q: np.ndarray     #: (Kr, N)
    qd: np.ndarray    #: (Kr, N)
    diag: np.ndarray  #: (Kr, L, N_DIAG) resolver diagnostics
    err: np.ndarray   #: (Kr, L) task error norms
    tick: np.ndarray  #: (1,) int64: the step reached, written at every step (a progress bar polls it)


def _resolve_by(method, J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag):  # noqa: ANN001, ANN202
    """Compiled only: the resolver kernel of the literal ``method`` (see the overload below)."""
    raise NotImplementedError("compiled only")


@overload(_resolve_by)
def _resolve_by_typed(method, J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag):  # noqa: ANN001, ANN202
    """Pick the kernel at compile time; an unknown method raises :class:`UnknownKind` while compiling."""
    if not isinstance(method, types.IntegerLiteral):
        return None
    if method.literal_value == AUGMENTED:
        return lambda method, J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag: resolve_augmented(
            J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag)
    if method.literal_value == PRIORITY:
        return lambda method, J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag: resolve_priority(
            J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag)
    if method.literal_value == ROBUST:
        return lambda method, J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag: resolve_robust(
            J, v, starts, qd0, lam, eps, rcond, sw_cond, sw_lam, diag)
    raise UnknownKind(f"clik: {method.literal_value} is not a ResolveMethod (AUGMENTED, PRIORITY, ROBUST)")


@njit(cache=True)
def _task_rows(p, q, idx, x, Jee, J, v, err):  # pragma: no cover - compiled
    """The stacked task Jacobian ``J`` (m, N) and velocity ``v`` (m,) at half-tick ``idx``; errors into ``err``."""
    n = q.shape[0]
    pose_jac_k(p.P, q, x, Jee)
    for k in range(p.kinds.shape[0]):
        a = p.starts[k]
        kind = p.kinds[k]
        if kind == _JOINT:
            i = p.jidx[k]
            e = p.targets[k] - q[i]
            for j in range(n):
                J[a, j] = 0.0
            J[a, i] = 1.0
            v[a] = p.gains[k] * e
            err[k] = abs(e)
        elif kind == _EE_POS or kind == _EE_POSE:
            ex = p.rdes[k, idx, 0] - x[0]
            ey = p.rdes[k, idx, 1] - x[1]
            for j in range(n):
                J[a, j] = Jee[0, j]
                J[a + 1, j] = Jee[1, j]
            v[a] = p.vdes[k, idx, 0] + p.gains[k] * ex
            v[a + 1] = p.vdes[k, idx, 1] + p.gains[k] * ey
            e2 = ex * ex + ey * ey
            if kind == _EE_POSE:
                ephi = p.targets[k] - x[2]
                ephi = (ephi + math.pi) % (2.0 * math.pi) - math.pi
                for j in range(n):
                    J[a + 2, j] = 1.0
                v[a + 2] = p.gains[k] * ephi
                e2 += ephi * ephi
            err[k] = math.sqrt(e2)
        else:
            raise UnknownKind("clik: a task kind is not a TaskKind (EE_POSITION, EE_POSE, JOINT)")


@njit(cache=True)
def _rhs(p, q, idx, x, Jee, J, v, qd0, g, diag, err, method):  # pragma: no cover - compiled
    """``qd = f(t_idx, q)``: the task rows, the objectives' ``qd0`` and the resolver; ``diag``, ``err`` written."""
    n = q.shape[0]
    _task_rows(p, q, idx, x, Jee, J, v, err)
    for i in range(n):
        qd0[i] = p.obj_b[i] - p.obj_a[i] * q[i]
    if p.man_gain != 0.0:
        manipulability_grad_k(p.P, q, Jee, g)
        for i in range(n):
            qd0[i] += p.man_gain * g[i]
    if p.lim_gain != 0.0:
        limit_barrier_grad_k(q, p.qmin, p.qmax, g)
        for i in range(n):
            qd0[i] -= p.lim_gain * g[i]
    return _resolve_by(literally(method), J, v, p.starts, qd0, p.lam, p.eps, p.rcond, p.sw_cond, p.sw_lam, diag)


@njit(cache=True)
def _all_below(x, bound):  # pragma: no cover - compiled
    for j in range(x.shape[0]):
        if not (abs(x[j]) < bound):
            return False
    return True


@njit(cache=True)
def _put(out, k, x):  # pragma: no cover - compiled
    for j in range(x.shape[0]):
        out[k, j] = x[j]


@njit(cache=True)
def _row(k, rec):  # pragma: no cover - compiled
    """The log row of step ``k``: ``ceil(k / rec)`` (a step between two recorded ones is written ahead into
    the next recorded row, which overwrites it; the last step always has its row)."""
    return (k + rec - 1) // rec


@njit(cache=True)
def _clik_loop(p, q0, dt, nsteps, integ, logs, method):  # pragma: no cover - compiled
    """Integrate ``qd = f(t, q)`` from ``q0`` over ``nsteps`` steps of ``dt``; returns ``(samples, status)``.

    ``integ``: :class:`Integrator` RK4 or EULER. ``status``: :class:`Status` COMPLETED, DIVERGED (``q``
    beyond :data:`HUGE` at sample ``samples - 1``, logged) or VELOCITY_DIVERGED (``qd`` at sample ``samples``).
    ``method``: the :class:`ResolveMethod`, a compile-time constant (see :func:`_resolve_by`). Logs: row
    :func:`_row` of each step (steps ``0, rec, 2 rec, ...`` and the last; ``logs.tick[0]`` the step reached).
    """
    if integ != _RK4 and integ != _EULER:
        raise UnknownKind("clik_loop: the integrator is not an Integrator with a compiled CLIK form (RK4, EULER)")
    n = q0.shape[0]
    L = p.kinds.shape[0]
    m = p.starts[L]
    q = q0.copy()
    qs = np.empty(n)
    acc = np.empty(n)
    x = np.empty(3)
    Jee = np.empty((3, n))
    J = np.zeros((m, n))
    v = np.empty(m)
    qd0 = np.empty(n)
    g = np.empty(n)
    dg = np.zeros((L, N_DIAG))
    er = np.zeros(L)
    h = dt
    for k in range(nsteps + 1):
        row = _row(k, p.rec)
        logs.tick[0] = k
        _put(logs.q, row, q)
        k1 = _rhs(p, q, 2 * k, x, Jee, J, v, qd0, g, logs.diag[row], logs.err[row], literally(method))
        _put(logs.qd, row, k1)
        if not _all_below(k1, HUGE):
            return k, _VEL_DIVERGED
        if k == nsteps:
            break
        if integ == _EULER:
            for i in range(n):
                q[i] += h * k1[i]
        else:
            for i in range(n):
                qs[i] = q[i] + 0.5 * h * k1[i]
            k2 = _rhs(p, qs, 2 * k + 1, x, Jee, J, v, qd0, g, dg, er, method)
            for i in range(n):
                qs[i] = q[i] + 0.5 * h * k2[i]
                acc[i] = k1[i] + 2.0 * k2[i]
            k3 = _rhs(p, qs, 2 * k + 1, x, Jee, J, v, qd0, g, dg, er, method)
            for i in range(n):
                qs[i] = q[i] + h * k3[i]
                acc[i] += 2.0 * k3[i]
            k4 = _rhs(p, qs, 2 * k + 2, x, Jee, J, v, qd0, g, dg, er, method)
            for i in range(n):
                q[i] += (h / 6.0) * (acc[i] + k4[i])
        if not _all_below(q, HUGE):
            _put(logs.q, _row(k + 1, p.rec), q)
            return k + 1, _DIVERGED
    return nsteps + 1, _COMPLETED


# One entry per resolver method: the method is a compile-time constant of the generic loop (numba's
# ``literally``), so a run compiles only the method it uses (a first run of ``peintre run ik-pinv`` never
# compiles the priority recursions: ~30 % of its compile time), and each entry is cached on disk.
@njit(cache=True, nogil=True)
def _clik_augmented(p, q0, dt, nsteps, integ, logs):  # pragma: no cover - compiled
    return _clik_loop(p, q0, dt, nsteps, integ, logs, AUGMENTED)


@njit(cache=True, nogil=True)
def _clik_priority(p, q0, dt, nsteps, integ, logs):  # pragma: no cover - compiled
    return _clik_loop(p, q0, dt, nsteps, integ, logs, PRIORITY)


@njit(cache=True, nogil=True)
def _clik_robust(p, q0, dt, nsteps, integ, logs):  # pragma: no cover - compiled
    return _clik_loop(p, q0, dt, nsteps, integ, logs, ROBUST)


_ENTRIES = {ResolveMethod.AUGMENTED: _clik_augmented, ResolveMethod.PRIORITY: _clik_priority,
            ResolveMethod.ROBUST: _clik_robust}


def clik_loop(p: ClikParams, q0: np.ndarray, dt: float, nsteps: int, integ: int, logs: ClikLogs) -> tuple[int, int]:
    """The compiled CLIK loop of ``p.method`` (see :func:`_clik_loop`); an unknown method raises
    :class:`UnknownKind` by name."""
    try:
        entry = _ENTRIES[ResolveMethod(p.method)]
    except ValueError:
        raise UnknownKind(f"clik_loop: {p.method!r} is not a ResolveMethod "
                          f"({', '.join(m.name for m in ResolveMethod)})") from None
    return entry(p, q0, dt, nsteps, integ, logs)
