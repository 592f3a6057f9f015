"""Kinematic simulation (CLIK): error decay, undisturbed primary task, engines, integrators, guards (B7, C11)."""

from __future__ import annotations

import numpy as np
import pytest

from peintre import Circle, Line, PlanarArm, forward_kinematics, jacobian
from peintre.errors import ArgumentTypeError, ConfigError, IntegrationFailed, SimulationDiverged
from peintre.ik import solve_ik
from peintre.redundancy import (
    Inverse,
    NullSpaceProjection,
    PseudoInverse,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
    nullspace_projector,
)
from peintre.simulation.clik import simulate_kinematic
from peintre.tasks import (
    CustomObjective,
    EndEffectorTask,
    JointLimitDistance,
    JointRange,
    JointTask,
    Manipulability,
    Task,
)

ARM = PlanarArm.default()
CIRCLE = Circle((0.5, 0.5), 0.5, 10.0)


def on_path(traj=CIRCLE, guess=(0.5, 0.5, 0.5, 0.5), offset=(0.0, 0.0)):
    return np.array(solve_ik(ARM, traj.evaluate(0.0)[0] + np.asarray(offset), list(guess), tol=1e-13).q)


def test_planning_case_tracks_to_integrator_accuracy():
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=10.0), on_path())
    assert res.n_samples == 10001 and res["r"].shape == (10001, 2) and res["r_d"].shape == (10001, 2)
    assert res["task_error"].max() <= 1e-9
    assert np.allclose(res["r"], forward_kinematics(ARM, res.q), atol=0)
    meta = res.meta
    for key in ("integrator", "dt", "K", "method", "warnings", "sigma_min_min", "success", "message", "wall_time_s"):
        assert key in meta
    assert meta["integrator"] == "rk4" and meta["dt"] == 1e-3 and meta["K"] == 10.0 and meta["method"] == "pinv"
    assert meta["success"] is True and meta["warnings"] == [] and meta["engine"] == "compiled"
    assert meta["sigma_min_min"] == pytest.approx(res["sigma_min"].min())
    s = np.linalg.svd(jacobian(ARM, res.q[::500]), compute_uv=False)
    assert np.allclose(res["sigma_min"][::500], s[:, -1], atol=1e-12)
    assert np.allclose(res["cond"][::500], s[:, 0] / s[:, -1], rtol=1e-10)
    assert np.allclose(res["manipulability"][::500], s[:, 0] * s[:, 1], atol=1e-12)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_error_ratio_per_step_matches_one_minus_k_dt(integrator):
    """C11: per-step ratio within 5 % of 1 - K dt (Euler exactly that; RK4 exp(-K dt))."""
    K, dt = 10.0, 1e-3
    q0 = on_path(offset=(1e-3, 0.0))
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=K), q0, duration=0.5, dt=dt, integrator=integrator)
    e = res["task_error"]
    ratio = e[1:200] / e[:199]
    assert np.all(np.abs(ratio - (1 - K * dt)) <= 0.05 * (1 - K * dt))
    assert np.all(np.abs((1 - ratio) / (K * dt) - 1) <= 0.05)
    # and in continuous time e(t) = e(0) exp(-K t)
    t = res.t[:300]
    assert np.all(np.abs(e[:300] / (e[0] * np.exp(-K * t)) - 1) <= 0.05)


def test_initial_error_decays_exponentially_from_the_study_start():
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=10.0), [np.pi / 6] * 4, duration=3.0)
    e = res["task_error"]
    assert e[0] == pytest.approx(1.5436, abs=1e-3)  # the study's q(0): about 1.5 m from r_d(0)
    assert e[-1] <= 1e-9
    # once the error is small the decay rate is K
    k = np.nonzero(e < 1e-3)[0][0]
    rate = np.log(e[k] / e[k + 200]) / 0.2
    assert rate == pytest.approx(10.0, rel=0.05)


def test_gain_too_stiff_for_the_step_is_refused():
    for integrator in ("euler", "rk4"):
        with pytest.raises(ConfigError, match="K dt"):
            simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=2000.0), on_path(), dt=1e-3, integrator=integrator)
    with pytest.raises(ConfigError, match="K dt"):
        simulate_kinematic(ARM, [EndEffectorTask(CIRCLE, gain=1.0), JointTask(0, 0.0, gain=3000.0)], on_path(),
                           duration=0.1)


