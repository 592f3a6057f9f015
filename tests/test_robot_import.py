"""Robots that others wrote: URDF and MJCF files of planar chains, checked against Pinocchio and MuJoCo.

The fixtures under tests/robots/ are written the way exporters write them (SolidWorks' sw_urdf_exporter,
xacro output, onshape-to-robot, a MuJoCo Menagerie-style MJCF): comments, capital exponents, unordered
elements, placeholders, fixed joints, geometry, full inertia tensors, rotated frames, axes along -y or x.
On 20 random states each, M, G, the bias forces C qd + G, every joint frame's position in the plane and
the tip position and Jacobian agree with the independent reader to 1e-9 (relative where large).
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre._kernels import forward_dynamics_aba_k, forward_dynamics_energy_k, forward_dynamics_k, packed
from peintre.description import load_robot, robot_file_kind, robot_from_toml, robot_to_toml
from peintre.description.mjcf import MjcfWarning, from_mjcf, read_mjcf
from peintre.description.urdf import UrdfWarning, from_urdf, read_urdf, to_urdf
from peintre.errors import ConfigError
from peintre.model import PlanarArm

ROBOTS = Path(__file__).parent / "robots"
URDFS = ["pendulum2_sw_hanging", "pendulum2_sw_rotated", "pendulum2_sw_across", "pendulum2_sw_bare", "arm3_ros_xacro",
         "arm3_onshape"]
MJCFS = ["arm3_mujoco"]
STATES = 20
TOL = 1e-9


@pytest.fixture(scope="module")
def pin():
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is not installed")
    if not hasattr(pin, "buildModelFromUrdf"):
        pytest.skip("the installed 'pinocchio' module is not Pinocchio (install the PyPI package 'pin')")
    return pin


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco", reason="MuJoCo is not installed")


def quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fn(*args, **kwargs)


def close(ours, theirs, what):
    scale = max(1.0, float(np.abs(theirs).max()))
    err = float(np.abs(np.asarray(ours) - np.asarray(theirs)).max())
    assert err <= TOL * scale, f"{what}: max |diff| = {err:.3g} (scale {scale:.3g})"
    return err


def states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield rng.uniform(-math.pi, math.pi, n), rng.normal(size=n), rng.normal(size=n)


# -- Pinocchio ---------------------------------------------------------------------------------
def pin_state(pin, model, jids, q, v):
    qp, vp = pin.neutral(model), np.zeros(model.nv)
    for k, j in enumerate(jids):
        jm = model.joints[j]
        if jm.nq == 2:  # continuous joints: (cos, sin)
            qp[jm.idx_q : jm.idx_q + 2] = [math.cos(q[k]), math.sin(q[k])]
        else:
            qp[jm.idx_q] = q[k]
        vp[jm.idx_v] = v[k]
    return qp, vp


def compare_with_pinocchio(pin, path: Path, robot, armature=None, gravity=None):
    arm = robot.arm
    model = pin.buildModelFromUrdf(str(path))
    if gravity is not None:
        model.gravity.linear[:] = gravity
    if armature is not None:
        model.armature[:] = armature
    data = model.createData()
    jids = [model.getJointId(n) for n in robot.joints]
    idx = [model.joints[j].idx_v for j in jids]
    fid = model.getFrameId(robot.tip)
    E = np.stack([robot.plane.e1, robot.plane.e2])
    worst: dict[str, float] = {}
    for q, v, a in states(arm.n, 1):
        qp, vp = pin_state(pin, model, jids, q, v)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:3][:, idx]
        pairs = {
            "M": (peintre.mass_matrix(arm, q), M[np.ix_(idx, idx)]),
            "G": (peintre.gravity_vector(arm, q), pin.computeGeneralizedGravity(model, data, qp)[idx]),
            "bias": (peintre.bias_forces(arm, q, v), pin.nonLinearEffects(model, data, qp, vp)[idx]),
            "frames": (peintre.joint_positions(arm, q)[:-1], np.array([E @ data.oMi[j].translation for j in jids])),
            "tip": (peintre.forward_kinematics(arm, q), E @ data.oMf[fid].translation),
            "J": (peintre.jacobian(arm, q), E @ J),
        }
        if model.nv == arm.n:  # the arm is the whole model: the full dynamics too
            pairs["rnea"] = (peintre.inverse_dynamics(arm.replace(viscous=0.0, coulomb=0.0), q, v, a),
                             pin.rnea(model, data, qp, vp, a))
            pairs["aba"] = (peintre.forward_dynamics(arm.replace(viscous=0.0, coulomb=0.0), q, v, a),
                            pin.aba(model, data, qp, vp, a))
        for k, (ours, theirs) in pairs.items():
            worst[k] = max(worst.get(k, 0.0), close(ours, theirs, f"{path.name} {k}"))
    return worst


@pytest.mark.parametrize("stem", URDFS)
def test_urdf_fixture_agrees_with_pinocchio(stem, pin):
    path = ROBOTS / f"{stem}.urdf"
    robot = quiet(read_urdf, path)
    assert robot.arm.source == str(path) and len(robot.joints) == robot.arm.n
    worst = compare_with_pinocchio(pin, path, robot)
    assert set(worst) >= {"M", "G", "bias", "frames", "tip", "J"}
    if stem == "pendulum2_sw_rotated":  # its two axes point opposite ways
        assert robot.arm.axis_sign.tolist() == [1.0, -1.0]


def test_rotor_inertia_agrees_with_pinocchio_armature(pin, tmp_path):
    """A general arm (base pose, offsets, CoM across, rotor inertia) exported and read by Pinocchio."""
    arm = PlanarArm.default().replace(
        offsets=[0.1, -0.2, 0.3, 0.5], com_across=[0.01, -0.02, 0.05, 0.03], rotor_inertia=[0.1, 0.01, 0.2, 0.03],
        base_position=[0.3, -0.1], base_angle=0.4, viscous=0.0,
    )
    path = tmp_path / "general.urdf"
    path.write_text(to_urdf(arm))
    robot = read_urdf(path, gravity=(0.0, -9.81, 0.0))
    assert np.allclose(robot.arm.rotor_inertia, arm.rotor_inertia, rtol=0, atol=0)
    worst = compare_with_pinocchio(pin, path, robot, armature=arm.rotor_inertia, gravity=(0.0, -9.81, 0.0))
    assert {"rnea", "aba"} <= set(worst)


def test_both_forward_dynamics_kernels_agree_on_a_general_arm():
    plain = quiet(load_robot, ROBOTS / "arm3_mujoco.xml")
    assert plain.rotor_inertia.any() and plain.com_across.any() and plain.offsets.any()
    for arm in (plain, plain.replace(axis_sign=[1.0, -1.0, -1.0])):
        P, work, a, b, tip = packed(arm), np.empty((3, 4)), np.empty(3), np.empty(3), np.empty(2)
        for q, v, tau in states(3, 2):
            forward_dynamics_k(P, q, v, tau, work, a)
            forward_dynamics_aba_k(P, q, v, tau, work, b)
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(a).max())
            M = peintre.mass_matrix(arm, q)
            rhs = tau - peintre.bias_forces(arm, q, v) - peintre.friction_torque(arm, v)
            assert np.abs(M @ b - rhs).max() <= 1e-12 * max(1.0, np.abs(rhs).max())
            T, U = forward_dynamics_energy_k(P, q, v, tau, work, a, tip)
            assert np.array_equal(a, b) and np.array_equal(tip, peintre.forward_kinematics(arm, q))
            assert abs(T - 0.5 * v @ M @ v) <= 1e-12 and abs(U - peintre.potential_energy(arm, q)) <= 1e-12


# -- MuJoCo ------------------------------------------------------------------------------------
@pytest.mark.parametrize("stem", MJCFS)
def test_mjcf_fixture_agrees_with_mujoco(stem, mujoco):
    path = ROBOTS / f"{stem}.xml"
    robot = quiet(read_mjcf, path)
    arm = robot.arm
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joints]
    qa, va = [int(m.jnt_qposadr[j]) for j in jid], [int(m.jnt_dofadr[j]) for j in jid]
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, robot.tip)
    E = np.stack([robot.plane.e1, robot.plane.e2])
    M, jp = np.zeros((m.nv, m.nv)), np.zeros((3, m.nv))
    assert np.array_equal(arm.rotor_inertia, m.dof_armature[va]) and np.array_equal(arm.viscous, m.dof_damping[va])
    for q, v, _ in states(arm.n, 3):
        d.qpos[:], d.qvel[:] = m.qpos0, 0.0
        d.qpos[qa] = q
        mujoco.mj_forward(m, d)
        close(peintre.gravity_vector(arm, q), d.qfrc_bias[va], "G")
        d.qvel[va] = v
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M) if not hasattr(d, "qM") else mujoco.mj_fullM(m, M, d.qM)
        mujoco.mj_jacSite(m, d, jp, None, sid)
        close(peintre.mass_matrix(arm, q), M[np.ix_(va, va)], "M")
        close(peintre.bias_forces(arm, q, v), d.qfrc_bias[va], "bias")
        close(peintre.joint_positions(arm, q)[:-1], d.xanchor[jid] @ E.T, "frames")
        close(peintre.forward_kinematics(arm, q), E @ d.site_xpos[sid], "tip")
        close(peintre.jacobian(arm, q), E @ jp[:, va], "J")


def test_mjcf_notes_name_what_was_left_out_and_the_tip():
    with pytest.warns(MjcfWarning) as rec:
        arm = from_mjcf(ROBOTS / "arm3_mujoco.xml")
    text = "\n".join(str(w.message) for w in rec)
    assert "took site 'tip' as the tip (also on it: 'camera_mount')" in text
    assert ("left out, not part of the arm: bodies 'target' (mocap), 'prop' (joints 'prop_free'), "
            "'cart' (joints 'rail')") in text
    assert arm.n == 3 and arm.name == "arm3"
    assert np.allclose(arm.q_max, np.radians([160, 160, 120])) and arm.coulomb.tolist() == [0.0, 0.03, 0.0]
    by_body = read_mjcf(ROBOTS / "arm3_mujoco.xml", tip="hand")  # a body's origin as the tip
    assert by_body.arm.n == 3 and by_body.tip == "hand" and by_body.arm.lengths[-1] == pytest.approx(0.01)
    with pytest.raises(ConfigError, match=r"body 'hand': \(joints 'wrist'\) hangs from the link 'fore': a branch"):
        read_mjcf(ROBOTS / "arm3_mujoco.xml", tip="fore")  # the rest of the arm would move unmodelled


def test_mjcf_refusals_name_the_joints():
    slide = "<mujoco><worldbody><body><joint name='s' type='slide'/><geom size='0.1' mass='1'/>" \
            "<site name='t' pos='0 0 1'/></body></worldbody></mujoco>"
    with pytest.raises(ConfigError, match=r"joints 's' \(slide\) on the chain to the tip: expected one hinge"):
        read_mjcf(slide, tip="t")
    tilted = "<mujoco><worldbody><body><joint name='a' axis='0 1 0'/><geom size='0.1' mass='1'/>" \
             "<body pos='0 0 -1'><joint name='b' axis='1 0 0'/><geom size='0.1' mass='1'/>" \
             "<site name='t' pos='0 0 -1'/>" \
             "</body></body></worldbody></mujoco>"
    with pytest.raises(ConfigError, match=r"joint 'b': axis \(1, 0, 0\) is not parallel to joint 'a'"):
        read_mjcf(tilted)
    with pytest.raises(ConfigError, match=r"tip='nope': no such site or body"):
        read_mjcf(slide, tip="nope")
    with pytest.raises(ConfigError, match="MuJoCo cannot compile it"):
        read_mjcf("<mujoco><worldbody><body><joint type='hinge' range='2 1' limited='true'/></body>"
                  "</worldbody></mujoco>")


# -- notes, refusals -------------------------------------------------------------------------------
def test_urdf_notes_name_each_placeholder_and_the_tip_once():
    with pytest.warns(UrdfWarning) as rec:
        arm = from_urdf(ROBOTS / "pendulum2_sw_hanging.urdf")
    text = [str(w.message) for w in rec]
    assert any("joint 'elbow': lower = upper = 0 (an exporter's placeholder) read as no limit" in t for t in text)
    assert any("joint 'elbow': effort = 0 read as no limit" in t for t in text)
    assert any("no tip= given: took link 'bob' as the tip" in t for t in text)
    assert sum("visual/collision elements ignored" in t for t in text) == 1
    assert arm.q_min.tolist() == [-math.inf, -math.inf] and arm.tau_max.tolist() == [math.inf, math.inf]
    assert arm.name == "double_pendulum" and arm.masses[-1] == pytest.approx(0.1988 + 0.05)  # the bob merged
    # axes along +y, gravity -z: the plane's e2 is +z (up), the pendulum hangs along -e2 at q = 0
    tip = peintre.forward_kinematics(arm, np.zeros(2)) - arm.base_position
    assert tip[1] < -0.4 and abs(tip[0]) < 1e-12 and arm.gravity.tolist() == [0.0, -9.81]


def test_horizontal_plane_gravity_is_reported_as_doing_no_work():
    with pytest.warns(UrdfWarning, match=r"has -9.81 m/s\^2 along the joint axes: it does no work"):
        arm = from_urdf(ROBOTS / "pendulum2_sw_across.urdf")
    assert not arm.gravity.any()
    # the elbow beside link 1 (origin y = 0.05) is a longer link turned by an offset
    assert arm.lengths[0] == pytest.approx(math.hypot(0.3, 0.05))
    assert arm.offsets[0] == pytest.approx(math.atan2(0.05, 0.3))


def test_spatial_prismatic_and_branch_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"joint 'pitch': axis \(0, 1, 0\) is not parallel to joint 'yaw'"):
        read_urdf(ROBOTS / "spatial3_refused.urdf")
    text = (ROBOTS / "arm3_ros_xacro.urdf").read_text()
    with pytest.raises(ConfigError, match=r"joint 'elbow_joint': type 'prismatic' on the chain"):
        read_urdf(text.replace('name="elbow_joint" type="revolute"', 'name="elbow_joint" type="prismatic"'))
    branch = text.replace("</robot>", '<link name="side"/><joint name="side_joint" type="continuous">'
                          '<parent link="upper_arm_link"/><child link="side"/><axis xyz="0 -1 0"/></joint></robot>')
    with pytest.raises(ConfigError, match=r"link 'upper_arm_link': branches into joints 'elbow_joint' \(revolute\)"):
        read_urdf(branch)
    # with tip= the branch is still refused: it moves mass the arm does not model
    with pytest.raises(ConfigError, match=r"joints 'side_joint' \(continuous\) are off the chain"):
        read_urdf(branch, tip="tool0")


def test_the_tip_can_be_any_fixed_link_but_not_a_moving_one():
    robot = quiet(read_urdf, ROBOTS / "arm3_ros_xacro.urdf", tip="flange")
    assert robot.arm.n == 3 and robot.tip == "flange"
    tool0 = quiet(read_urdf, ROBOTS / "arm3_ros_xacro.urdf")
    assert robot.arm.lengths[-1] == pytest.approx(tool0.arm.lengths[-1] - 0.05)
    with pytest.raises(ConfigError, match=r"joints 'wrist_joint' \(continuous\) are off the chain"):
        read_urdf(ROBOTS / "arm3_ros_xacro.urdf", tip="forearm_link")
    with pytest.raises(ConfigError, match="tip='nope': no such link"):
        read_urdf(ROBOTS / "arm3_ros_xacro.urdf", tip="nope")


# -- round trips -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", [*(f"{s}.urdf" for s in URDFS), *(f"{s}.xml" for s in MJCFS)])
def test_import_toml_urdf_import_gives_the_same_dynamics(name, tmp_path):
    arm = quiet(load_robot, ROBOTS / name)
    via_toml = robot_from_toml(robot_to_toml(arm))
    assert via_toml == arm  # bitwise
    back = from_urdf(to_urdf(via_toml))
    for q, v, tau in states(arm.n, 4):
        for f in (peintre.mass_matrix, peintre.gravity_vector, peintre.forward_kinematics, peintre.jacobian):
            assert np.abs(f(back, q) - f(arm, q)).max() <= 1e-12 * max(1.0, np.abs(f(arm, q)).max())
        b1, b2 = peintre.forward_dynamics(arm, q, v, tau), peintre.forward_dynamics(back, q, v, tau)
        assert np.abs(b1 - b2).max() <= 1e-12 * max(1.0, np.abs(b1).max())
    for key in ("lengths", "masses", "com", "com_across", "inertia", "rotor_inertia", "viscous", "coulomb"):
        assert np.abs(getattr(back, key) - getattr(arm, key)).max() <= 1e-12, key


def test_load_robot_and_the_cli_choose_the_reader_by_content(tmp_path):
    odd = tmp_path / "pendulum.txt"  # a URDF whatever its suffix
    shutil.copy(ROBOTS / "pendulum2_sw_hanging.urdf", odd)
    assert quiet(load_robot, odd).n == 2
    assert robot_file_kind(odd.read_text()) == "urdf" and robot_file_kind("# toml\nname = 'x'") == "toml"
    mj = tmp_path / "arm.model"
    shutil.copy(ROBOTS / "arm3_mujoco.xml", mj)
    assert quiet(load_robot, mj, tip="hand").n == 3
    other = tmp_path / "x.xml"
    other.write_text("<?xml version='1.0'?><sdf/>")
    with pytest.raises(ConfigError, match=r"XML with root <sdf>: expected <robot> \(URDF\) or <mujoco> \(MJCF\)"):
        load_robot(other)
    for path in (odd, mj):
        out = subprocess.run([sys.executable, "-m", "peintre", "robot", "show", str(path)], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        assert "PlanarArm(" in out.stdout and f"source={str(path)!r}" in out.stdout
        assert "note: " in out.stderr


def test_the_reference_arm_is_unchanged_by_the_general_form():
    arm = PlanarArm.default()
    assert arm.is_reference_form and from_urdf(to_urdf(arm)) == arm
    assert not quiet(load_robot, ROBOTS / "arm3_onshape.urdf").is_reference_form


# -- the general chain: identities and the symbolic derivation ----------------------------------------
def general_arm(rng, n):
    return PlanarArm.from_bars(rng.uniform(0.2, 1.0, n), rng.uniform(0.5, 3.0, n)).replace(
        offsets=rng.uniform(-2, 2, n), com_across=rng.uniform(-0.1, 0.1, n), rotor_inertia=rng.uniform(0, 0.2, n),
        base_position=rng.uniform(-1, 1, 2), base_angle=float(rng.uniform(-3, 3)), viscous=rng.uniform(0, 0.3, n),
    )


@pytest.mark.parametrize("n", [1, 2, 5])
def test_general_arm_identities(n):
    """Lagrange identities that hold for any chain: Mdot - 2C skew, energy balance, FD/ID inverse, FK/J."""
    rng = np.random.default_rng(n)
    for _ in range(5):
        arm = general_arm(rng, n).replace(axis_sign=rng.choice([-1.0, 1.0], n))
        q, v, tau = rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n)
        M, C = peintre.mass_matrix(arm, q), peintre.coriolis_matrix(arm, q, v)
        S = peintre.mass_matrix_dot(arm, q, v) - 2 * C
        assert np.abs(S + S.T).max() <= 1e-12 and np.all(np.linalg.eigvalsh(M) > 0)
        assert abs(peintre.kinetic_energy(arm, q, v) - 0.5 * v @ M @ v) <= 1e-12
        qdd = peintre.forward_dynamics(arm, q, v, tau)
        assert np.abs(peintre.inverse_dynamics(arm, q, v, qdd) - tau).max() <= 1e-11
        eps = 1e-6
        for k in range(n):
            dq = eps * np.eye(n)[k]
            dU = (peintre.potential_energy(arm, q + dq) - peintre.potential_energy(arm, q - dq)) / (2 * eps)
            assert abs(dU - peintre.gravity_vector(arm, q)[k]) <= 1e-6
            dr = (peintre.forward_kinematics(arm, q + dq) - peintre.forward_kinematics(arm, q - dq)) / (2 * eps)
            assert np.abs(dr - peintre.jacobian(arm, q)[:, k]).max() <= 1e-8
        # the numpy batch path and the compiled single-state path agree
        batch = peintre.forward_kinematics(arm, np.stack([q, q]))
        assert np.abs(batch[0] - peintre.forward_kinematics(arm, q)).max() <= 1e-14
        assert np.abs(peintre.joint_positions(arm, q)[-1] - batch[1]).max() <= 1e-14


def test_general_symbolic_derivation_matches_the_kernels():
    sp = pytest.importorskip("sympy")
    from peintre.symbolic import derive

    arm = general_arm(np.random.default_rng(7), 2)
    sd = derive(2, numeric_params=arm, general=True, disk_cache=False)
    assert sd.general and {"o_1", "d_2", "J_r1", "b_x"} <= {s.name for s in derive(2, general=True,
                                                                                      disk_cache=False).parameters}
    f = sp.lambdify([sd.q, sd.qd], [sd.M, sd.C, sd.G, sd.T, sd.U])
    for q, v, _ in states(2, 8):
        M, C, G, T, U = f(q, v)
        close(np.array(M, dtype=float), peintre.mass_matrix(arm, q), "symbolic M")
        close(np.array(C, dtype=float), peintre.coriolis_matrix(arm, q, v), "symbolic C")
        close(np.array(G, dtype=float).ravel(), peintre.gravity_vector(arm, q), "symbolic G")
        close(float(T), peintre.kinetic_energy(arm, q, v), "symbolic T")
        close(float(U), peintre.potential_energy(arm, q), "symbolic U")
    with pytest.raises(ConfigError, match=r"expected derive\(\.\.\., general=True\)"):
        derive(2, numeric_params=arm, disk_cache=False)


# -- the study on imported robots ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "name, only",
    [
        ("arm3_ros_xacro.urdf", ["ik-dls", "reg-pd-gravity", "track-computed-torque"]),
        ("pendulum2_sw_hanging.urdf", ["ik-nullspace", "free-fall", "task-space-one-layer"]),
    ],
)
def test_the_study_runs_on_an_imported_robot(name, only, tmp_path):
    """Every experiment either runs or fails with a reason (ExperimentFailed), never an IndexError."""
    import json

    out = subprocess.run(
        [sys.executable, "-m", "peintre", "study", "--robot", str(ROBOTS / name), "--no-video", "--no-figures",
         "--jobs", "1", "--out", str(tmp_path), "--only", *only],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode in (0, 1, 2), out.stderr  # 2: the preflight refused a path out of this arm's reach
    study = json.loads((tmp_path / "study.json").read_text())
    assert {e["id"] for e in study["experiments"]} == set(only)
    for e in study["experiments"]:
        assert e["error_type"] in ("", "ExperimentFailed", "Infeasible"), (e["id"], e["error_type"], e["error"])
        if not e["error_type"]:
            assert e["metrics"] and all(np.isfinite(v) for v in e["metrics"].values() if isinstance(v, float))
    assert (tmp_path / "report.html").is_file()
    if name.startswith("pendulum"):  # the 0.45 m pendulum cannot reach the study's circle: said so
        failed = {e["id"]: e["error"] for e in study["experiments"] if e["error_type"]}
        assert "beyond the reach 0.45 m" in failed["task-space-one-layer"]


# -- the general fields in the robot file, the saved results and the CLI ------------------------------------
def test_robot_file_holds_the_general_chain(tmp_path):
    text = """name = "g"
