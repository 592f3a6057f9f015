"""How one value, status or run is shown on the report page."""

from __future__ import annotations

import html
import math
from typing import Any

from ..runner import ExperimentReport


def _fmt(v: Any) -> str:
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
    if isinstance(v, str) and v in ("inf", "-inf", "nan"):
        return v
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return html.escape(str(v))


def _status_badge(status: str) -> str:
    """``ok`` in green, ``warning`` in amber, anything else (``failed``, ``interrupted``) in red."""
    cls = {"ok": "ok", "warning": "warn"}.get(status, "fail")
    return f"<span class='{cls}'>{html.escape(status)}</span>"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _warned(r: ExperimentReport) -> bool:
    """A run whose status says ``warning`` (preflight) or which logged warnings."""
    return r.status == "warning" or r.meta.get("status") == "warning" or r.metrics.get("status") == "warning" \
        or bool(r.meta.get("warnings"))
