"""The benchmark cases: the closed-loop task, the Python loops around each reference library, and the
agreement checks that must pass before anything is timed.

Closed loop (issue 7, row 1): computed torque ``tau = M(q) v + C(q, qd) qd + G(q)`` with
``v = qdd_d + Kd (qd_d - qd) + Kp (q_d - q)``, tracking a quintic from 0 to (pi/3, -pi/4, pi/4, pi/2) in
5 s, from rest at 0; RK4 with dt = 1 ms and the torque held over each step (zero-order hold, the
control period equals the step). The reference is sampled at the ticks once, before the loop, for
every library alike (peintre does the same inside ``simulate``).

Each reference loop is what a user of that library would write in Python:

* Pinocchio: ``tau = pin.rnea(q, qd, v)`` (= M v + C qd + G in one call), then four ``pin.aba``.
* MuJoCo: ``tau = M v + qfrc_bias`` from ``mj_inverse`` (``qacc = v``) into ``qfrc_applied``, then
  ``mj_step`` with the model's RK4 integrator (see :func:`mujoco_loop`).
* Robotics Toolbox: ``tau = robot.rne(q, qd, v)``, then four ``robot.accel`` (C Newton-Euler inside).
  (``robot.fdyn`` integrates with scipy's adaptive ``RK45`` and calls the torque function at every
  stage, so it is not the same computation; the explicit RK4 loop is.)
* Modern Robotics has no fast path at all (pure numpy, ~1 ms per forward dynamics): it is checked and
  timed per call only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Q_GOAL",
    "LoopSpec",
    "agreement",
    "AgreementError",
    "LOOPS",
    "pinocchio_loop",
    "mujoco_loop",
    "rtb_loop",
    "rk4_loop",
    "random_states",
    "mujoco_rollout",
]

Q_GOAL = (math.pi / 3, -math.pi / 4, math.pi / 4, math.pi / 2)
TOL = 1e-9


class AgreementError(AssertionError):
    """A reference library disagrees with peintre beyond the tolerance: it is not timed."""


@dataclass(frozen=True)
class LoopSpec:
    """The closed-loop task (see the module docstring)."""

    q_goal: tuple[float, ...] = Q_GOAL
    duration: float = 5.0
    dt: float = 1e-3
    kp: float = 100.0
    kd: float = 20.0

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.dt))

    @property
    def n(self) -> int:
        return len(self.q_goal)

    def q0(self) -> np.ndarray:
        return np.zeros(self.n)

    def spline(self):  # noqa: ANN201
        from peintre import JointSpline

        return JointSpline(np.zeros(self.n), np.asarray(self.q_goal, float), self.duration, "quintic")

    def reference(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_d, qd_d, qdd_d)`` at the ticks ``t_k = k dt``, k = 0..steps, each ``(steps + 1, N)``."""
        t = np.arange(self.steps + 1) * self.dt
        q, qd, qdd = self.spline().evaluate(t)
        return np.ascontiguousarray(q), np.ascontiguousarray(qd), np.ascontiguousarray(qdd)


# --------------------------------------------------------------------------------- agreement
def random_states(n: int, samples: int, seed: int = 7) -> list[tuple[np.ndarray, ...]]:
    """``samples`` random ``(q, qd, qdd, tau)`` in ``[-pi, pi]`` and N(0, 1)."""
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n), rng.normal(size=n) * 5.0)
        for _ in range(samples)
    ]


def peintre_truth(arm):  # noqa: ANN001, ANN201
    """peintre's public functions for the quantities checked: ``{name: f}``."""
    from benchmarks.peintre_side import public

    fk, jac, mass = public("forward_kinematics"), public("jacobian"), public("mass_matrix")
    inverse, forward = public("inverse_dynamics"), public("forward_dynamics")
    return {
        "fk": lambda q: fk(arm, q),
        "jacobian": lambda q: jac(arm, q),
        "mass": lambda q: mass(arm, q),
        "rnea": lambda q, qd, qdd: inverse(arm, q, qd, qdd),
        "fd": lambda q, qd, tau: forward(arm, q, qd, tau),
    }


