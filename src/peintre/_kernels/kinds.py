"""One name per quantity for every kind of robot model: what the compiled loops call (numba overloads).

The loops (:mod:`~peintre._kernels.loop`, :mod:`~peintre._kernels.tick`, :mod:`~peintre._kernels.plant`,
:mod:`~peintre._kernels.control`) are written once, against the names below. Each name is resolved when numba
types the loop, by the TYPE of the model it is given, to that kind's kernel:

* a planar chain's model is its packed array ``P`` (:func:`peintre._kernels.packed`, a 2-D float64 array): the
  planar kernels (:mod:`~peintre._kernels.articulated`, :mod:`~peintre._kernels.planar_dynamics`,
  :mod:`~peintre._kernels.planar_kinematics`);
* a spatial chain's model is a :class:`SpatialPlant` (its packed ``P``, friction and tip frame), which each run
  binds to a workspace of its own (:func:`bind_m`: a :class:`SpatialModel`) for the allocation-free spatial
  kernels of :mod:`~peintre._kernels.spatial_dynamics` and :mod:`~peintre._kernels.spatial_kinematics`.

So one loop definition is compiled once per kind (numba specialises it on the argument types) and kept in the
on-disk cache per kind (tests/test_loop_kinds.py checks both are cache hits in a fresh process); no kind code is
read inside a loop. A quantity a kind has no kernel for is an error when a loop is compiled for that kind, or,
for the few planar-only steps a loop's branch may still name (the fused tick of computed torque, the task-space
laws), a spatial implementation that raises :class:`~peintre._kernels.codes.UnknownKind` naming the step; the
Python side never sends a spatial model there (:func:`shares_angles` is False for it, and
:mod:`peintre.engine` refuses the task-space controllers on a spatial arm by name).

Names (``M``: the model, ``fw``: the planar forward-dynamics scratch, unused by the spatial kind)::

    fd_m(M, q, qd, tau, fw, out)                     qdd = M^-1 (tau - C qd - G - tau_f)
    fd_energy_tip_m(M, q, qd, tau, fw, out, tip)     the same qdd; returns (T, U); the tip's position into tip
    energy_m(M, q, qd) -> (T, U)                     kinetic and potential energy (J)
    tip_m(M, q, tip)                                 the tip's position (m): 2 entries planar, 3 spatial
    tip_dim(M) -> int                                2 or 3
    gravity_m(M, q, out)                             G(q)
    inverse_dynamics_m(M, q, qd, qdd, out)           M qdd + C qd + G + tau_f
    resolve_acc_m(M, q, qd, tref, j, kp, kd, kn, lam2, J, r, jdq, out)     the task-space law (planar only)
    shares_angles_m(kind, P, Pm, noise) -> bool      the fused computed-torque tick applies (planar only)
    same_dynamics_m(P, Pm) -> bool
    tick_angles_m, inverse_dynamics_angles_m, aba_from_angles_m          the fused tick's steps (planar only)
    bind_m(M)                                        the model bound to a workspace of its own (one per run)
    model_at(Ps, b)                                  point b's plant among a sweep's stacked plants
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from .articulated import aba_from_angles_k, forward_dynamics_aba_k, forward_dynamics_energy_k, tick_angles_k
from .codes import CompiledOnly, ControlKind, UnknownKind
from .planar_dynamics import energy_k, gravity_k, inverse_dynamics_angles_k, inverse_dynamics_k
from .planar_kinematics import fk_k
from .spatial_dynamics import spatial_aba_w, spatial_energy_w, spatial_gravity_w, spatial_rnea_w
from .spatial_kinematics import frame_pose_w, pack_spatial, spatial_workspace

__all__ = [
    "SpatialPlant",
    "SpatialModel",
    "SpatialPlants",
    "stack_plants",
    "bind_m",
    "bind",
    "model_at",
    "loop_model",
    "tip_size",
    "fd_m",
    "fd_energy_tip_m",
    "energy_m",
    "tip_m",
    "tip_dim",
    "gravity_m",
    "inverse_dynamics_m",
    "is_planar",
    "is_spatial",
    "shares_angles",
    "same_dynamics",
    "shares_angles_m",
    "same_dynamics_m",
    "tick_angles_m",
    "inverse_dynamics_angles_m",
    "aba_from_angles_m",
    "fd_of",
    "energy_of",
    "tip_of",
]

_OPTS = {"cache": True, "_nrt": False}  # the overloads' implementations: allocation-free, as their callers
_CT = int(ControlKind.CT)


class SpatialPlant(NamedTuple):
    """A spatial chain's compiled model as Python holds it (:func:`loop_model`): immutable, shared by runs.

    A loop binds it to a workspace of its own at its entry (:func:`bind_m`): the kernels take the bound
    :class:`SpatialModel`.
    """

    P: np.ndarray         #: (N + 1, 32) :func:`~peintre._kernels.spatial_kinematics.pack_spatial`
    friction: np.ndarray  #: (2, N) viscous (N m s/rad), Coulomb (N m)
    tip_parent: int       #: the tip frame's body (-1: the base)
    tip_X: np.ndarray     #: (4, 4) its placement in that body (the base's pose folded in for -1)


class SpatialModel(NamedTuple):
    """A :class:`SpatialPlant` bound to one run's workspace: what the spatial kernels below read and write."""

    P: np.ndarray
    friction: np.ndarray
    tip_parent: int
    tip_X: np.ndarray
    ws: tuple             #: the spatial kernels' workspace (``spatial_kinematics.spatial_workspace``)
    net: np.ndarray       #: (N,) scratch: the torque net of friction
    T: np.ndarray         #: (4, 4) scratch: the tip's pose


