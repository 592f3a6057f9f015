"""The reading: sentences written from the measured metrics, stating only numbers that are on the page.

Every qualitative word is tied to a threshold below (module constants, tested): "holds the circle" means
a tip error at most :data:`HOLD_TOL` over the second half, "removes" an error below :data:`REMOVED_TOL`,
"conserved" a relative drift below :data:`CONSERVED_REL`, "gracefully" a largest joint error under an
unknown payload at most :data:`GRACEFUL_RAD`. Runs whose integration warned (:func:`integration_warning`)
are quoted only through the metrics that do not depend on the step (:data:`ROBUST_AFTER_WARNING`), and
runs are compared only when they share their start.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence

from ..metrics.catalogue import MET_DEFINITION
from ..metrics.resolution import LOST_TOL
from .runner import ExperimentReport

__all__ = ["reading_for", "integration_warning", "HOLD_TOL", "REMOVED_TOL", "CONSERVED_REL", "GRACEFUL_RAD",
           "REST_TOL", "MOVES_TOL", "ROBUST_AFTER_WARNING", "word_hold", "word_graceful"]

#: "holds the circle": tip error over the second half at most this (m).
HOLD_TOL = 1e-6
#: "removes" / "reaches exactly": a final joint error below this (rad).
REMOVED_TOL = 1e-6
#: "conserved": a relative energy drift below this.
CONSERVED_REL = 1e-6
#: "degrades gracefully": the largest joint error with the unknown payload at most this (rad, about 3 degrees).
GRACEFUL_RAD = 0.05
#: "stays at rest": the largest distance from q* at most this (rad).
REST_TOL = 1e-9
#: "moves": the largest distance from q0 above this (rad).
MOVES_TOL = 1e-3
#: Metrics that do not depend on the step after an integration warning. ik-augmented-conflict, measured at
#: dt = 2e-3, 1e-3, 5e-4, 2.5e-4 s: task_lost_fraction 0.317, 0.288, 0.292, 0.297, while cond(J_A) read
#: 2.8e4 .. 1.7e5 and the largest joint speed 5.5e3 .. 4.2e4 rad/s.
ROBUST_AFTER_WARNING = ("task_lost_fraction",)

_BAND = re.compile(r"^band_fraction_q\d+(_q\d+)*$")


def integration_warning(rep: ExperimentReport) -> tuple[str, float | None] | None:
    """The run's finding that its integration is unreliable (kind ``"unreliable-integration"`` of
    ``meta["findings"]``, see :class:`peintre.results.RunFinding`): its message and time; ``None`` without one.

    Examples
    --------
    >>> r = ExperimentReport("a", "a", "p", "", "", {}, "ok", meta={"findings": [
    ...     {"kind": "unreliable-integration", "message": "q3 moved 4.39 rad in one step", "time": 5.129}]})
    >>> integration_warning(r)
    ('q3 moved 4.39 rad in one step', 5.129)
    """
    for f in rep.meta.get("findings") or []:
        if f.get("kind") == "unreliable-integration":
            return str(f.get("message", "")), f.get("time")
    return None


def word_hold(err: float) -> str:
    """``"holds the circle"`` when ``err <= HOLD_TOL`` m, else ``"follows the circle"`` (the number says how well).

    Examples
    --------
    >>> word_hold(1e-9), word_hold(1e-3)
    ('holds the circle', 'follows the circle')
    """
    return "holds the circle" if err <= HOLD_TOL else "follows the circle"


def word_graceful(err: float) -> str:
    """``"degrades gracefully"`` when the payload's largest joint error is at most ``GRACEFUL_RAD``.

    Examples
    --------
    >>> word_graceful(0.01), word_graceful(0.18)
    ('degrades gracefully', 'degrades markedly')
    """
    return "degrades gracefully" if err <= GRACEFUL_RAD else "degrades markedly"


def _rep(reports: Sequence[ExperimentReport], key: str) -> ExperimentReport | None:
    for r in reports:
        if r.id == key and r.ok:
            return r
    for r in reports:
        if r.name == key and r.ok and r.id == r.name:
            return r
    return None


def _m(reports: Sequence[ExperimentReport], key: str, metric: str) -> float | None:
    """A metric of the run ``key`` (an id, or the name of the run whose id is its name); ``None`` if absent.

    A run with an integration warning yields only its :data:`ROBUST_AFTER_WARNING` metrics.
    """
    r = _rep(reports, key)
    if r is None:
        return None
    if integration_warning(r) and metric not in ROBUST_AFTER_WARNING:
        return None
    v = r.metrics.get(metric)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _band(reports: Sequence[ExperimentReport], key: str) -> float | None:
    """The run's band metric, whichever joints it names (``band_fraction_q1_q4`` on the 4-joint arm)."""
    r = _rep(reports, key)
    names = sorted(k for k in (r.metrics if r else {}) if _BAND.match(k))
    return _m(reports, key, names[0]) if names else None


