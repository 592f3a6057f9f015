"""Every metric the study reports, in one place: its unit and a one-line definition.

The report shows both beside each metric (a legend under each table and a hover on the name); a metric
missing here is shown as "no definition" and a test runs the default study's experiments to check that
every key they emit is defined.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .resolution import LOST_TOL, MET_FROM_FRACTION, MET_TOL

__all__ = ["MetricInfo", "CATALOGUE", "describe", "MET_DEFINITION"]

#: The one definition of "met" used by every ``level{k}_fraction_met`` on the page.
MET_DEFINITION = (f"error at most {MET_TOL:g} (rad for a joint task), counted over the samples from "
                  f"{100 * MET_FROM_FRACTION:g} % of the run to its end")


@dataclass(frozen=True)
class MetricInfo:
    """A metric's unit (SI; ``"1"`` for a pure number, ``"fraction"`` for 0..1) and its definition."""

    unit: str
    definition: str


CATALOGUE: dict[str, MetricInfo] = {
    # kinematic runs
    "task_error_max": MetricInfo("m", "largest tip error max_t ||r_d(t) − f(q(t))|| over the whole run, "
                                      "the initial transient included"),
    "task_error_rms": MetricInfo("m", "root mean square of the tip error ||r_d − f(q)|| over the samples"),
    "task_error_final": MetricInfo("m", "tip error at the last sample"),
    "task_error_max_tracking": MetricInfo("m", "largest tip error over the second half of the run (the CLIK "
                                               "transient is over)"),
    "task_lost_fraction": MetricInfo("fraction", f"fraction of the second half of the run with the tip error above "
                                                 f"{LOST_TOL:g} m (the task lost)"),
    "joint_speed_max": MetricInfo("rad/s", "largest joint speed max_{t,i} |q̇_i| over the samples"),
    "joint_path_length": MetricInfo("rad", "length of the path in joint space Σ_k ||q_{k+1} − q_k||"),
    "manipulability_min": MetricInfo("m²", "smallest manipulability sqrt(det(J Jᵀ)) met"),
    "jacobian_cond_max": MetricInfo("1", "largest condition number σ_max/σ_min of the matrix inverted "
                                         "(J, or J_A for augmentation; for priority the largest over the levels, "
                                         "and a one-row level always has 1: see sigma_min_level*)"),
    "cyclicity": MetricInfo("rad", "||q(T) − q(0)|| after one closed turn (angle differences wrapped)"),
    "start_error": MetricInfo("m", "tip error at t = 0 (the residual of the IK that put the start on the path)"),
    "drift_max": MetricInfo("m", "largest change of the tip error from its start value, K = 0 (integration "
                                 "drift of the plan)"),
    "drift_max_check": MetricInfo("m", "the same drift when the plan is integrated with the check integrator "
                                       "(explicit Euler) at the same step"),
    "drift_max_discrete": MetricInfo("m", "largest tip error of the course report's update q ← q + J#(r_d − f(q)) "
                                          "at its samples, one per report_step"),
    # dynamics
    "energy_drift_rel": MetricInfo("1", "largest violation of the energy balance, relative to "
                                        "E_ref = Σ m_i |g| Σ l_i"),
    "energy_dissipated_rel": MetricInfo("1", "largest change of the total energy relative to E_ref, on an arm "
                                             "with joint friction (dissipation, not integration error)"),
    "energy_drift_rel_at_q_star": MetricInfo("1", "energy drift of the run started at q* (relative to E_ref)"),
    "qd_max": MetricInfo("rad/s", "largest joint speed reached"),
    "tip_drop": MetricInfo("m", "height lost by the tip: y(0) − min_t y(t)"),
    "static_drift": MetricInfo("rad", "largest distance from the start max_{t,i} |q_i(t) − q_i(0)| of the run "
                                      "started at q*"),
    "motion_from_q0": MetricInfo("rad", "largest distance from the start max_{t,i} |q_i(t) − q_i(0)| of the run "
                                        "started at q0"),
    # regulation
    "steady_state_error": MetricInfo("rad", "norm of the final joint error ||q_d − q(T)||"),
    "steady_state_error_predicted": MetricInfo("rad", "||q_d − q_eq|| with q_eq solving the static balance "
                                                      "K_p (q_d − q) = G(q)"),
    "steady_state_error_first_order": MetricInfo("rad", "first-order prediction ||K_p⁻¹ G(q_d)||"),
    "settling_time": MetricInfo("s", "time after which every joint stays within 2 % of its step (or 1e-3 rad) "
                                     "of its final value"),
    "overshoot": MetricInfo("fraction", "largest excursion beyond the final value, as a fraction of the "
                                        "commanded step (the largest over the joints)"),
    "torque_peak": MetricInfo("N m", "largest applied torque max_{t,i} |τ_i|"),
    "torque_rms": MetricInfo("N m", "root mean square of the torque over samples and joints"),
    # tracking
    "joint_error_max": MetricInfo("rad", "largest single-joint error max_{t,i} |q_d,i − q_i|"),
    "joint_error_rms": MetricInfo("rad", "root mean square of the joint error over every sample and every joint "
                                         "(all entries of q_d − q)"),
    "joint_error_max_exact_model": MetricInfo("rad", "joint_error_max of the same controller when the plant "
                                                     "matches its model (no payload)"),
    "degradation": MetricInfo("1", "joint_error_max with the unknown payload / joint_error_max with the exact "
                                   "model"),
    # strict hierarchies (HQP)
    "band_fraction": MetricInfo("fraction", "fraction of the samples with every band joint within the band "
                                            "(to 1e-9 rad)"),
    "band_entry_time": MetricInfo("s", "first time every band joint is inside the band"),
    "band_fraction_after_entry": MetricInfo("fraction", "fraction of the samples from the band entry on with every "
                                                        "band joint inside the band"),
    "band_excess_after_entry_max": MetricInfo("rad", "largest excess of a band joint beyond the band after the "
                                                     "entry"),
    "task_error_max_after_entry": MetricInfo("m", "largest tip error from the band entry on"),
    "task_error_max_after_give_way": MetricInfo("m", "largest tip error after the last sample where a level gave "
                                                     "way"),
    "nullspace_band_fraction": MetricInfo("fraction", "band_fraction of the null-space projection run from the "
                                                      "same start (the soft version of the band)"),
    "nullspace_band_fraction_after_entry": MetricInfo("fraction", "band_fraction_after_entry of that null-space "
                                                                  "run"),
    "position_limit_violation_max": MetricInfo("rad", "largest excess over a joint position limit at any sample"),
    "speed_limit_violation_max": MetricInfo("rad/s", "largest excess over a joint speed limit at any sample"),
    "limit_violation_max": MetricInfo("rad or rad/s", "the larger of the position and speed limit excesses"),
    "torque_violation_max": MetricInfo("N m", "largest excess of the applied torque over its limit"),
    "torque_limit_min": MetricInfo("N m", "smallest torque limit over the joints"),
    "unconstrained_task_error_max": MetricInfo("m", "largest tip error of the same law without torque limits"),
    "gravity_share_of_peak_max": MetricInfo("fraction", "largest share of gravity |G_i(q)| in the unconstrained "
                                                        "run's peak torque of a joint"),
    "gravity_over_limit_fraction": MetricInfo("fraction", "fraction of the ticks where gravity alone exceeds a "
                                                          "torque limit"),
    "clipped_task_error_max": MetricInfo("m", "largest tip error of the one-layer law with its torques clipped "
                                              "to the limits"),
    "clipped_task_error_rms": MetricInfo("m", "root mean square tip error of that clipped law"),
    "clipped_saturated_fraction": MetricInfo("fraction", "fraction of the ticks where the clipped law saturated"),
    "solve_wall_time_mean_us": MetricInfo("µs", "mean wall-clock time of one hierarchy solve"),
    "solve_wall_time_median_us": MetricInfo("µs", "median wall-clock time of one hierarchy solve"),
    "solve_wall_time_p99_us": MetricInfo("µs", "99th percentile of the wall-clock time of one hierarchy solve"),
    "qp_per_solve_mean": MetricInfo("1", "mean number of QPs solved per hierarchy"),
    # time and provenance
    "wall_time_s": MetricInfo("s", "wall-clock time of the run (without compilation when compile_time_s is "
                                   "given)"),
    "levels_not_optimal_fraction": MetricInfo("fraction", "fraction of the hierarchy's solves where some level "
                                                           "ended without its optimum (iteration limit, failure)"),
    "top_task_give_way_fraction": MetricInfo("fraction", "fraction of the samples where the hierarchy's top task "
                                                          "gave way (slack above 1e-9); above 25 % the run warns"),
    "speed_max": MetricInfo("rad/s", "largest joint speed at any sample"),
    "compile_time_s": MetricInfo("s", "time spent compiling the kernels before the run (numba JIT, first use "
                                      "in a process)"),
}

