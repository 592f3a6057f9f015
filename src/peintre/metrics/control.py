"""Metrics of dynamic runs (regulation, tracking, task space, energy) computed from a :class:`Result`.

Every function takes a Result (and optionally the target) and returns a float in SI units.
Errors are ``e = q_d - q`` (rad) in joint space and ``r_d - r`` (m) in task space.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._kernels.sweep import SETTLED_HOLD  # one value for the sweep kernel and this metric
from .._validate import joint_array
from ..errors import ConfigError, ShapeError
from ..model import PlanarArm
from ..results import Result

__all__ = [
    "steady_state_error",
    "settling_time",
    "settling_warning",
    "SETTLED_HOLD",
    "overshoot",
    "torque_peak",
    "torque_rms",
    "joint_error_max",
    "joint_error_rms",
    "task_error_max",
    "task_error_rms",
    "wall_time_s",
    "energy_ref",
    "energy_scale",
    "energy_drift_rel",
    "static_drift",
    "regulation_metrics",
    "tracking_metrics",
    "task_space_metrics",
]


def _target(result: Result, q_d: Any) -> np.ndarray:
    """The desired joint trajectory, shape (K, N): ``q_d`` broadcast, or the Result's ``q_d`` series."""
    if q_d is None:
        if "q_d" not in result:
            raise ConfigError("the Result has no 'q_d' series: pass q_d", key="q_d")
        return np.asarray(result["q_d"])
    k, n = result.q.shape
    qd_arr = joint_array(q_d, n, "q_d")  # real, finite, one value per joint (complex refused)
    if qd_arr.shape not in ((n,), (k, n)):
        raise ShapeError(f"q_d: expected shape ({n},) or ({k}, {n}) for this Result's {k} samples of {n} joints, "
                         f"got {qd_arr.shape}", value=q_d)
    return np.broadcast_to(qd_arr, result.q.shape)


def _errors(result: Result, q_d: Any) -> np.ndarray:
    return _target(result, q_d) - result.q


def steady_state_error(result: Result, q_d: Any = None, *, window: float = 0.0) -> float:
    """Norm of the final joint error ``||q_d - q(T)||`` (rad).

    Parameters
    ----------
    result : Result
    q_d : array_like, shape (N,) or (K, N), optional
        Target; default the Result's ``q_d`` series.
    window : float, optional
        Average the error over the last ``window`` seconds first (0: the last sample).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0, 0.0], [0.3, 0.4]], qd=[[0.0, 0.0], [0.0, 0.0]])
    >>> round(steady_state_error(r, [0.6, 0.8]), 12)
    0.5
    """
    e = _errors(result, q_d)
    if window > 0:
        sel = result.t >= result.t[-1] - window
        return float(np.linalg.norm(e[sel].mean(axis=0)))
    return float(np.linalg.norm(e[-1]))


def _final_or_target(result: Result, q_d: Any, relative_to: str) -> np.ndarray:
    if relative_to == "final":
        return np.broadcast_to(result.q[-1], result.q.shape)
    if relative_to == "target":
        return _target(result, q_d)
    raise ConfigError(f"expected 'final' or 'target', got {relative_to!r}", key="relative_to", value=relative_to)




