"""The study's questions asked of a spatial arm: its circle, its held orientation and its two secondary joints.

The default study is written for the 4-joint planar arm: a circle in the plane (centre (0.5, 0.5) m from the
base, radius 0.5 m), secondary tasks on q1 and q4. On a :class:`~peintre.model_spatial.SpatialArm` the same
questions are asked of the arm's own workspace, and the page says how (:attr:`SpatialStudy.words`):

* the ready pose ``q_r``: the middle of each limited joint's range (0 for a continuous joint);
* the circle: in the vertical plane through the tip at ``q_r`` that faces the base (its normal the horizontal
  direction from the base to the tip), centred on that tip, of radius 10 % of the arm's reach, turning as the
  study's circle turns (its duration and timing law); the tip's orientation held at its orientation in ``q_r``
  (a 6-row pose task: position, then orientation by the logarithm map);
* the two secondary joints: the two joints that move most in the pose task's self-motion at ``q_r`` (the
  largest entries of the null space of the 6 x N Jacobian), in place of q1 and q4; their targets and bands are
  taken about their ready values.

Examples
--------
>>> import peintre
>>> from peintre.model_spatial import SpatialArm
>>> arm = SpatialArm.from_planar(peintre.PlanarArm.default())
>>> s = spatial_study(arm)
>>> s.radius, len(s.joints)
(0.2, 2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ExperimentFailed
from ..kinematics import frame_jacobian, frame_pose
from ..model_spatial import SpatialArm
from ..tasks import EndEffectorTask, FramePoseTask
from ..tasks.paths3d import Circle3D, HeldOrientation, PosePath
from ..tasks.rotations import so3_log

__all__ = ["SpatialStudy", "spatial_study", "ready_pose", "tip_task", "spatial_start", "spatial_defaults",
           "RADIUS_OF_REACH"]

#: The circle's radius as a share of the arm's reach (the planar study's is 25 % of its 2 m arm; a spatial arm
#: holding its tip's orientation along the circle has less room, its wrist joints' limits included).
RADIUS_OF_REACH = 0.1
_CACHE = "_peintre_spatial_study"


def ready_pose(arm: SpatialArm) -> np.ndarray:
    """The middle of each limited joint's range, 0 for an unlimited one (rad, m).

    Examples
    --------
    >>> import peintre
    >>> ready_pose(SpatialArm.from_planar(peintre.PlanarArm.default())).tolist()
    [0.0, 0.0, 0.0, 0.0]
    """
    limited = np.isfinite(arm.q_min) & np.isfinite(arm.q_max)
    return np.where(limited, 0.5 * (np.where(limited, arm.q_min, 0.0) + np.where(limited, arm.q_max, 0.0)), 0.0)


@dataclass(frozen=True)
class SpatialStudy:
    """How the study's circle and secondary joints are placed on one spatial arm (see the module doc)."""

    ready: np.ndarray     #: (N,) the ready pose (rad, m)
    center: np.ndarray    #: (3,) the circle's centre: the tip at the ready pose (m)
    axes: tuple[np.ndarray, np.ndarray]  #: the circle plane's in-plane axes (horizontal, vertical)
    radius: float         #: (m)
    rotation: np.ndarray  #: (3, 3) the tip's orientation held
    joints: tuple[int, int]  #: the two secondary joints (0-based)

    def circle(self, duration: float, timing: Any = "linear") -> Circle3D:
        """The study's circle on this arm, starting at its top and turning as the planar circle does."""
        return Circle3D(self.center, self.radius, duration, axes=self.axes, phi0=math.pi / 2, timing=timing)

    def path(self, duration: float, timing: Any = "linear") -> PosePath:
        """The circle with the tip's orientation held."""
        return PosePath(self.circle(duration, timing), HeldOrientation(self.rotation, duration))

    @property
    def words(self) -> str:
        """What the page says of the adaptation."""
        c = ", ".join(f"{x:.3g}" for x in self.center)
        js = " and ".join(f"q{j + 1}" for j in self.joints)
        return (f"on this spatial arm the study's circle is a circle of radius {self.radius:.3g} m centred at "
                f"({c}) m (the tip at the ready pose, the middle of the joint limits) in the vertical plane facing "
                f"the base, the tip's orientation held (a 6-row pose task); the secondary tasks act on {js} (the "
                f"joints that move most in the pose task's self-motion at the ready pose), about their ready values")


