"""The reference arm built in each reference library, behind one small interface.

Every builder takes a :class:`peintre.PlanarArm` and returns a :class:`Reference` (or raises
:class:`Unavailable` when the library is not installed). A reference has

* ``fk(q)`` -> (2,), ``jac(q)`` -> (2, N), ``mass(q)`` -> (N, N), ``rnea(q, qd, qdd)`` -> (N,),
  ``fd(q, qd, tau)`` -> (N,): the library's answer, converted to peintre's conventions (tip
  position in the plane, tip linear-velocity Jacobian, full symmetric M, no friction), for the
  agreement check;
* ``calls(q, qd, qdd, tau)`` -> ``{name: zero-argument callable}``: the thinnest call a user of that
  library writes to get the same number from Python, for the per-call timings;
* ``loop`` (optional): a closed-loop computed-torque simulation written in Python around the
  library, see :mod:`benchmarks.cases`.

Conventions and how each library is built:

* Pinocchio (``pin``): revolute-Z joints (``JointModelRZ``) placed at ``(l_{i-1}, 0, 0)``, link
  inertia ``pin.Inertia(m, [c, 0, 0], diag(ixx, iyy, I))`` about the CoM, a ``tip`` frame at
  ``(l_N, 0, 0)``, ``model.gravity`` = (gx, gy, 0). ``crba`` fills the upper triangle only; the
  check symmetrises it. The model built from peintre's URDF export (continuous joints, nq = 2 per
  joint: ``(cos q, sin q)``) is checked against it too (:func:`pinocchio_urdf_check`).
* MuJoCo: MJCF written from the parameters (:func:`mjcf`): nested bodies at ``(l_{i-1}, 0, 0)``,
  hinge joints about z, ``inertial`` with ``diaginertia``, a ``tip`` site, gravity ``gx gy 0``,
  armature, damping and contacts off, RK4, ``timestep`` 1 ms, ``qfrc_applied`` as the input.
* Robotics Toolbox: ``DHRobot`` of ``RevoluteDH(a=l_i)``: the DH frame of link i sits at its distal
  joint, so the CoM is at ``r = (c_i - l_i, 0, 0)``; ``gravity`` = (gx, gy, 0); the C Newton-Euler
  (``frne``) path serves ``rne``, ``inertia`` and ``accel``. Not ``ERobot`` (TESTING item 21).
* Modern Robotics: ``Slist`` (space screw axes ``(0, 0, 1, 0, -x_i, 0)``), ``Mlist`` (relative
  CoM frames, then the tip), ``Glist`` = ``diag(ixx, iyy, I, m, m, m)``, ``g`` = (gx, gy, 0). Its
  Jacobian is the space Jacobian (twists); the tip linear-velocity Jacobian is
  ``J_v - [p_tip]_x J_w``.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Unavailable",
    "Reference",
    "LIBRARIES",
    "link_inertias",
    "build",
    "build_pinocchio",
    "build_mujoco",
    "build_rtb",
    "build_mr",
    "mjcf",
    "pinocchio_urdf_check",
    "version",
]


class Unavailable(RuntimeError):
    """The library is not installed (or not usable here); the text says why."""


def version(dist: str) -> str:
    """Installed version of a distribution, or ``"-"``."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "-"


@dataclass
class Reference:
    """One library's view of the arm (see the module docstring)."""

    name: str
    version: str
    fk: Callable[[np.ndarray], np.ndarray]
    jac: Callable[[np.ndarray], np.ndarray]
    mass: Callable[[np.ndarray], np.ndarray]
    rnea: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    fd: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    calls: Callable[..., dict[str, Callable[[], object]]]
    handles: dict[str, object] = field(default_factory=dict)
    notes: str = ""


