"""The plant of the compiled loops over one control period: fixed-step integrators, torque held (numba).

:func:`plant_advance` takes ``nsub`` steps of ``dt`` of RK4, semi-implicit Euler or Euler with the
model kind's forward dynamics (:func:`~peintre._kernels.kinds.fd_m`: the articulated-body algorithm of a
planar or a spatial chain), the torque held (zero-order hold); :func:`rhs` is the same plant's ``dx/dt`` for
the adaptive solvers. Every loop (compiled, batch, sweep,
Python) advances its plant with these, so every path does the same arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .codes import Integrator, UnknownKind
from .kinds import fd_m

__all__ = ["NO_RT", "make_stages", "plant_advance", "rhs"]

_RK4 = int(Integrator.RK4)
_SIE = int(Integrator.SEMI_IMPLICIT_EULER)
_EULER = int(Integrator.EULER)
#: Options of the functions that never allocate: no numba runtime, so no reference counting on their array
#: arguments (see :mod:`peintre._kernels.loop`).
NO_RT = {"cache": True, "_nrt": False}


@njit(cache=True)
def make_stages(n):  # noqa: ANN001, ANN201
    """Stage arrays of :func:`plant_advance`: ``a1, qs, v2, a2, v3, a3, v4, a4, zs`` (N,) and ``fw`` (N, N+1).

    ``fw`` is the forward dynamics' scratch (the articulated-body and the Cholesky kernels take the same).
    """
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros((n, n + 1)))

@njit(**NO_RT)
def plant_advance(P, q, qd, z, tau, zq, zmask, has_z, nsub, dt, integ, qdd0,  # noqa: ANN001, ANN201
                  a1, qs, v2, a2, v3, a3, v4, a4, zs, fw):  # noqa: ANN001
    """Advance ``q, qd`` (and the PID integral ``z``) in place by ``nsub`` steps of ``dt``, ``tau`` held.

    ``z' = zmask (zq - q)``. ``qdd0``: the acceleration at the entry state (the caller has it). Stage
    arrays from :func:`make_stages`. ``integ``: :class:`~peintre._kernels.codes.Integrator` RK4,
    SEMI_IMPLICIT_EULER (``qd += h qdd; q += h qd``) or EULER; another value raises
    :class:`~peintre._kernels.codes.UnknownKind`. Forward dynamics: the model kind's (``P``: a planar packed array
    or a :class:`~peintre._kernels.kinds.SpatialModel`).
    """
    n = q.shape[0]
    h = dt
    if integ != _RK4 and integ != _SIE and integ != _EULER:
        raise UnknownKind("plant_advance: integ is not an Integrator (RK4, SEMI_IMPLICIT_EULER, EULER)")
    for step in range(nsub):
        if step == 0:
            for i in range(n):
                a1[i] = qdd0[i]
        else:
            fd_m(P, q, qd, tau, fw, a1)
        if integ == _RK4:
            for i in range(n):
                zs[i] = zq[i] - q[i]
                qs[i] = q[i] + 0.5 * h * qd[i]
                v2[i] = qd[i] + 0.5 * h * a1[i]
            fd_m(P, qs, v2, tau, fw, a2)
            for i in range(n):
                zs[i] += 2.0 * (zq[i] - qs[i])
                qs[i] = q[i] + 0.5 * h * v2[i]
                v3[i] = qd[i] + 0.5 * h * a2[i]
            fd_m(P, qs, v3, tau, fw, a3)
            for i in range(n):
                zs[i] += 2.0 * (zq[i] - qs[i])
                qs[i] = q[i] + h * v3[i]
                v4[i] = qd[i] + h * a3[i]
            fd_m(P, qs, v4, tau, fw, a4)
            for i in range(n):
                zs[i] += zq[i] - qs[i]
                q[i] += h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
                qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
                if has_z:
                    z[i] += h / 6.0 * zmask[i] * zs[i]
        else:
            for i in range(n):
                if has_z:
                    z[i] += h * zmask[i] * (zq[i] - q[i])
                if integ == _SIE:
                    qd[i] += h * a1[i]
                    q[i] += h * qd[i]
                else:
                    q[i] += h * qd[i]
                    qd[i] += h * a1[i]

@njit(cache=True)
def rhs(P, x, tau, zq, zmask, has_z, fw, out):  # noqa: ANN001, ANN201
    """``dx/dt`` of the state ``x = (q, qd[, z])`` with ``tau`` held (for the adaptive solvers)."""
    n = tau.shape[0]
    q = x[:n]
    qd = x[n : 2 * n]
    fd_m(P, q, qd, tau, fw, out[n : 2 * n])
    for i in range(n):
        out[i] = qd[i]
        if has_z:
            out[2 * n + i] = zmask[i] * (zq[i] - q[i])
