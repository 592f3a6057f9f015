"""User extensions, written here outside the package: each is called, shapes the result, and says so (issue 11).

A resolver, tasks, an objective and controllers subclass the built-ins (or their bases) as a user would;
each run checks that the user's code ran (a counter), that it changed the result the expected way (a
number against the built-in), and that ``meta["engine"]`` is ``"python"`` with the reason. The built-ins
still run compiled with ``engine="auto"``, and ``engine="compiled"`` refuses a user class by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import peintre
from peintre import Circle, JointSpline, PlanarArm
from peintre.control import (
    PD,
    PID,
    ComputedTorque,
    ConstantTorque,
    ControlState,
    JointController,
    PDFeedforward,
    PDGravity,
    TaskSpaceOneLayer,
    TaskSpaceTwoLayer,
    ZeroTorque,
)
from peintre.dynamics import gravity_vector
from peintre.errors import ConfigError
from peintre.ik import solve_ik
from peintre.redundancy import (
    NullSpaceProjection,
    PseudoInverse,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
)
from peintre.simulation.clik import simulate_kinematic
from peintre.tasks import (
    EndEffectorTask,
    JointLimitDistance,
    JointRange,
    JointTask,
    Manipulability,
    Objective,
    Task,
)

ARM = PlanarArm.default()
CIRCLE = Circle((0.5, 0.5), 0.5, 1.0)
Q0 = np.array(solve_ik(ARM, CIRCLE.evaluate(0.0)[0], [0.5] * 4, tol=1e-13).q)


# ---------------------------------------------------------------------------------------------------
# the user's extensions
# ---------------------------------------------------------------------------------------------------
class FreezeArm(PseudoInverse):
    """The issue's starting bug: a pseudo-inverse whose velocity() freezes the whole arm."""

    def __init__(self) -> None:
        super().__init__()
        self.calls = 0

    def velocity(self, levels, *, qd0=None):
        self.calls += 1
        qd, diag = super().velocity(levels, qd0=qd0)
        return np.zeros_like(qd), diag


class LockJoint(TaskPriority):
    """Resolve with joint ``joint`` locked: its Jacobian column is removed from every level."""

    def __init__(self, joint: int) -> None:
        super().__init__()
        self.joint, self.calls = joint, 0

    def velocity(self, levels, *, qd0=None):
        self.calls += 1
        locked = []
        for J, v in levels:
            J = np.array(J, dtype=float)
            J[:, self.joint] = 0.0
            locked.append((J, v))
        qd, diag = super().velocity(locked, qd0=None if qd0 is None else np.where(
            np.arange(len(qd0)) == self.joint, 0.0, qd0))
        return qd, diag


class HalfSpeed(PseudoInverse):
    """Overrides resolve() only (not velocity()): the Python path must call it."""

    calls = 0

    def resolve(self, levels, *, qd0=None):
        type(self).calls += 1
        qd, d = super().resolve(levels, qd0=qd0)
        return 0.5 * qd, d


class TipAngle(Task):
    """A task written from the base class: the tip orientation ``phi = q1 + ... + qN`` goes to ``target``."""

    label = "tip-angle"

    def __init__(self, target: float, gain: float = 10.0) -> None:
        self.target, self.gain, self.calls = target, gain, 0

    @property
    def dim(self) -> int:
        return 1

    def value(self, arm, q):
        self.calls += 1
        return np.sum(np.asarray(q, dtype=float), axis=-1, keepdims=True)

    def jacobian(self, arm, q):
        return np.ones(np.shape(q)[:-1] + (1, arm.n))

    def jacobian_dot_qd(self, arm, q, qd):
        return np.zeros(np.shape(q)[:-1] + (1,))

    def reference(self, t):
        shape = np.shape(t) + (1,)
        return np.full(shape, self.target), np.zeros(shape), np.zeros(shape)


