"""Strict hierarchies of equalities and inequalities (hierarchical quadratic programming, HQP).

A level holds equalities ``A x = b`` and/or inequalities ``l <= C x <= u``. Solved lexicographically:
each level minimises the norm of its violation without changing the optimal violations of the levels
above it, and ``x`` is the one of least norm among what remains (Kanoun, Lamiraux and Wieber 2011;
Escande, Mansard and Wieber 2014).

The cascade (:func:`solve_hierarchy`) solves one convex QP per level with a real QP solver (quadprog by
default) and makes the solution set of each level exact before going down:

- the violation vector ``v_k`` of a level's optimum is unique (``||v||^2`` is strictly convex in ``v``
  and each ``v_i(x)`` is convex in ``x``), so the solution set of level k is ``{x : v_k(x) <= v_k*}``:
  the level's inequalities become hard with their bounds relaxed by ``v_k*``;
- the residual ``A_k x - b_k`` is unique too: the equalities are eliminated exactly, ``x = x_p + Z y``
  with ``Z`` an orthonormal basis of what remains (an SVD with a relative rank cut-off);
- the level's QP in ``(y, w)``, ``min 1/2 ||A_k Z y - r||^2 + 1/2 ||w||^2`` subject to the hard rows and
  ``l_k <= C_k Z y - w <= u_k``, has a singular Hessian in ``y``; it is solved exactly by proximal-point
  iterations (``+ mu/2 ||y - y_j||^2``, each a positive-definite QP) started from the warm start;
- finally ``min 1/2 ||x||^2`` over the remaining set (a positive-definite QP).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from enum import Enum

import numpy as np

from .._kernels import hqp as KH
from .._kernels.hqp import ACTIVE_TOL, PROX_MAX, PROX_MU, PROX_TOL, RELAX_TOL, CascadeStatus
from ..errors import ConfigError, PeintreError, ShapeError
from .levels import HierarchyResult, Level, level_violation
from .linalg import RCOND

__all__ = ["Level", "HierarchyResult", "HierarchySession", "QPSolver", "QPFailed", "QPInfeasible", "solve_hierarchy",
           "level_violation"]

#: Largest finite bound passed to the solvers (DAQP treats |bound| >= 1e30 as absent).
BIG = 1e30


class QPFailed(PeintreError, RuntimeError):
    """A QP solver reported a failure on a level of the hierarchy."""


class QPInfeasible(QPFailed):
    """A QP's hard constraints have no solution (the cascade then minimises the level's violation)."""


class QPSolver(Enum):
    """The QP solver of the cascade.

    ``COMPILED`` (default): the whole cascade in one compiled kernel, its QPs solved by a
    Goldfarb-Idnani dual active set (:mod:`peintre._kernels.hqp`); ``QUADPROG``: the same cascade in
    Python over quadprog (the independent reference); ``DAQP``, ``PROXQP``: over DAQP or ProxQP
    (see benchmarks/hqp.py for the measurements that chose the default).
    """

    COMPILED = "compiled"
    DAQP = "daqp"
    QUADPROG = "quadprog"
    PROXQP = "proxqp"



# -- the QP back ends: min 1/2 z'Hz + f'z  s.t.  lo <= G z <= up ----------------------------------
def _qp_daqp(H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, up: np.ndarray) -> np.ndarray:
    import daqp

    sense = np.zeros(G.shape[0], dtype=np.int32)
    x, _, flag, _ = daqp.solve(H, f, np.ascontiguousarray(G), np.minimum(up, BIG), np.maximum(lo, -BIG), sense,
                               primal_tol=1e-10, eps_prox=0.0)
    if flag == -1:
        raise QPInfeasible("DAQP: the constraints are infeasible")
    if flag < 1:
        raise QPFailed(f"DAQP failed on a level of the hierarchy (exit flag {flag})")
    return np.asarray(x, dtype=float)


def _qp_quadprog(H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, up: np.ndarray) -> np.ndarray:
    import quadprog

    fin_lo, fin_up = np.isfinite(lo), np.isfinite(up)
    Cq = np.vstack([G[fin_lo], -G[fin_up]]).T
    bq = np.concatenate([lo[fin_lo], -up[fin_up]])
    if Cq.shape[1] == 0:
        return np.linalg.solve(H, -f)
    try:
        x = quadprog.solve_qp(H, -f, np.ascontiguousarray(Cq), bq, 0)[0]
    except ValueError as exc:
        if "inconsistent" in str(exc):
            raise QPInfeasible(f"quadprog: {exc}") from exc
        raise QPFailed(f"quadprog failed on a level of the hierarchy: {exc}") from exc
    return np.asarray(x, dtype=float)


def _qp_proxqp(H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, up: np.ndarray) -> np.ndarray:
    from proxsuite import proxqp

    n = H.shape[0]
    qp = proxqp.dense.QP(n, 0, G.shape[0])
    qp.settings.eps_abs = 1e-11
    qp.settings.eps_rel = 0.0
    qp.init(H, f, None, None, G, np.maximum(lo, -BIG), np.minimum(up, BIG))
    qp.solve()
    if qp.results.info.status == proxqp.PROXQP_PRIMAL_INFEASIBLE:
        raise QPInfeasible("ProxQP: the constraints are infeasible")
    if qp.results.info.status != proxqp.PROXQP_SOLVED:
        raise QPFailed(f"ProxQP failed on a level of the hierarchy ({qp.results.info.status})")
    return np.asarray(qp.results.x, dtype=float)


_BACKENDS = {QPSolver.DAQP: _qp_daqp, QPSolver.QUADPROG: _qp_quadprog, QPSolver.PROXQP: _qp_proxqp}


# -- the cascade ---------------------------------------------------------------------------------
def _check_levels(levels: Sequence[Level]) -> int:
    if isinstance(levels, Level):
        levels = [levels]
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


class _Cascade:
    """The state carried down the hierarchy: ``x = xp + Z y`` and the hard (relaxed) inequality rows."""

    def __init__(self, n: int, solver: QPSolver, rcond: float) -> None:
        self.xp = np.zeros(n)
        self.Z = np.eye(n)
        self.G = np.zeros((0, n))
        self.lo = np.zeros(0)
        self.up = np.zeros(0)
        self._backend = _BACKENDS[solver]
        self.rcond = rcond
        self.solves = 0

    def qp(self, H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, up: np.ndarray) -> np.ndarray:
        """The back end on rows scaled to unit norm (the same feasible set, better numerics)."""
        s = np.linalg.norm(G, axis=1)
        s = np.where(s > 0, s, 1.0)
        return self._backend(H, f, G / s[:, None], lo / s, up / s)

    def _reduced_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        Gz = self.G @ self.Z
        shift = self.G @ self.xp
        return Gz, self.lo - shift, self.up - shift

    def level(self, lev: Level, center: np.ndarray | None) -> None:
        p = self.Z.shape[1]
        if p == 0:
            return
        Ar = lev.A @ self.Z if lev.A is not None else np.zeros((0, p))
        rr = lev.b - lev.A @ self.xp if lev.A is not None else np.zeros(0)
        Gz, glo, gup = self._reduced_rows()
        yc = np.zeros(p) if center is None else self.Z.T @ (center - self.xp)
        if lev.C is None and Gz.shape[0] == 0:
            y = np.linalg.lstsq(Ar, rr, rcond=None)[0] if Ar.shape[0] else np.zeros(p)
            w = np.zeros(0)
        elif lev.A is None and (feasible := self._project(lev, Gz, glo, gup, yc)) is not None:
            y, w = feasible, np.zeros(lev.m_ineq)
        elif lev.C is None and (free := self._free_lstsq(Ar, rr, Gz, glo, gup, yc)) is not None:
            y, w = free, np.zeros(0)
        else:
            y, w = self._level_qp(lev, Ar, rr, Gz, glo, gup, yc)
        self.xp = self.xp + self.Z @ y
        if lev.C is not None:
            self.G = np.vstack([self.G, lev.C])
            self.lo = np.concatenate([self.lo, lev.lower + np.minimum(w, 0.0)])
            self.up = np.concatenate([self.up, lev.upper + np.maximum(w, 0.0)])
        if Ar.shape[0]:
            self._restrict(Ar)
        # keep xp inside the hard rows despite the solver's rounding: the QPs below stay feasible (y = 0)
        g = self.G @ self.xp
        pad = RELAX_TOL * (1.0 + np.abs(g))
        self.lo = np.minimum(self.lo, g - pad)
        self.up = np.maximum(self.up, g + pad)

    def _project(self, lev: Level, Gz: np.ndarray, glo: np.ndarray, gup: np.ndarray,
                 yc: np.ndarray) -> np.ndarray | None:
        """An inequality-only level: the point nearest ``yc`` meeting it exactly, or None if it cannot be met."""
        G = np.vstack([Gz, lev.C @ self.Z])
        ci = lev.C @ self.xp
        lo = np.concatenate([glo, lev.lower - ci])
        up = np.concatenate([gup, lev.upper - ci])
        keep = np.isfinite(lo) | np.isfinite(up)
        G, lo, up = G[keep], lo[keep], up[keep]
        g = G @ yc
        if np.all(g >= lo) and np.all(g <= up):
            return yc
        self.solves += 1
        try:
            return self.qp(np.eye(yc.shape[0]), -yc, G, lo, up)
        except QPInfeasible:
            return None

    @staticmethod
    def _free_lstsq(Ar: np.ndarray, rr: np.ndarray, Gz: np.ndarray, glo: np.ndarray, gup: np.ndarray,
                    yc: np.ndarray) -> np.ndarray | None:
        """An equality-only level whose least-squares solution nearest ``yc`` meets the hard rows: that one."""
        y = yc + np.linalg.lstsq(Ar, rr - Ar @ yc, rcond=None)[0]
        g = Gz @ y
        return y if np.all(g >= glo) and np.all(g <= gup) else None

    def _level_qp(self, lev, Ar, rr, Gz, glo, gup, yc):
        p, mi = Ar.shape[1], lev.m_ineq
        Ci = lev.C @ self.Z if lev.C is not None else np.zeros((0, p))
        ci = lev.C @ self.xp if lev.C is not None else np.zeros(0)
        G = np.block([[Gz, np.zeros((Gz.shape[0], mi))], [Ci, -np.eye(mi)]])
        lo = np.concatenate([glo, (lev.lower - ci) if mi else np.zeros(0)])
        up = np.concatenate([gup, (lev.upper - ci) if mi else np.zeros(0)])
        keep = np.isfinite(lo) | np.isfinite(up)
        G, lo, up = G[keep], lo[keep], up[keep]
        AtA = Ar.T @ Ar
        sv = np.linalg.svd(Ar, compute_uv=False) if Ar.shape[0] >= p else np.zeros(1)
        full = sv.size == p and sv[-1] > self.rcond * max(1.0, sv[0])
        # a full-column-rank level is strictly convex: one QP, no proximal term
        mu = 0.0 if full else PROX_MU * max(1.0, float(np.max(np.abs(AtA), initial=0.0)))
        H = np.zeros((p + mi, p + mi))
        H[:p, :p] = AtA + mu * np.eye(p)
        H[p:, p:] = np.eye(mi)
        f0 = np.concatenate([-Ar.T @ rr, np.zeros(mi)])
        for _ in range(PROX_MAX):
            f = f0.copy()
            f[:p] -= mu * yc
            z = self.qp(H, f, G, lo, up)
            self.solves += 1
            step = float(np.linalg.norm(z[:p] - yc))
            yc = z[:p]
            if mu == 0.0 or step <= PROX_TOL * (1.0 + float(np.linalg.norm(yc))):
                break
        return yc, z[p:]

    def _restrict(self, Ar: np.ndarray) -> None:
        _, s, vt = np.linalg.svd(Ar, full_matrices=True)
        tol = self.rcond * max(1.0, float(s[0])) if s.size else 0.0
        rank = int(np.sum(s > tol))
        self.Z = self.Z @ vt[rank:].T
        if self.G.shape[0]:
            # rows now constant over the remaining set hold at xp: drop them from the QPs
            scale = np.maximum(1.0, np.linalg.norm(self.G, axis=1))
            live = np.linalg.norm(self.G @ self.Z, axis=1) > self.rcond * scale
            self.G, self.lo, self.up = self.G[live], self.lo[live], self.up[live]

    def least_norm(self) -> np.ndarray:
        p = self.Z.shape[1]
        if p == 0:
            return self.xp
        Gz, glo, gup = self._reduced_rows()
        y = -self.Z.T @ self.xp
        g = Gz @ y
        if np.all(g >= glo) and np.all(g <= gup):
            return self.xp + self.Z @ y
        y = self.qp(np.eye(p), self.Z.T @ self.xp, Gz, glo, gup)
        self.solves += 1
        return self.xp + self.Z @ y


def _active_rows(lev: Level, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    if lev.C is None:
        return np.zeros(0, dtype=np.int64)
    c = lev.C @ x
    at_lo = np.abs(c - lev.lower) <= ACTIVE_TOL * (1.0 + np.abs(np.where(np.isfinite(lev.lower), lev.lower, 0.0)))
    at_up = np.abs(c - lev.upper) <= ACTIVE_TOL * (1.0 + np.abs(np.where(np.isfinite(lev.upper), lev.upper, 0.0)))
    return np.nonzero(at_lo | at_up | (v > 0))[0].astype(np.int64)


def _as_solver(solver: QPSolver | str) -> QPSolver:
    try:
        return QPSolver(solver)
    except ValueError as exc:
        raise ConfigError(f"solver: expected one of {', '.join(q.value for q in QPSolver)}, got {solver!r}",
                          key="solver", value=solver) from exc


def _pack(levels: list[Level], n: int) -> tuple:
    """The levels as the compiled cascade's packed arrays (see :mod:`peintre._kernels.hqp`)."""
    empty = np.zeros((0, n))
    A = [lev.A for lev in levels if lev.A is not None]
    C = [lev.C for lev in levels if lev.C is not None]
    ka = np.concatenate([[0], np.cumsum([lev.m_eq for lev in levels])]).astype(np.int64)
    kc = np.concatenate([[0], np.cumsum([lev.m_ineq for lev in levels])]).astype(np.int64)
    Am = np.ascontiguousarray(np.vstack(A)) if A else empty
    Cm = np.ascontiguousarray(np.vstack(C)) if C else empty
    b = np.concatenate([lev.b for lev in levels if lev.A is not None]) if A else np.zeros(0)
    lo = np.concatenate([lev.lower for lev in levels if lev.C is not None]) if C else np.zeros(0)
    up = np.concatenate([lev.upper for lev in levels if lev.C is not None]) if C else np.zeros(0)
    has_a = np.array([lev.A is not None for lev in levels])
    has_c = np.array([lev.C is not None for lev in levels])
    return Am, b, ka, has_a, Cm, lo, up, kc, has_c


