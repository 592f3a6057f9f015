"""The control experiments (questions 10 to 16): regulation, joint tracking, task-space control.

Every experiment simulates the arm (RK4, 1 kHz zero-order hold by default) under one controller and
reports the metrics of its part. Robustness variants are parameters of every experiment:
``payload`` (kg, at the tip of the last link, unknown to the controller's model), ``sensor_noise`` /
``sensor_noise_qd`` (standard deviations of the noise on the measured q (rad) and qd (rad/s), seeded by
``seed``) and ``tau_max`` (N m, a torque limit on every joint).

The joint gains take one of three forms (two together are refused, naming both keys):

- ``omega`` (rad/s) and ``zeta``: a natural frequency and a damping ratio, ``Kp_i = m_i omega^2``,
  ``Kd_i = 2 zeta omega m_i``, ``Ki_i = 0.1 omega Kp_i`` with ``m_i`` the inertia joint i sees at the
  reference pose (1 for computed torque, whose gains are accelerations) — the default, 20 rad/s and 1;
- ``kp``, ``kd`` and optionally ``ki``: one number (every joint) or one per joint;
- ``gains``: a named preset of :data:`peintre.control.gains.PRESETS`; ``"report"`` is the course report's,
  too stiff for the light last links at 1 kHz: that run stops with SimulationDiverged.

The task-space experiments' task gains take the form ``kp_task`` (1/s^2) and ``kd_task`` (1/s), or
``omega_task`` (rad/s) and ``zeta_task`` (``Kp_t = omega_task^2``, ``Kd_t = 2 zeta_task omega_task``).
Whatever the form, the ``parameters`` recorded in ``metrics.json`` hold the ``kp``, ``kd``, ``ki`` arrays
(and ``kp_task``, ``kd_task``) the controller ran with; the forms not used are recorded as null.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from .._validate import positive_scalar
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
    as_gains,
)
from ..dynamics import gravity_vector
from ..errors import ConfigError, ExperimentFailed, UnknownNameError
from ..ik import solve_ik
from ..metrics.dynamic import regulation_metrics, task_space_metrics, tracking_metrics
from ..model import PlanarArm
from ..results import Result
from ..simulation.dynamic import simulate
from ..simulation.plan import decide, reach_findings
from ..trajectory import Circle, JointSpline
from .dynamics import Q_REPORT, joint_vector
from .kinematic import _from_base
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
#: The forms of the joint gains and of the task gains: a user sets keys of one form of each only.
JOINT_GAIN_FORMS = (("omega", "zeta"), ("kp", "kd", "ki"), ("gains",))
TASK_GAIN_FORMS = (("omega_task", "zeta_task"), ("kp_task", "kd_task"))
#: Default natural frequency (rad/s) and damping ratio of the task error, e'' + 2 zeta omega e' + omega^2 e = 0.
TASK_OMEGA, TASK_ZETA = 10.0, 1.0


def _plant(arm: PlanarArm, payload: float, tau_max: float) -> PlanarArm:
    """The simulated arm: the nominal one with the payload and torque limit of the robustness study."""
    plant = arm.with_payload(float(payload)) if payload else arm
    lim = float(tau_max)
    if not lim > 0:
        raise ConfigError(f"expected a positive torque limit (inf for none), got {tau_max!r}", key="tau_max")
    if math.isfinite(lim):
        plant = plant.replace(tau_max=np.minimum(plant.tau_max, lim))
    return plant


def _gains(model: PlanarArm, p: dict[str, Any], q_ref: Any, unit: bool) -> Gains:
    """The joint gains of the form the parameters ``p`` use (``q_ref()`` gives the reference pose)."""
    if any(p.get(k) is not None for k in ("kp", "kd", "ki")):
        missing = [k for k in ("kp", "kd") if p.get(k) is None]
        if missing:
            raise ConfigError(f"per-joint gains need both kp and kd; {missing[0]} is missing", key=missing[0])
        ki = 0.0 if p.get("ki") is None else p["ki"]
        return as_gains({"kp": p["kp"], "kd": p["kd"], "ki": ki}, model.n)
    if p.get("gains") is not None:
        return as_gains(p["gains"], model.n)
    if unit:
        return Gains.from_frequency(p["omega"], p["zeta"], inertia="unit").resized(model.n)
    return Gains.from_frequency(p["omega"], p["zeta"], arm=model, q=q_ref())


def _gain_record(p: dict[str, Any], g: Gains) -> dict[str, Any]:
    """``p`` with the gains that run, ``kp``, ``kd``, ``ki`` (lists), and the forms not used as None."""
    out = {**p, "kp": g.kp.tolist(), "kd": g.kd.tolist(), "ki": g.ki.tolist()}
    if any(p.get(k) is not None for k in ("kp", "kd", "ki")) or p.get("gains") is not None:
        out.update(omega=None, zeta=None)
    return out


def _task_gains(p: dict[str, Any]) -> tuple[float, float]:
    """``(Kp_t, Kd_t)`` from ``kp_task``, ``kd_task`` or from ``omega_task``, ``zeta_task``."""
    if p.get("omega_task") is None and p.get("zeta_task") is None:
        return p["kp_task"], p["kd_task"]
    w, z = _task_frequency(p)
    return w * w, 2.0 * z * w


def _task_frequency(p: dict[str, Any]) -> tuple[float, float]:
    """``(omega_task, zeta_task)`` given (either may be None: 10 rad/s and 1 then)."""
    w = TASK_OMEGA if p.get("omega_task") is None else positive_scalar(p["omega_task"], "omega_task")
    z = TASK_ZETA if p.get("zeta_task") is None else positive_scalar(p["zeta_task"], "zeta_task", allow_zero=True)
    return w, z


def _resolve_regulation(arm: PlanarArm, p: dict[str, Any]) -> dict[str, Any]:
    return _gain_record(p, _gains(arm, p, lambda: joint_vector(arm, p["q_d"], "q_d"), unit=False))


def _resolve_tracking(cls: type[JointController]) -> Any:
    def resolve(arm: PlanarArm, p: dict[str, Any]) -> dict[str, Any]:
        q_ref = lambda: joint_vector(arm, p["q_start"], "q_start")  # noqa: E731
        return _gain_record(p, _gains(arm, p, q_ref, unit=cls is ComputedTorque))

    return resolve


def _resolve_task_space(arm: PlanarArm, p: dict[str, Any]) -> dict[str, Any]:
    kp_t, kd_t = _task_gains(p)
    out = {**p, "kp_task": float(kp_t), "kd_task": float(kd_t)}
    if p.get("omega_task") is not None or p.get("zeta_task") is not None:
        out["omega_task"], out["zeta_task"] = _task_frequency(p)
    if "inner" not in p:  # the one-layer scheme has no joint gains
        return out
    cls = _inner(p["inner"])
    q_ref = lambda: _task_start(arm, _task_circle(arm, p), p)  # noqa: E731
    return _gain_record(out, _gains(arm, p, q_ref, unit=cls is ComputedTorque))


def _robust_notes(p: dict[str, Any]) -> list[str]:
    payload, noise, noise_qd, tau_max = p["payload"], p["sensor_noise"], p["sensor_noise_qd"], p["tau_max"]
    notes = []
    if payload:
        notes.append(f"robustness: a {payload:g} kg payload at the tip that the controller's model does not know")
    if noise or noise_qd:
        notes.append(f"robustness: sensor noise sigma_q = {noise:g} rad, sigma_qd = {noise_qd:g} rad/s (seeded)")
    if math.isfinite(float(tau_max)):
        notes.append(f"robustness: torques limited to {float(tau_max):g} N m")
    return notes


def _run(plant: PlanarArm, q0: np.ndarray, controller: Any, name: str, p: dict[str, Any]) -> Result:
    res = simulate(plant, q0, None, p["duration"], dt=p["dt"], control_dt=p["control_dt"],
                   integrator=p["integrator"], controller=controller,
                   sensor_noise=(p["sensor_noise"], p["sensor_noise_qd"]), seed=p["seed"])
    return res.with_meta(experiment=name)


def _warnings(res: Result) -> list[str]:
    return [f"warning: {w}" for w in res.meta.get("warnings", [])]


def _ran_with(g: Gains) -> dict[str, Any]:
    """The gains a controller ran with, for :attr:`Outcome.params`."""
    return {"kp": g.kp.tolist(), "kd": g.kd.tolist(), "ki": g.ki.tolist()}


# -- regulation (question 10) ----------------------------------------------------------------------
def _regulation(name: str, cls: type[JointController], arm: PlanarArm, p: dict[str, Any]) -> Outcome:
    qa, target = joint_vector(arm, p["q0"], "q0"), joint_vector(arm, p["q_d"], "q_d")
    plant = _plant(arm, p["payload"], p["tau_max"])
    g = _gains(arm, p, lambda: target, unit=False)
    res = _run(plant, qa, cls(target, gains=g, model=arm), name, p)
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
    notes += _robust_notes(p) + _warnings(res)
    return Outcome(res, metrics, tuple(notes), _ran_with(g))


_REG_DOC = ("Regulation from ``q0`` to ``q_d`` (rad) at rest; the gains from ``omega`` (rad/s) and ``zeta`` at "
            "``q_d``, from ``kp``/``kd``/``ki`` or from the preset ``gains`` (see the module).")
_REG = dict(part="regulation", forms=(JOINT_GAIN_FORMS,), resolve=_resolve_regulation)


@experiment("reg-pd", title="PD regulation: a steady-state error under gravity",
            equation="tau = Kp (q_d - q) - Kd qd", **_REG)
def reg_pd(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
           duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
           omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
           gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
           sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PD regulation."""
    return _regulation("reg-pd", PD, arm, locals())


