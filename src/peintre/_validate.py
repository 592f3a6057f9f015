"""Boundary checks shared by the public functions (internal)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

import numpy as np

from .errors import ShapeError, UnknownNameError


def joint_array(x: Any, n: int, name: str) -> np.ndarray:
    """Return ``x`` as a float array of shape ``(..., n)``, finite, or raise :class:`ShapeError`."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected an array of numbers of shape (..., {n}), got {x!r}") from exc
    if a.ndim == 0 or a.shape[-1] != n:
        raise ShapeError(f"{name}: expected shape (..., {n}) for a {n}-joint arm, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ShapeError(
            f"{name}: holds a non-finite value {float(a[tuple(bad)])} at index {tuple(int(i) for i in bad)}"
        )
    return a


def broadcast(*named: tuple[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """Broadcast the batch axes of several ``(..., n)`` arrays, with a clear error."""
    try:
        shape = np.broadcast_shapes(*(a.shape for _, a in named))
    except ValueError as exc:
        desc = ", ".join(f"{k} {a.shape}" for k, a in named)
        raise ShapeError(f"batch shapes do not broadcast: {desc}") from exc
    return tuple(np.broadcast_to(a, shape) for _, a in named)


def finite_vector(x: Any, n: int | None, name: str) -> np.ndarray:
    """Return a finite 1-D float vector (of length ``n`` if given)."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a vector of numbers, got {x!r}") from exc
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "(k,)"
        raise ShapeError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: holds a non-finite value: {a.tolist()}")
    return a


def positive_scalar(x: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``x`` as a positive finite float, or raise a :class:`ShapeError` naming it."""
    try:
        v = float(x)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a number, got {x!r}") from exc
    ok = np.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        rel = "non-negative" if allow_zero else "positive"
        raise ShapeError(f"{name}: expected a {rel} finite number, got {x!r}")
    return v


def unknown_name(value: Any, known: Iterable[str], name: str, *, what: str = "", source: str | None = None
                 ) -> UnknownNameError:
    """The :class:`UnknownNameError` for ``value`` not among ``known``, with a "did you mean" hint.

    Examples
    --------
    >>> str(unknown_name("rk5", ["rk4", "euler"], "integrator"))
    "integrator: unknown name 'rk5'; did you mean 'rk4'? (expected one of: rk4, euler)"
    """
    names = [str(k) for k in known]
    close = difflib.get_close_matches(str(value), names, n=1) if isinstance(value, str) else []
    hint = f"; did you mean {close[0]!r}?" if close else ""
    label = f"unknown {what}" if what else "unknown name"
    return UnknownNameError(f"{label} {value!r}{hint} (expected one of: {', '.join(names)})", source=source,
                            key=name, value=value)
