"""Spatial chains (peintre.model_spatial.SpatialArm): kinematics and dynamics against Pinocchio (URDF) and
MuJoCo (MJCF) on the fixtures of tests/robots, finite differences, physics identities, the planar kernels,
and the model's and the tree's refusals.

Every comparison is relative to the largest entry of the reference (``rel``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre import dynamics as dyn
from peintre import kinematics as kin
from peintre.description.mjcf_spatial import spatial_from_mjcf
from peintre.description.urdf import to_urdf
from peintre.description.urdf.spatial import spatial_from_urdf
from peintre.errors import ConfigError, ShapeError, UnknownNameError
from peintre.model_spatial import Frame, SpatialArm

ROBOTS = Path(__file__).parent / "robots"
URDF_FIXTURES = [("arm7_hand.urdf", "arm7_hand_tcp"), ("arm6_tool0.urdf", "tool0")]
MJCF = ROBOTS / "arm6_menagerie.xml"
TOL = 1e-9


def rel(ours: np.ndarray, theirs: np.ndarray) -> float:
    """The largest difference relative to the largest entry of the reference."""
    return float(np.abs(np.asarray(ours) - theirs).max() / max(np.abs(theirs).max(), 1e-300))


def states(n: int, seed: int, count: int = 20) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.5, 1.5, size=(count, 3, n))


@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is not installed")


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco", reason="MuJoCo is not installed")


def _pin_reduced(pin, path: Path, arm: SpatialArm):
    """Pinocchio's model of the file with the joints off the chain locked at zero (buildReducedModel)."""
    full = pin.buildModelFromXML(path.read_text())
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in arm.joint_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert list(model.names[1:]) == list(arm.joint_names)
    return model


