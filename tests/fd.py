"""Central finite differences shared by the test suite (not collected as tests).

Import it from a test module with ``from fd import jacobian_fd, time_derivative_fd`` (pytest puts
``tests/`` on ``sys.path`` in its default "prepend" import mode).

Every helper takes a function and returns the central difference
``[f(x + h e) - f(x - h e)] / (2 h)``, whose truncation error is ``O(h^2) |f'''| / 6``; with
``h = 1e-6`` and O(1) functions the error is dominated by rounding, about ``1e-10``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["jacobian_fd", "directional_fd", "time_derivative_fd", "second_time_derivative_fd", "max_abs_diff"]

DEFAULT_H = 1e-6


def jacobian_fd(f: Callable[[np.ndarray], Any], q: Any, h: float = DEFAULT_H) -> np.ndarray:
    """Central-difference Jacobian of ``f`` at ``q``, batched.

    Parameters
    ----------
    f : callable
        ``f(q)`` with ``q`` of shape ``(..., N)`` returning shape ``(..., *out)``; it must broadcast
        over the leading axes of ``q`` (every peintre kinematics function does).
    q : array_like, shape (..., N)
        Evaluation point(s).
    h : float
        Step.

    Returns
    -------
    ndarray, shape (..., *out, N)
        ``d f / d q``: the last axis is the derivative direction (as ``jacobian`` returns ``(..., M, N)``).

    Examples
    --------
    >>> J = jacobian_fd(lambda q: np.stack([q[..., 0] * q[..., 1], q[..., 1] ** 2], -1), [2.0, 3.0])
    >>> np.round(J, 6).tolist()
    [[3.0, 2.0], [0.0, 6.0]]
    """
    q = np.asarray(q, dtype=float)
    n = q.shape[-1]
    cols = []
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        cols.append((np.asarray(f(q + e), dtype=float) - np.asarray(f(q - e), dtype=float)) / (2 * h))
    return np.stack(cols, axis=-1)


def directional_fd(f: Callable[[np.ndarray], Any], q: Any, direction: Any, h: float = DEFAULT_H) -> np.ndarray:
    """Central difference of ``f`` along ``direction``: ``[f(q + h d) - f(q - h d)] / 2h``.

    With ``f = J`` and ``d = qd`` this is ``Jdot(q, qd)``.

    Examples
    --------
    >>> round(float(directional_fd(lambda q: np.sum(q**2, -1), [1.0, 2.0], [1.0, 0.0])), 6)
    2.0
    """
    q = np.asarray(q, dtype=float)
    d = np.asarray(direction, dtype=float)
    return (np.asarray(f(q + h * d), dtype=float) - np.asarray(f(q - h * d), dtype=float)) / (2 * h)


def time_derivative_fd(f: Callable[[np.ndarray], Any], t: Any, h: float = DEFAULT_H) -> np.ndarray:
    """Central difference in time, ``[f(t + h) - f(t - h)] / 2h``, for an array of times ``t``.

    Examples
    --------
    >>> np.round(time_derivative_fd(lambda t: t**3, np.array([1.0, 2.0])), 6).tolist()
    [3.0, 12.0]
    """
    t = np.asarray(t, dtype=float)
    return (np.asarray(f(t + h), dtype=float) - np.asarray(f(t - h), dtype=float)) / (2 * h)


def second_time_derivative_fd(f: Callable[[np.ndarray], Any], t: Any, h: float = 1e-4) -> np.ndarray:
    """Central second difference, ``[f(t + h) - 2 f(t) + f(t - h)] / h^2`` (default h = 1e-4).

    Its rounding error is about ``eps |f| / h^2`` (2e-8 for O(1) values at h = 1e-4), so compare
    with a tolerance near 1e-6, or difference an analytic first derivative instead.

    Examples
    --------
    >>> np.round(second_time_derivative_fd(lambda t: t**3, np.array([1.0])), 5).tolist()
    [6.0]
    """
    t = np.asarray(t, dtype=float)
    f0 = np.asarray(f(t), dtype=float)
    return (np.asarray(f(t + h), dtype=float) - 2 * f0 + np.asarray(f(t - h), dtype=float)) / h**2


def max_abs_diff(a: Any, b: Any) -> float:
    """``max |a - b|`` over all entries (0.0 for empty arrays).

    Examples
    --------
    >>> max_abs_diff([1.0, 2.0], [1.5, 2.0])
    0.5
    """
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    return float(d.max()) if d.size else 0.0
