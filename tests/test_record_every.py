"""``record_every`` of simulate and simulate_kinematic: the rows of a thinned run are the rows of the full run.

Checked bit for bit in both engines and both loops (the compiled loop and the Python loop of simulate, the
compiled and the Python CLIK), including the last sample, a partial run and the metrics that stay exact.
"""

from __future__ import annotations

import numpy as np
import pytest

import peintre
from peintre.errors import SimulationDiverged
from peintre.ik import solve_ik
from peintre.simulation.recording import recorded_rows, recorded_ticks
from peintre.tasks import EndEffectorTask

ARM = peintre.PlanarArm.default()
HORIZONTAL = [0.0, 0.0, 0.0, 0.0]
EVERY = 7  # 0.3 s at 1 kHz: 300 ticks, not a multiple of 7 (the last sample is its own row)


def _same_rows(full: peintre.Result, thin: peintre.Result, every: int) -> None:
    ticks = recorded_ticks(full.n_samples - 1, every)
    assert thin.n_samples == ticks.shape[0]
    np.testing.assert_array_equal(thin.t, full.t[ticks])
    for name in ("q", "qd", "qdd", "tau"):
        a, b = getattr(full, name), getattr(thin, name)
        if a is not None:
            np.testing.assert_array_equal(b, a[ticks], err_msg=name)
    assert sorted(thin.series) == sorted(full.series)
    for name, values in full.series.items():
        np.testing.assert_array_equal(thin[name], np.asarray(values)[ticks], err_msg=name)


def _spline_controller() -> peintre.ComputedTorque:
    return peintre.ComputedTorque(peintre.JointSpline(HORIZONTAL, [0.5, -0.3, 0.2, 0.1], 0.3))


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_simulate_rows_are_those_of_the_full_run(engine: str) -> None:
    full = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=_spline_controller(), engine=engine)
    thin = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=_spline_controller(), engine=engine,
                            record_every=EVERY)
    _same_rows(full, thin, EVERY)
    assert thin.t[-1] == full.t[-1] and thin.n_samples == recorded_rows(300, EVERY) == 44
    assert thin.meta["record_every"] == EVERY and full.meta["record_every"] == 1


@pytest.mark.allow_infeasible("torque", "gains")
def test_simulate_python_law_and_the_compiled_loop_agree_when_thinned() -> None:
    ctrl = peintre.PD([0.3, -0.2, 0.1, 0.0], gains=(200.0, 10.0), tau_max=30.0)
    compiled = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=ctrl, record_every=EVERY)
    law = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=ctrl, record_every=EVERY, engine="python")
    assert compiled.meta["engine"] == "compiled" and law.meta["engine"] == "python"
    np.testing.assert_array_equal(compiled.q, law.q)
    np.testing.assert_array_equal(compiled.tau, law.tau)
    full = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=ctrl)
    _same_rows(full, compiled, EVERY)
    # saturation is counted at every tick, whatever is recorded
    assert compiled.meta["saturated_fraction"] == full.meta["saturated_fraction"] > 0


def test_simulate_task_space_two_layer_rows_with_the_desired_tip() -> None:
    circle = peintre.Circle((0.5, 0.5), 0.3, 0.2)
    q0 = solve_ik(ARM, circle.evaluate(0.0)[0], [0.5] * 4).q
    ctrl = peintre.TaskSpaceTwoLayer(circle)
    full = peintre.simulate(ARM, q0, None, 0.2, controller=ctrl, dt=5e-4)
    thin = peintre.simulate(ARM, q0, None, 0.2, controller=ctrl, dt=5e-4, record_every=3)
    _same_rows(full, thin, 3)
    assert "r_d" in thin.series


def test_adaptive_constant_torque_rows_and_exact_energy_balance() -> None:
    tau = [1.0, 0.0, 0.0, 0.0]
    full = peintre.simulate(ARM, HORIZONTAL, None, 0.1, controller=tau, integrator="dop853")
    thin = peintre.simulate(ARM, HORIZONTAL, None, 0.1, controller=tau, integrator="dop853", record_every=EVERY)
    _same_rows(full, thin, EVERY)
    # a constant torque: the work telescopes, so the balance is computed (over the recorded samples)
    assert 0 <= thin.meta["energy_drift_rel"] <= full.meta["energy_drift_rel"]


