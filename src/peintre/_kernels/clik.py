"""The compiled closed-loop inverse kinematics (CLIK) loop: built-in tasks and objectives, fixed-step RK4
or explicit Euler (internal; :func:`peintre.simulation.clik.simulate_kinematic` validates).

The loop takes four named bundles: :class:`ClikParams` (what is simulated), the start and grid,
:class:`ClikLogs` (what it writes) and :class:`ClikWork` (its scratch). Each evaluation of ``qd = f(t, q)``
stacks the task rows with the one tip-pose kernel (:func:`~peintre._kernels.objectives.pose_jac_k`, built on
``fk_k``/``jac_k``), adds the objectives' null-space velocity and resolves with the method's resolver kernel
(``resolve_augmented``, ``resolve_priority``, ``resolve_robust`` of :mod:`peintre._kernels.linalg`), the
ones the public resolvers run.

Compile time (the first run in a fresh environment compiles this whole tree): the loop allocates nothing
and is written with explicit index loops; it is built per resolver method and per "with objectives or
not" (:func:`_make_loop`), so a run compiles only the kernels it uses, with no dispatch layer between the
loop and the resolver (each compiled layer re-optimises and re-emits the machine code of all it calls);
its inner functions have no Python wrappers.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .codes import Integrator, ResolveMethod, Status, TaskKind, UnknownKind
from .linalg import (
    AUGMENTED,
    N_DIAG,
    PRIORITY,
    ROBUST,
    resolve_augmented,
    resolve_priority,
    resolve_robust,
    work_shape,
)
from .objectives import limit_barrier_grad_k, manipulability_grad_k, pose_jac_k

__all__ = ["ClikParams", "ClikLogs", "ClikWork", "make_work", "clik_loop", "HUGE"]

#: Joint angles or speeds beyond this magnitude stop the run (SimulationDiverged).
HUGE = 1e10

#: The loop's inner functions are called only from compiled code: numba builds no Python wrapper for them
#: (unboxing the three bundles, ~40 arrays, in each wrapper was a large part of the first run's compile time).
_INNER = {"cache": True, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}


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
    rec: int = 1         #: record every ``rec`` steps (and the last); see :func:`_make_loop`


class ClikLogs(NamedTuple):
    """What the loop writes at each of the Kr recorded samples (``Kr = ceil(nsteps / rec) + 1``)."""

    q: np.ndarray     #: (Kr, N)
    qd: np.ndarray    #: (Kr, N)
    diag: np.ndarray  #: (Kr, L, N_DIAG) resolver diagnostics
    err: np.ndarray   #: (Kr, L) task error norms
    tick: np.ndarray  #: (1,) int64: the step reached, written at every step (a progress bar polls it)


class ClikWork(NamedTuple):
    """The loop's scratch, allocated once by :func:`clik_loop` (the compiled loop allocates nothing)."""

    q: np.ndarray       #: (N,) the state
    qs: np.ndarray      #: (N,) the state of a stage
    slopes: np.ndarray  #: (4, N) the stages' slopes qd (Euler uses the first row)
    x: np.ndarray     #: (3,) the tip pose
    Jee: np.ndarray   #: (3, N) its Jacobian
    J: np.ndarray     #: (m, N) the stacked task Jacobian
    v: np.ndarray     #: (m,) the stacked task velocity
    qd0: np.ndarray   #: (N,) the objectives' null-space velocity
    g: np.ndarray     #: (N,) an objective's gradient
    svd: np.ndarray   #: the resolver's scratch, :func:`~peintre._kernels.linalg.work_shape`
    diag: np.ndarray  #: (L, N_DIAG) the diagnostics of the unlogged stages
    err: np.ndarray   #: (L,) their task errors


def make_work(p: ClikParams, n: int) -> ClikWork:
    """The scratch of one run of the loop (``n`` joints)."""
    L = p.kinds.shape[0]
    m = int(p.starts[L])
    return ClikWork(np.zeros(n), np.zeros(n), np.zeros((4, n)), np.zeros(3), np.zeros((3, n)), np.zeros((m, n)),
                    np.zeros(m), np.zeros(n), np.zeros(n),
                    np.zeros(work_shape(m, n)), np.zeros((L, N_DIAG)), np.zeros(L))


