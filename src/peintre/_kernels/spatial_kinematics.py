"""Compiled kinematics of ONE state of a spatial serial chain (:class:`peintre.model_spatial.SpatialArm`).

Internal: no validation. Every quantity is in the world frame, and the spatial vectors (Featherstone's
Plücker coordinates) are taken at the world origin, angular part first: a motion ``(w, v_O)`` is the
angular velocity and the velocity of the body point at the world origin; a force ``(n_O, f)`` the moment
about the origin and the force. With everything in one frame, the recursions need no change of
coordinates between bodies, and a composite inertia is a plain sum (a local-frame form, as Pinocchio's, was
not written to compare).

The ``*_w`` kernels never allocate: their scratch is a workspace, :func:`spatial_workspace` ``(n)`` (or,
in ``_nrt=False`` code only, :func:`workspace_views` over a flat buffer of :func:`workspace_size` floats),
so they can be called from a function compiled with ``_nrt=False``. A workspace holds no state between
calls (every entry a kernel reads, it wrote first in the same call); one workspace serves any kernel of an
arm of ``n`` joints.

Packed parameters
-----------------
``P = pack_spatial(arm)``, float64 C-contiguous, shape ``(N + 1, ROW)``; row i (joint i)::

    0:9    rotation of joint i's placement in body i-1 (row-major; the base composed into row 0)
    9:12   its translation (m)
    12:15  the joint's angular axis (the unit axis if revolute, else 0), in its frame
    15:18  the joint's linear axis (the unit axis if prismatic, else 0), in its frame
    18     body mass (kg);  19:22  CoM in the body frame (m);  22:31  inertia about the CoM (row-major)
    31     armature (kg m^2)

row N: ``0:3`` gravity (m/s^2). A joint is a rotation by ``q`` about its angular axis followed by a
translation ``q`` times its linear axis: one of the two is zero, so no kind code is read.

Workspace
---------
A tuple ``(R, p, S, V, I, F, A, U, d, M6)``: body rotations ``R`` (N, 3, 3), origins ``p`` (N, 3), world
motion axes ``S`` (N, 6), body velocities ``V`` (N, 6), spatial inertias at the world origin in the compact
form ``I`` (N, 10) ``(m, m c, Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` (``c`` the world CoM, the rotational inertia
about the origin), and the dynamics' scratch ``F``, ``A``, ``U`` (N, 6), ``d`` (N, 2), ``M6`` (4, 6, 6).

Kernels::

    motion_w(P, q, qd, m, vel, R, p, S, V)  bodies 0..m-1: R, p, S, and V if ``vel``
    frame_pose_w(P, q, parent, X, ws, out)  out (4, 4): the pose of frame X fixed to body ``parent``
    frame_jacobian_w(P, q, parent, X, ws, out)
                                            out (6, N): d(origin)/dq then angular, world axes
    frame_jdot_qd_w(P, q, qd, parent, X, ws, out)
                                            out (6,): Jdot qd, the frame's classical acceleration at qdd = 0

and ``frame_pose_k(P, q, parent, X, out)`` (and ``_jacobian_k``, ``_jdot_qd_k``): the same with a fresh
workspace, for a caller that does not keep one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = [
    "ROW",
    "pack_spatial",
    "workspace_size",
    "workspace_views",
    "spatial_workspace",
    "motion_w",
    "frame_pose_w",
    "frame_jacobian_w",
    "frame_jdot_qd_w",
    "frame_pose_k",
    "frame_jacobian_k",
    "frame_jdot_qd_k",
]

ROW = 32
#: the kernels' options: no fastmath (bit-reproducible), numpy's error model (no division checks)
KOPTS = {"cache": True, "error_model": "numpy"}


def pack_spatial(arm) -> np.ndarray:  # noqa: ANN001
    """Pack a :class:`~peintre.model_spatial.SpatialArm` into ``P`` (see the module doc).

    Parameters
    ----------
    arm : SpatialArm

    Returns
    -------
    ndarray, shape (N + 1, 32)
        Read-only, float64, C-contiguous.

    Examples
    --------
    >>> from peintre import PlanarArm
    >>> from peintre.model_spatial import SpatialArm
    >>> P = pack_spatial(SpatialArm.from_planar(PlanarArm.default()))
    >>> P.shape, P[1, 9:12].tolist(), P[4, :3].tolist()
    ((5, 32), [0.8, 0.0, 0.0], [0.0, -9.81, 0.0])
    """
    n = arm.n
    P = np.zeros((n + 1, ROW))
    for i in range(n):
        T = arm.base @ arm.placements[0] if i == 0 else arm.placements[i]
        P[i, 0:9] = T[:3, :3].reshape(-1)
        P[i, 9:12] = T[:3, 3]
        col = 15 if arm.prismatic[i] else 12
        P[i, col:col + 3] = arm.axes[i]
        P[i, 18] = arm.masses[i]
        P[i, 19:22] = arm.coms[i]
        P[i, 22:31] = arm.inertias[i].reshape(-1)
        P[i, 31] = arm.armature[i]
    P[n, 0:3] = arm.gravity
    P.setflags(write=False)
    return P


@njit(cache=True)
def workspace_size(n):  # noqa: ANN001, ANN201
    """The number of float64 a workspace of ``n`` joints holds: ``54 n + 144``."""
    return 54 * n + 144


@intrinsic
def _view(typingctx, buf, offset, shape):  # noqa: ANN001, ANN202
    """``buf[offset:offset + prod(shape)].reshape(shape)`` (``buf`` 1-D float64 C, ``shape`` a tuple of ints)
    without reshape's checks: no bounds check, so the caller sizes ``buf``."""
    del typingctx
    ndim = len(shape)
    view = types.Array(types.float64, ndim, "C")

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        src = context.make_array(signature.args[0])(context, builder, args[0])
        out = context.make_array(view)(context, builder)
        dims = cgutils.unpack_tuple(builder, args[2], ndim)
        itemsize = context.get_constant(types.intp, 8)
        strides, step = [], itemsize
        for dim in reversed(dims):
            strides.insert(0, step)
            step = builder.mul(step, dim)
        context.populate_array(out, data=builder.gep(src.data, [args[1]]), shape=dims, strides=strides,
                               itemsize=itemsize, meminfo=src.meminfo)
        res = out._getvalue()
        if context.enable_nrt:  # a new reference to buf's memory
            context.nrt.incref(builder, view, res)
        return res

    return view(buf, offset, shape), codegen