class SwingingJoint(JointTask):
    """A built-in task with the user's own reference: the target swings, ``q_i = c + a sin(w t)``."""

    calls = 0

    def reference(self, t):
        type(self).calls += 1
        t = np.asarray(t, dtype=float)
        shape = t.shape + (1,)
        w, a = 2 * np.pi, 0.3
        return (np.full(shape, self.target) + a * np.sin(w * t)[..., None], (a * w * np.cos(w * t))[..., None],
                (-a * w * w * np.sin(w * t))[..., None])


class ElbowUp(Objective):
    """An objective from the base class: ``H = 1/2 (q2 - c)^2``, pulling joint 2 toward ``c``."""

    label = "elbow-up"

    def __init__(self, center: float, gain: float = 1.0) -> None:
        self.center, self.gain, self.calls = center, gain, 0

    def value(self, arm, q):
        return 0.5 * (np.asarray(q)[..., 1] - self.center) ** 2

    def gradient(self, arm, q):
        self.calls += 1
        g = np.zeros(np.shape(q))
        g[..., 1] = np.asarray(q)[..., 1] - self.center
        return g


@dataclass(frozen=True)
class PDWithMyGravity(PD):
    """A built-in controller with the user's law: PD plus gravity compensation computed by the user."""

    calls: list = field(default_factory=list)

    def torque(self, t, q, qd, state):
        self.calls.append(t)
        return super().torque(t, q, qd, state) + gravity_vector(state.model, q)


@dataclass(frozen=True)
class Damper(JointController):
    """A new controller from the base class: hold against gravity and damp, ``tau = G(q) - Kd qd``."""

    calls: list = field(default_factory=list)

    def torque(self, t, q, qd, state):
        self.calls.append(t)
        return gravity_vector(state.model, q) - state.kd * qd


def _counted(fn):
    n = [0]

    def wrapper(*a, **k):
        n[0] += 1
        return fn(*a, **k)

    return wrapper, n


# ---------------------------------------------------------------------------------------------------
# resolvers
# ---------------------------------------------------------------------------------------------------
def test_freezing_resolver_is_called_and_the_arm_does_not_move():
    """Regression of the issue: 0 calls and 1.89 rad of motion before; now every evaluation is the user's."""
    plain = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0)
    frozen = FreezeArm()
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=frozen)
    assert np.abs(plain.q - Q0).max() > 1.0  # the built-in moves the arm around the circle
    assert np.abs(res.q - Q0).max() == 0.0 and np.abs(res.qd).max() == 0.0
    assert frozen.calls == 4 * (res.n_samples - 1) + res.n_samples  # RK4 stages + one sample per step
    assert res.meta["engine"] == "python" and res.meta["engine_reason"] == "FreezeArm overrides velocity()"
    assert plain.meta["engine"] == "compiled" and plain.meta["engine_reason"] == ""


def test_locked_joint_resolver_tracks_the_circle_without_its_joint():
    lock = LockJoint(3)
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=lock)
    plain = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=TaskPriority())
    assert lock.calls > 0 and res.meta["engine"] == "python"
    assert res.meta["engine_reason"] == "LockJoint overrides velocity()"
    assert np.ptp(plain.q[:, 3]) > 0.5  # the tip joint moves 1.02 rad with the built-in resolver
    assert np.ptp(res.q[:, 3]) == 0.0  # and not at all with the user's
    assert res["task_error"].max() < 1e-8  # three joints still track the circle (1.7e-10 m)


def test_a_resolve_only_override_is_honoured():
    HalfSpeed.calls = 0
    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=0.0), Q0, resolver=HalfSpeed(), duration=0.2)
    assert HalfSpeed.calls > 0 and res.meta["engine_reason"] == "HalfSpeed overrides resolve()"
    plain = simulate_kinematic(ARM, EndEffectorTask(CIRCLE, gain=0.0), Q0, duration=0.2)
    # half the joint speed: the tip lags the circle by about half the arc it covered
    lag = np.linalg.norm(res["r"][-1] - plain["r"][-1])
    arc = np.linalg.norm(plain["r"][-1] - plain["r"][0])
    assert 0.4 * arc < lag < 0.6 * arc


