"""Redundancy resolution: pure linear algebra on a stack of levels ``(J_k, v_k)``.

- :mod:`~peintre.redundancy.linalg`: :func:`pinv`, :func:`dls` (constant or variable damping),
  :func:`nullspace_projector`, :func:`variable_damping`;
- :mod:`~peintre.redundancy.resolvers`: :class:`PseudoInverse`, :class:`NullSpaceProjection`,
  :class:`TaskAugmentation`, :class:`TaskPriority`, :class:`SingularityRobustPriority`, each returning
  the joint velocity (or acceleration) and :class:`Diagnostics`;
- :mod:`~peintre.redundancy.hierarchy`: :class:`Level` (equalities and/or inequalities) and
  :func:`solve_hierarchy`, a strict hierarchy of any depth (HQP);
- :mod:`~peintre.redundancy.hqp_resolver`: :class:`HierarchicalQP`, the velocity-level HQP resolver, with the
  inequality tasks :class:`JointLimits` (velocity damper, speed limits) and :class:`JointBand`.
"""

from __future__ import annotations

from .hierarchy import HierarchyResult, HierarchySession, Level, QPFailed, QPSolver, solve_hierarchy
from .hqp_resolver import HierarchicalQP, InequalityTask, JointBand, JointLimits
from .linalg import condition_number, dls, nullspace_projector, pinv, smallest_singular_value, variable_damping
from .resolvers import (
    RESOLVERS,
    Diagnostics,
    Inverse,
    NullSpaceProjection,
    PseudoInverse,
    Resolver,
    SingularityRobustPriority,
    TaskAugmentation,
    TaskPriority,
    make_resolver,
)

# Alike on purpose: a package's __all__ repeats the names of its modules' __all__ (ruff checks re-exports
# against a literal list; one public surface read in one place).
__all__ = [
    "pinv",
    "dls",
    "variable_damping",
    "nullspace_projector",
    "condition_number",
    "smallest_singular_value",
    "Inverse",
    "Diagnostics",
    "Resolver",
    "PseudoInverse",
    "NullSpaceProjection",
    "TaskAugmentation",
    "TaskPriority",
    "SingularityRobustPriority",
    "make_resolver",
    "RESOLVERS",
    "Level",
    "HierarchyResult",
    "HierarchySession",
    "QPSolver",
    "QPFailed",
    "solve_hierarchy",
    "HierarchicalQP",
    "InequalityTask",
    "JointLimits",
    "JointBand",
]
