"""The Python-level loops of :func:`peintre.simulate`: user controllers and the adaptive solvers.

:func:`run_python` is a callback around the compiled loop's tick: it calls the same compiled pieces as
:func:`peintre._kernels.loop.run_loop` (:func:`~peintre._kernels.loop.tick_sense`, ``tick_control`` or
the user's controller, ``tick_apply``, ``tick_advance``, ``tick_finish``) on the same work arrays, so the
plant (one forward-dynamics kernel, the articulated-body algorithm), the guard, the saturation and the
logs are those of the compiled loop, and a Python controller equal to a built-in one gives the same
Result. Only the adaptive solvers replace the fixed-step plant by scipy's ``solve_ivp`` over each period.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._kernels.codes import ControlKind, Integrator
from .._kernels.control import ControlSpec, make_scratch
from .._kernels.kinds import bind, energy_of, fd_of, tip_of, tip_size
from .._kernels.loop import (  # alike on purpose: the tick's pieces by name, as loop.py re-exports them
    NO_ANGLES,
    VARIABLES,
    LoopLogs,
    LoopParams,
    first_bad,
    loop_params,
    make_logs,
    make_stages,
    make_work,
    rhs,
    saturate,
    tick_advance,
    tick_apply,
    tick_control,
    tick_finish,
    tick_sense,
    tick_start,
)
from ..control.state import ControlState
from .integrators import ADAPTIVE
from .recording import recorded_rows

__all__ = ["Logs", "Stop", "ControllerRaised", "SCIPY_METHODS", "run_python", "run_adaptive_constant",
           "reference_rk4"]

#: scipy's names of the adaptive methods.
SCIPY_METHODS = {"dop853": "DOP853", "rk45": "RK45", "radau": "Radau", "lsoda": "LSODA"}

#: The per-sample logs of one run (the arrays the compiled loop writes).
Logs = LoopLogs


@dataclass
class Stop:
    """Why a run stopped early: ``kind`` is ``"diverged"`` or ``"integration"``."""

    kind: str
    tick: int
    message: str
    variable: str = ""
    joint: int | None = None


class ControllerRaised(Exception):
    """Internal: a Python controller failed at tick k (wrapped by :func:`peintre.simulate`)."""

    def __init__(self, k: int, t: float, exc: BaseException | None, logs: Logs, what: str = "") -> None:
        self.k, self.t, self.exc, self.logs, self.what = k, t, exc, logs, what
        super().__init__(what)


def _log_tip(P: np.ndarray, logs: Logs, row: int, k: int, q: np.ndarray, qr: np.ndarray,
             spec: ControlSpec | None, tip: np.ndarray) -> None:
    d = tip_size(P)
    tip_of(P, q, tip)
    logs.r[row, :d] = tip[:d]
    if spec is not None and spec.tref.shape[0] > 1:
        logs.r[row, 2:] = spec.tref[2 * k, 0]
    else:
        tip_of(P, qr, tip)
        logs.r[row, d:] = tip[:d]


def _neutral_spec(P: np.ndarray, n: int, tau_lim: np.ndarray) -> ControlSpec:
    """The spec of a run whose torque comes from a Python controller (its law is never called)."""
    return ControlSpec(kind=ControlKind.ZERO, gains=np.zeros((3, n)), Pm=P, jref=np.zeros((1, 3, n)),
                       tref=np.zeros((1, 3, 2)), fpar=np.zeros(8), tau_c=np.zeros(n), tau_lim=tau_lim,
                       flags=np.zeros(4, dtype=np.int64))


def _call(fn: Callable, k: int, t: float, qm: np.ndarray, qdm: np.ndarray, n: int, logs: Logs) -> np.ndarray:
    """The torque of the user's controller at tick k, checked (ControllerRaised otherwise)."""
    try:
        out = fn(t, qm, qdm)
    except Exception as exc:
        raise ControllerRaised(k, t, exc, logs) from exc
    try:
        tcmd = np.array(out, dtype=float).reshape(-1) if np.ndim(out) else np.full(n, float(out))
    except (TypeError, ValueError) as exc:
        raise ControllerRaised(k, t, exc, logs, f"returned {out!r}, not a torque array") from exc
    if tcmd.shape != (n,):
        raise ControllerRaised(k, t, None, logs, f"returned a torque of shape {np.shape(out)}, expected ({n},)")
    return tcmd