def test_primary_task_undisturbed_by_large_null_space_velocity():
    """B7: qd = J# xd + P z with a large z over 2 s keeps the tracking error within 2x that of z = 0, below 1e-6 m."""
    q0 = on_path()
    task = EndEffectorTask(CIRCLE, gain=10.0)
    base = simulate_kinematic(ARM, task, q0, duration=2.0)
    z = np.array([1.0, -1.0, 1.0, -1.0])  # |z| = 2 rad/s, three times the joint speeds the circle needs
    pushed = simulate_kinematic(ARM, task, q0, duration=2.0, objectives=[CustomObjective(lambda arm, q: -z)])
    assert np.abs(pushed.q[-1] - base.q[-1]).max() > 0.5  # the self-motion really happened
    assert pushed["task_error"].max() <= max(2 * base["task_error"].max(), 1e-15)
    assert pushed["task_error"].max() <= 1e-6
    # a five times larger z: the task still holds (the projection is exact; only RK4's error grows)
    big = simulate_kinematic(ARM, task, q0, duration=2.0, objectives=[CustomObjective(lambda arm, q: -5 * z)])
    assert big["task_error"].max() <= 1e-9
    # the mechanism: the null-space part of qd is invisible to the task at every sample
    for k in range(0, pushed.n_samples, 250):
        J = jacobian(ARM, pushed.q[k])
        assert np.abs(J @ (nullspace_projector(J) @ z)).max() <= 1e-12


def test_nullspace_objectives_in_the_compiled_loop():
    q0 = on_path()
    task = EndEffectorTask(CIRCLE, gain=10.0)
    plain = simulate_kinematic(ARM, task, q0, duration=2.0)
    band = simulate_kinematic(ARM, task, q0, duration=2.0, resolver=NullSpaceProjection(),
                              objectives=[JointRange([0, 3], gain=1.0)])
    assert band.meta["engine"] == "compiled"
    assert np.abs(band.q[-1, [0, 3]]).max() < 0.5 * np.abs(plain.q[-1, [0, 3]]).max()
    assert band["task_error"].max() <= 1e-8
    man = simulate_kinematic(ARM, task, q0, duration=2.0, objectives=[Manipulability(gain=1.0)])
    assert man["manipulability"].mean() > plain["manipulability"].mean()
    limited = ARM.replace(q_min=[-3.0] * 4, q_max=[3.0] * 4)
    lim = simulate_kinematic(limited, task, q0, duration=2.0, objectives=[JointLimitDistance(gain=0.5)])
    assert lim["task_error"].max() <= 1e-8
    with pytest.raises(ConfigError, match="objective"):
        simulate_kinematic(ARM, task, q0, duration=1.0, resolver=NullSpaceProjection())


ENGINE_CASES = [
    ([EndEffectorTask(CIRCLE, gain=10.0)], PseudoInverse(), [JointRange([0, 3], gain=0.5)]),
    ([EndEffectorTask(CIRCLE, gain=10.0, orientation=1.0)], PseudoInverse(Inverse.variable(0.05, 0.05)), []),
    ([EndEffectorTask(CIRCLE, gain=10.0), JointTask(3, np.pi / 2), JointTask(0, np.pi / 3)], TaskAugmentation(), []),
    ([EndEffectorTask(CIRCLE, gain=10.0), JointTask(3, np.pi / 2), JointTask(0, 0.0)],
     TaskPriority(lower=Inverse.variable(0.05, 0.05)), [Manipulability(gain=0.5)]),
    ([EndEffectorTask(CIRCLE, gain=10.0), JointTask(3, np.pi / 2), JointTask(0, 0.0)], SingularityRobustPriority(),
     []),
]


@pytest.mark.parametrize("tasks, resolver, objectives", ENGINE_CASES, ids=["nullspace", "pose-dls", "augmented",
                                                                          "priority", "priority-sr"])
def test_compiled_and_python_engines_agree(tasks, resolver, objectives):
    q0 = np.array([np.pi / 6] * 4)
    kw = dict(resolver=resolver, objectives=objectives, duration=0.4, dt=2e-3)
    fast = simulate_kinematic(ARM, tasks, q0, engine="compiled", **kw)
    slow = simulate_kinematic(ARM, tasks, q0, engine="python", **kw)
    assert fast.meta["engine"] == "compiled" and slow.meta["engine"] == "python"
    assert np.abs(fast.q - slow.q).max() <= 1e-10
    assert np.abs(fast.qd - slow.qd).max() <= 1e-8
    for key in fast.series:
        assert key in slow.series
        a, b = fast[key], slow[key]
        assert np.allclose(a, b, rtol=1e-7, atol=1e-10), key


