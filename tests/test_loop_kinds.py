"""The closed loops on both kinds of robot model: one loop definition bound to each kind's kernels.

Checked against independent truths: the same runs integrated with Pinocchio's dynamics (its ``aba`` and
``computeGeneralizedGravity``, RK4 written here), a planar arm run as its spatial twin, the energy of a free motion
without friction, and the batch and the Python loop against the compiled loop. The on-disk cache holds the loop
for both kinds (a fresh process loads both, compiling nothing).
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre.control import PD, PID, ComputedTorque, PDFeedforward, PDGravity, TaskSpaceOneLayer
from peintre.errors import ConfigError
from peintre.model_spatial import SpatialArm

ROBOTS = Path(__file__).parent / "robots"
SRC = Path(__file__).resolve().parents[1] / "src"


def _quiet(fn, *args, **kw):  # noqa: ANN001, ANN002, ANN003, ANN202
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kw)


@pytest.fixture(scope="module")
def arm7() -> SpatialArm:
    return _quiet(peintre.load_robot, ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def _target(arm: SpatialArm) -> np.ndarray:
    """A pose inside the limits: the middle of each limited joint, 0.3 rad for an unlimited one."""
    lo, hi = arm.q_min, arm.q_max
    return np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.3)


def _start(arm: SpatialArm) -> np.ndarray:
    lo, hi = arm.q_min, arm.q_max
    return np.where(np.isfinite(lo) & np.isfinite(hi), lo + 0.3 * (hi - lo), -0.2)


# -- against Pinocchio's dynamics, integrated here ------------------------------------------------------------
def _pin_model(pin, arm: SpatialArm):  # noqa: ANN001, ANN202
    model = pin.buildModelFromUrdf(str(ROBOTS / "arm7_hand.urdf"))
    keep = [model.getJointId(name) for name in arm.joint_names]
    lock = [j for j in range(1, model.njoints) if j not in keep]
    model = pin.buildReducedModel(model, lock, pin.neutral(model))
    model.gravity.linear = np.asarray(arm.gravity, dtype=float)
    model.armature = np.asarray(arm.armature, dtype=float)
    return model


def _pin_run(pin, arm: SpatialArm, q0: np.ndarray, law, duration: float, h: float) -> np.ndarray:  # noqa: ANN001
    """RK4 with the torque held over each control period ``h`` (one step per period), Pinocchio's ``aba`` and the
    arm's friction: the loop of peintre.simulate written with Pinocchio calls."""
    model = _pin_model(pin, arm)
    data = model.createData()

    def acc(q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.aba(model, data, q, v, tau - arm.viscous * v - arm.coulomb * np.sign(v))

    q, v = q0.copy(), np.zeros(arm.n)
    out = [q.copy()]
    for _ in range(int(round(duration / h))):
        tau = law(model, data, q, v)
        k1q, k1v = v, acc(q, v, tau)
        k2q, k2v = v + 0.5 * h * k1v, acc(q + 0.5 * h * k1q, v + 0.5 * h * k1v, tau)
        k3q, k3v = v + 0.5 * h * k2v, acc(q + 0.5 * h * k2q, v + 0.5 * h * k2v, tau)
        k4q, k4v = v + h * k3v, acc(q + h * k3q, v + h * k3v, tau)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out.append(q.copy())
    return np.array(out)


def test_pd_gravity_on_a_spatial_arm_is_the_loop_written_with_pinocchio(arm7):
    pin = pytest.importorskip("pinocchio")
    q0, target = _start(arm7), _target(arm7)
    ctrl = PDGravity(target, gains=(np.full(7, 40.0), np.full(7, 6.0)))
    res = peintre.simulate(arm7, q0, None, 0.5, controller=ctrl)
    assert res.meta["engine"] == "compiled" and res.series["r"].shape == (501, 3)

    def law(model, data, q, v):  # noqa: ANN001, ANN202 - saturated at the file's effort limits, as the loop does
        tau = 40.0 * (target - q) - 6.0 * v + pin.computeGeneralizedGravity(model, data, q)
        return np.clip(tau, -arm7.tau_max, arm7.tau_max)

    ref = _pin_run(pin, arm7, q0, law, 0.5, 1e-3)
    assert np.abs(res.q - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())


def test_computed_torque_tracks_its_target_and_the_tip_is_the_frame_pose(arm7):
    arm = arm7.replace(tau_max=np.full(7, np.inf))  # no saturation: the exact model cancels the dynamics
    q0, target = _start(arm), _target(arm)
    res = peintre.simulate(arm, q0, None, 2.0, controller=ComputedTorque(target))
    assert np.abs(res.q[-1] - target).max() < 1e-3
    assert np.abs(res.series["r"] - peintre.frame_pose(arm, res.q)[:, :3, 3]).max() <= 1e-12
    assert np.abs(res.series["r_d"][-1] - peintre.frame_pose(arm, target)[:3, 3]).max() <= 1e-12


def test_free_motion_without_friction_keeps_its_energy(arm7):
    arm = arm7.replace(viscous=np.zeros(7), coulomb=np.zeros(7))
    res = peintre.simulate(arm, _start(arm), None, 1.0)
    T, U = peintre.kinetic_energy(arm, res.q, res.qd), peintre.potential_energy(arm, res.q)
    assert np.abs(res.series["energy"] - (T + U)).max() <= 1e-9 * np.abs(T + U).max()
    assert res.meta["energy_drift_rel"] < 1e-6


@pytest.mark.parametrize("cls", [PD, PID, PDGravity, PDFeedforward, ComputedTorque])
def test_the_python_loop_gives_the_compiled_loops_numbers(arm7, cls):
    q0, target = _start(arm7), _target(arm7)
    a = peintre.simulate(arm7, q0, None, 0.2, controller=cls(target))
    b = peintre.simulate(arm7, q0, None, 0.2, controller=cls(target), engine="python")
    assert a.meta["engine"] == "compiled" and b.meta["engine"] == "python"
    assert np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)