@njit(**_INNER)
def _task_rows(p, q, idx, x, Jee, J, v, err):  # pragma: no cover - compiled
    """The stacked task Jacobian ``J`` (m, N) and velocity ``v`` (m,) at half-tick ``idx``; errors into ``err``."""
    n = q.shape[0]
    pose_jac_k(p.P, q, x, Jee)
    for k in range(p.kinds.shape[0]):
        a = p.starts[k]
        kind = p.kinds[k]
        if kind == TaskKind.JOINT:
            i = p.jidx[k]
            e = p.targets[k] - q[i]
            for j in range(n):
                J[a, j] = 0.0
            J[a, i] = 1.0
            v[a] = p.gains[k] * e
            err[k] = abs(e)
        elif kind == TaskKind.EE_POSITION or kind == TaskKind.EE_POSE:
            ex = p.rdes[k, idx, 0] - x[0]
            ey = p.rdes[k, idx, 1] - x[1]
            for j in range(n):
                J[a, j] = Jee[0, j]
                J[a + 1, j] = Jee[1, j]
            v[a] = p.vdes[k, idx, 0] + p.gains[k] * ex
            v[a + 1] = p.vdes[k, idx, 1] + p.gains[k] * ey
            e2 = ex * ex + ey * ey
            if kind == TaskKind.EE_POSE:
                ephi = p.targets[k] - x[2]
                ephi = (ephi + math.pi) % (2.0 * math.pi) - math.pi
                for j in range(n):
                    J[a + 2, j] = 1.0
                v[a + 2] = p.gains[k] * ephi
                e2 += ephi * ephi
            err[k] = math.sqrt(e2)
        else:
            raise UnknownKind("clik: a task kind is not a TaskKind (EE_POSITION, EE_POSE, JOINT)")


@njit(**_INNER)
def _objectives(p, q, w):  # pragma: no cover - compiled
    """The objectives' null-space velocity ``w.qd0`` at ``q`` (a loop without objectives never compiles this)."""
    n = q.shape[0]
    for i in range(n):
        w.qd0[i] = p.obj_b[i] - p.obj_a[i] * q[i]
    if p.man_gain != 0.0:
        manipulability_grad_k(p.P, q, w.Jee, w.g)
        for i in range(n):
            w.qd0[i] += p.man_gain * w.g[i]
    if p.lim_gain != 0.0:
        limit_barrier_grad_k(q, p.qmin, p.qmax, w.g)
        for i in range(n):
            w.qd0[i] -= p.lim_gain * w.g[i]


@njit(**_INNER)
def _all_below(x, bound):  # pragma: no cover - compiled
    for j in range(x.shape[0]):
        if not (abs(x[j]) < bound):
            return False
    return True


@njit(**_INNER)
def _put(out, k, x):  # pragma: no cover - compiled
    for j in range(x.shape[0]):
        out[k, j] = x[j]


@njit(**_INNER)
def _row(k, rec):  # pragma: no cover - compiled
    """The log row of step ``k``: ``ceil(k / rec)`` (a step between two recorded ones is written ahead into
    the next recorded row, which overwrites it; the last step always has its row)."""
    return (k + rec - 1) // rec


#: RK4's stages: the state ``q + C_s h k_{s-1}`` and the half-tick offset of stage ``s``.
_RK4_C = (0.0, 0.5, 0.5, 1.0)
_RK4_HALF = (0, 1, 1, 2)


