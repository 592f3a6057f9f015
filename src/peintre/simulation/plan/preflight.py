"""The hooks every simulation entry point calls before it allocates: the plan and the feasibility of
a forward-dynamics run (:func:`preflight_dynamic`) and of a kinematic one (:func:`preflight_kinematic`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ...engine import EngineChoice, Form, Part
from ...model import PlanarArm
from .cost import plan_dynamic, plan_kinematic
from .feasibility import (
    Finding,
    Severity,
    _times,
    axis_finding,
    decide,
    gain_findings,
    joint_findings,
    reach_findings,
    torque_findings,
)

__all__ = [
    "preflight_dynamic",
    "preflight_kinematic",
    "SampledPath",
]

# -- the hooks --------------------------------------------------------------------------------------------
def _controller_findings(arm: PlanarArm, controller: Any, q0: np.ndarray, h: float, n_ticks: int,
                         duration: float) -> list[Finding]:
    from ...control.joint_space import JointController, _reference_table, torque_limits
    from ...control.task_space import TaskSpaceTwoLayer, _TaskBase

    found: list[Finding] = []
    tau_lim = np.asarray(arm.tau_max, dtype=float)
    if isinstance(controller, _TaskBase):
        found += reach_findings(arm, controller.path, duration, what="the task path")
        tau_lim = torque_limits(arm, controller.tau_max)
        inner = controller.inner_controller() if isinstance(controller, TaskSpaceTwoLayer) else None
        if inner is None:  # the one-layer law is unit-inertia in task space: e'' + Kd_t e' + Kp_t e = 0, sampled
            f = axis_finding(f"the {controller.name} controller in task space", float(controller.kp),
                             float(controller.kd), 1.0, h, n_ticks, limited=bool(np.isfinite(tau_lim).any()))
            found += [f] if f is not None else []
        else:
            g = inner.resolved_gains(arm, q0)
            found += gain_findings(arm, g.kp, g.kd, h, n_ticks, q0, unit=inner.default_inertia == "unit",
                                   label=f"the inner {inner.name}", tau_lim=tau_lim)
    elif isinstance(controller, JointController) and controller.reference is not None:
        ref = controller.reference
        _reference_table(ref, np.zeros(1), arm.n)  # a reference for another N: named here, before it is used
        target = None
        if hasattr(ref, "evaluate"):
            t = _times(duration)
            found += joint_findings(arm, np.asarray(ref.evaluate(t)[0], dtype=float), "the reference",
                                    Severity.FAILED, times=t)
        else:
            target = np.asarray(ref, dtype=float)
            found += joint_findings(arm, target, "the target", Severity.FAILED)
        g = controller.resolved_gains(arm)
        tau_lim = torque_limits(arm, controller.tau_max)
        found += gain_findings(arm, g.kp, g.kd, h, n_ticks, q0 if target is None else target, tau_lim=tau_lim,
                               unit=controller.default_inertia == "unit", label=f"the {controller.name} controller")
        found += torque_findings(arm, tau_lim, None, target)
    return found + torque_findings(arm, tau_lim, q0)


def preflight_dynamic(arm: PlanarArm, controller: Any, q0s: Any, duration: float, dt: float, h: float, nsub: int,
                      n_ticks: int, *, choice: EngineChoice, what: str = "simulate", record_every: int | None = None,
                      noise: Any = 0.0) -> list[str]:
    """Plan and check a forward-dynamics run before it allocates; return the warnings it carries.

    ``choice`` is the engine rule's answer for this run (:func:`peintre.engine.decide`): the plan is made for
    the engine that runs, and the built-in analysis of the controller (its reference, gains and torque limits)
    applies only when its own law runs; a subclass that changed the law is reported as not analysed.

    Raises :class:`~peintre.errors.RunTooLarge` above the :class:`Limits` and
    :class:`~peintre.errors.Infeasible` for a run that cannot succeed.
    """
    from ...control.joint_space import JointController
    from ...control.task_space import _TaskBase

    q0b = np.atleast_2d(np.asarray(q0s, dtype=float))
    reference = "task" if isinstance(controller, _TaskBase) else (
        "joint" if isinstance(controller, JointController) and hasattr(controller.reference, "evaluate") else "none")
    plan = plan_dynamic(arm, duration, dt, h, nsub, n_ticks, what=what, n_robots=q0b.shape[0],
                        record_every=record_every, noise=_nonzero(noise), reference=reference,
                        compiled=choice.compiled)
    plan.check()
    part = choice.parts[0] if choice.parts else None
    if part is not None and part.form is Form.PYTHON and isinstance(controller, (JointController, _TaskBase)):
        found = [_not_analysed(part, "its reference, gains and torque limits")]
        found += torque_findings(arm, np.asarray(arm.tau_max, dtype=float), q0b[0])
    else:
        found = _controller_findings(arm, controller, q0b[0], h, n_ticks, duration)
    warnings = decide(found, what=what.replace("_", " ") + " run")
    plan.announce()
    return warnings


def _not_analysed(part: Part, what: str) -> Finding:
    return Finding("not-analysed", Severity.WARNING,
                   f"the pre-flight did not analyse {what} of the {part.role} {part.name}, whose own code runs "
                   f"({part.reason})")


def _nonzero(x: Any) -> bool:
    try:
        return bool(np.any(np.asarray(x, dtype=float)))
    except (TypeError, ValueError):
        return True  # refused later, by name, where it is used


class SampledPath:
    """The tip path a task's own ``reference(t)`` gives, sampled one time at a time (``evaluate(t)[0]``, (K, 2)):
    the pre-flight judges a task that overrides its reference through that method, not through an attribute
    the run never reads."""

    def __init__(self, task: Any) -> None:
        self.task = task

    def evaluate(self, t: Any) -> tuple[np.ndarray, None, None]:
        """The positions ``reference(t_i)[0][:2]`` (m) at the times ``t`` (s)."""
        rows = [np.asarray(self.task.reference(float(ti))[0], dtype=float).reshape(-1)[:2] for ti in np.ravel(t)]
        return np.array(rows), None, None


def preflight_kinematic(arm: PlanarArm, tasks: Sequence[Any], q0: Any, nsteps: int, dt: float, *,
                        choice: EngineChoice, record_every: int = 1) -> list[str]:
    """Plan and check a kinematic run before it allocates; return the warnings it carries.

    ``choice`` is the engine rule's answer (:func:`peintre.engine.decide`, parts ``"task 1"``, ...): a task
    whose built-in form runs is judged on its trajectory; a tip task whose own ``reference(t)`` runs is judged
    on that method, sampled; any other task of the user's is reported as not analysed.

    ``arm`` may be a :class:`~peintre.SpatialArm`: the planar reach (an annulus) is then replaced by the reach
    bound of a revolute chain (a frame's origin stays within ``sum |t_i|`` of joint 1's origin, ``t_i`` the
    translations of the placements beyond joint 1 and of the frame), judged on the position path of a
    :class:`~peintre.tasks.FramePositionTask` or :class:`~peintre.tasks.FramePoseTask`; a chain with a
    prismatic joint before the frame is reported as not analysed (no bound); orientations and relative frames
    are not judged.
    """
    plan = plan_kinematic(arm, len(tasks), nsteps, dt, compiled=choice.compiled, record_every=record_every).check()
    duration = nsteps * dt
    parts = {p.role: p for p in choice.parts}
    found: list[Finding] = []
    for k, task in enumerate(tasks):
        found += _task_findings(arm, task, k, parts.get(f"task {k + 1}"), duration, len(tasks))
    warnings = decide(found, what="kinematic run")
    plan.announce()
    return warnings


def _task_findings(arm: PlanarArm, task: Any, k: int, part: Part | None, duration: float,
                   levels: int) -> list[Finding]:
    """The reach of a tip task and the limits of a joint task's target, judged on what runs (see above)."""
    from ...tasks.end_effector import EndEffectorTask
    from ...tasks.frame import FramePoseTask, FramePositionTask
    from ...tasks.joint import JointTask

    what = f"the path of level {k + 1}" if levels > 1 else "the task path"
    if isinstance(task, (FramePositionTask, FramePoseTask)):
        return _spatial_reach_findings(arm, task, duration, what)
    own = part is not None and part.form is Form.PYTHON
    if isinstance(task, EndEffectorTask):
        if not own:
            return reach_findings(arm, task.trajectory, duration, orientation=task.orientation, what=what)
        if all(getattr(type(task), m) is getattr(EndEffectorTask, m) for m in ("value", "jacobian", "level", "error")):
            try:
                return reach_findings(arm, SampledPath(task), duration, what=f"{what} (its own reference())")
            except Exception as exc:  # noqa: BLE001 (the user's reference(): reported, the run decides)
                part = Part(part.role, part.name, part.form, f"{part.reason}; reference(t) raised {exc!r}")
        return [_not_analysed(part, "the reach of the path")]
    if isinstance(task, JointTask) and task.joint < arm.n and not own:
        j = task.joint
        if not arm.q_min[j] <= task.target <= arm.q_max[j]:
            return [Finding("joint-limits", Severity.FAILED,
                            f"the level-{k + 1} target q{j + 1} = {task.target:.4g} rad is outside its limits "
                            f"[{arm.q_min[j]:g}, {arm.q_max[j]:g}] rad; choose a target inside the limits")]
    return []