class SpatialPlants(NamedTuple):
    """The plants of a sweep's points, stacked (:func:`model_at` gives point b's :class:`SpatialPlant`)."""

    P: np.ndarray         #: (B, N + 1, 32)
    friction: np.ndarray  #: (B, 2, N)
    tip_parent: int
    tip_X: np.ndarray     #: (4, 4)


_CACHE = "_peintre_loop_model"


def loop_model(arm) -> SpatialPlant:  # noqa: ANN001
    """The :class:`SpatialPlant` of a :class:`~peintre.model_spatial.SpatialArm`, computed once and cached on the
    frozen instance.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre.model_spatial import SpatialArm
    >>> arm = SpatialArm.from_planar(PlanarArm.default())
    >>> loop_model(arm) is loop_model(arm), loop_model(arm).tip_parent
    (True, 3)
    """
    try:
        return arm.__dict__[_CACHE]
    except KeyError:
        parent, X = arm.frame(None)
        X = arm.base @ X if parent < 0 else X
        friction = np.ascontiguousarray(np.stack([arm.viscous, arm.coulomb]), dtype=float)
        friction.setflags(write=False)
        X = np.ascontiguousarray(X, dtype=float)
        X.setflags(write=False)
        plant = SpatialPlant(pack_spatial(arm), friction, int(parent), X)
        object.__setattr__(arm, _CACHE, plant)
        return plant


def stack_plants(plants: list[SpatialPlant]) -> SpatialPlants:
    """The :class:`SpatialPlants` of a sweep's points (one tip frame for all: the points differ in their bodies).

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre.model_spatial import SpatialArm
    >>> one = loop_model(SpatialArm.from_planar(PlanarArm.default()))
    >>> stack_plants([one, one]).P.shape
    (2, 5, 32)
    """
    return SpatialPlants(np.ascontiguousarray(np.stack([p.P for p in plants])),
                         np.ascontiguousarray(np.stack([p.friction for p in plants])), plants[0].tip_parent,
                         plants[0].tip_X)


def tip_size(M) -> int:  # noqa: ANN001
    """The tip's number of coordinates for a model given from Python: 3 for a spatial one, else 2.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre._kernels import packed
    >>> tip_size(packed(PlanarArm.default()))
    2
    """
    return 3 if isinstance(M, (SpatialPlant, SpatialModel)) else 2


def is_planar(M) -> bool:  # noqa: ANN001
    """The numba type ``M`` is a planar model (a packed array): what the overloads below read."""
    return isinstance(M, types.Array)


def is_spatial(M) -> bool:  # noqa: ANN001
    """The numba type ``M`` is a :class:`SpatialModel`."""
    return isinstance(M, types.BaseNamedTuple) and M.instance_class is SpatialModel


# ---------------------------------------------------------------------------------------------- spatial kind
@njit(**_OPTS)
def _net_torque(M, qd, tau):  # noqa: ANN001, ANN202
    """``M.net = tau - viscous qd - coulomb sign(qd)`` (``sign(0) = 0``, as the planar ``friction_of``)."""
    for i in range(qd.shape[0]):
        v = qd[i]
        s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        M.net[i] = tau[i] - M.friction[0, i] * v - M.friction[1, i] * s


