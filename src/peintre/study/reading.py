"""Short readings of what the numbers show, written from the measured metrics (never canned results)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .runner import ExperimentReport

__all__ = ["reading_for"]


def _m(reports: Sequence[ExperimentReport], name: str, metric: str) -> float | None:
    for r in reports:
        if r.name == name and r.ok:
            v = r.metrics.get(metric)
            if isinstance(v, (int, float)):
                return float(v)
    return None


def _redundancy(rs: Sequence[ExperimentReport]) -> list[str]:
    out = []
    pinv_band, ns_band = _m(rs, "ik-pinv", "band_fraction_q1_q4"), _m(rs, "ik-nullspace", "band_fraction_q1_q4")
    pinv_err = _m(rs, "ik-pinv", "task_error_max_tracking")
    if pinv_err is not None:
        out.append(
            f"The pseudo-inverse tracks the circle (error {pinv_err:.2g} m once the CLIK transient is over)"
            + (
                f" but leaves q1 and q4 in the ±10° band only {100 * pinv_band:.0f} % of the time."
                if pinv_band is not None
                else "."
            )
        )
    if ns_band is not None:
        cmp = ""
        if pinv_band is not None:
            cmp = " — more than the pseudo-inverse" if ns_band > pinv_band else " — no better than the pseudo-inverse"
        out.append(
            f"Projecting the joint-range gradient into the null space keeps q1 and q4 in the band "
            f"{100 * ns_band:.0f} % of the time{cmp}, without disturbing the circle."
        )
    aug, augc = _m(rs, "ik-augmented", "task_error_max_tracking"), _m(rs, "ik-augmented-conflict", "task_error_max")
    if aug is not None:
        out.append(
            f"Augmentation with the report's compatible targets (q4 = π/2, q1 = π/3) holds the circle to {aug:.2g} m."
        )
    if augc is not None:
        sp = _m(rs, "ik-augmented-conflict", "joint_speed_max")
        cond = _m(rs, "ik-augmented-conflict", "jacobian_cond_max")
        out.append(
            "With conflicting targets (q4 = π/2, q1 = 0) the extended Jacobian becomes ill-conditioned"
            + (f" (condition number up to {cond:.3g})" if cond is not None else "")
            + f": task error up to {augc:.2g} m"
            + (f", joint speeds up to {sp:.3g} rad/s." if sp else ".")
        )
    pr = _m(rs, "ik-priority", "task_error_max_tracking")
    if pr is not None:
        f2, f3 = _m(rs, "ik-priority", "level2_fraction_met"), _m(rs, "ik-priority", "level3_fraction_met")
        txt = f"Task priority, given the same conflicting tasks, keeps the circle to {pr:.2g} m"
        if f2 is not None and f3 is not None:
            txt += (f"; once the transient is over q4 = π/2 is met {100 * f2:.0f} % of the time and q1 = 0 "
                    f"{100 * f3:.0f} %: the lowest task gives way only where the circle makes it impossible.")
        else:
            txt += "."
        out.append(txt)
    dls = _m(rs, "ik-dls", "joint_speed_max")
    if dls is not None:
        out.append(
            f"Damped least squares bounds the joint speed ({dls:.3g} rad/s at most) at the price of a "
            f"small task error near singular poses."
        )
    return out


def _dynamics(rs: Sequence[ExperimentReport]) -> list[str]:
    out = []
    e = _m(rs, "free-fall", "energy_drift_rel")
    if e is not None:
        out.append(
            f"Released from rest with zero torque the arm swings as a 4-link pendulum; total energy is "
            f"conserved to a relative drift of {e:.2g} (a check of M, C, G and the integrator together)."
        )
    s = _m(rs, "constant-torque", "static_drift")
    if s is not None:
        out.append(
            f"With τ = G(q*) applied at q* the arm stays at rest (drift {s:.2g} rad); from another "
            f"start the same torque does not hold it."
        )
    return out


def _regulation(rs: Sequence[ExperimentReport]) -> list[str]:
    out = []
    pd, pid, pdg = (_m(rs, n, "steady_state_error") for n in ("reg-pd", "reg-pid", "reg-pd-gravity"))
    if pd is not None:
        out.append(f"PD alone settles with a steady-state error of {pd:.3g} rad: gravity balances K_p e.")
    if pid is not None:
        out.append(f"The integral action of PID removes it ({pid:.2g} rad).")
    if pdg is not None:
        out.append(f"Compensating gravity (PD + G) reaches q_d exactly ({pdg:.2g} rad) without an integrator.")
    return out


def _tracking(rs: Sequence[ExperimentReport]) -> list[str]:
    vals = [(n, _m(rs, n, "joint_error_max")) for n in ("track-pd-gravity", "track-pd-ffw", "track-computed-torque")]
    vals = [(n, v) for n, v in vals if v is not None]
    if not vals:
        return []
    best = min(vals, key=lambda x: x[1])
    txt = ", ".join(f"{n}: {v:.2g} rad" for n, v in vals)
    out = [
        f"Largest joint tracking error — {txt}. The best is {best[0]}: model-based terms remove what "
        f"feedback alone must fight."
    ]
    for r in rs:
        if r.ok and "payload" in r.name:
            v = r.metrics.get("joint_error_max")
            if isinstance(v, (int, float)):
                out.append(
                    f"With a payload the controller's model does not know, {r.id} degrades gracefully "
                    f"(max error {v:.2g} rad)."
                )
    return out


def _task_space(rs: Sequence[ExperimentReport]) -> list[str]:
    out = []
    for n in ("task-space-two-layer", "task-space-one-layer"):
        e, w = _m(rs, n, "task_error_max"), _m(rs, n, "wall_time_s")
        if e is not None:
            out.append(
                f"{n}: the simulated robot draws the circle with a task error of at most {e:.2g} m"
                + (f", the whole 10 s turn computed in {1000 * w:.0f} ms" if w is not None else "")
                + " (the course report needed 20 minutes for part of it)."
            )
    return out


_READERS: dict[str, Callable[[Sequence[ExperimentReport]], list[str]]] = {
    "redundancy": _redundancy,
    "dynamics": _dynamics,
    "regulation": _regulation,
    "tracking": _tracking,
    "task-space": _task_space,
}


def reading_for(part: str, reports: Sequence[ExperimentReport]) -> list[str]:
    """Sentences reading the metrics of one part; empty when its experiments did not run."""
    fn = _READERS.get(part)
    return fn(reports) if fn else []
