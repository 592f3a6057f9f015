"""Strict hierarchies of equalities and inequalities (hierarchical quadratic programming, HQP).

A level holds equalities ``A x = b`` and/or inequalities ``l <= C x <= u``. Solved lexicographically:
each level minimises the norm of its violation without changing the optimal violations of the levels
above it, and ``x`` is the one of least norm among what remains (Kanoun, Lamiraux and Wieber 2011;
Escande, Mansard and Wieber 2014).

:func:`solve_hierarchy` validates the levels and calls the compiled cascade
(:func:`peintre._kernels.cascade.cascade`), the one definition of the law: every rank and activity
decision is taken relative to each level's own scale, every singular level is finished by an exact solve
on its active set, and each level ends with a :class:`LevelStatus` and, when not solved, the reason.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from enum import Enum

import numpy as np

from .._kernels import strict_hierarchy as KH
from .._kernels.strict_hierarchy import ACTIVE_SET_MAX, ILL_BAND, CascadeStatus, LevelStatus
from ..errors import ConfigError, PeintreError, ShapeError
from .levels import HierarchyResult, Level, level_violation
from .linalg import RCOND

__all__ = ["Level", "HierarchyResult", "HierarchySession", "QPSolver", "QPFailed", "QPInfeasible",
           "solve_hierarchy", "level_violation", "CascadeStatus"]


class QPFailed(PeintreError, RuntimeError):
    """A level of the hierarchy ended FAILED (a QP of the cascade failed): the result is not a solution."""


class QPInfeasible(QPFailed):
    """A QP's hard constraints have no solution."""


class QPSolver(Enum):
    """The solver of the cascade: ``COMPILED``, the compiled cascade (its QPs a Goldfarb-Idnani dual active set).

    The former back ends (``"quadprog"``, ``"daqp"``, ``"proxqp"``: the same cascade transcribed in Python
    over another QP solver) are gone: a second copy of one algorithm agrees with the first on its mistakes.
    quadprog and scipy are the tests' independent references; DAQP's own hierarchical mode is measured in
    ``benchmarks/hqp.py``.
    """

    COMPILED = "compiled"


_REMOVED = ("quadprog", "daqp", "proxqp")


def _as_solver(solver: QPSolver | str) -> QPSolver:
    try:
        return QPSolver(solver)
    except ValueError as exc:
        why = (" (the Python cascade over that QP solver was a second copy of the compiled cascade and was "
               "removed; the compiled cascade is the one definition)") if solver in _REMOVED else ""
        raise ConfigError(f"expected one of {', '.join(q.value for q in QPSolver)}, got {solver!r}{why}",
                          key="solver", value=solver) from exc


def _check_levels(levels: Sequence[Level]) -> int:
    if len(levels) == 0:
        raise ShapeError("levels: expected at least one Level, got none")
    n = None
    for k, lev in enumerate(levels):
        if not isinstance(lev, Level):
            raise ShapeError(f"levels[{k}]: expected a peintre.redundancy.Level, got {lev!r}")
        if n is None:
            n = lev.n
        if lev.n != n:
            raise ShapeError(f"levels[{k}]: expected {n} columns (as levels[0]), got {lev.n}")
    return int(n)


def _pack(levels: list[Level], n: int) -> KH.Packed:
    """The levels as the compiled cascade's :class:`~peintre._kernels.cascade.Packed` arrays (one allocation
    per array: this is on the path of every call)."""
    L = len(levels)
    me = [lev.m_eq for lev in levels]
    mi = [lev.m_ineq for lev in levels]
    ka = np.zeros(L + 1, dtype=np.int64)
    kc = np.zeros(L + 1, dtype=np.int64)
    np.cumsum(me, out=ka[1:])
    np.cumsum(mi, out=kc[1:])
    A, b = np.empty((int(ka[-1]), n)), np.empty(int(ka[-1]))
    C, lo, up = np.empty((int(kc[-1]), n)), np.empty(int(kc[-1])), np.empty(int(kc[-1]))
    has_a, has_c, damping = np.empty(L, dtype=bool), np.empty(L, dtype=bool), np.empty(L)
    for k, lev in enumerate(levels):
        has_a[k], has_c[k], damping[k] = lev.A is not None, lev.C is not None, lev.damping
        if me[k]:
            A[ka[k]:ka[k + 1]], b[ka[k]:ka[k + 1]] = lev.A, lev.b
        if mi[k]:
            C[kc[k]:kc[k + 1]], lo[kc[k]:kc[k + 1]], up[kc[k]:kc[k + 1]] = lev.C, lev.lower, lev.upper
    return KH.Packed(A, b, ka, has_a, C, lo, up, kc, has_c, damping)


def _cascade_out(n: int, L: int, mA: int, mC: int) -> KH.CascadeOut:
    """A fresh :class:`~peintre._kernels.cascade.CascadeOut` (numpy: no compiled call for it)."""
    return KH.CascadeOut(np.empty(n), np.empty((L, n)), np.empty(L), np.empty(mA), np.empty(mC),
                         np.zeros(mC, dtype=np.int64), np.zeros(mC), np.zeros((L, KH.N_INFO)),
                         np.zeros(L, dtype=np.int64), np.zeros((L, mC), dtype=np.int64))