def _solve_compiled(levels: list[Level], n: int, rcond: float, centers: list) -> tuple:
    """The whole cascade in one compiled call: ``(x, slacks, active, residuals, violations, qp, saved)``."""
    A, b, ka, has_a, C, lo, up, kc, has_c = _pack(levels, n)
    L = len(levels)
    cen = np.zeros((L, n))
    use = np.zeros(L, dtype=bool)
    for k in range(min(L, len(centers))):
        if centers[k].shape == (n,):
            cen[k], use[k] = centers[k], True
    x, saved, slack = np.empty(n), np.zeros((L, n)), np.empty(L)
    res, vio, act = np.empty(A.shape[0]), np.empty(C.shape[0]), np.zeros(C.shape[0], dtype=bool)
    status, nqp = KH.cascade(A, b, ka, has_a, C, lo, up, kc, has_c, cen, use, float(rcond), x, saved, slack, res,
                             vio, act)
    status = CascadeStatus(status)
    if status is CascadeStatus.INFEASIBLE:
        raise QPInfeasible("compiled cascade: a level's hard rows are infeasible")
    if status is not CascadeStatus.SOLVED:
        raise QPFailed(f"compiled cascade failed on a level of the hierarchy ({status.name})")
    none_i = np.zeros(0, dtype=np.int64)
    active = tuple(np.nonzero(act[kc[k]:kc[k + 1]])[0] if has_c[k] else none_i for k in range(L))
    residuals = tuple(res[ka[k]:ka[k + 1]] for k in range(L))
    violations = tuple(vio[kc[k]:kc[k + 1]] for k in range(L))
    return x, tuple(float(v) for v in slack), active, residuals, violations, int(nqp), list(saved)