def settling_time(result: Result, q_d: Any = None, *, band: float = 0.02, atol: float = 1e-3,
                  relative_to: str = "final", hold: float = SETTLED_HOLD) -> float:
    """Time (s) after which every joint stays within ``band`` of its step (or ``atol`` rad) of its final value.

    Parameters
    ----------
    result : Result
    q_d : array_like, optional
        Target (only for ``relative_to="target"``); default the Result's ``q_d``.
    band : float, optional
        Fraction of the step. Default 0.02 (2 %).
    atol : float, optional
        Smallest half-width of the band (rad). Default 1e-3.
    relative_to : {"final", "target"}, optional
        Settle around the final value ``q(T)`` (the usual definition, meaningful for PD's offset too)
        or around ``q_d``.
    hold : float, optional
        The share of the run (0 to 1) that the arm must spend inside the band at the end for the settling
        to count as seen (default :data:`SETTLED_HOLD`, 10 %). The last sample is always inside its own
        band around ``q(T)``: without a hold, a run cut short would "settle" at its last step.

    Returns
    -------
    float
        ``inf`` ("not reached") if the run ends outside the band, or inside it for less than ``hold`` of
        the run (see :func:`settling_warning` for the words).

    Notes
    -----
    Joint i is settled at t when ``|q_i(t) - y_i| <= max(band |y_i - q_i(0)|, atol)`` with ``y`` the final
    value (or target); the settling time ``t_s`` is the first sample after the last one outside, and it
    counts when ``T - t_s >= hold (T - t_0)``.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0, 3.0, 4.0], q=[[0.0], [0.9], [1.0], [1.0], [1.0]], qd=[[0.0]] * 5)
    >>> settling_time(r)
    2.0
    >>> settling_time(Result(t=[0.0, 1.0, 2.0], q=[[0.0], [0.9], [1.0]], qd=[[0.0]] * 3))  # cut short
    inf
    """
    if not (np.isfinite(hold) and 0.0 <= hold <= 1.0):
        raise ConfigError(f"expected a share of the run between 0 and 1, got {hold!r}", key="hold", value=hold)
    y = _final_or_target(result, q_d, relative_to)
    e = np.abs(y - result.q)
    tol = np.maximum(band * e[0], atol)
    outside = np.any(e > tol, axis=1)
    if outside[-1]:
        return math.inf
    idx = np.nonzero(outside)[0]
    t_s = float(result.t[0] if idx.size == 0 else result.t[idx[-1] + 1])
    if float(result.t[-1]) - t_s < hold * float(result.t[-1] - result.t[0]):
        return math.inf  # inside the band for too short a time at the end: not seen to settle
    return t_s


def settling_warning(result: Result, hold: float = SETTLED_HOLD) -> str:
    """The words for a run that ended before it settled (a :func:`settling_time` of ``inf``).

    Examples
    --------
    >>> settling_warning(Result(t=[0.0, 0.1], q=[[0.0], [1.0]], qd=[[0.0], [0.0]]))[:47]
    'settling_time: not reached within the 0.1 s run'
    """
    span = float(result.t[-1] - result.t[0])
    return (f"settling_time: not reached within the {span:.3g} s run (the arm did not stay inside its 2 % band "
            f"for the last {100 * hold:.0f} % of the run): the steady-state error and overshoot are those at the "
            "end of the run, not of a steady state; run longer")


def overshoot(result: Result, q_d: Any = None, *, relative_to: str = "final") -> float:
    """Largest overshoot beyond the final value (or the target), as a fraction of the commanded step.

    Parameters
    ----------
    result : Result
    q_d : array_like, shape (N,), optional
        The target (rad). When given, the commanded step ``q_d - q(0)`` decides which joints move and
        normalises their overshoot (a joint told to hold is not judged against the tiny step that its
        steady-state error makes). Default: the series ``q_d`` if present, else the final value.
    relative_to : {"final", "target"}, optional
        Overshoot beyond the final value ``q(T)`` (default, meaningful for PD's offset) or beyond ``q_d``.

    Notes
    -----
    ``max_i max_t (q_i(t) - y_i) sign(s_i) / |s_i|`` with ``y`` the final value ``q(T)`` or ``q_d``, and the
    step ``s_i = q_d,i - q_i(0)`` (``y_i - q_i(0)`` without a target); clipped at 0; joints with
    ``|s_i| < 1e-6`` rad are skipped.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0], q=[[0.0], [1.1], [1.0]], qd=[[0.0], [0.0], [0.0]])
    >>> round(overshoot(r), 12)
    0.1
    """
    target = _final_or_target(result, q_d, relative_to)
    if q_d is not None or "q_d" in result:
        step = _target(result, q_d)[-1] - result.q[0]
    else:
        step = target[-1] - result.q[0]
    moving = np.abs(step) >= 1e-6
    if not np.any(moving):
        return 0.0
    beyond = (result.q[:, moving] - target[:, moving]) * np.sign(step[moving]) / np.abs(step[moving])
    return float(max(0.0, beyond.max()))


def _tau(result: Result) -> np.ndarray:
    if result.tau is None:
        raise ConfigError("the Result has no torques", key="tau")
    return result.tau


def torque_peak(result: Result) -> float:
    """Largest applied torque ``max_{t,i} |tau_i(t)|`` (N m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], tau=[[1.0], [-3.0]])
    >>> torque_peak(r)
    3.0
    """
    return float(np.max(np.abs(_tau(result))))


def torque_rms(result: Result) -> float:
    """RMS torque over the samples and joints ``sqrt(mean tau^2)`` (N m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], tau=[[3.0], [-3.0]])
    >>> torque_rms(r)
    3.0
    """
    return float(np.sqrt(np.mean(_tau(result) ** 2)))


