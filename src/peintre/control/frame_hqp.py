"""A spatial arm's frame task as a strict hierarchy at the torque level, with the robot file's effort limits.

:class:`FrameHQP` solves, at every control tick, a hierarchy on the joint acceleration ``qdd`` (``tau = M(q) qdd +
h(q, qd)``, ``h = C qd + G + tau_f``) with :func:`peintre.redundancy.solve_hierarchy` (warm-started):

1. the torque limits ``-tau_max <= M qdd + h <= tau_max`` (always satisfiable: any torque in the box is an
   acceleration), so the applied torque respects them by construction;
2. (``joint_limits=True``) the joint limits as acceleration bounds over a horizon ``H``:
   ``|qd + H qdd| <= qd_max``, ``q_min <= q + H qd + H^2/2 qdd <= q_max`` (``H = dt`` by default), and
   ``|qdd| <= qdd_max`` (bounds that cross meet at their midpoint); below the torque limits, which are physical;
3. the task ``J qdd = a_d + Kd (xd_d - J qd) + Kp e - Jdot qd`` (the law of :mod:`peintre.control.frame_space`);
4. the posture ``qdd = Kp_post (q_post - q) - K_N qd`` (``q_post=None``: the damping ``-K_N qd`` alone).

The task gives way (a non-zero slack at its level) when the limits bind; the run's statuses and slacks are kept
(:attr:`FrameHQP.session`) and recorded in the Result by :meth:`FrameHQP.record_run`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import positive_scalar
from ..dynamics import bias_forces, friction_torque, mass_matrix
from ..errors import ConfigError
from ..model_spatial import SpatialArm
from ..redundancy.hierarchy import HierarchySession, Level, LevelStatus, QPFailed
from ..results import Result, RunFinding, record_findings
from .frame_space import NO_COMPILED_FORM, _check_arm, _gains, check_frame_task, task_series
from .hqp_task_space import TORQUE_MARGIN, _limit

__all__ = ["FrameHQP", "GIVE_WAY_REL"]

#: The task level gave way at a tick when its slack exceeds this times ``1 + |b|`` (its rows' scale).
GIVE_WAY_REL = 1e-9


@dataclass
class FrameHQP:
    """A Python controller ``controller(t, q, qd) -> tau`` for :func:`peintre.simulate` (HQP, see the module).

    Parameters
    ----------
    task : FramePositionTask, FrameOrientationTask, FramePoseTask or RelativeFrameTask
        The task and its path.
    model : SpatialArm
        The controller's model (M, h, kinematics, the joint limits).
    dt : float
        The control period (s): the velocity and position limits are reached over one period.
    kp, kd, k_null : float, optional
        Task gains ``Kp`` (1/s^2), ``Kd`` (1/s) and the posture's damping ``K_N`` (1/s). Default 100, 20, 10.
    damping : float, optional
        Damping of the task level (its units), 0: none. Default 0.
    tau_max : float or array_like, shape (N,), optional
        Torque limits ``|tau| <= tau_max`` (N m). Default: the model's (the robot file's efforts).
    qdd_max : float or array_like, shape (N,), optional
        Acceleration bounds (rad/s^2). Default inf.
    joint_limits : bool, optional
        Level 2, the position and velocity limits as acceleration bounds. Default True.
    posture : array_like, shape (N,), optional
        ``q_post`` (rad) of level 4; None: null-space damping only.
    kp_posture : float, optional
        ``Kp_post`` (1/s^2). Default 10.
    horizon : float, optional
        ``H`` (s), the horizon of the position and velocity limits (``|qd + H qdd| <= qd_max``, ``q_min <= q +
        H qd + H^2/2 qdd <= q_max``): longer than ``dt``, they start braking before a limit, within the torque a
        brake of one period would lack. Default ``dt`` (as :class:`~peintre.control.HQPTaskSpace`).

    Notes
    -----
    One controller object per run: a call at ``t = 0`` starts a new run (the warm start and the records are
    reset). Per tick, :attr:`slacks` holds the slack norm of each level (``session.statuses`` their
    :class:`~peintre.redundancy.hierarchy.LevelStatus`). The task's level is :attr:`task_level` (0-based).

    Examples
    --------
    >>> import peintre
    >>> from peintre.tasks import FramePoseTask
    >>> from pathlib import Path  # the fixture of the repository's tests, wherever the doctest runs from
    >>> arm = peintre.load_robot(Path(peintre.__file__).parents[2] / "tests/robots/arm6_tool0.urdf", tip="tool0")
    >>> q = np.array([0.1, -0.5, 0.8, 0.0, 0.6, 0.0])
    >>> ctrl = FrameHQP(FramePoseTask(peintre.frame_pose(arm, q)), model=arm, dt=1e-3, tau_max=5.0)
    >>> tau = ctrl(0.0, q, np.zeros(6))
    >>> bool(np.all(np.abs(tau) <= 5.0)), len(ctrl.slacks[0]), ctrl.task_level
    (True, 4, 2)
    """

    task: Any
    model: SpatialArm
    dt: float
    kp: float = 100.0
    kd: float = 20.0
    k_null: float = 10.0
    damping: float = 0.0
    tau_max: Any = None
    qdd_max: Any = math.inf
    joint_limits: bool = True
    posture: Any = None
    kp_posture: float = 10.0
    horizon: float | None = None
    session: HierarchySession = field(init=False, repr=False)
    slacks: list = field(init=False, repr=False)
    scales: list = field(init=False, repr=False)

    name = "frame-hqp"

    def __post_init__(self) -> None:
        check_frame_task(self.task)
        _check_arm(self.model, "model")
        self.task.check(self.model)
        _gains(self.kp, self.kd, self.k_null, self.damping)
        _gains(self.kp_posture, 0.0, 0.0, 0.0)
        if self.horizon is not None:
            positive_scalar(self.horizon, "horizon")
        if not (isinstance(self.dt, (int, float)) and self.dt > 0 and math.isfinite(self.dt)):
            raise ConfigError(f"expected a positive control period in s, got {self.dt!r}", key="dt", value=self.dt)
        n = self.model.n
        self._tau = _limit(self.model.tau_max if self.tau_max is None else self.tau_max, n, "tau_max")
        self._qdd = _limit(self.qdd_max, n, "qdd_max")
        self._post = None
        if self.posture is not None:
            post = np.asarray(self.posture, dtype=float)
            if post.shape != (n,) or not np.all(np.isfinite(post)):
                raise ConfigError(f"expected {n} finite joint angles (rad), got {self.posture!r}", key="posture")
            self._post = post
        self.session = HierarchySession()
        self.slacks, self.scales = [], []

    @property
    def task_level(self) -> int:
        """The index (0-based) of the task's level."""
        return 2 if self.joint_limits else 1

    def compiled_form(self, *args: Any) -> None:
        """Declared: none (the compiled HQP tick is planar)."""
        del args

    def engine_reason(self) -> str:
        """``"FrameHQP has no compiled form (...)"``: why the engine rule runs it in the Python loop."""
        return f"{type(self).__name__} {NO_COMPILED_FORM}"

    def joint_bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``qdd`` (rad/s^2) from the acceleration, velocity and position limits, over one period."""
        m, h = self.model, self.dt if self.horizon is None else self.horizon
        with np.errstate(invalid="ignore"):
            lo = np.maximum.reduce([-self._qdd, (-m.qd_max - qd) / h, 2.0 * (m.q_min - q - h * qd) / h**2])
            up = np.minimum.reduce([self._qdd, (m.qd_max - qd) / h, 2.0 * (m.q_max - q - h * qd) / h**2])
        lo, up = np.where(np.isnan(lo), -math.inf, lo), np.where(np.isnan(up), math.inf, up)
        # bounds that cross (a joint too close to a position limit to stop within one period under its speed
        # limit) meet at their midpoint: the point of least violation of the two, and a box the QP can take
        cross = lo > up
        mid = np.where(cross, 0.5 * (np.where(cross, lo, 0.0) + np.where(cross, up, 0.0)), 0.0)
        return np.where(cross, mid, lo), np.where(cross, mid, up)

    def levels(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[list[Level], np.ndarray, np.ndarray]:
        """The levels at one tick (module docstring), with ``M`` (N, N) and ``h`` (N,)."""
        m = self.model
        M = mass_matrix(m, q)
        hb = bias_forces(m, q, qd) + friction_torque(m, qd)
        n = q.shape[0]
        # the cascade's rounding in M qdd (relative to |tau| + |h|) never reaches the limit itself
        fin = np.isfinite(self._tau)
        margin = np.where(fin, TORQUE_MARGIN * (1.0 + np.where(fin, self._tau, 0.0) + np.abs(hb)), 0.0)
        levels = [Level(C=M, lower=np.where(fin, -self._tau + margin - hb, -math.inf),
                        upper=np.where(fin, self._tau - margin - hb, math.inf))]
        if self.joint_limits:
            lo, up = self.joint_bounds(q, qd)
            levels.append(Level(C=np.eye(n), lower=lo, upper=up))
        J = np.asarray(self.task.jacobian(m, q), dtype=float)
        jdqd = np.asarray(self.task.jacobian_dot_qd(m, q, qd), dtype=float)
        e = np.asarray(self.task.error(m, t, q), dtype=float)
        _, xd_d, xdd_d = self.task.reference(t)
        b = np.asarray(xdd_d, float) + self.kd * (np.asarray(xd_d, float) - J @ qd) + self.kp * e - jdqd
        levels.append(Level(A=J, b=b, damping=self.damping))
        post = -self.k_null * qd + (0.0 if self._post is None else self.kp_posture * (self._post - q))
        levels.append(Level(A=np.eye(n), b=post))
        return levels, M, hb

    def __call__(self, t: float, q: Any, qd: Any) -> np.ndarray:
        if t <= 0.0 and self.session.statuses:  # a new run
            self.session.reset()
            self.slacks, self.scales = [], []
        qa = np.ascontiguousarray(q, dtype=float)
        qda = np.ascontiguousarray(qd, dtype=float)
        levels, M, hb = self.levels(float(t), qa, qda)
        res = self.session.solve(levels)
        if not all(s < LevelStatus.FAILED for s in res.statuses):
            why = "; ".join(r for r in res.reasons if r)
            raise QPFailed(f"FrameHQP: the cascade failed at t = {t:g} s: {why}")
        self.slacks.append(tuple(res.slack_norms))
        self.scales.append(1.0 + float(np.linalg.norm(levels[self.task_level].b)))
        return M @ res.x + hb

    def give_way(self) -> np.ndarray:
        """Per tick of the run so far, whether the task gave way (slack > ``GIVE_WAY_REL (1 + |b|)``), shape (K,)."""
        if not self.slacks:
            return np.zeros(0, dtype=bool)
        s = np.asarray(self.slacks, dtype=float)[:, self.task_level]
        return s > GIVE_WAY_REL * np.asarray(self.scales)

    def describe(self) -> dict[str, Any]:
        """Plain parameters and the run's hierarchy record (for result metadata)."""
        names = ["torque limits"] + (["joint limits"] if self.joint_limits else []) + ["task", "posture"]
        gave = self.give_way()
        slack = np.asarray(self.slacks, dtype=float).reshape(len(self.slacks), -1)
        return {"controller": self.name, "kp": self.kp, "kd": self.kd, "k_null": self.k_null,
                "tau_max": self._tau.tolist(), "qdd_max": self._qdd.tolist(), "hqp_levels": names,
                "hqp_status_fractions": self.session.status_counts(),
                "task_give_way_ticks": int(gave.sum()),
                "task_give_way_fraction": float(gave.mean()) if gave.size else 0.0,
                "task_slack_max": float(slack[:, self.task_level].max()) if slack.size else 0.0,
                "hqp_timing": self.session.timing()}

    def record_run(self, arm: SpatialArm, res: Result) -> Result:
        """The Result with the task's series (:func:`~peintre.control.frame_space.task_series`), the task level's
        slack ``task_slack`` (K,) on the recorded ticks, :meth:`describe` in ``meta["hqp"]`` and a finding
        ``"hierarchy"`` when the task gave way (``simulate`` calls it)."""
        extra: dict[str, np.ndarray] = {}
        slack = np.asarray(self.slacks, dtype=float).reshape(len(self.slacks), -1)
        ticks = np.rint(res.t / float(res.meta.get("control_dt", self.dt))).astype(int)
        if slack.shape[0] and ticks.max() < slack.shape[0]:
            extra["task_slack"] = slack[ticks, self.task_level]
        out = res.with_series(**extra, **task_series(arm, self.task, res.t, res.q)).with_meta(hqp=self.describe())
        gave = self.give_way()
        h = float(res.meta.get("control_dt", self.dt))
        if abs(h - self.dt) > 1e-12 * self.dt:
            record_findings(out.meta, [RunFinding(
                "hierarchy", f"FrameHQP's dt = {self.dt:g} s differs from the run's control period {h:g} s: its speed "
                "and position bounds look ahead over the wrong time", value=self.dt, threshold=h)])
        if gave.any():
            first = float(np.argmax(gave) * h)
            d = out.meta["hqp"]
            record_findings(out.meta, [RunFinding(
                "hierarchy", f"the task gave way to the limits on {d['task_give_way_ticks']} of {gave.size} control "
                f"ticks ({100 * gave.mean():.1f} %), largest slack {d['task_slack_max']:.3g} (task units/s^2)",
                time=first, value=d["task_slack_max"], threshold=GIVE_WAY_REL)])
        return out
