"""Before a run starts: what it will cost (a :class:`RunPlan`) and whether it can succeed (feasibility).

Every simulation entry point (:func:`~peintre.simulate`, :func:`~peintre.simulate_kinematic`,
:func:`~peintre.simulate_batch`, and through them every experiment, study and sweep) calls one
``preflight_*`` function right after checking its arguments and before allocating anything:

* **the plan**: integration steps and the bytes of every recorded series and working table. Above the
  limits (:class:`Limits`: memory ``min(2 GiB, MemAvailable / 2)``, steps ``1e9``; raised by
  ``--max-memory`` / ``--max-steps`` or :func:`limits`) the run is refused with :class:`~peintre.errors.RunTooLarge`,
  naming duration, dt, the series, the estimate and what to change;
* **feasibility**: a task path against the reachable annulus ``r_min <= |r - base| <= r_max``, joint
  targets and starts against the joint limits, gains against the control rate, torque limits against
  gravity. A run that cannot succeed is refused with :class:`~peintre.errors.Infeasible`; a known risk
  becomes a warning carried by the Result (``meta["warnings"]``).
"""

from __future__ import annotations

from .budget import (  # noqa: F401  (the package's names, one module per job)
    CHECKS,
    DEFAULT_MAX_MEMORY,
    DEFAULT_MAX_STEPS,
    ENV_ALLOW,
    ENV_MEMORY,
    ENV_STEPS,
    GIB,
    Limits,
    allow,
    allowed,
    format_bytes,
    limits,
    mem_available,
    parse_count,
    parse_size,
)
from .cost import (  # noqa: F401  (the package's names, one module per job)
    RATES,
    RunPlan,
    observe,
    plan_dynamic,
    plan_kinematic,
)
from .feasibility import (  # noqa: F401  (the package's names, one module per job)
    MAX_GROWTH,
    NEAR_BOUNDARY,
    PATH_SAMPLES,
    REACH_TOL,
    Finding,
    Severity,
    axis_finding,
    decide,
    gain_findings,
    joint_findings,
    loop_growth,
    reach_findings,
    torque_findings,
)
from .preflight import (  # noqa: F401  (the package's names, one module per job)
    SampledPath,
    preflight_dynamic,
    preflight_kinematic,
)

__all__ = [
    "DEFAULT_MAX_MEMORY",
    "DEFAULT_MAX_STEPS",
    "Severity",
    "Finding",
    "Limits",
    "RunPlan",
    "limits",
    "observe",
    "parse_count",
    "parse_size",
    "format_bytes",
    "mem_available",
    "plan_dynamic",
    "plan_kinematic",
    "reach_findings",
    "joint_findings",
    "gain_findings",
    "axis_finding",
    "torque_findings",
    "decide",
    "allow",
    "allowed",
    "CHECKS",
    "preflight_dynamic",
    "preflight_kinematic",
    "ENV_MEMORY",
    "ENV_STEPS",
    "ENV_ALLOW",
    "GIB",
    "RATES",
    "PATH_SAMPLES",
    "REACH_TOL",
    "NEAR_BOUNDARY",
    "MAX_GROWTH",
    "loop_growth",
    "SampledPath",
]