def link_inertias(arm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # noqa: ANN001
    """``(ixx, iyy, izz)`` per link about the CoM, as in peintre's URDF export.

    Only ``izz = arm.inertia`` matters for planar motion; ``ixx = m w^2 / 6`` (about the bar's axis)
    and ``iyy = I`` make a physically valid 3-D body.
    """
    ixx = arm.masses * arm.width**2 / 6.0
    return ixx, np.asarray(arm.inertia, float).copy(), np.asarray(arm.inertia, float).copy()


def _offsets(arm) -> np.ndarray:  # noqa: ANN001
    """``x_i = l_0 + ... + l_{i-1}``: position of joint i at q = 0."""
    return np.concatenate(([0.0], np.cumsum(arm.lengths)[:-1]))


# --------------------------------------------------------------------------------- Pinocchio
def _pin():  # noqa: ANN202
    try:
        import pinocchio as pin
    except ImportError as exc:
        raise Unavailable("not installed (pip install pin)") from exc
    return pin


def pinocchio_model(arm):  # noqa: ANN001, ANN201
    """A Pinocchio model of revolute-Z joints with a ``tip`` frame; returns ``(model, tip_id)``."""
    pin = _pin()
    model = pin.Model()
    model.gravity = pin.Motion(np.array([arm.gravity[0], arm.gravity[1], 0.0, 0.0, 0.0, 0.0]))
    ixx, iyy, izz = link_inertias(arm)
    parent = 0
    for i in range(arm.n):
        shift = 0.0 if i == 0 else float(arm.lengths[i - 1])
        placement = pin.SE3(np.eye(3), np.array([shift, 0.0, 0.0]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        inertia = pin.Inertia(
            float(arm.masses[i]),
            np.array([float(arm.com[i]), 0.0, 0.0]),
            np.diag([ixx[i], iyy[i], izz[i]]),
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    tip = pin.Frame(
        "tip",
        parent,
        0,
        pin.SE3(np.eye(3), np.array([float(arm.lengths[-1]), 0.0, 0.0])),
        pin.FrameType.OP_FRAME,
    )
    tip_id = model.addFrame(tip)
    return model, tip_id


def build_pinocchio(arm) -> Reference:  # noqa: ANN001
    """The arm in Pinocchio (hand-built ``JointModelRZ`` chain)."""
    pin = _pin()
    model, tip = pinocchio_model(arm)
    data = model.createData()
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def fk(q):  # noqa: ANN001, ANN202
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, tip).translation[:2].copy()

    def jac(q):  # noqa: ANN001, ANN202
        return pin.computeFrameJacobian(model, data, q, tip, world)[:2].copy()

    def mass(q):  # noqa: ANN001, ANN202
        m = pin.crba(model, data, q).copy()
        return np.triu(m) + np.triu(m, 1).T

    def calls(q, qd, qdd, tau):  # noqa: ANN001, ANN202
        def fk_call():  # noqa: ANN202
            pin.forwardKinematics(model, data, q)
            return pin.updateFramePlacement(model, data, tip).translation

        return {
            "fk": fk_call,
            "jacobian": lambda: pin.computeFrameJacobian(model, data, q, tip, world),
            "mass": lambda: pin.crba(model, data, q),
            "rnea": lambda: pin.rnea(model, data, q, qd, qdd),
            "fd": lambda: pin.aba(model, data, q, qd, tau),
        }

    return Reference(
        name="pinocchio",
        version=version("pin"),
        fk=fk,
        jac=jac,
        mass=mass,
        rnea=lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd).copy(),
        fd=lambda q, qd, tau: pin.aba(model, data, q, qd, tau).copy(),
        calls=calls,
        handles={"pin": pin, "model": model, "data": data, "tip": tip},
        notes="JointModelRZ chain; FK = forwardKinematics + updateFramePlacement; M = crba (upper triangle)",
    )


def pinocchio_urdf_check(arm, rng: np.random.Generator, samples: int = 5) -> float:  # noqa: ANN001
    """Largest difference between the URDF-built and the hand-built Pinocchio models (M, rnea, aba).

    The URDF has ``continuous`` joints (nq = 2: ``(cos q, sin q)``, nv = 1), so the configuration is
    converted; gravity is set by hand (URDF has none).
    """
    pin = _pin()
    from peintre.description.urdf import to_urdf

    urdf = pin.buildModelFromXML(to_urdf(arm))
    urdf.gravity = pin.Motion(np.array([arm.gravity[0], arm.gravity[1], 0.0, 0.0, 0.0, 0.0]))
    ud = urdf.createData()
    hand, _ = pinocchio_model(arm)
    hd = hand.createData()
    worst = 0.0
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, arm.n)
        qd, qdd, tau = (rng.normal(size=arm.n) for _ in range(3))
        if urdf.nq == 2 * arm.n:
            qu = np.empty(2 * arm.n)
            qu[0::2], qu[1::2] = np.cos(q), np.sin(q)
        else:
            qu = q
        pairs = [
            (pin.crba(urdf, ud, qu), pin.crba(hand, hd, q)),
            (pin.rnea(urdf, ud, qu, qd, qdd), pin.rnea(hand, hd, q, qd, qdd)),
            (pin.aba(urdf, ud, qu, qd, tau), pin.aba(hand, hd, q, qd, tau)),
        ]
        for a, b in pairs:
            a, b = np.triu(np.atleast_2d(a)), np.triu(np.atleast_2d(b))
            worst = max(worst, float(np.max(np.abs(a - b))))
    return worst


# ------------------------------------------------------------------------------------ MuJoCo
def mjcf(arm, *, timestep: float = 1e-3, integrator: str = "RK4", motors: bool = False) -> str:  # noqa: ANN001
    """MJCF text of the arm: hinge joints about z, no contacts, armature or damping.

    ``motors=True`` adds one unlimited ``motor`` actuator (gear 1) per joint.
    """
    ixx, iyy, izz = link_inertias(arm)
    gx, gy = (float(v) for v in arm.gravity)
    lines = [
        f'<mujoco model="{arm.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{timestep!r}" integrator="{integrator}" gravity="{gx!r} {gy!r} 0">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <worldbody>",
    ]
    indent = "    "
    for i in range(arm.n):
        shift = 0.0 if i == 0 else float(arm.lengths[i - 1])
        lines.append(f'{indent}<body name="link{i + 1}" pos="{shift!r} 0 0">')
        lines.append(
            f'{indent}  <joint name="joint{i + 1}" type="hinge" axis="0 0 1" pos="0 0 0"'
            ' armature="0" damping="0" frictionloss="0"/>'
        )
        lines.append(
            f'{indent}  <inertial pos="{float(arm.com[i])!r} 0 0" mass="{float(arm.masses[i])!r}"'
            f' diaginertia="{float(ixx[i])!r} {float(iyy[i])!r} {float(izz[i])!r}"/>'
        )
        indent += "  "
    lines.append(f'{indent}<site name="tip" pos="{float(arm.lengths[-1])!r} 0 0"/>')
    for _ in range(arm.n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines.append("  </worldbody>")
    if motors:
        lines.append("  <actuator>")
        for i in range(arm.n):
            lines.append(f'    <motor joint="joint{i + 1}" gear="1"/>')
        lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines)


def _mujoco():  # noqa: ANN202
    try:
        import mujoco
    except ImportError as exc:
        raise Unavailable("not installed (pip install mujoco)") from exc
    return mujoco


def mujoco_full_mass(mujoco, model, data):  # noqa: ANN001, ANN201
    """``fullM(dst)``: the dense M from the last ``mj_crb``, for MuJoCo >= 3.3 ``(m, d, dst)`` or older
    ``(m, dst, d.qM)`` signatures."""
    try:
        mujoco.mj_fullM(model, data, np.zeros((model.nv, model.nv)))
    except TypeError:
        return lambda dst: mujoco.mj_fullM(model, dst, data.qM)
    return lambda dst: mujoco.mj_fullM(model, data, dst)


def build_mujoco(arm) -> Reference:  # noqa: ANN001
    """The arm in MuJoCo, from :func:`mjcf`."""
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_string(mjcf(arm))
    data = mujoco.MjData(model)
    full_m = mujoco_full_mass(mujoco, model, data)
    n = arm.n
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    jacp = np.zeros((3, n))
    full = np.zeros((n, n))

    def fk(q):  # noqa: ANN001, ANN202
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        return data.site_xpos[site, :2].copy()

    def jac(q):  # noqa: ANN001, ANN202
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, None, site)
        return jacp[:2].copy()

    def mass(q):  # noqa: ANN001, ANN202
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        full_m(full)
        return full.copy()

    def rnea(q, qd, qdd):  # noqa: ANN001, ANN202
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        return data.qfrc_inverse.copy()

    def fd(q, qd, tau):  # noqa: ANN001, ANN202
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        out = data.qacc.copy()
        data.qfrc_applied[:] = 0.0
        return out

    def calls(q, qd, qdd, tau):  # noqa: ANN001, ANN202
        def fk_call():  # noqa: ANN202
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            return data.site_xpos[site]

        def jac_call():  # noqa: ANN202
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_jacSite(model, data, jacp, None, site)
            return jacp

        def mass_call():  # noqa: ANN202  (MuJoCo >= 3.3 signature: no wrapper in the timed path)
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_crb(model, data)
            mujoco.mj_fullM(model, data, full)
            return full

        if full_m.__code__.co_names.count("qM"):  # older MuJoCo

            def mass_call():  # noqa: ANN202, F811
                data.qpos[:] = q
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)
                mujoco.mj_crb(model, data)
                full_m(full)
                return full

        def rnea_call():  # noqa: ANN202
            data.qpos[:] = q
            data.qvel[:] = qd
            data.qacc[:] = qdd
            mujoco.mj_inverse(model, data)
            return data.qfrc_inverse

        def fd_call():  # noqa: ANN202
            data.qpos[:] = q
            data.qvel[:] = qd
            data.qfrc_applied[:] = tau
            mujoco.mj_forward(model, data)
            return data.qacc

        return {"fk": fk_call, "jacobian": jac_call, "mass": mass_call, "rnea": rnea_call, "fd": fd_call}

    return Reference(
        name="mujoco",
        version=version("mujoco"),
        fk=fk,
        jac=jac,
        mass=mass,
        rnea=rnea,
        fd=fd,
        calls=calls,
        handles={"mujoco": mujoco, "model": model, "data": data, "site": site, "full_m": full_m},
        notes="MJCF from parameters; FK = mj_kinematics; J = +mj_comPos+mj_jacSite; M = +mj_crb+mj_fullM; "
        "RNEA = mj_inverse; FD = mj_forward",
    )


