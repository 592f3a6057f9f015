"""The compiled side has one roof: one kernel per quantity, named codes, no fall-through dispatch.

Each quantity (FK, J, Jdot qd, the damped inverse, M, forward dynamics) is checked to be the SAME
kernel object in every room that uses it (tasks, laws, loops, IK), and its results equal the public
function's to 1e-15 on a general (non-default) arm. Every compiled dispatch answers an unknown kind with
UnknownKind, by name. The Python dynamic loop drives the compiled ticks: equal results, bit for bit.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import peintre
from peintre import Circle, PlanarArm, jacobian, jacobian_dot_qd
from peintre._kernels import (
    articulated,
    clik,
    codes,
    control,
    kinds,
    linalg,
    loop,
    objectives,
    pack_arm,
    packed,
    planar_kinematics,
    plant,
    tick,
)
from peintre._kernels.codes import ControlKind, Integrator, ResolveMethod, Status, UnknownKind
from peintre.errors import PeintreError
from peintre.tasks import EndEffectorTask

RNG = np.random.default_rng(11)


@pytest.fixture(scope="module")
def arm() -> PlanarArm:
    base = PlanarArm.default()
    return base.replace(lengths=[0.7, 0.5, 0.45, 0.3], masses=[2.0, 1.5, 1.0, 0.4])


# -- one kernel per quantity ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("module", "name", "home"),
    [
        (objectives, "fk_k", planar_kinematics),
        (objectives, "jac_k", planar_kinematics),
        (control, "fk_k", planar_kinematics),
        (control, "jac_k", planar_kinematics),
        (control, "jdot_qd_k", planar_kinematics),
        (kinds, "fk_k", planar_kinematics),
        (kinds, "forward_dynamics_aba_k", articulated),
        (kinds, "forward_dynamics_energy_k", articulated),
        (loop, "tip_m", kinds),
        (plant, "fd_m", kinds),
        (tick, "fd_energy_tip_m", kinds),
        (loop, "fd_energy_tip_m", kinds),
        (clik, "pose_jac_k", objectives),
        (clik, "resolve_augmented", linalg),
    ],
)
def test_rooms_call_the_one_kernel(module, name, home) -> None:  # noqa: ANN001
    assert getattr(module, name) is getattr(home, name)


@pytest.mark.parametrize("dotted", ["peintre.ik", "peintre.tasks.end_effector"])
def test_tasks_and_ik_use_the_pose_kernel(dotted: str) -> None:
    assert importlib.import_module(dotted).fk_jac is objectives.fk_jac


def test_python_dynamic_loop_uses_the_compiled_plant() -> None:
    pyloop = importlib.import_module("peintre.simulation.python_loop")
    for name in ("tick_sense", "tick_apply", "tick_advance", "tick_finish", "tick_control"):
        assert getattr(pyloop, name) is getattr(loop, name)
    assert pyloop.fd_of is kinds.fd_of
    assert not hasattr(pyloop, "forward_dynamics_k")  # the Cholesky forward dynamics is not a second plant


def test_task_level_equals_the_public_jacobian(arm: PlanarArm) -> None:
    task = EndEffectorTask(Circle((0.5, 0.5), 0.4, 2.0), gain=3.0)
    for q in RNG.uniform(-2, 2, (10, arm.n)):
        J, _ = task.level(arm, 0.3, q)
        np.testing.assert_allclose(J, jacobian(arm, q), rtol=0, atol=1e-15)


def test_manipulability_kernel_uses_the_jacobian(arm: PlanarArm) -> None:
    P = packed(arm)
    J = np.empty((2, arm.n))
    g = np.empty(arm.n)
    for q in RNG.uniform(-2, 2, (10, arm.n)):
        w = objectives.manipulability_grad_k(P, q, J, g)
        np.testing.assert_allclose(J, jacobian(arm, q), rtol=0, atol=1e-15)
        Jq = jacobian(arm, q)
        assert w == pytest.approx(np.sqrt(np.linalg.det(Jq @ Jq.T)), rel=1e-12)
        np.testing.assert_allclose(g, -peintre.tasks.Manipulability().gradient(arm, q), rtol=1e-9, atol=1e-12)


def test_task_space_law_uses_the_kinematics_kernels(arm: PlanarArm) -> None:
    """resolve_acc_k's J and Jdot qd are those of the public functions (it writes them into scratch)."""
    P = packed(arm)
    n = arm.n
    q, qd = RNG.uniform(-1, 1, n), RNG.uniform(-1, 1, n)
    J, r, jdq, out = np.empty((2, n)), np.empty(2), np.empty(2), np.empty(n)
    control.resolve_acc_k(P, q, qd, np.zeros((1, 3, 2)), 0, 1.0, 1.0, 0.0, 0.0, J, r, jdq, out)
    np.testing.assert_allclose(J, jacobian(arm, q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(jdq, jacobian_dot_qd(arm, q, qd), rtol=0, atol=1e-15)


def test_damped_inverse_kernel_agrees_with_numpy() -> None:
    for _ in range(10):
        A = RNG.normal(size=(2, 5))
        U, s, V = linalg.svd_small(A)
        for lam in (0.0, 0.3):
            X = linalg.inverse_from_svd(U, s, V, lam, 0.0)
            np.testing.assert_allclose(X, A.T @ np.linalg.inv(A @ A.T + lam**2 * np.eye(2)), atol=1e-12)


# -- enums ------------------------------------------------------------------------------------------
def test_one_integrator_and_one_status_enum_everywhere() -> None:
    for dotted in ("peintre.simulation.closed_loop", "peintre.simulation.batch", "peintre.simulation.python_loop",
                   "peintre.simulation.clik", "peintre._kernels.loop", "peintre._kernels.clik"):
        mod = importlib.import_module(dotted)
        assert mod.Integrator is codes.Integrator
    for dotted in ("peintre.simulation.clik", "peintre.simulation.clik_forms", "peintre._kernels.loop",
                   "peintre._kernels.clik"):
        assert importlib.import_module(dotted).Status is codes.Status
    for label in ("rk4", "semi-implicit-euler", "euler"):
        assert Integrator.from_label(label).label == label
    assert issubclass(UnknownKind, PeintreError)


def test_controllers_and_resolvers_name_their_kind() -> None:
    sp = peintre.JointSpline([0.0] * 4, [0.1] * 4, 1.0)
    for ctrl in (peintre.PD([0.0] * 4), peintre.ComputedTorque(sp), peintre.PDGravity([0.0] * 4)):
        spec = ctrl.spec(PlanarArm.default(), np.linspace(0, 1, 11), np.zeros(4), np.zeros(4))
        assert isinstance(spec.kind, ControlKind)
    assert isinstance(peintre.redundancy.PseudoInverse()._method, ResolveMethod)
    assert isinstance(peintre.redundancy.TaskPriority()._method, ResolveMethod)


# -- an unknown kind raises by name in every compiled dispatch --------------------------------------
def test_control_law_refuses_an_unknown_kind() -> None:
    n = 4
    P = pack_arm(PlanarArm.default())
    z = np.zeros(n)
    v, g, J, r, jdq, *_ = control.make_scratch(n)
    with pytest.raises(UnknownKind, match="ControlKind"):
        control.control_law(99, np.zeros((3, n)), P, z, z, z, np.zeros((1, 3, 2)), np.zeros(8), z, 0, z, z, z,
                            np.zeros(n), v, g, J, r, jdq)


def test_plant_refuses_an_unknown_integrator() -> None:
    n = 4
    P = pack_arm(PlanarArm.default())
    z = np.zeros(n)
    with pytest.raises(UnknownKind, match="Integrator"):
        loop.plant_advance(P, np.zeros(n), np.zeros(n), np.zeros(n), z, z, np.ones(n), False, 1, 1e-3, 7, z,
                           *loop.make_stages(n))


def test_resolve_refuses_an_unknown_method() -> None:
    J = RNG.normal(size=(2, 4))
    with pytest.raises(UnknownKind, match="ResolveMethod"):
        linalg.resolve(J, np.ones(2), np.array([0, 2]), np.zeros(4), 9, np.zeros(1), np.zeros(1), 1e-12,
                       np.inf, 0.0, np.zeros((1, linalg.N_DIAG)))


def _clik_case(arm: PlanarArm, **change):  # noqa: ANN202
    task = EndEffectorTask(Circle((0.5, 0.5), 0.4, 0.01), gain=3.0)
    r, rd, _ = task.trajectory.evaluate(np.arange(21) * 5e-4)
    p = clik.ClikParams(packed(arm), np.array([int(codes.TaskKind.EE_POSITION)]), np.zeros(1, dtype=np.int64),
                        np.zeros(1), np.array([3.0]), np.array([0, 2]), r.reshape(1, -1, 2).copy(),
                        rd.reshape(1, -1, 2).copy(), int(ResolveMethod.AUGMENTED), np.zeros(1), np.zeros(1), 1e-12,
                        np.inf, 0.0, np.zeros(arm.n), np.zeros(arm.n), 0.0, 0.0, arm.q_min.astype(float),
                        arm.q_max.astype(float))._replace(**change)
    logs = clik.ClikLogs(np.zeros((11, arm.n)), np.zeros((11, arm.n)), np.zeros((11, 1, linalg.N_DIAG)),
                         np.zeros((11, 1)), np.zeros(1, dtype=np.int64))
    return p, logs


@pytest.mark.parametrize(
    ("change", "integ", "what"),
    [({"method": 5}, Integrator.RK4, "ResolveMethod"),
     ({"kinds": np.array([9])}, Integrator.RK4, "TaskKind"),
     ({}, Integrator.SEMI_IMPLICIT_EULER, "Integrator")],
)
def test_clik_refuses_unknown_kinds(arm: PlanarArm, change: dict, integ: Integrator, what: str) -> None:
    p, logs = _clik_case(arm, **change)
    with pytest.raises(UnknownKind, match=what):
        clik.clik_loop(p, np.full(arm.n, 0.3), 1e-3, 10, int(integ), logs)


def test_clik_loop_completes_with_a_named_status(arm: PlanarArm) -> None:
    p, logs = _clik_case(arm)
    done, status = clik.clik_loop(p, np.full(arm.n, 0.3), 1e-3, 10, int(Integrator.RK4), logs)
    assert (done, Status(status)) == (11, Status.COMPLETED)


# -- the Python dynamic loop is the compiled loop's tick with a callback ----------------------------
@pytest.mark.parametrize("integrator", ["rk4", "semi-implicit-euler", "euler"])
def test_python_callback_equals_the_compiled_loop_bitwise(arm: PlanarArm, integrator: str) -> None:
    tau = np.array([1.0, -0.5, 0.3, 0.1])
    q0 = np.array([0.2, -0.4, 0.6, 0.1])
    built_in = peintre.simulate(arm, q0, None, 0.2, controller=peintre.ConstantTorque(tau), integrator=integrator)
    python = peintre.simulate(arm, q0, None, 0.2, controller=lambda t, q, qd: tau, integrator=integrator)
    assert built_in.meta["compiled"] and not python.meta["compiled"]
    for key in ("q", "qd", "qdd", "tau", "energy", "r"):
        assert np.array_equal(python[key], built_in[key]), key


def test_compile_and_wall_time_are_apart(arm: PlanarArm) -> None:
    res = peintre.simulate(arm, np.zeros(4), None, 0.05, controller=peintre.ConstantTorque(np.zeros(4)))
    assert res.meta["compile_time_s"] >= 0.0 and res.meta["wall_time_s"] >= 0.0
    kin = peintre.simulate_kinematic(arm, EndEffectorTask(Circle((0.5, 0.5), 0.4, 0.05), gain=3.0),
                                     np.full(4, 0.3), dt=1e-3)
    assert {"compile_time_s", "wall_time_s"} <= set(kin.meta)
