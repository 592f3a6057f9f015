"""Velocity-level strict hierarchies with inequalities: a resolver for :func:`peintre.simulate_kinematic`.

- :class:`JointLimits`: joint position limits as velocity bounds that slow the approach (a velocity
  damper, ``K (q_min - q) <= qd <= K (q_max - q)``) and joint speed limits ``|qd| <= qd_max``;
- :class:`JointBand`: a joint-range band (the study's q1, q4 in +-10 deg) as a hard inequality, with
  the same damper;
- :class:`HierarchicalQP`: the resolver. Each level of the stack is one of these inequality tasks or
  any task of the existing stack (an equality ``J qd = xd_d + K e``); it solves the strict hierarchy
  with :func:`~peintre.redundancy.hierarchy.solve_hierarchy` at every evaluation, warm-started from
  the previous one, and keeps the per-solve wall times.

With the explicit Euler step ``q+ = q + dt qd`` and ``K dt <= 1`` the damper keeps ``q`` inside its
limits at every sample whenever the limit level is feasible: ``q+ - q_max <= (1 - K dt)(q - q_max) <= 0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from .._kernels import linalg as K
from .._kernels import packed
from .._kernels import strict_hierarchy as KH
from .._kernels.clock import TICK_SECONDS
from .._kernels.codes import Integrator, Status, TaskKind
from ..engine import python_reason
from ..errors import ConfigError
from ..model import PlanarArm
from ..tasks.base import Task
from .hierarchy import HierarchySession, Level, LevelStatus, QPFailed, QPSolver
from .inequalities import TIGHTEN, BoundsForm, InequalityTask, JointBand, JointLimits
from .resolvers import Diagnostics, Resolver

__all__ = ["JointLimits", "JointBand", "HierarchicalQP", "InequalityTask", "TIGHTEN", "BoundsForm", "HQPForm",
           "HQPRun", "hqp_run_form"]

def _as_level(lev: Any, k: int) -> Level:
    if isinstance(lev, Level):
        return lev
    try:
        J, v = lev
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"levels[{k}]: expected a Level or a pair (J, v), got {lev!r}", key="levels") from exc
    if isinstance(J, np.ndarray) and isinstance(v, np.ndarray) and J.ndim == 2 and J.dtype == float \
            and v.shape == (J.shape[0],) and np.all(np.isfinite(J)) and np.all(np.isfinite(v)):
        return Level.trusted(A=J, b=v)
    return Level(A=J, b=v)


class HQPForm(NamedTuple):
    """The compiled form of :class:`HierarchicalQP`: the cut-off, the warm start, the per-level damping, and
    where a compiled run records its slacks, statuses, per-solve times and QP counts (the resolver's session)."""

    rcond: float
    warm: bool
    session: HierarchySession
    damping: float = 0.0


class HQPRun(NamedTuple):
    """One kinematic run of the compiled HQP loop (:func:`hqp_run_form`): its parameters and its sink."""

    params: KH.HQPParams
    session: HierarchySession

    def run(self, arm: PlanarArm, q0: np.ndarray, t_grid: np.ndarray, dt: float, integrator: Integrator,
            rec: int = 1, tick: np.ndarray | None = None) -> tuple:
        """Run :func:`peintre._kernels.strict_hierarchy.hqp_loop`; the outputs of the CLIK engines
        ``(q, qd, diag, err, samples, status)`` with one row per recorded step (every ``rec`` steps and the
        last, as the CLIK loop writes them; ``tick[0]``, if given, the step reached); the session gets the
        slacks and per-solve times of every step."""
        K_, n, L = t_grid.shape[0], arm.n, self.params.eq_of.shape[0]
        logs = KH.HQPLogs(np.zeros((K_, n)), np.zeros((K_, n)), np.zeros((K_, L, K.N_DIAG)), np.zeros((K_, L)),
                          np.zeros((K_, L)), np.zeros(K_, dtype=np.int64), np.zeros(K_, dtype=np.int64),
                          np.zeros((K_, L), dtype=np.int64), np.zeros(1, dtype=np.int64) if tick is None else tick)
        done, status, failed = KH.hqp_loop(self.params, np.ascontiguousarray(q0, dtype=float), float(dt), K_ - 1,
                                           int(integrator), logs)
        kept = min(int(done) + (1 if failed else 0), K_)
        self.session.record(logs.ticks[:kept] * TICK_SECONDS, logs.qps[:kept], logs.slack[:kept], logs.status[:kept])
        if failed:
            at = float(t_grid[min(int(done), K_ - 1)])
            which = [k for k in range(L) if logs.status[min(int(done), K_ - 1), k] == int(LevelStatus.FAILED)]
            raise QPFailed(f"compiled HQP loop: level {which} of the cascade FAILED at t = {at:g} s")
        # row r holds step min(r rec, the last step written), as the CLIK loop's rows do
        n_rows = -(-(K_ - 1) // rec) + 1  # ceil(steps / rec) + 1
        rows = np.minimum(np.arange(n_rows) * rec, min(int(done), K_ - 1))
        return logs.q[rows], logs.qd[rows], logs.diag[rows], logs.err[rows], int(done), Status(status)


#: The CLIK loop's code of each equality task kind.
_TASK_KINDS = {"ee-position": TaskKind.EE_POSITION, "ee-pose": TaskKind.EE_POSE, "joint": TaskKind.JOINT}


def _level_kind(task: Task, half: np.ndarray) -> tuple[Any, str | None]:
    """A task's compiled form for the HQP loop: a BoundsForm, a TaskForm, or None and why."""
    if isinstance(task, InequalityTask):
        form = task.bounds_form()
        return (None, task.bounds_reason() or f"{type(task).__name__} declares no compiled form") if form is None \
            else (form, None)
    form = task.compiled_form(half)
    if form is None:
        return None, task.engine_reason() or f"{type(task).__name__} has no compiled form"
    if form.kind not in _TASK_KINDS:
        return None, f"the compiled HQP loop does not know the task kind {form.kind!r}"
    return form, None


def hqp_run_form(arm: PlanarArm, tasks: Sequence[Task], objectives: Sequence[Any], form: HQPForm,
                 half: np.ndarray) -> tuple[HQPRun | None, list[str]]:
    """The compiled HQP loop's parameters for one kinematic run (references on the half-step grid
    ``half``, s), or None and the reasons it cannot run (then :func:`peintre.simulate_kinematic` runs Python).

    Examples
    --------
    >>> from peintre import Circle, PlanarArm
    >>> from peintre.tasks import EndEffectorTask
    >>> arm, hqp = PlanarArm.default(), HierarchicalQP()
    >>> tasks = [JointLimits.from_arm(arm), EndEffectorTask(Circle(), gain=10.0)]
    >>> run, why = hqp_run_form(arm, tasks, [], hqp.compiled_form(2), np.linspace(0.0, 1.0, 3))
    >>> run.params.ka.tolist(), run.params.kc.tolist(), why
    ([0, 0, 2], [0, 4, 4], [])
    >>> hqp_run_form(arm, tasks, [object()], hqp.compiled_form(2), np.zeros(1))[1]
    ["HierarchicalQP's compiled loop takes no null-space objectives"]
    """
    reasons = ["HierarchicalQP's compiled loop takes no null-space objectives"] if len(objectives) else []
    forms = []
    for task in tasks:
        f, why = _level_kind(task, half)
        forms.append(f)
        if why:
            reasons.append(why)
    if reasons:
        return None, reasons
    eq = [f for f in forms if not isinstance(f, BoundsForm)]
    bounds = [f for f in forms if isinstance(f, BoundsForm)]
    E, H = len(eq), half.shape[0]
    rdes, vdes = np.zeros((E, H, 2)), np.zeros((E, H, 2))
    for e, f in enumerate(eq):
        if f.r is not None:
            rdes[e], vdes[e] = f.r, f.rd
    rows = {"ee-position": 2, "ee-pose": 3, "joint": 1}
    starts = np.concatenate([[0], np.cumsum([rows[f.kind] for f in eq])]).astype(np.int64)
    eq_rows = KH.EqRows(packed(arm), np.array([_TASK_KINDS[f.kind] for f in eq], dtype=np.int64),
                        np.array([f.joint for f in eq], dtype=np.int64), np.array([f.target for f in eq], float),
                        np.array([f.gain for f in eq], float), starts, rdes, vdes)
    is_eq = [not isinstance(f, BoundsForm) for f in forms]
    eq_of = np.where(is_eq, np.cumsum(is_eq) - 1, -1).astype(np.int64)
    ka = np.concatenate([[0], np.cumsum([rows[f.kind] if e else 0 for f, e in zip(forms, is_eq, strict=True)])])
    kc = np.concatenate([[0], np.cumsum([0 if e else f.joints.shape[0] for f, e in zip(forms, is_eq, strict=True)])])
    gains = np.array([0.0 if e else f.gain for f, e in zip(forms, is_eq, strict=True)])

    def cat(key: str, dtype: type = float) -> np.ndarray:
        return np.concatenate([np.asarray(getattr(f, key), dtype) for f in bounds]) if bounds else np.zeros(0, dtype)

    params = KH.HQPParams(eq_rows, eq_of, ka.astype(np.int64), kc.astype(np.int64), gains, cat("joints", np.int64),
                          cat("lower"), cat("upper"), cat("speed"), cat("error_lower"), cat("error_upper"),
                          np.where(is_eq, float(form.damping), 0.0), float(form.rcond), bool(form.warm))
    return HQPRun(params, form.session), []


class HierarchicalQP(Resolver):
    """Strict hierarchy with inequalities at any level (HQP), solved by a cascade of QPs.

    Parameters
    ----------
    solver : QPSolver or str, optional
        ``"compiled"`` (the only one): :func:`peintre.simulate_kinematic` runs the whole tick compiled
        (task rows, Jacobians, velocity-damper bounds, cascade) when every task has a compiled form.
    warm_start : bool, optional
        Start each solve from the previous one (the previous control tick): its points and active sets.
        Default True.
    damping : float, optional
        Damping of every equality level (the damped variant of :class:`Level`; task units). Default 0.

    Notes
    -----
    Level k minimises ``||J_k qd - v_k||^2`` (equalities) or the violation of ``l_k <= C_k qd <= u_k``
    (inequalities) over the optimal set of the levels above; ``qd`` is the least-norm optimum. A
    null-space velocity ``qd0`` (objectives) becomes the lowest level ``qd = qd0``.

    The compiled form (:class:`HQPForm`) is declared for ``solver="compiled"``; a subclass that overrides
    ``velocity`` or ``resolve`` without declaring its own runs in the Python loop (:mod:`peintre.engine`).

    Examples
    --------
    >>> hqp = HierarchicalQP()
    >>> qd, d = hqp.resolve([Level(C=[[1.0, 0.0]], upper=[1.0]), ([[1.0, 1.0]], [4.0])])
    >>> qd.round(9).tolist(), d.residuals
    ([1.0, 3.0], (0.0, 0.0))
    """

    name = "hqp"

    def __init__(self, *, solver: QPSolver | str = QPSolver.COMPILED, warm_start: bool = True,
                 damping: float = 0.0):
        super().__init__()
        self.session = HierarchySession(solver, warm_start=warm_start)
        self.damping = Level(A=[[1.0]], b=[0.0], damping=damping).damping  # validated as a Level's
        self._last: tuple[list[bytes], np.ndarray, np.ndarray] | None = None

    @property
    def solver(self) -> QPSolver:
        """The cascade's QP solver."""
        return self.session.solver

    def reset(self) -> None:
        """Forget the warm start and the recorded solve times (a new run)."""
        self.session.reset()
        self._last = None

    def timing(self) -> dict[str, float]:
        """Per-solve wall times of the run so far (see :meth:`HierarchySession.timing`)."""
        return self.session.timing()

    def kernel_params(self, n_levels: int) -> tuple[int, np.ndarray, np.ndarray, float, float, float]:
        raise ConfigError("the hqp resolver runs its own compiled loop (HQPForm), not the CLIK resolver kernels",
                          key="engine", value="compiled")

    def compiled_form(self, n_levels: int) -> HQPForm | None:
        """The compiled HQP loop's form for ``solver="compiled"``, else None (a Python cascade)."""
        del n_levels
        if self.engine_reason():
            return None
        return HQPForm(float(self.rcond), self.session.warm_start, self.session, self.damping)

    def engine_reason(self) -> str:
        """Why this resolver runs in Python ("" when it has its compiled form)."""
        return python_reason(self, self.MATHS) or ""

    def _key(self, levels: list[Level], qd0: np.ndarray | None) -> list[bytes]:
        parts = []
        for lev in levels:
            for a in (lev.A, lev.b, lev.C, lev.lower, lev.upper):
                parts.append(b"" if a is None else a.tobytes())
        parts.append(b"" if qd0 is None else qd0.tobytes())
        return parts

    def velocity(self, levels: Sequence[Any], *, qd0: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Joint velocity and the raw diagnostics (L, 6) for a stack of levels (see :meth:`resolve`).

        Parameters
        ----------
        levels : sequence of Level or (J, v)
            Highest priority first.
        qd0 : array_like, shape (N,), optional
            Lowest level ``qd = qd0`` when given and non-zero.

        Returns
        -------
        qd : ndarray, shape (N,)
        diag : ndarray, shape (L, 6)
            Per level: slack norm, smallest singular value of ``J_k Z_{k-1}`` (the level in the null space
            of the levels above; inf for inequality levels), its rank, the damping, ``sigma_max / sigma_min``, 0.
        """
        levs = [_as_level(lev, k) for k, lev in enumerate([levels] if isinstance(levels, Level) else levels)]
        n = levs[0].n
        z = None if qd0 is None else np.asarray(qd0, dtype=float).reshape(-1)
        if z is not None and not np.any(z):
            z = None
        key = self._key(levs, z)
        if self._last is not None and self._last[0] == key:
            return self._last[1].copy(), self._last[2].copy()
        if self.damping:
            levs = [lev if lev.A is None else lev.damped(self.damping) for lev in levs]
        stack = levs + ([Level(A=np.eye(n), b=z)] if z is not None else [])
        res = self.session.solve(stack)
        if any(s >= LevelStatus.FAILED for s in res.statuses):
            raise QPFailed("HierarchicalQP: " + "; ".join(r for r in res.reasons if r))
        diag = np.zeros((len(levs), K.N_DIAG))
        for k in range(len(levs)):
            smin, smax = res.sigma_min[k], res.sigma_max[k]
            cond = 1.0 if smin == np.inf else (smax / smin if smin > 0 else (np.inf if smax > 0 else np.nan))
            diag[k] = (res.slack_norms[k], smin, res.ranks[k], res.damping[k], cond, 0.0)
        self._last = (key, res.x.copy(), diag.copy())
        return res.x.copy(), diag

    def resolve(self, levels: Sequence[Any], *, qd0: Any = None) -> tuple[np.ndarray, Diagnostics]:
        qd, diag = self.velocity(levels, qd0=qd0)
        return qd, Diagnostics(
            method=self.name,
            residuals=tuple(float(x) for x in diag[:, K.D_RESIDUAL]),
            sigma_min=tuple(float(x) for x in diag[:, K.D_SIGMA]),
            rank=tuple(int(x) for x in diag[:, K.D_RANK]),
            damping=tuple(0.0 for _ in range(diag.shape[0])),
            cond=tuple(float(x) for x in diag[:, K.D_COND]),
        )

    def describe(self) -> dict[str, Any]:
        return {"method": self.name, "solver": self.solver.value, "warm_start": self.session.warm_start}

    def __repr__(self) -> str:
        return f"HierarchicalQP(solver={self.solver.value!r}, warm_start={self.session.warm_start})"
