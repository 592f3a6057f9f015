"""Divergence guard: NaN, inf, huge values and energy blow-up stop a run with a clear message.

A run is healthy at a sample when every entry of ``q``, ``qd``, ``qdd`` and ``tau`` is finite and at
most ``max_abs`` (default 1e10) in magnitude, and the total energy has changed by at most
``energy_ratio * E_ref`` (default 1e6 ``E_ref``, ``E_ref = sum m |g| sum l``) since the start. The
first unhealthy sample stops the run: :class:`~peintre.errors.SimulationDiverged` names the time, the
variable and the joint, suggests what to change, and carries the partial Result up to the last
healthy sample.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._kernels.loop import first_bad
from ..errors import PeintreError
from ..results import RunFinding

__all__ = ["MAX_ABS", "ENERGY_RATIO", "ControllerFailed", "first_bad", "divergence_message", "limit_findings"]

#: Largest magnitude accepted in q, qd, qdd, tau.
MAX_ABS = 1e10
#: Largest energy change accepted, in units of E_ref.
ENERGY_RATIO = 1e6


class ControllerFailed(PeintreError, RuntimeError):
    """A user's Python controller raised or returned a torque of the wrong shape.

    Attributes
    ----------
    result : Result or None
        The partial result up to the last completed sample.
    time : float
        Simulated time (s) of the failing call.
    """

    def __init__(self, message: str, *, result: Any = None, time: float = math.nan) -> None:
        self.result = result
        self.time = time
        super().__init__(message)


def divergence_message(
    *,
    time: float,
    variable: str,
    joint: int | None,
    value: float,
    max_abs: float,
    dt: float,
    control_dt: float,
    integrator: str,
    controller: str,
    energy_change: float = math.nan,
    energy_limit: float = math.nan,
) -> str:
    """The text of a :class:`~peintre.errors.SimulationDiverged`: when, what, why, what to change.

    Examples
    --------
    >>> print(divergence_message(time=0.5, variable="tau", joint=2, value=float("nan"), max_abs=1e10,
    ...                          dt=1e-3, control_dt=1e-3, integrator="rk4", controller="pd"))
    ... # doctest: +ELLIPSIS
    simulation diverged at t = 0.5 s: tau[2] = nan at joint 2 (0-based) (the controller pd returned a non-finite...
    """
    has_joint = joint is not None and joint >= 0
    where = f"{variable}[{joint}]" if has_joint else variable
    at = f" at joint {joint} (0-based)" if has_joint else ""
    cause = "The step is probably too large for the gains"
    if variable == "energy":
        what = (
            f"the total energy changed by {energy_change:.3g} J, more than the limit {energy_limit:.3g} J "
            "(energy blow-up)"
        )
    elif math.isfinite(value):
        what = f"{where} = {value:.6g}{at}, above the limit |x| <= {max_abs:g}"
    elif variable == "tau":
        what = f"{where} = {value}{at} (the controller {controller} returned a non-finite torque from a finite state)"
        cause = "Check the controller's law at this state; if it follows a diverging state, the step is too large"
    else:
        what = f"{where} = {value}{at} (non-finite)"
    return (
        f"simulation diverged at t = {time:.6g} s: {what}. {cause} "
        f"(integrator {integrator}, dt = {dt:g} s, control period {control_dt:g} s, controller {controller}): "
        "use a smaller dt and control_dt, or smaller gains. The partial result up to the last healthy "
        "sample is in the exception's .result."
    )


def limit_findings(q_min: Any, q_max: Any, t: Any, q: Any) -> list[RunFinding]:
    """One finding (kind ``"joint-limit"``) per joint whose angle leaves ``[q_min, q_max]`` during a run (the
    start included): when it first did, the angle there and the limit it crossed.

    Parameters
    ----------
    q_min, q_max : array_like, shape (N,)
        Joint limits (rad; infinite: none).
    t : array_like, shape (K,)
        Sample times (s).
    q : array_like, shape (K, N)
        Joint angles (rad).

    Returns
    -------
    list of RunFinding
        Empty when every sample is inside the limits. The simulations do not enforce joint limits; this
        says when a run relied on poses the robot cannot take.

    Examples
    --------
    >>> [f.message for f in limit_findings([-1.0], [1.0], [0.0, 1.0], [[0.5], [1.5]])]
    ['q1 outside its limits [-1, 1] rad: 1.5 rad at t = 1 s (on 50.0 % of the samples)']
    """
    lo, hi = np.asarray(q_min, dtype=float), np.asarray(q_max, dtype=float)
    if not (np.isfinite(lo).any() or np.isfinite(hi).any()):
        return []  # no limits: nothing to check
    qa, ta = np.asarray(q, dtype=float), np.asarray(t, dtype=float)
    if qa.ndim != 2 or qa.shape[0] == 0:
        return []
    out = (qa < lo) | (qa > hi)
    found = []
    for j in np.nonzero(out.any(axis=0))[0]:
        k = int(np.argmax(out[:, j]))
        msg = (f"q{j + 1} outside its limits [{lo[j]:g}, {hi[j]:g}] rad: {qa[k, j]:.6g} rad at t = {ta[k]:g} s "
               f"(on {100.0 * out[:, j].mean():.1f} % of the samples)")
        found.append(RunFinding("joint-limit", msg, time=float(ta[k]), joint=int(j), value=float(qa[k, j]),
                                threshold=float(lo[j] if qa[k, j] < lo[j] else hi[j])))
    return found
