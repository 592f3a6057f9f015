"""The control experiments (questions 10 to 16): regulation, joint tracking, task-space control.

Every experiment simulates the arm (RK4, 1 kHz zero-order hold by default) under one controller and
reports the metrics of its part. Robustness variants are parameters of every experiment:
``payload`` (kg, at the tip of the last link, unknown to the controller's model), ``sensor_noise`` /
``sensor_noise_qd`` (standard deviations of the noise on the measured q (rad) and qd (rad/s), seeded by
``seed``) and ``tau_max`` (N m, a torque limit on every joint). ``gains="report"`` uses the course
report's gains, too stiff for the light last links at 1 kHz: that run stops with SimulationDiverged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from ..control import (
    PD,
    PID,
    ComputedTorque,
    Gains,
    JointController,
    PDFeedforward,
    PDGravity,
    TaskSpaceOneLayer,
    TaskSpaceTwoLayer,
)
from ..dynamics import gravity_vector
from ..errors import ConfigError, ExperimentFailed, UnknownNameError
from ..ik import solve_ik
from ..metrics.dynamic import regulation_metrics, task_space_metrics, tracking_metrics
from ..model import PlanarArm
from ..results import Result
from ..simulation.dynamic import simulate
from ..trajectory import Circle, JointSpline
from .dynamics import Q_REPORT, joint_vector
from .registry import Outcome, experiment

__all__ = ["REG_Q_D", "TRACK_Q_END", "TASK_Q_GUESS", "INNER"]

#: Regulation target (rad), from the report's q0 = (0, -pi/4, -pi/4, -pi/4).
REG_Q_D = [math.pi / 4, -math.pi / 4, math.pi / 4, math.pi / 4]
#: End of the tracking spline: q1 sweeps a quarter turn while the other joints hold (rad).
TRACK_Q_END = [math.pi / 2, -math.pi / 4, -math.pi / 4, -math.pi / 4]
#: Guess for the configuration on the circle's first point (rad).
TASK_Q_GUESS = [math.pi / 6] * 4
#: Inner joint controllers of the two-layer scheme, by name.
INNER = {"computed-torque": ComputedTorque, "pd-feedforward": PDFeedforward, "pd-gravity": PDGravity}
GAIN_CHOICES = ("default", "report")


def _plant(arm: PlanarArm, payload: float, tau_max: float) -> PlanarArm:
    """The simulated arm: the nominal one with the payload and torque limit of the robustness study."""
    plant = arm.with_payload(float(payload)) if payload else arm
    lim = float(tau_max)
    if not lim > 0:
        raise ConfigError(f"expected a positive torque limit (inf for none), got {tau_max!r}", key="tau_max")
    if math.isfinite(lim):
        plant = plant.replace(tau_max=np.minimum(plant.tau_max, lim))
    return plant


def _gains(model: PlanarArm, gains: str, omega: float, zeta: float, q_ref: np.ndarray, unit: bool) -> Gains:
    if gains not in GAIN_CHOICES:
        raise UnknownNameError(f"expected one of {', '.join(GAIN_CHOICES)}, got {gains!r}", key="gains", value=gains)
    if gains == "report":
        return Gains.preset("report", n=model.n)
    if unit:
        return Gains.from_frequency(omega, zeta, inertia="unit").resized(model.n)
    return Gains.from_frequency(omega, zeta, arm=model, q=q_ref)


def _robust_notes(arm: PlanarArm, payload: float, noise: float, noise_qd: float, tau_max: float) -> list[str]:
    notes = []
    if payload:
        notes.append(f"robustness: a {payload:g} kg payload at the tip that the controller's model does not know")
    if noise or noise_qd:
        notes.append(f"robustness: sensor noise sigma_q = {noise:g} rad, sigma_qd = {noise_qd:g} rad/s (seeded)")
    if math.isfinite(float(tau_max)):
        notes.append(f"robustness: torques limited to {float(tau_max):g} N m")
    return notes


def _run(plant: PlanarArm, q0: np.ndarray, duration: float, controller: Any, *, dt: float, control_dt: float,
         integrator: str, sensor_noise: float, sensor_noise_qd: float, seed: int, name: str) -> Result:
    res = simulate(plant, q0, None, duration, dt=dt, control_dt=control_dt, integrator=integrator,
                   controller=controller, sensor_noise=(sensor_noise, sensor_noise_qd), seed=seed)
    return res.with_meta(experiment=name)


def _warnings(res: Result) -> list[str]:
    return [f"warning: {w}" for w in res.meta.get("warnings", [])]


# -- regulation (question 10) ----------------------------------------------------------------------
def _regulation(name: str, cls: type[JointController], arm: PlanarArm, *, q0: Any, q_d: Any, duration: float,
                dt: float, control_dt: float, integrator: str, gains: str, omega: float, zeta: float,
                payload: float, sensor_noise: float, sensor_noise_qd: float, seed: int,
                tau_max: float) -> Outcome:
    qa, target = joint_vector(arm, q0, "q0"), joint_vector(arm, q_d, "q_d")
    plant = _plant(arm, payload, tau_max)
    g = _gains(arm, gains, omega, zeta, target, unit=False)
    res = _run(plant, qa, duration, cls(target, gains=g, model=arm), dt=dt, control_dt=control_dt,
               integrator=integrator, sensor_noise=sensor_noise, sensor_noise_qd=sensor_noise_qd, seed=seed,
               name=name)
    metrics = regulation_metrics(res, target)
    notes = []
    if cls is PD:
        # the static balance Kp (q_d - q) = G(q) of the plant, and its first-order solution Kp^-1 G(q_d)
        q_eq = fsolve(lambda q: g.kp * (target - q) - gravity_vector(plant, q), target, xtol=1e-13)
        metrics["steady_state_error_predicted"] = float(np.linalg.norm(target - q_eq))
        metrics["steady_state_error_first_order"] = float(np.linalg.norm(gravity_vector(plant, target) / g.kp))
        notes.append(
            f"PD leaves a steady-state error under gravity: {metrics['steady_state_error']:.3g} rad, as the "
            f"static balance Kp (q_d - q) = G(q) predicts ({metrics['steady_state_error_predicted']:.3g} rad; "
            f"first order Kp^-1 G(q_d): {metrics['steady_state_error_first_order']:.3g} rad)"
        )
    else:
        notes.append(f"final error {metrics['steady_state_error']:.2g} rad, settled (2 % band) after "
                     f"{metrics['settling_time']:.3g} s, overshoot {100 * metrics['overshoot']:.1f} %")
    notes += _robust_notes(arm, payload, sensor_noise, sensor_noise_qd, tau_max) + _warnings(res)
    return Outcome(res, metrics, tuple(notes))


_REG_DOC = "Regulation from ``q0`` to ``q_d`` (rad) at rest; default gains from ``omega`` (rad/s) and ``zeta``."


@experiment("reg-pd", part="regulation", title="PD regulation: a steady-state error under gravity",
            equation="tau = Kp (q_d - q) - Kd qd")
def reg_pd(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
           duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
           gains: str = "default", omega: float = 20.0, zeta: float = 1.0, payload: float = 0.0,
           sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
           tau_max: float = math.inf) -> Outcome:
    """PD regulation."""
    return _regulation("reg-pd", PD, arm, **{k: v for k, v in locals().items() if k != "arm"})


@experiment("reg-pid", part="regulation", title="PID regulation (anti-windup): the integral removes the error",
            equation="tau = Kp e - Kd qd + Ki int e dt, e = q_d - q")
def reg_pid(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
            duration: float = 10.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
            gains: str = "default", omega: float = 20.0, zeta: float = 1.0, payload: float = 0.0,
            sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
            tau_max: float = math.inf) -> Outcome:
    """PID regulation (conditional-integration anti-windup)."""
    return _regulation("reg-pid", PID, arm, **{k: v for k, v in locals().items() if k != "arm"})


@experiment("reg-pd-gravity", part="regulation", title="PD + gravity compensation: zero steady-state error",
            equation="tau = Kp (q_d - q) - Kd qd + G(q)")
def reg_pd_gravity(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
                   duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
                   gains: str = "default", omega: float = 20.0, zeta: float = 1.0, payload: float = 0.0,
                   sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                   tau_max: float = math.inf) -> Outcome:
    """PD plus gravity compensation."""
    return _regulation("reg-pd-gravity", PDGravity, arm, **{k: v for k, v in locals().items() if k != "arm"})


for _fn in (reg_pd, reg_pid, reg_pd_gravity):
    _fn.__doc__ = f"{_fn.__doc__} {_REG_DOC}"


# -- joint tracking (question 11) -----------------------------------------------------------------
def _tracking(name: str, cls: type[JointController], arm: PlanarArm, *, q_start: Any, q_end: Any,
              spline_duration: float, profile: str, duration: float, dt: float, control_dt: float,
              integrator: str, gains: str, omega: float, zeta: float, payload: float, sensor_noise: float,
              sensor_noise_qd: float, seed: int, tau_max: float, compare_exact: bool = False) -> Outcome:
    qs, qe = joint_vector(arm, q_start, "q_start"), joint_vector(arm, q_end, "q_end")
    spline = JointSpline(qs, qe, spline_duration, profile)
    plant = _plant(arm, payload, tau_max)
    g = _gains(arm, gains, omega, zeta, qs, unit=cls is ComputedTorque)
    ctrl = cls(spline, gains=g, model=arm)
    kw = dict(dt=dt, control_dt=control_dt, integrator=integrator, sensor_noise=sensor_noise,
              sensor_noise_qd=sensor_noise_qd, seed=seed, name=name)
    res = _run(plant, qs, duration, ctrl, **kw)
    metrics = tracking_metrics(res)
    notes = [f"joint error up to {metrics['joint_error_max']:.3g} rad (RMS {metrics['joint_error_rms']:.3g}), "
             f"tip error up to {metrics['task_error_max']:.3g} m, torque peak {metrics['torque_peak']:.3g} N m"]
    if compare_exact:
        exact = _run(_plant(arm, 0.0, tau_max), qs, duration, ctrl, **kw)
        metrics["joint_error_max_exact_model"] = tracking_metrics(exact)["joint_error_max"]
        metrics["degradation"] = metrics["joint_error_max"] / max(metrics["joint_error_max_exact_model"], 1e-300)
        notes.append(f"with the exact model the error is {metrics['joint_error_max_exact_model']:.3g} rad: the "
                     f"unknown payload multiplies it by {metrics['degradation']:.3g}")
    notes += _robust_notes(arm, payload, sensor_noise, sensor_noise_qd, tau_max) + _warnings(res)
    return Outcome(res, metrics, tuple(notes))


_TRACK_DOC = ("Track the spline ``q_start -> q_end`` (rad) in ``spline_duration`` s (q1 sweeps a quarter turn, "
              "the others hold), then hold until ``duration``.")


@experiment("track-pd-gravity", part="tracking", title="Tracking with PD + gravity compensation",
            equation="tau = Kp e + Kd edot + G(q)")
def track_pd_gravity(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                     q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0, profile: str = "quintic",
                     duration: float = 6.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
                     gains: str = "default", omega: float = 20.0, zeta: float = 1.0, payload: float = 0.0,
                     sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                     tau_max: float = math.inf) -> Outcome:
    """PD + gravity on the spline."""
    return _tracking("track-pd-gravity", PDGravity, arm, **{k: v for k, v in locals().items() if k != "arm"})


@experiment("track-pd-ffw", part="tracking", title="Tracking with PD + feedforward of the model along q_d",
            equation="tau = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d) + Kp e + Kd edot")
def track_pd_ffw(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT, q_end: Sequence[float] = TRACK_Q_END,
                 spline_duration: float = 5.0, profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                 control_dt: float = 1e-3, integrator: str = "rk4", gains: str = "default", omega: float = 20.0,
                 zeta: float = 1.0, payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0,
                 seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PD + feedforward on the spline."""
    return _tracking("track-pd-ffw", PDFeedforward, arm, **{k: v for k, v in locals().items() if k != "arm"})


