"""peintre.symbolic: the sympy Lagrange derivation, its generated code, its cache and its LaTeX.

Truths used (none of them is the code under test): the CoM Jacobians of ``peintre.kinematics``
(M = sum m_i Jc_i^T Jc_i + I_i 1_{<=i}), finite differences, textbook closed forms (pendulum, 2R),
the unfolded kinetic energy of the derivation itself, and (when present) ``peintre.dynamics``.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

import peintre.symbolic as S
from fd import directional_fd, jacobian_fd
from peintre import PlanarArm, com_jacobians, com_positions
from peintre.errors import ArgumentTypeError, ConfigError, ShapeError
from peintre.symbolic import _cache
from peintre.symbolic.derivation import _derive_fresh, fold
from peintre.symbolic.latex import grouped_terms

NS = (1, 2, 3, 4)
G0 = 9.81


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    """Every test of this module writes its cache under a temporary folder, never in ~/.cache."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PEINTRE_CACHE_DIR", str(tmp_path_factory.mktemp("peintre-cache")))
        S.clear_memory_cache()
        yield
    S.clear_memory_cache()


def general_arm(n: int, seed: int = 0, gravity=(0.4, -G0)) -> PlanarArm:
    """Unequal links, off-centre CoMs, unrelated inertias, a slanted gravity (TESTING item 17)."""
    rng = np.random.default_rng(seed)
    return PlanarArm(
        lengths=rng.uniform(0.3, 1.2, n),
        masses=rng.uniform(0.5, 5.0, n),
        com=rng.uniform(0.05, 0.7, n),
        inertia=rng.uniform(0.01, 0.5, n),
        gravity=gravity,
    )


def states(n: int, k: int = 200, seed: int = 1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (k, n)), rng.uniform(-3.0, 3.0, (k, n))


def mass_from_com_jacobians(arm: PlanarArm, q) -> np.ndarray:
    """Independent M: sum_i m_i Jc_i^T Jc_i + I_i (ones on the leading (i+1) x (i+1) block)."""
    jc = com_jacobians(arm, q)
    M = np.einsum("i,...iak,...ial->...kl", arm.masses, jc, jc)
    for i in range(arm.n):
        M[..., : i + 1, : i + 1] += arm.inertia[i]
    return M


def potential(arm: PlanarArm, q) -> np.ndarray:
    """U = -sum m_i g . p_ci from the kinematics CoM positions."""
    return -np.einsum("i,...ia,a->...", arm.masses, com_positions(arm, q), arm.gravity)


# -- mass matrix --------------------------------------------------------------------------
@pytest.mark.parametrize("n", NS)
def test_mass_matrix_symmetric_definite_and_q1_free(n):
    arm = general_arm(n)
    q, _ = states(n)
    M = S.symbolic_mass_matrix(arm, q)
    assert M.shape == (len(q), n, n)
    norm = np.abs(M).max()
    assert np.abs(M - np.swapaxes(M, -1, -2)).max() <= 1e-14 * norm
    assert np.linalg.eigvalsh(M).min() > 0
    np.linalg.cholesky(M)
    q_shift = q.copy()
    q_shift[:, 0] += 1.234
    assert np.abs(S.symbolic_mass_matrix(arm, q_shift) - M).max() <= 1e-14 * norm


@pytest.mark.parametrize("n", NS)
def test_mass_matrix_equals_com_jacobian_construction(n):
    arm = general_arm(n, seed=n)
    q, _ = states(n, 1000)
    err = np.abs(S.symbolic_mass_matrix(arm, q) - mass_from_com_jacobians(arm, q)).max()
    assert err <= 1e-12


@given(
    n=st.integers(1, 4),
    seed=st.integers(0, 2**32 - 1),
)
def test_mass_matrix_property_random_arms(n, seed):
    rng = np.random.default_rng(seed)
    arm = PlanarArm(
        lengths=rng.uniform(0.05, 2.0, n),
        masses=rng.uniform(0.0, 10.0, n),
        com=rng.uniform(-0.5, 1.5, n),
        inertia=rng.uniform(1e-4, 1.0, n),
    )
    q = rng.uniform(-10, 10, (5, n))
    M = S.symbolic_mass_matrix(arm, q)
    scale = max(1.0, np.abs(M).max())
    assert np.abs(M - mass_from_com_jacobians(arm, q)).max() <= 1e-12 * scale
    np.linalg.cholesky(M)


