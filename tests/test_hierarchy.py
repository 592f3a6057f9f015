"""Strict hierarchies with inequalities: properties on random hierarchies, the resolvers and loops.

The exactness of the cascade against independent references is in tests/test_hqp_exact.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import peintre
from hqp_cases import hierarchy
from peintre.errors import ConfigError, ShapeError
from peintre.redundancy import (
    HierarchicalQP,
    JointBand,
    JointLimits,
    Level,
    QPSolver,
    TaskPriority,
    solve_hierarchy,
)
from peintre.redundancy.hierarchy import HierarchySession, level_violation

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True)


hierarchies = st.builds(lambda seed, n, L, feasible: hierarchy(seed, n, L, 2.0, feasible, row_scales=False),
                        st.integers(0, 2**31 - 1), st.integers(2, 12), st.integers(1, 5), st.booleans())


# -- properties -------------------------------------------------------------------------------------------
@SETTINGS
@given(hierarchies)
def test_higher_slacks_unchanged_when_lower_levels_are_added(levels):
    full = solve_hierarchy(levels)
    for k in range(1, len(levels)):
        part = solve_hierarchy(levels[:k])
        assert np.allclose(part.slack_norms, full.slack_norms[:k], rtol=0.0, atol=1e-9)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 12), st.integers(1, 5))
def test_feasible_hierarchies_hold_every_level(seed, n, n_levels):
    levels = hierarchy(seed, n, n_levels, 2.0, feasible=True, row_scales=False)
    res = solve_hierarchy(levels)
    for lev in levels:
        r, v = level_violation(lev, res.x)
        assert np.all(np.abs(r) <= 1e-9) and np.all(v <= 1e-9)
    assert max(res.slack_norms) <= 1e-9


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 12), st.integers(1, 5))
def test_equality_only_hierarchies_equal_task_priority(seed, n, n_levels):
    rng = np.random.default_rng(seed)
    pairs = [(rng.normal(size=(int(rng.integers(1, 4)), n)), None) for _ in range(n_levels)]
    pairs = [(J, rng.normal(size=J.shape[0])) for J, _ in pairs]
    qd, _ = TaskPriority().velocity(pairs)
    res = solve_hierarchy([Level(A=J, b=v) for J, v in pairs])
    assert np.max(np.abs(res.x - qd)) <= 1e-9


def test_a_lower_level_never_overrides_a_hard_bound():
    # x1 <= 1 on top; x1 + x2 = 4 then x1 - x2 = 0 (infeasible together with the bound)
    res = solve_hierarchy([Level(C=[[1.0, 0.0]], upper=[1.0]), Level(A=[[1.0, 1.0]], b=[4.0]),
                           Level(A=[[1.0, -1.0]], b=[0.0])])
    assert np.allclose(res.x, [1.0, 3.0], atol=1e-12)
    assert res.slack_norms[:2] == pytest.approx((0.0, 0.0), abs=1e-12)
    assert res.slack_norms[2] == pytest.approx(2.0, abs=1e-9)
    assert res.active[0].tolist() == [0]


def test_an_infeasible_inequality_level_minimises_its_violation():
    # x >= 2 and x <= 1 on the same level: the least-squares compromise x = 1.5
    res = solve_hierarchy([Level(C=[[1.0], [1.0]], lower=[2.0, -np.inf], upper=[np.inf, 1.0])])
    assert res.x[0] == pytest.approx(1.5, abs=1e-9)
    assert res.slack_norms[0] == pytest.approx(math.sqrt(0.5), abs=1e-9)


def test_warm_start_gives_the_same_solution():
    levels = hierarchy(11, 5, 3, 2.0, feasible=False, row_scales=False)
    cold = solve_hierarchy(levels)
    session = HierarchySession()
    session.solve(hierarchy(12, 5, 3, 2.0, feasible=False, row_scales=False))
    warm = session.solve(levels)
    assert np.max(np.abs(cold.x - warm.x)) <= 1e-8
    assert len(session.solve_times) == 2 and session.timing()["solves"] == 2.0


def test_bad_levels_are_refused_by_name():
    with pytest.raises(ShapeError, match="A and b"):
        Level(A=[[1.0]])
    with pytest.raises(ShapeError, match="columns"):
        solve_hierarchy([Level(A=[[1.0, 0.0]], b=[1.0]), Level(A=[[1.0]], b=[1.0])])
    with pytest.raises(ShapeError, match=r"A\[0, 0\] is nan"):
        Level(A=[[np.nan]], b=[1.0])
    with pytest.raises(ConfigError, match="solver"):
        solve_hierarchy([Level(A=[[1.0]], b=[1.0])], solver="cplex")
    assert QPSolver("compiled") is QPSolver.COMPILED


# -- the velocity-level resolver -----------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_the_damper_keeps_euler_steps_inside_the_limits(engine):
    arm = peintre.PlanarArm.default().replace(q_min=[-0.5] * 4, q_max=[0.5] * 4, qd_max=[2.0] * 4)
    circle = peintre.Circle((0.5, 0.5), 0.5, 1.0)
    tasks = [JointLimits.from_arm(arm, gain=100.0), peintre.EndEffectorTask(circle, gain=50.0)]
    res = peintre.simulate_kinematic(arm, tasks, [0.4, 0.4, 0.4, 0.4], resolver=HierarchicalQP(), dt=1e-3,
                                     duration=0.3, integrator="euler", engine=engine)
    assert res.meta["engine"] == engine
    assert np.all(res.q <= 0.5 + 1e-9) and np.all(res.q >= -0.5 - 1e-9)
    assert np.all(np.abs(res.qd) <= 2.0 + 1e-9)


def _limits_stack():
    arm = peintre.PlanarArm.default().replace(q_min=[-math.inf] + [-2.6] * 3, q_max=[math.inf] + [2.6] * 3,
                                              qd_max=[3.0] * 4)
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0)
    return arm, [JointLimits.from_arm(arm), peintre.EndEffectorTask(circle, gain=1000.0),
                 peintre.JointTask(3, math.pi / 2, gain=10.0), peintre.JointTask(0, 0.0, gain=10.0)]


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_the_compiled_loop_equals_the_python_loop(integrator):
    # the study's 4-level stack from 1.5 m off the circle: the limits bind, the circle gives way. The Python
    # loop builds the levels with the tasks' own Python code and solves them through solve_hierarchy.
    arm, tasks = _limits_stack()
    q0 = [math.pi / 6] * 4
    fast, ref = HierarchicalQP(), HierarchicalQP()
    a = peintre.simulate_kinematic(arm, tasks, q0, resolver=fast, duration=0.05, integrator=integrator)
    b = peintre.simulate_kinematic(arm, tasks, q0, resolver=ref, duration=0.05, integrator=integrator,
                                   engine="python")
    assert (a.meta["engine"], b.meta["engine"]) == ("compiled", "python")
    assert np.max(np.abs(a.q - b.q)) <= 1e-9 and np.max(np.abs(a.qd - b.qd)) <= 1e-9
    solves = a.n_samples if integrator == "euler" else None
    if solves:
        assert len(fast.session.slacks) == len(ref.session.slacks) == solves
        assert np.max(np.abs(np.array(fast.session.slacks) - np.array(ref.session.slacks))) <= 1e-9
        assert max(np.array(fast.session.slacks)[:, 1]) > 1e-3  # the circle did give way: the cascade was tested
        assert fast.session.statuses == ref.session.statuses
        assert fast.session.status_counts()["level2_infeasible_fraction"] > 0.5
    for key in ("task_error", "sigma_min", "cond"):
        assert np.allclose(a[key], b[key], rtol=1e-9, atol=1e-12)
    assert fast.timing()["solves"] == a.n_samples and fast.timing()["solve_wall_time_median_us"] > 0


def test_the_engine_rule_for_the_hqp_resolver():
    arm = peintre.PlanarArm.default()
    task = peintre.EndEffectorTask(peintre.Circle(), gain=10.0)
    with pytest.raises(ConfigError, match="second copy"):
        HierarchicalQP(solver="quadprog")

    class Frozen(HierarchicalQP):
        def velocity(self, levels, *, qd0=None):
            return np.zeros(4), np.zeros((len(levels), 6))

    res = peintre.simulate_kinematic(arm, task, [0.5] * 4, resolver=Frozen(), duration=0.01)
    assert res.meta["engine"] == "python" and "Frozen overrides velocity()" in res.meta["engine_reason"]
    assert np.all(res.q == 0.5)

    class Wider(JointBand):
        def level(self, arm, t, q):
            return super().level(arm, t, q)

    res = peintre.simulate_kinematic(arm, [task, Wider([0])], [0.5] * 4, resolver=HierarchicalQP(), duration=0.01)
    assert res.meta["engine"] == "python" and "Wider overrides level()" in res.meta["engine_reason"]
    # equality-only: the same velocities as task priority, compiled
    res = peintre.simulate_kinematic(arm, task, [0.5] * 4, resolver=HierarchicalQP(), duration=0.05)
    ref = peintre.simulate_kinematic(arm, task, [0.5] * 4, resolver=TaskPriority(), duration=0.05)
    assert res.meta["engine"] == "compiled"
    assert np.max(np.abs(res.q - ref.q)) <= 1e-9


def test_band_and_limit_levels():
    arm = peintre.PlanarArm.default()
    band = JointBand([0, 3], half_width=0.2, gain=10.0)
    lev = band.level(arm, 0.0, [0.3, 0.0, 0.0, -0.1])
    assert lev.lower.tolist() == pytest.approx([-5.0, -1.0]) and lev.upper.tolist() == pytest.approx([-1.0, 3.0])
    assert band.error(arm, 0.0, [0.3, 0.0, 0.0, -0.1]) == pytest.approx([0.1, 0.0])
    lim = JointLimits(-1.0, 1.0, qd_max=3.0, gain=10.0, n=4)
    lev = lim.level(arm, 0.0, [1.5, 0.0, 0.0, 0.0])  # beyond the limit: return, but never faster than 3 rad/s
    assert lev.upper[0] == pytest.approx(-3.0) and lev.lower[0] == pytest.approx(-3.0)
    with pytest.raises(ConfigError, match="q_min <= q_max"):
        JointLimits(1.0, -1.0, n=4)


# -- the torque-level controller --------------------------------------------------------------------------------
def test_hqp_task_space_keeps_the_torque_limits():
    arm = peintre.PlanarArm.default()
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    from peintre.experiments.control import TASK_Q_GUESS, _start_on_circle

    q0 = _start_on_circle(arm, circle, TASK_Q_GUESS)
    lim = np.array([30.0, 15.0, 5.0, 1.0])
    ctrl = peintre.control.HQPTaskSpace(circle, model=arm, dt=1e-3, tau_max=lim)
    res = peintre.simulate(arm, q0, None, 0.1, controller=ctrl)
    assert np.all(np.abs(res.tau) <= lim + 1e-9)
    assert len(ctrl.slacks) == res.n_samples


def test_the_compiled_torque_tick_equals_the_python_levels():
    arm = peintre.PlanarArm.default()
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    from peintre.experiments.control import TASK_Q_GUESS, _start_on_circle

    q0 = _start_on_circle(arm, circle, TASK_Q_GUESS)
    lim = np.array([47.6, 15.4, 4.62, 0.566])  # the experiment's 60 %: every level binds

    class PythonLevels(peintre.control.HQPTaskSpace):
        def levels(self, t, q, qd):
            return super().levels(t, q, qd)

    runs = {}
    for name, cls in (("tick", peintre.control.HQPTaskSpace), ("levels", PythonLevels)):
        ctrl = cls(circle, model=arm, dt=1e-3, tau_max=lim)
        runs[name] = (peintre.simulate(arm, q0, None, 0.05, controller=ctrl), ctrl)
    assert runs["tick"][1].compiled_tick() and not runs["levels"][1].compiled_tick()
    tick = runs["tick"][0]
    for name in ("levels",):
        other = runs[name][0]
        assert np.all(np.abs(tick.tau - other.tau) <= 1e-9 * (1.0 + np.abs(other.tau)))
        assert np.allclose(np.array(runs["tick"][1].slacks), np.array(runs[name][1].slacks), rtol=1e-9, atol=1e-9)
    assert np.all(np.abs(tick.tau) <= lim)
    assert np.max(np.abs(tick.tau) / lim) > 0.999  # a torque limit did bind: the cascade was tested


def test_the_compiled_hqp_loop_records_every_rth_step_as_the_clik_loop():
    arm, tasks = _limits_stack()
    full = peintre.simulate_kinematic(arm, tasks, [math.pi / 6] * 4, resolver=HierarchicalQP(), duration=0.02,
                                      integrator="euler")
    thin = peintre.simulate_kinematic(arm, tasks, [math.pi / 6] * 4, resolver=HierarchicalQP(), duration=0.02,
                                      integrator="euler", record_every=3)
    py = peintre.simulate_kinematic(arm, tasks, [math.pi / 6] * 4, resolver=HierarchicalQP(), duration=0.02,
                                    integrator="euler", record_every=3, engine="python")
    ticks = [0, 3, 6, 9, 12, 15, 18, 20]
    assert thin.meta["engine"] == "compiled" and np.array_equal(thin.t, full.t[ticks])
    assert np.array_equal(thin.q, full.q[ticks]) and np.array_equal(thin.qd, full.qd[ticks])
    assert np.array_equal(thin["task_error"], full["task_error"][ticks])
    assert np.array_equal(py.q, thin.q)


def test_an_arm_without_torque_limits_gets_unbounded_torque_rows_not_nan():
    # tau_max = inf: the torque rows' bounds are -inf / +inf by construction (never -inf + inf = NaN), in the
    # compiled tick and in the Python levels alike; the hierarchy is then the task, then the damping
    arm = peintre.PlanarArm.default().replace(q_min=[-math.inf] * 4, q_max=[math.inf] * 4, qd_max=[math.inf] * 4)
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    ctrl = peintre.control.HQPTaskSpace(circle, model=arm, dt=1e-3, tau_max=math.inf)
    levels, _, _ = ctrl.levels(0.0, np.array([0.3, 0.4, 0.5, 0.6]), np.zeros(4))
    assert not np.any(np.isnan(levels[0].lower)) and np.all(np.isinf(levels[0].lower[:4]))
    res = peintre.simulate(arm, [0.3, 0.4, 0.5, 0.6], None, 0.05, controller=ctrl)
    assert np.all(np.isfinite(res.tau))
    counts = ctrl.session.status_counts()
    assert counts["level1_solved_fraction"] == 1.0 and counts["levels_not_optimal_fraction"] == 0.0


def test_the_damped_resolver_runs_compiled_as_in_python_and_records_its_damping():
    arm = peintre.PlanarArm.default()
    tasks = [peintre.EndEffectorTask(peintre.Circle((0.5, 0.5), 0.5, 10.0), gain=10.0),
             peintre.JointTask(3, math.pi / 2, gain=10.0)]
    q0 = [math.pi / 6] * 4
    a = peintre.simulate_kinematic(arm, tasks, q0, resolver=HierarchicalQP(damping=0.05), duration=0.03,
                                   integrator="euler")
    b = peintre.simulate_kinematic(arm, tasks, q0, resolver=HierarchicalQP(damping=0.05), duration=0.03,
                                   integrator="euler", engine="python")
    plain = peintre.simulate_kinematic(arm, tasks, q0, resolver=HierarchicalQP(), duration=0.03, integrator="euler")
    assert a.meta["engine"] == "compiled" and np.max(np.abs(a.q - b.q)) <= 1e-9
    assert np.max(np.abs(a.qd - plain.qd)) > 1e-6  # the damping changed the motion
    with pytest.raises(ConfigError, match="damping"):
        HierarchicalQP(damping=-1.0)