@njit(**_OPTS)
def _spatial_fd(M, q, qd, tau, out):  # noqa: ANN001, ANN202
    _net_torque(M, qd, tau)
    spatial_aba_w(M.P, q, qd, M.net, M.ws, out)


@njit(**_OPTS)
def _spatial_tip(M, q, tip):  # noqa: ANN001, ANN202
    frame_pose_w(M.P, q, M.tip_parent, M.tip_X, M.ws, M.T)
    for a in range(3):
        tip[a] = M.T[a, 3]


@njit(**_OPTS)
def _spatial_fd_energy_tip(M, q, qd, tau, out, tip):  # noqa: ANN001, ANN202
    _spatial_fd(M, q, qd, tau, out)
    _spatial_tip(M, q, tip)
    return spatial_energy_w(M.P, q, qd, M.ws)


@njit(**_OPTS)
def _spatial_inverse_dynamics(M, q, qd, qdd, out):  # noqa: ANN001, ANN202
    spatial_rnea_w(M.P, q, qd, qdd, M.ws, out)
    for i in range(q.shape[0]):
        v = qd[i]
        s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        out[i] += M.friction[0, i] * v + M.friction[1, i] * s


# ---------------------------------------------------------------------------------------------- the names
def fd_m(M, q, qd, tau, fw, out):  # noqa: ANN001, ANN201
    """``out = qdd = M^-1 (tau - C qd - G - tau_f)`` (compiled code only; see the module doc)."""
    raise CompiledOnly("fd_m is called from compiled code; from Python call fd_of")


@overload(fd_m, jit_options=_OPTS)
def _fd_m(M, q, qd, tau, fw, out):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, qd, tau, fw, out: forward_dynamics_aba_k(M, q, qd, tau, fw, out)
    if is_spatial(M):
        return lambda M, q, qd, tau, fw, out: _spatial_fd(M, q, qd, tau, out)
    return None


def fd_energy_tip_m(M, q, qd, tau, fw, out, tip):  # noqa: ANN001, ANN201
    """``out = qdd``, returns ``(T, U)`` and writes the tip's position into ``tip`` (compiled code only)."""
    raise CompiledOnly("fd_energy_tip_m is called from compiled code")


@overload(fd_energy_tip_m, jit_options=_OPTS)
def _fd_energy_tip_m(M, q, qd, tau, fw, out, tip):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, qd, tau, fw, out, tip: forward_dynamics_energy_k(M, q, qd, tau, fw, out, tip)
    if is_spatial(M):
        return lambda M, q, qd, tau, fw, out, tip: _spatial_fd_energy_tip(M, q, qd, tau, out, tip)
    return None


def energy_m(M, q, qd):  # noqa: ANN001, ANN201
    """``(T, U)`` (J) (compiled code only; from Python: :func:`energy_of`)."""
    raise CompiledOnly("energy_m is called from compiled code; from Python call energy_of")


@overload(energy_m, jit_options=_OPTS)
def _energy_m(M, q, qd):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, qd: energy_k(M, q, qd)
    if is_spatial(M):
        return lambda M, q, qd: spatial_energy_w(M.P, q, qd, M.ws)
    return None


def tip_m(M, q, tip):  # noqa: ANN001, ANN201
    """The tip's position into ``tip`` (2 entries planar, 3 spatial) (compiled code only)."""
    raise CompiledOnly("tip_m is called from compiled code; from Python call tip_of")


@overload(tip_m, jit_options=_OPTS)
def _tip_m(M, q, tip):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, tip: fk_k(M, q, tip)
    if is_spatial(M):
        return lambda M, q, tip: _spatial_tip(M, q, tip)
    return None


def tip_dim(M):  # noqa: ANN001, ANN201
    """The number of coordinates of the tip's position: 2 (planar) or 3 (spatial)."""
    raise CompiledOnly("tip_dim is called from compiled code")


@overload(tip_dim, jit_options=_OPTS)
def _tip_dim(M):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M: 2
    if is_spatial(M):
        return lambda M: 3
    return None


def gravity_m(M, q, out):  # noqa: ANN001, ANN201
    """``out = G(q)`` (compiled code only)."""
    raise CompiledOnly("gravity_m is called from compiled code")