@pytest.mark.parametrize("n", (3, 4))
def test_link_masses_enter_their_own_links_only(n):
    """The report's error (m1 in the kinetic energy of links 3 and 4) is absent: M is linear in
    the masses and dM/dm_i = Jc_i^T Jc_i for every link i."""
    arm = general_arm(n, seed=7)
    q, _ = states(n, 50)
    M0 = S.symbolic_mass_matrix(arm, q)
    jc = com_jacobians(arm, q)
    for i in range(n):
        masses = arm.masses.copy()
        masses[i] += 1.0
        dM = S.symbolic_mass_matrix(arm.replace(masses=masses), q) - M0
        expected = np.einsum("...ak,...al->...kl", jc[..., i, :, :], jc[..., i, :, :])
        assert np.abs(dM - expected).max() <= 1e-12
    # Symbolically: m_1 appears only in M_11, as m_1 c_1^2; m_3 and m_4 do appear.
    sd = S.derive(n)
    dm1 = sd.M.diff(sd.m[0])
    assert dm1[0, 0] == sd.c[0] ** 2 and all(dm1[k] == 0 for k in range(1, n * n))
    for i in range(2, n):
        assert sd.M.diff(sd.m[i])[i, i] == sd.c[i] ** 2


# -- Coriolis -------------------------------------------------------------------------------
@pytest.mark.parametrize("n", NS)
def test_mdot_minus_2c_is_skew_with_fd_mdot(n):
    arm = general_arm(n, seed=2)
    q, qd = states(n)
    C = S.symbolic_coriolis_matrix(arm, q, qd)
    mdot = directional_fd(lambda x: S.symbolic_mass_matrix(arm, x), q, qd)
    skew = mdot - 2 * C
    assert np.abs(skew + np.swapaxes(skew, -1, -2)).max() <= 1e-7
    assert np.abs(mdot - C - np.swapaxes(C, -1, -2)).max() <= 1e-7


@pytest.mark.parametrize("n", (2, 3, 4))
def test_mdot_equals_c_plus_ct_symbolically(n):
    sd = S.derive(n)
    mdot = sum((sd.M.diff(qk) * v for qk, v in zip(sd.q, sd.qd, strict=True)), sp.zeros(n, n))
    assert (mdot - sd.C - sd.C.T).applyfunc(sp.expand) == sp.zeros(n, n)


@pytest.mark.parametrize("n", NS)
def test_coriolis_vanishes_at_rest_and_is_linear_in_qd(n):
    arm = general_arm(n)
    q, qd = states(n, 50)
    assert np.all(S.symbolic_coriolis_matrix(arm, q, np.zeros(n)) == 0.0)
    c1 = S.symbolic_coriolis_matrix(arm, q, qd)
    c3 = S.symbolic_coriolis_matrix(arm, q, 3 * qd)
    assert np.abs(c3 - 3 * c1).max() <= 1e-12 * max(1.0, np.abs(c3).max())


# -- gravity and energy ----------------------------------------------------------------------
@pytest.mark.parametrize("n", NS)
def test_gravity_is_gradient_of_potential(n):
    arm = general_arm(n, seed=3)
    q, _ = states(n)
    G = S.symbolic_gravity_vector(arm, q)
    # h = 1e-5, not the default 1e-6: with |U| up to ~50 J here, rounding (eps |U| / h ~ 1e-9 at
    # h = 1e-5, 1.6e-8 measured at 1e-6) dominates the O(h^2) truncation error (~5e-10).
    assert np.abs(G - jacobian_fd(lambda x: potential(arm, x), q, h=1e-5)).max() <= 1e-8


@pytest.mark.parametrize("n", NS)
def test_gravity_hand_check_horizontal(n):
    arm = general_arm(n, gravity=(0.0, -G0))
    q0 = np.zeros(n)
    x_c = com_positions(arm, q0)[:, 0]
    assert abs(S.symbolic_gravity_vector(arm, q0)[0] - G0 * np.sum(arm.masses * x_c)) <= 1e-12