def test_a_user_compiled_form_declaration_keeps_the_compiled_loop():
    class Declared(PseudoInverse):
        def velocity(self, levels, *, qd0=None):  # the same maths, written again
            return super().velocity(levels, qd0=qd0)

        def compiled_form(self, n_levels):  # the user says the built-in form is still theirs
            return self.kernel_params(n_levels)

    res = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=Declared(), duration=0.1)
    assert res.meta["engine"] == "compiled"


# ---------------------------------------------------------------------------------------------------
# tasks and objectives
# ---------------------------------------------------------------------------------------------------
def test_a_task_from_the_base_class_sets_the_tip_angle():
    phi0 = float(np.sum(Q0))
    angle = TipAngle(phi0 + 0.5)
    res = simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), angle], Q0, duration=1.0)
    plain = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, duration=1.0)
    assert angle.calls > 0 and res.meta["engine"] == "python"
    assert res.meta["engine_reason"] == "TipAngle overrides value()"
    assert abs(np.sum(res.q[-1]) - (phi0 + 0.5)) < 1e-3  # the user's task is met after 10 time constants
    assert abs(np.sum(plain.q[-1]) - (phi0 + 0.5)) > 0.1  # and the built-in alone does not do it
    assert res["task_error"].max() < 1e-6  # under the primary task


def test_a_built_in_task_with_the_users_reference_follows_it():
    SwingingJoint.calls = 0
    t1 = float(Q0[3])
    res = simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), SwingingJoint(3, t1, gain=20.0)], Q0, duration=1.0)
    fixed = simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), JointTask(3, t1, gain=20.0)], Q0, duration=1.0)
    assert SwingingJoint.calls > 0 and res.meta["engine_reason"] == "SwingingJoint overrides reference()"
    assert fixed.meta["engine"] == "compiled"
    # q4 swings with an amplitude of about 0.3 rad, and stays put with the built-in target
    assert 0.25 < 0.5 * np.ptp(res.q[:, 3]) < 0.35
    assert np.ptp(fixed.q[:, 3]) < 0.05


class Hold:
    """A user's trajectory: the tip stays at ``p`` (anything with evaluate(t) -> (r, rd, rdd) works)."""

    def __init__(self, p, duration: float) -> None:
        self.p, self.duration = np.asarray(p, dtype=float), duration

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        r = np.broadcast_to(self.p, t.shape + (2,)).copy()
        return r, np.zeros_like(r), np.zeros_like(r)


def test_an_objective_from_the_base_class_pulls_its_joint():
    obj = ElbowUp(1.0, gain=20.0)
    task = EndEffectorTask(Hold(CIRCLE.evaluate(0.0)[0], 3.0))
    res = simulate_kinematic(ARM, task, Q0, resolver=NullSpaceProjection(), objectives=[obj])
    plain = simulate_kinematic(ARM, task, Q0)
    assert obj.calls > 0 and res.meta["engine_reason"] == "ElbowUp overrides gradient()"
    assert np.abs(plain.q - Q0).max() < 1e-9  # without the objective the arm holds still
    start, end = abs(Q0[1] - 1.0), abs(res.q[-1, 1] - 1.0)
    assert end < 0.5 * start  # the self-motion brought q2 from 0.85 rad to 0.35 rad of 1 rad
    assert res["task_error"].max() < 1e-8  # without moving the tip
    # where it stopped, the user's gradient has no component left in the null space (a constrained minimum)
    J = peintre.jacobian(ARM, res.q[-1])
    g = obj.gradient(ARM, res.q[-1])
    assert np.linalg.norm(g - np.linalg.pinv(J) @ (J @ g)) < 1e-2 * np.linalg.norm(g)  # 1.4e-3 measured


# ---------------------------------------------------------------------------------------------------
# controllers
# ---------------------------------------------------------------------------------------------------
Q_HOLD = np.array([0.3, 0.4, -0.3, 0.2])


