"""Generic fixed-step integrators for ``x' = f(t, x)`` (Python level; the compiled loops have their own).

The adaptive method is scipy's ``solve_ivp`` (DOP853 by default).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable

import numpy as np

from ..errors import IntegrationFailed, UnknownNameError

__all__ = ["FIXED_STEP", "ADAPTIVE", "INTEGRATORS", "check_integrator", "rk4_step", "euler_step", "adaptive_step"]

FIXED_STEP = ("rk4", "euler", "semi-implicit-euler")
ADAPTIVE = ("dop853", "rk45", "radau", "lsoda")
INTEGRATORS = FIXED_STEP + ADAPTIVE
_SCIPY_NAMES = {"dop853": "DOP853", "rk45": "RK45", "radau": "Radau", "lsoda": "LSODA"}

Rhs = Callable[[float, np.ndarray], np.ndarray]


def check_integrator(name: str) -> str:
    """Return ``name`` if it is a known integrator, else raise an :class:`UnknownNameError` with a "did you mean".

    Examples
    --------
    >>> check_integrator("rk4")
    'rk4'
    >>> check_integrator("RK4")
    Traceback (most recent call last):
    ...
    peintre.errors.UnknownNameError: integrator: unknown integrator 'RK4'; did you mean 'rk4'? Expected one of: rk4, \
euler, semi-implicit-euler, dop853, rk45, radau, lsoda
    """
    if not isinstance(name, str) or name not in INTEGRATORS:
        hint = "."
        if isinstance(name, str):
            low = name.strip().lower().replace("_", "-")
            close = [low] if low in INTEGRATORS else difflib.get_close_matches(low, INTEGRATORS, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else "."
        raise UnknownNameError(
            f"unknown integrator {name!r}{hint} Expected one of: {', '.join(INTEGRATORS)}",
            key="integrator",
            value=name,
        )
    return name


def rk4_step(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One classical Runge-Kutta step.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> dx/dt``, arrays of the shape of ``x``.
    t : float
        Time (s).
    x : ndarray
        State.
    h : float
        Step (s).

    Returns
    -------
    ndarray
        ``x(t + h)``, with local error O(h^5).

    Notes
    -----
    ``x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)``.

    Examples
    --------
    >>> float(rk4_step(lambda t, x: x, 0.0, np.array(1.0), 0.1))  # exp(0.1) = 1.105170918...
    1.1051708333333332
    """
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def euler_step(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One explicit Euler step ``x+ = x + h f(t, x)`` (first order; for comparison only).

    Examples
    --------
    >>> float(euler_step(lambda t, x: x, 0.0, np.array(1.0), 0.1))
    1.1
    """
    return x + h * f(t, x)


def adaptive_step(
    f: Rhs,
    t0: float,
    x0: np.ndarray,
    t1: float,
    *,
    method: str = "dop853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> np.ndarray:
    """Integrate from ``t0`` to ``t1`` with an adaptive scipy solver; raise if it fails.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> dx/dt`` for a 1-D state ``x``.
    t0, t1 : float
        Interval (s).
    x0 : ndarray, shape (n,)
        Initial state.
    method : {"dop853", "rk45", "radau", "lsoda"}
        Solver (``radau`` and ``lsoda`` suit stiff cases).
    rtol, atol : float
        Tolerances.

    Returns
    -------
    ndarray, shape (n,)
        ``x(t1)``.

    Raises
    ------
    IntegrationFailed
        With the solver's message, when it cannot meet its tolerance.

    Examples
    --------
    >>> round(float(adaptive_step(lambda t, x: x, 0.0, np.array([1.0]), 1.0)[0]), 8)
    2.71828183
    """
    if method not in ADAPTIVE:
        raise UnknownNameError(f"expected one of {', '.join(ADAPTIVE)}, got {method!r}", key="integrator")
    from scipy.integrate import solve_ivp  # imported when an adaptive run needs it (~0.4 s at import)

    sol = solve_ivp(f, (t0, t1), x0, method=_SCIPY_NAMES[method], rtol=rtol, atol=atol)
    if not sol.success:
        raise IntegrationFailed(f"{method} failed between t = {t0:g} s and {t1:g} s: {sol.message}")
    return sol.y[:, -1]
