"""Task-space control of the dynamic robot as a strict hierarchy with inequalities (acceleration level).

:class:`HQPTaskSpace` solves, at every control tick, a hierarchy on the joint acceleration ``qdd``:

0. hard limits: ``tau_min <= M(q) qdd + h(q, qd) <= tau_max`` and, per joint, the acceleration
   bounds, the velocity limits reached over one period ``|qd + dt qdd| <= qd_max`` and the position
   limits ``q_min <= q + dt qd + dt^2/2 qdd <= q_max``;
1. the task-space law ``J qdd = rdd_d + Kd (rd_d - J qd) + Kp (r_d - f(q)) - Jdot qd``;
2. the null-space damping ``qdd = -K_N qd``;

and applies ``tau = M(q) qdd + h(q, qd)`` (``h = C qd + G + tau_f``), the one-layer scheme of
:class:`~peintre.control.TaskSpaceOneLayer` made to respect the limits by construction instead of
clipping its torque afterwards (which breaks the task ordering).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._kernels import packed
from .._kernels import strict_hierarchy as KH
from .._kernels.clock import compile_seconds
from ..dynamics import bias_forces, friction_torque, mass_matrix
from ..engine import python_reason
from ..errors import ConfigError
from ..model import PlanarArm
from ..redundancy.hierarchy import HierarchySession, Level, LevelStatus, QPFailed, QPSolver
from ..redundancy.linalg import RCOND
from ..tasks.end_effector import EndEffectorTask

__all__ = ["HQPTaskSpace", "TORQUE_MARGIN"]

#: The torque rows are tightened by this times ``1 + tau_max + |h|`` (N m): above the rounding of
#: ``M qdd + h`` in the cascade (~1e-11 of those magnitudes), far below any physical meaning.
TORQUE_MARGIN = 1e-9
#: The compiled tick evaluates the path on blocks of this many control ticks (one call to ``evaluate``).
REFERENCE_BLOCK = 1024


def _limit(value: Any, n: int, key: str) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if a.shape != (n,) or np.any(np.isnan(a)) or np.any(a <= 0):
        raise ConfigError(f"expected a positive number or {n} of them (inf for none), got {value!r}", key=key,
                          value=value)
    return a.astype(float)


@dataclass
class HQPTaskSpace:
    """A Python controller ``controller(t, q, qd) -> tau`` for :func:`peintre.simulate` (HQP, see module).

    Parameters
    ----------
    path : Circle, Line, Polyline or any object with ``evaluate(t)``
        The tip trajectory (m).
    model : PlanarArm
        The controller's model (M, h, kinematics).
    dt : float
        The control period (s): the velocity and position limits are enforced one period ahead.
    kp, kd, k_null : float, optional
        Task gains (1/s^2, 1/s) and null-space damping (1/s). Default 100, 20, 10.
    tau_max : float or array_like (N,), optional
        Torque limits ``|tau| <= tau_max`` (N m). Default: the model's.
    qdd_max : float or array_like (N,), optional
        Acceleration bounds (rad/s^2). Default inf.
    solver : QPSolver or str, optional
        Default "compiled".

    Notes
    -----
    With ``solver="compiled"`` each tick is one compiled call (``M``, ``h``, the task terms, the bounds
    and the cascade; the path is evaluated on blocks of the control grid); a subclass that overrides
    ``levels`` or ``joint_bounds`` runs them in Python around the compiled cascade (:mod:`peintre.engine`).
    The solve times of the run are kept in :attr:`session` (``session.timing()``); the slack norm of
    each level at every tick in :attr:`slacks`. One controller object per run (it warm-starts from
    its previous tick).

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> ctrl = HQPTaskSpace(peintre.Circle(), model=arm, dt=1e-3, tau_max=50.0)
    >>> tau = ctrl(0.0, np.array([0.3, 0.4, 0.5, 0.6]), np.zeros(4))
    >>> bool(np.all(np.abs(tau) <= 50.0 + 1e-9)), len(ctrl.slacks[0])
    (True, 3)
    """

    path: Any
    model: PlanarArm
    dt: float
    kp: float = 100.0
    kd: float = 20.0
    k_null: float = 10.0
    tau_max: Any = None
    qdd_max: Any = math.inf
    solver: QPSolver | str = QPSolver.COMPILED
    session: HierarchySession = field(init=False, repr=False)
    slacks: list = field(init=False, repr=False)

    name = "task-hqp"
    #: The methods the compiled tick stands for: a subclass overriding one of them runs them in Python.
    MATHS = ("levels", "joint_bounds")

    def __post_init__(self) -> None:
        if not isinstance(self.model, PlanarArm):
            raise ConfigError(f"expected a PlanarArm model, got {self.model!r}", key="model")
        if not (isinstance(self.dt, (int, float)) and self.dt > 0 and math.isfinite(self.dt)):
            raise ConfigError(f"expected a positive control period in s, got {self.dt!r}", key="dt", value=self.dt)
        n = self.model.n
        self._tau = _limit(self.model.tau_max if self.tau_max is None else self.tau_max, n, "tau_max")
        self._qdd = _limit(self.qdd_max, n, "qdd_max")
        self._task = EndEffectorTask(self.path, gain=0.0)
        self.session = HierarchySession(self.solver)
        self.slacks = []
        m = self.model
        self._gains = np.array([self.kp, self.kd, self.k_null, self.dt], dtype=float)
        self._lims = np.ascontiguousarray(np.vstack([self._tau, self._qdd, m.qd_max, m.q_min, m.q_max]), dtype=float)
        self._warm = (np.zeros((3, n)), np.zeros(3, dtype=bool), KH.cascade_out(n, 3, 2 + n, 2 * n))
        self._block: tuple | None = None

    def joint_bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``qdd`` (rad/s^2) from the acceleration, velocity and position limits."""
        m, h = self.model, self.dt
        with np.errstate(invalid="ignore"):
            lo = np.maximum.reduce([-self._qdd, (-m.qd_max - qd) / h, 2.0 * (m.q_min - q - h * qd) / h**2])
            up = np.minimum.reduce([self._qdd, (m.qd_max - qd) / h, 2.0 * (m.q_max - q - h * qd) / h**2])
        return np.where(np.isnan(lo), -math.inf, lo), np.where(np.isnan(up), math.inf, up)

    def levels(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[list[Level], np.ndarray, np.ndarray]:
        """The three levels at one tick, with ``M`` and ``h``."""
        M = mass_matrix(self.model, q)
        hb = bias_forces(self.model, q, qd) + friction_torque(self.model, qd)
        lo, up = self.joint_bounds(q, qd)
        n = q.shape[0]
        # the solver's rounding in M qdd (relative to |tau| + |h|) never reaches the limit itself; a joint
        # without a torque limit has unbounded torque rows by construction (never -inf + inf)
        fin = np.isfinite(self._tau)
        margin = np.where(fin, TORQUE_MARGIN * (1.0 + np.where(fin, self._tau, 0.0) + np.abs(hb)), 0.0)
        t_lo = np.where(fin, -self._tau + margin - hb, -math.inf)
        t_up = np.where(fin, self._tau - margin - hb, math.inf)
        # built from the model's own finite arrays: no validation needed (a NaN bound cannot arise: see joint_bounds)
        limits = Level.trusted(C=np.vstack([M, np.eye(n)]), lower=np.concatenate([t_lo, lo]),
                               upper=np.concatenate([t_up, up]))
        J, jdqd, ref = self._task.acceleration_level(self.model, t, q, qd, kp=self.kp, kd=self.kd)
        task = Level.trusted(A=np.asarray(J, float), b=np.asarray(ref, float) - np.asarray(jdqd, float))
        null = Level.trusted(A=np.eye(n), b=-self.k_null * qd)
        return [limits, task, null], M, hb

    def compiled_tick(self) -> bool:
        """Whether a tick runs as one compiled call (:func:`peintre._kernels.strict_hierarchy.torque_tick`): with
        ``solver="compiled"`` and no override of :attr:`MATHS` (see :mod:`peintre.engine`)."""
        return python_reason(self, self.MATHS, "compiled_tick") is None

    def _references(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``r, rd, rdd`` at ``t``: from a block evaluated on the control grid ``k dt`` when ``t`` is on it."""
        i = int(round(t / self.dt))
        blk = self._block
        if blk is None or not (blk[0] <= i < blk[0] + blk[1].shape[0]) or blk[1][i - blk[0]] != t:
            grid = np.arange(i, i + REFERENCE_BLOCK) * self.dt
            if grid[0] != t:  # off the grid: this time alone
                grid = np.array([t])
            r, rd, rdd = (np.ascontiguousarray(np.asarray(a, float).reshape(-1, 2)) for a in self.path.evaluate(grid))
            if r.shape != (grid.shape[0], 2):
                raise ConfigError(f"path.evaluate(t) on {grid.shape[0]} times returned positions of shape "
                                  f"{r.shape}, expected ({grid.shape[0]}, 2)", key="path")
            blk = self._block = (i, grid, r, rd, rdd)
        j = i - blk[0]
        return blk[2][j], blk[3][j], blk[4][j]

    def _tick(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        r, rd, rdd = self._references(t)
        tau, slack, lstat = np.empty(q.shape[0]), np.empty(3), np.zeros(3, dtype=np.int64)
        c0, t0 = compile_seconds(), time.perf_counter()
        failed, nqp = KH.torque_tick(packed(self.model), q, qd, r, rd, rdd, self._gains, self._lims,
                                     TORQUE_MARGIN, float(RCOND), self._warm, tau, slack, lstat)
        # the tick's own time: a first call's compilation (or load from numba's cache) is not counted
        self.session.record([time.perf_counter() - t0 - (compile_seconds() - c0)], [nqp], [slack], [lstat])
        if failed:
            names = [LevelStatus(int(s)).name for s in lstat]
            raise QPFailed(f"HQPTaskSpace: the compiled cascade failed at t = {t:g} s (levels: {names})")
        self.slacks.append(self.session.slacks[-1])
        return tau

    def __call__(self, t: float, q: Any, qd: Any) -> np.ndarray:
        qa = np.ascontiguousarray(q, dtype=float)
        qda = np.ascontiguousarray(qd, dtype=float)
        if self.compiled_tick():
            return self._tick(float(t), qa, qda)
        levels, M, hb = self.levels(float(t), qa, qda)
        res = self.session.solve(levels)
        if not all(s < LevelStatus.FAILED for s in res.statuses):
            why = "; ".join(r for r in res.reasons if r)
            raise QPFailed(f"HQPTaskSpace: the cascade failed at t = {t:g} s: {why}")
        self.slacks.append(res.slack_norms)
        return M @ res.x + hb

    def describe(self) -> dict[str, Any]:
        """Plain parameters (for result metadata)."""
        return {"controller": self.name, "kp": self.kp, "kd": self.kd, "k_null": self.k_null,
                "tau_max": self._tau.tolist(), "qdd_max": self._qdd.tolist(), "solver": self.session.solver.value}