def test_a_built_in_controller_with_the_users_law():
    mine = PDWithMyGravity(Q_HOLD)
    res = peintre.simulate(ARM, Q_HOLD, None, 1.0, controller=mine)
    pd = peintre.simulate(ARM, Q_HOLD, None, 1.0, controller=PD(Q_HOLD))
    pdg = peintre.simulate(ARM, Q_HOLD, None, 1.0, controller=PDGravity(Q_HOLD))
    assert len(mine.calls) == res.n_samples  # once per control tick
    assert res.meta["engine"] == "python" and res.meta["engine_reason"] == "PDWithMyGravity overrides torque()"
    assert pd.meta["engine"] == "compiled"
    assert np.abs(pd.q[-1] - Q_HOLD).max() > 1e-2  # PD sags under gravity
    assert np.abs(res.q - pdg.q).max() < 1e-12  # the user's PD + G is the built-in PD + G


def test_a_new_controller_from_the_base_class():
    damper = Damper(Q_HOLD)  # the reference only sets the default gains (Kd scaled by each joint's inertia)
    qd0 = np.array([1.0, -1.0, 0.5, 0.0])
    res = peintre.simulate(ARM, Q_HOLD, qd0, 1.0, controller=damper)
    free = peintre.simulate(ARM, Q_HOLD, qd0, 1.0)
    assert len(damper.calls) == res.n_samples and res.meta["engine_reason"] == "Damper overrides torque()"
    assert np.abs(res.qd[-1]).max() < 1e-2 * np.abs(qd0).max()  # damped to rest, held against gravity
    assert np.abs(free.qd[-1]).max() > 1.0  # the unactuated arm is still falling and swinging


def test_a_user_inner_controller_makes_the_two_layer_scheme_python():
    inner = PDWithMyGravity()
    scheme = TaskSpaceTwoLayer(Circle((0.5, 0.5), 0.5, 1.0), inner=inner)
    res = peintre.simulate(ARM, Q0, None, 0.05, controller=scheme)
    assert len(inner.calls) == res.n_samples and res.meta["engine_reason"] == "PDWithMyGravity overrides torque()"


def test_compiled_engine_refuses_user_classes_by_name():
    with pytest.raises(ConfigError, match=r"FreezeArm overrides velocity\(\)"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=FreezeArm(), engine="compiled")
    with pytest.raises(ConfigError, match=r"TipAngle overrides value\(\)"):
        simulate_kinematic(ARM, [EndEffectorTask(CIRCLE), TipAngle(0.0)], Q0, engine="compiled")
    with pytest.raises(ConfigError, match=r"ElbowUp overrides gradient\(\)"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, objectives=[ElbowUp(1.0)], engine="compiled")
    with pytest.raises(ConfigError, match=r"Damper overrides torque\(\)"):
        peintre.simulate(ARM, Q_HOLD, None, 0.01, controller=Damper(Q_HOLD), engine="compiled")
    with pytest.raises(ConfigError, match=r"Damper overrides torque\(\)"):
        peintre.simulate_batch(ARM, np.tile(Q_HOLD, (2, 1)), None, 0.01, controller=Damper(Q_HOLD))


# ---------------------------------------------------------------------------------------------------
# the built-ins: compiled with engine="auto", and their Python forms agree with it
# ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("resolver,tasks,objectives", [
    (PseudoInverse(), [EndEffectorTask(CIRCLE)], []),
    (NullSpaceProjection(), [EndEffectorTask(CIRCLE)], [JointRange([0, 3]), Manipulability(gain=0.1)]),
    (TaskAugmentation(), [EndEffectorTask(CIRCLE), JointTask(3, 0.5)], []),
    (TaskPriority(), [EndEffectorTask(CIRCLE, orientation=1.0), JointTask(0, 0.2)], []),
    (SingularityRobustPriority(), [EndEffectorTask(CIRCLE), JointTask(3, 0.5)],
     [JointLimitDistance(gain=1e-3)]),
], ids=["pinv", "nullspace", "augmented", "priority", "priority-sr"])
def test_built_in_kinematic_parts_run_compiled_and_agree_with_python(resolver, tasks, objectives):
    arm = ARM.replace(q_min=[-3.0] * 4, q_max=[3.0] * 4)
    fast = simulate_kinematic(arm, tasks, Q0, resolver=resolver, objectives=objectives, duration=0.2)
    slow = simulate_kinematic(arm, tasks, Q0, resolver=resolver, objectives=objectives, duration=0.2,
                              engine="python")
    assert fast.meta["engine"] == "compiled" and fast.meta["engine_reason"] == ""
    assert slow.meta["engine"] == "python"
    assert np.abs(fast.q - slow.q).max() < 1e-12


