"""The HQP experiments meet the issue's goals: the two kinematic ones at full length (their whole tick is
compiled), the torque one on a short run (a Python controller around the compiled cascade)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import peintre
from peintre.experiments import registry


@pytest.fixture(scope="module")
def reg():
    return registry.load_all()


def test_ik_hqp_band_keeps_the_band_after_entry_and_the_circle_first(reg):
    out = reg["ik-hqp-band"].run(peintre.PlanarArm.default())  # the study's 10 s circle at 1 kHz
    m = out.metrics
    assert out.result.meta["engine"] == "compiled"
    assert m["band_fraction_after_entry"] == 1.0
    assert m["task_error_max_tracking"] <= 1e-6
    assert m["band_excess_after_entry_max"] <= 1e-9
    # the entry is a motion: the speed limit (the top level) holds at every sample
    assert m["slack_level1_max"] <= 1e-9 and m["speed_max"] <= 3.0 + 1e-9
    # the circle gives way only while the speed limit binds on the approach, never to the band: it is met
    # at every sample after its first 0.5 s
    assert m["top_task_give_way_fraction"] < 0.05 and m["levels_not_optimal_fraction"] == 0.0
    assert np.all(out.result["slack_level2"][out.result.t > 0.5] <= 1e-9)
    # once in the band it stays there, which the null-space gradient does not (the speed limit makes the HQP's
    # entry slower than the null-space run's, which has none: compare after each run's own entry)
    assert m["band_fraction_after_entry"] > m["nullspace_band_fraction_after_entry"]
    assert m["solve_wall_time_median_us"] > 0 and "hqp_solve_wall_time" in out.result.meta
    import peintre.viz as viz

    assert "band" in viz.figures_for(out.result)


def test_ik_hqp_limits_never_exceeds_a_limit(reg):
    out = reg["ik-hqp-limits"].run(peintre.PlanarArm.default())
    m = out.metrics
    assert out.result.meta["engine"] == "compiled"
    assert m["limit_violation_max"] <= 1e-9
    assert m["slack_level1_max"] <= 1e-9
    # from the study's start 1.5 m off the circle the 3 rad/s limit makes the circle give way, then recover
    assert 0.0 < m["slack_level2_fraction"] < 0.5
    assert m["task_error_max_after_give_way"] < 0.1
    assert any("gave way" in n for n in out.notes)
    q = out.result.q
    assert np.all(np.abs(q[:, 1:]) <= math.radians(150.0) + 1e-9)


def test_task_space_hqp_torque_stays_within_its_limits(reg):
    out = reg["task-space-hqp-torque"].run(peintre.PlanarArm.default(), duration=0.5)
    m = out.metrics
    assert m["torque_violation_max"] <= 1e-9
    assert m["top_task_give_way_fraction"] == 0.0 and not out.result.meta.get("warnings")
    lim = np.asarray(out.result.meta["tau_limit"])
    assert np.all(np.abs(out.result.tau) <= lim + 1e-9)
    assert m["clipped_saturated_fraction"] > 0  # the clipped law did hit the same limits
    assert {"slack_level1_max", "slack_level2_max", "slack_level3_max", "gravity_over_limit_fraction"} <= set(m)


def test_the_infeasible_torque_variant_warns_that_the_top_task_was_lost(reg):
    # at 60 % of the peak gravity alone exceeds the limits: the circle gives way most of the time
    out = reg["task-space-hqp-torque"].run(peintre.PlanarArm.default(), duration=3.0, torque_fraction=0.6)
    m = out.metrics
    assert m["torque_violation_max"] <= 1e-9
    assert m["top_task_give_way_fraction"] > 0.25
    assert any("the top task was lost" in w for w in out.result.meta["warnings"])
