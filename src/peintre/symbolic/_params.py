"""Checks of the joint count and of the parameter sets, without sympy (internal)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError

#: Largest N accepted (the cost grows like N^5: N = 4 takes < 1 s, N = 8 about 13 s with the code).
MAX_N = 12


def check_n(n: Any) -> int:
    """Return ``n`` as an int in ``1 .. MAX_N`` or raise :class:`~peintre.errors.ConfigError`."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_N:
        raise ConfigError(f"expected an integer number of joints in 1..{MAX_N}, got {n!r}", key="n", value=n)
    return n


# -- parameters ----------------------------------------------------------------------------
PARAM_KEYS = ("lengths", "masses", "com", "inertia")


def param_arrays(params: Any, n: int) -> tuple[tuple[float, ...], ...]:
    """``(lengths, masses, com, inertia, gravity)`` as float tuples, from a PlanarArm or a mapping.

    A mapping needs the keys ``lengths, masses, com, inertia`` (N values each) and may give
    ``gravity`` (2 values, default ``(0, -9.81)``).
    """
    out = []
    for key in (*PARAM_KEYS, "gravity"):
        if isinstance(params, Mapping):
            if key not in params and key != "gravity":
                raise ConfigError(f"missing parameter (expected keys {', '.join(PARAM_KEYS)})", key=key)
            raw = params.get(key, (0.0, -9.81))
        else:
            try:
                raw = getattr(params, key)
            except AttributeError:
                raise ConfigError(
                    f"expected a PlanarArm or a mapping of parameters, got {type(params).__name__}",
                    key="params",
                ) from None
        want = 2 if key == "gravity" else n
        try:
            vals = tuple(float(v) for v in raw)
        except (TypeError, ValueError):
            raise ConfigError(f"expected {want} numbers, got {raw!r}", key=key, value=raw) from None
        if len(vals) != want or not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"expected {want} finite numbers for a {n}-joint arm, got {raw!r}", key=key, value=raw)
        out.append(vals)
    return tuple(out)