REF = JointSpline(Q_HOLD, Q_HOLD + 0.3, 0.2, "quintic")
BUILT_IN_CONTROLLERS = {
    "pd": PD(REF),
    "pid": PID(REF, gains=(50.0, 10.0, 40.0)),
    "pid-saturated": PID(REF, gains=(50.0, 10.0, 40.0), tau_max=3.0),
    "pd-gravity": PDGravity(REF),
    "pd-feedforward": PDFeedforward(REF),
    "computed-torque": ComputedTorque(REF),
    "constant": ConstantTorque([1.0, 2.0, 0.5, 0.1]),
    "zero": ZeroTorque(4),
    "task-one-layer": TaskSpaceOneLayer(CIRCLE),
    "task-two-layer": TaskSpaceTwoLayer(CIRCLE),
}


@pytest.mark.parametrize("name", list(BUILT_IN_CONTROLLERS))
def test_each_controllers_python_law_gives_the_compiled_result(name):
    ctrl = BUILT_IN_CONTROLLERS[name]
    q0 = Q0 if name.startswith("task") else Q_HOLD
    qd0 = np.array([0.1, -0.2, 0.3, 0.0])
    fast = peintre.simulate(ARM, q0, qd0, 0.2, controller=ctrl)
    slow = peintre.simulate(ARM, q0, qd0, 0.2, controller=ctrl, engine="python")
    assert fast.meta["engine"] == "compiled" and fast.meta["engine_reason"] == ""
    assert slow.meta["engine"] == "python" and slow.meta["engine_reason"] == "engine='python' was asked"
    scale = max(1.0, np.abs(fast.tau).max())
    assert np.abs(fast.q - slow.q).max() < 1e-12
    assert np.abs(fast.tau - slow.tau).max() < 1e-12 * scale
    if name == "pid-saturated":
        assert fast.meta["saturated_fraction"] > 0.1  # the anti-windup branch was exercised


def test_control_state_reaches_the_law():
    seen = []

    @dataclass(frozen=True)
    class Probe(PID):
        def torque(self, t, q, qd, state: ControlState):
            seen.append((state.k, state.q_d.copy(), state.z.copy()))
            return super().torque(t, q, qd, state)

    res = peintre.simulate(ARM, Q_HOLD, None, 0.01, controller=Probe(REF, gains=(50.0, 10.0, 40.0)))
    assert [k for k, _, _ in seen] == list(range(res.n_samples))
    assert np.allclose(np.array([qd for _, qd, _ in seen]), res["q_d"], atol=0, rtol=0)
    assert np.allclose(np.array([z for _, _, z in seen]), res["integral"], atol=0, rtol=0)


def test_a_user_acceleration_law_in_the_one_layer_scheme():
    calls = []

    @dataclass(frozen=True)
    class NoNullDamping(TaskSpaceOneLayer):
        def acceleration(self, model, q, qd, tip_ref):
            calls.append(1)
            return super().acceleration(model, q, qd, tip_ref) + self.k_null * qd  # drop the -K_N qd term

    qd0 = np.array([0.0, 0.5, -0.5, 0.5])  # a start with self-motion
    res = peintre.simulate(ARM, Q0, qd0, 0.2, controller=NoNullDamping(CIRCLE))
    ref = peintre.simulate(ARM, Q0, qd0, 0.2, controller=TaskSpaceOneLayer(CIRCLE))
    assert len(calls) == res.n_samples and res.meta["engine_reason"] == "NoNullDamping overrides acceleration()"
    # without the null-space damping the self-motion is not braked: the joints end faster
    assert np.linalg.norm(res.qd[-1]) > 2 * np.linalg.norm(ref.qd[-1])