@experiment("track-computed-torque", part="tracking", title="Tracking with computed torque (feedback linearisation)",
            equation="tau = M(q) (qdd_d + Kp e + Kd edot) + C(q, qd) qd + G(q)")
def track_computed_torque(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                          q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                          profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                          control_dt: float = 1e-3, integrator: str = "rk4", gains: str = "default",
                          omega: float = 20.0, zeta: float = 1.0, payload: float = 0.0, sensor_noise: float = 0.0,
                          sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """Computed torque on the spline (acceleration gains ``Kp = omega^2``, ``Kd = 2 zeta omega``)."""
    return _tracking("track-computed-torque", ComputedTorque, arm,
                     **{k: v for k, v in locals().items() if k != "arm"})


@experiment("track-computed-torque-payload", part="tracking",
            title="Robustness: computed torque with a payload its model does not know",
            equation="tau = M^(q) (qdd_d + Kp e + Kd edot) + C^ qd + G^, plant with a tip payload")
def track_computed_torque_payload(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                                  q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                                  profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                                  control_dt: float = 1e-3, integrator: str = "rk4", gains: str = "default",
                                  omega: float = 20.0, zeta: float = 1.0, payload: float = 0.5,
                                  sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                                  tau_max: float = math.inf) -> Outcome:
    """Computed torque whose model misses a ``payload`` (kg) at the tip; compared with the exact model."""
    return _tracking("track-computed-torque-payload", ComputedTorque, arm, compare_exact=True,
                     **{k: v for k, v in locals().items() if k != "arm"})


for _fn in (track_pd_gravity, track_pd_ffw, track_computed_torque, track_computed_torque_payload):
    _fn.__doc__ = f"{_fn.__doc__} {_TRACK_DOC}"


# -- task space (questions 12 to 16) --------------------------------------------------------------
def _start_on_circle(arm: PlanarArm, circle: Circle, q_guess: Any) -> np.ndarray:
    r0 = circle.evaluate(np.zeros(1))[0][0]
    ik = solve_ik(arm, r0, joint_vector(arm, q_guess, "q_guess"), tol=1e-12, max_iter=500)
    if not ik.success:
        raise ExperimentFailed(f"no configuration found on the circle's first point {r0.tolist()}: {ik.message}")
    return np.array(ik.q, dtype=float)


def _task_space(name: str, two_layer: bool, arm: PlanarArm, *, center: Any, radius: float, duration: float,
                timing: str, q_guess: Any, q0_offset: float, kp_task: float, kd_task: float, k_null: float,
                damping: float, inner: str, gains: str, omega: float, zeta: float, dt: float, control_dt: float,
                integrator: str, payload: float, sensor_noise: float, sensor_noise_qd: float, seed: int,
                tau_max: float) -> Outcome:
    circle = Circle(center=list(center), radius=radius, duration=duration, timing=timing)
    q0 = _start_on_circle(arm, circle, q_guess) + float(q0_offset)
    plant = _plant(arm, payload, tau_max)
    task = dict(kp=kp_task, kd=kd_task, k_null=k_null, damping=damping, model=arm)
    if two_layer:
        if inner not in INNER:
            raise UnknownNameError(f"expected one of {', '.join(INNER)}, got {inner!r}", key="inner", value=inner)
        cls = INNER[inner]
        g = _gains(arm, gains, omega, zeta, q0, unit=cls is ComputedTorque)
        ctrl: Any = TaskSpaceTwoLayer(circle, inner=cls(gains=g, model=arm), **task)
    else:
        ctrl = TaskSpaceOneLayer(circle, **task)
    res = _run(plant, q0, duration, ctrl, dt=dt, control_dt=control_dt, integrator=integrator,
               sensor_noise=sensor_noise, sensor_noise_qd=sensor_noise_qd, seed=seed, name=name)
    if not two_layer:
        # compare the joints with the reference the two-layer scheme would generate from the same start
        ref = TaskSpaceTwoLayer(circle, **task).reference(arm, res.t, q0)
        res = res.with_series(q_d=ref[:, 0], qd_d=ref[:, 1], qdd_d=ref[:, 2])
    metrics = task_space_metrics(res)
    notes = [f"one turn of the circle ({duration:g} s at {1 / control_dt:g} Hz) in {1e3 * metrics['wall_time_s']:.3g}"
             f" ms of wall time; tip error up to {metrics['task_error_max']:.3g} m "
             f"(RMS {metrics['task_error_rms']:.3g} m)"]
    if not two_layer:
        notes.append("joint_error_rms compares q with the joint reference of the two-layer scheme (same start)")
    notes += _robust_notes(arm, payload, sensor_noise, sensor_noise_qd, tau_max) + _warnings(res)
    return Outcome(res, metrics, tuple(notes))


_TASK_DOC = ("The circle (``center``, ``radius`` m, one turn in ``duration`` s, ``timing`` rest to rest by default "
             "as the robot starts at rest) from a configuration on its first point found by IK from ``q_guess`` "
             "(plus ``q0_offset`` rad on every joint for an initial error); task gains ``kp_task`` (1/s^2), "
             "``kd_task`` (1/s), null-space damping ``k_null`` (1/s).")


@experiment("task-space-two-layer", part="task-space",
            title="Two layers: acceleration-level resolution integrated to q_d, tracked by computed torque",
            equation="qdd_d = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd_d) + (I - J# J)(-K_N qd_d); joint control")
def task_space_two_layer(arm: PlanarArm, *, center: Sequence[float] = [0.5, 0.5], radius: float = 0.5,
                         duration: float = 10.0, timing: str = "quintic",
                         q_guess: Sequence[float] = TASK_Q_GUESS, q0_offset: float = 0.0, kp_task: float = 100.0,
                         kd_task: float = 20.0, k_null: float = 10.0, damping: float = 0.0,
                         inner: str = "computed-torque", gains: str = "default", omega: float = 20.0,
                         zeta: float = 1.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
                         payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0,
                         seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """Two-layer task-space control; ``inner`` names the joint controller."""
    return _task_space("task-space-two-layer", True, arm, **{k: v for k, v in locals().items() if k != "arm"})


@experiment("task-space-one-layer", part="task-space",
            title="One layer: computed torque on the acceleration resolved from the measured state",
            equation="tau = M(q) qdd* + C(q, qd) qd + G(q), qdd* = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd) "
                     "+ (I - J# J)(-K_N qd)")
def task_space_one_layer(arm: PlanarArm, *, center: Sequence[float] = [0.5, 0.5], radius: float = 0.5,
                         duration: float = 10.0, timing: str = "quintic",
                         q_guess: Sequence[float] = TASK_Q_GUESS, q0_offset: float = 0.0, kp_task: float = 100.0,
                         kd_task: float = 20.0, k_null: float = 10.0, damping: float = 0.0, dt: float = 1e-3,
                         control_dt: float = 1e-3, integrator: str = "rk4", payload: float = 0.0,
                         sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                         tau_max: float = math.inf) -> Outcome:
    """One-layer task-space control."""
    return _task_space("task-space-one-layer", False, arm, inner="computed-torque", gains="default", omega=20.0,
                       zeta=1.0, **{k: v for k, v in locals().items() if k != "arm"})


for _fn in (task_space_two_layer, task_space_one_layer):
    _fn.__doc__ = f"{_fn.__doc__} {_TASK_DOC}"
