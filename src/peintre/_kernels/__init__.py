"""Compiled (numba) kernels for the hot loops: kinematics and dynamics of ONE state of a planar chain.

Internal: no validation, no allocation, every kernel is ``@njit(cache=True, fastmath=False, _nrt=False)``
and writes into caller-provided ``out`` arrays (float64, C-contiguous). ``_nrt=False`` (no numba runtime:
the kernels never allocate) removes the reference-count updates of the array arguments that numba
otherwise leaves at the entry and exit of a kernel whose control flow defeats its refcount pruning;
they cost ~35 ns per call (half the cost of ``gravity_k`` for N = 4). Call them from other njit code (simulation
loops, controllers) or from Python once validated. The public, validated, broadcasting API is
:mod:`peintre.kinematics` and :mod:`peintre.dynamics`.

Packed parameters
-----------------
``P = pack_arm(arm)`` is a read-only float64 C-contiguous array of shape ``(14, max(N, 2))``:

======  =========================================================
row     content (entry i = link/joint i, 0-based)
======  =========================================================
0       lengths l_i (m)
1       masses m_i (kg)
2       com: the CoM of link i from joint i, along link i (m)
3       inertia about the CoM, about z (kg m^2)
4       viscous friction (N m s/rad)
5       Coulomb friction (N m)
6       tau_max (N m; ``inf`` = unlimited)
7       gravity: ``P[7, 0] = gx``, ``P[7, 1] = gy`` (m/s^2), rest 0
8       joint offsets (rad), the base angle added to ``P[8, 0]``
9       com_across: the CoM of link i across link i, along ``z x u_i`` (m)
10      rotor inertia of joint i (kg m^2), added to ``M_ii`` only
11      base position: ``P[11, 0] = x``, ``P[11, 1] = y`` (m), rest 0
12      axis sign s_i = +1 or -1 (joint i turns about +z or -z)
13      flags: ``P[13, 0] = 1`` if some ``s_i = -1`` (the kernels then run their sign pass), rest 0
======  =========================================================

With an axis sign -1 the kernels work in the chain's coordinates ``s_i q_i`` and return the file's:
angles, speeds and accelerations are multiplied by ``s_i`` on the way in, torques and Jacobian columns
on the way out (``M_jk`` by ``s_j s_k``); friction acts on the joint's own speed.

The absolute angle of link i is ``theta_i = sum_{j <= i} (s_j q_j + P[8, j])``, ``u_i = (cos, sin)
theta_i``; joint i+1 is at ``p_i + l_i u_i`` from ``p_0 = P[11, :2]``, the CoM of link i at ``p_i +
com_i u_i + com_across_i z x u_i``. With rows 8..11 zero (the reference arm) every kernel does the
arithmetic of the collinear chain, bit for bit (the extra terms add exact zeros).

**N is never read from P**: every kernel takes N from its joint argument (``q.shape[0]``, or
``qd.shape[0]`` for ``friction_k``). P has ``max(N, 2)`` columns only so that row 7 can hold gravity
for a one-link arm; for N = 1 the second column of rows 0..6 and 8..10 and 12 is padding (zero). Use ``arm.n`` (or
``q.shape[0]``), not ``P.shape[1]``.

Kernels (N = number of joints; shapes of the ``out`` arrays)
------------------------------------------------------------
Kinematics (:mod:`peintre._kernels.planar_kinematics`)::

    fk_k(P, q, out)            out (2,)    tip position
    jac_k(P, q, out)           out (2, N)  tip Jacobian dr/dq
    jdot_qd_k(P, q, qd, out)   out (2,)    Jdot(q, qd) qd

Dynamics (:mod:`peintre._kernels.planar_dynamics`), equation ``M qdd + C qd + G + tau_f = tau``::

    mass_k(P, q, out)                         out (N, N)  M(q), symmetric, O(N^2)
    coriolis_k(P, q, qd, out)                 out (N, N)  C(q, qd), Christoffel form (Mdot - 2C skew)
    gravity_k(P, q, out)                      out (N,)    G(q) = dU/dq
    bias_k(P, q, qd, out)                     out (N,)    C qd + G  (Newton-Euler, O(N), no friction)
    friction_k(P, qd, out)                    out (N,)    tau_f = viscous qd + coulomb sign(qd)
    forward_dynamics_k(P, q, qd, tau, work, out)
                                              out (N,)    qdd = M^-1 (tau - C qd - G - tau_f);
                                              work (N, N+1) scratch (in-place Cholesky); NaN if M not SPD
    inverse_dynamics_k(P, q, qd, qdd, out)    out (N,)    M qdd + C qd + G + tau_f (Newton-Euler, O(N))
    energy_k(P, q, qd) -> (T, U)              floats (J): T = 1/2 qd^T M qd, U = -sum m_i g . p_ci

Articulated-body forward dynamics (:mod:`peintre._kernels.articulated`), O(N), faster than the
Cholesky ``forward_dynamics_k`` at every N (N = 4: ~85 against ~140 ns; N = 32: ~0.8 against ~4 us)::

    forward_dynamics_aba_k(P, q, qd, tau, work, out)
                                              out (N,)    qdd, as forward_dynamics_k to round-off;
                                              work (N, W >= N+1) scratch (the same as forward_dynamics_k)
    forward_dynamics_energy_k(P, q, qd, tau, work, out, tip) -> (T, U)
                                              the same qdd, plus energy_k's (T, U) and fk_k's tip (2,)
                                              bit for bit, from one cos/sin per link (a loop's tick)

Lower-level pieces, also allocation-free: ``mass_upper_k(P, q, M)`` (upper triangle of M into
``M[:N, :N]``, M may be wider), ``rnea_k(P, q, qd, qdd, with_qdd, out)`` (Newton-Euler without friction;
``with_qdd=False`` ignores ``qdd``), ``cholesky_solve_k(A, n, out) -> bool`` (solves
``A[:n, :n] x = A[:n, n]`` in place).

Caching caveat (development only): numba's on-disk cache (``cache=True``) is invalidated by a change
of the *caller's own* source file, not of the functions it calls in other files. After editing a
kernel here, delete the ``__pycache__/*.nbi``/``*.nbc`` files of the modules that call it (for example
``peintre/_kernels/batch.py`` and the simulation loops), or run with a fresh ``NUMBA_CACHE_DIR``;
otherwise they keep running the old kernel code. Users installing a release are not affected.

The ``out`` arrays must not alias the inputs. Kernels are re-entrant (no global state), so batch
loops may run them in parallel with one ``out``/``work`` per thread.

Examples
--------
>>> import numpy as np
>>> from peintre import PlanarArm
>>> P = pack_arm(PlanarArm.default())
>>> r = np.empty(2)
>>> fk_k(P, np.zeros(4), r)
>>> r.tolist()
[2.0, 0.0]
"""