@njit(cache=True, error_model="numpy", _nrt=False)
def workspace_views(buf, n):  # noqa: ANN001, ANN201
    """The workspace tuple (see the module doc) as views of ``buf`` (C, at least ``workspace_size(n)``
    floats: not checked), made without a copy, a check or an allocation (a few ns; ``reshape`` takes ~20 ns
per array).

    For ``_nrt=False`` callers ONLY (it is compiled so): its views hold no reference to ``buf`` (the caller
    keeps it alive), so a caller with numba's reference counting must not take them (they would be released
    once too often). Such a caller uses :func:`spatial_workspace`.
    """
    o = 0
    R = _view(buf, o, (n, 3, 3))
    o += 9 * n
    p = _view(buf, o, (n, 3))
    o += 3 * n
    S = _view(buf, o, (n, 6))
    V = _view(buf, o + 6 * n, (n, 6))
    o += 12 * n
    inertia = _view(buf, o, (n, 10))
    o += 10 * n
    F = _view(buf, o, (n, 6))
    A = _view(buf, o + 6 * n, (n, 6))
    U = _view(buf, o + 12 * n, (n, 6))
    o += 18 * n
    d = _view(buf, o, (n, 2))
    o += 2 * n
    M6 = _view(buf, o, (4, 6, 6))
    return (R, p, S, V, inertia, F, A, U, d, M6)


@njit(cache=True)
def spatial_workspace(n):  # noqa: ANN001, ANN201
    """A fresh workspace for an arm of ``n`` joints (a tuple of 10 float64 arrays; see the module doc).

    Parameters
    ----------
    n : int
        The number of joints.

    Returns
    -------
    tuple of ndarray
        ``(R, p, S, V, I, F, A, U, d, M6)``, zero-filled, each its own array (the shapes of
        :func:`workspace_views`).

    Examples
    --------
    >>> [a.shape for a in spatial_workspace(2)][:4]
    [(2, 3, 3), (2, 3), (2, 6), (2, 6)]
    """
    return (np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 10)),
            np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 2)), np.zeros((4, 6, 6)))


