"""How one value, status or run is shown on the report page (as plain text: the templates escape it)."""

from __future__ import annotations

import math
from typing import Any

from ..runner import ExperimentReport


def _fmt(v: Any) -> str:
    """A value as the page shows it: numbers to 4 significant digits (scientific when tiny or huge).

    Examples
    --------
    >>> _fmt(0.000123), _fmt(12.3456), _fmt([1.0, 2.5]), _fmt("<b>")
    ('1.230e-04', '12.35', '[1, 2.5]', '<b>')
    """
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float)):
        f = float(v)
        if not math.isfinite(f):
            return str(f)
        if f == 0:
            return "0"
        a = abs(f)
        return f"{f:.3e}" if a < 1e-3 or a >= 1e5 else f"{f:.4g}"
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _warned(r: ExperimentReport) -> bool:
    """A run whose status says ``warning`` (preflight) or which logged warnings."""
    return r.status == "warning" or r.meta.get("status") == "warning" or r.metrics.get("status") == "warning" \
        or bool(r.meta.get("warnings"))