_PATTERNS: tuple[tuple[re.Pattern[str], str, str], ...] = (
    (re.compile(r"^level(\d+)_error_rms$"), "rad", "root mean square of the level-{0} task error over the run"),
    (re.compile(r"^level(\d+)_fraction_met$"), "fraction",
     "fraction of the window where level {0} is met: " + MET_DEFINITION),
    (re.compile(r"^sigma_min_level(\d+)$"), "1",
     "smallest singular value over the run of the matrix inverted at level {0} (J_k P_(k−1)); its "
     "pseudo-inverse amplifies by 1/σ_min"),
    (re.compile(r"^cond_max_level(\d+)$"), "1",
     "largest condition number of the matrix inverted at level {0} (1 for a one-row level)"),
    (re.compile(r"^slack_level(\d+)_max$"), "task units",
     "largest slack of level {0} of the strict hierarchy (how far that level gave way)"),
    (re.compile(r"^slack_level(\d+)_fraction$"), "fraction",
     "fraction of the samples where level {0} gave way (slack above 1e-9)"),
    (re.compile(r"^level(\d+)_(solved|infeasible|ill_posed|iteration_limit|failed|not_reached)_fraction$"),
     "fraction", "fraction of the hierarchy's solves where level {0} ended with status {1} "
                 "(peintre.redundancy.LevelStatus)"),
    (re.compile(r"^band_fraction_(\w+)$"), "fraction",
     "fraction of the samples with every joint of {0} inside the ±10° band (angles wrapped)"),
)


def describe(key: str) -> MetricInfo | None:
    """The unit and definition of a metric key, or ``None`` when the catalogue does not know it.

    Examples
    --------
    >>> describe("joint_error_rms").unit
    'rad'
    >>> describe("level3_fraction_met").definition.startswith("fraction of the window where level 3")
    True
    >>> describe("no_such_metric") is None
    True
    """
    info = CATALOGUE.get(key)
    if info is not None:
        return info
    for pat, unit, text in _PATTERNS:
        m = pat.match(key)
        if m:
            return MetricInfo(unit, text.format(*m.groups()))
    return None