@njit(**KOPTS)
def cross3(ax, ay, az, bx, by, bz):  # noqa: ANN001, ANN201
    """``a x b`` of two 3-vectors given by their entries."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(inline="always", **KOPTS)
def _rotate(Pi, c, s, j0, j1, j2, j3, j4, j5, j6, j7, j8):  # noqa: ANN001, ANN202
    """``(Rj Rot(a, q), Rj a)`` (``c, s = cos q, sin q``): the body's rotation row-major and the world axis
    ``w`` of a revolute joint of unit axis ``a = Pi[12:15]``, in its joint frame ``Rj``; an axis along x, y or
    z turns two columns only."""
    kx, ky, kz = Pi[12], Pi[13], Pi[14]
    if kx == 0.0 and ky == 0.0 and (kz == 1.0 or kz == -1.0):
        s *= kz
        return (j0 * c + j1 * s, j1 * c - j0 * s, j2, j3 * c + j4 * s, j4 * c - j3 * s, j5,
                j6 * c + j7 * s, j7 * c - j6 * s, j8, j2 * kz, j5 * kz, j8 * kz)
    if ky == 0.0 and kz == 0.0 and (kx == 1.0 or kx == -1.0):
        s *= kx
        return (j0, j1 * c + j2 * s, j2 * c - j1 * s, j3, j4 * c + j5 * s, j5 * c - j4 * s,
                j6, j7 * c + j8 * s, j8 * c - j7 * s, j0 * kx, j3 * kx, j6 * kx)
    if kx == 0.0 and kz == 0.0 and (ky == 1.0 or ky == -1.0):
        s *= ky
        return (j0 * c - j2 * s, j1, j2 * c + j0 * s, j3 * c - j5 * s, j4, j5 * c + j3 * s,
                j6 * c - j8 * s, j7, j8 * c + j6 * s, j1 * ky, j4 * ky, j7 * ky)
    t = 1.0 - c  # Rodrigues
    k0, k1, k2 = c + t * kx * kx, t * kx * ky - s * kz, t * kx * kz + s * ky
    k3, k4, k5 = t * kx * ky + s * kz, c + t * ky * ky, t * ky * kz - s * kx
    k6, k7, k8 = t * kx * kz - s * ky, t * ky * kz + s * kx, c + t * kz * kz
    return (j0 * k0 + j1 * k3 + j2 * k6, j0 * k1 + j1 * k4 + j2 * k7, j0 * k2 + j1 * k5 + j2 * k8,
            j3 * k0 + j4 * k3 + j5 * k6, j3 * k1 + j4 * k4 + j5 * k7, j3 * k2 + j4 * k5 + j5 * k8,
            j6 * k0 + j7 * k3 + j8 * k6, j6 * k1 + j7 * k4 + j8 * k7, j6 * k2 + j7 * k5 + j8 * k8,
            j0 * kx + j1 * ky + j2 * kz, j3 * kx + j4 * ky + j5 * kz, j6 * kx + j7 * ky + j8 * kz)


@njit(**KOPTS)
def motion_w(P, q, qd, m, vel, R, p, S, V):  # noqa: ANN001, ANN201
    """Rotations ``R``, origins ``p``, world motion axes ``S`` and (if ``vel``) velocities ``V`` of bodies 0..m-1.

    Joint i's frame in the world is ``Rj = R_{i-1} Rplace_i`` at ``o = p_{i-1} + R_{i-1} pplace_i``. A
    revolute joint (angular axis ``a``): body i is ``R_i = Rj Rot(a, q_i)`` at ``p_i = o``, ``S_i = (w, p_i x
    w)``, ``w = Rj a``; a prismatic one (linear axis ``d``, ``a = 0``): ``R_i = Rj`` at ``p_i = o + l q_i``,
    ``S_i = (0, l)``, ``l = Rj d``. Then ``V_i = V_{i-1} + S_i qd_i``.
    """
    for i in range(m):  # the sines first, parked in R[i, 0, :2]: no call inside the chain (it would spill it)
        R[i, 0, 0], R[i, 0, 1] = math.cos(q[i]), math.sin(q[i])
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = py = pz = 0.0
    v0 = v1 = v2 = v3 = v4 = v5 = 0.0
    for i in range(m):
        Pi, qi = P[i], q[i]
        j0 = r0 * Pi[0] + r1 * Pi[3] + r2 * Pi[6]
        j1 = r0 * Pi[1] + r1 * Pi[4] + r2 * Pi[7]
        j2 = r0 * Pi[2] + r1 * Pi[5] + r2 * Pi[8]
        j3 = r3 * Pi[0] + r4 * Pi[3] + r5 * Pi[6]
        j4 = r3 * Pi[1] + r4 * Pi[4] + r5 * Pi[7]
        j5 = r3 * Pi[2] + r4 * Pi[5] + r5 * Pi[8]
        j6 = r6 * Pi[0] + r7 * Pi[3] + r8 * Pi[6]
        j7 = r6 * Pi[1] + r7 * Pi[4] + r8 * Pi[7]
        j8 = r6 * Pi[2] + r7 * Pi[5] + r8 * Pi[8]
        px += r0 * Pi[9] + r1 * Pi[10] + r2 * Pi[11]
        py += r3 * Pi[9] + r4 * Pi[10] + r5 * Pi[11]
        pz += r6 * Pi[9] + r7 * Pi[10] + r8 * Pi[11]
        Si = S[i]
        if Pi[12] == 0.0 and Pi[13] == 0.0 and Pi[14] == 0.0:  # prismatic
            lx = j0 * Pi[15] + j1 * Pi[16] + j2 * Pi[17]
            ly = j3 * Pi[15] + j4 * Pi[16] + j5 * Pi[17]
            lz = j6 * Pi[15] + j7 * Pi[16] + j8 * Pi[17]
            px, py, pz = px + lx * qi, py + ly * qi, pz + lz * qi
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = j0, j1, j2, j3, j4, j5, j6, j7, j8
            Si[0], Si[1], Si[2], Si[3], Si[4], Si[5] = 0.0, 0.0, 0.0, lx, ly, lz
        else:
            r0, r1, r2, r3, r4, r5, r6, r7, r8, wx, wy, wz = _rotate(Pi, R[i, 0, 0], R[i, 0, 1], j0, j1, j2, j3, j4,
                                                                     j5, j6, j7, j8)
            tx, ty, tz = cross3(px, py, pz, wx, wy, wz)
            Si[0], Si[1], Si[2], Si[3], Si[4], Si[5] = wx, wy, wz, tx, ty, tz
        Ri = R[i]
        Ri[0, 0], Ri[0, 1], Ri[0, 2] = r0, r1, r2
        Ri[1, 0], Ri[1, 1], Ri[1, 2] = r3, r4, r5
        Ri[2, 0], Ri[2, 1], Ri[2, 2] = r6, r7, r8
        p[i, 0], p[i, 1], p[i, 2] = px, py, pz
        if vel:
            u = qd[i]
            v0, v1, v2 = v0 + Si[0] * u, v1 + Si[1] * u, v2 + Si[2] * u
            v3, v4, v5 = v3 + Si[3] * u, v4 + Si[4] * u, v5 + Si[5] * u
            Vi = V[i]
            Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5] = v0, v1, v2, v3, v4, v5


@njit(inline="always", **KOPTS)
def _frame_world(R, p, parent, X, out):  # noqa: ANN001, ANN202
    """``out = T_parent @ X`` (4, 4), with the base's pose folded into body 0 (parent -1: X itself)."""
    if parent < 0:
        for a in range(4):
            for b in range(4):
                out[a, b] = X[a, b]
        return
    Rp = R[parent]
    for a in range(3):
        ra0, ra1, ra2 = Rp[a, 0], Rp[a, 1], Rp[a, 2]
        for b in range(4):
            out[a, b] = ra0 * X[0, b] + ra1 * X[1, b] + ra2 * X[2, b]
        out[a, 3] += p[parent, a]
    out[3, 0] = out[3, 1] = out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(inline="always", **KOPTS)
