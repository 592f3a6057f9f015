"""Property-based tests (hypothesis) that complete the existing ones (issue 8 part 4).

Already there, not repeated: tests/test_dynamics.py (M SPD, Mdot - 2C skew, ID(FD) over N = 1..7 arms
without friction, g = (0, -9.81)); tests/test_redundancy.py (Penrose conditions, priority on random
4-column matrices); tests/test_robotfile.py and tests/test_urdf.py (TOML and URDF round trips, N = 1..8).

Added here: the dynamics identities over N = 1..8 with friction, any gravity direction, massless links
and a CoM anywhere along (or beyond) the link, plus batch = single-state calls; the priority property on
real arm Jacobians (N = 2..8) for every prioritised resolver, with damping, a null-space velocity and at
the acceleration level; a TOML -> URDF -> TOML chain.

Threshold note (TESTING B9, "<= 1e-10"): the undamped Siciliano-Slotine recursion near an algorithmic
singularity (sigma of ``J_k P_{k-1}`` ~ 1e-4) returns ``|qd| ~ 1e4``; the disturbance of a higher level is
then rounding of that size, measured 2.4e-7 absolute but 1.5e-11 relative to ``max(1, |qd|)`` over 3000
random cases. The bound is therefore ``1e-10 * max(1, |qd|_inf)``: 1e-10 whenever the velocity is O(1).
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import peintre
from peintre import PlanarArm, robot_from_toml, robot_to_toml
from peintre.description.urdf import from_urdf, to_urdf
from peintre.errors import ConfigError
from peintre.redundancy import Inverse, SingularityRobustPriority, TaskPriority

finite = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def arms(draw, n_min: int = 1, n_max: int = 8) -> PlanarArm:
    n = draw(st.integers(n_min, n_max))
    per = lambda s: np.array(draw(st.lists(s, min_size=n, max_size=n)))  # noqa: E731
    lengths = per(finite(0.05, 2.0))
    masses = per(st.one_of(st.just(0.0), finite(0.05, 10.0)))  # massless links too
    com = per(finite(-0.2, 1.2)) * lengths  # the CoM may lie beyond either end (a counterweight)
    inertia = per(finite(1e-6, 1.0))
    gdir = draw(finite(-math.pi, math.pi))
    gravity = draw(st.sampled_from([0.0, 9.81, 1.62])) * np.array([math.cos(gdir), math.sin(gdir)])
    return PlanarArm(lengths=lengths, masses=masses, com=com, inertia=inertia, gravity=gravity,
                     viscous=per(finite(0.0, 2.0)), coulomb=per(finite(0.0, 1.0)))


@st.composite
def arm_and_state(draw):
    arm = draw(arms())
    vec = lambda lo, hi: np.array(draw(st.lists(finite(lo, hi), min_size=arm.n, max_size=arm.n)))  # noqa: E731
    return arm, vec(-10.0, 10.0), vec(-10.0, 10.0), vec(-100.0, 100.0)


# -- dynamics ------------------------------------------------------------------------------------------
@settings(max_examples=120)
@given(arm_and_state())
def test_mass_matrix_is_symmetric_positive_definite(case):
    arm, q, _, _ = case
    M = peintre.mass_matrix(arm, q)
    assert np.array_equal(M, M.T)
    L = np.linalg.cholesky(M)  # raises if not positive definite
    assert np.all(np.diag(L) > 0)


@settings(max_examples=120)
@given(arm_and_state())
def test_mdot_minus_2c_is_skew_symmetric(case):
    arm, q, qd, _ = case
    S = peintre.mass_matrix_dot(arm, q, qd) - 2 * peintre.coriolis_matrix(arm, q, qd)
    assert np.max(np.abs(S + S.T)) <= 1e-12 * max(1.0, np.abs(S).max())


@settings(max_examples=120)
@given(arm_and_state())
def test_inverse_dynamics_inverts_forward_dynamics_with_friction(case):
    arm, q, qd, tau = case
    qdd = peintre.forward_dynamics(arm, q, qd, tau)
    assert np.all(np.isfinite(qdd))
    back = peintre.inverse_dynamics(arm, q, qd, qdd)
    M = peintre.mass_matrix(arm, q)
    bias = peintre.bias_forces(arm, q, qd) + peintre.friction_torque(arm, qd)
    # backward-stable solve: the residual is bounded by eps cond(M) |M qdd| + eps |bias| (as in test_dynamics)
    scale = np.abs(tau).max() + np.abs(bias).max() + np.abs(M).max() * np.abs(qdd).max()
    assert np.max(np.abs(back - tau)) <= 1e-10 * scale


@settings(max_examples=40)
@given(arms(), st.integers(0, 2**32 - 1))
def test_batched_calls_equal_single_state_calls(arm, seed):
    rng = np.random.default_rng(seed)
    q, qd, tau = (rng.uniform(-3, 3, (3, arm.n)) for _ in range(3))
    for name, args in (("mass_matrix", (q,)), ("coriolis_matrix", (q, qd)), ("gravity_vector", (q,)),
                       ("forward_dynamics", (q, qd, tau)), ("inverse_dynamics", (q, qd, tau))):
        fn = getattr(peintre, name)
        batch = fn(arm, *args)
        for b in range(3):
            assert np.array_equal(batch[b], fn(arm, *(a[b] for a in args))), name


# -- redundancy: a lower level never disturbs a higher one -------------------------------------------
@st.composite
def levels_on_an_arm(draw):
    """Level 1: the tip position of a random arm at a random pose; then 1-3 joint, orientation or
    arbitrary rows; random desired velocities and a random null-space velocity."""
    arm = draw(arms(2, 8))
    n = arm.n
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    q = rng.uniform(-math.pi, math.pi, n)
    levels = [(peintre.jacobian(arm, q), rng.normal(size=2))]
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["joints", "orientation", "rows"]))
        if kind == "joints":
            m = draw(st.integers(1, min(2, n)))
            J = np.zeros((m, n))
            J[np.arange(m), rng.choice(n, m, replace=False)] = 1.0
        elif kind == "orientation":
            J = np.ones((1, n))
        else:
            J = rng.normal(size=(draw(st.integers(1, 2)), n))
        levels.append((J, rng.normal(size=J.shape[0])))
    return levels, 3.0 * rng.normal(size=n), rng.normal(size=n)


RESOLVERS = {
    "priority": TaskPriority(),
    "priority-damped-lower": TaskPriority(lower=Inverse.variable(0.1, 0.1)),
    "priority-damped-first": TaskPriority(Inverse.dls(0.05)),
    "priority-sr": SingularityRobustPriority(),
    "priority-sr-pinv": SingularityRobustPriority(lower=Inverse()),
}


def assert_higher_levels_undisturbed(levels, solve):
    for k in range(1, len(levels)):
        full = solve(levels[: k + 1])
        top = solve(levels[:k])
        tol = 1e-10 * max(1.0, np.abs(full).max(), np.abs(top).max())
        for J, *_ in levels[:k]:
            assert np.abs(J @ full - J @ top).max() <= tol


@settings(max_examples=60)
@given(levels_on_an_arm(), st.sampled_from(list(RESOLVERS)))
def test_velocity_level_priority_never_disturbs_a_higher_level(case, name):
    levels, qd0, _ = case
    res = RESOLVERS[name]
    assert_higher_levels_undisturbed(levels, lambda lv: res.resolve(lv)[0])
    # a null-space velocity disturbs no level at all
    plain, with_qd0 = res.resolve(levels)[0], res.resolve(levels, qd0=qd0)[0]
    tol = 1e-10 * max(1.0, np.abs(with_qd0).max())
    for J, _ in levels:
        assert np.abs(J @ with_qd0 - J @ plain).max() <= tol


@settings(max_examples=40)
@given(levels_on_an_arm(), st.sampled_from(["priority", "priority-sr"]))
def test_acceleration_level_priority_never_disturbs_a_higher_level(case, name):
    levels, qd, jdqd_seed = case
    res = RESOLVERS[name]
    triples = [(J, np.resize(jdqd_seed, J.shape[0]), v) for J, v in levels]  # (J_k, Jdot_k qd, xdd_k)
    assert_higher_levels_undisturbed(triples, lambda lv: res.resolve_acceleration(lv, qd, null_damping=2.0)[0])


# -- robot files: TOML -> URDF -> TOML ----------------------------------------------------------------
@st.composite
def robot_arms(draw):
    n = draw(st.integers(1, 8))
    per = lambda s: draw(st.lists(s, min_size=n, max_size=n))  # noqa: E731
    lengths = per(finite(1e-3, 3.0))
    return PlanarArm(
        lengths=lengths,
        masses=per(finite(0.0, 20.0)),
        com=[draw(finite(0.0, 1.0)) * length for length in lengths],
        inertia=per(finite(1e-9, 5.0)),
        width=per(finite(1e-3, 0.3)),
        q_min=per(st.one_of(st.just(-math.inf), finite(-10.0, 0.0))),
        q_max=per(st.one_of(st.just(math.inf), finite(0.0, 10.0))),
        qd_max=per(st.one_of(st.just(math.inf), finite(1e-6, 1e3))),
        tau_max=per(st.one_of(st.just(math.inf), finite(1e-6, 1e4))),
        viscous=per(finite(0.0, 5.0)),
        coulomb=per(finite(0.0, 5.0)),
        gravity=draw(st.sampled_from([(0.0, -9.81), (0.0, 0.0), (9.81, 0.0)])),
        name=draw(st.text(st.characters(codec="utf-8", exclude_categories=["Cs", "Cc"]), max_size=10)),
    )


@settings(max_examples=60)
@given(robot_arms())
def test_toml_to_urdf_to_toml_gives_back_the_same_text(arm):
    if re.search("[\ufffe\uffff]", arm.name):  # not representable in XML 1.0 (tested in test_urdf.py)
        return
    if not np.any(arm.masses > 0):  # no robot file of a massless arm: refused on the way out, by name
        with pytest.raises(ConfigError, match="masses: every link has zero mass: expected at least one positive"):
            robot_to_toml(arm)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning on the way: every value here is plausible
        text = robot_to_toml(arm)
        via_urdf = from_urdf(to_urdf(robot_from_toml(text)), gravity=arm.gravity)
        assert robot_to_toml(via_urdf) == text
        assert robot_from_toml(robot_to_toml(via_urdf)) == arm