def agreement(arm, ref, *, samples: int = 20, tol: float = TOL, raise_: bool = True) -> dict[str, float]:  # noqa: ANN001
    """Largest absolute difference of ``ref`` from peintre over random states, per quantity.

    FK (m), Jacobian (m), M (kg m^2), RNEA (N m) use an absolute tolerance ``tol``; forward dynamics
    (rad/s^2) is compared relative to ``max(1, |qdd|)`` (accelerations reach 1e2 here).
    Raises :class:`AgreementError` when any exceeds ``tol`` (unless ``raise_`` is false).
    """
    truth = peintre_truth(arm)
    worst = dict.fromkeys(("fk", "jacobian", "mass", "rnea", "fd"), 0.0)
    for q, qd, qdd, tau in random_states(arm.n, samples):
        pairs = {
            "fk": (ref.fk(q), truth["fk"](q)),
            "jacobian": (ref.jac(q), truth["jacobian"](q)),
            "mass": (ref.mass(q), truth["mass"](q)),
            "rnea": (ref.rnea(q, qd, qdd), truth["rnea"](q, qd, qdd)),
        }
        for key, (a, b) in pairs.items():
            worst[key] = max(worst[key], float(np.max(np.abs(np.asarray(a) - np.asarray(b)))))
        a, b = ref.fd(q, qd, tau), truth["fd"](q, qd, tau)
        worst["fd"] = max(worst["fd"], float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))))
    bad = {k: v for k, v in worst.items() if not v <= tol}
    if bad and raise_:
        raise AgreementError(f"{ref.name} disagrees with peintre beyond {tol:g}: {bad}")
    return worst


# ----------------------------------------------------------------------------------- loops
def rk4_loop(accel, inverse, spec: LoopSpec, qr, qdr, qddr):  # noqa: ANN001, ANN201
    """A generic computed-torque + ZOH RK4 loop in Python around ``accel(q, qd, tau)`` and
    ``inverse(q, qd, v)``; returns ``(Q, QD, TAU)`` with ``steps + 1`` rows (TAU's last row repeats)."""
    n, steps, h = spec.n, spec.steps, spec.dt
    kp, kd = spec.kp, spec.kd
    Q = np.empty((steps + 1, n))
    QD = np.empty((steps + 1, n))
    TAU = np.empty((steps + 1, n))
    q = spec.q0()
    qd = np.zeros(n)
    Q[0], QD[0] = q, qd
    h2 = 0.5 * h
    h6 = h / 6.0
    for k in range(steps):
        v = qddr[k] + kd * (qdr[k] - qd) + kp * (qr[k] - q)
        tau = np.array(inverse(q, qd, v))
        a1 = np.array(accel(q, qd, tau))
        v2 = qd + h2 * a1
        a2 = np.array(accel(q + h2 * qd, v2, tau))
        v3 = qd + h2 * a2
        a3 = np.array(accel(q + h2 * v2, v3, tau))
        v4 = qd + h * a3
        a4 = np.array(accel(q + h * v3, v4, tau))
        q = q + h6 * (qd + 2.0 * v2 + 2.0 * v3 + v4)
        qd = qd + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        Q[k + 1], QD[k + 1], TAU[k] = q, qd, tau
    TAU[steps] = TAU[steps - 1]
    return Q, QD, TAU


def pinocchio_loop(ref, spec: LoopSpec, qr, qdr, qddr):  # noqa: ANN001, ANN201
    """The closed loop around ``pin.rnea`` and ``pin.aba``."""
    pin, model, data = ref.handles["pin"], ref.handles["model"], ref.handles["data"]
    aba, rnea = pin.aba, pin.rnea
    return rk4_loop(
        lambda q, qd, tau: aba(model, data, q, qd, tau),
        lambda q, qd, v: rnea(model, data, q, qd, v),
        spec,
        qr,
        qdr,
        qddr,
    )


