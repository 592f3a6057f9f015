"""URDF: structure, exact round trips, import errors, and agreement with Pinocchio and MuJoCo."""

from __future__ import annotations

import math
import re
import sys
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fd import max_abs_diff
from peintre.description import load_robot
from peintre.description.urdf import UrdfWarning, from_urdf, save_urdf, to_urdf
from peintre.errors import ArgumentTypeError, ConfigError
from peintre.kinematics import com_jacobians, forward_kinematics, jacobian, joint_positions
from peintre.model import PlanarArm

DBL_MAX = sys.float_info.max
ARM = PlanarArm.default()


def random_arm(n: int, seed: int, *, limits: bool = True) -> PlanarArm:
    """A general arm: unequal links, CoM anywhere on the link, inertia unrelated to the width."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.1, 1.0, n)
    lim = rng.uniform(0.5, 3.0, n)
    has = rng.random(n) < 0.5 if limits else np.zeros(n, bool)
    return PlanarArm(
        lengths=lengths,
        masses=rng.uniform(0.5, 3.0, n),
        com=rng.uniform(0.0, 1.0, n) * lengths,
        inertia=rng.uniform(0.005, 0.2, n),
        width=rng.uniform(0.02, 0.1, n),
        q_min=np.where(has, -lim, -np.inf),
        q_max=np.where(has, lim, np.inf),
        tau_max=np.where(rng.random(n) < 0.5, rng.uniform(5, 50, n), np.inf),
        viscous=rng.uniform(0.0, 0.3, n),
        coulomb=rng.uniform(0.0, 0.1, n),
        gravity=(0.4, -9.79),
        name=f"random-{n}r",
    )


def mass_matrix_from_com_jacobians(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    """M = sum_i m_i Jc_i^T Jc_i + I_i a_i a_i^T, a_i = (1, ..., 1, 0, ...): kinematics only."""
    Jc = com_jacobians(arm, q)
    M = np.einsum("i,iaj,iak->jk", arm.masses, Jc, Jc)
    a = np.tril(np.ones((arm.n, arm.n)))  # row i: the joints that turn link i
    return M + np.einsum("i,ij,ik->jk", arm.inertia, a, a)


def gravity_from_com_jacobians(arm: PlanarArm, q: np.ndarray) -> np.ndarray:
    """G = dV/dq = -sum_i m_i Jc_i^T g."""
    return -np.einsum("i,iaj,a->j", arm.masses, com_jacobians(arm, q), arm.gravity)


# -- structure --------------------------------------------------------------------------------
def test_structure_of_the_default_arm():
    root = ET.fromstring(to_urdf(ARM))
    assert root.tag == "robot" and root.get("name") == "peintre-4r"
    assert [el.get("name") for el in root.findall("link")] == ["base_link", "link1", "link2", "link3", "link4", "tip"]
    joints = root.findall("joint")
    assert [j.get("name") for j in joints] == ["joint1", "joint2", "joint3", "joint4", "tip_joint"]
    assert [j.get("type") for j in joints] == ["continuous"] * 4 + ["fixed"]
    for i, j in enumerate(joints[:4]):
        assert j.find("axis").get("xyz") == "0 0 1"
        assert j.find("parent").get("link") == ("base_link" if i == 0 else f"link{i}")
        x = float(j.find("origin").get("xyz").split()[0])
        assert x == (0.0 if i == 0 else ARM.lengths[i - 1])
        assert j.find("limit") is None and j.find("dynamics") is None
    assert joints[4].find("origin").get("xyz") == "0.2 0.0 0.0"


def test_inertial_and_geometry_of_a_square_bar():
    arm = random_arm(3, seed=1)
    root = ET.fromstring(to_urdf(arm))
    for i in range(3):
        link = root.find(f"link[@name='link{i + 1}']")
        inertia = link.find("inertial/inertia")
        m, w = arm.masses[i], arm.width[i]
        assert float(link.find("inertial/mass").get("value")) == m
        assert link.find("inertial/origin").get("xyz") == f"{float(arm.com[i])!r} 0.0 0.0"
        assert float(inertia.get("ixx")) == m * w**2 / 6
        assert float(inertia.get("iyy")) == float(inertia.get("izz")) == arm.inertia[i]
        assert all(float(inertia.get(k)) == 0.0 for k in ("ixy", "ixz", "iyz"))
        size = [float(v) for v in link.find("visual/geometry/box").get("size").split()]
        assert size == [arm.lengths[i], w, w]
        assert float(link.find("visual/origin").get("xyz").split()[0]) == arm.lengths[i] / 2


def test_limits_and_friction():
    arm = load_robot("planar-7r").replace(tau_max=[np.inf, 80, 50, 30, 15, 8, 4], q_min=[-np.inf] + [-2.6] * 6)
    root = ET.fromstring(to_urdf(arm))
    j1, j2 = root.find("joint[@name='joint1']"), root.find("joint[@name='joint2']")
    assert j1.get("type") == j2.get("type") == "revolute"
    lim = j1.find("limit")
    # URDF has no infinity: a missing limit is written as the largest double
    assert float(lim.get("lower")) == -DBL_MAX and float(lim.get("effort")) == DBL_MAX
    assert float(lim.get("upper")) == arm.q_max[0] and float(lim.get("velocity")) == arm.qd_max[0]
    dyn = j2.find("dynamics")
    assert float(dyn.get("damping")) == arm.viscous[1] and float(dyn.get("friction")) == arm.coulomb[1]
    assert "inf" not in to_urdf(arm)
    cont = ET.fromstring(to_urdf(PlanarArm.from_bars([1.0], [1.0], tau_max=3.0)))
    j = cont.find("joint[@name='joint1']")
    assert j.get("type") == "continuous" and j.find("limit").attrib == {"effort": "3.0", "velocity": repr(DBL_MAX)}


def test_mujoco_option_adds_the_compiler_element():
    root = ET.fromstring(to_urdf(ARM, mujoco=True))
    comp = root.find("mujoco/compiler")
    assert comp.get("discardvisual") == "false" and comp.get("fusestatic") == "false"
    assert from_urdf(to_urdf(ARM, mujoco=True)) == ARM


def test_to_urdf_refuses_a_non_arm():
    with pytest.raises(ArgumentTypeError, match="expected a PlanarArm"):
        to_urdf("arm")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"name: holds the character '\\x01', which XML 1.0 cannot represent"):
        to_urdf(ARM.replace(name="a\x01b"))
    odd = ARM.replace(name='tab\tnewline\n "quoted" <&> é')
    assert from_urdf(to_urdf(odd)) == odd  # escaped, and read back intact


# -- round trips ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "arm",
    [
        ARM,
        load_robot("planar-7r"),
        random_arm(6, seed=2),
        PlanarArm.from_bars([0.7], [2.0], name="one"),
        PlanarArm.from_bars(np.full(50, 0.04), np.full(50, 0.1), name="fifty"),
        PlanarArm.from_bars([1.0, 0.5], [0.0, 1.0], q_min=[-1.0, 0.0], q_max=[np.inf, 0.0], qd_max=[2.0, np.inf]),
    ],
    ids=["default", "planar-7r", "random-6", "N=1", "N=50", "edge-limits"],
)
def test_round_trip_is_bitwise(arm, tmp_path):
    assert from_urdf(to_urdf(arm), gravity=arm.gravity) == arm
    path = save_urdf(arm, tmp_path / "a" / "arm.urdf")
    assert from_urdf(path, gravity=arm.gravity) == arm
    assert from_urdf(str(path), gravity=arm.gravity) == arm
    assert [p.name for p in path.parent.iterdir()] == ["arm.urdf"]


def test_gravity_and_name_keywords():
    arm = from_urdf(to_urdf(ARM), gravity=(0.0, 0.0), name="flat")
    assert arm.gravity.tolist() == [0.0, 0.0] and arm.name == "flat"
    assert from_urdf(to_urdf(ARM)).gravity.tolist() == [0.0, -9.81]
    assert from_urdf(to_urdf(ARM), gravity=(0.0, -9.81, 0.0)).gravity.tolist() == [0.0, -9.81]  # base frame
    with pytest.raises(ConfigError, match="gravity"):
        from_urdf(to_urdf(ARM), gravity=(0.0, -9.81, 0.0, 1.0))


finite = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def arms(draw):
    n = draw(st.integers(1, 8))
    per = lambda s: draw(st.lists(s, min_size=n, max_size=n))  # noqa: E731
    lengths = per(finite(1e-3, 3.0))
    masses = per(finite(0.0, 20.0))
    widths = per(finite(1e-3, 0.3))
    consistent = draw(st.booleans())  # width-consistent inertia (from_bars) or an arbitrary one
    inertia = (
        np.maximum(np.array(masses) * (np.array(lengths) ** 2 + np.array(widths) ** 2) / 12, 1e-12)
        if consistent
        else per(finite(1e-9, 5.0))
    )
    return PlanarArm(
        lengths=lengths,
        masses=masses,
        com=[draw(finite(-0.5, 1.5)) * l for l in lengths],
        inertia=inertia,
        width=widths,
        q_min=per(st.one_of(st.just(-math.inf), finite(-10.0, 0.0))),
        q_max=per(st.one_of(st.just(math.inf), finite(0.0, 10.0))),
        qd_max=per(st.one_of(st.just(math.inf), finite(1e-6, 1e3))),
        tau_max=per(st.one_of(st.just(math.inf), finite(1e-6, 1e4))),
        viscous=per(finite(0.0, 5.0)),
        coulomb=per(finite(0.0, 5.0)),
        gravity=(draw(finite(-20.0, 20.0)), draw(finite(-20.0, 20.0))),
        name=draw(st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=10)),
    )


@settings(max_examples=80, deadline=None)
@given(arms())
def test_property_urdf_round_trip(arm):
    if re.search("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]", arm.name):
        with pytest.raises(ConfigError, match="name: holds the character .* which XML 1.0 cannot represent"):
            to_urdf(arm)
        return
    if not np.any(arm.masses > 0):  # no robot file of a massless arm: refused on the way out, by name
        with pytest.raises(ConfigError, match="masses: every link has zero mass: expected at least one positive"):
            to_urdf(arm)
        return
    back = from_urdf(to_urdf(arm), gravity=arm.gravity)
    # exact, not just close: every float is written with repr
    assert back == arm


# -- import: what is accepted ------------------------------------------------------------------
def test_import_of_a_hand_written_urdf():
    text = """<?xml version="1.0"?>
    <robot name="hand">
      <link name="world"/>
      <joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>
      <link name="base"><inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
        </inertial></link>
      <joint name="shoulder" type="revolute">
        <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
        <limit lower="-1.5" upper="1.5" effort="0" velocity="2"/>
      </joint>
      <link name="upper"><inertial><origin xyz="0.3 0 0"/><mass value="2"/>
        <inertia ixx="0" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial></link>
      <joint name="elbow" type="continuous">
        <parent link="upper"/><child link="fore"/><origin xyz="0.6 0 0" rpy="0 0 0"/><axis xyz="0 0 1.0"/>
        <dynamics damping="0.5"/>
      </joint>
      <link name="fore"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
        <inertia ixx="0" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
        <visual><geometry><box size="0.4 0.03 0.03"/></geometry></visual></link>
    </robot>"""
    with pytest.warns(UrdfWarning, match="joint 'shoulder': effort = 0 read as no limit"):
        arm = from_urdf(text)
    assert arm.name == "hand" and arm.n == 2
    assert arm.lengths.tolist() == [0.6, 0.4]  # the last one from the visual box (no tip joint)
    assert arm.masses.tolist() == [2.0, 1.0] and arm.com.tolist() == [0.3, 0.2]
    assert arm.inertia.tolist() == [0.06, 0.02] and arm.width.tolist() == [0.05, 0.03]
    assert arm.q_min.tolist() == [-1.5, -np.inf] and arm.q_max.tolist() == [1.5, np.inf]
    assert arm.tau_max.tolist() == [np.inf, np.inf] and arm.qd_max.tolist() == [2.0, np.inf]
    assert arm.viscous.tolist() == [0.0, 0.5] and arm.coulomb.tolist() == [0.0, 0.0]


# -- import: what is refused -------------------------------------------------------------------
def edited(fn, arm: PlanarArm = ARM) -> str:
    root = ET.fromstring(to_urdf(arm))
    fn(root)
    return ET.tostring(root, encoding="unicode")


def joint(root, name="joint2"):
    return root.find(f"joint[@name='{name}']")


def link(root, name="link2"):
    return root.find(f"link[@name='{name}']")


def set_attr(path, attr, value, which=joint):
    def fn(root):
        which(root).find(path).set(attr, value)

    return fn


def remove(path, which=link):
    def fn(root):
        parent = which(root)
        if "/" in path:
            parent = parent.find(path.rsplit("/", 1)[0])
        parent.remove(parent.find(path.rsplit("/", 1)[-1]))

    return fn


def set_type(kind):
    return lambda root: joint(root).set("type", kind)


def add_branch(root):
    j = ET.SubElement(root, "joint", name="extra", type="continuous")
    ET.SubElement(j, "parent", link="link2")
    ET.SubElement(j, "child", link="base_link_2")
    ET.SubElement(root, "link", name="base_link_2")


def massive_tip(root):
    inertial = ET.SubElement(link(root, "tip"), "inertial")
    ET.SubElement(inertial, "mass", value="0.5")


def fixed_in_the_middle(root):
    joint(root, "joint3").set("type", "fixed")


def no_tip(root):
    root.remove(joint(root, "tip_joint"))
    root.remove(link(root, "tip"))
    lk = link(root, "link4")
    lk.remove(lk.find("visual"))


def orphan(root):
    ET.SubElement(root, "link", name="floating_thing")


@pytest.mark.parametrize(
    "edit, key, words",
    [
        (set_attr("axis", "xyz", "1 0 0"), "joint 'joint2'", "axis (1, 0, 0) is not parallel to joint 'joint1'"),
        (remove("axis", which=joint), "joint 'joint2'", "axis (1, 0, 0)"),  # URDF default axis is x
        (set_attr("axis", "xyz", "0 0"), "joint 'joint2'", "expected 3 finite numbers"),
        (set_attr("axis", "xyz", "0 0 0"), "joint 'joint2'", "axis 0 0 0: expected a direction"),
        (set_attr("origin", "xyz", "0 0 0.3"), "joint 'joint1'", "are at the same point of the plane"),
        (set_type("prismatic"), "joint 'joint2'", "type 'prismatic' on the chain"),
        (set_type("floating"), "joint 'joint2'", "type 'floating' on the chain"),
        (set_type("screw"), "joint 'joint2'", "type 'screw': expected one of revolute, continuous"),
        (set_type("revolute"), "joint 'joint2'", "a revolute joint needs a <limit>"),
        (set_attr("inertial/inertia", "izz", "abc", which=link), "link 'link2'", "izz='abc'>: expected a number"),
        (set_attr("inertial/mass", "value", "-1", which=link), "link 'link2'", "mass: expected a non-negative"),
        (set_attr("inertial/mass", "value", "nan", which=link), "link 'link2'", "expected a number, got nan"),
        (add_branch, "link 'link2'", "branches into joints 'joint3' (continuous), 'extra' (continuous)"),
        (orphan, None, "expected one root link (a tree), found 2: base_link, floating_thing"),
    ],
    ids=lambda v: v if isinstance(v, str) and len(v) < 20 else None,
)
def test_import_refusals_name_the_joint_or_link(edit, key, words):
    text = edited(edit)
    with pytest.raises(ConfigError) as exc:
        from_urdf(text)
    e = exc.value
    assert e.source == "<urdf string>" and e.key == key
    assert words in str(e), str(e)


def test_a_last_link_that_nothing_is_fixed_to_has_its_tip_at_its_joint():
    """Dynamics need no tip: the last link has length 0, said in a note; its mass and CoM are kept."""
    with pytest.warns(UrdfWarning, match=r"link 'link4' is the last link and nothing is fixed to it: the tip is taken "
                                         r"at its joint 'joint4'"):
        arm = from_urdf(edited(no_tip))
    assert arm.lengths[-1] == 0.0 and arm.lengths[:-1].tolist() == ARM.lengths[:-1].tolist()
    assert np.allclose(forward_kinematics(arm, np.zeros(4)), [ARM.lengths[:-1].sum(), 0.0])


def test_what_the_old_importer_refused_is_now_a_general_chain():
    """Offsets across and along the axis, rotated origins, fixed joints in the middle, a massive tip."""
    # joint 2 beside link 1 and above the plane: link 1 becomes hypot(0.8, 0.1) long, turned by the offset
    arm = from_urdf(edited(set_attr("origin", "xyz", "0.8 0.1 0.2")))
    assert arm.lengths[0] == pytest.approx(math.hypot(0.8, 0.1), abs=1e-15)
    assert arm.offsets[0] == pytest.approx(math.atan2(0.1, 0.8)) and arm.offsets[1] == pytest.approx(-arm.offsets[0])
    ref = ARM.replace(base_position=[0.0, 0.0])
    q = np.array([0.3, -0.2, 0.5, 0.1])
    moved = joint_positions(arm, q)
    assert np.allclose(moved[1], joint_positions(ref, q)[1] + rot(q[0]) @ [0.0, 0.1])
    turned = from_urdf(edited(set_attr("origin", "rpy", "0 0 0.5")))
    assert turned.offsets[1] == pytest.approx(0.5) and turned.lengths.tolist() == ARM.lengths.tolist()
    merged = from_urdf(edited(fixed_in_the_middle))
    assert merged.n == 3 and merged.lengths[1] == pytest.approx(ARM.lengths[1] + ARM.lengths[2])
    assert merged.masses[1] == ARM.masses[1] + ARM.masses[2]
    with pytest.warns(UrdfWarning, match="link 'link2' has no inertia about the joint axis: 1e-12 kg m"):
        massless = from_urdf(edited(remove("inertial")))
    assert massless.masses[1] == 0.0 and massless.inertia[1] == 1e-12
    flipped = from_urdf(edited(set_attr("axis", "xyz", "0 0 -1")))  # joint 2 about -z: q2 turns link 2 back
    assert flipped.axis_sign.tolist() == [1.0, -1.0, 1.0, 1.0]
    assert np.allclose(joint_positions(flipped, q), joint_positions(ARM, q * [1, -1, 1, 1]), atol=1e-15)
    heavy = from_urdf(edited(massive_tip))
    assert heavy.masses[-1] == ARM.masses[-1] + 0.5


def rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def test_refusals_for_revolute_limits():
    def revolute(lower, upper, effort="1"):
        def fn(root):
            j = joint(root)
            j.set("type", "revolute")
            ET.SubElement(j, "limit", lower=lower, upper=upper, effort=effort, velocity="1")

        return edited(fn)

    with pytest.raises(ConfigError, match=r"joint 'joint2': lower = 1.0 > upper = -1.0: expected lower <= upper"):
        from_urdf(revolute("1", "-1"))
    with pytest.raises(ConfigError, match=r"joint 'joint2': effort = -1.0: expected a positive limit"):
        from_urdf(revolute("-1", "1", effort="-1"))
    with pytest.raises(ConfigError, match=r"<limit effort='x'>: expected a number"):
        from_urdf(revolute("-1", "1", effort="x"))
    # URDF: lower and upper default to 0
    arm = from_urdf(edited(lambda r: (joint(r).set("type", "revolute"), ET.SubElement(joint(r), "limit", effort="1"))))
    assert arm.q_min[1] == 0.0 == arm.q_max[1]


def test_refusals_for_the_document():
    with pytest.raises(ConfigError, match=r"^<urdf string>: malformed XML at line 3, column 2: mismatched tag"):
        from_urdf("<robot>\n<link name='a'>\n</robot>")
    with pytest.raises(ConfigError, match="expected a <robot> root element, got <sdf>"):
        from_urdf("<sdf/>")
    with pytest.raises(ConfigError, match="no revolute or continuous joint"):
        from_urdf("<robot name='r'><link name='a'/></robot>")
    with pytest.raises(ConfigError, match="link 'a' is defined twice"):
        from_urdf("<robot name='r'><link name='a'/><link name='a'/></robot>")
    with pytest.raises(ConfigError, match="joint 'j': expected <parent link=...> and <child link=...>"):
        from_urdf("<robot><link name='a'/><joint name='j' type='fixed'><parent link='a'/></joint></robot>")


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(ConfigError, match="no such URDF file") as exc:
        from_urdf(missing)
    assert exc.value.source == str(missing) and str(exc.value).startswith(str(missing))
    with pytest.raises(ConfigError, match="is a directory"):
        from_urdf(tmp_path)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link></robot>")
    with pytest.raises(ConfigError, match=r"bad\.urdf: malformed XML at line 1"):
        from_urdf(bad)
    bad.write_bytes(b"<robot name='\xff'/>")
    with pytest.raises(ConfigError, match="not UTF-8"):
        from_urdf(bad)


# -- Pinocchio ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pin():
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is not installed")
    if not hasattr(pin, "buildModelFromXML"):
        pytest.skip("the installed 'pinocchio' module is not Pinocchio (install the PyPI package 'pin')")
    return pin


def pin_configuration(model, q: np.ndarray) -> np.ndarray:
    """peintre q -> Pinocchio q: a continuous joint (RUBZ) has nq = 2 and holds (cos q, sin q)."""
    qp = np.zeros(model.nq)
    for i, qi in enumerate(q):
        jm = model.joints[model.getJointId(f"joint{i + 1}")]
        if jm.nq == 2:
            qp[jm.idx_q : jm.idx_q + 2] = math.cos(qi), math.sin(qi)
        else:
            qp[jm.idx_q] = qi
        assert jm.idx_v == i and jm.nv == 1
    return qp


PIN_ARMS = [ARM, random_arm(6, seed=3), load_robot("planar-7r")]


@pytest.mark.parametrize("arm", PIN_ARMS, ids=["default", "random-6", "planar-7r"])
def test_pinocchio_fk_and_jacobian(pin, arm):
    model = pin.buildModelFromXML(to_urdf(arm))
    model.gravity.linear = np.array([arm.gravity[0], arm.gravity[1], 0.0])
    data = model.createData()
    assert model.nv == arm.n
    assert model.nq == arm.n + int(np.sum(~np.isfinite(arm.q_min) & ~np.isfinite(arm.q_max)))
    tip = model.getFrameId("tip")
    rng = np.random.default_rng(4)
    worst_p = worst_j = 0.0
    for q in rng.uniform(-math.pi, math.pi, (50, arm.n)):
        qp = pin_configuration(model, q)
        pin.framesForwardKinematics(model, data, qp)
        p = data.oMf[tip].translation
        worst_p = max(worst_p, max_abs_diff(p[:2], forward_kinematics(arm, q)), abs(p[2]))
        R = data.oMf[tip].rotation
        assert abs(math.atan2(R[1, 0], R[0, 0]) - math.remainder(q.sum(), 2 * math.pi)) <= 1e-10
        J6 = pin.computeFrameJacobian(model, data, qp, tip, pin.LOCAL_WORLD_ALIGNED)
        worst_j = max(worst_j, max_abs_diff(J6[[0, 1, 5]], jacobian(arm, q, orientation=True)))
        for i in range(arm.n):  # the joint frames sit at the joint positions
            pj = data.oMi[model.getJointId(f"joint{i + 1}")].translation
            assert max_abs_diff(pj[:2], joint_positions(arm, q)[i]) <= 1e-10
    assert worst_p <= 1e-10 and worst_j <= 1e-10


@pytest.mark.parametrize("arm", PIN_ARMS, ids=["default", "random-6", "planar-7r"])
def test_pinocchio_inertial_data(pin, arm):
    """crba and the gravity torque equal sums over com_jacobians: the URDF inertials are right."""
    model = pin.buildModelFromXML(to_urdf(arm))
    model.gravity.linear = np.array([arm.gravity[0], arm.gravity[1], 0.0])
    data = model.createData()
    rng = np.random.default_rng(5)
    for q in rng.uniform(-math.pi, math.pi, (20, arm.n)):
        qp = pin_configuration(model, q)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        M_ref = mass_matrix_from_com_jacobians(arm, q)
        assert max_abs_diff(M, M_ref) <= 1e-12 * np.abs(M_ref).max()
        G = pin.computeGeneralizedGravity(model, data, qp)
        assert max_abs_diff(G, gravity_from_com_jacobians(arm, q)) <= 1e-12 * max(1.0, np.abs(G).max())


def test_pinocchio_reads_the_limits_and_friction(pin):
    arm = load_robot("planar-7r").replace(tau_max=[np.inf, 80, 50, 30, 15, 8, 4])
    model = pin.buildModelFromXML(to_urdf(arm))
    assert np.array_equal(model.lowerPositionLimit, arm.q_min)
    assert np.array_equal(model.upperPositionLimit, arm.q_max)
    assert np.array_equal(model.velocityLimit, arm.qd_max)
    assert np.array_equal(model.effortLimit, np.where(np.isinf(arm.tau_max), DBL_MAX, arm.tau_max))
    assert np.array_equal(model.damping, arm.viscous) and np.array_equal(model.friction, arm.coulomb)


# -- MuJoCo ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco", reason="MuJoCo is not installed")


def mujoco_model(mujoco, arm: PlanarArm, *, tag: bool = True):
    model = mujoco.MjModel.from_xml_string(to_urdf(arm, mujoco=tag))
    model.opt.gravity[:] = (arm.gravity[0], arm.gravity[1], 0.0)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


@pytest.mark.parametrize(
    "arm", [ARM, random_arm(6, seed=6), load_robot("planar-7r")], ids=["default", "random-6", "7r"]
)
def test_mujoco_body_positions_mass_matrix_and_gravity(mujoco, arm):
    model = mujoco_model(mujoco, arm)
    data = mujoco.MjData(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    assert names == ["world", "base_link", *(f"link{i + 1}" for i in range(arm.n)), "tip"]
    assert model.nq == model.nv == arm.n
    assert np.array_equal(model.dof_damping, arm.viscous) and np.array_equal(model.dof_frictionloss, arm.coulomb)
    assert np.all(model.dof_armature == 0)
    limited = np.isfinite(arm.q_min) | np.isfinite(arm.q_max)
    assert np.array_equal(model.jnt_limited.astype(bool), limited)
    rng = np.random.default_rng(7)
    M = np.zeros((arm.n, arm.n))
    for q in rng.uniform(-math.pi, math.pi, (20, arm.n)):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        pts = joint_positions(arm, q)
        assert max_abs_diff(data.xpos[2:, :2], pts) <= 1e-12
        assert max_abs_diff(data.xpos[:, 2], 0.0) <= 1e-12
        if hasattr(data, "qM"):  # MuJoCo 3
            mujoco.mj_fullM(model, M, data.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(model, data, M)
        M_ref = mass_matrix_from_com_jacobians(arm, q)
        assert max_abs_diff(M, M_ref) <= 1e-12 * np.abs(M_ref).max()
        G_ref = gravity_from_com_jacobians(arm, q)
        assert max_abs_diff(data.qfrc_bias, G_ref) <= 1e-12 * max(1.0, np.abs(G_ref).max())


def test_mujoco_without_the_compiler_tag_fuses_the_static_bodies(mujoco):
    model = mujoco_model(mujoco, ARM, tag=False)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    assert names == ["world", "link1", "link2", "link3", "link4"]  # base_link and tip fused away
    data = mujoco.MjData(model)
    q = np.array([0.3, -0.5, 1.0, 0.2])
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    assert max_abs_diff(data.xpos[1:, :2], joint_positions(ARM, q)[:-1]) <= 1e-12


def test_no_warnings_on_the_round_trip():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert from_urdf(to_urdf(load_robot("planar-7r"))) == load_robot("planar-7r")