@overload(gravity_m, jit_options=_OPTS)
def _gravity_m(M, q, out):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, out: gravity_k(M, q, out)
    if is_spatial(M):
        return lambda M, q, out: spatial_gravity_w(M.P, q, M.ws, out)
    return None


def inverse_dynamics_m(M, q, qd, qdd, out):  # noqa: ANN001, ANN201
    """``out = M qdd + C qd + G + tau_f`` (compiled code only)."""
    raise CompiledOnly("inverse_dynamics_m is called from compiled code")


@overload(inverse_dynamics_m, jit_options=_OPTS)
def _inverse_dynamics_m(M, q, qd, qdd, out):  # noqa: ANN001, ANN202
    if is_planar(M):
        return lambda M, q, qd, qdd, out: inverse_dynamics_k(M, q, qd, qdd, out)
    if is_spatial(M):
        return lambda M, q, qd, qdd, out: _spatial_inverse_dynamics(M, q, qd, qdd, out)
    return None


@njit(**_OPTS)
def shares_angles(kind, P, Pm, noise):  # noqa: ANN001, ANN201
    """True when the built-in law and the plant can share the tick's angle pass (one cos/sin per link), planar.

    Computed torque only (its inverse dynamics runs at the tick's state, as the plant's first RK4 stage),
    without measurement noise (the law sees the plant's ``q``) and with a model whose joint offsets and
    axis signs (``P`` rows 8, 12: all the angles depend on) equal the plant's. The shared pass gives the
    same numbers bit for bit (tests/test_fused_tick.py).
    """
    if kind != _CT or noise.shape[0] > 0:
        return False
    for j in range(P.shape[1]):
        if Pm[8, j] != P[8, j] or Pm[12, j] != P[12, j]:
            return False
    return True


@njit(**_OPTS)
def same_dynamics(P, Pm):  # noqa: ANN001, ANN201
    """True when the planar model ``Pm`` has the plant's dynamics: every row of ``P`` the dynamics read (all but
    the torque limits, row 6, and the base position, row 11) equal."""
    for r in (0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 12):
        for j in range(P.shape[1]):
            if Pm[r, j] != P[r, j]:
                return False
    return True


def shares_angles_m(kind, P, Pm, noise):  # noqa: ANN001, ANN201
    """:func:`shares_angles` for a planar model; False for a spatial one (it has no fused tick)."""
    raise CompiledOnly("shares_angles_m is called from compiled code")


@overload(shares_angles_m, jit_options=_OPTS)
def _shares_angles_m(kind, P, Pm, noise):  # noqa: ANN001, ANN202
    if is_planar(P) and is_planar(Pm):
        return lambda kind, P, Pm, noise: shares_angles(kind, P, Pm, noise)
    if is_spatial(P) and is_spatial(Pm):
        return lambda kind, P, Pm, noise: False
    return None


def same_dynamics_m(P, Pm):  # noqa: ANN001, ANN201
    """:func:`same_dynamics` for a planar model; False for a spatial one (only the fused tick asks)."""
    raise CompiledOnly("same_dynamics_m is called from compiled code")


@overload(same_dynamics_m, jit_options=_OPTS)
def _same_dynamics_m(P, Pm):  # noqa: ANN001, ANN202
    if is_planar(P) and is_planar(Pm):
        return lambda P, Pm: same_dynamics(P, Pm)
    if is_spatial(P) and is_spatial(Pm):
        return lambda P, Pm: False
    return None


def bind_m(M):  # noqa: ANN001, ANN201
    """The model a loop runs: planar ``M`` itself; a :class:`SpatialPlant` bound to a new workspace (a
    :class:`SpatialModel`, one per run); a :class:`SpatialModel` itself."""
    raise CompiledOnly("bind_m is called from compiled code; from Python call bind")


@overload(bind_m, jit_options={"cache": True})
def _bind_m(M):  # noqa: ANN001, ANN202
    if is_planar(M) or is_spatial(M):
        return lambda M: M
    if isinstance(M, types.BaseNamedTuple) and M.instance_class is SpatialPlant:
        def impl(M):  # noqa: ANN001, ANN202
            n = M.P.shape[0] - 1
            return SpatialModel(M.P, M.friction, M.tip_parent, M.tip_X, spatial_workspace(n), np.zeros(n),
                                np.zeros((4, 4)))
        return impl
    return None


def model_at(Ps, b):  # noqa: ANN001, ANN201
    """Point ``b``'s plant among a sweep's stacked plants: ``Ps[b]`` (planar), a :class:`SpatialPlant` (spatial)."""
    raise CompiledOnly("model_at is called from compiled code")