def _solve_period(p: LoopParams, W: np.ndarray, t: float, t1: float, integrator: str, rtol: float,
                  atol: float, fw: np.ndarray) -> str:
    """Integrate ``q, qd`` (and ``z``) of ``W`` over ``[t, t1]`` with ``tau`` held; returns an error or ""."""
    n = W.shape[1]
    has_z = p.kind == ControlKind.PID
    x0 = np.concatenate([W[0], W[1], W[2]] if has_z else [W[0], W[1]])
    tau, zq, zmask = W[8].copy(), W[4].copy(), W[3].copy()

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        rhs(p.P, x, tau, zq, zmask, has_z, fw, out)
        return out

    from scipy.integrate import solve_ivp  # imported when an adaptive run needs it (~0.4 s at import)

    sol = solve_ivp(f, (t, t1), x0, method=SCIPY_METHODS[integrator], rtol=rtol, atol=atol)
    if not sol.success:
        return f"{integrator} failed between t = {t:g} s and {t1:g} s: {sol.message}"
    x1 = sol.y[:, -1]
    W[0], W[1] = x1[:n], x1[n : 2 * n]
    if has_z:
        W[2] = x1[2 * n :]
    return ""


def reference_rk4(acc: Callable, k: int, h: float, qr: np.ndarray, vr: np.ndarray, ar: np.ndarray) -> None:
    """Advance the two-layer reference ``(q_d, qd_d, qdd_d)`` in place from tick ``k`` to ``k + 1`` (RK4).

    ``acc(q, qd, j)`` is the resolved acceleration with the tip reference of half-tick row ``j``; the
    stages read rows ``2k``, ``2k + 1``, ``2k + 2`` as :func:`peintre._kernels.control.reference_step` does.
    """
    v2 = vr + 0.5 * h * ar
    k2 = acc(qr + 0.5 * h * vr, v2, 2 * k + 1)
    v3 = vr + 0.5 * h * k2
    k3 = acc(qr + 0.5 * h * v2, v3, 2 * k + 1)
    v4 = vr + h * k3
    k4 = acc(qr + h * v3, v4, 2 * k + 2)
    qr += h / 6.0 * (vr + 2.0 * v2 + 2.0 * v3 + v4)
    vr += h / 6.0 * (ar + 2.0 * k2 + 2.0 * k3 + k4)
    ar[:] = acc(qr, vr, 2 * k + 2)


def run_python(P: np.ndarray, spec: ControlSpec | None, fn: Callable | None, noise: np.ndarray,
               q0: np.ndarray, qd0: np.ndarray, times: np.ndarray, nsub: int, dt: float, integrator: str,
               max_abs: float, e_lim: float, rtol: float, atol: float,
               tau_lim: np.ndarray, state: ControlState | None = None,
               ref_acc: Callable | None = None, rec: int = 1,
               attach: Callable[[Logs], None] | None = None) -> tuple[Logs, Stop | None]:
    """The ticks of ``run_loop`` driven from Python: for a callable ``fn`` and/or an adaptive integrator.

    With ``spec`` and ``fn`` both given, ``fn`` is a controller's Python law in place of the compiled one
    and ``state`` (a :class:`~peintre.control.ControlState`) is filled with this tick's reference and
    integral before each call. ``ref_acc(q, qd, j)``, if given, is the two-layer scheme's resolved
    acceleration at half-tick row ``j`` in Python: the joint reference is then integrated by
    :func:`reference_rk4` (the same RK4 at the control rate as the compiled generator). ``rec``: the rows
    of :mod:`peintre.simulation.recording` (``logs.info[1]``: the tick reached, for a progress bar);
    ``attach(logs)`` is called once the logs exist (:class:`peintre.simulation.progress.Watch`).
    """
    n = q0.shape[0]
    k_total = times.shape[0]
    adaptive = integrator in ADAPTIVE
    integ = Integrator.RK4 if adaptive else Integrator.from_label(integrator)
    P = bind(P)  # this run's workspace (a spatial model's kernels write it); a planar P is itself
    base = spec if spec is not None else _neutral_spec(P, n, tau_lim)
    base = base._replace(Pm=bind(base.Pm))
    p = loop_params(P, base, noise, k_total - 1, nsub, dt, integ, max_abs, e_lim, rec)._replace(tau_lim=tau_lim)
    logs = make_logs(recorded_rows(k_total - 1, rec), n, tip_size(P))
    if attach is not None:
        attach(logs)
    W, tip = make_work(q0, qd0)
    scratch, stages = make_scratch(n), make_stages(n)
    e0 = tick_start(p, W, scratch)
    python_ref = ref_acc is not None and bool(p.flags[1])
    if python_ref:
        W[12] = ref_acc(W[10].copy(), W[11].copy(), 0)
    en, var, joint, stop, k = e0, -1, -1, None, 0
    while k < k_total:
        t = float(times[k])
        var, joint = tick_sense(p, k, W)
        if var >= 0:
            break
        if fn is None:
            angles = tick_control(p, k, W, scratch, stages[9], tip)
        else:
            if state is not None:
                state.at(k, W[10], W[11], W[12], W[2])
            W[7] = _call(fn, k, t, W[5].copy(), W[6].copy(), n, logs)
            angles = NO_ANGLES
        var, joint, en = tick_apply(p, logs, k, W, tip, stages[9], e0, angles)
        if var >= 0:
            break
        if k == k_total - 1:
            k += 1
            break
        ref = W[10:13].copy() if python_ref else None
        tick_advance(p, k, W, scratch, stages, not adaptive)
        if ref is not None:  # the reference again, by the Python law (the compiled step's result is replaced)
            reference_rk4(ref_acc, k, nsub * dt, ref[0], ref[1], ref[2])
            W[10:13] = ref
        if adaptive:
            message = _solve_period(p, W, t, float(times[k + 1]), integrator, rtol, atol, stages[9])
            if message:
                stop = Stop("integration", k + 1, message)
                k += 1
                break
        k += 1
    tick_finish(logs, W, k, var, joint, en, e0)
    if var >= 0:
        stop = Stop("diverged", k, "", VARIABLES[var], joint if joint >= 0 else None)
    return logs, stop


