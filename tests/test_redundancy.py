"""Redundancy resolution: linear algebra (TESTING B5, B6, B8) and every branch of every resolver (B9, B10)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peintre import PlanarArm, jacobian
from peintre._kernels import linalg as K
from peintre.errors import ArgumentTypeError, ConfigError, ShapeError
from peintre.redundancy import (
    Inverse,
    NullSpaceProjection,
    PseudoInverse,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
    condition_number,
    dls,
    make_resolver,
    nullspace_projector,
    pinv,
    smallest_singular_value,
    variable_damping,
)

ARM = PlanarArm.default()
RNG = np.random.default_rng(20240611)


def random_matrix(rng, m, n, *, smin=0.1, smax=3.0, rank=None):
    """U diag(s) V^T with singular values in [smin, smax] (the last ones exactly 0 beyond ``rank``)."""
    k = min(m, n)
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    s = np.sort(rng.uniform(smin, smax, size=k))[::-1]
    if rank is not None:
        s[rank:] = 0.0
    return U[:, :k] @ np.diag(s) @ V[:, :k].T


matrices = st.builds(
    lambda seed, m, n, deficient: random_matrix(
        np.random.default_rng(seed), m, n, rank=(min(m, n) - 1 if deficient and min(m, n) > 1 else None)
    ),
    st.integers(0, 2**32 - 1),
    st.integers(1, 4),
    st.integers(1, 6),
    st.booleans(),
)


def penrose_residuals(A, X):
    return (
        np.abs(A @ X @ A - A).max(),
        np.abs(X @ A @ X - X).max(),
        np.abs((A @ X).T - A @ X).max(),
        np.abs((X @ A).T - X @ A).max(),
    )


# -- pseudo-inverse (B5) -------------------------------------------------------------------------
@settings(max_examples=150, deadline=None)
@given(matrices)
def test_pinv_penrose_conditions(A):
    assert max(penrose_residuals(A, pinv(A))) <= 1e-12


@settings(max_examples=150, deadline=None)
@given(matrices)
def test_compiled_svd_and_inverse_match_numpy(A):
    U, s, V = K.svd_small(A)
    assert np.allclose(s, np.linalg.svd(A, compute_uv=False), rtol=0, atol=1e-12)
    assert np.abs(U @ np.diag(s) @ V.T - A).max() <= 1e-12
    X = K.inverse_from_svd(U, s, V, 0.0, 1e-10 * s[0])
    assert max(penrose_residuals(A, X)) <= 1e-12
    assert np.abs(X - pinv(A)).max() <= 1e-11


def test_pinv_right_inverse_when_full_row_rank():
    for q in RNG.uniform(-np.pi, np.pi, size=(50, 4)):
        J = jacobian(ARM, q)
        if smallest_singular_value(J) > 1e-6:
            assert np.abs(J @ pinv(J) - np.eye(2)).max() <= 1e-12


def test_pinv_batched_and_zero_matrix():
    Js = jacobian(ARM, RNG.uniform(-3, 3, size=(7, 4)))
    X = pinv(Js)
    assert X.shape == (7, 4, 2)
    assert np.allclose(X[3], pinv(Js[3]), atol=1e-15)
    assert np.array_equal(pinv(np.zeros((2, 4))), np.zeros((4, 2)))


def test_linalg_validates_its_input():
    with pytest.raises(ShapeError, match="expected shape"):
        pinv([1.0, 2.0])
    with pytest.raises(ShapeError, match="non-finite"):
        pinv([[1.0, np.nan]])
    with pytest.raises(ShapeError, match="non-negative"):
        dls([[1.0, 0.0]], -1.0)
    with pytest.raises(ShapeError, match="epsilon"):
        variable_damping(0.1, lambda_max=0.1, epsilon=0.0)


# -- null-space projector (B6) --------------------------------------------------------------------
@pytest.mark.parametrize("orientation, rank", [(False, 2), (True, 1)])
def test_nullspace_projector_identities(orientation, rank):
    for q in RNG.uniform(-np.pi, np.pi, size=(100, 4)):
        J = jacobian(ARM, q, orientation=orientation)
        P = nullspace_projector(J)
        assert np.abs(J @ P).max() <= 1e-12
        assert np.abs(P - P.T).max() <= 1e-12
        assert np.abs(P @ P - P).max() <= 1e-12
        assert np.linalg.matrix_rank(P, tol=1e-8) == rank


def test_nullspace_projector_at_singularity_has_larger_rank():
    J = jacobian(ARM, [0.3, 0.0, 0.0, 0.0])  # stretched: rank 1
    P = nullspace_projector(J)
    assert np.linalg.matrix_rank(P, tol=1e-8) == 3
    assert np.abs(J @ P).max() <= 1e-12


# -- damped least squares (B8) --------------------------------------------------------------------
def singular_configurations():
    return [np.array([th, 0.0, 0.0, 0.0]) for th in np.linspace(-3, 3, 7)] + [np.zeros(4)]


@pytest.mark.parametrize("lam", [1e-3, 0.01, 0.1, 1.0])
def test_dls_norm_bound_random_and_singular(lam):
    qs = list(RNG.uniform(-np.pi, np.pi, size=(100, 4))) + singular_configurations()
    for q in qs:
        X = dls(jacobian(ARM, q), lam)
        assert np.all(np.isfinite(X))
        assert np.linalg.norm(X, 2) <= 1 / (2 * lam) + 1e-12


def test_dls_variable_is_finite_at_exact_singularity():
    for q in singular_configurations():
        X = dls(jacobian(ARM, q), 0.1, epsilon=0.1)
        assert np.all(np.isfinite(X))
        assert np.linalg.norm(X, 2) <= 1 / (2 * 0.1) + 1e-12


def test_dls_small_damping_reproduces_pinv():
    for q in RNG.uniform(-np.pi, np.pi, size=(50, 4)):
        J = jacobian(ARM, q)
        if smallest_singular_value(J) > 0.05:
            assert np.abs(dls(J, 1e-7) - pinv(J)).max() <= 1e-9
            assert np.abs(dls(J, 0.0) - pinv(J)).max() <= 1e-15


def test_dls_matches_normal_equations():
    J = jacobian(ARM, [0.2, 0.7, -0.4, 1.1])
    lam = 0.3
    assert np.allclose(dls(J, lam), J.T @ np.linalg.inv(J @ J.T + lam**2 * np.eye(2)), atol=1e-13)


def test_variable_damping_is_continuous_and_zero_outside():
    eps, lmax = 0.1, 0.05
    s = np.linspace(0.0, 0.2, 200_001)
    lam = variable_damping(s, lambda_max=lmax, epsilon=eps)
    assert lam[0] == pytest.approx(lmax)
    assert np.all(lam[s >= eps] == 0.0)
    # sqrt-type continuity at epsilon: a grid step h moves lambda by at most lmax * sqrt(2 h / eps)
    h = s[1] - s[0]
    assert np.abs(np.diff(lam)).max() <= lmax * math.sqrt(2 * h / eps) * 1.01
    assert np.all(np.diff(lam) <= 1e-15)  # non-increasing in sigma
    # the compiled damping agrees
    for si in [0.0, 0.03, 0.0999999, 0.1, 0.5]:
        assert K.damping_for(lmax, eps, si) == pytest.approx(float(variable_damping(si, lambda_max=lmax,
                                                                                   epsilon=eps)), abs=1e-15)
    assert K.damping_for(0.2, 0.0, 0.5) == 0.2  # constant damping ignores sigma


def test_variable_dls_inverse_is_continuous_across_epsilon():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 0.1, 0.0]])
    a = dls(J * (1 - 1e-9), 0.05, epsilon=0.1)
    b = dls(J * (1 + 1e-9), 0.05, epsilon=0.1)
    assert np.abs(a - b).max() <= 1e-3


def test_condition_number_and_sigma_min():
    assert float(condition_number(np.diag([4.0, 2.0]))) == 2.0
    assert math.isinf(float(condition_number(np.array([[1.0, 0.0], [0.0, 0.0]]))))
    assert float(smallest_singular_value(jacobian(ARM, [0.4, 0, 0, 0]))) <= 1e-12


# -- Inverse ----------------------------------------------------------------------------------------
def test_inverse_kinds_and_validation():
    assert Inverse().kind == "pinv"
    assert Inverse.dls(0.1).kind == "dls"
    assert Inverse.variable(0.1, 0.2).kind == "variable-dls"
    with pytest.raises(ConfigError, match="damping"):
        Inverse(-0.1)
    with pytest.raises(ConfigError, match="lambda_max"):
        Inverse(0.0, 0.1)
    with pytest.raises(ArgumentTypeError, match="expected an Inverse"):
        TaskPriority(lower="dls")


# -- pseudo-inverse and null-space resolvers ------------------------------------------------------------
def test_pseudo_inverse_resolver_matches_pinv_and_reports():
    J = jacobian(ARM, [0.3, 0.4, -0.5, 0.6])
    v = np.array([0.2, -0.1])
    qd, d = PseudoInverse().resolve((J, v))
    assert np.abs(qd - pinv(J) @ v).max() <= 1e-13
    assert d.method == "pinv" and d.residuals[0] <= 1e-13
    s = np.linalg.svd(J, compute_uv=False)
    assert d.sigma_min[0] == pytest.approx(s[-1], abs=1e-13)
    assert d.cond[0] == pytest.approx(s[0] / s[-1], rel=1e-12)
    assert d.rank == (2,) and d.damping == (0.0,)
    assert d.worst_sigma_min == d.sigma_min[0] and d.worst_cond == d.cond[0]


def test_pseudo_inverse_constant_damping_branch():
    J = jacobian(ARM, [0.3, 0.4, -0.5, 0.6])
    v = np.array([0.2, -0.1])
    qd, d = PseudoInverse(Inverse.dls(0.3)).resolve((J, v))
    assert np.abs(qd - dls(J, 0.3) @ v).max() <= 1e-13
    assert np.abs(qd - pinv(J) @ v).max() > 1e-3  # damping did something
    assert d.damping == (0.3,) and d.residuals[0] > 1e-3


def test_pseudo_inverse_variable_damping_branch_on_and_off():
    inv = Inverse.variable(0.1, 0.2)
    J_near = jacobian(ARM, [0.3, 0.02, 0.0, 0.0])  # nearly stretched
    J_far = jacobian(ARM, [0.3, 1.0, 1.0, 0.5])
    v = np.array([0.1, 0.1])
    s_near = smallest_singular_value(J_near)
    assert s_near < 0.2 < smallest_singular_value(J_far)
    qd, d = PseudoInverse(inv).resolve((J_near, v))
    lam = float(variable_damping(s_near, lambda_max=0.1, epsilon=0.2))
    assert d.damping[0] == pytest.approx(lam, abs=1e-14) and lam > 0
    assert np.abs(qd - dls(J_near, lam) @ v).max() <= 1e-12
    qd, d = PseudoInverse(inv).resolve((J_far, v))
    assert d.damping == (0.0,)
    assert np.abs(qd - pinv(J_far) @ v).max() <= 1e-13


def test_pseudo_inverse_rank_cutoff_at_exact_singularity():
    J = jacobian(ARM, [0.5, 0.0, 0.0, 0.0])
    qd, d = PseudoInverse().resolve((J, np.array([1.0, 1.0])))
    assert np.all(np.isfinite(qd)) and d.rank == (1,) and d.cond[0] > 1e12 and d.sigma_min[0] <= 1e-12
    assert np.abs(qd - pinv(J) @ [1.0, 1.0]).max() <= 1e-12


def test_pseudo_inverse_adds_projected_qd0_and_refuses_two_levels():
    J = jacobian(ARM, [0.3, 0.4, -0.5, 0.6])
    v = np.array([0.2, -0.1])
    z = np.array([1.0, -2.0, 0.5, 3.0])
    qd, _ = PseudoInverse().resolve((J, v), qd0=z)
    null = qd - pinv(J) @ v
    assert np.abs(null - nullspace_projector(J) @ z).max() <= 1e-12
    assert np.linalg.norm(null) > 0.1 and np.abs(J @ null).max() <= 1e-12
    with pytest.raises(ConfigError, match="TaskAugmentation or TaskPriority"):
        PseudoInverse().resolve([(J, v), (J[:1], v[:1])])


def test_nullspace_projection_needs_qd0_and_projects_it():
    J = jacobian(ARM, [0.1, 0.9, -0.3, 0.2])
    z = np.array([0.0, 0.0, 0.0, 5.0])
    qd, d = NullSpaceProjection().resolve((J, np.zeros(2)), qd0=z)
    assert np.abs(qd - nullspace_projector(J) @ z).max() <= 1e-12 and np.linalg.norm(qd) > 0.1
    assert d.method == "nullspace"
    with pytest.raises(ConfigError, match="qd0"):
        NullSpaceProjection().resolve((J, np.zeros(2)))


def test_resolvers_validate_levels():
    with pytest.raises(ShapeError, match="at least one level"):
        TaskPriority().resolve([])
    with pytest.raises(ShapeError, match=r"levels\[1\]"):
        TaskPriority().resolve([(np.eye(2), [1.0, 2.0]), (np.ones((1, 3)), [1.0])])
    with pytest.raises(ShapeError, match=r"levels\[0\]"):
        TaskPriority().resolve([(np.eye(2), [1.0])])
    with pytest.raises(ShapeError, match="non-finite"):
        TaskPriority().resolve([(np.eye(2), [1.0, np.inf])])
    with pytest.raises(ShapeError, match="qd0"):
        TaskPriority().resolve([(np.eye(2), [1.0, 1.0])], qd0=[1.0])
    with pytest.raises(ConfigError, match="rcond"):
        TaskPriority(rcond=2.0)


def test_make_resolver():
    for name in ("pinv", "nullspace", "augmented", "priority", "priority-sr"):
        assert make_resolver(name).name == name
    with pytest.raises(ConfigError, match="expected one of"):
        make_resolver("magic")


# -- task augmentation (B10) -------------------------------------------------------------------------
def test_augmentation_tracks_both_tasks_when_nonsingular():
    for q in RNG.uniform(-np.pi, np.pi, size=(30, 4)):
        J1 = jacobian(ARM, q)
        J2 = np.array([[0.0, 0.0, 0.0, 1.0]])
        JA = np.vstack([J1, J2])
        if condition_number(JA) > 1e4:
            continue
        v1, v2 = RNG.normal(size=2), RNG.normal(size=1)
        qd, d = TaskAugmentation().resolve([(J1, v1), (J2, v2)])
        assert np.abs(J1 @ qd - v1).max() <= 1e-9 and np.abs(J2 @ qd - v2).max() <= 1e-9
        assert max(d.residuals) <= 1e-9 and d.warnings == ()
        assert np.abs(qd - pinv(JA) @ np.concatenate([v1, v2])).max() <= 1e-11
        assert d.cond[0] == pytest.approx(float(condition_number(JA)), rel=1e-9)


def near_singular_augmented():
    J1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    J2 = np.array([[1.0, 1e-8, 1e-8]])  # almost in the row space of J1: cond ~ 1e8
    return J1, J2, np.array([0.1, 0.2]), np.array([1.0])


def test_augmentation_warns_and_switches_to_dls_near_singularity():
    J1, J2, v1, v2 = near_singular_augmented()
    JA, vA = np.vstack([J1, J2]), np.concatenate([v1, v2])
    qd, d = TaskAugmentation(fallback_damping=0.01).resolve([(J1, v1), (J2, v2)])
    assert d.cond[0] > 1e6
    assert any("algorithmic singularity" in w and "switched" in w for w in d.warnings)
    assert d.damping == (0.01,)
    assert np.abs(qd - dls(JA, 0.01) @ vA).max() <= 1e-12
    assert np.linalg.norm(qd) <= 1 / (2 * 0.01) * np.linalg.norm(vA) + 1e-9


def test_augmentation_without_switch_keeps_pinv_and_still_warns():
    J1, J2, v1, v2 = near_singular_augmented()
    JA, vA = np.vstack([J1, J2]), np.concatenate([v1, v2])
    qd, d = TaskAugmentation(switch_to_dls=False).resolve([(J1, v1), (J2, v2)])
    assert any("algorithmic singularity" in w and "switched" not in w for w in d.warnings)
    assert d.damping == (0.0,)
    assert np.linalg.norm(qd) > 1e6  # the wild velocity is reported, not hidden
    assert np.abs(qd - pinv(JA) @ vA).max() <= 1e-6 * np.linalg.norm(qd)


def test_augmentation_damped_inverse_branch_and_validation():
    J1, J2 = jacobian(ARM, [0.2, 0.5, 0.5, 0.5]), np.array([[0.0, 0.0, 0.0, 1.0]])
    JA = np.vstack([J1, J2])
    v = np.array([0.1, 0.2, 0.3])
    qd, d = TaskAugmentation(Inverse.dls(0.2)).resolve([(J1, v[:2]), (J2, v[2:])])
    assert np.abs(qd - dls(JA, 0.2) @ v).max() <= 1e-12 and d.damping == (0.2,)
    with pytest.raises(ConfigError, match="warn_cond"):
        TaskAugmentation(warn_cond=0.5)
    with pytest.raises(ConfigError, match="fallback_damping"):
        TaskAugmentation(fallback_damping=0.0)


def test_augmentation_projects_qd0_into_the_common_null_space():
    J1, J2 = jacobian(ARM, [0.2, 0.5, 0.5, 0.5]), np.array([[0.0, 0.0, 0.0, 1.0]])
    z = np.array([1.0, 2.0, 3.0, 4.0])
    qd, _ = TaskAugmentation().resolve([(J1, np.zeros(2)), (J2, np.zeros(1))], qd0=z)
    JA = np.vstack([J1, J2])
    assert np.linalg.norm(qd) > 0.1 and np.abs(JA @ qd).max() <= 1e-12
    assert np.abs(qd - nullspace_projector(JA) @ z).max() <= 1e-12


# -- task priority (B9) -------------------------------------------------------------------------------
def random_levels(rng, n, dims):
    return [(rng.normal(size=(m, n)), rng.normal(size=m)) for m in dims]


def test_priority_compatible_tasks_all_met():
    for seed in range(30):
        rng = np.random.default_rng(seed)
        n = 6
        qd_true = rng.normal(size=n)
        levels = [(J, J @ qd_true) for J, _ in random_levels(rng, n, (2, 1, 2))]
        qd, d = TaskPriority().resolve(levels)
        assert max(d.residuals) <= 1e-9
        for J, v in levels:
            assert np.abs(J @ qd - v).max() <= 1e-9


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([(2, 2, 1), (2, 1, 1, 1), (3, 2), (2, 3)]))
def test_priority_lower_level_never_disturbs_higher(seed, dims):
    rng = np.random.default_rng(seed)
    n = 4
    levels = random_levels(rng, n, dims)  # more rows than joints: the lowest level conflicts
    qd_all, _ = TaskPriority().resolve(levels)
    for k in range(1, len(levels)):
        qd_top, _ = TaskPriority().resolve(levels[:k])
        for J, _ in levels[:k]:
            assert np.abs(J @ qd_all - J @ qd_top).max() <= 1e-10
    J1, v1 = levels[0]
    assert np.abs(J1 @ qd_all - v1).max() <= 1e-10


def test_priority_damped_lower_levels_still_never_disturb_higher():
    rng = np.random.default_rng(7)
    for _ in range(50):
        levels = random_levels(rng, 4, (2, 1, 2))
        res = TaskPriority(lower=Inverse.variable(0.5, 1.0))
        qd_all, d = res.resolve(levels)
        qd_top, _ = res.resolve(levels[:2])
        J1, v1 = levels[0]
        J2, _ = levels[1]
        assert np.abs(J1 @ qd_all - v1).max() <= 1e-10
        assert np.abs(J2 @ qd_all - J2 @ qd_top).max() <= 1e-10


def test_priority_recursion_matches_closed_form_two_levels():
    J1 = jacobian(ARM, [0.3, 0.6, -0.2, 0.9])
    J2 = np.array([[0.0, 0.0, 0.0, 1.0]])
    v1, v2 = np.array([0.3, -0.2]), np.array([0.5])
    P1 = nullspace_projector(J1)
    expected = pinv(J1) @ v1 + pinv(J2 @ P1) @ (v2 - J2 @ pinv(J1) @ v1)
    qd, d = TaskPriority().resolve([(J1, v1), (J2, v2)])
    assert np.abs(qd - expected).max() <= 1e-12
    assert len(d.sigma_min) == 2
    assert d.sigma_min[1] == pytest.approx(np.linalg.norm(J2 @ P1), rel=1e-10)


def test_priority_any_number_of_levels_and_qd0():
    rng = np.random.default_rng(3)
    n = 7
    qd_true = rng.normal(size=n)
    levels = [(J, J @ qd_true) for J, _ in random_levels(rng, n, (1, 1, 1, 1, 1))]
    z = rng.normal(size=n)
    qd, d = TaskPriority().resolve(levels, qd0=z)
    assert len(d.residuals) == 5 and max(d.residuals) <= 1e-9
    qd_plain, _ = TaskPriority().resolve(levels)
    JA = np.vstack([J for J, _ in levels])
    assert np.linalg.norm(qd - qd_plain) > 0.1  # the null-space term did something...
    assert np.abs(JA @ (qd - qd_plain)).max() <= 1e-12  # ...in the common null space only
    assert np.abs((qd - qd_plain) - nullspace_projector(JA) @ z).max() <= 1e-12


def algorithmic_singularity(delta):
    """J2 P1 has norm ~delta: J2 nearly in the row space of J1."""
    J1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    J2 = np.array([[1.0, 1.0, delta]])
    return [(J1, np.array([0.2, -0.1])), (J2, np.array([1.0]))]


def test_priority_plain_pinv_blows_up_near_algorithmic_singularity_but_damping_bounds_it():
    levels = algorithmic_singularity(1e-6)
    qd, d = TaskPriority().resolve(levels)
    assert d.sigma_min[1] == pytest.approx(1e-6, rel=1e-6)
    assert np.linalg.norm(qd) > 1e5  # 1 / sigma: the algorithmic singularity
    lam = 0.05
    qd_d, d_d = TaskPriority(lower=Inverse.variable(lam, 0.1)).resolve(levels)
    assert d_d.damping[1] > 0.04
    assert np.linalg.norm(qd_d) <= np.linalg.norm(pinv(levels[0][0]) @ levels[0][1]) + 1 / (2 * lam) * 1.1
    assert np.abs(levels[0][0] @ qd_d - levels[0][1]).max() <= 1e-10


def test_robust_priority_bounded_at_algorithmic_singularity():
    J1, v1 = algorithmic_singularity(0.0)[0]
    for delta in [0.0, 1e-12, 1e-8, 1e-4]:
        levels = algorithmic_singularity(delta)
        J2, v2 = levels[1]
        qd, d = SingularityRobustPriority().resolve(levels)
        assert np.all(np.isfinite(qd))
        cap = np.linalg.norm(pinv(J1) @ v1) + np.linalg.norm(pinv(J2)) * np.linalg.norm(v2)
        assert np.linalg.norm(qd) <= cap + 1e-12
        assert np.abs(J1 @ qd - v1).max() <= 1e-10  # the primary task is still met


def test_robust_priority_matches_chiaverini_formula():
    J1 = jacobian(ARM, [0.3, 0.6, -0.2, 0.9])
    J2 = np.array([[0.0, 0.0, 0.0, 1.0]])
    J3 = np.array([[1.0, 0.0, 0.0, 0.0]])
    v1, v2, v3 = np.array([0.3, -0.2]), np.array([0.5]), np.array([-0.4])
    res = SingularityRobustPriority(lower=Inverse())
    qd, d = res.resolve([(J1, v1), (J2, v2), (J3, v3)])
    P1 = nullspace_projector(J1)
    P12 = nullspace_projector(np.vstack([J1, J2]))
    expected = pinv(J1) @ v1 + P1 @ pinv(J2) @ v2 + P12 @ pinv(J3) @ v3
    assert np.abs(qd - expected).max() <= 1e-12
    z = np.array([1.0, -1.0, 2.0, 0.5])
    qd2, _ = res.resolve([(J1, v1), (J2, v2)])
    qdz, _ = res.resolve([(J1, v1), (J2, v2)], qd0=z)
    assert np.abs(qdz - qd2 - P12 @ z).max() <= 1e-12 and np.linalg.norm(P12 @ z) > 0.1
    # unlike Siciliano-Slotine, a compatible level 2 is not met exactly (no compensation of level 1)
    qd_ss, _ = TaskPriority().resolve([(J1, v1), (J2, v2), (J3, v3)])
    assert abs(J2 @ qd_ss - v2)[0] <= 1e-10 and abs(J2 @ qd - v2)[0] > 1e-3
    # its default lower inverse is damped
    _, d_def = SingularityRobustPriority().resolve([(J1, v1), (J2, v2)])
    assert SingularityRobustPriority().lower.kind == "variable-dls" and len(d_def.damping) == 2


# -- acceleration level -----------------------------------------------------------------------------------
def test_acceleration_level_pseudo_inverse_with_null_damping():
    q, qd = np.array([0.3, 0.5, -0.4, 0.8]), np.array([0.4, -0.3, 0.2, 0.5])
    from peintre import jacobian_dot_qd

    J, jdqd = jacobian(ARM, q), jacobian_dot_qd(ARM, q, qd)
    xdd = np.array([0.7, -0.2])
    res = PseudoInverse()
    qdd, _ = res.resolve_acceleration([(J, jdqd, xdd)], qd, null_damping=2.0)
    assert np.abs(J @ qdd + jdqd - xdd).max() <= 1e-12  # the task acceleration is achieved
    null = qdd - pinv(J) @ (xdd - jdqd)
    assert np.abs(null - nullspace_projector(J) @ (-2.0 * qd)).max() <= 1e-12
    assert np.linalg.norm(null) > 1e-2
    qdd0, _ = res.resolve_acceleration([(J, jdqd, xdd)], qd, null_damping=0.0)
    assert np.abs(qdd0 - pinv(J) @ (xdd - jdqd)).max() <= 1e-12
    extra = np.array([0.0, 1.0, 0.0, 0.0])
    qdde, _ = res.resolve_acceleration((J, jdqd, xdd), qd, null_damping=0.0, qdd0=extra)
    assert np.abs(qdde - qdd0 - nullspace_projector(J) @ extra).max() <= 1e-12


def test_acceleration_level_priority_meets_both_levels():
    q, qd = np.array([0.3, 0.5, -0.4, 0.8]), np.array([0.4, -0.3, 0.2, 0.5])
    from peintre import jacobian_dot_qd

    J, jdqd = jacobian(ARM, q), jacobian_dot_qd(ARM, q, qd)
    J2 = np.array([[0.0, 0.0, 0.0, 1.0]])
    levels = [(J, jdqd, np.array([0.1, 0.2])), (J2, np.zeros(1), np.array([-1.0]))]
    qdd, d = TaskPriority().resolve_acceleration(levels, qd, null_damping=[1.0, 2.0, 3.0, 4.0])
    assert np.abs(J @ qdd + jdqd - [0.1, 0.2]).max() <= 1e-12
    assert abs(qdd[3] + 1.0) <= 1e-12
    with pytest.raises(ConfigError, match="null_damping"):
        TaskPriority().resolve_acceleration(levels, qd, null_damping=-1.0)
    with pytest.raises(ShapeError, match="triple"):
        TaskPriority().resolve_acceleration([(J, jdqd)], qd)
