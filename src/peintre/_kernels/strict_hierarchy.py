"""Strict hierarchies, compiled (internal; :mod:`peintre.redundancy.hierarchy` validates).

One name for three modules, each with one job:

* :mod:`peintre._kernels.qp` -- :func:`qp_gi`, a dense Goldfarb-Idnani dual active-set QP (the algorithm of
  quadprog: Goldfarb and Idnani 1983), and the small dense linear algebra the cascade needs;
* :mod:`peintre._kernels.cascade` -- :func:`cascade`, the lexicographic cascade (the one definition of the
  law; :func:`peintre.redundancy.hierarchy.solve_hierarchy` validates and calls it), with its QPs solved by
  :func:`qp_gi` and each singular level finished by an exact solve on its active set;
* :mod:`peintre._kernels.hqp_loop` -- :func:`hqp_loop`, the whole closed-loop inverse kinematics run with a
  strict hierarchy, and :func:`torque_tick`, one control tick of the acceleration-level hierarchy.
"""

from __future__ import annotations

from .cascade import (
    ACTIVE_SET_MAX,
    I_DAMPING,
    I_QPS,
    I_RANK,
    I_SCALE,
    I_SIGMA_MAX,
    I_SIGMA_MIN,
    ILL_BAND,
    N_INFO,
    PROX_MU,
    SLACK_RTOL,
    CascadeOut,
    LevelStatus,
    Packed,
    cascade,
)
from .hqp_loop import EqRows, HQPLogs, HQPParams, cascade_out, hqp_loop, level_diag, torque_tick
from .qp import CascadeStatus, qp_gi

__all__ = ["CascadeStatus", "LevelStatus", "Packed", "CascadeOut", "EqRows", "HQPParams", "HQPLogs", "cascade",
           "cascade_out", "level_diag", "qp_gi", "hqp_loop", "torque_tick", "PROX_MU", "ACTIVE_SET_MAX",
           "ILL_BAND", "SLACK_RTOL", "I_RANK", "I_SIGMA_MIN", "I_SIGMA_MAX", "I_SCALE", "I_QPS", "I_DAMPING",
           "N_INFO"]