def test_energy_balance_is_left_out_when_the_torque_varies_between_samples() -> None:
    thin = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=_spline_controller(), record_every=EVERY)
    assert "energy_drift_rel" not in thin.meta
    full = peintre.simulate(ARM, HORIZONTAL, None, 0.3, controller=_spline_controller())
    assert full.meta["energy_drift_rel"] < 1e-6


def test_divergence_is_found_at_the_same_tick_and_the_partial_rows_are_the_full_ones() -> None:
    ctrl = peintre.PD(HORIZONTAL, gains=(1e4, 0.0))  # diverges at t = 0.017 s
    with peintre.simulation.plan.allow("gains"):
        with pytest.raises(SimulationDiverged) as full:
            peintre.simulate(ARM, [0.1] * 4, None, 0.3, controller=ctrl)
        with pytest.raises(SimulationDiverged) as thin:
            peintre.simulate(ARM, [0.1] * 4, None, 0.3, controller=ctrl, record_every=EVERY)
    assert thin.value.time == full.value.time and str(thin.value) == str(full.value)
    a, b = full.value.result, thin.value.result
    assert b.t[-1] == a.t[-1]  # the last healthy tick is kept
    _same_rows(a, b, EVERY)


def _kinematic(**kw) -> peintre.Result:  # noqa: ANN003
    circle = peintre.Circle((0.5, 0.5), 0.5, 0.3)
    q0 = solve_ik(ARM, circle.evaluate(0.0)[0], [0.5] * 4).q
    return peintre.simulate_kinematic(ARM, EndEffectorTask(circle, gain=10.0), q0, dt=1e-3, **kw)


@pytest.mark.parametrize("engine", ["compiled", "python"])
@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_kinematic_rows_are_those_of_the_full_run(engine: str, integrator: str) -> None:
    full = _kinematic(engine=engine, integrator=integrator)
    thin = _kinematic(engine=engine, integrator=integrator, record_every=EVERY)
    assert thin.meta["engine"] == engine
    _same_rows(full, thin, EVERY)
    assert thin.t[-1] == pytest.approx(0.3) and thin.meta["record_every"] == EVERY


def test_kinematic_engines_agree_when_thinned() -> None:
    a, b = _kinematic(engine="compiled", record_every=EVERY), _kinematic(engine="python", record_every=EVERY)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.t, b.t)


def test_kinematic_adaptive_rows_are_those_of_the_full_run() -> None:
    full = _kinematic(integrator="rk45")
    thin = _kinematic(integrator="rk45", record_every=EVERY)
    _same_rows(full, thin, EVERY)


def test_every_larger_than_the_run_keeps_the_first_and_last_sample_and_warns() -> None:
    res = peintre.simulate(ARM, HORIZONTAL, None, 0.05, record_every=10**6)
    full = peintre.simulate(ARM, HORIZONTAL, None, 0.05)
    assert res.n_samples == 2 and res.t.tolist() == [0.0, full.t[-1]]
    np.testing.assert_array_equal(res.q, full.q[[0, -1]])
    assert any("exceeds the run" in w for w in res.meta["warnings"])
    kin = _kinematic(record_every=10**6)
    assert kin.n_samples == 2 and any("exceeds the run" in w for w in kin.meta["warnings"])


def test_plan_memory_follows_record_every() -> None:
    plan = peintre.simulation.plan
    full = plan.plan_dynamic(ARM, 100.0, 1e-3, 1e-3, 1, 100_000)
    thin = plan.plan_dynamic(ARM, 100.0, 1e-3, 1e-3, 1, 100_000, record_every=100)
    assert thin.samples == 1001 and full.samples == 100_001
    # the grid t (K, and its integer index) stays per tick; the recorded series shrink 100 times
    assert thin.bytes == pytest.approx(16 * 100_001 + (full.bytes - 16 * 100_001) / 100, rel=1e-3)
    # the Python CLIK: only the grid stays; the compiled CLIK also keeps its half-step path table, whose
    # evaluation (a transient) then dominates
    kin_full = plan.plan_kinematic(ARM, 1, 100_000, 1e-3, compiled=False)
    kin_thin = plan.plan_kinematic(ARM, 1, 100_000, 1e-3, compiled=False, record_every=100)
    assert kin_thin.bytes == pytest.approx(16 * 100_001 + (kin_full.bytes - 16 * 100_001) / 100, rel=1e-3)
    compiled = plan.plan_kinematic(ARM, 1, 100_000, 1e-3, record_every=100)
    assert compiled.bytes == 16 * 100_001 + 64 * 100_001 + compiled.transient[1] and compiled.samples == 1001
    assert "transient" in compiled.describe()
