"""The levels of a strict hierarchy and what solving one returns (:class:`Level`, :class:`HierarchyResult`).

A level holds equalities ``A x = b`` and/or inequalities ``l <= C x <= u`` (either may be absent; a bound may
be +-inf); :func:`level_violation` is how far an ``x`` is from satisfying one. The cascade that solves an
ordered list of them is :func:`peintre.redundancy.hierarchy.solve_hierarchy`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ShapeError

__all__ = ["Level", "HierarchyResult", "level_violation"]


def _as_matrix(a: Any, key: str, n: int | None) -> np.ndarray | None:
    if a is None:
        return None
    m = np.atleast_2d(np.asarray(a, dtype=float))
    if m.ndim != 2 or (n is not None and m.shape[1] != n):
        raise ShapeError(f"{key}: expected a matrix with {n if n is not None else 'N'} columns, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ShapeError(f"{key}: holds a non-finite value")
    return m


def _as_vector(a: Any, key: str, m: int, *, bound: bool = False) -> np.ndarray:
    v = np.atleast_1d(np.asarray(a, dtype=float)).reshape(-1)
    if v.shape != (m,):
        raise ShapeError(f"{key}: expected shape ({m},), got {v.shape}")
    if np.any(np.isnan(v)) or (not bound and not np.all(np.isfinite(v))):
        raise ShapeError(f"{key}: holds a {'NaN' if bound else 'non-finite value'}")
    return v


@dataclass(frozen=True, init=False)
class Level:
    """One level of a hierarchy: equalities ``A x = b`` and/or inequalities ``lower <= C x <= upper``.

    Parameters
    ----------
    A : array_like, shape (m_e, N), optional
        Equality rows (with ``b``, shape (m_e,)).
    b : array_like, shape (m_e,), optional
    C : array_like, shape (m_i, N), optional
        Inequality rows (with ``lower`` and/or ``upper``, shape (m_i,); a bound may be +-inf).
    lower, upper : array_like, shape (m_i,), optional
        Default -inf and +inf.

    Examples
    --------
    >>> lev = Level(C=[[1.0, 0.0]], upper=[1.0])
    >>> lev.n, lev.m_eq, lev.m_ineq, lev.lower.tolist()
    (2, 0, 1, [-inf])
    """

    A: np.ndarray | None
    b: np.ndarray | None
    C: np.ndarray | None
    lower: np.ndarray | None
    upper: np.ndarray | None
    n: int

    def __init__(self, A: Any = None, b: Any = None, C: Any = None, lower: Any = None, upper: Any = None) -> None:
        if (A is None) != (b is None):
            raise ShapeError("Level: A and b go together (equalities A x = b); got only one of them")
        if C is None and (lower is not None or upper is not None):
            raise ShapeError("Level: bounds lower/upper given without the inequality rows C")
        if A is None and C is None:
            raise ShapeError("Level: expected equalities (A, b) and/or inequalities (C, lower, upper), got none")
        Am = _as_matrix(A, "A", None)
        n = Am.shape[1] if Am is not None else None
        Cm = _as_matrix(C, "C", n)
        n = n if n is not None else Cm.shape[1]
        bv = _as_vector(b, "b", Am.shape[0]) if Am is not None else None
        lo = up = None
        if Cm is not None:
            mi = Cm.shape[0]
            lo = _as_vector(-math.inf if lower is None else lower, "lower", mi, bound=True) if lower is not None \
                else np.full(mi, -math.inf)
            up = _as_vector(upper, "upper", mi, bound=True) if upper is not None else np.full(mi, math.inf)
            if np.any(lo == math.inf) or np.any(up == -math.inf):
                raise ShapeError("Level: a lower bound of +inf or an upper bound of -inf can never hold")
        for key, val in (("A", Am), ("b", bv), ("C", Cm), ("lower", lo), ("upper", up), ("n", n)):
            object.__setattr__(self, key, val)

    @classmethod
    def trusted(cls, A: np.ndarray | None = None, b: np.ndarray | None = None, C: np.ndarray | None = None,
                lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> Level:
        """A level from arrays already checked (float, finite rows, matching shapes): no validation.

        For the resolvers' inner loops, which build their levels from validated tasks.
        """
        lev = object.__new__(cls)
        n = A.shape[1] if A is not None else C.shape[1]
        for key, val in (("A", A), ("b", b), ("C", C), ("lower", lower), ("upper", upper), ("n", n)):
            object.__setattr__(lev, key, val)
        return lev

    @property
    def m_eq(self) -> int:
        """Number of equality rows."""
        return 0 if self.A is None else self.A.shape[0]

    @property
    def m_ineq(self) -> int:
        """Number of inequality rows."""
        return 0 if self.C is None else self.C.shape[0]


def level_violation(level: Level, x: Any) -> tuple[np.ndarray, np.ndarray]:
    """The violation of a level at ``x``: ``(A x - b, v)`` with ``v = max(0, l - C x, C x - u)``.

    Examples
    --------
    >>> r, v = level_violation(Level(C=[[1.0]], lower=[0.0], upper=[1.0]), [1.5])
    >>> r.tolist(), v.tolist()
    ([], [0.5])
    """
    xa = np.asarray(x, dtype=float)
    r = level.A @ xa - level.b if level.A is not None else np.zeros(0)
    if level.C is None:
        return r, np.zeros(0)
    c = level.C @ xa
    return r, np.maximum(0.0, np.maximum(level.lower - c, c - level.upper))


@dataclass(frozen=True)
class HierarchyResult:
    """The solution of a hierarchy.

    Parameters
    ----------
    x : ndarray, shape (N,)
    slack_norms : tuple of float
        ``sqrt(||A_k x - b_k||^2 + ||v_k||^2)`` for each level (the norm of its violation).
    active : tuple of ndarray of int
        For each level, the inequality rows at (or beyond) a bound at ``x``.
    residuals : tuple of ndarray
        ``A_k x - b_k`` for each level.
    violations : tuple of ndarray
        ``v_k`` for each level.
    solve_time_s : float
        Wall time of the whole cascade (s).
    qp_solves : int
        Number of QPs solved (proximal iterations included).
    warm : dict
        What a next solve of a similar hierarchy may start from (pass it as ``warm_start``).
    """

    x: np.ndarray
    slack_norms: tuple[float, ...]
    active: tuple[np.ndarray, ...]
    residuals: tuple[np.ndarray, ...]
    violations: tuple[np.ndarray, ...]
    solve_time_s: float
    qp_solves: int
    warm: dict = field(default_factory=dict, repr=False)