def test_adaptive_integrator_agrees_with_rk4():
    q0 = on_path()
    task = EndEffectorTask(Circle((0.5, 0.5), 0.5, 2.0), gain=10.0)
    rk4 = simulate_kinematic(ARM, task, q0, dt=1e-2)
    dop = simulate_kinematic(ARM, task, q0, dt=1e-2, integrator="dop853")
    assert dop.meta["engine"] == "python" and dop.meta["rtol"] == 1e-10
    assert np.abs(rk4.q - dop.q).max() <= 1e-6
    assert dop["task_error"].max() <= 1e-8


class Grow(Task):
    """A custom task whose level is qd = rate q: the state grows like exp(rate t)."""

    label = "grow"

    def __init__(self, rate):
        self.rate, self.gain, self.duration = rate, 0.0, 0.05

    dim = 4

    def value(self, arm, q):
        return np.asarray(q, dtype=float)

    def jacobian(self, arm, q):
        return np.broadcast_to(np.eye(4), np.shape(q)[:-1] + (4, 4)).copy()

    def jacobian_dot_qd(self, arm, q, qd):
        return np.zeros(np.shape(q))

    def reference(self, t):
        z = np.zeros(np.shape(t) + (4,))
        return z, z, z

    def level(self, arm, t, q):
        return np.eye(4), self.rate * np.asarray(q, dtype=float)


@pytest.mark.parametrize("integrator", ["rk45", "rk4"])
def test_blow_up_stops_with_the_partial_result(integrator):
    with pytest.raises(SimulationDiverged) as info:
        simulate_kinematic(ARM, Grow(2000.0), [0.3, 0.2, 0.1, 0.4], dt=1e-3, integrator=integrator)
    err = info.value
    assert err.variable in ("q", "qd") and 0.0 < err.time <= 0.05 and err.joint is not None
    assert err.result is not None and err.result.meta["success"] is False and np.all(np.isfinite(err.result.q))
    assert err.result.n_samples < 51


def test_adaptive_failure_raises_with_the_solver_message(monkeypatch):
    import scipy.integrate as sk  # the Python engine imports solve_ivp from it when it needs it

    real = sk.solve_ivp

    def failing(*args, **kwargs):
        sol = real(*args, **kwargs)
        sol.success, sol.status, sol.message = False, -1, "Required step size is less than spacing between numbers."
        sol.y = sol.y[:, :3]
        return sol

    monkeypatch.setattr(sk, "solve_ivp", failing)
    with pytest.raises(IntegrationFailed, match="dop853 failed: Required step size") as info:
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=1.0), on_path(), duration=0.05, dt=1e-2,
                           integrator="dop853")
    assert info.value.result.n_samples == 3 and info.value.result.meta["success"] is False


def test_divergence_stops_with_a_clear_message_and_the_partial_result():
    task = EndEffectorTask(CIRCLE, gain=1.0)
    for engine, objective in (("python", CustomObjective(lambda arm, q: 1e12 * np.ones(4))),
                              ("compiled", JointRange([0], gain=1e12, half_width=1.0))):
        with pytest.raises(SimulationDiverged) as info:
            simulate_kinematic(ARM, task, [0.3, 0.3, 0.3, 0.3], duration=0.1, objectives=[objective], engine=engine)
        err = info.value
        assert err.variable in ("q", "qd") and err.joint is not None and "t = " in str(err)
        assert "damped least squares" in str(err)
        assert err.result.meta["success"] is False
        assert np.all(np.isfinite(err.result.q))


def test_augmented_singularity_is_reported_not_hidden():
    tasks = [EndEffectorTask(CIRCLE, gain=10.0), JointTask(3, np.pi / 2), JointTask(0, 0.0)]
    q0 = np.array([np.pi / 6] * 4)
    raw = simulate_kinematic(ARM, tasks, q0, resolver=TaskAugmentation(switch_to_dls=False, warn_cond=100.0))
    assert any("algorithmic singularity" in w and "kept the pseudo-inverse" in w for w in raw.meta["warnings"])
    safe = simulate_kinematic(ARM, tasks, q0, resolver=TaskAugmentation(warn_cond=100.0, fallback_damping=0.05))
    assert any("switched to damped least squares" in w for w in safe.meta["warnings"])
    assert safe["damping"].max() == 0.05
    assert np.abs(safe.qd).max() < 0.1 * np.abs(raw.qd).max()