def test_a_user_reference_generator_in_the_two_layer_scheme():
    calls = []

    @dataclass(frozen=True)
    class SlowTip(TaskSpaceTwoLayer):
        def acceleration(self, model, q, qd, tip_ref):
            calls.append(1)
            return super().acceleration(model, q, qd, tip_ref * np.array([[1.0], [0.5], [0.25]]))

    res = peintre.simulate(ARM, Q0, None, 0.2, controller=SlowTip(CIRCLE))
    ref = peintre.simulate(ARM, Q0, None, 0.2, controller=TaskSpaceTwoLayer(CIRCLE))
    assert len(calls) == 4 * (res.n_samples - 1) + 1
    assert res.meta["engine_reason"] == "SlowTip overrides acceleration()"
    # a reference generated with half the path speed lags the circle: 0.25 m behind at 0.2 s, against 0.085 m
    # for the built-in (the start at rest on a moving path)
    assert res["task_error"][-1] > 2 * ref["task_error"][-1]


def test_bad_returns_of_user_methods_are_named():
    class Short(PseudoInverse):
        def velocity(self, levels, *, qd0=None):
            return np.zeros(3), np.zeros((1, 6))

    class Wrong(Objective):
        def value(self, arm, q):
            return 0.0

        def gradient(self, arm, q):
            return np.zeros(2)

    with pytest.raises(ConfigError, match=r"Short\.velocity\(\) \(the joint velocity\) returned shape \(3,\)"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, resolver=Short(), duration=0.01)
    with pytest.raises(ConfigError, match=r"Wrong\.null_velocity\(\) returned shape \(2,\), expected \(4,\)"):
        simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, objectives=[Wrong()], duration=0.01)


def test_batch_records_its_engine():
    b = peintre.simulate_batch(ARM, np.tile(Q_HOLD, (2, 1)), None, 0.01, controller=PD(Q_HOLD))
    assert b.meta["engine"] == "compiled" and b.result(0).meta["engine"] == "compiled"


def _subclasses(base):
    out, todo = [], [base]
    while todo:
        cls = todo.pop()
        out.append(cls)
        todo.extend(cls.__subclasses__())
    return out


def test_every_built_in_class_declares_its_compiled_form_or_none():
    """A built-in whose maths differ from the form it inherits would run someone else's law: none may."""
    from peintre.control.task_space import _TaskBase
    from peintre.engine import overridden
    from peintre.redundancy import Resolver

    bases = (Resolver, Task, Objective, JointController, ConstantTorque, _TaskBase)
    built_in = {c for b in bases for c in _subclasses(b) if c.__module__.startswith("peintre.")}
    assert len(built_in) >= 20
    for cls in built_in:
        assert callable(getattr(cls, "compiled_form", None)), cls
        if next(c for c in cls.__mro__ if "compiled_form" in vars(c)) in (Task, Objective):
            continue  # the bases declare "none": a Python task or objective, whatever it overrides
        assert overridden(cls, cls.MATHS) is None, (
            f"{cls.__name__} overrides {overridden(cls, cls.MATHS)}() without declaring its compiled form: define "
            "compiled_form in its body (returning None when it has none; see peintre.engine)")


LAWS = {k: v for k, v in BUILT_IN_CONTROLLERS.items() if k not in ("pid-saturated", "task-two-layer")}