def _frame_origin(R, p, parent, X):  # noqa: ANN001, ANN202
    """The world position of the frame's origin (the translation of :func:`_frame_world`)."""
    if parent < 0:
        return X[0, 3], X[1, 3], X[2, 3]
    Rp = R[parent]
    x = Rp[0, 0] * X[0, 3] + Rp[0, 1] * X[1, 3] + Rp[0, 2] * X[2, 3] + p[parent, 0]
    y = Rp[1, 0] * X[0, 3] + Rp[1, 1] * X[1, 3] + Rp[1, 2] * X[2, 3] + p[parent, 1]
    z = Rp[2, 0] * X[0, 3] + Rp[2, 1] * X[1, 3] + Rp[2, 2] * X[2, 3] + p[parent, 2]
    return x, y, z


@njit(**KOPTS)
def frame_pose_w(P, q, parent, X, ws, out):  # noqa: ANN001, ANN201
    """``out`` (4, 4): the world pose of the frame placed by ``X`` in body ``parent`` (``-1``: the base, X in
    the world). Only the bodies up to ``parent`` are placed."""
    R, p, S, V = ws[0], ws[1], ws[2], ws[3]
    motion_w(P, q, q, parent + 1, False, R, p, S, V)
    _frame_world(R, p, parent, X, out)


