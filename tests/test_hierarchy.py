"""Strict hierarchies with inequalities: properties on random hierarchies, an independent cascade, the resolvers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

import peintre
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


def random_levels(seed: int, n: int, n_levels: int, feasible: bool) -> list[Level]:
    """Random equalities and inequalities (some one-sided); ``feasible``: all hold at one common point."""
    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=n)
    levels = []
    for _ in range(n_levels):
        me, mi = int(rng.integers(0, 4)), int(rng.integers(0, 5))
        if me + mi == 0:
            me = 1
        kw = {}
        if me:
            A = rng.normal(size=(me, n))
            kw.update(A=A, b=A @ x0 if feasible else rng.normal(size=me))
        if mi:
            C = rng.normal(size=(mi, n))
            c = C @ x0 if feasible else rng.normal(size=mi)
            lo, up = c - rng.uniform(0.0, 1.0, mi), c + rng.uniform(0.0, 1.0, mi)
            lo[rng.uniform(size=mi) < 0.3] = -np.inf
            kw.update(C=C, lower=lo, upper=up)
        levels.append(Level(**kw))
    return levels


hierarchies = st.builds(random_levels, st.integers(0, 2**31 - 1), st.integers(2, 12), st.integers(1, 5),
                        st.booleans())


# -- an independent cascade: every level a QP in (x, w) solved by scipy's SLSQP (not quadprog) --------------
def _slsqp(H, Ceq, deq, C, lo, up, z0):
    cons = []
    if Ceq.shape[0]:
        cons.append({"type": "eq", "fun": lambda z: Ceq @ z - deq, "jac": lambda z: Ceq})
    fl, fu = np.isfinite(lo), np.isfinite(up)
    if fl.any():
        cons.append({"type": "ineq", "fun": lambda z: C[fl] @ z - lo[fl], "jac": lambda z: C[fl]})
    if fu.any():
        cons.append({"type": "ineq", "fun": lambda z: up[fu] - C[fu] @ z, "jac": lambda z: -C[fu]})
    res = minimize(lambda z: 0.5 * z @ H @ z, z0, jac=lambda z: H @ z, constraints=cons, method="SLSQP",
                   options={"ftol": 1e-16, "maxiter": 2000})
    return res.x


def slsqp_cascade(levels: list[Level]) -> np.ndarray:
    """Level k: min ||w||^2 over (x, w) with the levels above held at their optimal residual/violation."""
    n = levels[0].n
    Ch, lh, uh = np.zeros((0, n)), np.zeros(0), np.zeros(0)
    x = np.zeros(n)
    pad = 1e-10
    for lev in levels:
        me, mi = lev.m_eq, lev.m_ineq
        nz = n + me + mi
        H = np.zeros((nz, nz))
        H[n:, n:] = np.eye(me + mi)
        Ceq = np.hstack([lev.A, -np.eye(me), np.zeros((me, mi))]) if me else np.zeros((0, nz))
        deq = lev.b if me else np.zeros(0)
        rows = [np.hstack([Ch, np.zeros((Ch.shape[0], me + mi))])]
        if mi:
            rows.append(np.hstack([lev.C, np.zeros((mi, me)), -np.eye(mi)]))
        C = np.vstack(rows)
        lo = np.concatenate([lh] + ([lev.lower] if mi else []))
        up = np.concatenate([uh] + ([lev.upper] if mi else []))
        z0 = np.concatenate([x, lev.A @ x - lev.b if me else [], np.zeros(mi)])
        if mi:
            c = lev.C @ x
            z0[n + me:] = c - np.clip(c, lev.lower, lev.upper)
        x = _slsqp(H, Ceq, deq, C, lo, up, z0)[:n]
        for M, lo_k, up_k in ([(lev.A, lev.A @ x, lev.A @ x)] if me else []) + (
                [(lev.C, np.minimum(lev.lower, lev.C @ x), np.maximum(lev.upper, lev.C @ x))] if mi else []):
            Ch, lh, uh = np.vstack([Ch, M]), np.concatenate([lh, lo_k - pad]), np.concatenate([uh, up_k + pad])
    return _slsqp(np.eye(n), np.zeros((0, n)), np.zeros(0), Ch, lh, uh, x)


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
    levels = random_levels(seed, n, n_levels, feasible=True)
    res = solve_hierarchy(levels)
    for lev in levels:
        r, v = level_violation(lev, res.x)
        assert np.all(np.abs(r) <= 1e-9) and np.all(v <= 1e-9)
    assert max(res.slack_norms) <= 1e-9


@SETTINGS
@given(hierarchies)
def test_equals_an_independent_cascade_of_slsqp_qps(levels):
    res = solve_hierarchy(levels)
    ref = slsqp_cascade(levels)
    assert np.max(np.abs(res.x - ref)) <= 1e-7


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


@settings(max_examples=60, deadline=None, derandomize=True)
@given(hierarchies)
def test_the_compiled_cascade_equals_the_quadprog_cascade(levels):
    a, b = solve_hierarchy(levels), solve_hierarchy(levels, solver="quadprog")
    sa, sb = np.asarray(a.slack_norms), np.asarray(b.slack_norms)
    assert np.all(np.abs(sa - sb) <= 1e-9 * (1.0 + np.abs(sb)))
    # x is unique (the least-norm point of a convex set)
    assert np.max(np.abs(a.x - b.x)) <= 1e-9 * (1.0 + np.max(np.abs(b.x)))


@pytest.mark.parametrize("solver", ["daqp", "proxqp", "quadprog"])
def test_the_other_solvers_agree_on_a_hierarchy(solver):
    pytest.importorskip({"daqp": "daqp", "proxqp": "proxsuite", "quadprog": "quadprog"}[solver])
    levels = random_levels(3, 6, 4, feasible=False)
    a, b = solve_hierarchy(levels), solve_hierarchy(levels, solver=solver)
    assert np.max(np.abs(a.x - b.x)) <= 1e-6


def test_warm_start_gives_the_same_solution():
    levels = random_levels(11, 5, 3, feasible=False)
    cold = solve_hierarchy(levels)
    session = HierarchySession()
    session.solve(random_levels(12, 5, 3, feasible=False))
    warm = session.solve(levels)
    assert np.max(np.abs(cold.x - warm.x)) <= 1e-8
    assert len(session.solve_times) == 2 and session.timing()["solves"] == 2.0


def test_bad_levels_are_refused_by_name():
    with pytest.raises(ShapeError, match="A and b"):
        Level(A=[[1.0]])
    with pytest.raises(ShapeError, match="columns"):
        solve_hierarchy([Level(A=[[1.0, 0.0]], b=[1.0]), Level(A=[[1.0]], b=[1.0])])
    with pytest.raises(ShapeError, match="non-finite"):
        Level(A=[[np.nan]], b=[1.0])
    with pytest.raises(ConfigError, match="solver"):
        solve_hierarchy([Level(A=[[1.0]], b=[1.0])], solver="cplex")
    assert QPSolver("quadprog") is QPSolver.QUADPROG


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
def test_the_compiled_loop_equals_the_python_loop_over_quadprog(integrator):
    # the study's 4-level stack from 1.5 m off the circle: the limits bind, the circle gives way
    arm, tasks = _limits_stack()
    q0 = [math.pi / 6] * 4
    fast, ref = HierarchicalQP(), HierarchicalQP(solver="quadprog")
    a = peintre.simulate_kinematic(arm, tasks, q0, resolver=fast, duration=0.05, integrator=integrator)
    b = peintre.simulate_kinematic(arm, tasks, q0, resolver=ref, duration=0.05, integrator=integrator)
    assert (a.meta["engine"], b.meta["engine"]) == ("compiled", "python")
    assert np.max(np.abs(a.q - b.q)) <= 1e-9 and np.max(np.abs(a.qd - b.qd)) <= 1e-9
    solves = a.n_samples if integrator == "euler" else None
    if solves:
        assert len(fast.session.slacks) == len(ref.session.slacks) == solves
        assert np.max(np.abs(np.array(fast.session.slacks) - np.array(ref.session.slacks))) <= 1e-9
        assert max(np.array(fast.session.slacks)[:, 1]) > 1e-3  # the circle did give way: the cascade was tested
    for key in ("task_error", "sigma_min", "cond"):
        assert np.allclose(a[key], b[key], rtol=1e-9, atol=1e-12)
    assert fast.timing()["solves"] == a.n_samples and fast.timing()["solve_wall_time_median_us"] > 0


def test_the_engine_rule_for_the_hqp_resolver():
    arm = peintre.PlanarArm.default()
    task = peintre.EndEffectorTask(peintre.Circle(), gain=10.0)
    with pytest.raises(ConfigError, match="quadprog.*Python"):
        peintre.simulate_kinematic(arm, task, [0.5] * 4, resolver=HierarchicalQP(solver="quadprog"),
                                   duration=0.01, engine="compiled")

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


def test_the_compiled_torque_tick_equals_the_python_levels_over_quadprog():
    arm = peintre.PlanarArm.default()
    circle = peintre.Circle((0.5, 0.5), 0.5, 10.0, timing="quintic")
    from peintre.experiments.control import TASK_Q_GUESS, _start_on_circle

    q0 = _start_on_circle(arm, circle, TASK_Q_GUESS)
    lim = np.array([47.6, 15.4, 4.62, 0.566])  # the experiment's 60 %: every level binds

    class PythonLevels(peintre.control.HQPTaskSpace):
        def levels(self, t, q, qd):
            return super().levels(t, q, qd)

    runs = {}
    for name, cls, solver in (("tick", peintre.control.HQPTaskSpace, "compiled"), ("levels", PythonLevels, "compiled"),
                              ("quadprog", peintre.control.HQPTaskSpace, "quadprog")):
        ctrl = cls(circle, model=arm, dt=1e-3, tau_max=lim, solver=solver)
        runs[name] = (peintre.simulate(arm, q0, None, 0.05, controller=ctrl), ctrl)
    assert runs["tick"][1].compiled_tick() and not runs["levels"][1].compiled_tick()
    tick = runs["tick"][0]
    for name in ("levels", "quadprog"):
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
