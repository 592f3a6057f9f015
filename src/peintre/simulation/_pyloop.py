"""The Python-level loops of :func:`peintre.simulate`: user controllers and the adaptive solvers.

They repeat :func:`peintre.simulation._loop.run_loop` step for step (same checks, same order, the same
compiled plant step, control law and saturation), so a Python controller equal to a built-in one gives
the same Result.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .._kernels import energy_k, fk_k, forward_dynamics_k
from ..control._law import KIND_CONST, KIND_PID, ControlSpec, control_law, make_scratch, reference_step
from ..control._law import resolve_acc_k as _resolve_acc_k
from ..control.state import ControlState
from ._loop import INTEGRATOR_CODES, VARIABLES, integral_mask, make_stages, plant_advance, rhs, saturate
from .guard import first_bad
from .integrators import ADAPTIVE

__all__ = ["Logs", "Stop", "ControllerRaised", "SCIPY_METHODS", "run_python", "run_adaptive_constant",
           "reference_rk4"]

#: scipy's names of the adaptive methods.
SCIPY_METHODS = {"dop853": "DOP853", "rk45": "RK45", "radau": "Radau", "lsoda": "LSODA"}


class Logs:
    """Preallocated per-sample logs of one run (the arrays the compiled loop writes)."""

    def __init__(self, k: int, n: int) -> None:
        self.q = np.zeros((k, n))
        self.qd = np.zeros((k, n))
        self.qdd = np.zeros((k, n))
        self.tau = np.zeros((k, n))
        self.tcmd = np.zeros((k, n))
        self.energy = np.zeros(k)
        self.ref = np.zeros((k, 3, n))
        self.z = np.zeros((k, n))
        self.r = np.zeros((k, 4))
        self.sat = np.zeros(n, dtype=np.int64)
        self.info = np.zeros(5, dtype=np.int64)
        self.fout = np.zeros((4, n))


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


def _log_tip(P: np.ndarray, logs: Logs, k: int, q: np.ndarray, qr: np.ndarray, spec: ControlSpec | None,
             tip: np.ndarray) -> None:
    fk_k(P, q, tip)
    logs.r[k, :2] = tip
    if spec is not None and spec.tref.shape[0] > 1:
        logs.r[k, 2:] = spec.tref[2 * k, 0]
    else:
        fk_k(P, qr, tip)
        logs.r[k, 2:] = tip


def reference_rk4(acc: Callable, k: int, h: float, qr: np.ndarray, vr: np.ndarray, ar: np.ndarray) -> None:
    """Advance the two-layer reference ``(q_d, qd_d, qdd_d)`` in place from tick ``k`` to ``k + 1`` (RK4).

    ``acc(q, qd, j)`` is the resolved acceleration with the tip reference of half-tick row ``j``; the
    stages read rows ``2k``, ``2k + 1``, ``2k + 2`` as :func:`peintre.control._law.reference_step` does.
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
               ref_acc: Callable | None = None) -> tuple[Logs, Stop | None]:
    """The loop of ``run_loop`` in Python: for a callable ``fn`` and/or an adaptive integrator.

    With ``spec`` and ``fn`` both given, ``fn`` is a controller's Python law in place of the compiled one
    and ``state`` (a :class:`~peintre.control.ControlState`) is filled with this tick's reference and
    integral before each call. ``ref_acc(q, qd, j)``, if given, is the two-layer scheme's resolved
    acceleration at half-tick row ``j`` in Python: the joint reference is then integrated by
    :func:`reference_rk4` instead of the compiled generator (the same RK4 at the control rate).
    """
    n = q0.shape[0]
    k_total = times.shape[0]
    h = float(times[1] - times[0])
    logs = Logs(k_total, n)
    q, qd, z = q0.copy(), qd0.copy(), np.zeros(n)
    zmask, zq = np.ones(n), np.zeros(n)
    tau, qdd, tcmd = np.zeros(n), np.zeros(n), np.zeros(n)
    qr, vr, ar, tip = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(2)
    v, g, J, r2, jdq, rs, vs, k2, k3, k4, acc = make_scratch(n)
    a1, qs, v2, a2, v3, a3, v4, a4, zs, fw = make_stages(n)
    adaptive = integrator in ADAPTIVE
    integ = INTEGRATOR_CODES.get(integrator, 0)
    has_z = spec is not None and spec.kind == KIND_PID
    two_layer = spec is not None and bool(spec.flags[1])
    aw = int(spec.flags[0]) if spec is not None else 0
    if two_layer and ref_acc is not None:
        qr[:], vr[:] = q0, qd0
        ar[:] = ref_acc(qr, vr, 0)
    elif two_layer:
        qr[:], vr[:] = q0, qd0
        _resolve_acc_k(spec.Pm, qr, vr, spec.tref, 0, spec.fpar[0], spec.fpar[1], spec.fpar[2], spec.fpar[3],
                       J, r2, jdq, ar)
    ke, pe = energy_k(P, q0, qd0)
    e0 = ke + pe
    stop = None
    for k in range(k_total):
        t = float(times[k])
        if spec is not None and not two_layer:
            row = spec.jref[min(k, spec.jref.shape[0] - 1)]
            qr[:], vr[:], ar[:] = row[0], row[1], row[2]
        bad = [(var, first_bad(x, max_abs)) for var, x in ((0, q), (1, qd))]
        hit = next(((var, b) for var, b in bad if b >= 0), None)
        if hit:
            stop = Stop("diverged", k, "", VARIABLES[hit[0]], hit[1])
            break
        qm = q + noise[k, :n] if noise.shape[0] else q.copy()
        qdm = qd + noise[k, n:] if noise.shape[0] else qd.copy()
        if fn is not None:
            if state is not None:
                state.at(k, qr, vr, ar, z)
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
        else:
            control_law(spec.kind, spec.gains, spec.Pm, qr, vr, ar, spec.tref, spec.fpar, spec.tau_c, k, qm, qdm, z,
                        tcmd, v, g, J, r2, jdq)
        b = first_bad(tcmd, max_abs)
        if b >= 0:
            logs.fout[2] = tcmd
            stop = Stop("diverged", k, "", "tau", b)
            break
        mask = saturate(tcmd, tau_lim, tau)
        if mask and k < k_total - 1:
            logs.info[4] += 1
            logs.sat += np.array([(mask >> i) & 1 for i in range(n)], dtype=np.int64)
        forward_dynamics_k(P, q, qd, tau, fw, qdd)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            logs.fout[3] = qdd
            stop = Stop("diverged", k, "", "qdd", b)
            break
        ke, pe = energy_k(P, q, qd)
        en = ke + pe
        if not abs(en - e0) <= e_lim:
            logs.fout[0, 0] = en - e0
            stop = Stop("diverged", k, "", "energy", None)
            break
        logs.q[k], logs.qd[k], logs.qdd[k], logs.tau[k], logs.tcmd[k] = q, qd, qdd, tau, tcmd
        logs.energy[k], logs.z[k] = en, z
        logs.ref[k, 0], logs.ref[k, 1], logs.ref[k, 2] = qr, vr, ar
        _log_tip(P, logs, k, q, qr, spec, tip)
        if k == k_total - 1:
            break
        if has_z:
            integral_mask(qr, qm, tcmd, tau_lim, aw, zmask)
            zq = qr - (qm - q)
        if adaptive:
            x0 = np.concatenate([q, qd, z] if has_z else [q, qd])
            tau_held, zq_held = tau.copy(), zq.copy()

            def f(_t: float, x: np.ndarray, tau_held: np.ndarray = tau_held, zq: np.ndarray = zq_held) -> np.ndarray:
                out = np.empty_like(x)
                rhs(P, x, tau_held, zq, zmask, has_z, fw, out)
                return out

            t1 = float(times[k + 1])
            sol = solve_ivp(f, (t, t1), x0, method=SCIPY_METHODS[integrator], rtol=rtol, atol=atol)
            if not sol.success:
                stop = Stop("integration", k + 1, f"{integrator} failed between t = {t:g} s and {t1:g} s: "
                            f"{sol.message}")
                break
            x1 = sol.y[:, -1]
            q, qd = x1[:n].copy(), x1[n : 2 * n].copy()
            if has_z:
                z = x1[2 * n :].copy()
        else:
            plant_advance(P, q, qd, z, tau, zq, zmask, has_z, nsub, dt, integ, qdd, a1, qs, v2, a2, v3, a3, v4, a4,
                          zs, fw)
        if two_layer and ref_acc is not None:
            reference_rk4(ref_acc, k, h, qr, vr, ar)
        elif two_layer:
            reference_step(spec.Pm, spec.tref, k, spec.fpar, qr, vr, ar, h, rs, vs, k2, k3, k4, acc, J, r2, jdq)
    if stop is None or stop.variable != "energy":
        logs.fout[0] = q
    logs.fout[1] = qd
    logs.info[1] = k_total if stop is None else stop.tick
    return logs, stop