@pytest.mark.parametrize("n", NS)
def test_kinetic_energy_equals_link_velocity_sum(n):
    arm = general_arm(n, seed=4)
    q, qd = states(n)
    M = S.symbolic_mass_matrix(arm, q)
    ke = 0.5 * np.einsum("...k,...kl,...l->...", qd, M, qd)
    v = np.einsum("...iak,...k->...ia", com_jacobians(arm, q), qd)  # CoM velocities
    omega = np.cumsum(qd, axis=-1)
    ref = 0.5 * np.sum(arm.masses * np.sum(v**2, -1) + arm.inertia * omega**2, -1)
    assert np.abs(ke - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("n", (2, 4))
def test_unfolded_energies_agree_with_generated_code(n):
    """T and U as derived (before the product-to-sum folding), evaluated by sympy, against the code."""
    sd = S.derive(n)
    arm = general_arm(n, seed=5)
    q, qd = states(n, 20)
    sub = dict(
        zip(
            sd.parameters,
            [*np.concatenate([arm.lengths, arm.masses, arm.com, arm.inertia])] + list(arm.gravity),
            strict=True,
        )
    )
    t_fn = sp.lambdify([sd.q, sd.qd], sd.T.xreplace(sub), "math")
    u_fn = sp.lambdify([sd.q], sd.U.xreplace(sub), "math")
    M = S.symbolic_mass_matrix(arm, q)
    for k in range(len(q)):
        assert abs(t_fn(q[k], qd[k]) - 0.5 * qd[k] @ M[k] @ qd[k]) <= 1e-12 * max(1.0, t_fn(q[k], qd[k]))
        assert abs(u_fn(q[k]) - potential(arm, q[k])) <= 1e-12 * max(1.0, abs(u_fn(q[k])))


# -- closed forms -----------------------------------------------------------------------------
def test_pendulum_n1():
    sd = S.derive(1)
    (q,), (m,), (c,), (inertia,), (gx, gy) = sd.q, sd.m, sd.c, sd.I, sd.g
    assert sp.expand(sd.M[0, 0] - (m * c**2 + inertia)) == 0
    assert sd.C == sp.zeros(1, 1)
    assert sp.expand(sd.G[0] - m * c * (gx * sp.sin(q) - gy * sp.cos(q))) == 0
    arm = PlanarArm(lengths=[1.0], masses=[12.0], com=[0.5], inertia=[1.0])
    assert S.symbolic_mass_matrix(arm, [0.7]).tolist() == [[4.0]]
    assert abs(S.symbolic_gravity_vector(arm, [0.7])[0] - 12 * 0.5 * G0 * np.cos(0.7)) <= 1e-12


def test_two_link_textbook_formulas():
    sd = S.derive(2)
    (q1, q2), (v1, v2) = sd.q, sd.qd
    (l1, _), (m1, m2), (c1, c2), (i1, i2), (gx, gy) = sd.l, sd.m, sd.c, sd.I, sd.g
    g0 = -gy
    M = sp.Matrix(
        [
            [m1 * c1**2 + i1 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * sp.cos(q2)) + i2,
             m2 * (c2**2 + l1 * c2 * sp.cos(q2)) + i2],
            [m2 * (c2**2 + l1 * c2 * sp.cos(q2)) + i2, m2 * c2**2 + i2],
        ]
    )  # fmt: skip
    h = -m2 * l1 * c2 * sp.sin(q2)
    C = sp.Matrix([[h * v2, h * (v1 + v2)], [-h * v1, 0]])
    G = sp.Matrix(
        [
            (m1 * c1 + m2 * l1) * g0 * sp.cos(q1) + m2 * c2 * g0 * sp.cos(q1 + q2),
            m2 * c2 * g0 * sp.cos(q1 + q2),
        ]
    ).subs(gx, 0)
    assert (sd.M - M).applyfunc(sp.expand) == sp.zeros(2, 2)
    assert (sd.C - C).applyfunc(sp.expand) == sp.zeros(2, 2)
    assert (sd.G.subs(gx, 0) - G).applyfunc(sp.expand) == sp.zeros(2, 1)
    # and numerically, through the generated code
    arm = general_arm(2, seed=9, gravity=(0.0, -G0))
    q, qd = np.array([0.3, -1.1]), np.array([0.7, 2.0])
    sub = dict(zip(sd.parameters, [*arm.lengths, *arm.masses, *arm.com, *arm.inertia, *arm.gravity], strict=True))
    sub.update({q1: q[0], q2: q[1], v1: qd[0], v2: qd[1]})
    assert np.abs(S.symbolic_mass_matrix(arm, q) - np.array(M.subs(sub), float)).max() <= 1e-12
    assert np.abs(S.symbolic_coriolis_matrix(arm, q, qd) - np.array(C.subs(sub), float)).max() <= 1e-12
    assert np.abs(S.symbolic_gravity_vector(arm, q) - np.array(G.subs(sub), float).ravel()).max() <= 1e-12


