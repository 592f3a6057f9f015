"""Boundary checks shared by the public functions (internal)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

import numpy as np

from .errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError


def refuse_complex(x: Any, name: str) -> None:
    """Refuse complex numbers (ArgumentTypeError) instead of dropping their imaginary part silently."""
    try:
        kind = (x if isinstance(x, np.ndarray) else np.asarray(x)).dtype.kind
    except (TypeError, ValueError):
        return  # not an array of numbers: the caller's conversion says so
    if kind == "c":
        raise ArgumentTypeError(f"expected real numbers, got complex values {x!r}: peintre computes in real "
                                "arithmetic (for derivatives use the jacobian functions, or finite differences)",
                                key=name, value=x)


def joint_array(x: Any, n: int, name: str) -> np.ndarray:
    """Return ``x`` as a float array of shape ``(..., n)``, finite, or raise :class:`ShapeError`
    (:class:`ArgumentTypeError` for complex numbers, never made real silently)."""
    refuse_complex(x, name)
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
    """Return a finite 1-D float vector (of length ``n`` if given); complex numbers are refused."""
    refuse_complex(x, name)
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


def real_number(x: Any, name: str) -> float:
    """``x`` as a float if it is a real number (an int or float, numpy's too); an ArgumentTypeError naming
    ``name`` for a string, a bool, a complex or None (which ``float()`` would take or half-take)."""
    if not _real(x) and not (isinstance(x, np.ndarray) and x.ndim == 0 and _real(x.item())):  # "1", 1j, True
        raise ArgumentTypeError(f"expected a number, got {x!r} ({type(x).__name__})", key=name, value=x)
    return float(x)


def positive_scalar(x: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``x`` as a positive finite float, or raise a :class:`ShapeError` naming it."""
    v = real_number(x, name)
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


def _real(x: Any) -> bool:
    """A real number: an int or a float (numpy's too), not a bool, a string or a complex."""
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def _whole(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def seed_value(x: Any, name: str = "seed", *, source: str | None = None) -> int:
    """``x`` as a noise seed: a whole number >= 0 (what :func:`numpy.random.default_rng` takes).

    Integral floats (``2.0``, ``1e3``, as a study file or ``--set`` may give them) are taken as whole numbers.

    Raises
    ------
    ArgumentTypeError
        Not a number (a string, None, a list).
    ConfigError
        A number that is not whole (1.5), or a negative one.

    Examples
    --------
    >>> seed_value(3)
    3
    >>> seed_value(-1)
    Traceback (most recent call last):
    ...
    peintre.errors.ConfigError: seed: expected a whole number >= 0 (a noise seed), got -1
    """
    if not (_whole(x) or (_real(x) and np.isfinite(x) and float(x).is_integer())):  # 1e3, as a file may give it
        cls = ConfigError if _real(x) else ArgumentTypeError
        raise cls(f"expected a whole number >= 0 (a noise seed), got {x!r} ({type(x).__name__})", source=source,
                  key=name, value=x)
    if x < 0:
        raise ConfigError(f"expected a whole number >= 0 (a noise seed), got {x}", source=source, key=name, value=x)
    return int(x)


def body_physics(mass: float, inertia: Any) -> str | None:
    """What makes a rigid body impossible, or None: the same rules for every robot file (URDF, MJCF, TOML).

    A body has ``mass >= 0`` and an inertia tensor (about its centre of mass, kg m^2) that is symmetric,
    positive semi-definite, with principal moments ``a <= b <= c`` that satisfy the triangle inequality
    ``a + b >= c`` (``c = a + b`` for a flat body: no body is flatter). The tolerance is relative to the
    largest moment (1e-9 of it). The rules hold in every frame (a rotation keeps the principal moments), so
    they hold after any change of frame of the file.

    Examples
    --------
    >>> body_physics(1.0, np.diag([0.1, 0.1, 0.05])) is None
    True
    >>> body_physics(1.0, np.diag([0.1, 0.1, 0.3]))
    'principal moments (0.1, 0.1, 0.3) kg m^2 break the triangle inequality a + b >= c: no rigid body has them'
    """
    if not (np.isfinite(mass) and mass >= 0):
        return f"mass {mass!r} kg: expected a non-negative finite number"
    ten = np.asarray(inertia, dtype=float)
    scale = float(np.max(np.abs(ten))) if ten.size else 0.0
    if scale == 0.0:
        return None
    tol = 1e-9 * scale
    if ten.shape != (3, 3) or not np.all(np.isfinite(ten)) or np.max(np.abs(ten - ten.T)) > tol:
        return f"inertia {ten.tolist()} kg m^2: expected a finite symmetric 3x3 tensor"
    a, b, c = (float(x) for x in np.linalg.eigvalsh(ten))
    moments = f"({a:.6g}, {b:.6g}, {c:.6g}) kg m^2"
    if a < -tol:
        return (f"inertia tensor is not positive semi-definite (principal moments {moments}): no body has a "
                "negative moment of inertia")
    if a + b < c - tol:
        return f"principal moments {moments} break the triangle inequality a + b >= c: no rigid body has them"
    return None


def some_mass(masses: Any) -> str | None:
    """None if at least one link has a positive mass; else what is wrong (a massless arm has no dynamics).

    Examples
    --------
    >>> some_mass([0.0, 0.0])
    'every link has zero mass: expected at least one positive mass (a massless arm has no dynamics)'
    """
    m = np.asarray(masses, dtype=float)
    if m.size and not np.any(m > 0):
        return "every link has zero mass: expected at least one positive mass (a massless arm has no dynamics)"
    return None


def check_some_mass(arm: Any) -> None:
    """Refuse to write a robot file of an arm whose every link is massless (no reader would take it back)."""
    massless = some_mass(arm.masses)
    if massless:
        raise ConfigError(f"{massless}; a robot file of it could not be read back", key="masses",
                          value=arm.masses.tolist())
