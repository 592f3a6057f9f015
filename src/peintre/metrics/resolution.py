"""Metrics of a kinematic (CLIK) run, computed from its :class:`~peintre.results.Result`.

Each function takes a Result with the series a kinematic simulation writes (``task_error``,
``cond``, ``manipulability``, ``level2_error``, ...) and returns a float in SI units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..results import Result

__all__ = [
    "task_error_max",
    "task_error_rms",
    "task_error_final",
    "task_error_max_tracking",
    "joint_speed_max",
    "joint_path_length",
    "band_fraction",
    "orientation_error_max",
    "orientation_error_max_tracking",
    "band_metric_name",
    "manipulability_min",
    "jacobian_cond_max",
    "cyclicity",
    "level_error_rms",
    "level_error_fraction_met",
    "kinematic_metrics",
    "MET_TOL",
    "MET_FROM_FRACTION",
    "LOST_TOL",
    "task_lost_fraction",
]


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def task_error_max(result: Result) -> float:
    """Largest tip position error ``max_t ||r_d - r||`` (m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], series={"task_error": [0.3, 0.1]})
    >>> task_error_max(r)
    0.3
    """
    return float(np.max(result["task_error"]))


def task_error_rms(result: Result) -> float:
    """Root mean square of the tip position error over the samples (m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.0]], qd=[[0.0], [0.0]], series={"task_error": [0.3, 0.4]})
    >>> round(task_error_rms(r), 6)
    0.353553
    """
    return _rms(np.asarray(result["task_error"]))


def task_error_final(result: Result) -> float:
    """Tip position error at the last sample (m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[2.0], [-3.0]],
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2],
    ...                    "level2_error": [0.0, 0.2]})
    >>> task_error_final(r)
    0.1
    """
    return float(result["task_error"][-1])


def orientation_error_max(result: Result) -> float:
    """Largest orientation error ``|log(R_d R^T)|`` of a spatial pose task (rad), series ``orientation_error``.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0]] * 2, qd=[[0.0]] * 2, series={"orientation_error": [0.3, 0.1]})
    >>> orientation_error_max(r)
    0.3
    """
    return float(np.max(result["orientation_error"]))


def orientation_error_max_tracking(result: Result, *, from_fraction: float = 0.5) -> float:
    """Largest orientation error over the second half of the run (rad), as :func:`task_error_max_tracking`.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0], q=[[0.0]] * 3, qd=[[0.0]] * 3, series={"orientation_error": [1.0, 0.2, 0.1]})
    >>> orientation_error_max_tracking(r)
    0.2
    """
    t = result.t
    start = t[0] + from_fraction * (t[-1] - t[0])
    return float(np.max(np.asarray(result["orientation_error"])[t >= start]))


def task_error_max_tracking(result: Result, *, from_fraction: float = 0.5) -> float:
    """Largest tip error over the second half of the run (m), once the CLIK transient is long gone.

    Parameters
    ----------
    result : Result
    from_fraction : float, optional
        Start of the window as a fraction of the duration. Default 0.5.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0], q=[[0.0]] * 3, qd=[[0.0]] * 3, series={"task_error": [1.0, 0.2, 0.1]})
    >>> task_error_max_tracking(r)
    0.2
    """
    t = result.t
    start = t[0] + from_fraction * (t[-1] - t[0])
    return float(np.max(np.asarray(result["task_error"])[t >= start]))


def joint_speed_max(result: Result) -> float:
    """Largest joint speed ``max_{t,i} |qd_i|`` (rad/s).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[2.0], [-3.0]],
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2],
    ...                    "level2_error": [0.0, 0.2]})
    >>> joint_speed_max(r)
    3.0
    """
    return float(np.max(np.abs(result.qd)))


def joint_path_length(result: Result) -> float:
    """Length of the path in joint space, ``sum_k ||q_{k+1} - q_k||`` (rad).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0], q=[[0.0, 0.0], [3.0, 4.0], [3.0, 4.0]], qd=[[0.0, 0.0]] * 3)
    >>> joint_path_length(r)
    5.0
    """
    return float(np.sum(np.linalg.norm(np.diff(result.q, axis=0), axis=-1)))


def band_fraction(result: Result, *, joints: Sequence[int] = (0, 3), band_deg: float = 10.0) -> float:
    """Fraction of the samples with every chosen joint inside ``+-band_deg`` (angles wrapped to [-pi, pi)).

    Examples
    --------
    >>> import math
    >>> r = Result(t=[0.0, 1.0], q=[[0.0, 0.0], [math.radians(15), 0.0]], qd=[[0.0, 0.0]] * 2)
    >>> band_fraction(r, joints=[0, 1])
    0.5
    """
    q = _wrap(np.asarray(result.q)[:, list(joints)])
    inside = np.all(np.abs(q) <= math.radians(band_deg), axis=1)
    return float(np.mean(inside))


def band_metric_name(joints: Sequence[int]) -> str:
    """The name of the band metric over ``joints`` (0-based), naming them 1-based as the study does.

    Examples
    --------
    >>> band_metric_name([0, 3]), band_metric_name([0, 6])
    ('band_fraction_q1_q4', 'band_fraction_q1_q7')
    """
    return "band_fraction_" + "_".join(f"q{int(j) + 1}" for j in joints)


# Alike on purpose: each metric is one documented function with a doctest on a small Result; the frame
# repeats, the measure does not.
def manipulability_min(result: Result) -> float:
    """Smallest manipulability ``sqrt(det(J J^T))`` met (m^2).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[2.0], [-3.0]],
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2],
    ...                    "level2_error": [0.0, 0.2]})
    >>> manipulability_min(r)
    0.2
    """
    return float(np.min(result["manipulability"]))


def jacobian_cond_max(result: Result) -> float:
    """Largest condition number of the matrix actually inverted (the extended one for augmentation).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[2.0], [-3.0]],
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2],
    ...                    "level2_error": [0.0, 0.2]})
    >>> jacobian_cond_max(r)
    5.0
    """
    return float(np.max(result["cond"]))


def cyclicity(result: Result) -> float:
    """``||q(T) - q(0)||`` (rad, differences wrapped): 0 when one closed turn of the task brings the joints back.

    Examples
    --------
    >>> import math
    >>> r = Result(t=[0.0, 1.0], q=[[0.0, 0.0], [2 * math.pi, 0.5]], qd=[[0.0, 0.0]] * 2)
    >>> round(cyclicity(r), 12)
    0.5
    """
    return float(np.linalg.norm(_wrap(result.q[-1] - result.q[0])))


def level_error_rms(result: Result, level: int) -> float:
    """RMS of the error of a lower level (``level2_error``, ``level3_error``, ...) (task units).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0], [0.5]], qd=[[2.0], [-3.0]],
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2],
    ...                    "level2_error": [0.0, 0.2]})
    >>> round(level_error_rms(r, 2), 6)
    0.141421
    """
    return _rms(np.asarray(result[f"level{level}_error"]))


#: The one definition of "met" for a lower level: error at most MET_TOL (rad or task units) ...
MET_TOL = 1e-3
#: ... over the window from this fraction of the run to its end (the second half: the CLIK transient is over).
MET_FROM_FRACTION = 0.5


#: A tip error above LOST_TOL (m) counts as the task lost (:func:`task_lost_fraction`).
LOST_TOL = 1e-2


def task_lost_fraction(result: Result, *, tol: float = LOST_TOL, from_fraction: float = 0.5) -> float:
    """Fraction of the samples of the second half of the run where the tip error exceeds ``tol`` (m).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0, 3.0], q=[[0.0]] * 4, qd=[[0.0]] * 4, series={"task_error": [1.0, 1.0, 0.5, 0.0]})
    >>> task_lost_fraction(r)
    0.5
    """
    t = result.t
    start = t[0] + from_fraction * (t[-1] - t[0])
    err = np.asarray(result["task_error"])[t >= start]
    return float(np.mean(err > tol)) if err.size else float("nan")


def level_error_fraction_met(result: Result, level: int, *, tol: float = MET_TOL,
                             from_fraction: float = MET_FROM_FRACTION) -> float:
    """Fraction of the samples of the second half of the run where a lower level is met to ``tol``.

    Parameters
    ----------
    result : Result
    level : int
        2 for ``level2_error``, 3 for ``level3_error``, ...
    tol : float, optional
        Error below which the level counts as met (task units). Default 1e-3.
    from_fraction : float, optional
        Start of the window as a fraction of the duration. Default 0.5 (the CLIK transient is over).

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0, 2.0, 3.0], q=[[0.0]] * 4, qd=[[0.0]] * 4,
    ...            series={"level2_error": [1.0, 1.0, 0.0, 0.5]})
    >>> level_error_fraction_met(r, 2)
    0.5
    """
    t = result.t
    start = t[0] + from_fraction * (t[-1] - t[0])
    err = np.asarray(result[f"level{level}_error"])[t >= start]
    return float(np.mean(err <= tol)) if err.size else float("nan")


def kinematic_metrics(result: Result, *, band_joints: Sequence[int] = (0, 3), band_deg: float = 10.0) -> dict[str, Any]:
    """Every metric of a kinematic run, by its name in ``metrics.json``.

    Parameters
    ----------
    result : Result
        A kinematic run (series ``task_error``, optionally ``level2_error``..., ``cond``, ``manipulability``).
    band_joints : sequence of int, optional
        Joints (0-based) whose time inside the band is measured; the metric is named after them
        (:func:`band_metric_name`: ``band_fraction_q1_q4`` for the default q1 and q4).
    band_deg : float, optional
        Half-width of the band (degrees). Default 10.

    Returns
    -------
    dict
        ``task_error_max``, ``task_error_rms``, ``task_error_final``, ``task_error_max_tracking`` (m),
        ``joint_speed_max`` (rad/s), ``joint_path_length`` (rad), ``band_fraction_q<i>_q<j>...`` (the watched joints),
        ``manipulability_min`` (m^2), ``jacobian_cond_max``, ``cyclicity`` (rad), and
        ``level2_error_rms``, ``level3_error_rms``, ... and ``level2_fraction_met``, ... (the fraction of the
        second half where the level is met to 1e-3) when the run has lower levels; ``sigma_min_level1``,
        ``cond_max_level1``, ... (smallest singular value and largest condition number of the matrix inverted at
        each level) when the run logs them.

    Examples
    --------
    >>> r = Result(t=[0.0, 1.0], q=[[0.0, 0.0], [0.1, 0.0]], qd=[[0.0, 0.0]] * 2,
    ...            series={"task_error": [0.3, 0.1], "cond": [2.0, 5.0], "manipulability": [0.4, 0.2]})
    >>> sorted(kinematic_metrics(r, band_joints=[0, 1]))[:4]
    ['band_fraction_q1_q2', 'cyclicity', 'jacobian_cond_max', 'joint_path_length']
    """
    out: dict[str, Any] = {}
    if "task_error" in result:
        out.update(
            task_error_max=task_error_max(result),
            task_error_rms=task_error_rms(result),
            task_error_final=task_error_final(result),
            task_error_max_tracking=task_error_max_tracking(result),
            task_lost_fraction=task_lost_fraction(result),
        )
    if "orientation_error" in result:  # a spatial pose task: its orientation part (rad)
        out.update(orientation_error_max=orientation_error_max(result),
                   orientation_error_max_tracking=orientation_error_max_tracking(result))
    out.update(joint_speed_max=joint_speed_max(result), joint_path_length=joint_path_length(result))
    out[band_metric_name(band_joints)] = band_fraction(result, joints=band_joints, band_deg=band_deg)
    if "manipulability" in result:
        out["manipulability_min"] = manipulability_min(result)
    if "cond" in result:
        out["jacobian_cond_max"] = jacobian_cond_max(result)
    out["cyclicity"] = cyclicity(result)
    level = 1
    while f"sigma_min_level{level}" in result:  # the matrix inverted at each level (priority)
        out[f"sigma_min_level{level}"] = float(np.min(result[f"sigma_min_level{level}"]))
        out[f"cond_max_level{level}"] = float(np.max(result[f"cond_level{level}"]))
        level += 1
    level = 2
    while f"level{level}_error" in result:
        out[f"level{level}_error_rms"] = level_error_rms(result, level)
        out[f"level{level}_fraction_met"] = level_error_fraction_met(result, level)
        level += 1
    return out