def test_fold_is_exact_product_to_sum():
    a, b = sp.symbols("a b", real=True)
    e = 3 * sp.cos(a) * sp.sin(b) - sp.sin(a) ** 2 + sp.cos(a) * sp.cos(b)
    assert sp.simplify(sp.expand_trig(fold(e, [a, b]) - e)) == 0
    assert fold(sp.cos(a) ** 2 + sp.sin(a) ** 2, [a]) == 1


# -- numeric substitution ---------------------------------------------------------------------
def test_numeric_params_substitution():
    arm = general_arm(3, seed=11)
    sd = S.derive(3, numeric_params=arm)
    assert sd.values is not None and sd.values["masses"] == tuple(arm.masses)
    assert sd.M.free_symbols <= set(sd.q)
    assert sd.C.free_symbols <= set(sd.q) | set(sd.qd)
    q, qd = states(3, 1)
    sub = {**dict(zip(sd.q, q[0], strict=True)), **dict(zip(sd.qd, qd[0], strict=True))}
    assert np.abs(np.array(sd.M.subs(sub), float) - S.symbolic_mass_matrix(arm, q[0])).max() <= 1e-12
    assert np.abs(np.array(sd.C.subs(sub), float) - S.symbolic_coriolis_matrix(arm, q[0], qd[0])).max() <= 1e-12
    g_num = np.array(sd.G.subs(sub), float).ravel()
    assert np.abs(g_num - S.symbolic_gravity_vector(arm, q[0])).max() <= 1e-12
    mapping = {
        "lengths": arm.lengths,
        "masses": arm.masses,
        "com": arm.com,
        "inertia": arm.inertia,
        "gravity": arm.gravity,
    }
    fn = S.numeric_functions(3)
    assert np.array_equal(fn.mass(mapping, q), fn.mass(arm, q))


# -- shapes and validation --------------------------------------------------------------------
def test_broadcasting_and_shapes():
    arm = general_arm(3)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, (4, 5, 3))
    assert S.symbolic_mass_matrix(arm, q).shape == (4, 5, 3, 3)
    assert S.symbolic_gravity_vector(arm, q).shape == (4, 5, 3)
    c = S.symbolic_coriolis_matrix(arm, q, np.ones(3))
    assert c.shape == (4, 5, 3, 3)
    assert np.array_equal(c[2, 1], S.symbolic_coriolis_matrix(arm, q[2, 1], np.ones(3)))
    assert S.symbolic_mass_matrix(arm, [0.1, 0.2, 0.3]).shape == (3, 3)


