"""Symbolic Lagrange dynamics of an N-link planar arm (sympy), its LaTeX and generated numpy code.

Import it on demand (``import peintre.symbolic``): ``import peintre`` does not load sympy, and a
warm start of :func:`numeric_functions` (generated code found in the cache) does not load it either.

- :func:`derive` — ``M``, ``C`` (Christoffel), ``G``, ``T``, ``U`` with symbolic parameters
  ``l_i, m_i, c_i, I_i, g_x, g_y`` (optionally numeric), cached in memory and on disk.
- :func:`to_latex`, :func:`derive_latex` — the equations in LaTeX.
- :func:`numeric_functions` and :func:`symbolic_mass_matrix`, :func:`symbolic_coriolis_matrix`,
  :func:`symbolic_gravity_vector` — numpy code generated with ``cse``, cached as source text.
- :func:`cache_dir`, :func:`cache_stats`, :func:`clear_memory_cache` — the cache.

The cache folder is ``$PEINTRE_CACHE_DIR/symbolic`` (default ``~/.cache/peintre/symbolic``). Its
files are executed when loaded (like a pickle), so it must only be writable by you.

Examples
--------
>>> from peintre.symbolic import numeric_functions
>>> fn = numeric_functions(2, disk_cache=False)
>>> p = {"lengths": [1.0, 1.0], "masses": [1.0, 1.0], "com": [0.5, 0.5], "inertia": [0.1, 0.1]}
>>> fn.mass(p, [0.0, 0.0]).round(6).tolist()
[[2.7, 0.85], [0.85, 0.35]]
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from . import _cache
from ._cache import cache_dir
from .codegen import (
    NumericDynamics,
    numeric_functions,
    symbolic_coriolis_matrix,
    symbolic_gravity_vector,
    symbolic_mass_matrix,
)

if TYPE_CHECKING:
    from .derivation import SymbolicDynamics

# Alike on purpose: a package's __all__ repeats the names of its modules' __all__ (ruff checks re-exports
# against a literal list; one public surface read in one place).
__all__ = [
    "SymbolicDynamics",
    "derive",
    "to_latex",
    "derive_latex",
    "NumericDynamics",
    "numeric_functions",
    "generate_source",
    "symbolic_mass_matrix",
    "symbolic_coriolis_matrix",
    "symbolic_gravity_vector",
    "cache_dir",
    "cache_stats",
    "clear_memory_cache",
]

_LAZY = {
    "SymbolicDynamics": "derivation",
    "derive": "derivation",
    "to_latex": "latex",
    "derive_latex": "latex",
    "generate_source": "codegen",
}


def __getattr__(name: str) -> Any:
    # The sympy-backed parts load on first use, so a warm numeric start stays sympy-free.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def cache_stats() -> dict[str, int]:
    """Counters of this process: derivations, code generations, cache reads/writes/rejections.

    Examples
    --------
    >>> sorted(cache_stats())
    ['codegen', 'derive', 'disk_read', 'disk_rejected', 'disk_write']
    """
    return dict(_cache.STATS)


def clear_memory_cache() -> None:
    """Forget the in-process derivations and generated functions (the disk cache stays).

    Examples
    --------
    >>> clear_memory_cache()
    """
    import sys

    from . import codegen

    codegen._MEMORY.clear()
    derivation = sys.modules.get(f"{__name__}.derivation")
    if derivation is not None:
        derivation._MEMORY.clear()
