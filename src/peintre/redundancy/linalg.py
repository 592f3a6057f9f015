"""Linear algebra of redundancy: pseudo-inverse, damped least squares, null-space projectors.

Every function broadcasts over leading batch axes ``(..., M, N)`` and uses the singular value
decomposition, so it is defined (finite, never NaN) at exact singularities.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ShapeError

__all__ = ["pinv", "dls", "variable_damping", "nullspace_projector", "condition_number", "smallest_singular_value"]

#: Default relative cut-off below which a singular value counts as zero.
RCOND = 1e-10


def _matrix(J: Any, name: str = "J") -> np.ndarray:
    try:
        a = np.asarray(J, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected an array of numbers of shape (..., M, N), got {J!r}") from exc
    if a.ndim < 2:
        raise ShapeError(f"{name}: expected shape (..., M, N) (a matrix or a stack of them), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: holds a non-finite value")
    return a


def _nonneg(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ShapeError(f"{name}: expected non-negative finite numbers, got {x!r}")
    return a


def pinv(J: Any, *, rcond: float = RCOND) -> np.ndarray:
    """Moore-Penrose pseudo-inverse.

    Parameters
    ----------
    J : array_like, shape (..., M, N)
        Matrices (e.g. Jacobians, m/rad).
    rcond : float, optional
        Singular values below ``rcond * sigma_max`` count as zero. Default 1e-10.

    Returns
    -------
    ndarray, shape (..., N, M)
        ``J#``: the four Penrose conditions hold, ``J J# J = J``, ``J# J J# = J#``, ``J J#`` and
        ``J# J`` symmetric.

    Notes
    -----
    ``J# = V diag(1 / sigma_i) U^T`` over the singular values kept; for full row rank
    ``J# = J^T (J J^T)^-1``.

    Examples
    --------
    >>> pinv([[1.0, 1.0]]).tolist()
    [[0.5], [0.5]]
    """
    a = _matrix(J)
    U, s, Vt = np.linalg.svd(a, full_matrices=False)
    cut = rcond * s[..., :1]
    inv = np.divide(1.0, s, out=np.zeros_like(s), where=(s > cut) & (s > 0))
    return np.swapaxes(Vt, -1, -2) @ (inv[..., :, None] * np.swapaxes(U, -1, -2))


def variable_damping(sigma_min: Any, *, lambda_max: float, epsilon: float) -> np.ndarray:
    """Damping that rises as the smallest singular value falls below ``epsilon``.

    Parameters
    ----------
    sigma_min : array_like, shape (...)
        Smallest singular value of the matrix to invert.
    lambda_max : float
        Damping reached at an exact singularity (units of the task, e.g. m).
    epsilon : float
        Width of the singular region: no damping when ``sigma_min >= epsilon``.

    Returns
    -------
    ndarray, shape (...)
        ``lambda``, continuous in ``sigma_min``, 0 outside the singular region.

    Notes
    -----
    ``lambda^2 = lambda_max^2 (1 - (sigma_min / epsilon)^2)`` for ``sigma_min < epsilon``, else 0
    (Nakamura and Hanafusa; Maciejewski and Klein).

    Examples
    --------
    >>> variable_damping([0.0, 0.05, 0.2], lambda_max=0.1, epsilon=0.1).round(4).tolist()
    [0.1, 0.0866, 0.0]
    """
    s = _nonneg(sigma_min, "sigma_min")
    lm = float(_nonneg(lambda_max, "lambda_max"))
    eps = float(epsilon)
    if not eps > 0:
        raise ShapeError(f"epsilon: expected a positive number, got {epsilon!r}")
    ratio = np.minimum(s / eps, 1.0)
    return lm * np.sqrt(1.0 - ratio**2)


def dls(J: Any, damping: Any = 0.05, *, epsilon: float | None = None) -> np.ndarray:
    """Damped least-squares (Levenberg-Marquardt) inverse.

    Parameters
    ----------
    J : array_like, shape (..., M, N)
        Matrices.
    damping : float or array_like, shape (...)
        ``lambda`` (task units, e.g. m), or ``lambda_max`` when ``epsilon`` is given.
    epsilon : float, optional
        If given, the damping varies with the smallest singular value (:func:`variable_damping`).

    Returns
    -------
    ndarray, shape (..., N, M)
        ``J* = J^T (J J^T + lambda^2 I)^-1``: finite everywhere, ``||J*||_2 <= 1 / (2 lambda)``, and
        equal to ``J#`` when ``lambda = 0``.

    Notes
    -----
    Through the SVD, ``J* = V diag(sigma_i / (sigma_i^2 + lambda^2)) U^T``; it minimises
    ``||J qd - v||^2 + lambda^2 ||qd||^2``.

    Examples
    --------
    >>> dls([[1.0, 0.0]], 1.0).tolist()
    [[0.5], [0.0]]
    """
    a = _matrix(J)
    U, s, Vt = np.linalg.svd(a, full_matrices=False)
    if epsilon is None:
        lam = _nonneg(damping, "damping")
    else:
        lam = variable_damping(s[..., -1], lambda_max=damping, epsilon=epsilon)
    lam = np.asarray(lam, dtype=float)[..., None]
    if np.all(lam == 0):
        return pinv(a)
    denom = s**2 + lam**2
    f = np.divide(s, denom, out=np.zeros_like(s), where=denom > 0)
    return np.swapaxes(Vt, -1, -2) @ (f[..., :, None] * np.swapaxes(U, -1, -2))


def nullspace_projector(J: Any, *, rcond: float = RCOND) -> np.ndarray:
    """Orthogonal projector onto the null space of ``J``.

    Parameters
    ----------
    J : array_like, shape (..., M, N)
        Matrices.
    rcond : float, optional
        Rank cut-off, as in :func:`pinv`.

    Returns
    -------
    ndarray, shape (..., N, N)
        ``P = I - J# J``: symmetric, idempotent, ``J P = 0``; rank ``N - rank(J)``.

    Examples
    --------
    >>> nullspace_projector([[1.0, 0.0]]).tolist()
    [[0.0, 0.0], [0.0, 1.0]]
    """
    a = _matrix(J)
    n = a.shape[-1]
    P = np.eye(n) - pinv(a, rcond=rcond) @ a
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def smallest_singular_value(J: Any) -> np.ndarray:
    """Smallest of the ``min(M, N)`` singular values, shape (...).

    Examples
    --------
    >>> float(smallest_singular_value([[3.0, 0.0], [0.0, 2.0]]))
    2.0
    """
    return np.linalg.svd(_matrix(J), compute_uv=False)[..., -1]


def condition_number(J: Any) -> np.ndarray:
    """Condition number ``sigma_max / sigma_min`` (inf at a singularity), shape (...).

    Examples
    --------
    >>> float(condition_number([[3.0, 0.0], [0.0, 2.0]]))
    1.5
    """
    s = np.linalg.svd(_matrix(J), compute_uv=False)
    return np.divide(s[..., 0], s[..., -1], out=np.full(s.shape[:-1], np.inf), where=s[..., -1] > 0)