from __future__ import annotations

import numpy as np

from ..model_spatial import SpatialArm

# The kernels under one roof, alike on purpose: the same names as the drivers of batch.py import and
# dynamics.py lists in its __all__ (a list of names, not logic).
from .articulated import forward_dynamics_aba_k, forward_dynamics_energy_k
from .kinds import loop_model
from .planar_dynamics import (
    bias_k,
    cholesky_solve_k,
    coriolis_k,
    energy_k,
    forward_dynamics_k,
    friction_k,
    gravity_k,
    inverse_dynamics_k,
    mass_k,
    mass_upper_k,
    rnea_k,
)
from .planar_kinematics import fk_k, jac_k, jdot_qd_k

__all__ = [
    "Entry",
    "pack_arm",
    "packed",
    "packed_n",
    "fk_k",
    "jac_k",
    "jdot_qd_k",
    "mass_k",
    "coriolis_k",
    "gravity_k",
    "bias_k",
    "friction_k",
    "forward_dynamics_k",
    "forward_dynamics_aba_k",
    "forward_dynamics_energy_k",
    "inverse_dynamics_k",
    "energy_k",
    "mass_upper_k",
    "rnea_k",
    "cholesky_solve_k",
]

_ATTR = "_peintre_packed"


def pack_arm(arm) -> np.ndarray:
    """Pack the parameters of a :class:`~peintre.model.PlanarArm` into ``P`` (see the module doc).

    Parameters
    ----------
    arm : PlanarArm

    Returns
    -------
    ndarray, shape (14, max(N, 2))
        Read-only, float64, C-contiguous. A new array on each call (see :func:`packed` for the cached
        one).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> P = pack_arm(PlanarArm.default())
    >>> P.shape, P[0].tolist(), P[7, :2].tolist()
    ((14, 4), [0.8, 0.6, 0.4, 0.2], [0.0, -9.81])
    """
    n = arm.n
    P = np.zeros((14, max(n, 2)))
    for row, key in enumerate(("lengths", "masses", "com", "inertia", "viscous", "coulomb", "tau_max")):
        P[row, :n] = getattr(arm, key)
    P[7, :2] = arm.gravity
    P[8, :n] = arm.offsets
    P[8, 0] += arm.base_angle
    P[9, :n] = arm.com_across
    P[10, :n] = arm.rotor_inertia
    P[11, :2] = arm.base_position
    P[12, :n] = arm.axis_sign
    P[13, 0] = float(bool(np.any(arm.axis_sign != 1.0)))
    P.setflags(write=False)
    return P