def solve_hierarchy(levels: Sequence[Level], *, solver: QPSolver | str = QPSolver.COMPILED, rcond: float = RCOND,
                    warm_start: dict | None = None) -> HierarchyResult:
    """Solve a strict hierarchy of equalities and inequalities (lexicographic least squares).

    Parameters
    ----------
    levels : sequence of Level
        Highest priority first.
    solver : QPSolver or {"compiled", "quadprog", "daqp", "proxqp"}, optional
        ``"compiled"`` (default): the cascade in one compiled kernel (Goldfarb-Idnani QPs);
        ``"quadprog"``: the same cascade in Python over quadprog (the reference); DAQP, ProxQP.
    rcond : float, optional
        Relative rank cut-off of the equality elimination.
    warm_start : dict, optional
        ``result.warm`` of a previous solve of a similar hierarchy (e.g. the previous control tick): the
        proximal iterations start from its per-level solutions.

    Returns
    -------
    HierarchyResult
        ``x`` (N,), ``slack_norms`` (one per level), ``active`` (per level), timings.

    Notes
    -----
    Level k solves ``min ||A_k x - b_k||^2 + ||v_k(x)||^2``, ``v_k = max(0, l_k - C_k x, C_k x - u_k)``,
    over the optimal set of levels 1..k-1; ``x = argmin ||x||`` over the optimal set of all levels.
    With equalities only and full-rank levels this is the task-priority solution.

    Examples
    --------
    >>> res = solve_hierarchy([Level(C=[[1.0, 0.0]], upper=[1.0]), Level(A=[[1.0, 1.0]], b=[4.0]),
    ...                        Level(A=[[1.0, -1.0]], b=[0.0])])
    >>> res.x.round(9).tolist(), [round(s, 9) for s in res.slack_norms], [a.tolist() for a in res.active]
    ([1.0, 3.0], [0.0, 0.0, 2.0], [[0], [], []])
    """
    t0 = time.perf_counter()
    levels = [levels] if isinstance(levels, Level) else list(levels)
    n = _check_levels(levels)
    solver = _as_solver(solver)
    centers = (warm_start or {}).get("levels", [])
    if solver is QPSolver.COMPILED:
        x, slack, active, res, vio, nqp, saved = _solve_compiled(levels, n, rcond, centers)
        return HierarchyResult(x=x, slack_norms=slack, active=active, residuals=res, violations=vio,
                               solve_time_s=time.perf_counter() - t0, qp_solves=nqp, warm={"levels": saved})
    cas = _Cascade(n, solver, rcond)
    saved = []
    for k, lev in enumerate(levels):
        center = centers[k] if k < len(centers) and centers[k].shape == (n,) else None
        cas.level(lev, center)
        saved.append(cas.xp.copy())
    x = cas.least_norm()
    res, vio = zip(*(level_violation(lev, x) for lev in levels), strict=True)
    slack = tuple(float(math.sqrt(float(r @ r) + float(v @ v))) for r, v in zip(res, vio, strict=True))
    active = tuple(_active_rows(lev, x, v) for lev, v in zip(levels, vio, strict=True))
    return HierarchyResult(x=x, slack_norms=slack, active=active, residuals=tuple(res), violations=tuple(vio),
                           solve_time_s=time.perf_counter() - t0, qp_solves=cas.solves, warm={"levels": saved})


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
        self.last: HierarchyResult | None = None

    def solve(self, levels: Sequence[Level]) -> HierarchyResult:
        """:func:`solve_hierarchy` warm-started from the previous solve; its wall time is recorded."""
        res = solve_hierarchy(levels, solver=self.solver, warm_start=self._warm if self.warm_start else None)
        self.solve_times.append(res.solve_time_s)
        self.qp_solves.append(res.qp_solves)
        self.slacks.append(res.slack_norms)
        self._warm, self.last = res.warm, res
        return res

    def record(self, times: np.ndarray, qp_solves: np.ndarray, slacks: np.ndarray) -> None:
        """Append the solves of a compiled run (per-solve times in s, QP counts, slack norms (K, L))."""
        self.solve_times.extend(float(t) for t in times)
        self.qp_solves.extend(int(c) for c in qp_solves)
        self.slacks.extend(tuple(float(v) for v in row) for row in slacks)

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