def _angle(x: float) -> str:
    """An angle as the study writes it: ``0``, ``π/2``, ``π/3``, ... when it is one, else its value in rad."""
    for den in (1, 2, 3, 4, 6):
        k = x * den / math.pi
        if abs(k - round(k)) < 1e-9:
            k = int(round(k))
            if k == 0:
                return "0"
            num = "π" if abs(k) == 1 else f"{abs(k)}π"
            return ("-" if k < 0 else "") + (num if den == 1 else f"{num}/{den}")
    return f"{x:.3g} rad"


def _targets(reports: Sequence[ExperimentReport], key: str, default: str) -> str:
    """``"q4 = π/2, q1 = π/3"``: the joint targets the run ``key`` ran with (``default`` when it records none)."""
    r = _rep(reports, key)
    ps = r.parameters if r is not None else {}
    joints, values = ps.get("target_joints"), ps.get("targets")
    if not joints or not values or len(joints) != len(values):
        return default
    return ", ".join(f"q{int(j) + 1} = {_angle(float(v))}" for j, v in zip(joints, values, strict=True))


def _band_joints(reports: Sequence[ExperimentReport], key: str) -> str:
    """``"q1 and q4"``: the joints of the run's band (its ``band_joints``)."""
    r = _rep(reports, key)
    joints = (r.parameters if r is not None else {}).get("band_joints") or [0, 3]
    names = [f"q{int(j) + 1}" for j in joints]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + f" and {names[-1]}"


def _same_start(reports: Sequence[ExperimentReport], starts: dict[str, tuple] | None, a: str, b: str) -> bool:
    if starts is None:
        return True
    ra, rb = _rep(reports, a), _rep(reports, b)
    return ra is not None and rb is not None and starts.get(ra.id) == starts.get(rb.id)