def test_validation_messages():
    arm = general_arm(3)
    with pytest.raises(ConfigError, match="number of joints"):
        S.derive(0)
    with pytest.raises(ConfigError, match="number of joints"):
        S.numeric_functions(True)
    with pytest.raises(ShapeError, match=r"expected shape \(\.\.\., 3\)"):
        S.symbolic_mass_matrix(arm, [0.1, 0.2])
    with pytest.raises(ShapeError, match="non-finite"):
        S.symbolic_gravity_vector(arm, [0.1, np.nan, 0.0])
    with pytest.raises(ShapeError, match="do not broadcast"):
        S.symbolic_coriolis_matrix(arm, np.zeros((2, 3)), np.zeros((4, 3)))
    with pytest.raises(ConfigError, match="inertia: missing parameter"):
        S.numeric_functions(3).mass({"lengths": [1] * 3, "masses": [1] * 3, "com": [1] * 3}, [0, 0, 0])
    with pytest.raises(ConfigError, match="masses: expected 3 finite numbers"):
        S.numeric_functions(3).mass(
            {"lengths": [1] * 3, "masses": [1] * 2, "com": [1] * 3, "inertia": [1] * 3}, [0, 0, 0]
        )
    with pytest.raises(ArgumentTypeError, match="^arm: expected a PlanarArm, got str$"):
        S.symbolic_mass_matrix("arm", [0, 0, 0])


# -- timing, cache ----------------------------------------------------------------------------
def test_derivation_time_n4_is_bounded():
    before = S.cache_stats()["derive"]
    t0 = time.perf_counter()
    sd = _derive_fresh(4)
    dt = time.perf_counter() - t0
    print(f"\nsymbolic derivation N=4 (sympy already imported): {dt:.2f} s")
    assert S.cache_stats()["derive"] == before + 1
    assert sd.M.shape == (4, 4)
    assert dt < 60.0  # a functional bound only (TESTING 22 expects well under 30 s)


def test_cache_is_reused_and_survives_corrupt_files(tmp_path, monkeypatch):
    monkeypatch.setenv("PEINTRE_CACHE_DIR", str(tmp_path))
    arm, q = general_arm(3, seed=12), states(3, 10)[0]
    S.clear_memory_cache()
    s0 = S.cache_stats()
    ref = S.symbolic_mass_matrix(arm, q)
    s1 = S.cache_stats()
    assert (s1["derive"], s1["codegen"]) == (s0["derive"] + 1, s0["codegen"] + 1)
    code, expr = _cache.cache_path("code", 3), _cache.cache_path("expr", 3)
    assert code.parent == tmp_path / "symbolic" and code.exists() and expr.exists()

    # Same process, memory cache: nothing is read, derived or generated.
    S.symbolic_mass_matrix(arm, q)
    assert S.cache_stats() == s1

    # "Second run": memory forgotten, the disk serves both the code and the expressions.
    S.clear_memory_cache()
    assert np.array_equal(S.symbolic_mass_matrix(arm, q), ref)
    sd = S.derive(3)
    s2 = S.cache_stats()
    assert (s2["derive"], s2["codegen"]) == (s1["derive"], s1["codegen"])
    assert s2["disk_read"] == s1["disk_read"] + 2
    assert sd.M == S.derive(3, disk_cache=False).M

    # Corrupt files (garbage; a body edited under a valid header; valid checksum but broken code)
    # are rejected, re-derived and rewritten.
    good_code = code.read_text()
    broken_code = good_code.replace("out[..., 0, 0] =", "out[..., 0, 0] = -1 +", 1)
    head, _, body = broken_code.partition("\n")
    for kind, path, text in [
        ("code", code, "garbage\x00\n"),
        ("code", code, good_code.replace("out[..., 0, 0] =", "out[..., 0, 0] = 0 *", 1)),
        ("code", code, _cache._header("code", 3, "def broken(:\n") + "def broken(:\n"),
        ("expr", expr, "# peintre.symbolic cache\nMatrix(\n"),
        ("expr", expr, _cache._header("expr", 3, "(1, 2)\n") + "(1, 2)\n"),
    ]:
        path.write_text(text)
        S.clear_memory_cache()
        before = S.cache_stats()
        if kind == "code":
            assert np.array_equal(S.symbolic_mass_matrix(arm, q), ref)
            assert S.cache_stats()["codegen"] == before["codegen"] + 1
        else:
            assert S.derive(3).M.shape == (3, 3)
            assert S.cache_stats()["derive"] == before["derive"] + 1
        assert S.cache_stats()["disk_rejected"] == before["disk_rejected"] + 1
        assert _cache.read(kind, 3) is not None  # rewritten, valid again
    assert head.startswith("# peintre.symbolic cache")
    S.clear_memory_cache()