_STATUSES = tuple(LevelStatus)


def _reason(status: LevelStatus, k: int, out: KH.CascadeOut, rcond: float) -> str:
    info = out.info[k]
    if status is LevelStatus.SOLVED:
        return ""
    if status is LevelStatus.INFEASIBLE:
        return f"level {k} cannot be met below the levels above: its least violation is {out.slack[k]:.3g}"
    if status is LevelStatus.ILL_POSED:
        return (f"level {k}: a singular value of J_k Z (sigma_min {info[KH.I_SIGMA_MIN]:.3g}, sigma_max "
                f"{info[KH.I_SIGMA_MAX]:.3g}) lies within {ILL_BAND:g}x of the rank cut-off {rcond:g} x its largest "
                f"row: its rank ({int(info[KH.I_RANK])}) and x are sensitive to the data's rounding")
    if status is LevelStatus.ITERATION_LIMIT:
        return (f"level {k}: the active-set steps reached {ACTIVE_SET_MAX} with no KKT point (cycling on a "
                f"degenerate vertex): x meets the levels above but is not level {k}'s optimum")
    if status is LevelStatus.FAILED:
        return f"level {k}: a QP failed (Cholesky, cycling, or its hard rows infeasible after rounding)"
    return f"level {k} was not solved: a level above failed"


def _result(P: KH.Packed, out: KH.CascadeOut, nqp: int, rcond: float, t0: float) -> HierarchyResult:
    ka, kc = P.ka.tolist(), P.kc.tolist()
    ea = list(zip(ka[:-1], ka[1:], strict=True))  # (start, end) of each level's rows
    ec = list(zip(kc[:-1], kc[1:], strict=True))
    statuses = tuple(_STATUSES[s] for s in out.status.tolist())
    act = out.active
    info = out.info.tolist()
    return HierarchyResult(
        x=out.x, slack_norms=tuple(out.slack.tolist()),
        active=tuple(np.flatnonzero(act[a:b]) for a, b in ec), residuals=tuple(out.res[a:b] for a, b in ea),
        violations=tuple(out.vio[a:b] for a, b in ec), solve_time_s=time.perf_counter() - t0, qp_solves=int(nqp),
        statuses=statuses,
        reasons=tuple("" if s is LevelStatus.SOLVED else _reason(s, k, out, rcond) for k, s in enumerate(statuses)),
        ranks=tuple(int(r[KH.I_RANK]) for r in info), sigma_min=tuple(r[KH.I_SIGMA_MIN] for r in info),
        sigma_max=tuple(r[KH.I_SIGMA_MAX] for r in info), multipliers=tuple(out.mult[a:b] for a, b in ec),
        damping=tuple(r[KH.I_DAMPING] for r in info), warm={"levels": out.saved, "active": out.warm_act})