def _redundancy(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    return _plan(rs, starts) + _projection(rs, starts) + _augmentation(rs, starts) + _priority(rs, starts)


def _plan(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    """The plan's drift (RK4, explicit Euler, the course report's discrete update)."""
    out = []
    plan, plan_e = _m(rs, "ik-plan", "drift_max"), _m(rs, "ik-plan", "drift_max_check")
    if plan is not None:
        txt = f"Planning with K = 0 from a start on the circle: the RK4 plan drifts by {plan:.2g} m over one turn"
        if plan_e is not None:
            txt += f", the same plan integrated with explicit Euler at the same step by {plan_e:.2g} m"
        disc = _m(rs, "ik-plan", "drift_max_discrete")
        if disc is not None:
            txt += f"; the course report's discrete update every second misses the circle by up to {disc:.2g} m"
        out.append(txt + ".")
    return out


def _projection(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    """The pseudo-inverse and the null-space projection: tracking and the time in the joint band."""
    out = []
    pinv_band, ns_band = _band(rs, "ik-pinv"), _band(rs, "ik-nullspace")
    pinv_err = _m(rs, "ik-pinv", "task_error_max_tracking")
    if pinv_err is not None:
        out.append(f"The pseudo-inverse {word_hold(pinv_err)} ({pinv_err:.2g} m over the second half)"
                   + (f"; {_band_joints(rs, 'ik-pinv')} are both in the ±10° band on {100 * pinv_band:.0f} % of the "
                      "samples."
                      if pinv_band is not None else "."))
    if ns_band is not None:
        ns_err = _m(rs, "ik-nullspace", "task_error_max_tracking")
        cmp = ""
        if pinv_band is not None and _same_start(rs, starts, "ik-pinv", "ik-nullspace"):
            cmp = f" (pseudo-inverse from the same start: {100 * pinv_band:.0f} %)"
        out.append(f"Projecting the joint-range gradient into the null space keeps them in the band on "
                   f"{100 * ns_band:.0f} % of the samples{cmp}"
                   + (f" and {word_hold(ns_err)} ({ns_err:.2g} m over the second half)." if ns_err is not None
                      else "."))
    return out


def _augmentation(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    """Task augmentation, with compatible then conflicting targets."""
    out = []
    aug = _m(rs, "ik-augmented", "task_error_max_tracking")
    if aug is not None:
        out.append(f"Augmentation with the compatible targets ({_targets(rs, 'ik-augmented', 'q4 = π/2, q1 = π/3')}) "
                   f"{word_hold(aug)} "
                   f"({aug:.2g} m over the second half).")
    conflict = _rep(rs, "ik-augmented-conflict")
    if conflict is not None:
        lost = _m(rs, "ik-augmented-conflict", "task_lost_fraction")
        warned = integration_warning(conflict)
        txt = (f"With the conflicting targets ({_targets(rs, 'ik-augmented-conflict', 'q4 = π/2, q1 = 0')}) "
               "stacked in J_A")
        if lost is not None:
            txt += (f" the tip is more than {100 * LOST_TOL:g} cm off the circle on {100 * lost:.0f} % of the second "
                    "half")
        if warned:
            when = f" at t = {warned[1]:g} s" if warned[1] is not None else ""
            txt += (f"; the run warned{when} that its integration is unreliable, so its other numbers (condition "
                    "number, joint speed) depend on the step and are not quoted here")
        out.append(txt + ".")
    return out


def _priority(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    """Task priority with the conflicting targets, and damped least squares."""
    out = []
    pr = _m(rs, "ik-priority", "task_error_max_tracking")
    if pr is not None:
        f2, f3 = _m(rs, "ik-priority", "level2_fraction_met"), _m(rs, "ik-priority", "level3_fraction_met")
        s3 = _m(rs, "ik-priority", "sigma_min_level3")
        txt = f"Task priority with the same conflicting tasks {word_hold(pr)} ({pr:.2g} m over the second half)"
        if f2 is not None and f3 is not None:
            second, third = (_targets(rs, "ik-priority", "q4 = π/2, q1 = 0").split(", ") + ["", ""])[:2]
            txt += (f"; {second} is met on {100 * f2:.0f} % and {third} on {100 * f3:.0f} % of the window "
                    f"({MET_DEFINITION})")
        if s3 is not None:
            txt += f"; the matrix inverted at level 3 reaches σ_min = {s3:.2g}"
        out.append(txt + ".")
    dls_v, dls_e = _m(rs, "ik-dls", "joint_speed_max"), _m(rs, "ik-dls", "task_error_max_tracking")
    if dls_v is not None and dls_e is not None:
        other = "" if _same_start(rs, starts, "ik-dls", "ik-pinv") else " (from the stretched, singular pose: " \
                                                                         "another start than the runs above)"
        out.append(f"Damped least squares{other}: joint speed at most {dls_v:.3g} rad/s, and it {word_hold(dls_e)} "
                   f"({dls_e:.2g} m over the second half).")
    return out


def _dynamics(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    out = []
    e = _m(rs, "free-fall", "energy_drift_rel")
    if e is not None:
        word = "conserved" if e <= CONSERVED_REL else "not conserved"
        out.append(f"Released from rest with zero torque, the total energy is {word}: relative drift {e:.2g} "
                   f"(threshold {CONSERVED_REL:g}; a check of M, C, G and the integrator together).")
    s, mv = _m(rs, "constant-torque", "static_drift"), _m(rs, "constant-torque", "motion_from_q0")
    if s is not None:
        rest = "stays at rest" if s <= REST_TOL else "drifts"
        txt = f"With τ = G(q*) applied at q* the arm {rest} (largest |q − q*| = {s:.2g} rad)"
        if mv is not None:
            txt += ("; from q0 the same torque " + ("moves it" if mv > MOVES_TOL else "barely moves it")
                    + f" ({mv:.3g} rad away)")
        out.append(txt + ".")
    return out


def _course(rs: Sequence[ExperimentReport], name: str, metric: str, unit: str) -> str:
    r = _rep(rs, f"{name}-course-gains")
    v = _m(rs, f"{name}-course-gains", metric)
    if r is None or v is None:
        return ""
    dt = r.meta.get("control_dt")
    rate = f" at {1 / float(dt):g} Hz" if isinstance(dt, (int, float)) and dt > 0 else ""
    return f"with the course's gains{rate}: {v:.2g} {unit}"


def _then(course: str) -> str:
    return f"; {course}." if course else "."


def _rate(rs: Sequence[ExperimentReport], key: str) -> str:
    r = _rep(rs, key)
    dt = r.meta.get("control_dt") if r else None
    return f" at {1 / float(dt):g} Hz" if isinstance(dt, (int, float)) and dt > 0 else ""


def _regulation(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    out = []
    pd, pid, pdg = (_m(rs, n, "steady_state_error") for n in ("reg-pd", "reg-pid", "reg-pd-gravity"))
    if pd is not None:
        pred = _m(rs, "reg-pd", "steady_state_error_predicted")
        out.append(f"PD alone{_rate(rs, 'reg-pd')} ends {pd:.3g} rad from q_d"
                   + (f" (the static balance K_p e = G(q) predicts {pred:.3g} rad)" if pred is not None else "")
                   + _then(_course(rs, "reg-pd", "steady_state_error", "rad")))
    for name, v, what in (("reg-pid", pid, "The integral action of PID"), ("reg-pd-gravity", pdg, "PD + G(q)")):
        if v is not None:
            word = "removes it" if v <= REMOVED_TOL else "reduces it"
            out.append(f"{what} {word} ({v:.2g} rad; threshold {REMOVED_TOL:g} rad)"
                       + _then(_course(rs, name, "steady_state_error", "rad")))
    return out


def _tracking(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    names = ("track-pd-gravity", "track-pd-ffw", "track-computed-torque")
    vals = [(n, v) for n in names if (v := _m(rs, n, "joint_error_max")) is not None]
    out = []
    if vals:
        best = min(vals, key=lambda x: x[1])
        txt = ", ".join(f"{n} {v:.2g} rad" for n, v in vals)
        out.append(f"Largest single-joint tracking error{_rate(rs, vals[0][0])}: {txt}; the smallest is {best[0]}'s.")
        for n, _ in vals:
            c = _course(rs, n, "joint_error_max", "rad")
            if c:
                out.append(f"{n} {c}.")
    for r in rs:
        if r.ok and r.name == "track-computed-torque-payload":
            v, exact = _m(rs, r.id, "joint_error_max"), _m(rs, r.id, "joint_error_max_exact_model")
            if v is not None:
                out.append(f"With a payload its model does not know, computed torque {word_graceful(v)}: largest "
                           f"joint error {v:.2g} rad (threshold {GRACEFUL_RAD:g} rad)"
                           + (f", {exact:.2g} rad with the exact model." if exact is not None else "."))
    return out


def _task_space(rs: Sequence[ExperimentReport], starts: dict[str, tuple] | None) -> list[str]:
    out = []
    for n in ("task-space-two-layer", "task-space-one-layer"):
        e, w = _m(rs, n, "task_error_max"), _m(rs, n, "wall_time_s")
        if e is not None:
            c = _m(rs, n, "compile_time_s")
            out.append(f"{n}: the simulated robot draws the circle with a tip error of at most {e:.2g} m"
                       + (f"; the 10 s turn ran in {1000 * w:.0f} ms of wall time" if w is not None else "")
                       + (f" (plus {c:.2g} s of compilation)" if c is not None else "")
                       + ".")
    c = _course(rs, "task-space-two-layer", "task_error_max", "m")
    if c:
        out.append(f"task-space-two-layer {c}.")
    return out


_READERS: dict[str, Callable[[Sequence[ExperimentReport], dict[str, tuple] | None], list[str]]] = {
    "redundancy": _redundancy,
    "dynamics": _dynamics,
    "regulation": _regulation,
    "tracking": _tracking,
    "task-space": _task_space,
}


def reading_for(part: str, reports: Sequence[ExperimentReport], starts: dict[str, tuple] | None = None) -> list[str]:
    """Sentences reading the metrics of one part; empty when its experiments did not run.

    Parameters
    ----------
    part : str
        The part's key.
    reports : sequence of ExperimentReport
    starts : dict, optional
        Each run's start ``q(0)`` (rounded, by id): runs are compared only when theirs are equal.
    """
    fn = _READERS.get(part)
    return fn(reports, starts) if fn else []