def packed(arm):  # noqa: ANN001, ANN201
    """The compiled model of ``arm``, the form every compiled loop takes (:mod:`peintre._kernels.kinds`).

    A :class:`~peintre.model.PlanarArm`: its packed array ``P`` (:func:`pack_arm`), computed once and cached on
    the (frozen) instance. A :class:`~peintre.model_spatial.SpatialArm`: a
    :class:`~peintre._kernels.kinds.SpatialModel` (its packed parameters cached, a new workspace on each call:
    one per run). Anything else is refused by name.

    :class:`~peintre.model.PlanarArm` is frozen and unhashable, so the cache is a private attribute set
    with ``object.__setattr__`` (holding ``(P, N)``); it is never part of equality or ``repr``, and a
    changed arm (``arm.replace(...)``) is a new instance with its own cache.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm = PlanarArm.default()
    >>> packed(arm) is packed(arm)
    True
    """
    if isinstance(arm, SpatialArm):
        return loop_model(arm)
    return packed_n(arm)[0]


def packed_n(arm) -> tuple[np.ndarray, int]:
    """``(packed(arm), arm.n)``, from the same cache (one dictionary look-up when cached).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> packed_n(PlanarArm.default())[1]
    4
    """
    try:  # the cached look-up, again in arm_params on purpose: one call on the per-call fast paths
        return arm.__dict__[_ATTR]
    except KeyError:
        pn = (pack_arm(arm), arm.n)
        object.__setattr__(arm, _ATTR, pn)
        return pn


#: The exceptions that send a public call from its compiled single-state path to its validating path.
FAST_MISS = (KeyError, AttributeError, TypeError, ValueError)


class Entry:
    """The compiled entry point of a single-state driver (:mod:`peintre._kernels.batch` ``*_one``) for its one
    signature, called without numba's dispatch (which resolves the argument types on every call: ~0.5 us of a
    ~1.5 us public call).

    The signature is fixed: ``P`` (read-only float64 C 2-D), then float64 C-contiguous arrays of the given
    dimensions (the inputs typed unaligned, so that any C-contiguous float64 array is valid). The entry point
    does NOT check types: a caller passes only ``P`` from :func:`packed_n`, inputs made by
    ``np.ascontiguousarray(x)`` and checked to be 1-D and float64 (an int or complex array takes the checked
    path, never a cast that would drop an imaginary part), and outputs it allocated itself. It is
    compiled (or loaded from numba's cache) on the first call.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre._kernels.batch import fk_one
    >>> P, n = packed_n(PlanarArm.default())
    >>> fk = Entry(fk_one, 1, -1)  # q (N,), then out (2,): a negative dimension is an output
    >>> out = np.empty(2)
    >>> fk.call(P, np.zeros(n), out), out.tolist()
    (True, [2.0, 0.0])
    """

    __slots__ = ("call", "_dispatcher", "_ndims")

    def __init__(self, dispatcher, *ndims: int) -> None:  # noqa: ANN001
        self._dispatcher = dispatcher
        self._ndims = ndims
        self.call = self._first

    def _first(self, *args):  # noqa: ANN002, ANN202
        from numba import types

        sig = (types.Array(types.float64, 2, "C", readonly=True),) + tuple(
            types.Array(types.float64, abs(d), "C", aligned=d < 0) for d in self._ndims)
        self.call = self._dispatcher.compile(sig)
        return self.call(*args)


def arm_params(arm) -> tuple[np.ndarray, int]:
    """``(P, N)`` of a :class:`~peintre.PlanarArm` (cached on it), or an ArgumentTypeError naming ``arm``.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> arm_params(PlanarArm.default())[1]
    4
    """
    try:  # the cached look-up of packed_n, again on purpose: no nested call on the per-call fast paths
        return arm.__dict__[_ATTR]
    except (KeyError, AttributeError):
        from ..errors import ArgumentTypeError
        from ..model import PlanarArm

        if not isinstance(arm, PlanarArm):
            raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm) from None
        return packed_n(arm)