def rtb_loop(ref, spec: LoopSpec, qr, qdr, qddr):  # noqa: ANN001, ANN201
    """The closed loop around ``robot.rne`` and ``robot.accel``."""
    robot = ref.handles["robot"]
    return rk4_loop(lambda q, qd, tau: robot.accel(q, qd, tau).reshape(-1), robot.rne, spec, qr, qdr, qddr)


def mujoco_loop(ref, spec: LoopSpec, qr, qdr, qddr):  # noqa: ANN001, ANN201
    """The closed loop around ``mj_step`` (RK4, torque in ``qfrc_applied``); the computed torque
    ``M v + bias`` comes from ``mj_inverse`` with ``qacc = v`` at each control tick.

    (``mj_fwdPosition`` + ``mj_fwdVelocity`` + ``mj_fullM`` + ``M @ v + qfrc_bias`` gives the same torque
    to 1e-15 but takes about twice as long from Python; the benchmark gives MuJoCo its faster form.)
    """
    mujoco, model, data = ref.handles["mujoco"], ref.handles["model"], ref.handles["data"]
    n, steps = spec.n, spec.steps
    kp, kd = spec.kp, spec.kd
    model.opt.timestep = spec.dt
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    mujoco.mj_resetData(model, data)
    data.qpos[:] = spec.q0()
    data.qvel[:] = 0.0
    Q = np.empty((steps + 1, n))
    QD = np.empty((steps + 1, n))
    TAU = np.empty((steps + 1, n))
    Q[0], QD[0] = data.qpos, data.qvel
    inverse, step = mujoco.mj_inverse, mujoco.mj_step
    qpos, qvel, qacc, qfrc_inv, qfrc_app = (
        data.qpos,
        data.qvel,
        data.qacc,
        data.qfrc_inverse,
        data.qfrc_applied,
    )
    for k in range(steps):
        qacc[:] = qddr[k] + kd * (qdr[k] - qvel) + kp * (qr[k] - qpos)
        inverse(model, data)
        qfrc_app[:] = qfrc_inv
        TAU[k] = qfrc_inv
        step(model, data)
        Q[k + 1], QD[k + 1] = qpos, qvel
    TAU[steps] = TAU[steps - 1]
    qfrc_app[:] = 0.0
    return Q, QD, TAU


def mujoco_rollout(
    ref, spec, q0s: np.ndarray, steps: int, tau: np.ndarray, nthread: int, repeat: int = 3, warm: bool = True
) -> dict:  # noqa: ANN001
    """Time ``mujoco.rollout`` (open loop, ``tau`` replayed through ``qfrc_applied``) from the starts
    ``q0s`` (B, N), ``nthread`` threads; adds ``robot_steps_per_s``."""
    from mujoco import rollout

    from benchmarks import timing

    mujoco = ref.handles["mujoco"]

    model = ref.handles["model"]
    model.opt.timestep = spec.dt
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(model)
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty((len(q0s), mujoco.mj_stateSize(model, kind)))
    for b, q0 in enumerate(q0s):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q0
        mujoco.mj_getState(model, data, state0[b], kind)
    control = np.ascontiguousarray(tau[None, :steps, :])
    datas = [mujoco.MjData(model) for _ in range(max(nthread, 1))]
    kind_u = int(mujoco.mjtState.mjSTATE_QFRC_APPLIED)
    if hasattr(rollout, "Rollout"):  # MuJoCo >= 3.2.7: a thread pool
        with rollout.Rollout(nthread=nthread) as r:
            t = timing.wall(
                lambda: r.rollout(model, datas, state0, control, control_spec=kind_u),
                repeat=repeat,
                warm=warm,
            )
    else:  # older: one thread
        nthread = 1
        t = timing.wall(
            lambda: rollout.rollout(model, data, state0, control, control_spec=kind_u),
            repeat=repeat,
            warm=warm,
        )
    t["robot_steps_per_s"] = len(q0s) * steps / t["median"]
    t["nthread"] = nthread
    return t


#: library name -> closed-loop function ``(ref, spec, qr, qdr, qddr) -> (Q, QD, TAU)``.
LOOPS = {"pinocchio": pinocchio_loop, "mujoco": mujoco_loop, "rtb": rtb_loop}
