"""peintre's dynamics against independent libraries (docs/testing.md E 21): Pinocchio, and MuJoCo if present.

Pinocchio is the PyPI package ``pin`` (imported as ``pinocchio``); each library's tests skip cleanly
when it is missing. The models are built by hand from the arm's parameters: revolute-z joints, joint
i+1 placed at ``(l_i, 0, 0)`` in the frame of link i, each link's CoM at ``(c_i, 0, 0)`` with
``I_zz = arm.inertia[i]`` (the other principal inertias cannot matter in the plane).
"""

from __future__ import annotations

import numpy as np
import pytest

from peintre import (
    PlanarArm,
    bias_forces,
    coriolis_matrix,
    forward_dynamics,
    friction_torque,
    gravity_vector,
    inverse_dynamics,
    mass_matrix,
)

TOL = 1e-9


def random_arm(n: int, seed: int) -> PlanarArm:
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 1.0, n)
    return PlanarArm(
        lengths=lengths,
        masses=rng.uniform(0.3, 4.0, n),
        com=lengths * rng.uniform(0.15, 0.85, n),
        inertia=rng.uniform(0.005, 0.3, n),
        gravity=(rng.uniform(-3, 3), rng.uniform(-12, -6)),
        viscous=rng.uniform(0.1, 1.0, n),
        coulomb=rng.uniform(0.1, 0.5, n),
    )


ARMS = {"default": PlanarArm.default(), **{f"random{n}": random_arm(n, 40 + n) for n in range(2, 8)}}


@pytest.fixture(params=list(ARMS), ids=list(ARMS))
def arm(request) -> PlanarArm:
    return ARMS[request.param]


def frictionless(arm: PlanarArm) -> PlanarArm:
    return arm.replace(viscous=np.zeros(arm.n), coulomb=np.zeros(arm.n))


def samples(arm: PlanarArm, count: int = 40, seed: int = 0):
    rng = np.random.default_rng(seed)
    n = arm.n
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, n), rng.normal(0, 2, n), rng.normal(0, 5, n)


def close(ours: np.ndarray, theirs: np.ndarray) -> bool:
    return float(np.max(np.abs(ours - theirs))) <= TOL * max(1.0, float(np.max(np.abs(theirs))))


# -- Pinocchio ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip("pinocchio")


def pinocchio_model(pin, arm: PlanarArm):
    model = pin.Model()
    parent = 0
    for i in range(arm.n):
        placement = pin.SE3(np.eye(3), np.array([arm.lengths[i - 1] if i else 0.0, 0.0, 0.0]))
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        izz = float(arm.inertia[i])
        inertia = pin.Inertia(float(arm.masses[i]), np.array([arm.com[i], 0.0, 0.0]), np.diag([izz, izz, izz]))
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent = joint
    model.gravity.linear = np.array([arm.gravity[0], arm.gravity[1], 0.0])
    return model, model.createData()


def test_pinocchio_rnea(pin, arm):
    model, data = pinocchio_model(pin, arm)
    for q, qd, qdd in samples(arm):
        theirs = pin.rnea(model, data, q, qd, qdd)
        assert close(inverse_dynamics(frictionless(arm), q, qd, qdd), theirs)
        # with friction, peintre adds tau_f to the rigid-body torque
        assert close(inverse_dynamics(arm, q, qd, qdd) - friction_torque(arm, qd), theirs)


def test_pinocchio_crba(pin, arm):
    model, data = pinocchio_model(pin, arm)
    for q, _, _ in samples(arm, seed=1):
        upper = np.triu(pin.crba(model, data, q))
        theirs = upper + np.triu(upper, 1).T
        assert close(mass_matrix(arm, q), theirs)


def test_pinocchio_aba(pin, arm):
    model, data = pinocchio_model(pin, arm)
    free = frictionless(arm)
    for q, qd, tau in samples(arm, seed=2):
        tau = 5 * tau
        assert close(forward_dynamics(free, q, qd, tau), pin.aba(model, data, q, qd, tau))
        # friction enters as a torque opposing the motion
        theirs = pin.aba(model, data, q, qd, tau - friction_torque(arm, qd))
        assert close(forward_dynamics(arm, q, qd, tau), theirs)


def test_pinocchio_coriolis_matrix(pin, arm):
    model, data = pinocchio_model(pin, arm)
    for q, qd, _ in samples(arm, seed=3):
        assert close(coriolis_matrix(arm, q, qd), pin.computeCoriolisMatrix(model, data, q, qd))


def test_pinocchio_gravity_and_nonlinear_effects(pin, arm):
    model, data = pinocchio_model(pin, arm)
    for q, qd, _ in samples(arm, seed=4):
        assert close(gravity_vector(arm, q), pin.computeGeneralizedGravity(model, data, q))
        assert close(bias_forces(arm, q, qd), pin.nonLinearEffects(model, data, q, qd))


# -- MuJoCo (optional) ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco")


def mujoco_model(mujoco, arm: PlanarArm):
    def f(v) -> str:
        return repr(float(v))  # full precision

    body = ""
    for i in reversed(range(arm.n)):
        x = arm.lengths[i - 1] if i else 0.0
        izz = f(arm.inertia[i])
        body = (
            f'<body pos="{f(x)} 0 0"><joint type="hinge" axis="0 0 1" armature="0" damping="0"/>'
            f'<inertial pos="{f(arm.com[i])} 0 0" mass="{f(arm.masses[i])}" diaginertia="{izz} {izz} {izz}"/>'
            f"{body}</body>"
        )
    gx, gy = (f(g) for g in arm.gravity)
    xml = f'<mujoco><option gravity="{gx} {gy} 0"/><worldbody>{body}</worldbody></mujoco>'
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def mujoco_state(mujoco, model, data, q, qd):
    data.qpos[:] = q
    data.qvel[:] = qd
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, full)  # mujoco >= 4
    except TypeError:
        mujoco.mj_fullM(model, full, data.qM)  # mujoco 3
    return full, data.qfrc_bias.copy()


def test_mujoco_mass_matrix_and_bias(mujoco, arm):
    model, data = mujoco_model(mujoco, arm)
    for q, qd, _ in samples(arm, seed=5):
        full, bias = mujoco_state(mujoco, model, data, q, qd)
        assert close(mass_matrix(arm, q), full)
        assert close(bias_forces(arm, q, qd), bias)
