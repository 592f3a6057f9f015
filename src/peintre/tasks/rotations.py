"""Rotations in 3-D for the spatial tasks and paths: the exponential and logarithm maps of SO(3), batched.

A rotation vector ``w = theta k`` (rad; ``k`` a unit axis) and a rotation matrix ``R`` are tied by
``R = exp([w]x)`` (Rodrigues) and ``w = log(R)``, with ``theta`` in ``[0, pi]``. The orientation error of the
spatial tasks is ``log(R_d R^T)``: the rotation, in world axes, that takes ``R`` to ``R_d``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validate import refuse_complex
from ..errors import ConfigError, ShapeError

__all__ = ["hat", "so3_exp", "so3_log", "rotation_matrix"]

#: Below this angle (rad) the series of ``sin(theta) / theta`` and friends are used.
_SMALL = 1e-4
#: Above this angle (rad) the axis of ``log`` is read from the symmetric part of ``R`` (``sin theta`` is small).
_NEAR_PI = 3.0
#: Largest ``|R^T R - I|`` accepted from a user's rotation matrix.
ORTHO_TOL = 1e-9


def hat(w: Any) -> np.ndarray:
    """The skew matrix ``[w]x`` with ``[w]x v = w x v``.

    Parameters
    ----------
    w : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> hat([1.0, 2.0, 3.0]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    w = np.asarray(w, dtype=float)
    z = np.zeros(w.shape[:-1])
    x, y, c = w[..., 0], w[..., 1], w[..., 2]
    return np.stack([np.stack([z, -c, y], -1), np.stack([c, z, -x], -1), np.stack([-y, x, z], -1)], -2)


def so3_exp(w: Any) -> np.ndarray:
    """The rotation matrix of a rotation vector (Rodrigues' formula).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vectors ``theta k`` (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)

    Notes
    -----
    ``R = I + (sin theta / theta) [w]x + ((1 - cos theta) / theta^2) [w]x^2``, the two coefficients by their
    Taylor series below ``theta = 1e-4``.

    Examples
    --------
    >>> so3_exp([0.0, 0.0, np.pi / 2]).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    w = np.asarray(w, dtype=float)
    th2 = np.sum(w * w, axis=-1)
    th = np.sqrt(th2)
    small = th < _SMALL
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    K = hat(w)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def so3_log(R: Any) -> np.ndarray:
    """The rotation vector of a rotation matrix, ``theta`` in ``[0, pi]``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (orthonormal, det +1; not checked here: see :func:`rotation_matrix`).

    Returns
    -------
    ndarray, shape (..., 3)
        ``w = theta k`` (rad) with ``exp([w]x) = R``.

    Notes
    -----
    ``theta = atan2(|v| / 2, (tr R - 1) / 2)`` with ``v = vee(R - R^T) = 2 sin(theta) k``. Near the identity
    ``w = v theta / (2 sin theta)`` (the ratio by its series below ``1e-4``); near ``pi`` (``theta > 3``, where
    ``sin theta`` loses the axis) ``k`` is the largest column of ``(R + R^T) / 2 - cos(theta) I =
    (1 - cos theta) k k^T``, signed along ``v``. At ``theta = pi`` exactly, either of ``+-pi k`` is returned.

    Examples
    --------
    >>> so3_log(so3_exp([0.1, -0.2, 0.3])).round(12).tolist()
    [0.1, -0.2, 0.3]
    >>> np.abs(so3_log(np.diag([1.0, -1.0, -1.0]))).round(12).tolist()  # a half turn about x
    [3.14159265359, 0.0, 0.0]
    """
    R = np.asarray(R, dtype=float)
    if R.shape == (3, 3):
        return _log_one(R)
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s2 = np.linalg.norm(v, axis=-1)  # 2 sin(theta)
    c = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    th = np.arctan2(0.5 * s2, c)
    small = th < _SMALL
    near = th > _NEAR_PI
    safe = np.where(small | near, 1.0, s2)  # near pi the ratio is not used (and s2 may be 0)
    ratio = np.where(small, 0.5 * (1.0 + th * th / 6.0), th / safe)  # theta / (2 sin theta)
    w = ratio[..., None] * v
    if np.any(near):
        S = 0.5 * (R + np.swapaxes(R, -1, -2)) - c[..., None, None] * np.eye(3)
        d = np.diagonal(S, axis1=-2, axis2=-1)
        i = np.argmax(d, axis=-1)
        col = np.take_along_axis(S, i[..., None, None], axis=-1)[..., 0]  # column i, shape (..., 3)
        dii = np.take_along_axis(d, i[..., None], axis=-1)[..., 0]
        k = col / np.sqrt(np.maximum((1.0 - c) * dii, 1e-300))[..., None]
        nk = np.linalg.norm(k, axis=-1, keepdims=True)
        k = k / np.where(nk > 0.0, nk, 1.0)  # 0 only away from pi (the identity), where k is not used
        sign = np.where(np.sum(k * v, axis=-1) < 0.0, -1.0, 1.0)
        w = np.where(near[..., None], (sign * th)[..., None] * k, w)
    return w


def rotation_matrix(value: Any, key: str = "rotation") -> np.ndarray:
    """``value`` as a read-only rotation matrix (3, 3), or a peintre error naming ``key``.

    Parameters
    ----------
    value : array_like, shape (3, 3)
        Orthonormal to :data:`ORTHO_TOL` with determinant +1.
    key : str, optional
        The argument's name, for the error.

    Returns
    -------
    ndarray, shape (3, 3)

    Raises
    ------
    ShapeError
        Not a finite 3 x 3 array.
    ConfigError
        Not a rotation.

    Examples
    --------
    >>> rotation_matrix(np.eye(3)).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    refuse_complex(value, key)
    try:
        R = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"expected a 3 x 3 rotation matrix, got {value!r}", key=key) from exc
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ShapeError(f"expected a finite 3 x 3 rotation matrix, got shape {R.shape}", key=key)
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > ORTHO_TOL or np.linalg.det(R) < 0:
        raise ConfigError(f"expected a rotation (R^T R = I to {ORTHO_TOL:g}, det +1), got |R^T R - I| = "
                          f"{err:.3g}, det {np.linalg.det(R):.6g}", key=key, value=R.tolist())
    R.setflags(write=False)
    return R


def _log_one(R: np.ndarray) -> np.ndarray:
    """:func:`so3_log` of one matrix (3, 3), the same formulas on Python floats (the CLIK loop's case)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    v = (r21 - r12, r02 - r20, r10 - r01)
    s2 = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    c = min(1.0, max(-1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    th = math.atan2(0.5 * s2, c)
    if th > _NEAR_PI:
        S = 0.5 * (R + R.T) - c * np.eye(3)
        i = int(np.argmax(np.diagonal(S)))
        k = S[:, i] / math.sqrt(max((1.0 - c) * S[i, i], 1e-300))
        k = k / np.linalg.norm(k)
        return (-th if float(k @ v) < 0.0 else th) * k
    ratio = 0.5 * (1.0 + th * th / 6.0) if th < _SMALL else th / s2
    return np.array(v) * ratio