base = [0.1, -0.2]
base_angle = 0.3
[[link]]
length = 1.0
mass = 2.0
offset_deg = 90.0
com_across = 0.05
rotor_inertia = 0.01
[[link]]
length = 0.5
mass = 1.0
offset = -0.2
"""
    arm = robot_from_toml(text)
    assert arm.base_position.tolist() == [0.1, -0.2] and arm.base_angle == 0.3
    assert arm.offsets.tolist() == [math.pi / 2, -0.2] and arm.com_across.tolist() == [0.05, 0.0]
    assert arm.rotor_inertia.tolist() == [0.01, 0.0] and not arm.is_reference_form
    assert robot_from_toml(robot_to_toml(arm)) == arm
    with pytest.raises(ConfigError, match=r"base: expected 2 numbers \[x, y\] in m"):
        robot_from_toml('base = [1.0]\n[[link]]\nlength = 1.0\nmass = 1.0\n')
    with pytest.raises(ConfigError, match=r"link\[0\]\.rotor_inertia: expected a non-negative"):
        robot_from_toml('[[link]]\nlength = 1.0\nmass = 1.0\nrotor_inertia = -1.0\n')
    from peintre.io import load_result, save_result

    res = peintre.Result(t=[0.0, 1.0], q=np.zeros((2, 2)), qd=np.zeros((2, 2)), arm=arm.replace(source="x.urdf"))
    back = load_result(save_result(res, tmp_path / "r.npz")).arm
    assert back == arm and back.source == "x.urdf"


def test_cli_writes_an_imported_robot_as_a_robot_file(tmp_path):
    out = subprocess.run([sys.executable, "-m", "peintre", "robot", "toml", str(ROBOTS / "arm3_mujoco.xml"),
                          "--tip", "tip", "--out", str(tmp_path / "arm.toml")], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert load_robot(tmp_path / "arm.toml") == quiet(load_robot, ROBOTS / "arm3_mujoco.xml")
    assert "# imported from" in (tmp_path / "arm.toml").read_text()


def test_manipulability_gradient_on_a_general_arm():
    from peintre.tasks.objectives import Manipulability

    arm = general_arm(np.random.default_rng(11), 4).replace(axis_sign=[1.0, -1.0, 1.0, -1.0])
    obj, q, eps = Manipulability(), np.array([0.3, -0.8, 1.1, 0.4]), 1e-6
    assert obj.value(arm, q) == pytest.approx(-peintre.manipulability(arm, q), abs=1e-14)
    num = [(obj.value(arm, q + eps * e) - obj.value(arm, q - eps * e)) / (2 * eps) for e in np.eye(4)]
    assert np.abs(obj.gradient(arm, q) - num).max() <= 1e-8


def test_every_numeric_field_has_its_unit():
    import dataclasses

    units = {f.name: f.metadata.get("unit") for f in dataclasses.fields(PlanarArm)}
    assert all(u for k, u in units.items() if k not in ("name", "source")), units
    assert units["rotor_inertia"] == "kg m^2" and units["offsets"] == "rad" and units["base_position"] == "m"


def test_a_xacro_file_is_refused_with_the_command_that_expands_it():
    text = ('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="l" value="1"/>'
            '<link name="a"/></robot>')
    with pytest.raises(ConfigError, match=r"is a xacro file .* expand it first with `xacro"):
        read_urdf(text)


@pytest.mark.parametrize("stem", MJCFS)
def test_mjcf_fixture_agrees_with_pinocchios_mjcf_reader(stem, pin):
    """A second independent reader of the same MJCF (Pinocchio's parser, armature included)."""
    path = ROBOTS / f"{stem}.xml"
    robot = quiet(read_mjcf, path)
    model = pin.buildModelFromMJCF(str(path))
    data = model.createData()
    jids = [model.getJointId(n) for n in robot.joints]
    idx = [model.joints[j].idx_v for j in jids]
    assert np.array_equal(model.armature[idx], robot.arm.rotor_inertia)
    E = np.stack([robot.plane.e1, robot.plane.e2])
    for q, v, _ in states(robot.arm.n, 5):
        qp, vp = pin_state(pin, model, jids, q, v)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        pin.forwardKinematics(model, data, qp)
        close(peintre.mass_matrix(robot.arm, q), M[np.ix_(idx, idx)], "M")
        close(peintre.gravity_vector(robot.arm, q), pin.computeGeneralizedGravity(model, data, qp)[idx], "G")
        close(peintre.bias_forces(robot.arm, q, v), pin.nonLinearEffects(model, data, qp, vp)[idx], "bias")
        # the frames' relative positions (Pinocchio 4.1's MJCF reader drops the welded pedestal's 0.4 m offset;
        # MuJoCo itself places them, see the test above)
        frames = np.array([E @ data.oMi[j].translation for j in jids])
        ours = peintre.joint_positions(robot.arm, q)[:-1]
        close(ours - ours[0], frames - frames[0], "frames")


# -- closed-loop inverse kinematics and the task-space laws on a general arm ----------------------------------
@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_clik_tracks_a_circle_on_a_general_arm(engine):
    """Both CLIK engines must use the general chain: base pose, offsets and a joint about -z."""
    from peintre import Circle, simulate_kinematic
    from peintre.ik import solve_ik
    from peintre.redundancy import PseudoInverse
    from peintre.tasks import EndEffectorTask
    from peintre.tasks.objectives import Manipulability

    arm = quiet(load_robot, ROBOTS / "arm3_ros_xacro.urdf").replace(axis_sign=[1.0, -1.0, 1.0])
    circle = Circle(center=arm.base_position + [0.3, 0.3], radius=0.1, duration=1.0)
    q0 = solve_ik(arm, circle.evaluate(0.0)[0], np.array([0.3, 0.6, 0.4])).q
    res = simulate_kinematic(arm, [EndEffectorTask(circle, gain=20.0)], q0, resolver=PseudoInverse(),
                             objectives=[Manipulability(gain=0.1)], dt=2e-3, engine=engine)
    tip = peintre.forward_kinematics(arm, res.q)
    want = circle.evaluate(res.t)[0]
    assert np.abs(tip - want).max() <= 1e-3, np.abs(tip - want).max()
