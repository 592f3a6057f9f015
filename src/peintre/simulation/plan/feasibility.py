"""Whether a run can succeed: the feasibility findings (reach, joint limits, gains against the control
rate, torque limits against gravity) and :func:`decide`, which refuses or carries them.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...dynamics import gravity_vector, mass_matrix
from ...errors import Infeasible
from ...ik import workspace_radii
from ...model import PlanarArm
from .budget import allowed

__all__ = [
    "PATH_SAMPLES",
    "REACH_TOL",
    "NEAR_BOUNDARY",
    "MAX_GROWTH",
    "Severity",
    "Finding",
    "reach_findings",
    "joint_findings",
    "loop_growth",
    "gain_findings",
    "axis_finding",
    "torque_findings",
    "decide",
]

PATH_SAMPLES = 1025
#: A path point farther than this outside the annulus (in units of the reach) is out of reach.
REACH_TOL = 1e-9
#: A path point within this share of the reach of a workspace boundary runs near a singularity.
NEAR_BOUNDARY = 1e-3
#: A sampled joint loop that amplifies an error more than this over the run cannot succeed.
MAX_GROWTH = 1e3
#: Steps per second assumed for the wall-time estimate (measured on the 4-joint arm, one shared core).


class Severity(enum.Enum):
    """How bad a finding is: a ``WARNING`` runs and is carried; ``FAILED`` refuses the run."""

    WARNING = "warning"
    FAILED = "failed"


@dataclass(frozen=True)
class Finding:
    """One result of a feasibility check: which check, how bad, what it found and what to change."""

    check: str
    severity: Severity
    message: str



# -- feasibility ------------------------------------------------------------------------------------------
def _times(duration: float, samples: int = PATH_SAMPLES) -> np.ndarray:
    return np.linspace(0.0, float(duration), samples)


def reach_findings(arm: PlanarArm, path: Any, duration: float, *, orientation: float | None = None,
                   what: str = "the task path") -> list[Finding]:
    """The path ``path.evaluate(t)[0]`` against the annulus the arm reaches (base at the origin).

    Refused when a point lies outside ``[r_min, r_max]`` (with the tip angle given, the wrist point against
    the annulus of the other links), naming the share of the path out of reach and the first time; a
    warning when it comes within ``NEAR_BOUNDARY`` of the reach of a boundary (a singular arm).

    Examples
    --------
    >>> from peintre import Circle
    >>> f = reach_findings(PlanarArm.default(), Circle((0.5, 0.5), 5.0, 10.0), 10.0)
    >>> f[0].severity.value, "100.0 %" in f[0].message
    ('failed', True)
    """
    if not hasattr(path, "evaluate"):
        return []
    t = _times(duration)
    r = np.asarray(path.evaluate(t)[0], dtype=float).reshape(t.shape[0], -1)[:, :2]
    if not np.all(np.isfinite(r)):
        return [Finding("reach", Severity.FAILED, f"{what} holds non-finite points")]
    r = r - np.asarray(getattr(arm, "base_position", (0.0, 0.0)), dtype=float)  # |r - base|
    lengths, label = arm.lengths, "the tip"
    if orientation is not None and arm.n > 1:
        r = r - arm.lengths[-1] * np.array([math.cos(orientation), math.sin(orientation)])
        lengths, label = arm.lengths[:-1], f"the wrist (tip angle {orientation:g} rad)"
    lo, hi = workspace_radii(lengths)
    d = np.hypot(r[:, 0], r[:, 1])
    tol = REACH_TOL * arm.reach
    out = (d > hi + tol) | (d < lo - tol)
    if out.any():
        i = int(np.argmax(out))
        side = f"beyond the reach {hi:.4g} m" if d[i] > hi else f"inside the unreachable disc of radius {lo:.4g} m"
        return [Finding("reach", Severity.FAILED,
                        f"{what} is out of reach of {label} on {100 * out.mean():.1f} % of the run, first at t = "
                        f"{t[i]:.4g} s ({d[i]:.4g} m from the base, {side}; the arm reaches {lo:.4g} m <= |r| <= "
                        f"{hi:.4g} m); change the path (centre, radius) or the robot")]
    near = (d > hi - NEAR_BOUNDARY * arm.reach) | ((lo > 0) & (d < lo + NEAR_BOUNDARY * arm.reach))
    if near.any():
        i = int(np.argmax(near))
        return [Finding("reach", Severity.WARNING,
                        f"{what} runs along the workspace boundary (within {NEAR_BOUNDARY * arm.reach:.3g} m of it on "
                        f"{100 * near.mean():.1f} % of the run, first at t = {t[i]:.4g} s): the arm is singular there")]
    return []


def joint_findings(arm: PlanarArm, q: Any, what: str, severity: Severity, times: Any = None) -> list[Finding]:
    """Joint values ``q`` (N,) or (K, N) against the joint limits ``[q_min, q_max]``.

    Examples
    --------
    >>> arm = PlanarArm.default().replace(q_min=[-1.0] * 4, q_max=[1.0] * 4)
    >>> joint_findings(arm, [0.0, 2.0, 0.0, 0.0], "the target", Severity.FAILED)[0].message[:36]
    'the target q2 = 2 rad is outside its'
    """
    qa = np.atleast_2d(np.asarray(q, dtype=float))
    lo, hi = arm.q_min, arm.q_max
    bad = (qa < lo) | (qa > hi)
    out = []
    for j in np.nonzero(bad.any(axis=0))[0][:3]:
        i = int(np.argmax(bad[:, j]))
        when = f" at t = {float(np.asarray(times)[i]):.4g} s" if times is not None and qa.shape[0] > 1 else ""
        robots = f" (robot {i})" if times is None and qa.shape[0] > 1 else ""
        out.append(Finding("joint-limits", severity,
                           f"{what} q{j + 1} = {qa[i, j]:.4g} rad{robots}{when} is outside its limits "
                           f"[{lo[j]:g}, {hi[j]:g}] rad"
                           + ("; choose a target inside the limits" if severity is Severity.FAILED else
                              " (the simulation does not enforce the limits)")))
    return out


def loop_growth(a: float, b: float) -> float:
    """Spectral radius of the sampled PD loop on a double integrator (zero-order hold).

    With ``a = Kp h^2 / m`` and ``b = Kd h / m`` the error obeys ``x+ = A x``, ``A = [[1 - a/2, 1 - b/2],
    [-a, 1 - b]]`` (in units of h): trace ``2 - a/2 - b``, determinant ``1 - b + a/2``; it is stable iff
    ``a / 2 < b < 2`` (Jury).

    Examples
    --------
    >>> loop_growth(1e-4, 0.02) < 1, loop_growth(1e-4, 2.5) > 1
    (True, True)
    """
    tr, det = 2.0 - a / 2.0 - b, 1.0 - b + a / 2.0
    disc = tr * tr - 4.0 * det
    if disc < 0.0:  # a complex pair: |lambda|^2 = det
        return math.sqrt(det)
    root = math.sqrt(disc)
    return max(abs(tr + root), abs(tr - root)) / 2.0


def gain_findings(arm: PlanarArm, kp: Any, kd: Any, h: float, n_ticks: int, q: Any, *, unit: bool = False,
                  label: str = "the controller", tau_lim: Any = np.inf) -> list[Finding]:
    """Joint gains against the control period ``h``: the stiffness rule of the sampled loop.

    Each joint is taken as a double integrator of inertia ``m_i = M_ii(q)`` (never less than the effective
    inertia ``1 / (M^-1)_ii`` it shows with the other joints free, so the most stable reading; 1 for
    computed torque, ``unit``) under a PD held over ``h``. Refused when
    an error grows more than ``MAX_GROWTH`` times over the run (``rho^K``); a warning when the loop is
    unstable but slower, or when ``Kd h / m >= 0.5`` (the design rule ``2 zeta omega h << 1`` broken), and
    on a joint with a finite torque limit (saturation bounds the growth the linear rule predicts).

    Examples
    --------
    >>> arm = PlanarArm.default()
    >>> [f.severity.value for f in gain_findings(arm, [1e4, 5e3, 2500, 1250], [500, 250, 125, 62.5], 1e-3,
    ...                                          1000, [0.0] * 4)]
    ['failed']
    """
    n = arm.n
    lim, kp, kd = (np.resize(np.asarray(x, dtype=float), n).tolist() for x in (tau_lim, kp, kd))
    m = [1.0] * n if unit else np.diag(mass_matrix(arm, np.asarray(q, dtype=float))).tolist()
    return [f for j in range(n) if (f := axis_finding(f"{label} on joint {j + 1}", kp[j], kd[j], m[j], h, n_ticks,
                                                      limited=math.isfinite(lim[j]))) is not None]


def axis_finding(where: str, kp: float, kd: float, m: float, h: float, n_ticks: int, *,
                 limited: bool = False) -> Finding | None:
    """The stiffness rule for one axis ``m e'' + Kd e' + Kp e = 0`` under a PD held over ``h`` (see
    :func:`gain_findings`); None when the sampled loop is well inside its stable region.

    Examples
    --------
    >>> axis_finding("the law", 100.0, 20.0, 1.0, 1e-3, 1000) is None
    True
    """
    a, b = kp * h * h / m, kd * h / m
    rho = loop_growth(a, b)
    growth = n_ticks * math.log(rho) if rho > 0 else -math.inf
    inertia = "" if m == 1.0 else f" against the inertia {m:.3g} kg m^2"
    what = (f"{where}: Kp = {kp:.4g}, Kd = {kd:.4g}{inertia} at control_dt = {h:g} s gives Kd h / m = {b:.3g}, "
            f"Kp h^2 / m = {a:.3g}")
    if rho > 1 and growth > math.log(MAX_GROWTH) and not limited:
        return Finding("gains", Severity.FAILED,
                       f"{what}: the sampled loop is unstable (an error grows {rho:.3g} times per period; stable "
                       f"needs Kp h / 2 < Kd < 2 m / h); {_gain_remedy(kp, kd, m)}")
    if rho > 1 or b >= 0.5:
        return Finding("gains", Severity.WARNING,
                       f"{what}: the sampled loop is {'slowly unstable' if rho > 1 else 'near its limit'} (the "
                       "design rule wants 2 zeta omega h << 1): the response is not the continuous one")
    return None


def _gain_remedy(kp: float, kd: float, m: float) -> str:
    if kd <= 0:
        return "add damping (Kd > Kp h / 2) or lower Kp"
    hmax = min(2 * m / kd, 2 * kd / kp if kp > 0 else math.inf)
    return f"use control_dt < {hmax:.3g} s (and dt with it) or smaller gains"


def torque_findings(arm: PlanarArm, tau_lim: Any, q0: Any, q_target: Any = None) -> list[Finding]:
    """Torque limits against the gravity torque ``|G(q)|`` at the start (a warning: the arm sags first)
    and at a regulation target (refused: the target cannot be held)."""
    lim = np.broadcast_to(np.asarray(tau_lim, dtype=float), (arm.n,))
    if not np.isfinite(lim).any():
        return []
    out = []
    for q, what, sev in ((q0, "at the start", Severity.WARNING), (q_target, "at the target", Severity.FAILED)):
        if q is None:
            continue
        g = np.abs(gravity_vector(arm, np.asarray(q, dtype=float)))
        bad = np.nonzero(g > lim * (1 + 1e-9))[0]
        if bad.size:
            j = int(bad[np.argmax(g[bad] / lim[bad])])
            tail = ("; the target cannot be held: raise tau_max or choose another target" if sev is Severity.FAILED
                    else ": the arm sags before the controller can act (torque saturated from the start)")
            out.append(Finding("torque", sev, f"gravity {what} needs |G{j + 1}| = {g[j]:.4g} N m on joint {j + 1}, "
                                              f"beyond its limit {lim[j]:.4g} N m{tail}"))
    return out


def decide(findings: Sequence[Finding], *, what: str = "run") -> list[str]:
    """Raise :class:`~peintre.errors.Infeasible` naming every refusal; return the warnings' messages."""
    ok = allowed()
    findings = [Finding(f.check, Severity.WARNING, f"{f.message} (allowed on purpose: run anyway)")
                if f.severity is Severity.FAILED and f.check in ok else f for f in findings]
    failed = [f for f in findings if f.severity is Severity.FAILED]
    if failed:
        reasons = "; ".join(f.message for f in failed)
        raise Infeasible(f"refused: this {what} cannot succeed: {reasons}. To run it anyway on purpose: "
                         f"--allow-infeasible (Python: peintre.simulation.plan.allow({failed[0].check!r}))",
                         findings=tuple(failed) + tuple(f for f in findings if f not in failed), key=failed[0].check)
    return [f.message for f in findings]