# Alike on purpose: each metric is one documented function with a doctest on a small Result; the frame
# repeats, the measure does not.
def joint_error_max(result: Result, q_d: Any = None, *, after: float = 0.0) -> float:
    """Largest joint error ``max_{t >= after, i} |q_d,i - q_i|`` (rad).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[0.0], [0.0]])
    >>> joint_error_max(r, [1.0])
    1.0
    """
    e = _errors(result, q_d)[result.t >= after]
    return float(np.max(np.abs(e)))


def joint_error_rms(result: Result, q_d: Any = None, *, after: float = 0.0) -> float:
    """RMS joint error over samples (``t >= after``) and joints (rad).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]])
    >>> joint_error_rms(r, [2.0])
    2.0
    """
    e = _errors(result, q_d)[result.t >= after]
    return float(np.sqrt(np.mean(e**2)))


def _task_error(result: Result, arm: PlanarArm | None) -> np.ndarray:
    if "task_error" in result:
        return np.asarray(result["task_error"])
    if "r_d" in result:
        from ..kinematics import forward_kinematics

        a = arm if arm is not None else result.arm
        if a is None:
            raise ConfigError("computing the task error needs the arm", key="arm")
        r = result["r"] if "r" in result else forward_kinematics(a, result.q)
        return np.linalg.norm(np.asarray(result["r_d"]) - r, axis=-1)
    if "q_d" in result:
        from ..kinematics import forward_kinematics

        a = arm if arm is not None else result.arm
        if a is None:
            raise ConfigError("computing the task error needs the arm", key="arm")
        return np.linalg.norm(forward_kinematics(a, result["q_d"]) - forward_kinematics(a, result.q), axis=-1)
    raise ConfigError("the Result has no task_error, r_d or q_d series", key="task_error")


def task_error_max(result: Result, *, arm: PlanarArm | None = None, after: float = 0.0) -> float:
    """Largest tip error ``max_t ||r_d - r||`` (m), from ``task_error``, ``r_d`` or ``q_d`` (via FK).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], series={"task_error": [0.1, 0.3]})
    >>> task_error_max(r)
    0.3
    """
    return float(np.max(_task_error(result, arm)[result.t >= after]))


def task_error_rms(result: Result, *, arm: PlanarArm | None = None, after: float = 0.0) -> float:
    """RMS tip error ``sqrt(mean ||r_d - r||^2)`` (m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], series={"task_error": [0.3, 0.3]})
    >>> task_error_rms(r)
    0.3
    """
    e = _task_error(result, arm)[result.t >= after]
    return float(np.sqrt(np.mean(e**2)))


def wall_time_s(result: Result) -> float:
    """Wall-clock time of the run (s), from its metadata (nan if absent).

    Examples
    --------
    >>> wall_time_s(Result(t=[0.0], q=[[0.0]], qd=[[0.0]], meta={"wall_time_s": 0.01}))
    0.01
    """
    return float(result.meta.get("wall_time_s", math.nan))


def energy_ref(arm: PlanarArm) -> float:
    """Energy scale ``E_ref = sum m_i |g| reach`` (J), used to normalise energy errors (``reach``: the sum of the
    link lengths of a planar arm, its bound of the tip's distance for a spatial one).

    Examples
    --------
    >>> round(energy_ref(PlanarArm.default()), 9)
    196.2
    """
    return float(np.sum(arm.masses) * np.linalg.norm(arm.gravity) * arm.reach)


def energy_scale(arm: PlanarArm, energy: Any = None) -> float:
    """The energy (J) that normalises energy errors: :func:`energy_ref`, or the run's own energy without gravity.

    Parameters
    ----------
    arm : PlanarArm
    energy : array_like, optional
        The run's total energy (J), used when ``E_ref = 0`` (no gravity or no mass).

    Returns
    -------
    float
        ``E_ref`` if positive, else ``max |E|`` of the run if positive, else 1 J (never 0: no NaN).

    Examples
    --------
    >>> energy_scale(PlanarArm.default()) == energy_ref(PlanarArm.default())
    True
    >>> energy_scale(PlanarArm.default().replace(gravity=[0.0, 0.0]), [2.0, 2.5])
    2.5
    """
    e_ref = energy_ref(arm)
    if e_ref > 0:
        return e_ref
    if energy is not None:
        e = np.abs(np.asarray(energy, dtype=float))
        e = e[np.isfinite(e)]
        if e.size and float(e.max()) > 0:
            return float(e.max())
    return 1.0