def run_adaptive_constant(P: np.ndarray, spec: ControlSpec, q0: np.ndarray, qd0: np.ndarray, times: np.ndarray,
                          integrator: str, max_abs: float, e_lim: float, rtol: float,
                          atol: float, rec: int = 1,
                          attach: Callable[[Logs], None] | None = None) -> tuple[Logs, Stop | None]:
    """A constant torque with an adaptive solver: one solve over the whole run, sampled at the ticks (rows
    as :func:`run_python` writes them)."""
    n = q0.shape[0]
    P = bind(P)
    logs = make_logs(recorded_rows(times.shape[0] - 1, rec), n, tip_size(P))
    if attach is not None:
        attach(logs)
    tau = np.zeros(n)
    tcmd = spec.tau_c.copy() if spec.kind == ControlKind.CONST else np.zeros(n)
    mask = saturate(tcmd, spec.tau_lim, tau)
    fw = np.zeros((n, n + 1))
    dummy = np.zeros(n)
    tip = np.zeros(3)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        rhs(P, x, tau, dummy, dummy, False, fw, out)
        return out

    from scipy.integrate import solve_ivp  # imported when an adaptive run needs it (~0.4 s at import)

    sol = solve_ivp(f, (float(times[0]), float(times[-1])), np.concatenate([q0, qd0]),
                    method=SCIPY_METHODS[integrator], t_eval=times, rtol=rtol, atol=atol)
    m = sol.y.shape[1]
    stop = None if sol.success else Stop("integration", m, f"{integrator} failed before t = "
                                         f"{float(times[min(m, len(times) - 1)]):g} s: {sol.message}")
    ke, pe = energy_of(P, q0, qd0)
    e0 = ke + pe
    qdd = np.zeros(n)
    for k in range(m):
        q = np.ascontiguousarray(sol.y[:n, k])
        qd = np.ascontiguousarray(sol.y[n:, k])
        for var, arr in ((0, q), (1, qd)):
            b = first_bad(arr, max_abs)
            if b >= 0:
                return logs, Stop("diverged", k, "", VARIABLES[var], b)
        fd_of(P, q, qd, tau, fw, qdd)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            return logs, Stop("diverged", k, "", "qdd", b)
        ke, pe = energy_of(P, q, qd)
        if not abs(ke + pe - e0) <= e_lim:
            logs.fout[0, 0] = ke + pe - e0
            return logs, Stop("diverged", k, "", "energy", None)
        row = (k + rec - 1) // rec
        logs.q[row], logs.qd[row], logs.qdd[row], logs.tau[row], logs.tcmd[row] = q, qd, qdd, tau, tcmd
        logs.energy[row] = ke + pe
        logs.info[1] = k
        _log_tip(P, logs, row, k, q, dummy, None, tip)
        if mask and k < len(times) - 1:
            logs.info[4] += 1
            logs.sat += np.array([(mask >> i) & 1 for i in range(n)], dtype=np.int64)
    logs.info[1] = m
    return logs, stop