@njit(**KOPTS)
def frame_jacobian_w(P, q, parent, X, ws, out):  # noqa: ANN001, ANN201
    """``out`` (6, N): the velocity of the frame's origin ``x`` (rows 0..2) and its angular velocity, world
    axes; column j ``<= parent``: ``(S_j lin + w_j x x, w_j)``, the others zero."""
    R, p, S, V = ws[0], ws[1], ws[2], ws[3]
    motion_w(P, q, q, parent + 1, False, R, p, S, V)
    x, y, z = _frame_origin(R, p, parent, X)
    for j in range(q.shape[0]):
        if j > parent:
            for a in range(6):
                out[a, j] = 0.0
            continue
        Sj = S[j]
        tx, ty, tz = cross3(Sj[0], Sj[1], Sj[2], x, y, z)  # v_point = v_O + w x point
        out[0, j], out[1, j], out[2, j] = Sj[3] + tx, Sj[4] + ty, Sj[5] + tz
        out[3, j], out[4, j], out[5, j] = Sj[0], Sj[1], Sj[2]


@njit(**KOPTS)
def frame_jdot_qd_w(P, q, qd, parent, X, ws, out):  # noqa: ANN001, ANN201
    """``out`` (6,): ``Jdot qd``, the classical acceleration of the frame's origin and its angular one at
    qdd = 0: the body's spatial acceleration ``sum_j (V_j x S_j) qd_j`` made classical at the point."""
    R, p, S, V = ws[0], ws[1], ws[2], ws[3]
    motion_w(P, q, qd, parent + 1, True, R, p, S, V)
    for a in range(6):
        out[a] = 0.0
    if parent < 0:
        return
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0
    for j in range(parent + 1):  # (V_j x S_j) qd_j = V_{j-1} x S_j qd_j: (w x s, u x s + w x t)
        Vj, Sj, u = V[j], S[j], qd[j]
        c0, c1, c2 = cross3(Vj[0], Vj[1], Vj[2], Sj[0], Sj[1], Sj[2])
        e0, e1, e2 = cross3(Vj[3], Vj[4], Vj[5], Sj[0], Sj[1], Sj[2])
        f0, f1, f2 = cross3(Vj[0], Vj[1], Vj[2], Sj[3], Sj[4], Sj[5])
        a0 += c0 * u
        a1 += c1 * u
        a2 += c2 * u
        a3 += (e0 + f0) * u
        a4 += (e1 + f1) * u
        a5 += (e2 + f2) * u
    x, y, z = _frame_origin(R, p, parent, X)
    v = V[parent]
    tx, ty, tz = cross3(a0, a1, a2, x, y, z)
    wx, wy, wz = cross3(v[0], v[1], v[2], x, y, z)
    ux, uy, uz = cross3(v[0], v[1], v[2], v[3] + wx, v[4] + wy, v[5] + wz)
    out[0], out[1], out[2] = a3 + tx + ux, a4 + ty + uy, a5 + tz + uz
    out[3], out[4], out[5] = a0, a1, a2


# -- the allocating forms (a fresh workspace per call), for callers outside a compiled loop -------------
@njit(cache=True)
def frame_pose_k(P, q, parent, X, out):  # noqa: ANN001, ANN201
    """:func:`frame_pose_w` with a fresh workspace."""
    frame_pose_w(P, q, parent, X, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def frame_jacobian_k(P, q, parent, X, out):  # noqa: ANN001, ANN201
    """:func:`frame_jacobian_w` with a fresh workspace."""
    frame_jacobian_w(P, q, parent, X, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def frame_jdot_qd_k(P, q, qd, parent, X, out):  # noqa: ANN001, ANN201
    """:func:`frame_jdot_qd_w` with a fresh workspace."""
    frame_jdot_qd_w(P, q, qd, parent, X, spatial_workspace(q.shape[0]), out)
