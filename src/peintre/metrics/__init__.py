"""Metrics computed from a :class:`~peintre.results.Result` (scalars in SI units, for ``metrics.json``).

- :mod:`~peintre.metrics.resolution`: task error, joint speed and path length, time in the +-10 degree
  band, manipulability, condition number, cyclicity, lower-level errors; :func:`kinematic_metrics`
  gathers them all.
"""

from __future__ import annotations

from .resolution import (
    band_fraction,
    band_metric_name,
    cyclicity,
    jacobian_cond_max,
    joint_path_length,
    joint_speed_max,
    kinematic_metrics,
    level_error_rms,
    manipulability_min,
    task_error_final,
    task_error_max,
    task_error_max_tracking,
    task_error_rms,
)

# Alike on purpose: a package's __all__ repeats the names of its modules' __all__ (ruff checks re-exports
# against a literal list; one public surface read in one place).
__all__ = [
    "task_error_max",
    "task_error_rms",
    "task_error_final",
    "task_error_max_tracking",
    "joint_speed_max",
    "joint_path_length",
    "band_fraction",
    "band_metric_name",
    "manipulability_min",
    "jacobian_cond_max",
    "cyclicity",
    "level_error_rms",
    "kinematic_metrics",
]