def run_adaptive_constant(P: np.ndarray, spec: ControlSpec, q0: np.ndarray, qd0: np.ndarray, times: np.ndarray,
                          integrator: str, max_abs: float, e_lim: float, rtol: float,
                          atol: float) -> tuple[Logs, Stop | None]:
    """A constant torque with an adaptive solver: one solve over the whole run, sampled at the ticks."""
    n = q0.shape[0]
    logs = Logs(times.shape[0], n)
    tau = np.zeros(n)
    tcmd = spec.tau_c.copy() if spec.kind == KIND_CONST else np.zeros(n)
    mask = saturate(tcmd, spec.tau_lim, tau)
    fw = np.zeros((n, n + 1))
    dummy = np.zeros(n)
    tip = np.zeros(2)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        rhs(P, x, tau, dummy, dummy, False, fw, out)
        return out

    sol = solve_ivp(f, (float(times[0]), float(times[-1])), np.concatenate([q0, qd0]),
                    method=SCIPY_METHODS[integrator], t_eval=times, rtol=rtol, atol=atol)
    m = sol.y.shape[1]
    stop = None if sol.success else Stop("integration", m, f"{integrator} failed before t = "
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
                return logs, Stop("diverged", k, "", VARIABLES[var], b)
        forward_dynamics_k(P, q, qd, tau, fw, qdd)
        b = first_bad(qdd, max_abs)
        if b >= 0:
            return logs, Stop("diverged", k, "", "qdd", b)
        ke, pe = energy_k(P, q, qd)
        if not abs(ke + pe - e0) <= e_lim:
            logs.fout[0, 0] = ke + pe - e0
            return logs, Stop("diverged", k, "", "energy", None)
        logs.q[k], logs.qd[k], logs.qdd[k], logs.tau[k], logs.tcmd[k] = q, qd, qdd, tau, tcmd
        logs.energy[k] = ke + pe
        _log_tip(P, logs, k, q, dummy, None, tip)
        if mask and k < len(times) - 1:
            logs.info[4] += 1
            logs.sat += np.array([(mask >> i) & 1 for i in range(n)], dtype=np.int64)
    logs.info[1] = m
    return logs, stop