def test_warm_start_needs_no_sympy(tmp_path):
    """A new process with the generated code on disk neither imports sympy nor derives."""
    env = {**os.environ, "PEINTRE_CACHE_DIR": str(tmp_path)}
    script = (
        "import sys, time; t = time.perf_counter()\n"
        "import peintre, peintre.symbolic as S\n"
        "M = S.symbolic_mass_matrix(peintre.PlanarArm.default(), [0.1, 0.2, 0.3, 0.4])\n"
        "print(time.perf_counter() - t, 'sympy' in sys.modules, S.cache_stats()['derive'])\n"
    )
    runs = [
        subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        ).stdout.split()
        for _ in range(2)
    ]
    (t_cold, sympy_cold, n_cold), (t_warm, sympy_warm, n_warm) = runs
    print(f"\nN=4 first call, fresh process: cold {float(t_cold):.2f} s, warm {float(t_warm):.2f} s")
    assert (sympy_cold, n_cold) == ("True", "1")
    assert (sympy_warm, n_warm) == ("False", "0")


# -- LaTeX ------------------------------------------------------------------------------------
def test_latex_has_the_equation_and_the_symbols():
    tex = S.to_latex(S.derive(4))
    assert r"M(q)\,\ddot{q} + C(q,\dot{q})\,\dot{q} + G(q) = \tau" in tex
    for s in (
        r"q_{1}",
        r"\dot{q}_{1}",
        r"\dot{q}_{4}",
        "l_{1}",
        "l_{3}",
        "m_{3}",
        "m_{4}",
        "c_{4}",
        "I_{1}",
        "I_{4}",
        "g_{x}",
        "g_{y}",
        r"\cos{\left(q_{2} \right)}",
        "M_{11}",
        "M_{34}",
        "C_{12}",
        "G_{4}",
    ):
        assert s in tex, s
    assert "M_{21}" not in tex  # symmetric: the upper triangle only
    assert tex.count(r"\begin{align*}") == tex.count(r"\end{align*}") == 3
    assert tex.count("{") == tex.count("}")
    m44 = next(line for line in tex.splitlines() if line.strip().startswith("M_{44}"))
    assert m44.strip() == r"M_{44} &= I_{4} + c_{4}^{2} m_{4}"
    # the grouping for display is exact
    sd = S.derive(3)
    for e in (*sd.M, *sd.C, *sd.G):
        assert sp.expand(sp.Add(*grouped_terms(e)) - e) == 0
    numeric = S.to_latex(S.derive(2, numeric_params=PlanarArm.from_bars([0.8, 0.6], [4.0, 3.0])))
    assert "numeric values" in numeric and "m_{1}" not in numeric and r"\dot{q}_{2}" in numeric
    doc = S.derive_latex(2, standalone=True)
    assert doc.startswith(r"\documentclass") and doc.rstrip().endswith(r"\end{document}")
    assert S.derive_latex(2) == S.to_latex(S.derive(2))


# -- against the numeric implementation --------------------------------------------------------
def _dynamics_module():
    try:
        dyn = importlib.import_module("peintre.dynamics")
    except ImportError:
        pytest.skip("peintre.dynamics is not there yet")
    if not all(hasattr(dyn, f) for f in ("mass_matrix", "coriolis_matrix", "gravity_vector")):
        pytest.skip("peintre.dynamics lacks mass_matrix / coriolis_matrix / gravity_vector")
    return dyn


@pytest.mark.parametrize("n", (2, 3, 4, 5))
def test_symbolic_equals_numeric_dynamics(n):
    dyn = _dynamics_module()
    arm = general_arm(n, seed=20 + n)
    q, qd = states(n, 500, seed=n)
    pairs = [
        (S.symbolic_mass_matrix(arm, q), dyn.mass_matrix(arm, q)),
        (S.symbolic_coriolis_matrix(arm, q, qd), dyn.coriolis_matrix(arm, q, qd)),
        (S.symbolic_gravity_vector(arm, q), dyn.gravity_vector(arm, q)),
    ]
    for sym, num in pairs:
        assert sym.shape == num.shape
        assert np.abs(sym - num).max() <= 1e-12 * max(1.0, np.abs(num).max())
