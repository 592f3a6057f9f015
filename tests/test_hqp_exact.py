"""The strict hierarchy is exact, or says so: the issue's cases, ill-conditioned and badly scaled levels, scale
invariance, KKT certificates from the multipliers, and references independent of the cascade (closed forms,
exact constructions, scipy's SLSQP in the full space)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from hqp_cases import hierarchy, level_scale, scaled
from peintre.errors import ArgumentTypeError, ConfigError, PeintreError, ShapeError
from peintre.redundancy import Level, solve_hierarchy
from peintre.redundancy.hierarchy import LevelStatus, level_violation

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True)
OPTIMAL = (LevelStatus.SOLVED, LevelStatus.INFEASIBLE, LevelStatus.ILL_POSED)


# -- the cases ---------------------------------------------------------------------------------------
def test_a_level_with_singular_values_1_and_1e4_below_an_inequality_is_exact():
    res = solve_hierarchy([Level(C=[[1.0, 0.0, 1.0]], upper=[0.0]),
                           Level(A=[[1.0, 0.0, 0.0], [0.0, 1e-4, 0.0]], b=[1.0, 5e-4])])
    assert np.max(np.abs(res.x - [1.0, 5.0, -1.0])) <= 1e-9
    assert max(res.slack_norms) <= 1e-11
    assert res.statuses == (LevelStatus.SOLVED, LevelStatus.SOLVED) and res.reasons == ("", "")
    assert res.active[0].tolist() == [0] and res.ranks == (0, 2)
    assert res.sigma_min[1] == pytest.approx(1e-4, rel=1e-12)


@pytest.mark.parametrize("small", [1e-4, 1e-6, 1e-8])
def test_levels_with_singular_values_down_to_1e8_are_met_and_solved(small):
    rng = np.random.default_rng(1)
    U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    A = U @ np.diag([1.0, 0.3, small]) @ V.T
    x0 = np.array([0.3, -1.2, 2.0])
    res = solve_hierarchy([Level(C=[[1.0, 1.0, 1.0]], upper=[10.0]), Level(A=A, b=A @ x0)])
    assert res.slack_norms[1] <= 1e-9 * level_scale(Level(A=A, b=A @ x0), res.x)
    assert res.statuses[1] is LevelStatus.SOLVED and res.ranks[1] == 3
    assert res.sigma_min[1] == pytest.approx(small, rel=1e-6)


def test_a_level_of_condition_2e9_is_solved_and_called_ill_posed():
    A = np.array([[1.0, 0.0], [0.0, 5e-10]])
    res = solve_hierarchy([Level(A=A, b=A @ [1.0, 2.0])])
    assert np.max(np.abs(res.x - [1.0, 2.0])) <= 1e-6  # sigma 5e-10: x is known to ~1e-16 / 5e-10
    assert res.slack_norms[0] <= 1e-15
    assert res.statuses == (LevelStatus.ILL_POSED,) and "cut-off" in res.reasons[0]


def test_a_level_of_tiny_rows_is_taken_at_its_own_scale():
    res = solve_hierarchy([Level(A=[[1e-11, 0.0]], b=[3e-11])])
    assert res.x.tolist() == pytest.approx([3.0, 0.0], rel=1e-14)
    assert res.ranks == (1,) and res.statuses == (LevelStatus.SOLVED,)
    # the same below a level that leaves it its freedom
    res = solve_hierarchy([Level(A=[[0.0, 1.0]], b=[2.0]), Level(A=[[1e-11, 1e-11]], b=[5e-11])])
    assert res.x.tolist() == pytest.approx([3.0, 2.0], rel=1e-12)


@pytest.mark.parametrize("f", [1e-160, 1e-4, 1e4, 1e160])
def test_a_level_scaled_by_any_factor_changes_only_its_slack(f):
    levels = [Level(C=[[1.0, 0.0, 1.0]], upper=[0.0]), Level(A=[[1.0, 2.0, 0.0]], b=[5.0]),
              Level(A=[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], b=[3.0, 3.0])]
    ref = solve_hierarchy(levels)
    for k in range(3):
        res = solve_hierarchy([scaled(lev, f) if j == k else lev for j, lev in enumerate(levels)])
        assert np.max(np.abs(res.x - ref.x)) <= 1e-12 * np.linalg.norm(ref.x)
        assert res.slack_norms[k] == pytest.approx(f * ref.slack_norms[k], rel=1e-9, abs=1e-12 * f)
        assert res.statuses == ref.statuses


def test_infinite_bounds_are_no_bounds_and_nan_is_refused_by_name():
    base = [Level(A=[[1.0, 1.0]], b=[2.0])]
    free = Level(C=[[1.0, 0.0], [0.0, 1.0]], lower=[-np.inf, -np.inf], upper=[np.inf, np.inf])
    assert np.array_equal(solve_hierarchy([free] + base).x, solve_hierarchy(base).x)
    with pytest.raises(ShapeError, match=r"lower\[1\] is nan"):
        Level(C=[[1.0], [2.0]], lower=[0.0, np.nan])
    with pytest.raises(ShapeError, match=r"A\[0, 1\] is inf"):
        Level(A=[[1.0, np.inf]], b=[0.0])
    with pytest.raises(ShapeError, match="can never hold"):
        Level(C=[[1.0]], lower=[np.inf])


@pytest.mark.parametrize("bad", [[["1", "2"]], [[1 + 2j, 0.0]], [[object(), 1.0]]])
def test_levels_of_strings_or_complex_numbers_are_refused_by_name(bad):
    with pytest.raises(ArgumentTypeError, match="A: expected real numbers") as info:
        Level(A=bad, b=[0.0])
    assert isinstance(info.value, PeintreError) and isinstance(info.value, TypeError)
    with pytest.raises(ArgumentTypeError, match="b: expected real numbers"):
        Level(A=[[1.0, 0.0]], b=["x"])


def test_the_removed_python_cascades_are_refused_saying_why():
    with pytest.raises(ConfigError, match="second copy"):
        solve_hierarchy([Level(A=[[1.0]], b=[1.0])], solver="quadprog")
    with pytest.raises(ConfigError, match="expected one of compiled"):
        solve_hierarchy([Level(A=[[1.0]], b=[1.0])], solver="cplex")


# -- exactly satisfiable hierarchies are met, whatever their conditioning ------------------------------------------
@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 7), st.integers(1, 4), st.floats(2.0, 10.0))
def test_satisfiable_ill_conditioned_badly_scaled_hierarchies_are_met(seed, n, n_levels, log_cond):
    levels = hierarchy(seed, n, n_levels, log_cond, feasible=True)
    res = solve_hierarchy(levels)
    assert all(s in (LevelStatus.SOLVED, LevelStatus.ILL_POSED) for s in res.statuses), res.reasons
    for k, lev in enumerate(levels):
        assert res.slack_norms[k] <= 1e-9 * level_scale(lev, res.x), (k, res.slack_norms)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 6), st.integers(1, 4))
def test_a_consistent_equality_hierarchy_is_the_least_norm_solution_of_its_stack(seed, n, n_levels):
    # closed form, independent of the cascade: consistent levels -> x = pinv([A_1; ...; A_L]) [b_1; ...; b_L]
    levels = [lev for lev in hierarchy(seed, n, n_levels, 3.0, feasible=True, row_scales=False) if lev.A is not None]
    assume(levels)
    levels = [Level(A=lev.A, b=lev.b) for lev in levels]
    A, b = np.vstack([lev.A for lev in levels]), np.concatenate([lev.b for lev in levels])
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    cond = np.linalg.cond(A) if A.shape[0] >= n else 1.0
    assume(cond < 1e6)
    res = solve_hierarchy(levels)
    assert np.max(np.abs(res.x - ref)) <= 1e-12 * cond * (1.0 + np.linalg.norm(ref))


# -- scale invariance ---------------------------------------------------------------------------------------------
@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(3, 4), st.booleans(), st.integers(0, 2**31 - 1))
def test_scaling_the_levels_changes_nothing_but_their_slacks(seed, n_levels, feasible, seed_f):
    levels = hierarchy(seed, 3, n_levels, 3.0, feasible, row_scales=False)
    ref = solve_hierarchy(levels)
    assume(LevelStatus.ILL_POSED not in ref.statuses)
    f = 10.0 ** np.random.default_rng(seed_f).uniform(-4.0, 4.0, n_levels)
    res = solve_hierarchy([scaled(lev, fk) for lev, fk in zip(levels, f, strict=True)])
    assert np.max(np.abs(res.x - ref.x)) <= 1e-9 * (np.linalg.norm(ref.x) + 1e-300)
    for k in range(n_levels):
        # 1e-9 relative; a met level's slack is rounding (<= 1e-11 of its scale), whatever the factor
        tol = f[k] * (1e-9 * ref.slack_norms[k] + 1e-11 * level_scale(levels[k], ref.x))
        assert abs(res.slack_norms[k] - f[k] * ref.slack_norms[k]) <= tol
    assert res.statuses == ref.statuses


# -- the multipliers certify each level's optimum (KKT) --------------------------------------------------------------
@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 6))
def test_the_multipliers_of_a_top_level_certify_its_optimum(seed, n):
    rng = np.random.default_rng(seed)
    me, mi = int(rng.integers(1, 4)), int(rng.integers(1, 5))
    A, C = rng.normal(size=(me, n)), rng.normal(size=(mi, n))
    lo = rng.normal(size=mi) + 0.5
    lev = Level(A=A, b=rng.normal(size=me) * 3.0, C=C, lower=lo, upper=lo + rng.uniform(0.0, 0.3, mi))
    res = solve_hierarchy([lev])
    x, mult = res.x, res.multipliers[0]
    r, v = level_violation(lev, x)
    # stationarity: grad of 1/2 |A x - b|^2 + 1/2 |v|^2 = sum_i mult_i C_i; |mult_i| = v_i where violated
    assert np.max(np.abs(A.T @ r - C.T @ mult)) <= 1e-9 * (1.0 + np.abs(A.T @ r).max())
    viol = v > 1e-9
    c = C @ x
    assert np.all(mult[viol & (c < lo)] > 0.0) and np.all(mult[viol & (c > lev.upper)] < 0.0)
    # (the multipliers are a least-squares solve on the active rows: accurate to their conditioning, ~1e-9)
    assert np.allclose(np.abs(mult[viol]), v[viol], rtol=1e-7, atol=1e-12)
    assert set(np.flatnonzero(np.abs(mult) > 1e-12)) <= set(res.active[0].tolist())


def test_the_rank_and_sigma_min_are_those_of_the_level_in_the_null_space_above():
    # J_2 Z_1 = [1e-3, 0]: an algorithmic singularity the level's own J_2 (sigma 1) does not show
    res = solve_hierarchy([Level(A=[[1.0, 0.0, 0.0]], b=[0.0]), Level(A=[[1.0, 1e-3, 0.0]], b=[1e-3]),
                           Level(A=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], b=[0.0, 0.0])])
    assert res.ranks == (1, 1, 0) and res.sigma_min[1] == pytest.approx(1e-3, rel=1e-12)
    assert res.sigma_min[2] == 0.0  # no freedom left for level 3
    assert res.x.tolist() == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)


def test_the_damped_variant_is_the_damped_least_squares_and_is_recorded():
    rng = np.random.default_rng(4)
    A, b, lam = rng.normal(size=(2, 4)), rng.normal(size=2), 0.3
    res = solve_hierarchy([Level(A=A, b=b, damping=lam)])
    ref = A.T @ np.linalg.solve(A @ A.T + lam**2 * np.eye(2), b)
    assert np.max(np.abs(res.x - ref)) <= 1e-12 and res.damping == (lam,)
    # below a level, damped in the null space it leaves; the level below keeps the null space of A_2 Z_1
    A1 = rng.normal(size=(1, 4))
    res = solve_hierarchy([Level(A=A1, b=[0.5]), Level(A=A, b=b, damping=lam), Level(A=np.eye(4), b=np.ones(4))])
    assert abs(float((A1 @ res.x)[0]) - 0.5) <= 1e-12


# -- an independent reference: each level a QP in (x, w) in the full space, solved by scipy's SLSQP --------------------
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


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(2, 8), st.integers(1, 4), st.booleans())
def test_equals_an_independent_full_space_cascade_of_slsqp_qps(seed, n, n_levels, feasible):
    levels = hierarchy(seed, n, n_levels, 2.0, feasible, row_scales=False)
    res = solve_hierarchy(levels)
    assert res.optimal
    ref = slsqp_cascade(levels)
    assert np.max(np.abs(res.x - ref)) <= 1e-6 * (1.0 + np.linalg.norm(ref))


# -- the warm start: the previous active set -------------------------------------------------------------------------
def test_the_previous_active_set_answers_the_next_solve_without_a_qp():
    levels = [Level(C=[[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]], upper=[0.0, 0.5]),
              Level(A=[[1.0, 0.0, 0.0], [0.0, 1e-4, 0.0]], b=[1.0, 5e-4]), Level(A=[[0.0, 0.0, 1.0]], b=[3.0])]
    cold = solve_hierarchy(levels)
    assert cold.qp_solves >= 1
    moved = [levels[0], Level(A=levels[1].A, b=[1.01, 5.02e-4]), levels[2]]
    warm = solve_hierarchy(moved, warm_start=cold.warm)
    again = solve_hierarchy(moved)
    assert np.max(np.abs(warm.x - again.x)) <= 1e-12 * np.linalg.norm(again.x)
    assert warm.qp_solves < again.qp_solves