def spatial_study(arm: SpatialArm) -> SpatialStudy:
    """The :class:`SpatialStudy` of ``arm``, computed once and cached on the frozen instance."""
    try:
        return arm.__dict__[_CACHE]
    except KeyError:
        pass
    q = ready_pose(arm)
    T = frame_pose(arm, q)
    base = arm.base[:3, 3]
    out = np.array([T[0, 3] - base[0], T[1, 3] - base[1], 0.0])
    out = out / np.linalg.norm(out) if np.linalg.norm(out) > 1e-9 else np.array([1.0, 0.0, 0.0])
    up = np.array([0.0, 0.0, 1.0]) if np.linalg.norm(arm.gravity) == 0 else -arm.gravity / np.linalg.norm(arm.gravity)
    side = np.cross(up, out)
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([0.0, 1.0, 0.0])
    up = np.cross(out, side)
    _, _, vt = np.linalg.svd(frame_jacobian(arm, q))
    null = vt[6:] if arm.n > 6 else vt[-1:]
    weight = np.sqrt((null ** 2).sum(axis=0))
    first, second = (int(j) for j in np.argsort(-weight, kind="stable")[:2])
    study = SpatialStudy(q, T[:3, 3].copy(), (side, up), RADIUS_OF_REACH * arm.reach, T[:3, :3].copy(),
                         (min(first, second), max(first, second)))
    object.__setattr__(arm, _CACHE, study)
    return study


def tip_task(arm: Any, circle: Any, gain: float) -> Any:
    """The study's tip task on ``arm``: the planar circle (:class:`~peintre.trajectory.Circle`) on a planar arm, its
    spatial counterpart (:meth:`SpatialStudy.path`, the same duration and timing) as a pose task on a spatial arm.

    Examples
    --------
    >>> import peintre
    >>> task = tip_task(peintre.PlanarArm.default(), peintre.Circle((0.5, 0.5), 0.5), 10.0)
    >>> type(task).__name__
    'EndEffectorTask'
    """
    if isinstance(arm, SpatialArm):
        return FramePoseTask(spatial_study(arm).path(circle.duration, circle.timing), gain=gain)
    return EndEffectorTask(circle, gain=gain)


def spatial_start(arm: SpatialArm, circle: Any, q0: np.ndarray, *, tol: float = 1e-10,
                  max_iter: int = 200) -> np.ndarray:
    """The joint positions that put the tip on the study's pose path at t = 0, from ``q0`` (damped Newton steps
    ``q += J^T (J J^T + 1e-6 I)^-1 e`` on the pose error ``e``, clipped to the joint limits).

    Raises :class:`~peintre.errors.ExperimentFailed` naming the error reached when the steps do not converge
    (``|e| <= tol`` m / rad) in ``max_iter``.
    """
    T, _, _ = spatial_study(arm).path(circle.duration, circle.timing).evaluate(0.0)
    q = np.clip(np.asarray(q0, dtype=float), arm.q_min, arm.q_max)
    err = math.inf
    for _ in range(int(max_iter)):
        P = frame_pose(arm, q)
        e = np.concatenate([T[:3, 3] - P[:3, 3], so3_log(T[:3, :3] @ P[:3, :3].T)])
        err = float(np.abs(e).max())
        if err <= tol:
            return q
        J = frame_jacobian(arm, q)
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e), arm.q_min, arm.q_max)
    raise ExperimentFailed(f"on-path start: the pose of the circle's first point was not reached from q0 in "
                           f"{max_iter} steps (pose error {err:.3g} m / rad left, inside the joint limits)")


#: Experiments whose joint targets must be compatible with the tip task (as many as the arm's redundancy).
_COMPATIBLE = ("ik-augmented",)
#: The kinematic experiments' step on a spatial arm (s).
KINEMATIC_DT = 5e-3
#: The offset (rad) of the secondary joints' targets from their ready values.
TARGET_OFFSET = 0.3


def spatial_defaults(name: str, part: str, arm: SpatialArm, defaults: dict[str, Any]) -> dict[str, Any]:
    """The study's defaults for a spatial ``arm`` (:class:`SpatialStudy`): the start ``q0`` (and the task-space
    IK guess ``q_guess``) at the ready pose; bands and targets on its two secondary joints, targets 0.3 rad from
    their ready values (``ik-augmented``: as many targets as the pose task leaves free joints, so that they are
    compatible with it; the others: two, which conflict); the kinematic experiments that integrate with RK4 step
    at ``KINEMATIC_DT`` (their Python engine; RK4 at 200 Hz follows the 0.1 m circle to ~1e-10 m; the strict
    hierarchies' Euler keeps its 1 kHz).

    Examples
    --------
    >>> import peintre
    >>> arm = SpatialArm.from_planar(peintre.PlanarArm.default())
    >>> sorted(spatial_defaults("ik-priority", "redundancy", arm, {"band_joints": [0, 3], "target_joints": [3, 0],
    ...                                                            "targets": [1.0, 0.0]}))
    ['band_joints', 'target_joints', 'targets']
    """
    s = spatial_study(arm)
    out: dict[str, Any] = {k: [float(x) for x in s.ready] for k in ("q0", "q_guess") if k in defaults}
    if part == "redundancy" and "dt" in defaults and defaults.get("integrator") == "rk4":  # not the HQP's Euler
        out["dt"] = KINEMATIC_DT
    if "band_joints" in defaults:
        out["band_joints"] = list(s.joints)
    if "target_joints" in defaults:
        joints = list(s.joints[:max(arm.n - 6, 1)]) if name in _COMPATIBLE else list(s.joints)
        out["target_joints"] = joints
        out["targets"] = [float(np.clip(s.ready[j] + TARGET_OFFSET, arm.q_min[j], arm.q_max[j])) for j in joints]
    return out