# --------------------------------------------------------------------------- Robotics Toolbox
def _rtb():  # noqa: ANN202
    try:
        import roboticstoolbox as rtb
    except ImportError as exc:
        raise Unavailable("not installed (pip install roboticstoolbox-python)") from exc
    except Exception as exc:  # noqa: BLE001 - a broken install must not stop the other columns
        raise Unavailable(f"import failed: {type(exc).__name__}: {exc}") from exc
    return rtb


def rtb_robot(arm):  # noqa: ANN001, ANN201
    """A Robotics Toolbox ``DHRobot`` of ``RevoluteDH`` links (a = l_i, CoM at ``c_i - l_i``)."""
    rtb = _rtb()
    ixx, iyy, izz = link_inertias(arm)
    links = [
        rtb.RevoluteDH(
            a=float(arm.lengths[i]),
            alpha=0.0,
            d=0.0,
            m=float(arm.masses[i]),
            r=[float(arm.com[i] - arm.lengths[i]), 0.0, 0.0],
            I=[float(ixx[i]), float(iyy[i]), float(izz[i]), 0.0, 0.0, 0.0],
            Jm=0.0,
            B=0.0,
            Tc=[0.0, 0.0],
            G=1.0,
        )
        for i in range(arm.n)
    ]
    robot = rtb.DHRobot(links, name=arm.name, gravity=[float(arm.gravity[0]), float(arm.gravity[1]), 0.0])
    return robot


