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

from .._kernels.cascade import LevelStatus
from ..errors import ArgumentTypeError, ConfigError, ShapeError

__all__ = ["Level", "HierarchyResult", "LevelStatus", "level_violation"]


def _real(a: Any, key: str) -> np.ndarray:
    """``a`` as a float array; strings, complex numbers and objects are refused by name."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "biuf":
        raise ArgumentTypeError(f"expected real numbers, got an array of dtype {arr.dtype} ({a!r:.60})", key=key,
                                value=a)
    return arr.astype(float)


def _first_bad(arr: np.ndarray, bad: np.ndarray, key: str, what: str) -> None:
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = ", ".join(str(i) for i in idx)
        raise ShapeError(f"{key}[{where}] is {float(arr[idx])}: expected {what}", key=key, value=float(arr[idx]))


def _as_matrix(a: Any, key: str, n: int | None) -> np.ndarray | None:
    if a is None:
        return None
    m = np.atleast_2d(_real(a, key))
    if m.ndim != 2 or (n is not None and m.shape[1] != n):
        raise ShapeError(f"{key}: expected a matrix with {n if n is not None else 'N'} columns, got shape {m.shape}")
    _first_bad(m, ~np.isfinite(m), key, "a finite number")
    return m


def _as_vector(a: Any, key: str, m: int, *, bound: bool = False) -> np.ndarray:
    v = np.atleast_1d(_real(a, key)).reshape(-1)
    if v.shape != (m,):
        raise ShapeError(f"{key}: expected shape ({m},), got {v.shape}")
    _first_bad(v, np.isnan(v) if bound else ~np.isfinite(v), key, "a number or +-inf" if bound else "a finite number")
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
        Default -inf and +inf. NaN is refused by name.
    damping : float, optional
        The damped variant (units of the level's rows): the level minimises
        ``||A x - b||^2 + ||v||^2 + damping^2 ||x - x_above||^2`` in the range of ``A`` projected into the
        null space of the levels above (``x_above``: the point they left), as the damped least squares of
        the kinematic resolvers; the levels below still move in the null space of ``A``. Default 0.

    Examples
    --------
    >>> lev = Level(C=[[1.0, 0.0]], upper=[1.0])
    >>> lev.n, lev.m_eq, lev.m_ineq, lev.lower.tolist()
    (2, 0, 1, [-inf])
    >>> Level(A=[["1", "0"]], b=[0.0])
    Traceback (most recent call last):
    ...
    peintre.errors.ArgumentTypeError: A: expected real numbers, got an array of dtype <U1 ([['1', '0']])
    """

    A: np.ndarray | None
    b: np.ndarray | None
    C: np.ndarray | None
    lower: np.ndarray | None
    upper: np.ndarray | None
    n: int
    damping: float

    def __init__(self, A: Any = None, b: Any = None, C: Any = None, lower: Any = None, upper: Any = None, *,
                 damping: float = 0.0) -> None:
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
        if isinstance(damping, bool) or not isinstance(damping, (int, float)) or not (0.0 <= damping < math.inf):
            raise ConfigError(f"expected a finite damping >= 0 (the level's units), got {damping!r}", key="damping",
                              value=damping)
        for key, val in (("A", Am), ("b", bv), ("C", Cm), ("lower", lo), ("upper", up), ("n", n),
                         ("damping", float(damping))):
            object.__setattr__(self, key, val)

    @classmethod
    def trusted(cls, A: np.ndarray | None = None, b: np.ndarray | None = None, C: np.ndarray | None = None,
                lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> Level:
        """A level from arrays already checked (float, finite rows, matching shapes): no validation.

        For the resolvers' inner loops, which build their levels from validated tasks.
        """
        lev = object.__new__(cls)
        n = A.shape[1] if A is not None else C.shape[1]
        for key, val in (("A", A), ("b", b), ("C", C), ("lower", lower), ("upper", upper), ("n", n), ("damping", 0.0)):
            object.__setattr__(lev, key, val)
        return lev

    def damped(self, damping: float) -> Level:
        """The same level with another damping (see the class).

        Examples
        --------
        >>> Level(A=[[1.0, 0.0]], b=[1.0]).damped(0.1).damping
        0.1
        """
        lev = Level(A=[[1.0]], b=[0.0], damping=damping)  # validates the damping
        for key in ("A", "b", "C", "lower", "upper", "n"):
            object.__setattr__(lev, key, getattr(self, key))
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
        ``sqrt(||A_k x - b_k||^2 + ||v_k||^2)`` for each level (the norm of its violation, its units).
    active : tuple of ndarray of int
        For each level, the inequality rows the solver holds at a bound (the active set of the last QP
        that held the row) or that are violated.
    residuals : tuple of ndarray
        ``A_k x - b_k`` for each level.
    violations : tuple of ndarray
        ``v_k`` for each level.
    solve_time_s : float
        Wall time of the whole call (s).
    qp_solves : int
        Number of QPs solved (proximal iterations included).
    statuses : tuple of LevelStatus
        How each level ended (:class:`LevelStatus`); ``reasons`` says why in words.
    reasons : tuple of str
        For each level not SOLVED, why ("" when SOLVED).
    ranks : tuple of int
        Rank of ``A_k Z_{k-1}`` (the level's equalities in the null space of the levels above).
    sigma_min, sigma_max : tuple of float
        Its smallest and largest singular values (the algorithmic singularity; level's units; inf without
        equalities, 0 when the levels above leave no freedom).
    multipliers : tuple of ndarray
        For each level, the multipliers of its inequality rows in its own QP, in units of its objective
        ``1/2 ||A_k x - b_k||^2 + 1/2 ||v_k||^2``: ``> 0`` at a lower bound, ``< 0`` at an upper bound (so
        that the gradient of the objective is ``sum_i mult_i C_i``); 0 when the row did not bind it.
    damping : tuple of float
        The damping each level was solved with.
    warm : dict
        What a next solve of a similar hierarchy may start from (pass it as ``warm_start``): each level's
        point and active set.
    """

    x: np.ndarray
    slack_norms: tuple[float, ...]
    active: tuple[np.ndarray, ...]
    residuals: tuple[np.ndarray, ...]
    violations: tuple[np.ndarray, ...]
    solve_time_s: float
    qp_solves: int
    statuses: tuple[LevelStatus, ...] = ()
    reasons: tuple[str, ...] = ()
    ranks: tuple[int, ...] = ()
    sigma_min: tuple[float, ...] = ()
    sigma_max: tuple[float, ...] = ()
    multipliers: tuple[np.ndarray, ...] = ()
    damping: tuple[float, ...] = ()
    warm: dict = field(default_factory=dict, repr=False)

    @property
    def optimal(self) -> bool:
        """Whether every level reached its optimum (SOLVED, INFEASIBLE or ILL_POSED; not an iteration limit
        or a failure)."""
        return all(s < LevelStatus.ITERATION_LIMIT for s in self.statuses)

