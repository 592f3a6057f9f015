"""Random and ill-conditioned hierarchies for the HQP tests (import with ``from hqp_cases import ...``; pytest
puts this directory on the path): ill-conditioned levels, rows scaled 1e-4..1e4, duplicated rows, inequality
rows exactly at a bound, infeasible levels."""

from __future__ import annotations

import math

import numpy as np

from peintre.redundancy import Level

__all__ = ["conditioned", "hierarchy", "level_scale", "scaled"]


def level_scale(lev: Level, x: np.ndarray) -> float:
    """The size of a level's terms at ``x`` (what its slack is relative to)."""
    s = 0.0
    if lev.A is not None:
        s += np.linalg.norm(lev.A) * np.linalg.norm(x) + np.linalg.norm(lev.b)
    if lev.C is not None:
        c = lev.C @ x
        s += np.linalg.norm(lev.C) * np.linalg.norm(x) + np.linalg.norm(np.clip(c, lev.lower, lev.upper))
    return s


def scaled(lev: Level, f: float) -> Level:
    kw = {}
    if lev.A is not None:
        kw.update(A=f * lev.A, b=f * lev.b)
    if lev.C is not None:
        kw.update(C=f * lev.C, lower=f * lev.lower, upper=f * lev.upper)
    return Level(**kw)


def _orth(rng: np.random.Generator, m: int, r: int) -> np.ndarray:
    return np.linalg.qr(rng.normal(size=(m, r)))[0][:, :r]


def conditioned(rng: np.random.Generator, m: int, n: int, cond: float, row_scales: bool) -> np.ndarray:
    """``m x n`` with singular values log-spaced from 1 to ``1/cond``, each row then scaled by 10^U(-4, 4)."""
    r = min(m, n)
    s = np.logspace(0.0, -math.log10(cond), r)
    A = (_orth(rng, m, r) * s) @ _orth(rng, n, r).T
    if rng.random() < 0.3 and m > 1:  # a duplicated row (scaled)
        A[-1] = A[0] * rng.uniform(-3.0, 3.0)
    if row_scales:
        A = A * 10.0 ** rng.uniform(-4.0, 4.0, size=(m, 1))
    return A


def hierarchy(seed: int, n: int, n_levels: int, log_cond: float, feasible: bool, row_scales: bool = True) -> list:
    """Random levels (equalities, inequalities, both); ``feasible``: every level holds at one point ``x0``,
    some inequality rows exactly at a bound there (degenerate)."""
    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=n)
    levels = []
    for _ in range(n_levels):
        me, mi = int(rng.integers(0, 4)), int(rng.integers(0, 4))
        if me + mi == 0:
            me = 1
        kw = {}
        if me:
            A = conditioned(rng, me, n, 10.0 ** rng.uniform(2.0, log_cond), row_scales)
            kw.update(A=A, b=A @ x0 if feasible else A @ x0 + rng.normal(size=me) * np.linalg.norm(A, axis=1))
        if mi:
            C = conditioned(rng, mi, n, 10.0 ** rng.uniform(0.0, 2.0), row_scales)
            c = C @ x0
            width = rng.uniform(0.0, 1.0, mi) * np.linalg.norm(C, axis=1)
            lo, up = c - width * (rng.random(mi) > 0.3), c + width
            if not feasible:
                lo, up = lo + 2.0 * width + 0.1, up + 2.0 * width + 0.1
            lo[rng.uniform(size=mi) < 0.25] = -np.inf
            kw.update(C=C, lower=lo, upper=up)
        levels.append(Level(**kw))
    return levels


