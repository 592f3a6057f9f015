"""What the simulation loop hands a controller's Python law at each control tick.

A controller's law is ``torque(t, q, qd, state) -> tau`` (N m, before saturation): ``q, qd`` are what the
controller measures (with the sensor noise), ``state`` a :class:`ControlState` the loop fills at every tick
with the reference, the PID integral and the controller's gains and model, exactly the values the
compiled law reads at that tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._kernels import packed
from .._kernels.kinds import bind
from ..model import PlanarArm

__all__ = ["ControlState"]


@dataclass
class ControlState:
    """The loop's view for a controller's Python law at one control tick.

    Parameters
    ----------
    model : PlanarArm
        The controller's model of the arm (its own, or the simulated arm).
    kp, kd, ki : ndarray, shape (N,)
        The gains in use (resolved for this arm).
    k : int
        The control tick (``t = k control_dt``).
    q_d, qd_d, qdd_d : ndarray, shape (N,)
        The joint reference at this tick (rad, rad/s, rad/s^2): the tabulated reference, or the one a
        two-layer task-space scheme generates.
    z : ndarray, shape (N,)
        The integral of ``q_d - q`` (rad s), integrated by the simulator with the plant (PID).
    r_d, rd_d, rdd_d : ndarray, shape (2,)
        The tip reference at this tick (m, m/s, m/s^2) of a task-space controller (zeros otherwise).
    tref : ndarray, shape (2K - 1, 3, 2)
        The whole tip reference on the half-tick grid ``t = j control_dt / 2`` (row ``2k`` is this tick).
    Pm : ndarray
        The controller's model packed for the kernels (``peintre._kernels.packed(model)``), bound to this state's
        workspace (:func:`peintre._kernels.kinds.bind`).
    fpar : ndarray, shape (8,)
        The task-space law's parameters (``kp_t, kd_t, k_null, lambda^2``), zeros for a joint law.
    tau_c : ndarray, shape (N,)
        A constant torque's value (N m), zeros otherwise.

    Examples
    --------
    >>> import peintre
    >>> s = ControlState.start(peintre.PlanarArm.default(), np.ones((3, 4)))
    >>> s.kp.tolist(), s.q_d.tolist()
    ([1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0])
    """

    model: PlanarArm
    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    k: int = 0
    q_d: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qd_d: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qdd_d: np.ndarray = field(default_factory=lambda: np.zeros(0))
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    r_d: np.ndarray = field(default_factory=lambda: np.zeros(2))
    rd_d: np.ndarray = field(default_factory=lambda: np.zeros(2))
    rdd_d: np.ndarray = field(default_factory=lambda: np.zeros(2))
    tref: np.ndarray = field(default_factory=lambda: np.zeros((1, 3, 2)), repr=False)
    Pm: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    fpar: np.ndarray = field(default_factory=lambda: np.zeros(8), repr=False)
    tau_c: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @classmethod
    def start(cls, model: PlanarArm, gains: np.ndarray, tref: np.ndarray | None = None, fpar: np.ndarray | None = None,
              tau_c: np.ndarray | None = None) -> ControlState:
        """The state before the first tick: gains (3, N) rows Kp, Kd, Ki; ``tref`` the half-tick task table;
        ``fpar`` and ``tau_c`` those of the controller's spec."""
        n = model.n
        g = np.asarray(gains, dtype=float)
        return cls(model, g[0].copy(), g[1].copy(), g[2].copy(), 0, np.zeros(n), np.zeros(n), np.zeros(n),
                   np.zeros(n), tref=np.zeros((1, 3, 2)) if tref is None else np.ascontiguousarray(tref),
                   Pm=bind(packed(model)),  # bound to a workspace of its own (a spatial model's kernels write it)
                   fpar=np.zeros(8) if fpar is None else np.ascontiguousarray(fpar, dtype=float),
                   tau_c=np.zeros(n) if tau_c is None else np.ascontiguousarray(tau_c, dtype=float))

    def at(self, k: int, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, z: np.ndarray) -> ControlState:
        """Fill the state for tick ``k`` (copies: the law may keep what it is given)."""
        self.k = k
        self.q_d, self.qd_d, self.qdd_d, self.z = q_d.copy(), qd_d.copy(), qdd_d.copy(), z.copy()
        if self.tref.shape[0] > 1:
            row = self.tref[2 * k]
            self.r_d, self.rd_d, self.rdd_d = row[0].copy(), row[1].copy(), row[2].copy()
        return self