def build_rtb(arm) -> Reference:  # noqa: ANN001
    """The arm in Robotics Toolbox (``DHRobot``, C Newton-Euler)."""
    robot = rtb_robot(arm)
    return Reference(
        name="rtb",
        version=version("roboticstoolbox-python"),
        fk=lambda q: np.asarray(robot.fkine(q).t[:2], float),
        jac=lambda q: np.asarray(robot.jacob0(q)[:2], float),
        mass=lambda q: np.asarray(robot.inertia(q), float),
        rnea=lambda q, qd, qdd: np.asarray(robot.rne(q, qd, qdd), float),
        fd=lambda q, qd, tau: np.asarray(robot.accel(q, qd, tau), float).reshape(-1),
        calls=lambda q, qd, qdd, tau: {
            "fk": lambda: robot.fkine(q),
            "jacobian": lambda: robot.jacob0(q),
            "mass": lambda: robot.inertia(q),
            "rnea": lambda: robot.rne(q, qd, qdd),
            "fd": lambda: robot.accel(q, qd, tau),
        },
        handles={"robot": robot},
        notes="DHRobot (RevoluteDH, r = c - l); rne/inertia/accel on the C frne path; fkine/jacob0 Python",
    )


# ---------------------------------------------------------------------------- Modern Robotics
def mr_model(arm) -> tuple[np.ndarray, list, list, np.ndarray]:  # noqa: ANN001
    """``(M_tip, Mlist, Glist, Slist)`` of the arm for Modern Robotics (space form)."""
    ixx, iyy, izz = link_inertias(arm)
    x = _offsets(arm)
    n = arm.n

    def trans(px: float) -> np.ndarray:
        t = np.eye(4)
        t[0, 3] = px
        return t

    centres = x + arm.com
    tip = float(np.sum(arm.lengths))
    Mlist = [trans(centres[0])]
    Mlist += [trans(centres[i] - centres[i - 1]) for i in range(1, n)]
    Mlist.append(trans(tip - centres[-1]))
    Glist = [np.diag([ixx[i], iyy[i], izz[i], arm.masses[i], arm.masses[i], arm.masses[i]]) for i in range(n)]
    Slist = np.zeros((6, n))
    Slist[2] = 1.0
    Slist[4] = -x
    return trans(tip), Mlist, Glist, Slist