def energy_drift_rel(result: Result, arm: PlanarArm | None = None) -> float:
    """Largest violation of the energy balance, relative to :func:`energy_ref`.

    Parameters
    ----------
    result : Result
        Needs the ``energy`` series and ``tau`` (torques held over each sample period).
    arm : PlanarArm, optional
        Default ``result.arm``.

    Notes
    -----
    ``max_k |E(t_k) - E(0) - W_k| / E_ref`` with the work of the held torques
    ``W_k = sum_{j<k} tau_j^T (q_{j+1} - q_j)`` (exact under zero-order hold). Under zero torque this
    is the plain energy drift; for a constant torque it is the drift of ``E - tau^T q``. Friction
    dissipates energy, so the metric is only meaningful without friction. Without gravity
    (``E_ref = 0``) the scale is the run's largest energy (see :func:`energy_scale`).

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0], [1.0])
    >>> r = Result(t=[0, 1], q=[[0.0], [1.0]], qd=[[0.0], [0.0]], tau=[[2.0], [2.0]],
    ...            series={"energy": [0.0, 2.0]}, arm=arm)
    >>> energy_drift_rel(r)
    0.0
    """
    a = arm if arm is not None else result.arm
    if a is None:
        raise ConfigError("energy_drift_rel needs the arm", key="arm")
    e = np.asarray(result["energy"])
    if result.tau is None:
        work = np.zeros_like(e)
    else:
        dw = np.sum(result.tau[:-1] * np.diff(result.q, axis=0), axis=1)
        work = np.concatenate([[0.0], np.cumsum(dw)])
    return float(np.max(np.abs(e - e[0] - work)) / energy_scale(a, e))


def static_drift(result: Result) -> float:
    """Largest distance from the start ``max_{t,i} |q_i(t) - q_i(0)|`` (rad).

    Examples
    --------
    >>> static_drift(Result(t=[0, 1], q=[[0.0, 1.0], [0.0, 1.5]], qd=[[0, 0], [0, 0]]))
    0.5
    """
    return float(np.max(np.abs(result.q - result.q[0])))


def regulation_metrics(result: Result, q_d: Any = None) -> dict[str, float]:
    """``steady_state_error``, ``settling_time``, ``overshoot``, ``torque_peak``, ``torque_rms``.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[0.0], [0.0]], tau=[[1.0], [0.0]])
    >>> sorted(regulation_metrics(r, [1.0]))
    ['overshoot', 'settling_time', 'steady_state_error', 'torque_peak', 'torque_rms']
    """
    return {
        "steady_state_error": steady_state_error(result, q_d),
        "settling_time": settling_time(result, q_d),
        "overshoot": overshoot(result, q_d),
        "torque_peak": torque_peak(result),
        "torque_rms": torque_rms(result),
    }


def tracking_metrics(result: Result, *, arm: PlanarArm | None = None) -> dict[str, float]:
    """``joint_error_max``, ``joint_error_rms``, ``task_error_max``, ``torque_peak``, ``torque_rms``.

    The task error is ``||f(q_d) - f(q)||`` unless the Result holds ``task_error`` or ``r_d``.

    Examples
    --------
    >>> arm = PlanarArm.from_bars([1.0], [1.0])
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], tau=[[1.0], [1.0]],
    ...            series={"q_d": [[0.0], [0.0]]}, arm=arm)
    >>> tracking_metrics(r)["task_error_max"]
    0.0
    """
    return {
        "joint_error_max": joint_error_max(result),
        "joint_error_rms": joint_error_rms(result),
        "task_error_max": task_error_max(result, arm=arm),
        "torque_peak": torque_peak(result),
        "torque_rms": torque_rms(result),
    }


def task_space_metrics(result: Result, *, arm: PlanarArm | None = None) -> dict[str, float]:
    """``task_error_max``, ``task_error_rms``, ``joint_error_rms`` (vs ``q_d`` if logged), ``wall_time_s``.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]],
    ...            series={"task_error": [0.0, 0.1]}, meta={"wall_time_s": 0.02})
    >>> task_space_metrics(r)["task_error_max"]
    0.1
    """
    out = {
        "task_error_max": task_error_max(result, arm=arm),
        "task_error_rms": task_error_rms(result, arm=arm),
        "joint_error_rms": joint_error_rms(result) if "q_d" in result else math.nan,
        "wall_time_s": wall_time_s(result),
    }
    if result.tau is not None:
        out["torque_peak"] = torque_peak(result)
        out["torque_rms"] = torque_rms(result)
    return out