def test_crossing_a_singularity_with_the_pseudo_inverse_is_flagged():
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=10.0), [0.0] * 4, duration=1.0)
    assert any("unreliable integration" in w for w in res.meta["warnings"])
    dls = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=10.0), [0.0] * 4, duration=1.0,
                             resolver=PseudoInverse(Inverse.variable(0.1, 0.2)))
    assert not any("unreliable" in w for w in dls.meta["warnings"])
    assert any("singular" in w for w in dls.meta["warnings"])


def test_speed_limit_warning_and_line_trajectory():
    arm = ARM.replace(qd_max=[0.5] * 4)
    line = Line((1.0, 0.2), (1.0, 1.0), 2.0)
    res = simulate_kinematic(arm, EndEffectorTask(line, gain=5.0), [np.pi / 6] * 4)
    assert res.meta["duration"] == 2.0
    assert any("speed limit" in w for w in res.meta["warnings"])


def test_default_resolver_and_validation():
    q0 = on_path()
    two = [EndEffectorTask(CIRCLE), JointTask(3, 1.0)]
    assert simulate_kinematic(ARM, two, q0, duration=0.01).meta["method"] == "priority"
    assert "level2_error" in simulate_kinematic(ARM, two, q0, duration=0.01).series
    with pytest.raises(ConfigError, match="whole number of steps"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), q0, duration=0.0105)
    with pytest.raises(ConfigError, match="duration"):
        simulate_kinematic(ARM, JointTask(0, 1.0), q0)
    with pytest.raises(ConfigError, match="compiled engine"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), q0, duration=0.01, engine="compiled",
                           objectives=[CustomObjective(lambda arm, q: q)])
    with pytest.raises(ConfigError, match="integrator"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), q0, duration=0.01, integrator="semi-implicit-euler")
    with pytest.raises(ArgumentTypeError, match="expected a Task"):
        simulate_kinematic(ARM, ["circle"], q0)
    with pytest.raises(ConfigError, match="out of range"):
        simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), JointTask(9, 1.0)], q0)
    with pytest.raises(ConfigError, match="TaskAugmentation or TaskPriority"):
        simulate_kinematic(ARM, two, q0, resolver=PseudoInverse(), duration=0.01)
    with pytest.raises(ConfigError, match="engine"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), q0, engine="gpu")


def test_runs_are_bitwise_deterministic():
    tasks = [EndEffectorTask(CIRCLE, gain=10.0), JointTask(3, np.pi / 2), JointTask(0, 0.0)]
    a = simulate_kinematic(ARM, tasks, [np.pi / 6] * 4, resolver=TaskAugmentation(switch_to_dls=False), duration=2.0)
    b = simulate_kinematic(ARM, tasks, [np.pi / 6] * 4, resolver=TaskAugmentation(switch_to_dls=False), duration=2.0)
    assert np.array_equal(a.q, b.q) and np.array_equal(a["cond"], b["cond"])


def test_a_runs_findings_carry_the_numbers_their_messages_state():
    """The report reads the structured findings, never the text: each finding's time, joint and value are the
    numbers its own message writes, and the messages are the run's warnings, in order."""
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=10.0), [0.0] * 4, duration=1.0)
    found = res.meta["findings"]
    assert [f["message"] for f in found] == list(res.meta["warnings"])
    jump = next(f for f in found if f["kind"] == "unreliable-integration")
    assert f"q{jump['joint'] + 1} moved" in jump["message"] and f"at t = {jump['time']:g} s" in jump["message"]
    assert jump["value"] > jump["threshold"] > 0  # a speed over the step above the sampled speed's bound
    singular = [f for f in found if f["kind"] == "singular"]
    assert singular and all(f["value"] < f["threshold"] and f"{f['value']:.3g}" in f["message"] for f in singular)
    assert {f["kind"] for f in found} <= {"unreliable-integration", "singular", "joint-limit", "speed-limit",
                                          "algorithmic-singularity", "preflight"}