def _pin_q(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration: a continuous joint is (cos q, sin q)."""
    out: list[float] = []
    for j, qi in zip(model.joints[1:], q, strict=True):
        out += [np.cos(qi), np.sin(qi)] if j.nq == 2 else [qi]
    return np.array(out)


@pytest.mark.parametrize(("stem", "tip"), URDF_FIXTURES)
def test_urdf_fixture_dynamics_agree_with_pinocchio(stem, tip, pin):
    arm = spatial_from_urdf(ROBOTS / stem, tip=tip)
    model = _pin_reduced(pin, ROBOTS / stem, arm)
    data = model.createData()
    worst: dict[str, float] = {}
    for q, qd, qdd in states(arm.n, 1):
        qp = _pin_q(model, q)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        fric = dyn.friction_torque(arm, qd)
        pairs = {
            "M": (dyn.mass_matrix(arm, q), M),
            "G": (dyn.gravity_vector(arm, q), pin.computeGeneralizedGravity(model, data, qp)),
            "bias": (dyn.bias_forces(arm, q, qd), pin.nonLinearEffects(model, data, qp, qd)),
            "ID": (dyn.inverse_dynamics(arm, q, qd, qdd) - fric, pin.rnea(model, data, qp, qd, qdd)),
            "FD": (dyn.forward_dynamics(arm, q, qd, qdd + fric), pin.aba(model, data, qp, qd, qdd)),
            "C": (dyn.coriolis_matrix(arm, q, qd), pin.computeCoriolisMatrix(model, data, qp, qd)),
        }
        for key, (ours, theirs) in pairs.items():
            worst[key] = max(worst.get(key, 0.0), rel(ours, theirs))
    assert max(worst.values()) < TOL, worst


@pytest.mark.parametrize(("stem", "tip"), URDF_FIXTURES)
def test_urdf_fixture_frames_agree_with_pinocchio(stem, tip, pin):
    arm = spatial_from_urdf(ROBOTS / stem, tip=tip)
    model = _pin_reduced(pin, ROBOTS / stem, arm)
    data = model.createData()
    worst = {"pose": 0.0, "J": 0.0, "Jdot qd": 0.0}
    for q, qd, _ in states(arm.n, 2):
        qp = _pin_q(model, q)
        pin.forwardKinematics(model, data, qp, qd, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, qp)
        for name in arm.frame_names:
            fid = model.getFrameId(name)
            assert fid < model.nframes, name
            lwa = pin.LOCAL_WORLD_ALIGNED
            got = (kin.frame_pose(arm, q, name), kin.frame_jacobian(arm, q, name), kin.frame_jdot_qd(arm, q, qd, name))
            ref = (data.oMf[fid].homogeneous, pin.getFrameJacobian(model, data, fid, lwa),
                   pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector)
            for key, ours, theirs in zip(worst, got, ref, strict=True):
                if np.abs(theirs).max() > 0:
                    worst[key] = max(worst[key], rel(ours, theirs))
                else:
                    assert np.abs(ours).max() == 0.0, (name, key)
    assert max(worst.values()) < TOL, worst


def _mujoco_state(mujoco, m, d, arm, q, qd, tau):
    ids = [m.joint(nm).id for nm in arm.joint_names]
    dofs, qadr = m.jnt_dofadr[ids], m.jnt_qposadr[ids]
    d.qpos[:] = m.qpos0
    d.qvel[:] = 0.0
    d.qpos[qadr], d.qvel[dofs] = q, qd
    d.qfrc_applied[:] = 0.0
    d.qfrc_applied[dofs] = tau
    mujoco.mj_forward(m, d)
    return dofs


def test_mjcf_fixture_agrees_with_mujoco(mujoco):
    arm = spatial_from_mjcf(MJCF, tip="attachment_site")
    m = mujoco.MjModel.from_xml_path(str(MJCF))
    flags = mujoco.mjtDisableBit  # MuJoCo's frictionloss and limits are constraints, not peintre's laws
    m.opt.disableflags |= flags.mjDSBL_FRICTIONLOSS | flags.mjDSBL_LIMIT | flags.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    worst: dict[str, float] = {}
    for q, qd, tau in states(arm.n, 3):
        dofs = _mujoco_state(mujoco, m, d, arm, q, qd, tau)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        applied = tau + d.qfrc_actuator[dofs] + arm.coulomb * np.sign(qd)  # the Coulomb law MuJoCo was told to skip
        pairs = {"M": (dyn.mass_matrix(arm, q), full[np.ix_(dofs, dofs)]),
                 "bias": (dyn.bias_forces(arm, q, qd), d.qfrc_bias[dofs]),
                 "FD": (dyn.forward_dynamics(arm, q, qd, applied), d.qacc[dofs])}
        for s in range(m.nsite):
            jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, jr, s)
            T = kin.frame_pose(arm, q, m.site(s).name)
            pairs[f"site {s} position"] = (T[:3, 3], d.site_xpos[s])
            pairs[f"site {s} rotation"] = (T[:3, :3], d.site_xmat[s].reshape(3, 3))
            pairs[f"site {s} J"] = (kin.frame_jacobian(arm, q, m.site(s).name), np.vstack([jp, jr])[:, dofs])
        for key, (ours, theirs) in pairs.items():
            worst[key] = max(worst.get(key, 0.0), rel(ours, theirs))
    assert max(worst.values()) < TOL, worst


def test_mjcf_body_frames_are_mujocos_except_at_an_offset_anchor(mujoco):
    arm = spatial_from_mjcf(MJCF, tip="attachment_site")
    m = mujoco.MjModel.from_xml_path(str(MJCF))
    d = mujoco.MjData(m)
    q, qd, _ = states(arm.n, 4, 1)[0]
    _mujoco_state(mujoco, m, d, arm, q, qd, np.zeros(arm.n))
    for name in ("base", "shoulder", "upper_arm", "forearm", "wrist_2", "wrist_3"):
        T = kin.frame_pose(arm, q, name)
        assert rel(T[:3, 3], d.body(name).xpos) < TOL and rel(T[:3, :3], d.body(name).xmat.reshape(3, 3)) < TOL
    T = kin.frame_pose(arm, q, "wrist_1")  # its frame is at the joint's anchor, in the body's axes (the notes)
    assert rel(T[:3, 3] - T[:3, :3] @ [0.004, 0.0, 0.002], d.body("wrist_1").xpos) < TOL
    assert rel(T[:3, :3], d.body("wrist_1").xmat.reshape(3, 3)) < TOL
    assert any("anchor" in note and "wrist_1" in note for note in arm.notes)


def test_mjcf_armature_and_friction_are_read_from_the_defaults():
    arm = spatial_from_mjcf(MJCF, tip="attachment_site")
    assert arm.armature.tolist() == pytest.approx([0.1, 0.1, 0.05, 0.01, 0.01, 0.01])
    assert arm.viscous.tolist() == pytest.approx([1.5, 1.5, 0.5, 0.1, 0.1, 0.1])
    assert arm.coulomb.tolist() == pytest.approx([0.2, 0.2, 0.2, 0.05, 0.05, 0.05])
    assert arm.q_max[2] == pytest.approx(3.1) and np.isinf(arm.q_max[5])
    assert any("object_free" in note and "locked" in note for note in arm.notes)


# -- the planar chain, both ways ----------------------------------------------------------------------
def _general_planar() -> peintre.PlanarArm:
    return peintre.PlanarArm.from_bars(
        [0.8, 0.6, 0.4, 0.3], [4.0, 3.0, 2.0, 1.0], com_across=[0.01, -0.02, 0.03, 0.0], offsets=[0.1, 0, 0.2, 0],
        rotor_inertia=[0.1, 0.2, 0.0, 0.3], base_position=[0.3, -0.1], base_angle=0.4, axis_sign=[1, -1, 1, 1],
        gravity=(1.0, -9.81), viscous=[0.1, 0.2, 0.3, 0.4], coulomb=[0.05, 0.0, 0.1, 0.0])


@pytest.mark.parametrize("via", ["from_planar", "urdf"])
def test_planar_kernels_agree_with_the_spatial_kernels(via):
    planar = _general_planar() if via == "from_planar" else peintre.PlanarArm.default()
    spatial = SpatialArm.from_planar(planar) if via == "from_planar" else spatial_from_urdf(to_urdf(planar))
    assert spatial.is_planar
    for q, qd, u in states(planar.n, 5):
        for f, args in ((dyn.mass_matrix, (q,)), (dyn.gravity_vector, (q,)), (dyn.bias_forces, (q, qd)),
                        (dyn.coriolis_matrix, (q, qd)), (dyn.inverse_dynamics, (q, qd, u)),
                        (dyn.forward_dynamics, (q, qd, u)), (dyn.kinetic_energy, (q, qd)),
                        (dyn.potential_energy, (q,))):
            assert rel(f(spatial, *args), f(planar, *args)) < 1e-12, f.__name__
        T = kin.frame_pose(spatial, q)
        assert rel(T[:2, 3], kin.forward_kinematics(planar, q)) < 1e-12
        assert rel(kin.frame_jacobian(spatial, q)[:2], kin.jacobian(planar, q)) < 1e-12
        assert rel(kin.frame_jdot_qd(spatial, q, qd)[:2], kin.jacobian_dot_qd(planar, q, qd)) < 1e-12


# -- finite differences and identities on the 7-joint arm -------------------------------------------------
@pytest.fixture(scope="module")
def arm7() -> SpatialArm:
    return spatial_from_urdf(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector of ``R`` (small angles: the tests use it on differences of nearby rotations)."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w / 2 if angle < 1e-12 else w * angle / (2 * np.sin(angle))


def test_frame_jacobian_is_the_derivative_of_the_pose(arm7):
    h = 1e-6
    for q, _, _ in states(arm7.n, 6, 5):
        for name in ("arm7_link3", "arm7_hand_tcp", "arm7_leftfinger"):
            J = kin.frame_jacobian(arm7, q, name)
            for j in range(arm7.n):
                e = np.zeros(arm7.n)
                e[j] = h
                Tp, Tm = kin.frame_pose(arm7, q + e, name), kin.frame_pose(arm7, q - e, name)
                lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
                ang = _rotation_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
                assert np.abs(lin - J[:3, j]).max() < 1e-8 and np.abs(ang - J[3:, j]).max() < 1e-8


def test_jdot_qd_is_the_acceleration_along_the_motion(arm7):
    h = 1e-6
    for q, qd, _ in states(arm7.n, 7, 5):
        fd = (kin.frame_jacobian(arm7, q + h * qd) - kin.frame_jacobian(arm7, q - h * qd)) / (2 * h) @ qd
        assert rel(kin.frame_jdot_qd(arm7, q, qd), fd) < 1e-7


def test_mass_matrix_is_spd_and_mdot_is_c_plus_ct(arm7):
    h = 1e-6
    for q, qd, _ in states(arm7.n, 8):
        M = dyn.mass_matrix(arm7, q)
        assert np.abs(M - M.T).max() <= 1e-14 * np.abs(M).max()
        assert np.linalg.eigvalsh(M).min() > 0
        Mdot = (dyn.mass_matrix(arm7, q + h * qd) - dyn.mass_matrix(arm7, q - h * qd)) / (2 * h)
        C = dyn.coriolis_matrix(arm7, q, qd)
        assert rel(C + C.T, Mdot) < 1e-7
        assert rel(C @ qd + dyn.gravity_vector(arm7, q), dyn.bias_forces(arm7, q, qd)) < 1e-12
    assert not dyn.coriolis_matrix(arm7, q, np.zeros(arm7.n)).any()


def test_gravity_is_the_gradient_of_the_potential_and_t_is_half_qd_m_qd(arm7):
    h = 1e-6
    for q, qd, _ in states(arm7.n, 9):
        grad = [(dyn.potential_energy(arm7, q + h * e) - dyn.potential_energy(arm7, q - h * e)) / (2 * h)
                for e in np.eye(arm7.n)]
        assert rel(np.array(grad), dyn.gravity_vector(arm7, q)) < 1e-7
        assert rel(dyn.kinetic_energy(arm7, q, qd), 0.5 * qd @ dyn.mass_matrix(arm7, q) @ qd) < 1e-12


def test_forward_dynamics_inverts_inverse_dynamics_with_armature_and_friction():
    arm = spatial_from_mjcf(MJCF, tip="attachment_site")
    for q, qd, tau in states(arm.n, 10):
        qdd = dyn.forward_dynamics(arm, q, qd, tau)
        assert rel(dyn.inverse_dynamics(arm, q, qd, qdd), tau) < 1e-10
        M = dyn.mass_matrix(arm, q)
        assert rel(qdd, np.linalg.solve(M, tau - dyn.bias_forces(arm, q, qd) - dyn.friction_torque(arm, qd))) < 1e-10


def test_prismatic_joint_on_the_chain_against_its_closed_form():
    """A slider along x carrying a pendulum about y: M and G by hand."""
    m1, m2, l = 2.0, 1.5, 0.7
    lift = np.eye(4)
    arm = SpatialArm(placements=[np.eye(4), lift], axes=[[1, 0, 0], [0, 1, 0]], prismatic=[True, False],
                     masses=[m1, m2], coms=[[0, 0, 0], [0, 0, -l]], inertias=[np.eye(3) * 0.01, np.zeros((3, 3))])
    q = np.array([0.3, 0.4])
    M = dyn.mass_matrix(arm, q)
    c = np.cos(q[1])
    assert rel(M, np.array([[m1 + m2, -m2 * l * c], [-m2 * l * c, m2 * l**2]])) < 1e-14
    assert rel(dyn.gravity_vector(arm, q), np.array([0.0, m2 * 9.81 * l * np.sin(q[1])])) < 1e-14


def test_broadcasting_over_leading_axes(arm7):
    q = states(arm7.n, 11, 6)[:, 0].reshape(2, 3, arm7.n)
    assert dyn.mass_matrix(arm7, q).shape == (2, 3, 7, 7)
    assert kin.frame_pose(arm7, q).shape == (2, 3, 4, 4)
    assert kin.frame_jacobian(arm7, q, "arm7_link4").shape == (2, 3, 6, 7)
    assert dyn.kinetic_energy(arm7, q, np.ones(7)).shape == (2, 3)
    assert rel(dyn.gravity_vector(arm7, q)[1, 2], dyn.gravity_vector(arm7, q[1, 2])) == 0.0


# -- what the model and the tree refuse --------------------------------------------------------------------
def _one_link(**kw):
    base = {"placements": [np.eye(4)], "axes": [[0, 0, 1]], "prismatic": [False], "masses": [1.0],
            "coms": [[0.1, 0, 0]], "inertias": [np.diag([0.01, 0.01, 0.01])]}
    return SpatialArm(**(base | kw))


@pytest.mark.parametrize(("kw", "cls", "words"), [
    ({"axes": [[0, 0, 0]]}, ConfigError, "axes[0]: expected a non-zero axis"),
    ({"placements": [np.diag([1.0, 2.0, 1.0, 1.0])]}, ConfigError, "placements[0]: expected a rigid transform"),
    ({"masses": [np.nan]}, ShapeError, "masses"),
    ({"inertias": [np.diag([0.01, 0.01, 0.05])]}, ConfigError, "triangle inequality"),
    ({"q_min": [1.0], "q_max": [0.0]}, ConfigError, "q_min = 1.0 > q_max = 0.0"),
    ({"viscous": [-1.0]}, ConfigError, "viscous[0] (joint 'joint1'): expected a non-negative"),
    ({"coms": [[0, 0]]}, ShapeError, "coms: expected shape (1, 3)"),
    ({"frames": (Frame("link1", 0, np.eye(4)),)}, ConfigError, "repeated: link1"),
    ({"frames": (Frame("tool0", 3, np.eye(4)),)}, ConfigError, "parent 3: expected a body index -1 .. 0"),
    ({"tip": "flange"}, UnknownNameError, "no frame 'flange'"),
])
def test_the_model_refuses_with_the_field_and_the_value(kw, cls, words):
    with pytest.raises(cls) as info:
        _one_link(**kw)
    assert words in str(info.value)


def test_an_unknown_frame_is_named_with_the_known_ones(arm7):
    with pytest.raises(UnknownNameError, match="no frame 'hand'; the frames are arm7_link0, arm7_link1"):
        kin.frame_pose(arm7, np.zeros(7), "hand")


def test_several_leaves_are_refused_by_name_and_a_single_leaf_is_taken():
    with pytest.raises(ConfigError, match=r"2 leaves \(base, tool0\): choose the chain with tip=NAME"):
        spatial_from_urdf(ROBOTS / "arm6_tool0.urdf")
    with pytest.raises(ConfigError, match="arm7_hand_tcp, arm7_leftfinger, arm7_rightfinger"):
        spatial_from_urdf(ROBOTS / "arm7_hand.urdf")
    arm = spatial_from_urdf(to_urdf(peintre.PlanarArm.default()))
    assert arm.tip == "tip" and "tip: 'tip', the only leaf of the tree" in arm.notes


def test_locked_finger_joints_are_named_and_their_bodies_merged(arm7):
    locked = [note for note in arm7.notes if "locked at zero" in note]
    assert len(locked) == 2 and "arm7_finger_joint1" in locked[0] and "arm7_link7" in locked[0]
    assert arm7.masses[-1] == pytest.approx(0.54 + 0.73 + 2 * 0.015)
    assert arm7.joint_names == tuple(f"arm7_joint{i}" for i in range(1, 8))


def test_a_tip_on_the_fingers_chain_moves_the_finger():
    arm = spatial_from_urdf(ROBOTS / "arm7_hand.urdf", tip="arm7_leftfinger")
    assert arm.n == 8 and bool(arm.prismatic[-1]) and arm.q_max[-1] == pytest.approx(0.04)
    T0, T1 = kin.frame_pose(arm, np.zeros(8)), kin.frame_pose(arm, np.r_[np.zeros(7), 0.03])
    assert np.linalg.norm(T1[:3, 3] - T0[:3, 3]) == pytest.approx(0.03, abs=1e-15)


# -- load_robot: planar or spatial by what the file holds -------------------------------------------------
def test_load_robot_reads_a_spatial_file_as_a_spatial_arm_and_a_planar_one_as_planar(tmp_path):
    with pytest.warns(UserWarning, match="arm7_finger_joint1"):
        arm = peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")
    assert isinstance(arm, SpatialArm) and arm.n == 7
    mj = peintre.load_robot(MJCF, tip="attachment_site")
    assert isinstance(mj, SpatialArm) and mj.joint_names[0] == "shoulder_pan"
    planar = tmp_path / "spatial_name.urdf"  # a planar chain stays planar, whatever the file's name
    planar.write_text(to_urdf(peintre.PlanarArm.default()))
    assert peintre.load_robot(planar) == peintre.PlanarArm.default()
    with pytest.warns(UserWarning, match="tip: 'tool', the only leaf"):
        yaw_pitch_pitch = peintre.load_robot(ROBOTS / "spatial3_refused.urdf")  # refused by the planar reader
    assert isinstance(yaw_pitch_pitch, SpatialArm) and yaw_pitch_pitch.n == 3 and yaw_pitch_pitch.tip == "tool"


def test_robot_show_prints_the_chain_the_locked_joints_and_the_frames(capsys):
    from peintre.cli import main

    assert main(["robot", "show", str(ROBOTS / "arm7_hand.urdf"), "--tip", "arm7_hand_tcp"]) == 0
    out = capsys.readouterr().out
    assert "7 joints" in out and "tip 'arm7_hand_tcp'" in out
    assert "  4  arm7_joint4          revolute" in out and "-3.072" in out  # its limits
    assert "note: joint 'arm7_finger_joint1' (prismatic) is off the chain: locked at zero" in out
    assert "frames: arm7_link0, arm7_link1" in out


def test_joint_arrays_are_checked_at_the_boundary(arm7):
    with pytest.raises(ShapeError, match=r"q: expected shape \(\.\.\., 7\) for a 7-joint arm, got \(6,\)"):
        dyn.mass_matrix(arm7, np.zeros(6))
    with pytest.raises(ShapeError, match="qd"):
        dyn.bias_forces(arm7, np.zeros(7), np.r_[np.zeros(6), np.nan])
    with pytest.raises(peintre.errors.ArgumentTypeError):
        kin.frame_pose(arm7, np.zeros(7, dtype=complex))
    with pytest.raises(peintre.errors.ArgumentTypeError, match="expected a PlanarArm, got SpatialArm"):
        kin.forward_kinematics(arm7, np.zeros(7))  # the planar closed forms say so, by name
    assert rel(dyn.gravity_vector(arm7, np.zeros(7, dtype=int)), dyn.gravity_vector(arm7, np.zeros(7))) == 0.0
