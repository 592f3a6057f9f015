"""A catalogue of hostile inputs (issue 8, TESTING F 28-29 and H 35-37): each case asserts a clear error
(its type and what the message names) or a documented, measured behaviour; never a traceback from deep
inside numpy, never a silent NaN.

Already covered elsewhere (referenced, not repeated here):

- robot files, tests/test_robotfile.py: malformed TOML with line and column, unknown keys with "did you
  mean", missing keys, wrong types (bool, list, table, date, str), zero / negative / NaN / inf values of
  every key, q_min > q_max (radians, degrees, mixed), radians and degrees together, bad gravity, odd
  gravity and CoM warnings, missing file, not UTF-8;
- the PlanarArm API, tests/test_model.py: arrays of different lengths, wrong types, every value rule;
- URDF, tests/test_urdf.py: malformed XML (string and file), wrong or missing axis, bad origins, missing
  inertial / mass / inertia, unknown joint types, branches, bad limits, file errors;
- tests/test_simulate.py: a NaN torque at t = 0.5 s, Kp = 1e9 with Euler, adaptive solver failure,
  saturation of a compiled PD; tests/test_clik.py: K dt >= 2, kinematic divergence; tests/test_ik.py:
  targets beyond the reach, start outside the limits.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

import peintre
from peintre import (
    Circle,
    JointSpline,
    Line,
    PlanarArm,
    load_robot,
    robot_from_toml,
    robot_to_toml,
    simulate,
    simulate_batch,
    simulate_kinematic,
    solve_ik,
)
from peintre.control import PD, ConstantTorque, TaskSpaceOneLayer
from peintre.description.urdf import from_urdf, to_urdf
from peintre.errors import ArgumentTypeError, ConfigError, ShapeError, SimulationDiverged
from peintre.redundancy import Inverse, PseudoInverse, SingularityRobustPriority, TaskPriority
from peintre.simulation.guard import ControllerFailed
from peintre.tasks import EndEffectorTask, JointLimitDistance, JointTask

ARM = PlanarArm.default()
Q = np.array([0.3, -0.5, 0.7, 0.2])
QD = np.array([0.4, 0.1, -0.6, 0.9])
X = np.array([1.0, -2.0, 0.5, 0.25])  # a qdd or a tau

# every public kinematics / dynamics function and its joint-array arguments after `arm`
FUNCS = {
    "forward_kinematics": ("q",),
    "joint_positions": ("q",),
    "com_positions": ("q",),
    "link_transforms": ("q",),
    "jacobian": ("q",),
    "com_jacobians": ("q",),
    "singular_values": ("q",),
    "manipulability": ("q",),
    "mass_matrix": ("q",),
    "gravity_vector": ("q",),
    "potential_energy": ("q",),
    "jacobian_dot": ("q", "qd"),
    "jacobian_dot_qd": ("q", "qd"),
    "coriolis_matrix": ("q", "qd"),
    "mass_matrix_dot": ("q", "qd"),
    "bias_forces": ("q", "qd"),
    "kinetic_energy": ("q", "qd"),
    "total_energy": ("q", "qd"),
    "friction_torque": ("qd",),
    "inverse_dynamics": ("q", "qd", "qdd"),
    "forward_dynamics": ("q", "qd", "tau"),
}
VALUES = {"q": Q, "qd": QD, "qdd": X, "tau": X}
ARGS = [(f, a) for f, names in FUNCS.items() for a in names]


def call(fname: str, arm=ARM, **override):
    fn = getattr(peintre, fname)
    return fn(arm, *(override.get(a, VALUES[a]) for a in FUNCS[fname]))


# ================================================================================================
# API input
# ================================================================================================
@pytest.mark.parametrize("fname, arg", ARGS, ids=[f"{f}-{a}" for f, a in ARGS])
def test_wrong_length_names_the_argument_and_both_shapes(fname, arg):
    with pytest.raises(ShapeError, match=rf"^{arg}: expected shape \(\.\.\., 4\) for a 4-joint arm, got \(3,\)$"):
        call(fname, **{arg: VALUES[arg][:3]})
    # a batch of wrong rows too, not an IndexError or a broadcast
    with pytest.raises(ShapeError, match=rf"^{arg}: expected shape \(\.\.\., 4\) for a 4-joint arm, got \(5, 2\)$"):
        call(fname, **{arg: np.zeros((5, 2))})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("fname, arg", ARGS, ids=[f"{f}-{a}" for f, a in ARGS])
def test_non_finite_input_names_the_argument_value_and_index(fname, arg, bad):
    arr = VALUES[arg].copy()
    arr[2] = bad
    # a float64 ndarray takes the compiled single-state fast paths: they must not return NaN silently
    for given, index in ((arr, r"\(2,\)"), (arr.tolist(), r"\(2,\)"), (np.stack([VALUES[arg], arr]), r"\(1, 2\)")):
        with pytest.raises(ShapeError, match=rf"^{arg}: holds a non-finite value {bad} at index {index}$"):
            call(fname, **{arg: given})


@pytest.mark.parametrize("fname", list(FUNCS))
def test_integer_and_list_inputs_work_and_give_float_results(fname):
    ints = {a: [1, -2, 0, 3] for a in FUNCS[fname]}
    got = np.asarray(call(fname, **{a: v for a, v in ints.items()}))
    want = np.asarray(call(fname, **{a: np.array(v, dtype=float) for a, v in ints.items()}))
    assert got.dtype == np.float64 and np.array_equal(got, want)
    # float32 and non-contiguous views are converted, not misread
    f32 = {a: np.array([0.5, -0.25, 1.0, 2.0], dtype=np.float32) for a in FUNCS[fname]}
    strided = {a: np.repeat(np.array([0.5, -0.25, 1.0, 2.0]), 2)[::2] for a in FUNCS[fname]}
    base = np.asarray(call(fname, **{a: np.array([0.5, -0.25, 1.0, 2.0]) for a in FUNCS[fname]}))
    assert np.array_equal(np.asarray(call(fname, **f32)), base)
    assert np.array_equal(np.asarray(call(fname, **strided)), base)


MULTI = [f for f, names in FUNCS.items() if len(names) > 1]


@pytest.mark.parametrize("fname", MULTI)
def test_batch_shapes_that_do_not_broadcast_name_every_shape(fname):
    names = FUNCS[fname]
    shapes = [(3, 4), (2, 4)] + [(4,)] * (len(names) - 2)
    args = {a: np.zeros(s) for a, s in zip(names, shapes, strict=True)}
    desc = ", ".join(f"{a} {s}" for a, s in zip(names, shapes, strict=True))
    with pytest.raises(ShapeError, match="^batch shapes do not broadcast: " + re.escape(desc) + "$"):
        call(fname, **args)


@pytest.mark.parametrize("fname", MULTI)
def test_batch_shapes_that_broadcast_equal_a_loop(fname):
    names = FUNCS[fname]
    rng = np.random.default_rng(1)
    first, second = rng.normal(size=(2, 1, 4)), rng.normal(size=(3, 4))
    args = {names[0]: first, names[1]: second, **{a: X for a in names[2:]}}
    out = np.asarray(call(fname, **args))
    assert out.shape[:2] == (2, 3)
    for i in range(2):
        for j in range(3):
            one = call(fname, **{names[0]: first[i, 0], names[1]: second[j], **{a: X for a in names[2:]}})
            np.testing.assert_allclose(out[i, j], one, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("fname", list(FUNCS))
@pytest.mark.parametrize("not_an_arm", [{"n": 4}, None, "peintre-4r"], ids=["dict", "None", "str"])
def test_an_arm_that_is_not_a_planar_arm_is_named(fname, not_an_arm):
    with pytest.raises(TypeError, match=rf"^arm: expected a PlanarArm, got {type(not_an_arm).__name__}$"):
        call(fname, arm=not_an_arm)


@pytest.mark.parametrize(
    "q, words",
    [
        ("abc", "q: expected an array of numbers of shape (..., 4), got 'abc'"),
        (0.5, "q: expected shape (..., 4) for a 4-joint arm, got ()"),
        ([[0.0, 1.0], [2.0]], "q: expected an array of numbers of shape (..., 4)"),
        ([None, 0.0, 0.0, 0.0], "q: holds a non-finite value nan at index (0,)"),  # None -> nan, then refused
    ],
    ids=["string", "scalar", "ragged", "None-entry"],
)
def test_non_numeric_scalar_and_ragged_q(q, words):
    for fn in (peintre.jacobian, peintre.mass_matrix, peintre.forward_kinematics):
        with pytest.raises(ShapeError) as info:
            fn(ARM, q)
        assert words in str(info.value)


def test_solve_ik_and_simulations_refuse_a_non_arm():
    circle = Circle((0.5, 0.5), 0.5, 1.0)
    for call_it in (
        lambda: solve_ik(None, [1.0, 0.0], [0.0] * 4),
        lambda: simulate("arm", np.zeros(4), None, 0.01),
        lambda: simulate_batch("arm", np.zeros((2, 4)), None, 0.01),
        lambda: simulate_kinematic({"n": 4}, EndEffectorTask(circle), [0.1] * 4),
    ):
        with pytest.raises(ArgumentTypeError, match=r"^arm: expected a PlanarArm( or a SpatialArm)?, got "):
            call_it()


# ================================================================================================
# robot files and URDF (what tests/test_robotfile.py and tests/test_urdf.py do not already cover)
# ================================================================================================
def robot_text(lengths, masses) -> str:
    parts = ['name = "chain"']
    for length, mass in zip(lengths, masses, strict=True):
        parts.append(f"\n[[link]]\nlength = {length!r}\nmass = {mass!r}")
    return "\n".join(parts) + "\n"


def test_one_link_robot_file_works_end_to_end(tmp_path):
    path = tmp_path / "pendulum.toml"
    path.write_text(robot_text([1.0], [3.0]))
    arm = load_robot(path)
    assert arm.n == 1 and from_urdf(to_urdf(arm), gravity=arm.gravity) == arm
    assert peintre.forward_kinematics(arm, [0.0]).tolist() == [1.0, 0.0]
    assert peintre.jacobian(arm, [0.0]).shape == (2, 1)
    # a rod about its end: M = m (l^2 + w^2) / 12 + m (l/2)^2; G = m g l / 2 cos q
    m_closed = 3.0 * (1.0 + 0.05**2) / 12 + 3.0 * 0.25
    assert peintre.mass_matrix(arm, [0.7])[0, 0] == pytest.approx(m_closed, rel=1e-14)
    assert peintre.gravity_vector(arm, [0.7])[0] == pytest.approx(3.0 * 9.81 * 0.5 * math.cos(0.7), rel=1e-14)
    qdd = peintre.forward_dynamics(arm, [0.7], [1.0], [2.0])
    assert peintre.inverse_dynamics(arm, [0.7], [1.0], qdd)[0] == pytest.approx(2.0, rel=1e-13)
    res = simulate(arm, [0.0], None, 0.05)
    assert res.q.shape == (51, 1) and res.meta["energy_drift_rel"] <= 1e-10  # measured ~2e-14


def test_fifty_link_robot_file_works_end_to_end(tmp_path):
    n = 50
    path = tmp_path / "snake.toml"
    path.write_text(robot_text([0.04] * n, [0.2] * n))
    arm = load_robot(path)
    assert arm.n == n and robot_from_toml(robot_to_toml(arm)) == arm
    assert from_urdf(to_urdf(arm), gravity=arm.gravity) == arm
    assert peintre.forward_kinematics(arm, np.zeros(n)) == pytest.approx([2.0, 0.0], abs=1e-12)
    q = np.linspace(-0.3, 0.4, n)
    qd = np.linspace(1.0, -1.0, n)
    M = peintre.mass_matrix(arm, q)
    assert np.array_equal(M, M.T)
    np.linalg.cholesky(M)  # SPD (cond ~ 4e5 here)
    tau = np.linspace(-1.0, 1.0, n)
    back = peintre.inverse_dynamics(arm, q, qd, peintre.forward_dynamics(arm, q, qd, tau))
    assert np.max(np.abs(back - tau)) <= 1e-9  # measured 1.3e-13
    res = simulate(arm, q, qd, 0.05)
    assert res.q.shape == (51, n) and np.all(np.isfinite(res.q))
    assert res.meta["energy_drift_rel"] <= 1e-6  # measured 6.0e-8 (50 light links: fast modes for RK4 at 1 kHz)
    circle = Circle((0.5, 0.5), 0.3, 1.0)
    q0 = solve_ik(arm, circle.evaluate(0.0)[0], np.full(n, 0.05)).q
    kin = simulate_kinematic(arm, EndEffectorTask(circle), q0, duration=0.05)
    assert kin["task_error"].max() <= 1e-6 and kin.meta["sigma_min_min"] > 0


def test_bad_value_in_a_later_link_names_file_key_value_expectation_and_line(tmp_path):
    text = robot_text([0.5, 0.4, 0.3], [2.0, 1.0, -1.5])
    path = tmp_path / "arm.toml"
    path.write_text(text)
    line = 1 + text.splitlines().index("mass = -1.5")
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    e = info.value
    assert (e.source, e.key, e.value) == (str(path), "link[2].mass", -1.5)
    assert str(e) == f"{path}: link[2].mass: expected a non-negative finite number, got -1.5; unit kg (line {line})"


def test_duplicate_key_is_malformed_toml_with_the_line(tmp_path):
    path = tmp_path / "dup.toml"
    path.write_text("[[link]]\nlength = 1.0\nmass = 1.0\nmass = 2.0\n")
    with pytest.raises(ConfigError, match=r"dup\.toml: malformed TOML: .*line 4.*\n    4 \| mass = 2\.0"):
        load_robot(path)


@pytest.mark.parametrize("text", ["", "# only a comment\n", 'name = "x"\n'], ids=["empty", "comment", "no-link"])
def test_a_file_without_links_is_refused_by_name(tmp_path, text):
    path = tmp_path / "empty.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}: link: no links: expected at least one"):
        load_robot(path)


def test_loaders_refuse_wrong_argument_types_by_name():
    with pytest.raises(TypeError, match=r"^path: expected a robot file path or a shipped robot name, got NoneType"):
        load_robot(None)
    with pytest.raises(TypeError, match=r"^text: expected the TOML text as a str, got bytes"):
        robot_from_toml(b"[[link]]\nlength = 1.0\nmass = 1.0\n")
    with pytest.raises(TypeError, match=r"^path_or_xml: expected URDF text or a file path, got int"):
        from_urdf(123)
    with pytest.raises(ConfigError, match=r"path_or_xml: empty; expected URDF text"):
        from_urdf("  \n")


@pytest.mark.parametrize(
    "pattern, repl, words",
    [
        (r'(<joint name="joint2".*?<origin xyz=")0\.8', r"\g<1>nan", "joint 'joint2': <xyz='nan 0.0 0.0'>: "
         "expected 3 finite numbers"),
        (r'(<joint name="joint3".*?<origin xyz=")0\.6', r"\g<1>inf", "joint 'joint3': <xyz='inf 0.0 0.0'>"),
        (r'izz="[^"]*"', 'izz="inf"', "link 'link1': inertia izz = inf: expected a finite number (kg m^2)"),
    ],
    ids=["nan-origin", "inf-origin", "inf-izz"],
)
def test_urdf_non_finite_numbers_name_the_joint_or_link(pattern, repl, words):
    text = re.sub(pattern, repl, to_urdf(ARM), count=1, flags=re.S)
    with pytest.raises(ConfigError) as info:
        from_urdf(text)
    assert words in str(info.value)


def test_urdf_bad_gravity_argument_is_named_once():
    with pytest.raises(ConfigError) as info:
        from_urdf(to_urdf(ARM), gravity=[0.0, math.nan])
    assert str(info.value).startswith("<urdf string>: gravity: expected 2 finite numbers (gx, gy)")
    assert "gravity: gravity" not in str(info.value)


# ================================================================================================
# tasks: unreachable targets, singular paths, conflicting tasks, limits
# ================================================================================================
def test_ik_target_inside_the_inner_disc_returns_the_folded_closest_pose():
    arm = PlanarArm.from_bars([1.0, 0.3], [1.0, 1.0])  # reaches the annulus 0.7 <= r <= 1.3
    target = np.array([0.06, 0.08])  # 0.1 m from the base
    res = solve_ik(arm, target, [0.5, 0.5])
    assert res.status == "unreachable" and res.success is False and np.all(np.isfinite(res.q))
    assert res.error == pytest.approx(0.7 - 0.1, abs=1e-12)  # the best possible
    tip = peintre.forward_kinematics(arm, res.q)
    assert tip[0] * target[1] - tip[1] * target[0] == pytest.approx(0.0, abs=1e-12) and tip @ target > 0
    assert "inside the unreachable disc of radius 0.7 m" in res.message


def test_ik_unreachable_pose_returns_the_closest_pose_it_visited():
    res = solve_ik(ARM, [1.95, 0.0, math.pi], [0.1, 0.1, 0.1, 0.1])
    assert res.status == "unreachable" and not res.success and np.all(np.isfinite(res.iterates))
    # recomputed independently from every iterate: the result is the best of them
    dist = np.linalg.norm(peintre.forward_kinematics(ARM, res.iterates) - [1.95, 0.0], axis=1)
    assert res.error == pytest.approx(dist.min(), abs=1e-12)
    assert np.array_equal(res.q, res.iterates[int(np.argmin(res.history))])


def test_ik_from_a_singular_pose_aimed_at_the_base_stalls_and_says_why():
    res = solve_ik(ARM, [0.0, 0.0], [0.0] * 4)  # stretched: J^T e = 0, no step can be taken
    assert res.status == "max_iter" and not res.success and np.all(np.isfinite(res.q))
    assert "stalled" in res.message and "sigma_min of J = 0 m" in res.message


def dls_bound_holds(res, path, gain, lam):
    """With epsilon = lambda_max the variable DLS inverse has norm <= 1 / lambda_max (any sigma)."""
    v = path.evaluate(res.t)[1] + gain * (res["r_d"] - res["r"])
    return np.all(np.linalg.norm(res.qd, axis=1) <= np.linalg.norm(v, axis=1) / lam * (1 + 1e-9) + 1e-12)


def test_circle_through_the_base_of_a_two_link_arm():
    """For l1 = l2 the base is a singular point (folded arm): sigma_min ~ 0 is reported; DLS stays bounded."""
    arm = PlanarArm.from_bars([0.5, 0.5], [1.0, 1.0])
    circle = Circle((0.4, 0.0), 0.4, 2.0)  # passes through (0, 0) at t = 1.5 s
    q0 = solve_ik(arm, circle.evaluate(0.0)[0], [0.3, 1.0]).q
    plain = simulate_kinematic(arm, EndEffectorTask(circle, gain=10.0), q0)
    assert plain.meta["sigma_min_min"] <= 1e-6  # measured 3e-14
    assert any(w.startswith("singular: sigma_min of J fell to") and "t = 1.5 s" in w for w in plain.meta["warnings"])
    lam = 0.05
    damped = simulate_kinematic(arm, EndEffectorTask(circle, gain=10.0), q0,
                                resolver=PseudoInverse(Inverse.variable(lam, lam)))
    assert np.all(np.isfinite(damped.q)) and dls_bound_holds(damped, circle, 10.0, lam)
    assert damped.meta["sigma_min_min"] < 1e-3 and damped["damping"].max() > 0.9 * lam
    assert damped["task_error"].max() <= 0.025  # measured 4.6e-3: the price of damping near the base


@pytest.mark.allow_infeasible("reach")
def test_line_through_the_stretched_pose():
    """A line from inside the workspace to 0.5 m beyond the reach: the pseudo-inverse flags the crossing,
    DLS stays bounded and ends stretched toward the target."""
    line = Line((1.5, 0.0), (2.5, 0.0), 2.0)
    q0 = solve_ik(ARM, [1.5, 0.0], [0.3, 0.5, 0.5, 0.5]).q
    plain = simulate_kinematic(ARM, EndEffectorTask(line, gain=10.0), q0)
    assert np.abs(plain.qd).max() > 1e3  # measured 3.8e3 rad/s: reported, not hidden
    assert any(w.startswith("unreliable integration") for w in plain.meta["warnings"])
    lam = 0.05
    damped = simulate_kinematic(ARM, EndEffectorTask(line, gain=10.0), q0,
                                resolver=PseudoInverse(Inverse.variable(lam, lam)))
    assert np.all(np.isfinite(damped.q)) and dls_bound_holds(damped, line, 10.0, lam)
    assert damped.meta["sigma_min_min"] <= 1e-6  # measured 1.3e-10
    assert any(w.startswith("singular") for w in damped.meta["warnings"])
    assert damped["task_error"][-1] == pytest.approx(0.5, abs=1e-3)  # stretched, 0.5 m short


def test_conflicting_tasks_keep_the_primary_task():
    circle = Circle((0.5, 0.5), 0.5, 1.0)
    q0 = solve_ik(ARM, circle.evaluate(0.0)[0], [0.3, 0.5, 0.5, 0.5]).q
    tasks = [EndEffectorTask(circle, gain=10.0), JointTask(0, 2.5, gain=5.0)]  # q1 = 2.5 rad: incompatible
    robust = simulate_kinematic(ARM, tasks, q0, resolver=SingularityRobustPriority())
    assert robust["task_error"].max() <= 1e-6  # measured 2e-9
    assert robust["level2_error"][-1] >= 0.5  # measured 0.97 rad: the secondary task gives way
    plain = simulate_kinematic(ARM, tasks, q0, resolver=TaskPriority())
    # the undamped priority meets the algorithmic singularity (level 2's sigma_min falls to 1.28e-3 at
    # t ~ 1 s) and loses the primary task there. How violently it crosses depends on round-off: with the
    # tip summed by fk_k the step is 0.2 rad (task error 0.036 m); with the former suffix-summed tip it was
    # 2.86 rad in one step (task error 1.34 m, and the "a singularity was crossed" warning).
    assert plain.meta["sigma_min_min"] <= 2e-3
    assert plain["task_error"].max() >= 1e-2 >= 1e4 * robust["task_error"].max()


def test_start_outside_joint_limits_in_a_kinematic_run():
    arm = ARM.replace(q_min=[-1.0] * 4, q_max=[1.0] * 4)
    circle = Circle((0.5, 0.5), 0.5, 1.0)
    q0 = np.array([0.2, 1.6, 0.5, 0.5])
    with pytest.raises(ConfigError, match=r"^q0: q0\[1\] = 1\.6 rad is not strictly inside its limits \[-1, 1\] rad"):
        simulate_kinematic(arm, EndEffectorTask(circle), q0, objectives=JointLimitDistance())
    res = simulate_kinematic(arm, EndEffectorTask(circle), q0, duration=0.1)
    assert any(w.startswith("q2 outside its limits [-1, 1] rad: 1.6 rad at t = 0 s") for w in res.meta["warnings"])


def test_start_outside_joint_limits_in_a_dynamic_run():
    arm = ARM.replace(q_min=[-2.0] * 4, q_max=[2.0] * 4)
    res = simulate(arm, [0.0, 0.0, 0.0, 2.5], None, 0.01)
    assert res.meta["warnings"] == ["q4 outside its limits [-2, 2] rad: 2.5 rad at t = 0 s (on 100.0 % of the samples)"]


def test_trajectories_refuse_non_finite_times():
    for path in (Circle(), Line((0, 0), (1, 1), 1.0), JointSpline([0.0] * 4, [1.0] * 4, 1.0)):
        with pytest.raises(ShapeError, match=r"^t: holds a non-finite time: \[0\.0, nan\]$"):
            path.evaluate([0.0, math.nan])
        with pytest.raises(ShapeError, match=r"^t: expected times in s"):
            path.evaluate("soon")


# ================================================================================================
# simulation
# ================================================================================================
@pytest.mark.allow_infeasible("gains")
def test_gains_too_stiff_for_the_step_name_time_variable_joint_and_remedy():
    ctrl = PD(np.full(4, -math.pi / 4), gains=(3e3, 0.0))
    with pytest.raises(SimulationDiverged) as info:
        simulate(ARM, np.zeros(4), None, 5.0, dt=1e-2, integrator="euler", controller=ctrl)
    err = info.value
    msg = str(err)
    assert 0 < err.time <= 0.1 and err.variable in ("q", "qd", "qdd") and err.joint in range(4)
    assert f"simulation diverged at t = {err.time:g} s: {err.variable}[{err.joint}] = " in msg
    assert f"at joint {err.joint} (0-based)" in msg
    for words in ("controller pd", "integrator euler", "dt = 0.01 s", "smaller dt", "smaller gains"):
        assert words in msg
    part = err.result
    assert part.meta["success"] is False and part.meta["message"] == msg
    assert part.t[-1] < err.time and all(np.all(np.isfinite(part[k])) for k in ("q", "qd", "qdd", "tau"))


def test_energy_guard_names_the_energy():
    with pytest.raises(SimulationDiverged) as info:
        simulate(ARM, np.zeros(4), None, 1.0, controller=[50.0, 0.0, 0.0, 0.0], energy_ratio=1e-2)
    err = info.value
    assert err.variable == "energy" and err.joint is None
    assert "the total energy changed by" in str(err) and "(energy blow-up)" in str(err)


def test_controller_returning_nan_names_time_joint_and_controller():
    def wobbly(t, q, qd):
        return np.array([0.0, 0.0, math.nan if t >= 0.3 else 0.0, 0.0])

    with pytest.raises(SimulationDiverged) as info:
        simulate(ARM, np.zeros(4), None, 1.0, controller=wobbly)
    err = info.value
    assert (err.variable, err.joint) == ("tau", 2) and err.time == pytest.approx(0.3)
    msg = str(err)
    assert "t = 0.3 s: tau[2] = nan at joint 2" in msg and "the controller wobbly returned a non-finite torque" in msg
    assert "Check the controller" in msg
    assert err.result.n_samples == 300 and np.all(np.isfinite(err.result.tau))


def test_controller_returning_a_huge_torque_is_stopped():
    with pytest.raises(SimulationDiverged, match=r"tau\[0\] = 1e\+12 at joint 0 \(0-based\), above the limit"):
        simulate(ARM, np.zeros(4), None, 0.1, controller=lambda t, q, qd: np.array([1e12, 0.0, 0.0, 0.0]))


def test_controller_that_raises_names_the_time_and_the_cause():
    def flaky(t, q, qd):
        if t >= 0.02:
            raise KeyError("gain table")
        return np.zeros(4)

    with pytest.raises(ControllerFailed) as info:
        simulate(ARM, np.zeros(4), None, 0.1, controller=flaky)
    err = info.value
    assert str(err) == "the controller 'flaky' failed at t = 0.02 s (sample 20): KeyError: 'gain table'"
    assert err.time == pytest.approx(0.02) and err.result.n_samples == 20 and err.result.meta["success"] is False


@pytest.mark.parametrize(
    "returned, words",
    [
        (None, "TypeError: float() argument must be a string or a real number, not 'NoneType'"),
        ("fast", "ValueError: could not convert string to float: 'fast'"),
        (np.zeros((2, 4)), "returned a torque of shape (2, 4), expected (4,)"),
    ],
    ids=["None", "str", "matrix"],
)
def test_controller_returning_something_that_is_not_a_torque(returned, words):
    with pytest.raises(ControllerFailed) as info:
        simulate(ARM, np.zeros(4), None, 0.01, controller=lambda t, q, qd: returned)
    assert "failed at t = 0 s (sample 0)" in str(info.value) and words in str(info.value)


@pytest.mark.allow_infeasible("torque", "gains")
def test_torque_saturation_holds_for_every_kind_of_controller():
    arm = ARM.replace(tau_max=[20.0, 10.0, 4.0, 1.0])
    target = np.array([1.0, -1.0, 1.0, -1.0])
    runs = {
        "python": simulate(arm, np.zeros(4), None, 0.5, controller=lambda t, q, qd: 500.0 * (target - q)),
        "one-layer": simulate(arm, [0.3, 0.5, 0.5, 0.5], None, 0.5, controller=TaskSpaceOneLayer(Circle(), kp=1e4)),
        "tighter": simulate(arm, np.zeros(4), None, 0.5, controller=PD(target, tau_max=[3.0, 30.0, 3.0, 0.5])),
    }
    limits = {"python": arm.tau_max, "one-layer": arm.tau_max, "tighter": np.minimum(arm.tau_max, [3, 30, 3, 0.5])}
    for name, res in runs.items():
        assert np.all(np.abs(res.tau) <= limits[name]), name
        assert np.any(np.abs(res["tau_cmd"]) > limits[name]), name
        frac = res.meta["saturated_fraction"]
        assert 0 < frac <= 1 and any(w.startswith("torque saturated in") for w in res.meta["warnings"]), name
    batch = simulate_batch(arm, np.zeros((3, 4)), None, 0.5, controller=PD(target, gains=(500.0, 5.0)))
    assert np.all(np.abs(batch.tau) <= arm.tau_max) and batch.meta["saturated_fraction"] > 0


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(dt=2e-3, control_dt=1e-3), ConfigError,
         "dt: dt = 0.002 s is larger than the control period control_dt = 0.001 s: expected dt <= control_dt"),
        (dict(dt=1e-3, control_dt=2.5e-3), ConfigError,
         "control_dt: control_dt = 0.0025 s must be a whole multiple of dt = 0.001 s"),
        (dict(dt=0.0), ShapeError, "dt: expected a positive finite number, got 0.0"),
        (dict(dt=-1e-3), ShapeError, "dt: expected a positive finite number, got -0.001"),
        (dict(dt=math.nan), ShapeError, "dt: expected a positive finite number, got nan"),
        (dict(dt=math.inf), ShapeError, "dt: expected a positive finite number, got inf"),
        (dict(control_dt=0.0), ShapeError, "control_dt: expected a positive finite number, got 0.0"),
        (dict(duration=0.0), ShapeError, "duration: expected a positive finite number, got 0.0"),
        (dict(duration=-1.0), ShapeError, "duration: expected a positive finite number, got -1.0"),
        (dict(duration=0.0105), ConfigError,
         "duration: duration = 0.0105 s must be a whole multiple of the control period 0.001 s"),
        (dict(sensor_noise=-1e-3), ConfigError, "sensor_noise: expected non-negative noise levels, got -0.001"),
        (dict(controller=[0.0, math.nan, 0.0, 0.0]), ShapeError,
         "controller: a constant torque (N m) was given, but tau: holds a non-finite value"),
        (dict(controller=ConstantTorque([1.0, 2.0, 3.0])), ShapeError,
         "tau: expected shape (4,) for a 4-joint arm, got (3,)"),
        (dict(controller=PD(np.zeros(4), gains=([1.0] * 3, [1.0] * 3))), ShapeError,
         "gains: kp: expected a number or 4 numbers (one per joint), got [1.0, 1.0, 1.0]"),
        (dict(q0=[0.0, 0.0, 0.0]), ShapeError, "q0: expected shape (4,), got (3,)"),
        (dict(q0=[0.0, math.inf, 0.0, 0.0]), ShapeError, "q0: holds a non-finite value"),
        (dict(qd0=[0.0, 0.0, math.nan, 0.0]), ShapeError, "qd0: holds a non-finite value"),
    ],
    ids=lambda v: None,
)
def test_simulation_arguments_are_validated(kwargs, error, words):
    args = {"q0": np.zeros(4), "qd0": None, "duration": 0.01, **kwargs}
    q0, qd0, duration = args.pop("q0"), args.pop("qd0"), args.pop("duration")
    with pytest.raises(error) as info:
        simulate(ARM, q0, qd0, duration, **args)
    assert words in str(info.value)


@pytest.mark.parametrize(
    "name, hint",
    [("RK4", "did you mean 'rk4'?"), ("dop835", "did you mean 'dop853'?"),
     ("semi_implicit_euler", "did you mean 'semi-implicit-euler'?"), ("leapfrog", "Expected one of: rk4, euler")],
)
def test_unknown_integrator_with_did_you_mean(name, hint):
    circle = Circle((0.5, 0.5), 0.5, 1.0)
    for run in (
        lambda: simulate(ARM, np.zeros(4), None, 0.01, integrator=name),
        lambda: simulate_batch(ARM, np.zeros((2, 4)), None, 0.01, integrator=name),
        lambda: simulate_kinematic(ARM, EndEffectorTask(circle), [0.1] * 4, integrator=name),
    ):
        with pytest.raises(ConfigError) as info:
            run()
        assert str(info.value).startswith(f"integrator: unknown integrator {name!r}") and hint in str(info.value)


def test_kinematic_run_arguments_are_validated():
    task = EndEffectorTask(Circle((0.5, 0.5), 0.5, 1.0))
    cases = [
        (dict(dt=0.0), "dt: expected a positive step in s, got 0.0"),
        (dict(dt=math.nan), "dt: expected a positive step in s, got nan"),
        (dict(duration=-1.0), "duration: expected a positive duration in s, got -1.0"),
        (dict(duration=0.0105), "duration: duration 0.0105 s is not a whole number of steps dt = 0.001 s"),
        (dict(integrator="semi-implicit-euler"), "expected one of rk4, euler, dop853, rk45, radau, lsoda for a "
         "kinematic run, got 'semi-implicit-euler'"),
    ]
    for kwargs, words in cases:
        with pytest.raises(ConfigError) as info:
            simulate_kinematic(ARM, task, [0.1] * 4, **kwargs)
        assert words in str(info.value), kwargs
    with pytest.raises(ArgumentTypeError, match="^resolver: expected a Resolver, got 'pinv'$"):
        simulate_kinematic(ARM, task, [0.1] * 4, resolver="pinv")
    with pytest.raises(ShapeError, match=r"^q0: expected shape \(\.\.\., 4\) for a 4-joint arm, got \(3,\)"):
        simulate_kinematic(ARM, task, [0.1] * 3)
    with pytest.raises(ShapeError, match=r"^q0: holds a non-finite value nan at index \(2,\)"):
        simulate_kinematic(ARM, task, [0.1, 0.1, math.nan, 0.1])


def test_batch_arguments_are_validated():
    with pytest.raises(ShapeError, match=r"^q0s: expected shape \(B, 4\), got \(4,\)"):
        simulate_batch(ARM, np.zeros(4), None, 0.01)
    with pytest.raises(ShapeError, match=r"^qd0s: expected shape \(3, 4\), got \(2, 4\)"):
        simulate_batch(ARM, np.zeros((3, 4)), np.zeros((2, 4)), 0.01)
    with pytest.raises(ConfigError, match="simulate_batch runs built-in controllers only"):
        simulate_batch(ARM, np.zeros((2, 4)), None, 0.01, controller=lambda t, q, qd: np.zeros(4))


def test_integer_lists_simulate_exactly_like_floats():
    a = simulate(ARM, [0, 1, 0, -1], [0, 0, 1, 0], 0.05, controller=[1, 0, 0, 0])
    b = simulate(ARM, np.array([0.0, 1.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0, 0.0]), 0.05,
                 controller=np.array([1.0, 0.0, 0.0, 0.0]))
    assert a.q.dtype == np.float64 and np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)


@pytest.mark.allow_infeasible()
def test_no_runtime_warnings_on_the_hostile_paths():
    """numpy RuntimeWarnings (divide by zero, invalid value) are silent-NaN symptoms: none is raised."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        simulate(ARM.replace(gravity=[0.0, 0.0]), np.zeros(4), [1.0, 0.0, 0.0, 0.0], 0.01)
        simulate(ARM.replace(masses=[0.0, 0.0, 0.0, 1.0]), np.zeros(4), None, 0.01)
        solve_ik(ARM, [0.0, 0.0], [0.0] * 4)
        solve_ik(ARM, [5.0, 0.0], [0.0] * 4)
        simulate_kinematic(ARM, EndEffectorTask(Line((1.5, 0.0), (2.5, 0.0), 0.5)), [0.3, 0.5, 0.5, 0.5],
                           resolver=PseudoInverse(Inverse.variable(0.05, 0.05)))