@experiment("reg-pid", title="PID regulation (anti-windup): the integral removes the error",
            equation="tau = Kp e - Kd qd + Ki int e dt, e = q_d - q", **_REG)
def reg_pid(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
            duration: float = 10.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
            omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
            gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
            sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PID regulation (conditional-integration anti-windup)."""
    return _regulation("reg-pid", PID, arm, locals())


@experiment("reg-pd-gravity", title="PD + gravity compensation: zero steady-state error",
            equation="tau = Kp (q_d - q) - Kd qd + G(q)", **_REG)
def reg_pd_gravity(arm: PlanarArm, *, q0: Sequence[float] = Q_REPORT, q_d: Sequence[float] = REG_Q_D,
                   duration: float = 5.0, dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4",
                   omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                   gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
                   sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """PD plus gravity compensation."""
    return _regulation("reg-pd-gravity", PDGravity, arm, locals())


for _fn in (reg_pd, reg_pid, reg_pd_gravity):
    _fn.__doc__ = f"{_fn.__doc__} {_REG_DOC}"


# -- joint tracking (question 11) -----------------------------------------------------------------
def _tracking(name: str, cls: type[JointController], arm: PlanarArm, p: dict[str, Any], *,
              compare_exact: bool = False) -> Outcome:
    qs, qe = joint_vector(arm, p["q_start"], "q_start"), joint_vector(arm, p["q_end"], "q_end")
    spline = JointSpline(qs, qe, p["spline_duration"], p["profile"])
    plant = _plant(arm, p["payload"], p["tau_max"])
    g = _gains(arm, p, lambda: qs, unit=cls is ComputedTorque)
    ctrl = cls(spline, gains=g, model=arm)
    res = _run(plant, qs, ctrl, name, p)
    metrics = tracking_metrics(res)
    notes = [f"joint error up to {metrics['joint_error_max']:.3g} rad (RMS {metrics['joint_error_rms']:.3g}), "
             f"tip error up to {metrics['task_error_max']:.3g} m, torque peak {metrics['torque_peak']:.3g} N m"]
    if compare_exact:
        exact = _run(_plant(arm, 0.0, p["tau_max"]), qs, ctrl, name, p)
        metrics["joint_error_max_exact_model"] = tracking_metrics(exact)["joint_error_max"]
        metrics["degradation"] = metrics["joint_error_max"] / max(metrics["joint_error_max_exact_model"], 1e-300)
        notes.append(f"with the exact model the error is {metrics['joint_error_max_exact_model']:.3g} rad: the "
                     f"unknown payload multiplies it by {metrics['degradation']:.3g}")
    notes += _robust_notes(p) + _warnings(res)
    return Outcome(res, metrics, tuple(notes), _ran_with(g))


_TRACK_DOC = ("Track the spline ``q_start -> q_end`` (rad) in ``spline_duration`` s (q1 sweeps a quarter turn, "
              "the others hold), then hold until ``duration``; the gains as for regulation, at ``q_start``.")


def _track(cls: type[JointController]) -> dict[str, Any]:
    return dict(part="tracking", forms=(JOINT_GAIN_FORMS,), resolve=_resolve_tracking(cls))


# The signatures below repeat on purpose: an experiment's keyword-only parameters and their defaults ARE its
# parameter list (the registry reads them; `peintre list --json` and the study files use them), so each one
# is spelt out where a reader looks for it; the shared logic is in _tracking / _regulation / _task_space.


@experiment("track-pd-gravity", title="Tracking with PD + gravity compensation",
            equation="tau = Kp e + Kd edot + G(q)", **_track(PDGravity))
def track_pd_gravity(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT, q_end: Sequence[float] = TRACK_Q_END,
                     spline_duration: float = 5.0, profile: str = "quintic", duration: float = 6.0,
                     dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                     zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None, gains: str | None = None,
                     payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                     tau_max: float = math.inf) -> Outcome:
    """PD + gravity on the spline."""
    return _tracking("track-pd-gravity", PDGravity, arm, locals())


@experiment("track-pd-ffw", title="Tracking with PD + feedforward of the model along q_d",
            equation="tau = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d) + Kp e + Kd edot", **_track(PDFeedforward))
def track_pd_ffw(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT, q_end: Sequence[float] = TRACK_Q_END,
                 spline_duration: float = 5.0, profile: str = "quintic", duration: float = 6.0,
                 dt: float = 1e-3, control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                 zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None, gains: str | None = None,
                 payload: float = 0.0, sensor_noise: float = 0.0, sensor_noise_qd: float = 0.0, seed: int = 0,
                 tau_max: float = math.inf) -> Outcome:
    """PD + feedforward on the spline."""
    return _tracking("track-pd-ffw", PDFeedforward, arm, locals())


@experiment("track-computed-torque", title="Tracking with computed torque (feedback linearisation)",
            equation="tau = M(q) (qdd_d + Kp e + Kd edot) + C(q, qd) qd + G(q)", **_track(ComputedTorque))
def track_computed_torque(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                          q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                          profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                          control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                          zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                          gains: str | None = None, payload: float = 0.0, sensor_noise: float = 0.0,
                          sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """Computed torque on the spline (acceleration gains ``Kp = omega^2``, ``Kd = 2 zeta omega``)."""
    return _tracking("track-computed-torque", ComputedTorque, arm, locals())


@experiment("track-computed-torque-payload",
            title="Robustness: computed torque with a payload its model does not know",
            equation="tau = M^(q) (qdd_d + Kp e + Kd edot) + C^ qd + G^, plant with a tip payload",
            **_track(ComputedTorque))
def track_computed_torque_payload(arm: PlanarArm, *, q_start: Sequence[float] = Q_REPORT,
                                  q_end: Sequence[float] = TRACK_Q_END, spline_duration: float = 5.0,
                                  profile: str = "quintic", duration: float = 6.0, dt: float = 1e-3,
                                  control_dt: float = 1e-3, integrator: str = "rk4", omega: float = 20.0,
                                  zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                                  gains: str | None = None, payload: float = 0.5, sensor_noise: float = 0.0,
                                  sensor_noise_qd: float = 0.0, seed: int = 0,
                                  tau_max: float = math.inf) -> Outcome:
    """Computed torque whose model misses a ``payload`` (kg) at the tip; compared with the exact model."""
    return _tracking("track-computed-torque-payload", ComputedTorque, arm, locals(), compare_exact=True)


for _fn in (track_pd_gravity, track_pd_ffw, track_computed_torque, track_computed_torque_payload):
    _fn.__doc__ = f"{_fn.__doc__} {_TRACK_DOC}"


# -- task space (questions 12 to 16) --------------------------------------------------------------
def _start_on_circle(arm: PlanarArm, circle: Circle, q_guess: Any) -> np.ndarray:
    # the whole circle against the reachable annulus first: out of reach is a refusal (exit 2), not a failure
    decide(reach_findings(arm, circle, circle.duration, what="the task-space circle"), what="task-space run")
    r0 = circle.evaluate(np.zeros(1))[0][0]
    ik = solve_ik(arm, r0, joint_vector(arm, q_guess, "q_guess"), tol=1e-12, max_iter=500)
    if not ik.success:
        raise ExperimentFailed(f"no configuration found on the circle's first point {r0.tolist()}: {ik.message}")
    return np.array(ik.q, dtype=float)


def _task_circle(arm: PlanarArm, p: dict[str, Any]) -> Circle:
    """The study's circle, its centre measured from the arm's base joint."""
    return Circle(center=_from_base(arm, p["center"]), radius=p["radius"], duration=p["duration"], timing=p["timing"])


def _task_start(arm: PlanarArm, circle: Circle, p: dict[str, Any]) -> np.ndarray:
    return _start_on_circle(arm, circle, p["q_guess"]) + float(p["q0_offset"])


def _inner(name: Any) -> type[JointController]:
    if name not in INNER:
        raise UnknownNameError(f"expected one of {', '.join(INNER)}, got {name!r}", key="inner", value=name)
    return INNER[name]


def _task_space(name: str, arm: PlanarArm, p: dict[str, Any]) -> Outcome:
    two_layer = "inner" in p
    circle = _task_circle(arm, p)
    q0 = _task_start(arm, circle, p)
    plant = _plant(arm, p["payload"], p["tau_max"])
    kp_t, kd_t = _task_gains(p)
    task = dict(kp=kp_t, kd=kd_t, k_null=p["k_null"], damping=p["damping"], model=arm)
    ran: dict[str, Any] = {"kp_task": float(kp_t), "kd_task": float(kd_t)}
    if two_layer:
        cls = _inner(p["inner"])
        g = _gains(arm, p, lambda: q0, unit=cls is ComputedTorque)
        ctrl: Any = TaskSpaceTwoLayer(circle, inner=cls(gains=g, model=arm), **task)
        ran.update(_ran_with(g))
    else:
        ctrl = TaskSpaceOneLayer(circle, **task)
    res = _run(plant, q0, ctrl, name, p)
    if not two_layer:
        # compare the joints with the reference the two-layer scheme would generate from the same start
        ref = TaskSpaceTwoLayer(circle, **task).reference(arm, res.t, q0)
        res = res.with_series(q_d=ref[:, 0], qd_d=ref[:, 1], qdd_d=ref[:, 2])
    metrics = task_space_metrics(res)
    notes = [f"one turn of the circle ({p['duration']:g} s at {1 / p['control_dt']:g} Hz) in "
             f"{1e3 * metrics['wall_time_s']:.3g} ms of wall time; tip error up to {metrics['task_error_max']:.3g} m "
             f"(RMS {metrics['task_error_rms']:.3g} m)"]
    if not two_layer:
        notes.append("joint_error_rms compares q with the joint reference of the two-layer scheme (same start)")
    notes += _robust_notes(p) + _warnings(res)
    return Outcome(res, metrics, tuple(notes), ran)


_TASK_DOC = ("The circle (``center``, ``radius`` m, one turn in ``duration`` s, ``timing`` rest to rest by default "
             "as the robot starts at rest) from a configuration on its first point found by IK from ``q_guess`` "
             "(plus ``q0_offset`` rad on every joint for an initial error); task gains ``kp_task`` (1/s^2) and "
             "``kd_task`` (1/s), or ``omega_task`` (rad/s) and ``zeta_task``; null-space damping ``k_null`` (1/s).")


@experiment("task-space-two-layer", part="task-space",
            title="Two layers: acceleration-level resolution integrated to q_d, tracked by computed torque",
            equation="qdd_d = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd_d) + (I - J# J)(-K_N qd_d); joint control",
            forms=(TASK_GAIN_FORMS, JOINT_GAIN_FORMS), resolve=_resolve_task_space)
def task_space_two_layer(arm: PlanarArm, *, center: Sequence[float] = [0.5, 0.5], radius: float = 0.5,
                         duration: float = 10.0, timing: str = "quintic",
                         q_guess: Sequence[float] = TASK_Q_GUESS, q0_offset: float = 0.0, kp_task: float = 100.0,
                         kd_task: float = 20.0, omega_task: float | None = None, zeta_task: float | None = None,
                         k_null: float = 10.0, damping: float = 0.0, inner: str = "computed-torque",
                         omega: float = 20.0, zeta: float = 1.0, kp: Any = None, kd: Any = None, ki: Any = None,
                         gains: str | None = None, dt: float = 1e-3, control_dt: float = 1e-3,
                         integrator: str = "rk4", payload: float = 0.0, sensor_noise: float = 0.0,
                         sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """Two-layer task-space control; ``inner`` names the joint controller, whose gains are as for regulation."""
    return _task_space("task-space-two-layer", arm, locals())


@experiment("task-space-one-layer", part="task-space",
            title="One layer: computed torque on the acceleration resolved from the measured state",
            equation="tau = M(q) qdd* + C(q, qd) qd + G(q), qdd* = J# (rdd_d + Kd_t edot + Kp_t e - Jdot qd) "
                     "+ (I - J# J)(-K_N qd)", forms=(TASK_GAIN_FORMS,), resolve=_resolve_task_space)
def task_space_one_layer(arm: PlanarArm, *, center: Sequence[float] = [0.5, 0.5], radius: float = 0.5,
                         duration: float = 10.0, timing: str = "quintic",
                         q_guess: Sequence[float] = TASK_Q_GUESS, q0_offset: float = 0.0, kp_task: float = 100.0,
                         kd_task: float = 20.0, omega_task: float | None = None, zeta_task: float | None = None,
                         k_null: float = 10.0, damping: float = 0.0, dt: float = 1e-3, control_dt: float = 1e-3,
                         integrator: str = "rk4", payload: float = 0.0, sensor_noise: float = 0.0,
                         sensor_noise_qd: float = 0.0, seed: int = 0, tau_max: float = math.inf) -> Outcome:
    """One-layer task-space control."""
    return _task_space("task-space-one-layer", arm, locals())


for _fn in (task_space_two_layer, task_space_one_layer):
    _fn.__doc__ = f"{_fn.__doc__} {_TASK_DOC}"
