"""The allocation-free spatial kernels (``*_w`` of peintre._kernels.spatial_kinematics / spatial_dynamics):
they are the public functions' numbers, a workspace carries nothing from one call to the next, they compile
inside ``_nrt=False`` functions (so they allocate nothing), and physics identities hold on random states of
the fixtures (hypothesis).
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit
from numba.core.errors import TypingError

import peintre
from peintre import _spatial
from peintre import dynamics as dyn
from peintre import kinematics as kin
from peintre._kernels import spatial_dynamics as sd
from peintre._kernels import spatial_kinematics as sk
from peintre.model_spatial import Frame, SpatialArm

ROBOTS = Path(__file__).parent / "robots"


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def mixed_arm() -> SpatialArm:
    """Every branch of the kernels: joints about +x, -y, -z, a skew axis, and a prismatic one; placements
    rotated and offset, a base pose, armature and friction, a tool frame."""
    rng = np.random.default_rng(3)
    axes = [[1, 0, 0], [0, -1, 0], [0, 0, -1], [1, 2, -0.5], [0, 1, 0], [0, 0, 1]]
    prismatic = [False, False, False, False, True, False]
    n = len(axes)
    placements = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        placements[i, :3, :3] = _rot(rng.normal(size=3), rng.uniform(-1, 1))
        placements[i, :3, 3] = rng.uniform(-0.3, 0.3, 3)
    inertias = []
    for _ in range(n):
        R = _rot(rng.normal(size=3), rng.uniform(-1, 1))
        inertias.append(R @ np.diag(rng.uniform(0.02, 0.04, 3)) @ R.T)
    base = np.eye(4)
    base[:3, :3], base[:3, 3] = _rot([0.3, 1, 0], 0.4), [0.1, -0.2, 0.5]
    tool = np.eye(4)
    tool[:3, 3] = [0.05, 0.0, 0.1]
    return SpatialArm(placements=placements, axes=axes, prismatic=prismatic, masses=rng.uniform(0.5, 2.0, n),
                      coms=rng.uniform(-0.1, 0.1, (n, 3)), inertias=inertias, base=base,
                      armature=rng.uniform(0, 0.1, n), viscous=rng.uniform(0, 0.5, n),
                      coulomb=rng.uniform(0, 0.3, n), frames=[Frame("tool", n - 1, tool)])


def _load(path: Path, tip: str) -> SpatialArm:
    with warnings.catch_warnings():  # the joints off the chain are locked: said, and known here
        warnings.simplefilter("ignore")
        return peintre.load_robot(path, tip=tip)


ARMS = {
    "arm7_hand": lambda: _load(ROBOTS / "arm7_hand.urdf", "arm7_hand_tcp"),
    "arm6_tool0": lambda: _load(ROBOTS / "arm6_tool0.urdf", "tool0"),
    "arm6_menagerie": lambda: _load(ROBOTS / "arm6_menagerie.xml", "attachment_site"),
    "planar_default": lambda: SpatialArm.from_planar(peintre.PlanarArm.default()),
    "mixed": mixed_arm,
}
_CACHE: dict[str, SpatialArm] = {}


def arm_named(name: str) -> SpatialArm:
    if name not in _CACHE:
        _CACHE[name] = ARMS[name]()
    return _CACHE[name]


def state(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2.0, rng.normal(size=n) * 5.0


def kernel_outputs(arm: SpatialArm, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, ws: tuple | None,
                   frame: str | None = None) -> dict[str, object]:
    """Every ``*_w`` kernel on one state, each with ``ws`` (a fresh workspace per kernel when None)."""
    P, n = _spatial.packed_spatial(arm), arm.n
    parent, X = _spatial._frame(arm, frame)

    def w() -> tuple:
        return sk.spatial_workspace(n) if ws is None else ws

    out = {"mass": np.empty((n, n)), "coriolis": np.empty((n, n)), "rnea": np.empty(n), "aba": np.empty(n),
           "gravity": np.empty(n), "bias": np.empty(n), "pose": np.empty((4, 4)), "jacobian": np.empty((6, n)),
           "jdot_qd": np.empty(6)}
    sd.spatial_mass_w(P, q, w(), out["mass"])
    sd.spatial_coriolis_w(P, q, qd, w(), out["coriolis"])
    sd.spatial_rnea_w(P, q, qd, qdd, w(), out["rnea"])
    sd.spatial_aba_w(P, q, qd, qdd, w(), out["aba"])
    sd.spatial_gravity_w(P, q, w(), out["gravity"])
    sd.spatial_bias_w(P, q, qd, w(), out["bias"])
    out["energy"] = np.array(sd.spatial_energy_w(P, q, qd, w()))
    sk.frame_pose_w(P, q, parent, X, w(), out["pose"])
    sk.frame_jacobian_w(P, q, parent, X, w(), out["jacobian"])
    sk.frame_jdot_qd_w(P, q, qd, parent, X, w(), out["jdot_qd"])
    return out


def public_outputs(arm: SpatialArm, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                   frame: str | None = None) -> dict[str, object]:
    """The same numbers from the public functions (friction taken off where they add it)."""
    fric = dyn.friction_torque(arm, qd)
    return {"mass": dyn.mass_matrix(arm, q), "coriolis": dyn.coriolis_matrix(arm, q, qd),
            "rnea": dyn.inverse_dynamics(arm, q, qd, qdd) - fric,
            "aba": dyn.forward_dynamics(arm, q, qd, qdd + fric), "gravity": dyn.gravity_vector(arm, q),
            "bias": dyn.bias_forces(arm, q, qd),
            "energy": np.array([dyn.kinetic_energy(arm, q, qd), dyn.potential_energy(arm, q)]),
            "pose": kin.frame_pose(arm, q, frame), "jacobian": kin.frame_jacobian(arm, q, frame),
            "jdot_qd": kin.frame_jdot_qd(arm, q, qd, frame)}


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.mark.parametrize("name", list(ARMS))
def test_the_w_kernels_are_the_public_functions(name: str) -> None:
    arm = arm_named(name)
    ws = sk.spatial_workspace(arm.n)
    frames = (None, arm.frame_names[0], arm.frame_names[len(arm.frame_names) // 2])
    for seed, frame in enumerate(frames):
        q, qd, qdd = state(arm.n, seed)
        ours, public = kernel_outputs(arm, q, qd, qdd, ws, frame), public_outputs(arm, q, qd, qdd, frame)
        for key, value in public.items():
            # one kernel behind both; the public friction (added in numpy or in the driver) may round apart
            assert rel(ours[key], value) <= 1e-15, (name, key, frame)
        for key in ("mass", "coriolis", "gravity", "bias", "pose", "jacobian", "jdot_qd"):
            assert np.array_equal(ours[key], public[key]), (name, key, frame)


@pytest.mark.parametrize("name", list(ARMS))
def test_a_reused_workspace_holds_no_state(name: str) -> None:
    """One workspace, poisoned with NaN, then used on state after state: every kernel's answer is that of a
    fresh workspace, bit for bit."""
    arm = arm_named(name)
    ws = sk.spatial_workspace(arm.n)
    for a in ws:
        a[...] = np.nan
    for seed in range(4):
        q, qd, qdd = state(arm.n, 100 + seed)
        reused, fresh = kernel_outputs(arm, q, qd, qdd, ws), kernel_outputs(arm, q, qd, qdd, None)
        for key, value in fresh.items():
            assert np.array_equal(reused[key], value), (name, key, seed)


def test_the_allocating_forms_and_the_batches_are_the_same_kernels() -> None:
    arm = arm_named("mixed")
    P, n = _spatial.packed_spatial(arm), arm.n
    q, qd, qdd = state(n, 7)
    ws = sk.spatial_workspace(n)
    a, b = np.empty(n), np.empty(n)
    sd.spatial_aba_k(P, q, qd, qdd, a)
    sd.spatial_aba_w(P, q, qd, qdd, ws, b)
    assert np.array_equal(a, b)
    M, Mk = np.empty((n, n)), np.empty((n, n))
    sd.spatial_mass_k(P, q, Mk)
    sd.spatial_mass_w(P, q, ws, M)
    assert np.array_equal(M, Mk)
    e = np.empty(2)
    sd.spatial_energy_k(P, q, qd, e)
    assert tuple(e) == sd.spatial_energy_w(P, q, qd, ws)
    Q = np.stack([state(n, s)[0] for s in range(5)])
    batch = dyn.mass_matrix(arm, Q)
    assert all(np.array_equal(batch[k], dyn.mass_matrix(arm, Q[k])) for k in range(5))


def test_the_workspace_layouts_agree() -> None:
    for n in (1, 2, 7):
        fresh = sk.spatial_workspace(n)
        carved = _carve(np.zeros(sk.workspace_size(n)), n)
        assert [a.shape for a in fresh] == list(carved)
        assert sum(a.size for a in fresh) == sk.workspace_size(n)


@njit(_nrt=False, cache=False)
def _carved_shapes(buf, n):  # noqa: ANN001, ANN202
    ws = sk.workspace_views(buf, n)
    return (ws[0].shape, ws[1].shape, ws[2].shape, ws[3].shape, ws[4].shape, ws[5].shape, ws[6].shape,
            ws[7].shape, ws[8].shape, ws[9].shape)


def _carve(buf: np.ndarray, n: int) -> tuple:
    return _carved_shapes(buf, n)


# -- compiled without numba's runtime: an allocation anywhere below would not compile ----------------------
@njit(_nrt=False, cache=False)
def _all_kernels_nrt_free(P, q, qd, qdd, parent, X, buf, vec, mat, pose, jac, six):  # noqa: ANN001, ANN202
    ws = sk.workspace_views(buf, q.shape[0])
    sd.spatial_aba_w(P, q, qd, qdd, ws, vec)
    s = vec[0]
    sd.spatial_rnea_w(P, q, qd, qdd, ws, vec)
    s += vec[0]
    sd.spatial_gravity_w(P, q, ws, vec)
    s += vec[0]
    sd.spatial_bias_w(P, q, qd, ws, vec)
    s += vec[0]
    sd.spatial_mass_w(P, q, ws, mat)
    s += mat[0, 0]
    sd.spatial_coriolis_w(P, q, qd, ws, mat)
    s += mat[0, 0]
    T, U = sd.spatial_energy_w(P, q, qd, ws)
    sk.frame_pose_w(P, q, parent, X, ws, pose)
    sk.frame_jacobian_w(P, q, parent, X, ws, jac)
    sk.frame_jdot_qd_w(P, q, qd, parent, X, ws, six)
    return s + T + U + pose[0, 3] + jac[0, 0] + six[0]


@njit(_nrt=False, cache=False)
def _w_kernels_with_a_tuple_workspace(P, q, qd, qdd, ws, vec, mat):  # noqa: ANN001, ANN202
    sd.spatial_aba_w(P, q, qd, qdd, ws, vec)
    sd.spatial_mass_w(P, q, ws, mat)
    return vec[0] + mat[0, 0]


def test_the_w_kernels_run_inside_an_nrt_free_function() -> None:
    """In this process (where the kernels may come from numba's cache: see the empty-cache test below)."""
    arm = arm_named("mixed")
    P, n = _spatial.packed_spatial(arm), arm.n
    q, qd, qdd = state(n, 9)
    parent, X = _spatial._frame(arm, None)
    buf = np.zeros(sk.workspace_size(n))
    vec, mat, pose, jac, six = np.empty(n), np.empty((n, n)), np.empty((4, 4)), np.empty((6, n)), np.empty(6)
    total = _all_kernels_nrt_free(P, q, qd, qdd, parent, X, buf, vec, mat, pose, jac, six)
    assert np.isfinite(total)
    assert np.array_equal(six, kin.frame_jdot_qd(arm, q, qd))
    # and with the workspace of spatial_workspace, as a closed loop compiled with _nrt=False holds it
    ws = sk.spatial_workspace(n)
    assert np.isfinite(_w_kernels_with_a_tuple_workspace(P, q, qd, qdd, ws, vec, mat))
    assert np.array_equal(mat, dyn.mass_matrix(arm, q))


_NRT_FREE_CODE = """
import numpy as np
from numba import njit
from peintre import PlanarArm, _spatial
from peintre._kernels import spatial_dynamics as sd, spatial_kinematics as sk
from peintre.model_spatial import SpatialArm

@njit(_nrt=False)
def every_kernel(P, q, parent, X, buf, vec, mat, pose, jac, six):
    ws = sk.workspace_views(buf, q.shape[0])
    sd.spatial_aba_w(P, q, q, q, ws, vec)
    sd.spatial_rnea_w(P, q, q, q, ws, vec)
    sd.spatial_gravity_w(P, q, ws, vec)
    sd.spatial_bias_w(P, q, q, ws, vec)
    sd.spatial_mass_w(P, q, ws, mat)
    sd.spatial_coriolis_w(P, q, q, ws, mat)
    T, U = sd.spatial_energy_w(P, q, q, ws)
    sk.frame_pose_w(P, q, parent, X, ws, pose)
    sk.frame_jacobian_w(P, q, parent, X, ws, jac)
    sk.frame_jdot_qd_w(P, q, q, parent, X, ws, six)
    return T + U

@njit(_nrt=False)
def tuple_workspace(P, q, ws, vec):
    sd.spatial_aba_w(P, q, q, q, ws, vec)

arm = SpatialArm.from_planar(PlanarArm.default())
P, n = _spatial.packed_spatial(arm), arm.n
parent, X = _spatial._frame(arm, None)
q = np.full(n, 0.3)
every_kernel(P, q, parent, X, np.zeros(sk.workspace_size(n)), np.empty(n), np.empty((n, n)), np.empty((4, 4)),
             np.empty((6, n)), np.empty(6))
tuple_workspace(P, q, sk.spatial_workspace(n), np.empty(n))
print("compiled")
"""


@pytest.mark.slow
def test_the_w_kernels_compile_without_numbas_runtime_from_an_empty_cache(tmp_path: Path) -> None:
    """The proof proper: numba's on-disk cache does not tell a kernel compiled for a caller with reference
    counting from one compiled for an ``_nrt=False`` caller, so a warm cache would hand the ``_nrt=False``
    callers above a version compiled elsewhere (allocations and all) without checking it. Here every kernel
    is compiled afresh (an empty cache) for an ``_nrt=False`` caller: an allocation would not compile."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "PYTHONPATH": os.pathsep.join([str(Path(peintre.__file__).parents[1]), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-c", _NRT_FREE_CODE], env=env, capture_output=True, text=True,
                          timeout=900, check=False)
    assert proc.returncode == 0 and proc.stdout.strip() == "compiled", proc.stderr[-3000:]


def test_the_nrt_check_is_not_vacuous() -> None:
    """A kernel that allocates does not compile inside an ``_nrt=False`` caller (compiled afresh: not cached)."""

    @njit(cache=False)
    def allocates(x):  # noqa: ANN001, ANN202
        t = np.empty(3)
        t[0] = x[0]
        return t[0]

    @njit(_nrt=False, cache=False)
    def caller(x):  # noqa: ANN001, ANN202
        return allocates(x)

    with pytest.raises(TypingError):
        caller(np.ones(3))


# -- physics on random states (hypothesis) ------------------------------------------------------------
def _states(draw: st.DrawFn) -> tuple[SpatialArm, np.ndarray, np.ndarray, np.ndarray]:
    arm = arm_named(draw(st.sampled_from(list(ARMS))))
    seed = draw(st.integers(0, 2**32 - 1))
    scale = draw(st.sampled_from([0.0, 0.1, 1.0, 5.0]))
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, arm.n)
    return arm, q, scale * rng.normal(size=arm.n), 10.0 * rng.normal(size=arm.n)


random_states = st.composite(_states)


@settings(max_examples=60)
@given(random_states())
def test_the_mass_matrix_is_symmetric_positive_definite(sample) -> None:  # noqa: ANN001
    arm, q, _, _ = sample
    P, ws = _spatial.packed_spatial(arm), sk.spatial_workspace(arm.n)
    M = np.empty((arm.n, arm.n))
    sd.spatial_mass_w(P, q, ws, M)
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 1e-9 * np.abs(M).max()
    np.linalg.cholesky(M)


@settings(max_examples=60)
@given(random_states())
def test_forward_dynamics_inverts_newton_euler(sample) -> None:  # noqa: ANN001
    arm, q, qd, qdd = sample
    P, ws = _spatial.packed_spatial(arm), sk.spatial_workspace(arm.n)
    tau, back = np.empty(arm.n), np.empty(arm.n)
    sd.spatial_rnea_w(P, q, qd, qdd, ws, tau)
    sd.spatial_aba_w(P, q, qd, tau, ws, back)
    assert np.abs(back - qdd).max() <= 1e-9 * max(1.0, np.abs(qdd).max())
    M, bias = np.empty((arm.n, arm.n)), np.empty(arm.n)
    sd.spatial_mass_w(P, q, ws, M)
    sd.spatial_bias_w(P, q, qd, ws, bias)
    assert rel(M @ qdd + bias, tau) < 1e-12