def test_a_planar_arm_runs_the_same_as_its_spatial_twin():
    planar = peintre.PlanarArm.default().replace(viscous=[0.1, 0.2, 0.05, 0.01], coulomb=[0.0, 0.1, 0.0, 0.02])
    twin = SpatialArm.from_planar(planar)
    q0, target = np.array([0.1, -0.5, 0.4, 0.2]), np.array([0.5, -0.3, 0.6, 0.1])
    for ctrl in (None, PDGravity(target), ComputedTorque(target)):
        a = peintre.simulate(planar, q0, None, 0.5, controller=ctrl)
        b = peintre.simulate(twin, q0, None, 0.5, controller=ctrl)
        assert np.abs(a.q - b.q).max() <= 1e-10, ctrl
        assert np.abs(a.series["r"] - b.series["r"][:, :2]).max() <= 1e-10


def test_the_batch_runs_each_robot_as_simulate_does(arm7):
    rng = np.random.default_rng(3)
    q0s = _start(arm7) + rng.uniform(-0.1, 0.1, (5, 7))
    ctrl = PDGravity(_target(arm7))
    batch = peintre.simulate_batch(arm7, q0s, None, 0.3, controller=ctrl)
    for b in (0, 4):
        one = peintre.simulate(arm7, q0s[b], None, 0.3, controller=ctrl)
        assert np.array_equal(batch.q[b], one.q) and np.array_equal(batch.tau[b], one.tau)


def test_a_task_space_controller_on_a_spatial_arm_is_refused_by_name(arm7):
    with pytest.raises(ConfigError, match=r"TaskSpaceOneLayer drives a planar arm's 2-D tip.*SpatialArm"):
        peintre.simulate(arm7, _start(arm7), None, 0.1, controller=TaskSpaceOneLayer(path=peintre.Circle((0.5, 0.0),
                                                                                                         0.1)))


# -- the on-disk cache holds the loop for both kinds --------------------------------------------------------
_PROBE = """
import json, warnings, numpy as np
warnings.simplefilter("ignore")
import peintre
from peintre._kernels import loop
from peintre.model_spatial import SpatialArm
planar = peintre.PlanarArm.default()
for arm in (planar, SpatialArm.from_planar(planar)):
    peintre.simulate(arm, np.zeros(4), None, 0.01, controller=peintre.control.PDGravity([0.1] * 4))
print(json.dumps({"hits": len(loop.run_loop.stats.cache_hits), "misses": len(loop.run_loop.stats.cache_misses),
                  "signatures": len(loop.run_loop.signatures)}))
"""


def test_the_loop_is_compiled_once_per_kind_and_kept_in_the_cache():
    env = {"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"}
    runs = [subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, timeout=900,
                           check=True) for _ in range(2)]
    last = json.loads(runs[-1].stdout.strip().splitlines()[-1])
    assert last == {"hits": 2, "misses": 0, "signatures": 2}, last