def build_mr(arm) -> Reference:  # noqa: ANN001
    """The arm in Modern Robotics (``modern_robotics`` core functions)."""
    try:
        import modern_robotics as mr
    except ImportError as exc:
        raise Unavailable("not installed (pip install modern-robotics)") from exc
    m_tip, mlist, glist, slist = mr_model(arm)
    g = np.array([arm.gravity[0], arm.gravity[1], 0.0])
    ftip = np.zeros(6)

    def fk(q):  # noqa: ANN001, ANN202
        return mr.FKinSpace(m_tip, slist, q)[:2, 3].copy()

    def jac(q):  # noqa: ANN001, ANN202
        js = mr.JacobianSpace(slist, q)
        p = mr.FKinSpace(m_tip, slist, q)[:3, 3]
        jv = js[3:] + np.cross(js[:3].T, p).T  # v_tip = v_s + w x p_tip
        return jv[:2]

    return Reference(
        name="modern_robotics",
        version=version("modern-robotics"),
        fk=fk,
        jac=jac,
        mass=lambda q: np.asarray(mr.MassMatrix(q, mlist, glist, slist), float),
        rnea=lambda q, qd, qdd: np.asarray(
            mr.InverseDynamics(q, qd, qdd, g, ftip, mlist, glist, slist), float
        ),
        fd=lambda q, qd, tau: np.asarray(mr.ForwardDynamics(q, qd, tau, g, ftip, mlist, glist, slist), float),
        calls=lambda q, qd, qdd, tau: {
            "fk": lambda: mr.FKinSpace(m_tip, slist, q),
            "jacobian": lambda: mr.JacobianSpace(slist, q),
            "mass": lambda: mr.MassMatrix(q, mlist, glist, slist),
            "rnea": lambda: mr.InverseDynamics(q, qd, qdd, g, ftip, mlist, glist, slist),
            "fd": lambda: mr.ForwardDynamics(q, qd, tau, g, ftip, mlist, glist, slist),
        },
        handles={"mr": mr, "Mlist": mlist, "Glist": glist, "Slist": slist, "M": m_tip, "g": g},
        notes="space-frame screws; Jacobian timed = JacobianSpace (twists; converted to the tip for "
        "the check)",
    )


#: name -> builder, in the order of the table.
LIBRARIES: dict[str, Callable[..., Reference]] = {
    "pinocchio": build_pinocchio,
    "mujoco": build_mujoco,
    "rtb": build_rtb,
    "modern_robotics": build_mr,
}


def build(arm, names: list[str] | None = None) -> tuple[dict[str, Reference], dict[str, str]]:  # noqa: ANN001
    """Build every available reference: ``(references, {name: why unavailable})``."""
    refs: dict[str, Reference] = {}
    missing: dict[str, str] = {}
    for name, builder in LIBRARIES.items():
        if names is not None and name not in names:
            continue
        try:
            refs[name] = builder(arm)
        except Unavailable as exc:
            missing[name] = str(exc)
    return refs, missing
