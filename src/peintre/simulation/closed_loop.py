"""Forward-dynamics simulation with a controller: :func:`simulate` and :func:`simulate_batch`.

The plant ``M(q) qdd + C(q, qd) qd + G(q) + tau_f(qd) = tau`` is integrated with steps of ``dt``; the
controller runs every ``control_dt`` (a multiple of ``dt``) and its torque is held in between
(zero-order hold). Built-in controllers (:mod:`peintre.control`) run inside one compiled loop; a
controller subclass that overrides its law (``torque``) and a user's Python callable
``controller(t, q, qd) -> tau`` run in a Python loop around the same compiled plant step, with the same
semantics and the same Result (``meta["engine"]``, ``meta["engine_reason"]`` say which ran and why).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .._kernels import packed
from .._kernels.clock import RunClock, run_clock
from .._kernels.codes import ControlKind, Integrator
from .._kernels.control import ControlSpec
from .._kernels.kinds import tip_size
from .._kernels.loop import VARIABLES, energy_balance_k, loop_params, make_logs, run_loop
from .._validate import finite_vector, positive_scalar, seed_value
from ..control import ConstantTorque
from ..control.state import ControlState
from ..engine import EngineChoice, Form, check_engine, decide
from ..errors import ArgumentTypeError, ConfigError, IntegrationFailed, ShapeError, SimulationDiverged
from ..kinematics import singular_values
from ..metrics.control import energy_ref, energy_scale
from ..model import PlanarArm
from ..model_spatial import SpatialArm, check_chain
from ..results import Result, RunFinding, handed_over, record_findings
from .clik import SINGULAR_SIGMA
from .guard import ENERGY_RATIO, MAX_ABS, ControllerFailed, divergence_message, limit_findings
from .integrators import ADAPTIVE, check_integrator
from .plan import preflight_dynamic
from .progress import watch
from .python_loop import ControllerRaised, Logs, Stop, run_adaptive_constant, run_python
from .recording import check_record_every, recorded_rows, recorded_ticks, thinning_warning

__all__ = ["simulate", "DEFAULT_CONTROL_DT", "grid", "as_controller", "compiled_controller"]

#: Default control period (s): 1 kHz.
DEFAULT_CONTROL_DT = 1e-3


def grid(duration: float, dt: float, control_dt: float | None) -> tuple[float, int, int]:
    """(control period h, substeps per period, number of periods)."""
    if control_dt is None:
        h = DEFAULT_CONTROL_DT if dt <= DEFAULT_CONTROL_DT else dt
    else:
        h = positive_scalar(control_dt, "control_dt")
    nsub = int(round(h / dt))
    if dt > h * (1 + 1e-9):
        raise ConfigError(
            f"dt = {dt:g} s is larger than the control period control_dt = {h:g} s: expected dt <= control_dt "
            "(the controller runs every control_dt, the plant steps dt, a whole number of steps per period)",
            key="dt", value=dt,
        )
    if nsub < 1 or abs(nsub * dt - h) > 1e-9 * h:
        raise ConfigError(
            f"control_dt = {h:g} s must be a whole multiple of dt = {dt:g} s", key="control_dt", value=h
        )
    n_ticks = int(round(duration / h))
    if n_ticks < 1 or abs(n_ticks * h - duration) > 1e-9 * max(duration, h):
        raise ConfigError(
            f"duration = {duration:g} s must be a whole multiple of the control period {h:g} s",
            key="duration",
            value=duration,
        )
    return h, nsub, n_ticks


#: Largest entry of M (kg m^2) a run takes: products of two entries (the solve of M qdd) stay finite.
_M_RANGE = 1e150


def check_start(arm: PlanarArm, q0: np.ndarray, qd0: np.ndarray, sensor_noise: Any, max_abs: float) -> None:
    """Refuse numbers past their range before a run (a ConfigError naming them; a sweep's probe asks too): a
    start past the divergence guard ``max_abs`` (an input, not a blow-up), dynamics at the start that a float
    cannot solve (masses of 1e300 kg overflow the solve of M qdd = tau - h), a noise level past the guard."""
    from ..dynamics import forward_dynamics, mass_matrix

    for name, x in (("q0", q0), ("qd0", qd0)):
        if np.max(np.abs(x)) > max_abs:
            j = int(np.argmax(np.abs(x)))
            raise ConfigError(f"{name}[{j}] = {x[j]:g}: expected a start within the divergence guard |x| <= "
                              f"max_abs = {max_abs:g}", key=name, value=float(x[j]))

    with np.errstate(all="ignore"):
        m_max = float(np.max(np.abs(mass_matrix(arm, q0))))
        qdd = forward_dynamics(arm, q0, qd0, np.zeros(arm.n))
    if not (m_max < _M_RANGE and np.all(np.isfinite(qdd))):  # the solve multiplies entries of M together
        raise ConfigError(f"the dynamics of the arm at q0 are past the range of a float (entries of M up to "
                          f"{m_max:.3g} kg m^2, masses up to {np.max(arm.masses):g} kg): expected masses and inertias "
                          f"whose mass matrix stays below {_M_RANGE:.0e} and whose accelerations at q0 are finite "
                          "(a payload or a robot file past it?)",
                          key="arm", value=arm.name)
    try:
        sig = np.asarray(sensor_noise, dtype=float)
    except (TypeError, ValueError):
        return  # refused by name in _noise
    if np.any(sig > max_abs):
        raise ConfigError(f"noise levels {sig.tolist()} past the divergence guard max_abs = {max_abs:g}: expected "
                          "standard deviations (rad, rad/s) that a measured state can have", key="sensor_noise",
                          value=sensor_noise)


def _noise(sensor_noise: Any, seed: int, k: int, n: int) -> np.ndarray:
    """Gaussian measurement noise table (K, 2N): rows ``(n_q, n_qd)`` added to what the controller sees."""
    sig = np.broadcast_to(np.asarray(sensor_noise, dtype=float), (2,)) if np.ndim(sensor_noise) else np.array(
        [float(sensor_noise), 0.0]
    )
    if not np.all(np.isfinite(sig)) or np.any(sig < 0):
        raise ConfigError(f"expected non-negative noise levels, got {sensor_noise!r}", key="sensor_noise")
    if not np.any(sig):
        return np.zeros((0, 2 * n))
    rng = np.random.default_rng(seed)
    return np.ascontiguousarray(
        np.hstack([rng.normal(0.0, sig[0], (k, n)), rng.normal(0.0, sig[1], (k, n))])
    )


def as_controller(controller: Any, arm: PlanarArm) -> Any:
    """The controller object: None and torque arrays become :class:`ConstantTorque`; callables stay."""
    if controller is None:
        return ConstantTorque(np.zeros(arm.n))
    if hasattr(controller, "spec") or callable(controller):
        return controller
    try:
        return ConstantTorque(controller)
    except ShapeError as exc:  # numbers, but not a finite torque vector
        raise ShapeError(f"a constant torque (N m) was given, but {exc}; expected {arm.n} finite numbers",
                          key="controller", value=controller) from exc
    except (ValueError, TypeError) as exc:
        raise ArgumentTypeError(
            f"expected None, a torque array, a peintre.control controller or a callable "
            f"controller(t, q, qd) -> tau, got {controller!r}",
            key="controller",
        ) from exc


def _controller_choice(ctrl: Any, engine: str, integrator: str, what: str) -> EngineChoice:
    """The engine rule (:func:`peintre.engine.decide`) asked of one controller and the integrator."""
    adaptive = [f"the adaptive integrator {integrator!r} runs in Python"] if integrator in ADAPTIVE else []
    return decide(engine, [("controller", ctrl)], runs_python=adaptive, what=what)


def compiled_controller(controller: Any, arm: PlanarArm, what: str) -> tuple[Any, EngineChoice]:
    """The controller and the engine rule's answer for a loop that runs compiled forms only (the batch).

    Raises a :class:`ConfigError` naming the class and the reason when the controller has no compiled form of
    its own (a Python callable, a subclass that overrides ``torque``, a borrowed ``spec``).
    """
    ctrl = as_controller(controller, arm)
    choice = _controller_choice(ctrl, "auto", "rk4", what)
    part = choice.parts[0]
    if part.form is not Form.COMPILED:
        raise ConfigError(f"{what} runs built-in controllers only (a compiled form of their own): {part.reason}; "
                          "use peintre.simulate, which runs it in Python", key="controller", value=part.name)
    return ctrl, choice


def check_kind(ctrl: Any, arm: PlanarArm | SpatialArm) -> None:
    """Refuse, by name, a controller whose law is written for a planar tip given a spatial arm (the task-space
    controllers and the HQP task-space controller take a 2-D tip path; a spatial arm's tasks are 3-D)."""
    from ..control.hqp_task_space import HQPTaskSpace
    from ..control.task_space import _TaskBase

    if isinstance(arm, SpatialArm) and isinstance(ctrl, (_TaskBase, HQPTaskSpace)):
        raise ConfigError(f"{type(ctrl).__name__} drives a planar arm's 2-D tip along a planar path; {arm.name!r} "
                          "is a SpatialArm: expected a joint-space controller (PD, PID, PDGravity, PDFeedforward, "
                          "ComputedTorque) or a Python controller(t, q, qd) -> tau",
                          key="controller", value=type(ctrl).__name__)


class _Plan(NamedTuple):
    """What runs: the loop's spec, the Python law (or callable) and its state, the two-layer reference law."""

    spec: ControlSpec | None
    fn: Any
    state: ControlState | None
    ref_acc: Any
    choice: EngineChoice


def _plan(ctrl: Any, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray, engine: str,
          choice: EngineChoice) -> _Plan:
    """Gather what the loop the engine rule chose (``choice``) runs for ``ctrl``."""
    if choice.parts[0].form is Form.COMPILED and engine != "python":
        # the compiled law: in the compiled loop, or in the Python loop of an adaptive integrator
        return _Plan(ctrl.compiled_form(arm, times, q0, qd0), None, None, None, choice)
    if not hasattr(ctrl, "torque"):  # a callable controller(t, q, qd), or a compiled tick called from Python
        return _Plan(None, ctrl, None, None, choice)
    spec = ctrl.spec(arm, times, q0, qd0)
    model = ctrl.model_for(arm) if hasattr(ctrl, "model_for") else arm
    state = ControlState.start(model, spec.gains, spec.tref, spec.fpar, spec.tau_c)

    def law(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return ctrl.torque(t, q, qd, state)  # the loop fills ``state`` before each call

    ref_acc = None
    if spec.flags[1] and hasattr(ctrl, "acceleration"):  # a two-layer scheme: its reference, in Python too
        def ref_acc(q: np.ndarray, qd: np.ndarray, j: int) -> np.ndarray:
            return ctrl.acceleration(model, q, qd, spec.tref[j])

    return _Plan(spec, law, state, ref_acc, choice)


def _run_compiled(P: np.ndarray, spec: ControlSpec, noise: np.ndarray, q0: np.ndarray, qd0: np.ndarray,
                  n_ticks: int, nsub: int, dt: float, integrator: str, max_abs: float, e_lim: float,
                  rec: int = 1, attach: Any = None) -> Logs:
    n = q0.shape[0]
    logs = make_logs(recorded_rows(n_ticks, rec), n, tip_size(P))
    if attach is not None:
        attach(logs)
    run_loop(loop_params(P, spec, noise, n_ticks, nsub, dt, Integrator.from_label(integrator), max_abs, e_lim,
                         rec), q0, qd0, logs)
    return logs


# Alike on purpose: simulate, simulate_kinematic and Gains.from_frequency end their signatures with the same
# keyword-only run options (integrator, tolerances, engine, record_every): one vocabulary across the loops.
def simulate(
    arm: PlanarArm | SpatialArm,
    q0: Any,
    qd0: Any,
    duration: float,
    *,
    dt: float = 1e-3,
    controller: Any = None,
    integrator: str = "rk4",
    control_dt: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    ignore_errors: bool = False,
    sensor_noise: Any = 0.0,
    seed: int = 0,
    max_abs: float = MAX_ABS,
    energy_ratio: float = ENERGY_RATIO,
    engine: str = "auto",
    record_every: int = 1,
) -> Result:
    """Simulate the arm under a controller held at the control rate (zero-order hold).

    Parameters
    ----------
    arm : PlanarArm or SpatialArm
        The simulated robot (the plant). A spatial arm runs the same loop on its own compiled kernels, with the
        joint-space controllers or a Python controller.
    q0, qd0 : array_like, shape (N,)
        Initial joint angles (rad) and velocities (rad/s); ``qd0=None`` is at rest.
    duration : float
        Simulated time T (s), a whole number of control periods.
    dt : float, optional
        Plant step (s) of the fixed-step integrators. Default 1e-3.
    controller : None, array_like (N,), controller object or callable, optional
        ``None``: zero torque; an array: a constant torque (N m); a :mod:`peintre.control` controller
        (runs compiled; a subclass overriding its law ``torque(t, q, qd, state)`` runs that law in the
        Python loop); or any Python callable ``controller(t, q, qd) -> tau`` (slower path, same
        semantics: called exactly once per sample, K times).
    integrator : {"rk4", "semi-implicit-euler", "euler", "dop853", "rk45", "radau", "lsoda"}, optional
        Fixed-step methods take ``control_dt / dt`` steps per period; adaptive scipy methods integrate
        between control ticks to ``rtol``/``atol``. Default ``"rk4"``.
    control_dt : float, optional
        Control period (s), a multiple of ``dt``. Default 1e-3 (1 kHz), or ``dt`` if larger.
    rtol, atol : float, optional
        Tolerances of the adaptive solvers. Default 1e-10, 1e-12.
    ignore_errors : bool, optional
        Return the partial Result with ``meta["success"] = False`` instead of raising on divergence or
        on an adaptive solver's failure.
    sensor_noise : float or (float, float), optional
        Standard deviation of the Gaussian noise added to the ``q`` (rad) [and ``qd`` (rad/s)] that the
        controller sees. Seeded: deterministic. Default 0.
    seed : int, optional
        Seed of the noise.
    max_abs : float, optional
        Divergence guard: largest magnitude accepted in q, qd, qdd, tau. Default 1e10.
    energy_ratio : float, optional
        Divergence guard: largest energy change accepted, in units of ``E_ref = sum m |g| sum l``.
    engine : {"auto", "compiled", "python"}, optional
        ``auto``: the compiled loop when the controller declares a compiled form and the integrator is
        fixed-step, else the Python loop around the same compiled plant (a controller subclass that
        overrides ``torque`` runs its own law there). ``python``: the controller's Python law
        ``torque(t, q, qd, state)`` (same numbers). ``compiled`` refuses, naming the class and the method,
        what has no compiled form.
    record_every : int, optional
        Record one control tick in ``record_every`` (and always the first and the last): the ticks
        ``0, r, 2r, ...`` and ``T / control_dt``, ``ceil(K' / r) + 1`` samples with ``K' = T / control_dt``.
        The run itself is the same (the rows are exactly those of ``record_every = 1``, in both engines);
        only the memory of the recorded series shrinks (the reference and noise tables stay per tick).
        Exact whatever ``r``: the divergence guard and ``status``, which check every tick, and
        ``saturated_fraction``, counted every tick. Computed from the recorded samples, so approximate
        (a peak between two of them is missed): the joint-limit and singularity warnings,
        ``sigma_min_min`` and every metric computed later from the Result (errors, peaks, settling).
        ``energy_drift_rel`` needs the torque of every period: with ``r > 1`` it is given only for a
        zero or constant torque (its work telescopes), and left out otherwise. A run that stops early
        (divergence, a failing controller) keeps its samples up to the last healthy tick. Default 1.

    Returns
    -------
    Result
        ``t`` (K,) on the control grid ``t_k = k control_dt``, K = T / control_dt + 1 (with
        ``record_every``: the recorded ticks); ``q, qd, qdd, tau``
        (K, N), ``tau`` the torque applied over ``[t_k, t_k+1)`` and ``qdd`` the acceleration just after
        ``t_k``. Series: ``energy`` (K,) (J), ``r`` (K, 2) tip (m) (K, 3 for a spatial arm); with a reference ``q_d,
        qd_d, qdd_d`` (K, N) and ``r_d`` (K, 2 or 3), ``task_error`` (K,) (m); ``integral`` (K, N) for PID; ``tau_cmd``
        (K, N) when torques are limited. Meta: ``integrator, dt, control_dt, n_substeps, controller,
        compiled, engine`` (``"compiled"`` or ``"python"``), ``engine_reason`` (why Python, e.g. ``"MyPD
        overrides torque()"``), ``wall_time_s, compile_time_s, success, message, warnings, record_every``,
        ``saturated_fraction`` (with limits),
        ``energy_drift_rel`` (every run without friction: ``max |E - E(0) - W| / E_ref`` with ``W`` the
        exactly known work of the held torques, so it measures the integration error; see
        :func:`peintre.metrics.control.energy_drift_rel`), ``sigma_min_min`` (task-space controllers: the
        smallest singular value of the tip Jacobian the law inverts, at ``q_d`` for two layers, at ``q``
        for one). ``warnings`` include torque saturation, a singular Jacobian and joints outside their
        limits (which the simulation does not enforce).

    Raises
    ------
    SimulationDiverged
        NaN, inf, ``|x| > max_abs`` in q, qd, qdd or tau, or an energy blow-up; carries the partial
        Result up to the last healthy sample, the time, the variable and the joint.
    IntegrationFailed
        An adaptive solver failed (with its message and the partial Result).
    peintre.simulation.guard.ControllerFailed
        A Python controller raised (wrapped with the time and the partial Result) or returned a wrong
        shape.

    Notes
    -----
    ``M(q) qdd + C(q, qd) qd + G(q) + tau_f(qd) = tau_k`` on ``[t_k, t_k + control_dt)``, ``tau_k =
    sat(u(t_k, q_k, qd_k))``. RK4: ``x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)``; semi-implicit Euler:
    ``qd+ = qd + h qdd, q+ = q + h qd+``; Euler: ``q+ = q + h qd, qd+ = qd + h qdd``.

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> res = peintre.simulate(arm, [0.0, 0.0, 0.0, 0.0], None, 0.01)
    >>> res.n_samples, bool(res.q[-1, 0] < 0)
    (11, True)
    """
    t_start = run_clock()
    check_chain(arm)
    n = arm.n
    q0a = np.ascontiguousarray(finite_vector(q0, n, "q0"))
    qd0a = np.zeros(n) if qd0 is None else np.ascontiguousarray(finite_vector(qd0, n, "qd0"))
    duration = positive_scalar(duration, "duration")
    dt = positive_scalar(dt, "dt")
    integrator = check_integrator(integrator)
    rtol = positive_scalar(rtol, "rtol")
    atol = positive_scalar(atol, "atol")
    max_abs = positive_scalar(max_abs, "max_abs")
    check_start(arm, q0a, qd0a, sensor_noise, max_abs)
    e_ref = energy_ref(arm)
    e_lim = positive_scalar(energy_ratio, "energy_ratio") * (e_ref if e_ref > 0 else 1.0)
    h, nsub, n_ticks = grid(duration, dt, control_dt)
    rec = check_record_every(record_every)
    seed = seed_value(seed)  # with or without noise: a seed 1.5 or -1 is refused, not kept for later
    check_engine(engine)
    ctrl = as_controller(controller, arm)
    check_kind(ctrl, arm)
    choice = _controller_choice(ctrl, engine, integrator, "this simulation")  # the engine rule, asked once
    pre = preflight_dynamic(arm, ctrl, q0a, duration, dt, h, nsub, n_ticks, noise=sensor_noise, choice=choice,
                            record_every=rec)  # refuses before allocating
    pre += thinning_warning(n_ticks, rec, "control ticks")
    times = np.arange(n_ticks + 1) * h
    noise = _noise(sensor_noise, seed, n_ticks + 1, n)
    P = packed(arm)
    plan = _plan(ctrl, arm, times, q0a, qd0a, engine, choice)
    spec, fn, choice = plan.spec, plan.fn, plan.choice
    label = _label(ctrl, spec)
    tau_lim = spec.tau_lim if spec is not None else np.array(arm.tau_max, dtype=float)
    adaptive = integrator in ADAPTIVE
    stop: Stop | None = None
    bar = watch("simulate", n_ticks)

    def attach(lg: Logs) -> None:
        bar.attach(lambda: lg.info[1])  # the tick the loop reached (it writes it at every tick)

    try:
        with bar:
            if choice.compiled:
                logs = _run_compiled(P, spec, noise, q0a, qd0a, n_ticks, nsub, dt, integrator, max_abs, e_lim, rec,
                                     attach)
                info = logs.info
                if info[0]:
                    stop = Stop("diverged", int(info[1]), "", VARIABLES[int(info[2])],
                                 int(info[3]) if info[3] >= 0 else None)
            elif adaptive and fn is None and _constant(spec):
                logs, stop = run_adaptive_constant(P, spec, q0a, qd0a, times, integrator, max_abs, e_lim, rtol,
                                                   atol, rec, attach)
            else:
                logs, stop = run_python(P, spec, fn, noise, q0a, qd0a, times, nsub, dt, integrator, max_abs,
                                         e_lim, rtol, atol, tau_lim, plan.state, plan.ref_acc, rec, attach)
    except ControllerRaised as err:
        partial = _result(arm, err.logs, err.k, times, spec, label, integrator, dt, h, nsub, choice, t_start,
                          False, f"controller failed at t = {err.t:g} s", noise, rec=rec)
        cause = f"{type(err.exc).__name__}: {err.exc}" if err.exc is not None else err.what
        raise ControllerFailed(
            f"the controller {label!r} failed at t = {err.t:.6g} s (sample {err.k}): {cause}",
            result=partial,
            time=err.t,
        ) from err.exc
    k_done = n_ticks + 1 if stop is None else stop.tick
    message = "completed"
    if stop is not None and stop.kind == "diverged":
        t_bad = float(times[min(stop.tick, n_ticks)])
        row = {"q": 0, "qd": 1, "tau": 2, "qdd": 3}.get(stop.variable)
        value = float(logs.fout[row, stop.joint]) if row is not None and stop.joint is not None else math.nan
        message = divergence_message(
            time=t_bad, variable=stop.variable, joint=stop.joint, value=value, max_abs=max_abs, dt=dt,
            control_dt=h, integrator=integrator, controller=label,
            energy_change=float(logs.fout[0, 0]) if stop.variable == "energy" else math.nan,
            energy_limit=e_lim,
        )
    elif stop is not None:
        message = stop.message
    res = _result(arm, logs, k_done, times, spec, label, integrator, dt, h, nsub, choice, t_start,
                  stop is None, message, noise, rtol=rtol if adaptive else None, atol=atol if adaptive else None,
                  rec=rec, held=fn is None and _constant(spec))
    record_findings(res.meta, [RunFinding("preflight", w) for w in pre])
    res = _own_record(ctrl, arm, res)
    if stop is not None and not ignore_errors:
        if stop.kind == "diverged":
            raise SimulationDiverged(message, result=res, time=float(times[min(stop.tick, n_ticks)]),
                                     variable=stop.variable, joint=stop.joint)
        raise IntegrationFailed(message, result=res)
    return res


def _result(arm: PlanarArm, logs: Logs, k: int, times: np.ndarray, spec: ControlSpec | None, label: str,
            integrator: str, dt: float, h: float, nsub: int, engine: EngineChoice, t_start: RunClock, success: bool,
            message: str, noise: np.ndarray, *, rtol: float | None = None,
            atol: float | None = None, rec: int = 1, held: bool = False) -> Result:
    """Assemble the Result of the first ``k`` ticks, recorded every ``rec`` (one Result, no copies of copies).

    ``held``: the torque is known constant over the run (the energy balance holds between recorded samples).
    """
    ticks = recorded_ticks(k - 1, rec)
    k_ticks, k = k, ticks.shape[0]  # ticks reached, rows recorded
    t_rec = times[ticks]
    q = logs.q[:k]
    d = logs.r.shape[1] // 2  # the tip's coordinates: 2 planar, 3 spatial
    r = logs.r[:k, :d]
    series: dict[str, np.ndarray] = {"energy": logs.energy[:k], "r": r}
    found: list[RunFinding] = []
    if spec is not None and spec.kind not in (ControlKind.ZERO, ControlKind.CONST):
        series["q_d"], series["qd_d"], series["qdd_d"] = (logs.ref[:k, i] for i in range(3))
        series["r_d"] = logs.r[:k, d:]
        e = series["r_d"] - r
        series["task_error"] = np.hypot(e[:, 0], e[:, 1]) if d == 2 else np.linalg.norm(e, axis=1)
    if spec is not None and spec.kind == ControlKind.PID:
        series["integral"] = logs.z[:k]
    meta: dict[str, Any] = {
        "integrator": integrator,
        "dt": dt,
        "control_dt": h,
        "n_substeps": nsub,
        "duration": float(times[-1]),
        "controller": label,
        "compiled": engine.compiled,
        "engine": engine.engine,
        "engine_reason": engine.reason,
        "engine_parts": [part.describe() for part in engine.parts],
        "success": success,
        "message": message,
        "sensor_noise": bool(noise.shape[0]),
        "record_every": rec,
        "warnings": [],
        "findings": [],
    }
    if rtol is not None:
        meta["rtol"], meta["atol"] = rtol, atol
    if np.any(np.isfinite(spec.tau_lim if spec is not None else arm.tau_max)):
        series["tau_cmd"] = logs.tcmd[:k]
        applied = max(k_ticks - 1, 1)
        meta["saturated_fraction"] = float(logs.info[4]) / applied
        meta["saturated_fraction_joint"] = (logs.sat / applied).tolist()
        if logs.info[4]:
            share = float(logs.info[4]) / applied
            found.append(RunFinding("saturation", f"torque saturated in {100.0 * share:.1f}% of the control periods",
                                    value=share))
    frictionless = not (np.any(arm.viscous) or np.any(arm.coulomb))
    if k > 1 and frictionless and (rec == 1 or held):  # the work needs every period's torque
        # E(t) - E(0) - sum tau_j^T (q_{j+1} - q_j): exact balance under a torque held over each control period
        # (zero-order hold, any controller), so what remains is integration error (metrics.energy_drift_rel)
        balance = energy_balance_k(logs.energy, logs.tau, logs.q, k)  # max |E - E(0) - W|, compiled
        meta["energy_drift_rel"] = float(balance / energy_scale(arm, logs.energy[:k]))
    two_layer = spec is not None and bool(spec.flags[1])
    if k and spec is not None and (spec.kind == ControlKind.TASK1 or two_layer):
        # the Jacobian the task-space law inverts: at the reference q_d (two layers) or the measured q (one layer)
        smin = singular_values(arm, logs.ref[:k, 0] if two_layer else q)[:, -1]
        meta["sigma_min_min"] = float(smin.min())
        if smin.min() < SINGULAR_SIGMA:
            when, share = t_rec[int(np.argmin(smin))], 100 * np.mean(smin < SINGULAR_SIGMA)
            found.append(RunFinding("singular", f"singular: sigma_min of J fell to {smin.min():.3g} at t = {when:g} s "
                                    f"(below {SINGULAR_SIGMA:g} on {share:.1f} % of the samples)", time=float(when),
                                    value=float(smin.min()), threshold=SINGULAR_SIGMA))
    found += limit_findings(arm.q_min, arm.q_max, t_rec, q)
    record_findings(meta, found)
    meta.update(t_start.meta())  # wall_time_s (the run) and compile_time_s (kernels compiled or loaded)
    # the loop's own rows, handed over: the Result takes them without a copy
    t_rec, q, qd, qdd, tau = handed_over(t_rec, q, logs.qd[:k], logs.qdd[:k], logs.tau[:k])
    handed_over(*series.values())
    return Result(t=t_rec, q=q, qd=qd, qdd=qdd, tau=tau, series=series, meta=meta,
                  arm=arm)


def _own_record(ctrl: Any, arm: PlanarArm | SpatialArm, res: Result) -> Result:
    """The Result completed by the controller's own ``record_run(arm, res) -> Result``, if it has one: a Python
    controller whose task is not in the loop's spec records its series and findings there (the spatial
    task-space controllers of :mod:`peintre.control.frame_space` and :mod:`peintre.control.frame_hqp`)."""
    record = getattr(ctrl, "record_run", None)
    return record(arm, res) if callable(record) else res


def _label(ctrl: Any, spec: ControlSpec | None) -> str:
    """The controller's name in the Result: the built-in label, or the class of a subclass that changed the law."""
    if spec is None:
        return getattr(ctrl, "__name__", type(ctrl).__name__)
    return type(ctrl).__name__ if getattr(ctrl, "engine_reason", lambda: None)() else spec.label


def _constant(spec: ControlSpec | None) -> bool:
    """True when the torque is known to be constant (built-in zero or constant torque)."""
    return spec is not None and spec.kind in (ControlKind.ZERO, ControlKind.CONST)


