"""Many robots at once: :func:`simulate_batch` runs the compiled loop of :func:`peintre.simulate` over a
batch of initial states, in parallel over the cores (numba ``prange``)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from .._kernels import packed
from .._kernels.clock import run_clock
from .._kernels.codes import Integrator
from .._kernels.loop import NO_MODEL, VARIABLES, batch_logs, loop_params, run_batch
from .._validate import joint_array, positive_scalar
from ..errors import ConfigError, ShapeError, SimulationDiverged
from ..metrics.control import energy_ref
from ..model import PlanarArm
from ..model_spatial import SpatialArm, check_chain
from ..results import Result
from .closed_loop import check_kind, compiled_controller, grid
from .guard import ENERGY_RATIO, MAX_ABS, limit_findings
from .integrators import ADAPTIVE, check_integrator
from .plan import preflight_dynamic

__all__ = ["BatchResult", "simulate_batch"]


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
        ``integrator, dt, control_dt, record_every, wall_time_s, compile_time_s, robot_steps_per_s, messages`` ...
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    n_valid: np.ndarray
    diverged: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def result(self, b: int, arm: PlanarArm | SpatialArm | None = None) -> Result:
        """Robot ``b`` as a :class:`Result` (its valid samples)."""
        k = int(self.n_valid[b])
        warnings = [m for m in self.meta.get("messages", []) if m.startswith(f"robot {b} ")]
        if self.diverged[b] and not warnings:
            warnings = [f"robot {b} diverged (see the batch's messages)"]
        warnings = [*warnings, *self.meta.get("warnings", [])]
        if arm is not None:
            warnings += [f.message for f in limit_findings(arm.q_min, arm.q_max, self.t[:k], self.q[b, :k])]
        meta = {"robot": b, **{k2: v for k2, v in self.meta.items() if k2 != "messages"}}
        meta.update(warnings=warnings, success=not bool(self.diverged[b]))
        return Result(t=self.t[:k], q=self.q[b, :k], qd=self.qd[b, :k], tau=self.tau[b, :k], meta=meta, arm=arm)


def simulate_batch(
    arm: PlanarArm | SpatialArm,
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
    arm : PlanarArm or SpatialArm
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
    Each robot runs exactly the loop of :func:`simulate` (bit for bit the same result); one worker per
    numba thread (``numba.get_num_threads()``) takes the next robot as soon as it finishes one, so a
    core shared with another process does less of the batch instead of holding it up. Throughput is
    reported as ``meta["robot_steps_per_s"]`` (control periods).

    Examples
    --------
    >>> import peintre
    >>> arm = peintre.PlanarArm.default()
    >>> b = peintre.simulate_batch(arm, np.zeros((3, 4)), None, 0.01)
    >>> b.q.shape
    (3, 11, 4)
    """
    t_start = run_clock()
    check_chain(arm)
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
    h, nsub, n_ticks = grid(duration, dt, control_dt)
    ctrl, choice = compiled_controller(controller, arm, "simulate_batch")  # the engine rule
    check_kind(ctrl, arm)
    pre = preflight_dynamic(arm, ctrl, q0b, duration, dt, h, nsub, n_ticks, what="simulate_batch", choice=choice,
                            record_every=rec)  # refuses before anything is allocated
    times = np.arange(n_ticks + 1) * h
    spec = ctrl.compiled_form(arm, times, q0b[0], qd0b[0])
    nb = q0b.shape[0]
    kr = n_ticks // rec + 1
    Qb, QDb, TAUb = batch_logs(nb, kr, n)  # every row is written by run_batch
    SATb = np.zeros((nb, n), dtype=np.int64)
    infos = np.zeros((nb, 5), dtype=np.int64)
    e_ref = energy_ref(arm)
    e_lim = positive_scalar(energy_ratio, "energy_ratio") * (e_ref if e_ref > 0 else 1.0)
    t_loop = time.perf_counter()
    params = loop_params(packed(arm), spec, np.zeros((0, 2 * n)), n_ticks, nsub, dt, Integrator.from_label(integrator),
                         positive_scalar(max_abs, "max_abs"), e_lim, rec, full=False)
    run_batch(params._replace(P=NO_MODEL, Pm=NO_MODEL), params.P, params.Pm, q0b, qd0b, Qb, QDb, TAUb, SATb, infos,
              max(1, min(numba.get_num_threads(), nb)))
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
        "engine": choice.engine,
        "engine_reason": choice.reason,
        "engine_parts": [part.describe() for part in choice.parts],
        "n_robots": nb,
        "loop_time_s": loop_s,
        "robot_steps_per_s": nb * n_ticks / loop_s if loop_s > 0 else math.inf,
        "saturated_fraction": float(infos[:, 4].sum()) / max(nb * n_ticks, 1),
        "messages": messages,
        "warnings": pre,
        **t_start.meta(),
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