def _warm_arrays(warm: dict | None, L: int, n: int, mc: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The warm start's per-level points ``(L, N)``, which to use ``(L,)``, and the active sets (L, mC) or None."""
    cen = np.zeros((L, n))
    use = np.zeros(L, dtype=bool)
    if not warm:
        return cen, use, None
    pts = np.asarray(warm.get("levels", np.zeros((0, n))), dtype=float)
    if pts.ndim == 2 and pts.shape[1] == n:
        m = min(L, pts.shape[0])
        cen[:m], use[:m] = pts[:m], True
    act = warm.get("active")
    ok = act is not None and np.shape(act) == (L, mc) and bool(use.all())
    return cen, use, (np.asarray(act, dtype=np.int64) if ok else None)


def solve_hierarchy(levels: Sequence[Level], *, solver: QPSolver | str = QPSolver.COMPILED, rcond: float = RCOND,
                    warm_start: dict | None = None) -> HierarchyResult:
    """Solve a strict hierarchy of equalities and inequalities (lexicographic least squares).

    Parameters
    ----------
    levels : sequence of Level
        Highest priority first (N unknowns each).
    solver : QPSolver or "compiled", optional
        The compiled cascade (the only one).
    rcond : float, optional
        Rank cut-off of ``A_k Z_{k-1}``, relative to the level's largest row. Default 1e-10: singular
        values down to 1e-8 of a level's largest row are kept (and solved exactly).
    warm_start : dict, optional
        ``result.warm`` of a previous solve of a similar hierarchy (e.g. the previous control tick): each
        level first tries the active set it ended with, and its iterations start from its previous point.

    Returns
    -------
    HierarchyResult
        ``x`` (N,), ``slack_norms``, ``statuses`` / ``reasons``, ``active`` and ``multipliers`` per level,
        ``ranks`` and ``sigma_min`` of ``J_k Z_{k-1}``, timings.

    Notes
    -----
    Level k solves ``min ||A_k x - b_k||^2 + ||v_k(x)||^2``, ``v_k = max(0, l_k - C_k x, C_k x - u_k)``,
    over the optimal set of levels 1..k-1; ``x = argmin ||x||`` over the optimal set of all levels.
    With equalities only and full-rank levels this is the task-priority solution. A level scaled by a
    positive factor gives the same ``x`` and its slack scaled by that factor.

    Examples
    --------
    >>> res = solve_hierarchy([Level(C=[[1.0, 0.0, 1.0]], upper=[0.0]),
    ...                        Level(A=[[1.0, 0.0, 0.0], [0.0, 1e-4, 0.0]], b=[1.0, 5e-4])])
    >>> res.x.round(9).tolist(), [s.name for s in res.statuses], [a.tolist() for a in res.active]
    ([1.0, 5.0, -1.0], ['SOLVED', 'SOLVED'], [[0], []])
    """
    t0 = time.perf_counter()
    levels = [levels] if isinstance(levels, Level) else list(levels)
    n = _check_levels(levels)
    _as_solver(solver)
    P = _pack(levels, n)
    L, mc = len(levels), P.C.shape[0]
    out = _cascade_out(n, L, P.A.shape[0], mc)
    cen, use, act = _warm_arrays(warm_start, L, n, mc)
    if act is not None:
        out.warm_act[:] = act
    _, nqp = KH.cascade(P, cen, use, float(rcond), out, act is not None)
    return _result(P, out, nqp, float(rcond), t0)


class HierarchySession:
    """Successive solves of similar hierarchies (one per control tick): warm starts and per-solve times.

    Parameters
    ----------
    solver : QPSolver or str, optional
        Default ``"compiled"``.
    warm_start : bool, optional
        Start each solve from the previous one. Default True.

    Examples
    --------
    >>> s = HierarchySession()
    >>> s.solve([Level(A=[[1.0, 1.0]], b=[2.0])]).x.round(12).tolist(), len(s.solve_times)
    ([1.0, 1.0], 1)
    """

    def __init__(self, solver: QPSolver | str = QPSolver.COMPILED, *, warm_start: bool = True) -> None:
        self.solver = _as_solver(solver)
        self.warm_start = bool(warm_start)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start and the recorded times (a new run)."""
        self._warm: dict | None = None
        self.solve_times: list[float] = []
        self.qp_solves: list[int] = []
        self.slacks: list[tuple[float, ...]] = []
        self.statuses: list[tuple[int, ...]] = []
        self.last: HierarchyResult | None = None

    def solve(self, levels: Sequence[Level]) -> HierarchyResult:
        """:func:`solve_hierarchy` warm-started from the previous solve; its wall time is recorded."""
        res = solve_hierarchy(levels, solver=self.solver, warm_start=self._warm if self.warm_start else None)
        self.solve_times.append(res.solve_time_s)
        self.qp_solves.append(res.qp_solves)
        self.slacks.append(res.slack_norms)
        self.statuses.append(tuple(int(s) for s in res.statuses))
        self._warm, self.last = res.warm, res
        return res

    def record(self, times: np.ndarray, qp_solves: np.ndarray, slacks: np.ndarray, statuses: np.ndarray) -> None:
        """Append the solves of a compiled run (per-solve times in s, QP counts, slack norms (K, L), the
        levels' :class:`LevelStatus` codes (K, L))."""
        self.solve_times.extend(float(t) for t in times)
        self.qp_solves.extend(int(c) for c in qp_solves)
        self.slacks.extend(tuple(float(v) for v in row) for row in slacks)
        self.statuses.extend(tuple(int(v) for v in row) for row in statuses)

    def status_counts(self) -> dict[str, float]:
        """Per level and status, the share of the solves so far: ``level{k}_{status}_fraction`` (k from 1),
        only the statuses that occurred; and ``levels_not_optimal_fraction`` (some level ITERATION_LIMIT or worse)."""
        if not self.statuses:
            return {}
        st = np.asarray(self.statuses, dtype=np.int64)
        out: dict[str, float] = {}
        for k in range(st.shape[1]):
            for s in LevelStatus:
                frac = float(np.mean(st[:, k] == int(s)))
                if frac > 0.0:
                    out[f"level{k + 1}_{s.name.lower()}_fraction"] = frac
        out["levels_not_optimal_fraction"] = float(np.mean(np.any(st >= int(LevelStatus.ITERATION_LIMIT), axis=1)))
        return out

    def timing(self) -> dict[str, float]:
        """Per-solve wall times so far (us): mean, median, p99, max; solves; QPs per solve.

        Keys ``solve_wall_time_{mean,median,p99,max}_us``, ``solves``, ``qp_per_solve_mean``.
        """
        if not self.solve_times:
            return {}
        us = 1e6 * np.asarray(self.solve_times)
        return {"solve_wall_time_mean_us": float(us.mean()), "solve_wall_time_median_us": float(np.median(us)),
                "solve_wall_time_p99_us": float(np.percentile(us, 99)), "solve_wall_time_max_us": float(us.max()),
                "solves": float(us.size), "qp_per_solve_mean": float(np.mean(self.qp_solves))}
