"""Forward-dynamics simulation with a controller: :func:`simulate` and :func:`simulate_batch`.

The plant ``M(q) qdd + C(q, qd) qd + G(q) + tau_f(qd) = tau`` is integrated with steps of ``dt``; the
controller runs every ``control_dt`` (a multiple of ``dt``) and its torque is held in between
(zero-order hold). Built-in controllers (:mod:`peintre.control`) run inside one compiled loop; a user's
Python callable ``controller(t, q, qd) -> tau`` runs in a Python loop around the same compiled plant
step, with the same semantics and the same Result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .._kernels import energy_k, forward_dynamics_k, packed
from .._validate import finite_vector, joint_array, positive_scalar
from ..control import ConstantTorque
from ..control._law import KIND_CONST, KIND_PID, KIND_ZERO, WORK_ROWS, ControlSpec, control_law
from ..control._law import reference_step as _reference_step
from ..control._law import resolve_acc_k as _resolve_acc_k
from ..errors import ConfigError, IntegrationFailed, ShapeError, SimulationDiverged
from ..kinematics import forward_kinematics
from ..metrics.dynamic import energy_drift_rel, energy_ref
from ..model import PlanarArm
from ..results import Result
from ._loop import (
    INTEGRATOR_CODES,
    STAGE_ROWS,
    VARIABLES,
    integral_mask,
    plant_advance,
    rhs,
    run_batch,
    run_loop,
    saturate,
)
from .guard import ENERGY_RATIO, MAX_ABS, ControllerFailed, divergence_message, first_bad
from .integrators import ADAPTIVE, check_integrator

__all__ = ["simulate", "simulate_batch", "BatchResult", "DEFAULT_CONTROL_DT"]

#: scipy's names of the adaptive methods.
_SCIPY_METHODS = {"dop853": "DOP853", "rk45": "RK45", "radau": "Radau", "lsoda": "LSODA"}

#: Default control period (s): 1 kHz.
DEFAULT_CONTROL_DT = 1e-3


def _grid(duration: float, dt: float, control_dt: float | None) -> tuple[float, int, int]:
    """(control period h, substeps per period, number of periods)."""
    if control_dt is None:
        h = DEFAULT_CONTROL_DT if dt <= DEFAULT_CONTROL_DT else dt
    else:
        h = positive_scalar(control_dt, "control_dt")
    nsub = int(round(h / dt))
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


def _as_spec(controller: Any, arm: PlanarArm, times: np.ndarray, q0: np.ndarray, qd0: np.ndarray) -> Any:
    """A ControlSpec for built-in controllers (and constants), or the callable itself."""
    if controller is None:
        return ConstantTorque(np.zeros(arm.n)).spec(arm, times, q0, qd0)
    if hasattr(controller, "spec"):
        return controller.spec(arm, times, q0, qd0)
    if callable(controller):
        return controller
    try:
        const = ConstantTorque(controller)
    except (ShapeError, ValueError, TypeError) as exc:
        raise ConfigError(
            f"expected None, a torque array, a peintre.control controller or a callable "
            f"controller(t, q, qd) -> tau, got {controller!r}",
            key="controller",
        ) from exc
    return const.spec(arm, times, q0, qd0)


class _Logs:
    """Preallocated per-sample logs of one run."""

    def __init__(self, k: int, n: int) -> None:
        self.q = np.zeros((k, n))
        self.qd = np.zeros((k, n))
        self.qdd = np.zeros((k, n))
        self.tau = np.zeros((k, n))
        self.tcmd = np.zeros((k, n))
        self.energy = np.zeros(k)
        self.ref = np.zeros((k, 3, n))
        self.z = np.zeros((k, n))
        self.sat = np.zeros(n, dtype=np.int64)
        self.info = np.zeros(5, dtype=np.int64)
        self.fout = np.zeros((4, n))


@dataclass
class _Stop:
    """Why a run stopped early."""

    kind: str  # "diverged" | "integration"
    tick: int
    message: str
    variable: str = ""
    joint: int | None = None


def _run_compiled(P: np.ndarray, spec: ControlSpec, noise: np.ndarray, q0: np.ndarray, qd0: np.ndarray,
                  n_ticks: int, nsub: int, dt: float, integrator: str, max_abs: float, e_lim: float) -> _Logs:
    n = q0.shape[0]
    logs = _Logs(n_ticks + 1, n)
    run_loop(P, spec.kind, spec.gains, spec.Pm, spec.jref, spec.tref, spec.fpar, spec.tau_c, spec.tau_lim,
             spec.flags, noise, q0, qd0, n_ticks, nsub, dt, INTEGRATOR_CODES[integrator], max_abs, e_lim, 1, 1,
             logs.q, logs.qd, logs.qdd, logs.tau, logs.tcmd, logs.energy, logs.ref, logs.z, logs.sat,
             logs.info, logs.fout)
    return logs


def _run_python(P: np.ndarray, spec: ControlSpec | None, fn: Callable | None, noise: np.ndarray,
                q0: np.ndarray, qd0: np.ndarray, times: np.ndarray, nsub: int, dt: float, integrator: str,
                max_abs: float, e_lim: float, rtol: float, atol: float,
                tau_lim: np.ndarray) -> tuple[_Logs, _Stop | None]:
    """The same loop as :func:`run_loop`, in Python: for callables and for the adaptive solvers."""
    n = q0.shape[0]
    k_total = times.shape[0]
    h = times[1] - times[0]
    logs = _Logs(k_total, n)
    q, qd, z = q0.copy(), qd0.copy(), np.zeros(n)
    zmask, zq = np.ones(n), np.zeros(n)
    tau, qdd, tcmd = np.zeros(n), np.zeros(n), np.zeros(n)
    ref = np.zeros((3, n))
    w = np.zeros((WORK_ROWS, max(n, 2)))
    s = np.zeros((STAGE_ROWS, n))
    fw = np.zeros((n, n + 1))
    adaptive = integrator in ADAPTIVE
    integ = INTEGRATOR_CODES.get(integrator, 0)
    has_z = spec is not None and spec.kind == KIND_PID
    two_layer = spec is not None and bool(spec.flags[1])
    aw = int(spec.flags[0]) if spec is not None else 0
    if two_layer:
        ref[0], ref[1] = q0, qd0
        _resolve_acc_k(spec.Pm, ref[0], ref[1], spec.tref[0, 0], spec.tref[0, 1], spec.tref[0, 2],
                       spec.fpar[0], spec.fpar[1], spec.fpar[2], spec.fpar[3], w, ref[2])
    ke, pe = energy_k(P, q0, qd0)
    e0 = ke + pe
    stop = None

    def diverged(k: int, var: int, joint: int | None) -> _Stop:
        return _Stop("diverged", k, "", VARIABLES[var], joint)

    for k in range(k_total):
        t = float(times[k])
        if spec is not None and not two_layer:
            ref[:] = spec.jref[min(k, spec.jref.shape[0] - 1)]
        b = first_bad(q, max_abs)
        if b >= 0:
            stop = diverged(k, 0, b)
            break
        b = first_bad(qd, max_abs)
        if b >= 0:
            stop = diverged(k, 1, b)
            break
        qm = q + noise[k, :n] if noise.shape[0] else q.copy()
        qdm = qd + noise[k, n:] if noise.shape[0] else qd.copy()
        if fn is not None:
            try:
                out = fn(t, qm, qdm)
            except Exception as exc:
                logs.info[1] = k
                raise _Raised(k, t, exc, logs) from exc
            try:
                tcmd = np.array(out, dtype=float).reshape(-1) if np.ndim(out) else np.full(n, float(out))
            except (TypeError, ValueError) as exc:
                raise _Raised(k, t, exc, logs, f"returned {out!r}, not a torque array") from exc
            if tcmd.shape != (n,):
                raise _Raised(k, t, None, logs, f"returned a torque of shape {np.shape(out)}, expected ({n},)")
        else:
            control_law(spec.kind, spec.gains, spec.Pm, ref, spec.tref, spec.fpar, spec.tau_c, k, qm, qdm, z,
                        tcmd, w)
        b = first_bad(tcmd, max_abs)
        if b >= 0:
            logs.fout[2] = tcmd
            stop = diverged(k, 3, b)
            break
        mask = saturate(tcmd, tau_lim, tau)
        if mask and k < k_total - 1:
            logs.info[4] += 1
            logs.sat += np.array([(mask >> i) & 1 for i in range(n)], dtype=np.int64)
        forward_dynamics_k(P, q, qd, tau, fw, qdd)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            logs.fout[3] = qdd
            stop = diverged(k, 2, b)
            break
        ke, pe = energy_k(P, q, qd)
        en = ke + pe
        if not abs(en - e0) <= e_lim:
            logs.fout[0, 0] = en - e0
            stop = diverged(k, 4, None)
            break
        logs.q[k], logs.qd[k], logs.qdd[k], logs.tau[k], logs.tcmd[k] = q, qd, qdd, tau, tcmd
        logs.energy[k], logs.ref[k], logs.z[k] = en, ref, z
        if k == k_total - 1:
            break
        if has_z:
            integral_mask(ref, qm, tcmd, tau_lim, aw, zmask)
            zq = ref[0] - (qm - q)
        if adaptive:
            x0 = np.concatenate([q, qd, z] if has_z else [q, qd])
            tau_held = tau.copy()

            def f(_t: float, x: np.ndarray, tau_held: np.ndarray = tau_held, zq: np.ndarray = zq) -> np.ndarray:
                out = np.empty_like(x)
                rhs(P, x, tau_held, zq, zmask, has_z, fw, out)
                return out

            sol = solve_ivp(f, (t, float(times[k + 1])), x0, method=_SCIPY_METHODS[integrator], rtol=rtol,
                            atol=atol)
            if not sol.success:
                stop = _Stop("integration", k + 1, f"{integrator} failed between t = {t:g} s and "
                             f"{float(times[k + 1]):g} s: {sol.message}")
                break
            x1 = sol.y[:, -1]
            q, qd = x1[:n].copy(), x1[n : 2 * n].copy()
            if has_z:
                z = x1[2 * n :].copy()
        else:
            plant_advance(P, q, qd, z, tau, zq, zmask, has_z, nsub, dt, integ, s, fw, qdd)
        if two_layer:
            _reference_step(spec.Pm, spec.tref, k, spec.fpar, ref, h, w)
    if stop is None or stop.variable != "energy":
        logs.fout[0] = q
    logs.fout[1] = qd
    logs.info[1] = k_total if stop is None else stop.tick
    return logs, stop


class _Raised(Exception):
    """Internal: a Python controller failed at tick k."""

    def __init__(self, k: int, t: float, exc: BaseException | None, logs: _Logs, what: str = "") -> None:
        self.k, self.t, self.exc, self.logs, self.what = k, t, exc, logs, what
        super().__init__(what)


def _run_adaptive_constant(P: np.ndarray, spec: ControlSpec, q0: np.ndarray, qd0: np.ndarray,
                           times: np.ndarray, integrator: str, max_abs: float, e_lim: float, rtol: float,
                           atol: float) -> tuple[_Logs, _Stop | None]:
    """A constant torque with an adaptive solver: one solve over the whole run, sampled at the ticks."""
    n = q0.shape[0]
    logs = _Logs(times.shape[0], n)
    tau = np.zeros(n)
    tcmd = spec.tau_c.copy() if spec.kind == KIND_CONST else np.zeros(n)
    mask = saturate(tcmd, spec.tau_lim, tau)
    fw = np.zeros((n, n + 1))
    dummy = np.zeros(n)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        rhs(P, x, tau, dummy, dummy, False, fw, out)
        return out

    sol = solve_ivp(f, (float(times[0]), float(times[-1])), np.concatenate([q0, qd0]),
                    method=_SCIPY_METHODS[integrator], t_eval=times,
                    rtol=rtol, atol=atol)
    m = sol.y.shape[1]
    stop = None if sol.success else _Stop("integration", m, f"{integrator} failed before t = "
                                          f"{float(times[min(m, len(times) - 1)]):g} s: {sol.message}")
    ke, pe = energy_k(P, q0, qd0)
    e0 = ke + pe
    qdd = np.zeros(n)
    for k in range(m):
        q = np.ascontiguousarray(sol.y[:n, k])
        qd = np.ascontiguousarray(sol.y[n:, k])
        for var, arr in ((0, q), (1, qd)):
            b = first_bad(arr, max_abs)
            if b >= 0:
                return logs, _Stop("diverged", k, "", VARIABLES[var], b)
        forward_dynamics_k(P, q, qd, tau, fw, qdd)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            return logs, _Stop("diverged", k, "", "qdd", b)
        ke, pe = energy_k(P, q, qd)
        if not abs(ke + pe - e0) <= e_lim:
            logs.fout[0, 0] = ke + pe - e0
            return logs, _Stop("diverged", k, "", "energy", None)
        logs.q[k], logs.qd[k], logs.qdd[k], logs.tau[k], logs.tcmd[k] = q, qd, qdd, tau, tcmd
        logs.energy[k] = ke + pe
        if mask and k < len(times) - 1:
            logs.info[4] += 1
            logs.sat += np.array([(mask >> i) & 1 for i in range(n)], dtype=np.int64)
    logs.info[1] = m
    return logs, stop


def simulate(
    arm: PlanarArm,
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
) -> Result:
    """Simulate the arm under a controller held at the control rate (zero-order hold).

    Parameters
    ----------
    arm : PlanarArm
        The simulated robot (the plant).
    q0, qd0 : array_like, shape (N,)
        Initial joint angles (rad) and velocities (rad/s); ``qd0=None`` is at rest.
    duration : float
        Simulated time T (s), a whole number of control periods.
    dt : float, optional
        Plant step (s) of the fixed-step integrators. Default 1e-3.
    controller : None, array_like (N,), controller object or callable, optional
        ``None``: zero torque; an array: a constant torque (N m); a :mod:`peintre.control` controller
        (runs compiled); or any Python callable ``controller(t, q, qd) -> tau`` (slower path, same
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

    Returns
    -------
    Result
        ``t`` (K,) on the control grid ``t_k = k control_dt``, K = T / control_dt + 1; ``q, qd, qdd, tau``
        (K, N), ``tau`` the torque applied over ``[t_k, t_k+1)`` and ``qdd`` the acceleration just after
        ``t_k``. Series: ``energy`` (K,) (J), ``r`` (K, 2) tip (m); with a reference ``q_d, qd_d, qdd_d``
        (K, N) and ``r_d`` (K, 2), ``task_error`` (K,) (m); ``integral`` (K, N) for PID; ``tau_cmd``
        (K, N) when torques are limited. Meta: ``integrator, dt, control_dt, n_substeps, controller,
        compiled, wall_time_s, success, message, warnings``, ``saturated_fraction`` (with limits),
        ``energy_drift_rel`` (constant torque without friction).

    Raises
    ------
    SimulationDiverged
        NaN, inf, ``|x| > max_abs`` in q, qd, qdd or tau, or an energy blow-up; carries the partial
        Result up to the last healthy sample, the time, the variable and the joint.
    IntegrationFailed
        An adaptive solver failed (with its message and the partial Result).
    peintre.simulate.guard.ControllerFailed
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
    t_start = time.perf_counter()
    if not isinstance(arm, PlanarArm):
        raise ConfigError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm")
    n = arm.n
    q0a = np.ascontiguousarray(finite_vector(q0, n, "q0"))
    qd0a = np.zeros(n) if qd0 is None else np.ascontiguousarray(finite_vector(qd0, n, "qd0"))
    duration = positive_scalar(duration, "duration")
    dt = positive_scalar(dt, "dt")
    integrator = check_integrator(integrator)
    rtol = positive_scalar(rtol, "rtol")
    atol = positive_scalar(atol, "atol")
    max_abs = positive_scalar(max_abs, "max_abs")
    e_ref = energy_ref(arm)
    e_lim = positive_scalar(energy_ratio, "energy_ratio") * (e_ref if e_ref > 0 else 1.0)
    h, nsub, n_ticks = _grid(duration, dt, control_dt)
    times = np.arange(n_ticks + 1) * h
    noise = _noise(sensor_noise, seed, n_ticks + 1, n)
    P = packed(arm)
    ctrl = _as_spec(controller, arm, times, q0a, qd0a)
    spec = ctrl if isinstance(ctrl, ControlSpec) else None
    fn = None if spec is not None else ctrl
    label = spec.label if spec is not None else getattr(fn, "__name__", type(fn).__name__)
    tau_lim = spec.tau_lim if spec is not None else np.array(arm.tau_max, dtype=float)
    adaptive = integrator in ADAPTIVE
    stop: _Stop | None = None
    compiled = spec is not None and not adaptive
    try:
        if compiled:
            logs = _run_compiled(P, spec, noise, q0a, qd0a, n_ticks, nsub, dt, integrator, max_abs, e_lim)
            info = logs.info
            if info[0]:
                stop = _Stop("diverged", int(info[1]), "", VARIABLES[int(info[2])],
                             int(info[3]) if info[3] >= 0 else None)
        elif adaptive and _constant(spec):
            logs, stop = _run_adaptive_constant(P, spec, q0a, qd0a, times, integrator, max_abs, e_lim, rtol, atol)
        else:
            logs, stop = _run_python(P, spec, fn, noise, q0a, qd0a, times, nsub, dt, integrator, max_abs, e_lim,
                                     rtol, atol, tau_lim)
    except _Raised as err:
        partial = _result(arm, err.logs, err.k, times, spec, label, integrator, dt, h, nsub, False, t_start,
                          False, f"controller failed at t = {err.t:g} s", noise)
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
    res = _result(arm, logs, k_done, times, spec, label, integrator, dt, h, nsub, compiled, t_start,
                  stop is None, message, noise, rtol=rtol if adaptive else None, atol=atol if adaptive else None)
    if stop is not None and not ignore_errors:
        if stop.kind == "diverged":
            raise SimulationDiverged(message, result=res, time=float(times[min(stop.tick, n_ticks)]),
                                     variable=stop.variable, joint=stop.joint)
        raise IntegrationFailed(message, result=res)
    return res


def _result(arm: PlanarArm, logs: _Logs, k: int, times: np.ndarray, spec: ControlSpec | None, label: str,
            integrator: str, dt: float, h: float, nsub: int, compiled: bool, t_start: float, success: bool,
            message: str, noise: np.ndarray, *, rtol: float | None = None,
            atol: float | None = None) -> Result:
    """Assemble the Result of the first ``k`` samples."""
    q = logs.q[:k]
    series: dict[str, np.ndarray] = {"energy": logs.energy[:k]}
    r = forward_kinematics(arm, q) if k else np.zeros((0, 2))
    series["r"] = r
    warnings: list[str] = []
    has_ref = spec is not None and spec.kind not in (KIND_ZERO, KIND_CONST)
    task = spec is not None and spec.tref.shape[0] > 1
    if has_ref:
        series["q_d"], series["qd_d"], series["qdd_d"] = (logs.ref[:k, i] for i in range(3))
        if task:
            series["r_d"] = spec.tref[0::2, 0][:k]
        else:
            series["r_d"] = forward_kinematics(arm, logs.ref[:k, 0]) if k else np.zeros((0, 2))
        series["task_error"] = np.linalg.norm(series["r_d"] - r, axis=-1)
    if spec is not None and spec.kind == KIND_PID:
        series["integral"] = logs.z[:k]
    limited = bool(np.any(np.isfinite(spec.tau_lim if spec is not None else arm.tau_max)))
    meta: dict[str, Any] = {
        "integrator": integrator,
        "dt": dt,
        "control_dt": h,
        "n_substeps": nsub,
        "duration": float(times[-1]),
        "controller": label,
        "compiled": compiled,
        "success": success,
        "message": message,
        "sensor_noise": bool(noise.shape[0]),
    }
    if rtol is not None:
        meta["rtol"], meta["atol"] = rtol, atol
    if limited:
        series["tau_cmd"] = logs.tcmd[:k]
        applied = max(k - 1, 1)
        meta["saturated_fraction"] = float(logs.info[4]) / applied
        meta["saturated_fraction_joint"] = (logs.sat / applied).tolist()
        if logs.info[4]:
            warnings.append(
                f"torque saturated in {100.0 * logs.info[4] / applied:.1f}% of the control periods"
            )
    res = Result(t=times[:k], q=q, qd=logs.qd[:k], qdd=logs.qdd[:k], tau=logs.tau[:k], series=series,
                 meta=meta, arm=arm)
    frictionless = not (np.any(arm.viscous) or np.any(arm.coulomb))
    if k > 1 and frictionless and _constant(spec):
        meta["energy_drift_rel"] = energy_drift_rel(res)
    meta["wall_time_s"] = time.perf_counter() - t_start
    meta["warnings"] = warnings
    return res.with_meta(**meta)


def _constant(spec: ControlSpec | None) -> bool:
    """True when the torque is known to be constant (built-in zero or constant torque)."""
    return spec is not None and spec.kind in (KIND_ZERO, KIND_CONST)


@dataclass(frozen=True)
class BatchResult:
    """Results of many robots simulated together (see :func:`simulate_batch`).

    Parameters
    ----------
    t : ndarray, shape (Kr,)
        Recorded times (s) (every ``record_every`` control ticks).
    q, qd, tau : ndarray, shape (B, Kr, N)
        Joint angles, velocities and applied torques; rows after a robot's divergence are zero (see
        ``n_valid``).
    n_valid : ndarray, shape (B,)
        Number of valid recorded samples per robot.
    diverged : ndarray of bool, shape (B,)
    meta : dict
        ``integrator, dt, control_dt, record_every, wall_time_s, robot_steps_per_s, messages`` ...
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    n_valid: np.ndarray
    diverged: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def result(self, b: int, arm: PlanarArm | None = None) -> Result:
        """Robot ``b`` as a :class:`Result` (its valid samples)."""
        k = int(self.n_valid[b])
        return Result(t=self.t[:k], q=self.q[b, :k], qd=self.qd[b, :k], tau=self.tau[b, :k],
                      meta={"robot": b, **{k2: v for k2, v in self.meta.items() if k2 != "messages"}}, arm=arm)


def simulate_batch(
    arm: PlanarArm,
    q0s: Any,
    qd0s: Any,
    duration: float,
    *,
    controller: Any = None,
    dt: float = 1e-3,
    integrator: str = "rk4",
    control_dt: float | None = None,
    record_every: int = 1,
    ignore_errors: bool = False,
    max_abs: float = MAX_ABS,
    energy_ratio: float = ENERGY_RATIO,
) -> BatchResult:
    """Simulate B copies of the arm from different initial states in parallel (compiled, all cores).

    Parameters
    ----------
    arm : PlanarArm
    q0s, qd0s : array_like, shape (B, N)
        Initial states (rad, rad/s); ``qd0s=None``: at rest.
    duration : float
        Simulated time (s).
    controller : None, array_like (N,) or a built-in controller, optional
        Shared by every robot (a reference is shared too; a two-layer task-space reference is generated
        per robot from its own start). Python callables are not accepted here.
    dt, integrator, control_dt, max_abs, energy_ratio
        As for :func:`simulate` (fixed-step integrators only).
    record_every : int, optional
        Record one control tick in ``record_every`` (memory: B x K x N x 3 doubles).
    ignore_errors : bool, optional
        Return even if some robots diverged (see ``BatchResult.diverged``).

    Returns
    -------
    BatchResult

    Raises
    ------
    SimulationDiverged
        If a robot diverged (naming the first one), unless ``ignore_errors``; carries the BatchResult.

    Notes
    -----
    Each robot runs exactly the loop of :func:`simulate`; the robots are spread over the cores with
    numba's ``prange``. Throughput is reported as ``meta["robot_steps_per_s"]`` (control periods).

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> b = peintre.simulate_batch(arm, np.zeros((3, 4)), None, 0.01)
    >>> b.q.shape
    (3, 11, 4)
    """
    t_start = time.perf_counter()
    n = arm.n
    q0b = np.ascontiguousarray(joint_array(q0s, n, "q0s"), dtype=float)
    if q0b.ndim != 2:
        raise ShapeError(f"q0s: expected shape (B, {n}), got {q0b.shape}")
    qd0b = np.zeros_like(q0b) if qd0s is None else np.ascontiguousarray(joint_array(qd0s, n, "qd0s"))
    if qd0b.shape != q0b.shape:
        raise ShapeError(f"qd0s: expected shape {q0b.shape}, got {qd0b.shape}")
    duration = positive_scalar(duration, "duration")
    dt = positive_scalar(dt, "dt")
    integrator = check_integrator(integrator)
    if integrator in ADAPTIVE:
        raise ConfigError(f"simulate_batch needs a fixed-step integrator, got {integrator!r}", key="integrator")
    rec = int(record_every)
    if rec < 1:
        raise ConfigError(f"expected record_every >= 1, got {record_every!r}", key="record_every")
    h, nsub, n_ticks = _grid(duration, dt, control_dt)
    times = np.arange(n_ticks + 1) * h
    if callable(controller) and not hasattr(controller, "spec"):
        raise ConfigError("simulate_batch runs built-in controllers only; use simulate for a Python "
                          "callable", key="controller")
    spec = _as_spec(controller, arm, times, q0b[0], qd0b[0])
    nb = q0b.shape[0]
    kr = n_ticks // rec + 1
    need = 3 * nb * kr * n * 8
    if need > 4e9:
        raise ConfigError(f"the batch would record {need / 1e9:.1f} GB: raise record_every", key="record_every")
    Qb, QDb, TAUb = (np.zeros((nb, kr, n)) for _ in range(3))
    SATb = np.zeros((nb, n), dtype=np.int64)
    infos = np.zeros((nb, 5), dtype=np.int64)
    e_ref = energy_ref(arm)
    e_lim = positive_scalar(energy_ratio, "energy_ratio") * (e_ref if e_ref > 0 else 1.0)
    t_loop = time.perf_counter()
    run_batch(packed(arm), spec.kind, spec.gains, spec.Pm, spec.jref, spec.tref, spec.fpar, spec.tau_c,
              spec.tau_lim, spec.flags, q0b, qd0b, n_ticks, nsub, dt, INTEGRATOR_CODES[integrator],
              positive_scalar(max_abs, "max_abs"), e_lim, rec, Qb, QDb, TAUb, SATb, infos)
    loop_s = time.perf_counter() - t_loop
    diverged = infos[:, 0] != 0
    n_valid = np.where(diverged, (infos[:, 1] + rec - 1) // rec, kr)
    messages = []
    for b in np.nonzero(diverged)[0][:10]:
        var = VARIABLES[int(infos[b, 2])]
        j = int(infos[b, 3])
        where = f"{var}[{j}]" if j >= 0 else var
        messages.append(f"robot {b} diverged at t = {times[min(int(infos[b, 1]), n_ticks)]:.6g} s ({where}); "
                        "use a smaller dt and control_dt, or smaller gains")
    meta = {
        "integrator": integrator,
        "dt": dt,
        "control_dt": h,
        "n_substeps": nsub,
        "record_every": rec,
        "controller": spec.label,
        "n_robots": nb,
        "loop_time_s": loop_s,
        "robot_steps_per_s": nb * n_ticks / loop_s if loop_s > 0 else math.inf,
        "saturated_fraction": float(infos[:, 4].sum()) / max(nb * n_ticks, 1),
        "messages": messages,
        "wall_time_s": time.perf_counter() - t_start,
        "success": not bool(diverged.any()),
    }
    out = BatchResult(t=times[::rec], q=Qb, qd=QDb, tau=TAUb, n_valid=n_valid, diverged=diverged, meta=meta)
    if diverged.any() and not ignore_errors:
        b = int(np.nonzero(diverged)[0][0])
        raise SimulationDiverged(
            f"{int(diverged.sum())} of {nb} robots diverged; first: {messages[0]}. Partial results are in "
            "the exception's .result (BatchResult).",
            result=out,
            time=float(times[min(int(infos[b, 1]), n_ticks)]),
            variable=VARIABLES[int(infos[b, 2])],
            joint=int(infos[b, 3]) if infos[b, 3] >= 0 else None,
        )
    return out