def _reference_law(name, ctrl, state, q, qd):
    """Each built-in law from its equation, with Pinocchio's dynamics and numpy: independent of the kernel
    (``control_law``) that the loops and the Python engine both run."""
    from test_pinocchio_dynamics import pinocchio_model

    pin = pytest.importorskip("pinocchio")
    model, data = pinocchio_model(pin, state.model)  # the frictionless reference arm
    e, ed = state.q_d - q, state.qd_d - qd
    pd = state.kp * e + state.kd * ed
    if name == "pd":
        return pd
    if name == "pid":
        return pd + state.ki * state.z
    if name == "pd-gravity":
        return pd + pin.computeGeneralizedGravity(model, data, q)
    if name == "pd-feedforward":
        return pin.rnea(model, data, state.q_d, state.qd_d, state.qdd_d) + pd
    if name == "computed-torque":
        return pin.rnea(model, data, q, qd, state.qdd_d + pd)
    if name == "task-one-layer":
        r_d, rd_d, rdd_d = state.tref[2 * state.k]
        J = peintre.jacobian(state.model, q)
        a = (rdd_d - peintre.jacobian_dot_qd(state.model, q, qd) + ctrl.kp * (r_d - peintre.forward_kinematics(
            state.model, q)) + ctrl.kd * (rd_d - J @ qd) + ctrl.k_null * (J @ qd))
        qdd = J.T @ np.linalg.solve(J @ J.T + ctrl.damping**2 * np.eye(2), a) - ctrl.k_null * qd
        return pin.rnea(model, data, q, qd, qdd)
    if name == "constant":
        return np.array([1.0, 2.0, 0.5, 0.1])
    assert name == "zero", name
    return np.zeros(4)


@settings(max_examples=25)
@given(name=st.sampled_from(sorted(LAWS)), x=st.lists(st.floats(-2.0, 2.0), min_size=24, max_size=24),
       k=st.integers(0, 199))
def test_each_built_in_law_is_its_equation_at_any_state(name, x, k):
    """One evaluation of each law's ``torque()`` (the compiled kernel, one transcription) at a random state,
    reference and integral, against the law's equation evaluated with Pinocchio's dynamics."""
    ctrl = LAWS[name]
    times = np.arange(201) * 1e-3
    spec = ctrl.spec(ARM, times, Q_HOLD, np.zeros(4))
    q, qd, qr, vr, ar, z = (np.array(x[i:i + 4]) for i in range(0, 24, 4))
    state = ControlState.start(ctrl.model_for(ARM), spec.gains, spec.tref, spec.fpar, spec.tau_c).at(k, qr, vr, ar, z)
    mine = ctrl.torque(k * 1e-3, q, qd, state)
    theirs = _reference_law(name, ctrl, state, q, qd)
    assert np.abs(mine - theirs).max() <= 1e-9 * max(1.0, np.abs(theirs).max())


# ---------------------------------------------------------------------------------------------------
# one engine rule, asked everywhere; the pre-flight judges what runs (issue 20)
# ---------------------------------------------------------------------------------------------------
FAR = Circle((5.0, 5.0), 1.0, 1.0)  # far out of reach of the 2 m arm


class NearCircle(EndEffectorTask):
    """A tip task built on a path it never uses: its own reference is a small circle inside the reach."""

    def __init__(self):
        super().__init__(FAR, gain=10.0)
        self.calls = 0

    def reference(self, t):
        self.calls += 1
        return CIRCLE.evaluate(np.asarray(t, dtype=float))


def test_the_preflight_judges_a_tasks_own_reference_not_an_attribute_it_never_reads():
    """Was refused as "out of reach on 100 % of the run" on ``trajectory``; now its reference() is sampled."""
    task = NearCircle()
    res = simulate_kinematic(ARM, task, Q0, duration=1.0, dt=1e-3)
    assert res.meta["engine"] == "python" and "NearCircle overrides reference()" in res.meta["engine_reason"]
    assert task.calls > 1000  # the run and the pre-flight called it
    assert np.hypot(*(res["r"][-1] - CIRCLE.evaluate(1.0)[0])) < 1e-3
    with pytest.raises(peintre.errors.Infeasible, match=r"out of reach"):
        simulate_kinematic(ARM, EndEffectorTask(FAR), Q0, duration=1.0, dt=1e-3)  # the built-in still is


class FarReference(NearCircle):
    def reference(self, t):
        return FAR.evaluate(np.asarray(t, dtype=float))


def test_a_tasks_own_reference_out_of_reach_is_refused_by_its_own_values():
    with pytest.raises(peintre.errors.Infeasible, match=r"its own reference\(\)"):
        simulate_kinematic(ARM, FarReference(), Q0, duration=1.0, dt=1e-3)