def _make_loop(method: int, objectives: bool):  # noqa: ANN202
    """The compiled CLIK loop of one :class:`ResolveMethod`, with or without objectives (constants of the closure).

    numba drops the branches of the other methods (and the objectives' code when there are none) before
    typing, so a run compiles only the kernels it uses (a first run of ``peintre run ik-pinv`` never compiles
    the priority recursions nor the objectives' gradients), and the loop calls the resolver directly: no
    dispatch layer, whose compilation (each compiled layer re-optimises and re-emits the machine code of
    everything it calls) was half of the first run's compile time. numba caches the loops apart (the
    closure's constants are part of the cache key).
    """
    if method not in _KERNEL_NAMES:
        raise UnknownKind(f"clik: {method!r} is not a ResolveMethod ({', '.join(m.name for m in ResolveMethod)})")

    @njit(cache=True, nogil=True)
    def loop(p, q0, dt, nsteps, integ, logs, w):  # pragma: no cover - compiled
        """Integrate ``qd = f(t, q)`` from ``q0`` over ``nsteps`` steps of ``dt``; returns ``(samples, status)``.

        ``integ``: :class:`Integrator` RK4 or EULER. ``status``: :class:`Status` COMPLETED, DIVERGED (``q``
        beyond :data:`HUGE` at sample ``samples - 1``, logged) or VELOCITY_DIVERGED (``qd`` at sample
        ``samples``). ``w``: the :class:`ClikWork` scratch. One evaluation site: stage ``s`` of step ``k``.
        Logs: row :func:`_row` of each step (steps ``0, rec, 2 rec, ...`` and the last; ``logs.tick[0]`` the
        step reached).
        """
        if integ != Integrator.RK4 and integ != Integrator.EULER:
            raise UnknownKind("clik_loop: the integrator is not an Integrator with a compiled CLIK form (RK4, EULER)")
        n = q0.shape[0]
        q, qs, slopes = w.q, w.qs, w.slopes
        for i in range(n):
            q[i] = q0[i]
        stages = 1 if integ == Integrator.EULER else 4
        for k in range(nsteps + 1):
            row = _row(k, p.rec)
            logs.tick[0] = k
            _put(logs.q, row, q)
            for st in range(stages if k < nsteps else 1):
                if st == 0:
                    diag, err = logs.diag[row], logs.err[row]
                    for i in range(n):
                        qs[i] = q[i]
                else:
                    diag, err = w.diag, w.err
                    for i in range(n):
                        qs[i] = q[i] + _RK4_C[st] * dt * slopes[st - 1, i]
                _task_rows(p, qs, 2 * k + _RK4_HALF[st], w.x, w.Jee, w.J, w.v, err)
                if objectives:
                    _objectives(p, qs, w)
                out = slopes[st]
                if method == AUGMENTED:
                    resolve_augmented(w.J, w.v, p.starts, w.qd0, p.lam, p.eps, p.rcond, p.sw_cond, p.sw_lam, diag,
                                      w.svd, out)
                elif method == PRIORITY:
                    resolve_priority(w.J, w.v, p.starts, w.qd0, p.lam, p.eps, p.rcond, p.sw_cond, p.sw_lam, diag,
                                     w.svd, out)
                else:
                    resolve_robust(w.J, w.v, p.starts, w.qd0, p.lam, p.eps, p.rcond, p.sw_cond, p.sw_lam, diag,
                                   w.svd, out)
                if st == 0:
                    _put(logs.qd, row, out)
                    if not _all_below(out, HUGE):
                        return k, Status.VELOCITY_DIVERGED
            if k == nsteps:
                break
            _advance(q, slopes, dt, stages)
            if not _all_below(q, HUGE):
                _put(logs.q, _row(k + 1, p.rec), q)
                return k + 1, Status.DIVERGED
        return nsteps + 1, Status.COMPLETED

    return loop


@njit(**_INNER)
def _advance(q, slopes, h, stages):  # pragma: no cover - compiled
    """``q += h k1`` (Euler) or ``q += h/6 (k1 + 2 k2 + 2 k3 + k4)`` (RK4), the slopes in the rows of ``slopes``."""
    for i in range(q.shape[0]):
        if stages == 1:
            q[i] += h * slopes[0, i]
        else:
            q[i] += (h / 6.0) * ((slopes[0, i] + 2.0 * slopes[1, i] + 2.0 * slopes[2, i]) + slopes[3, i])


_KERNEL_NAMES = {AUGMENTED: "resolve_augmented", PRIORITY: "resolve_priority", ROBUST: "resolve_robust"}
_ENTRIES = {(m, obj): _make_loop(int(m), obj) for m in ResolveMethod for obj in (False, True)}


def clik_loop(p: ClikParams, q0: np.ndarray, dt: float, nsteps: int, integ: int, logs: ClikLogs) -> tuple[int, int]:
    """Run the compiled CLIK loop of ``p.method`` (see :func:`_make_loop`); returns ``(samples, status)``.

    An unknown method raises :class:`UnknownKind` by name.
    """
    objectives = bool(p.obj_a.any() or p.obj_b.any() or p.man_gain != 0.0 or p.lim_gain != 0.0)
    try:
        entry = _ENTRIES[ResolveMethod(p.method), objectives]
    except ValueError:
        raise UnknownKind(f"clik_loop: {p.method!r} is not a ResolveMethod "
                          f"({', '.join(m.name for m in ResolveMethod)})") from None
    return entry(p, q0, dt, nsteps, integ, logs, make_work(p, q0.shape[0]))