@overload(model_at, jit_options={"cache": True})
def _model_at(Ps, b):  # noqa: ANN001, ANN202
    if isinstance(Ps, types.Array):
        return lambda Ps, b: Ps[b]
    if isinstance(Ps, types.BaseNamedTuple) and Ps.instance_class is SpatialPlants:
        return lambda Ps, b: SpatialPlant(Ps.P[b], Ps.friction[b], Ps.tip_parent, Ps.tip_X)
    return None


def tick_angles_m(P, q, qd, fw, tip):  # noqa: ANN001, ANN201
    """The fused tick's angle pass (planar: :func:`~peintre._kernels.articulated.tick_angles_k`)."""
    raise CompiledOnly("tick_angles_m is called from compiled code")


@overload(tick_angles_m, jit_options=_OPTS)
def _tick_angles_m(P, q, qd, fw, tip):  # noqa: ANN001, ANN202
    if is_planar(P):
        return lambda P, q, qd, fw, tip: tick_angles_k(P, q, qd, fw, tip)
    if is_spatial(P):
        def impl(P, q, qd, fw, tip):  # noqa: ANN001, ANN202, ARG001
            if q.shape[0] >= 0:  # always: the return below only types the call as tick_angles_k's (T, U, omega)
                raise UnknownKind("tick_angles_m: the fused computed-torque tick is planar; a spatial model "
                                  "has no compiled form of it (shares_angles_m is False for it)")
            return 0.0, 0.0, 0.0
        return impl
    return None


def inverse_dynamics_angles_m(Pm, fw, qd, v, out):  # noqa: ANN001, ANN201
    """The fused tick's inverse dynamics (planar: ``planar_dynamics.inverse_dynamics_angles_k``)."""
    raise CompiledOnly("inverse_dynamics_angles_m is called from compiled code")


@overload(inverse_dynamics_angles_m, jit_options=_OPTS)
def _inverse_dynamics_angles_m(Pm, fw, qd, v, out):  # noqa: ANN001, ANN202
    if is_planar(Pm):
        return lambda Pm, fw, qd, v, out: inverse_dynamics_angles_k(Pm, fw, qd, v, out)
    if is_spatial(Pm):
        def impl(Pm, fw, qd, v, out):  # noqa: ANN001, ANN202, ARG001
            raise UnknownKind("inverse_dynamics_angles_m: the fused computed-torque tick is planar; a spatial model "
                              "has no compiled form of it (shares_angles_m is False for it)")
        return impl
    return None


def aba_from_angles_m(P, qd, tau, fw, qdd, om):  # noqa: ANN001, ANN201
    """The fused tick's forward dynamics (planar: :func:`~peintre._kernels.articulated.aba_from_angles_k`)."""
    raise CompiledOnly("aba_from_angles_m is called from compiled code")


@overload(aba_from_angles_m, jit_options=_OPTS)
def _aba_from_angles_m(P, qd, tau, fw, qdd, om):  # noqa: ANN001, ANN202
    if is_planar(P):
        return lambda P, qd, tau, fw, qdd, om: aba_from_angles_k(P, qd, tau, fw, qdd, om)
    if is_spatial(P):
        def impl(P, qd, tau, fw, qdd, om):  # noqa: ANN001, ANN202, ARG001
            raise UnknownKind("aba_from_angles_m: the fused computed-torque tick is planar; a spatial model "
                              "has no compiled form of it (shares_angles_m is False for it)")
        return impl
    return None


# ------------------------------------------------------------------- the same names, callable from Python
@njit(cache=True)
def bind(M):  # noqa: ANN001, ANN201
    """:func:`bind_m`, callable from Python (the Python loop binds its plant and its controller's model)."""
    return bind_m(M)


@njit(cache=True)
def fd_of(M, q, qd, tau, fw, out):  # noqa: ANN001, ANN201
    """:func:`fd_m`, callable from Python (the Python loop's plant)."""
    fd_m(M, q, qd, tau, fw, out)


@njit(cache=True)
def energy_of(M, q, qd):  # noqa: ANN001, ANN201
    """:func:`energy_m`, callable from Python."""
    return energy_m(M, q, qd)


@njit(cache=True)
def tip_of(M, q, tip):  # noqa: ANN001, ANN201
    """:func:`tip_m`, callable from Python."""
    tip_m(M, q, tip)