def _spatial_reach_findings(arm: Any, task: Any, duration: float, what: str) -> list[Finding]:
    """A frame task's position path against the reach bound of the chain up to its frame (see
    :func:`preflight_kinematic`): refused when a point lies beyond it."""
    from ...kinematics import _as_spatial
    from ...tasks.frame import FramePoseTask, FramePositionTask

    builtin = FramePositionTask if isinstance(task, FramePositionTask) else FramePoseTask
    changed = next((m for m in ("value", "jacobian", "error", "reference", "level")
                    if getattr(type(task), m) is not getattr(builtin, m)), None)
    if changed is not None:
        return [Finding("not-analysed", Severity.WARNING,
                        f"the pre-flight did not analyse the reach of {what}: {type(task).__name__} overrides "
                        f"{changed}(), whose own code runs")]
    chain = _as_spatial(arm)
    parent, placement = chain.frame(task.frame)
    path = task.path if isinstance(task, FramePositionTask) else task.position
    name = chain.tip if task.frame is None else task.frame
    if parent < 0:
        return []  # the base frame does not move: nothing the path could ask of the joints
    if np.any(chain.prismatic[: parent + 1]):
        j = int(np.argmax(chain.prismatic[: parent + 1]))
        return [Finding("not-analysed", Severity.WARNING,
                        f"the pre-flight did not analyse the reach of {what}: the chain up to the frame {name!r} has "
                        f"a prismatic joint ({chain.joint_names[j]}), for which it has no reach bound")]
    t = _times(duration)
    try:
        p = np.asarray(path.evaluate(t)[0], dtype=float).reshape(t.shape[0], 3)
    except Exception as exc:  # noqa: BLE001 (the user's path: reported, the run decides)
        return [Finding("not-analysed", Severity.WARNING,
                        f"the pre-flight did not analyse the reach of {what}: its evaluate(t) raised {exc!r}")]
    if not np.all(np.isfinite(p)):
        return [Finding("reach", Severity.FAILED, f"{what} holds non-finite points")]
    o1 = (chain.base @ chain.placements[0])[:3, 3]
    bound = float(sum(np.linalg.norm(chain.placements[i][:3, 3]) for i in range(1, parent + 1))
                  + np.linalg.norm(placement[:3, 3]))
    d = np.linalg.norm(p - o1, axis=-1)
    out = d > bound * (1.0 + 1e-9) + 1e-12
    if out.any():
        i = int(np.argmax(out))
        return [Finding("reach", Severity.FAILED,
                        f"{what} is out of reach of the frame {name!r} on {100 * out.mean():.1f} % of the run, first "
                        f"at t = {t[i]:.4g} s ({d[i]:.4g} m from joint 1's origin, beyond the chain's reach bound "
                        f"{bound:.4g} m); change the path or the robot")]
    return []