class OwnValue(NearCircle):
    def value(self, arm, q):
        return super().value(arm, q) * 2.0


def test_a_task_whose_value_is_the_users_is_reported_as_not_analysed():
    res = simulate_kinematic(ARM, OwnValue(), Q0, duration=0.01, dt=1e-3)
    assert any("did not analyse the reach of the path of the task 1 OwnValue" in w for w in res.meta["warnings"])


class BorrowedSpec:
    """Not a peintre controller: it borrows PD's spec() and writes its own torque()."""

    spec = PD.spec
    model_for = PD.model_for
    resolved_gains = PD.resolved_gains

    kind, name, default_inertia = PD.kind, "borrowed", PD.default_inertia

    def __init__(self, target):
        self.reference, self.gains, self.model, self.tau_max, self.calls = target, None, None, None, []

    def torque(self, t, q, qd, state):
        self.calls.append(t)
        return gravity_vector(state.model, q)  # hold against gravity, no PD at all


def test_an_object_borrowing_a_spec_runs_its_own_torque_in_python():
    """Was run compiled with an empty engine_reason and torque() never called (the last silent path)."""
    mine = BorrowedSpec(np.zeros(4))
    res = peintre.simulate(ARM, Q_HOLD, None, 0.2, controller=mine)
    assert len(mine.calls) == res.n_samples
    assert res.meta["engine"] == "python"
    assert res.meta["engine_reason"] == "BorrowedSpec declares no compiled_form()"
    assert np.abs(res.q - Q_HOLD).max() < 1e-9  # gravity held exactly: its law, not PD's pull to zero
    with pytest.raises(ConfigError, match="declares no compiled_form"):
        peintre.simulate_batch(ARM, [Q_HOLD], None, 0.01, controller=mine)
    with pytest.raises(ConfigError, match="declares no compiled_form"):
        peintre.simulate(ARM, Q_HOLD, None, 0.01, controller=mine, engine="compiled")


class BorrowedForm:
    compiled_form = PD.compiled_form
    engine_reason = PD.engine_reason
    spec = PD.spec
    MATHS = PD.MATHS

    def __init__(self):
        self.reference, self.gains, self.model, self.tau_max = np.zeros(4), None, None, None

    def torque(self, t, q, qd, state):
        return np.zeros(4)


def test_a_borrowed_compiled_form_is_not_honoured():
    part = peintre.engine.verdict(BorrowedForm(), "controller")
    assert part.form is peintre.engine.Form.PYTHON
    assert part.reason == "BorrowedForm borrows compiled_form() from JointController without deriving from it"


def test_every_loop_records_the_form_of_each_object():
    kin = simulate_kinematic(ARM, EndEffectorTask(CIRCLE), Q0, duration=0.01, dt=1e-3)
    assert kin.meta["engine_parts"] == ["resolver PseudoInverse: compiled", "task 1 EndEffectorTask: compiled"]
    dyn = peintre.simulate(ARM, Q_HOLD, None, 0.01, controller=PD(Q_HOLD))
    assert dyn.meta["engine_parts"] == ["controller PD: compiled"]
    batch = peintre.simulate_batch(ARM, [Q_HOLD, Q_HOLD], None, 0.01, controller=PD(Q_HOLD))
    assert batch.meta["engine_parts"] == ["controller PD: compiled"]


def test_the_hqp_controller_is_reported_as_a_compiled_tick_not_a_python_callable():
    from peintre.control import HQPTaskSpace

    ctrl = HQPTaskSpace(CIRCLE, model=ARM, dt=1e-3, tau_max=200.0)
    res = peintre.simulate(ARM, Q0, None, 0.01, controller=ctrl)
    assert res.meta["engine"] == "python"
    assert res.meta["engine_reason"] == "HQPTaskSpace runs one compiled tick per control period from the Python loop"
    assert res.meta["engine_parts"][0].startswith("controller HQPTaskSpace: compiled tick")
