"""Strict hierarchies, compiled (internal; :mod:`peintre.redundancy.hierarchy` validates).

One name for three modules, each with one job:

* :mod:`peintre._kernels.qp` -- :func:`qp_gi`, a dense Goldfarb-Idnani dual active-set QP (the algorithm of
  quadprog: Goldfarb and Idnani 1983), and the small dense linear algebra the cascade needs;
* :mod:`peintre._kernels.cascade` -- :func:`cascade`, the same lexicographic cascade as
  :func:`peintre.redundancy.hierarchy.solve_hierarchy` (same branches, tolerances, SVD elimination of the
  equalities and proximal iterations on singular levels), with its QPs solved by :func:`qp_gi`;
* :mod:`peintre._kernels.hqp_loop` -- :func:`hqp_loop`, the whole closed-loop inverse kinematics run with a
  strict hierarchy, and :func:`torque_tick`, one control tick of the acceleration-level hierarchy.
"""

from __future__ import annotations

from .cascade import PROX_MAX, PROX_MU, PROX_TOL, RELAX_TOL, cascade
from .hqp_loop import EqRows, HQPLogs, HQPParams, cycles_now, hqp_loop, torque_tick
from .qp import ACTIVE_TOL, CascadeStatus, qp_gi

__all__ = ["CascadeStatus", "EqRows", "HQPParams", "HQPLogs", "cascade", "qp_gi", "hqp_loop", "cycles_now",
           "torque_tick", "PROX_MU", "PROX_TOL", "PROX_MAX", "ACTIVE_TOL", "RELAX_TOL"]
