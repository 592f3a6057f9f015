"""Compiled dynamics of ONE state of a spatial serial chain, equation ``M qdd + C qd + G = tau`` (rigid terms).

Internal: no validation; the packed ``P``, the world-origin spatial vectors and the workspace ``ws`` of
:mod:`peintre._kernels.spatial_kinematics`. ``I_i`` is body i's spatial inertia at the world origin, kept
compact (``m``, ``h = m c``, the rotational inertia about the origin ``Io``: ``I (w, v) = (Io w + h x v,
m v - h x w)``), ``S_i`` its joint's motion axis, ``V_i`` its spatial velocity; ``v x`` and ``v x*`` are the
motion and force cross products. Friction is not here (as in Pinocchio's ``rnea``): the public functions
add it. The armature ``A_i`` is on the diagonal of ``M`` and in the inverse and forward dynamics
(``A_i qdd_i``), as in Pinocchio and MuJoCo.

The ``*_w`` kernels take a workspace and never allocate (callable from ``_nrt=False`` code); the ``*_k``
names are the same kernels with a fresh workspace. Kernels (N joints)::

    spatial_rnea_w(P, q, qd, qdd, ws, out)  out (N,)   M qdd + C qd + G, recursive Newton-Euler, O(N)
    spatial_gravity_w(P, q, ws, out)        out (N,)   G(q)
    spatial_bias_w(P, q, qd, ws, out)       out (N,)   C qd + G
    spatial_mass_w(P, q, ws, out)           out (N, N) M(q), composite rigid bodies, armature on the diagonal
    spatial_coriolis_w(P, q, qd, ws, out)   out (N, N) C(q, qd), Pinocchio's computeCoriolisMatrix convention
    spatial_aba_w(P, q, qd, tau, ws, out)   out (N,)   qdd, articulated bodies, O(N)
    spatial_energy_w(P, q, qd, ws)          -> (T, U): kinetic and potential energy (J)
"""

from __future__ import annotations

from numba import njit

from .spatial_kinematics import KOPTS, cross3, motion_w, spatial_workspace

__all__ = [
    "spatial_rnea_w",
    "spatial_gravity_w",
    "spatial_bias_w",
    "spatial_mass_w",
    "spatial_coriolis_w",
    "spatial_aba_w",
    "spatial_energy_w",
    "spatial_rnea_k",
    "spatial_gravity_k",
    "spatial_bias_k",
    "spatial_mass_k",
    "spatial_coriolis_k",
    "spatial_aba_k",
    "spatial_energy_k",
]


# -- small spatial algebra on entries ------------------------------------------------------------------
@njit(**KOPTS)
def _mcross(w0, w1, w2, u0, u1, u2, a0, a1, a2, b0, b1, b2):  # noqa: ANN001, ANN202
    """``(w, u) x (a, b) = (w x a, u x a + w x b)`` for motion vectors."""
    c0, c1, c2 = cross3(w0, w1, w2, a0, a1, a2)
    e0, e1, e2 = cross3(u0, u1, u2, a0, a1, a2)
    f0, f1, f2 = cross3(w0, w1, w2, b0, b1, b2)
    return c0, c1, c2, e0 + f0, e1 + f1, e2 + f2


@njit(**KOPTS)
def _fcross(w0, w1, w2, u0, u1, u2, n0, n1, n2, f0, f1, f2):  # noqa: ANN001, ANN202
    """``(w, u) x* (n, f) = (w x n + u x f, w x f)`` for a motion and a force."""
    c0, c1, c2 = cross3(w0, w1, w2, n0, n1, n2)
    e0, e1, e2 = cross3(u0, u1, u2, f0, f1, f2)
    g0, g1, g2 = cross3(w0, w1, w2, f0, f1, f2)
    return c0 + e0, c1 + e1, c2 + e2, g0, g1, g2


@njit(**KOPTS)
def _imul10(m, hx, hy, hz, xx, yy, zz, xy, xz, yz, w0, w1, w2, v0, v1, v2):  # noqa: ANN001, ANN202
    """``I (w, v) = (Io w + h x v, m v - h x w)`` for the compact inertia given by its 10 entries."""
    return (xx * w0 + xy * w1 + xz * w2 + (hy * v2 - hz * v1),
            xy * w0 + yy * w1 + yz * w2 + (hz * v0 - hx * v2),
            xz * w0 + yz * w1 + zz * w2 + (hx * v1 - hy * v0),
            m * v0 - (hy * w2 - hz * w1),
            m * v1 - (hz * w0 - hx * w2),
            m * v2 - (hx * w1 - hy * w0))


@njit(**KOPTS)
def _imul(I, w0, w1, w2, v0, v1, v2):  # noqa: ANN001, ANN202
    """``I (w, v)`` for a compact inertia ``I`` (10,)."""
    return _imul10(I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8], I[9], w0, w1, w2, v0, v1, v2)


@njit(inline="always", **KOPTS)
def _inertias(P, R, p, m, out):  # noqa: ANN001, ANN202
    """Bodies 0..m-1's compact spatial inertias at the world origin: ``Io = R Ib R^T + m (|c|^2 1 - c c^T)``."""
    for i in range(m):
        Pi, Ri, mass = P[i], R[i], P[i, 18]
        cx = p[i, 0] + Ri[0, 0] * Pi[19] + Ri[0, 1] * Pi[20] + Ri[0, 2] * Pi[21]
        cy = p[i, 1] + Ri[1, 0] * Pi[19] + Ri[1, 1] * Pi[20] + Ri[1, 2] * Pi[21]
        cz = p[i, 2] + Ri[2, 0] * Pi[19] + Ri[2, 1] * Pi[20] + Ri[2, 2] * Pi[21]
        t = out[i]  # its entries 4..9 hold T = R Ib row by row first, then Io
        xx = xy = xz = yy = yz = zz = 0.0
        for a in range(3):  # Ic = (R Ib) R^T, the upper triangle (Ib symmetric)
            ta0 = Ri[a, 0] * Pi[22] + Ri[a, 1] * Pi[25] + Ri[a, 2] * Pi[28]
            ta1 = Ri[a, 0] * Pi[23] + Ri[a, 1] * Pi[26] + Ri[a, 2] * Pi[29]
            ta2 = Ri[a, 0] * Pi[24] + Ri[a, 1] * Pi[27] + Ri[a, 2] * Pi[30]
            if a == 0:
                xx = ta0 * Ri[0, 0] + ta1 * Ri[0, 1] + ta2 * Ri[0, 2]
                xy = ta0 * Ri[1, 0] + ta1 * Ri[1, 1] + ta2 * Ri[1, 2]
                xz = ta0 * Ri[2, 0] + ta1 * Ri[2, 1] + ta2 * Ri[2, 2]
            elif a == 1:
                yy = ta0 * Ri[1, 0] + ta1 * Ri[1, 1] + ta2 * Ri[1, 2]
                yz = ta0 * Ri[2, 0] + ta1 * Ri[2, 1] + ta2 * Ri[2, 2]
            else:
                zz = ta0 * Ri[2, 0] + ta1 * Ri[2, 1] + ta2 * Ri[2, 2]
        t[0], t[1], t[2], t[3] = mass, mass * cx, mass * cy, mass * cz
        t[4] = xx + mass * (cy * cy + cz * cz)
        t[5] = yy + mass * (cx * cx + cz * cz)
        t[6] = zz + mass * (cx * cx + cy * cy)
        t[7], t[8], t[9] = xy - mass * cx * cy, xz - mass * cx * cz, yz - mass * cy * cz


@njit(**KOPTS)
def _dot6(S, x0, x1, x2, x3, x4, x5):  # noqa: ANN001, ANN202
    return S[0] * x0 + S[1] * x1 + S[2] * x2 + S[3] * x3 + S[4] * x4 + S[5] * x5


@njit(**KOPTS)
def _full(I, out):  # noqa: ANN001, ANN202
    """``out`` (6, 6): the compact inertia ``I`` written out, ``[[Io, [h]x], [[h]x^T, m 1]]``."""
    m, hx, hy, hz = I[0], I[1], I[2], I[3]
    out[0, 0], out[0, 1], out[0, 2] = I[4], I[7], I[8]
    out[1, 0], out[1, 1], out[1, 2] = I[7], I[5], I[9]
    out[2, 0], out[2, 1], out[2, 2] = I[8], I[9], I[6]
    out[0, 3], out[0, 4], out[0, 5] = 0.0, -hz, hy
    out[1, 3], out[1, 4], out[1, 5] = hz, 0.0, -hx
    out[2, 3], out[2, 4], out[2, 5] = -hy, hx, 0.0
    for a in range(3):
        for b in range(3):
            out[3 + a, b] = out[b, 3 + a]
            out[3 + a, 3 + b] = m if a == b else 0.0


# -- Newton-Euler --------------------------------------------------------------------------------------
@njit(**KOPTS)
def _rnea(P, q, qd, qdd, ws, out, vel, acc):  # noqa: ANN001, ANN202
    """``out = M qdd + C qd + G`` with ``qd = 0`` unless ``vel`` and ``qdd = 0`` unless ``acc`` (not read then)."""
    R, p, S, V, inertia, F = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
    n = q.shape[0]
    motion_w(P, q, qd, n, vel, R, p, S, V)
    _inertias(P, R, p, n, inertia)
    a0, a1, a2, a3, a4, a5 = 0.0, 0.0, 0.0, -P[n, 0], -P[n, 1], -P[n, 2]  # the base's (0, -g)
    for i in range(n):
        Si, Vi, Ii, Fi = S[i], V[i], inertia[i], F[i]
        if acc:
            u = qdd[i]
            a0, a1, a2, a3, a4, a5 = a0 + Si[0] * u, a1 + Si[1] * u, a2 + Si[2] * u, \
                a3 + Si[3] * u, a4 + Si[4] * u, a5 + Si[5] * u
        if vel:
            u = qd[i]
            c0, c1, c2, c3, c4, c5 = _mcross(Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5],
                                             Si[0], Si[1], Si[2], Si[3], Si[4], Si[5])
            a0, a1, a2, a3, a4, a5 = a0 + c0 * u, a1 + c1 * u, a2 + c2 * u, a3 + c3 * u, a4 + c4 * u, a5 + c5 * u
        f0, f1, f2, f3, f4, f5 = _imul(Ii, a0, a1, a2, a3, a4, a5)
        if vel:
            h0, h1, h2, h3, h4, h5 = _imul(Ii, Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5])
            g0, g1, g2, g3, g4, g5 = _fcross(Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5], h0, h1, h2, h3, h4, h5)
            f0, f1, f2, f3, f4, f5 = f0 + g0, f1 + g1, f2 + g2, f3 + g3, f4 + g4, f5 + g5
        Fi[0], Fi[1], Fi[2], Fi[3], Fi[4], Fi[5] = f0, f1, f2, f3, f4, f5
    f0 = f1 = f2 = f3 = f4 = f5 = 0.0
    for i in range(n - 1, -1, -1):
        Fi = F[i]
        f0, f1, f2, f3, f4, f5 = f0 + Fi[0], f1 + Fi[1], f2 + Fi[2], f3 + Fi[3], f4 + Fi[4], f5 + Fi[5]
        out[i] = _dot6(S[i], f0, f1, f2, f3, f4, f5)
        if acc:
            out[i] += P[i, 31] * qdd[i]


@njit(**KOPTS)
def spatial_rnea_w(P, q, qd, qdd, ws, out):  # noqa: ANN001, ANN201
    """``out = M qdd + C qd + G``: ``a_i = a_{i-1} + S_i qdd_i + (V_i x S_i) qd_i`` from ``a_0 = (0, -g)``,
    ``F_i = sum_{k >= i} I_k a_k + V_k x* I_k V_k``, ``tau_i = S_i . F_i + A_i qdd_i``."""
    _rnea(P, q, qd, qdd, ws, out, True, True)


@njit(**KOPTS)
def spatial_gravity_w(P, q, ws, out):  # noqa: ANN001, ANN201
    """``out = G(q)``, the Newton-Euler torques at rest."""
    _rnea(P, q, q, q, ws, out, False, False)


@njit(**KOPTS)
def spatial_bias_w(P, q, qd, ws, out):  # noqa: ANN001, ANN201
    """``out = C(q, qd) qd + G(q)``, the Newton-Euler torques at ``qdd = 0``."""
    _rnea(P, q, qd, q, ws, out, True, False)


# -- composite rigid bodies ----------------------------------------------------------------------------
@njit(**KOPTS)
def spatial_mass_w(P, q, ws, out):  # noqa: ANN001, ANN201
    """``out = M(q)``: ``M_jk = S_j . Ic_k S_k`` (``j <= k``), ``Ic_k = sum_{i >= k} I_i``; ``A_k`` added to M_kk."""
    R, p, S, V, inertia = ws[0], ws[1], ws[2], ws[3], ws[4]
    n = q.shape[0]
    motion_w(P, q, q, n, False, R, p, S, V)
    _inertias(P, R, p, n, inertia)
    m = hx = hy = hz = xx = yy = zz = xy = xz = yz = 0.0  # the composite, compact
    for k in range(n - 1, -1, -1):
        Ik, Sk = inertia[k], S[k]
        m, hx, hy, hz, xx = m + Ik[0], hx + Ik[1], hy + Ik[2], hz + Ik[3], xx + Ik[4]
        yy, zz, xy, xz, yz = yy + Ik[5], zz + Ik[6], xy + Ik[7], xz + Ik[8], yz + Ik[9]
        f0, f1, f2, f3, f4, f5 = _imul10(m, hx, hy, hz, xx, yy, zz, xy, xz, yz, Sk[0], Sk[1], Sk[2], Sk[3], Sk[4],
                                         Sk[5])
        for j in range(k + 1):
            out[j, k] = _dot6(S[j], f0, f1, f2, f3, f4, f5)
            out[k, j] = out[j, k]
        out[k, k] += P[k, 31]


# -- Coriolis matrix -----------------------------------------------------------------------------------
@njit(**KOPTS)
def _coriolis_tensor(I, v, B):  # noqa: ANN001, ANN202
    """``B = 1/2 (v x* I + (I v) xbar - I (v x))`` (6, 6) for a full inertia ``I``, with ``(f xbar) m = m x* f``
    (Echeandia and Wensing, 2021)."""
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    i0, i1, i2, i3, i4, i5 = _mv(I, w0, w1, w2, u0, u1, u2)
    for k in range(6):
        e0, e1, e2, e3, e4, e5 = (1.0 if k == 0 else 0.0), (1.0 if k == 1 else 0.0), (1.0 if k == 2 else 0.0), \
            (1.0 if k == 3 else 0.0), (1.0 if k == 4 else 0.0), (1.0 if k == 5 else 0.0)
        c = _fcross(w0, w1, w2, u0, u1, u2, I[0, k], I[1, k], I[2, k], I[3, k], I[4, k], I[5, k])
        h = _fcross(e0, e1, e2, e3, e4, e5, i0, i1, i2, i3, i4, i5)
        t0, t1, t2, t3, t4, t5 = _mcross(w0, w1, w2, u0, u1, u2, e0, e1, e2, e3, e4, e5)
        it = _mv(I, t0, t1, t2, t3, t4, t5)
        for a in range(6):
            B[a, k] = 0.5 * (c[a] + h[a] - it[a])


@njit(inline="always", **KOPTS)
def _mv(M, x0, x1, x2, x3, x4, x5):  # noqa: ANN001, ANN202
    """``M x`` for a (6, 6) ``M``."""
    return (_dot6(M[0], x0, x1, x2, x3, x4, x5), _dot6(M[1], x0, x1, x2, x3, x4, x5),
            _dot6(M[2], x0, x1, x2, x3, x4, x5), _dot6(M[3], x0, x1, x2, x3, x4, x5),
            _dot6(M[4], x0, x1, x2, x3, x4, x5), _dot6(M[5], x0, x1, x2, x3, x4, x5))


@njit(**KOPTS)
def spatial_coriolis_w(P, q, qd, ws, out):  # noqa: ANN001, ANN201
    """``out = C(q, qd) = sum_i J_i^T (I_i Jdot_i + B_i J_i)``, so that ``C qd + G`` is the bias and ``Mdot = C + C^T``.

    ``J_i`` stacks the motion axes of the joints below body i, ``Jdot_i`` their derivatives ``V_j x S_j``;
    with composites ``Ic_m = sum_{i >= m} I_i`` and ``Bc_m = sum_{i >= m} B_i``,
    ``C_jk = S_j . (Ic_m Sdot_k + Bc_m S_k)``, ``m = max(j, k)``.
    """
    R, p, S, V, inertia, Sd, M6 = ws[0], ws[1], ws[2], ws[3], ws[4], ws[6], ws[9]
    n = q.shape[0]
    motion_w(P, q, qd, n, True, R, p, S, V)
    _inertias(P, R, p, n, inertia)
    for k in range(n):
        Vk, Sk = V[k], S[k]
        Sd[k, 0], Sd[k, 1], Sd[k, 2], Sd[k, 3], Sd[k, 4], Sd[k, 5] = _mcross(
            Vk[0], Vk[1], Vk[2], Vk[3], Vk[4], Vk[5], Sk[0], Sk[1], Sk[2], Sk[3], Sk[4], Sk[5])
    Ic, Bc, B, Im = M6[0], M6[1], M6[2], M6[3]
    for a in range(6):
        for b in range(6):
            Ic[a, b] = Bc[a, b] = 0.0
    for m in range(n - 1, -1, -1):
        _full(inertia[m], Im)
        _coriolis_tensor(Im, V[m], B)
        for a in range(6):
            for b in range(6):
                Ic[a, b] += Im[a, b]
                Bc[a, b] += B[a, b]
        Sm, Sdm = S[m], Sd[m]
        fm = Im[0]  # Ic Sdot_m + Bc S_m: column m, rows j <= m (Im is free now: its rows are scratch)
        gm = Im[1]  # Ic S_m: row m, columns k < m: S_m . (Ic Sdot_k + Bc S_k)
        hm = Im[2]  # Bc^T S_m
        for a in range(6):
            fm[a] = _dot6(Ic[a], Sdm[0], Sdm[1], Sdm[2], Sdm[3], Sdm[4], Sdm[5]) \
                + _dot6(Bc[a], Sm[0], Sm[1], Sm[2], Sm[3], Sm[4], Sm[5])
            gm[a] = _dot6(Ic[a], Sm[0], Sm[1], Sm[2], Sm[3], Sm[4], Sm[5])
            hm[a] = Bc[0, a] * Sm[0] + Bc[1, a] * Sm[1] + Bc[2, a] * Sm[2] + Bc[3, a] * Sm[3] \
                + Bc[4, a] * Sm[4] + Bc[5, a] * Sm[5]
        for j in range(m + 1):
            out[j, m] = _dot6(S[j], fm[0], fm[1], fm[2], fm[3], fm[4], fm[5])
        for k in range(m):
            out[m, k] = _dot6(Sd[k], gm[0], gm[1], gm[2], gm[3], gm[4], gm[5]) \
                + _dot6(S[k], hm[0], hm[1], hm[2], hm[3], hm[4], hm[5])


# -- articulated bodies --------------------------------------------------------------------------------
@njit(**KOPTS)
def _add_compact(X, I):  # noqa: ANN001, ANN202
    """``X += I`` for a (6, 6) ``X`` and a compact inertia ``I``."""
    m, hx, hy, hz = I[0], I[1], I[2], I[3]
    X[0, 0] += I[4]
    X[1, 1] += I[5]
    X[2, 2] += I[6]
    X[0, 1] += I[7]
    X[1, 0] += I[7]
    X[0, 2] += I[8]
    X[2, 0] += I[8]
    X[1, 2] += I[9]
    X[2, 1] += I[9]
    X[0, 4] -= hz
    X[4, 0] -= hz
    X[0, 5] += hy
    X[5, 0] += hy
    X[1, 3] += hz
    X[3, 1] += hz
    X[1, 5] -= hx
    X[5, 1] -= hx
    X[2, 3] -= hy
    X[3, 2] -= hy
    X[2, 4] += hx
    X[4, 2] += hx
    X[3, 3] += m
    X[4, 4] += m
    X[5, 5] += m


@njit(**KOPTS)
def _aba_backward(P, qd, tau, ws, n):  # noqa: ANN001, ANN202
    """The backward pass: ``U_i = IA_i S_i``, ``D_i = S_i . U_i + A_i``, ``u_i = tau_i - S_i . pA_i`` into
    ``U``, ``d`` and ``c_i = (V_i x S_i) qd_i`` into ``A``; the articulated inertia ``IA`` runs in ``M6[0]``."""
    S, V, inertia, U, c, d, X = ws[2], ws[3], ws[4], ws[7], ws[6], ws[8], ws[9][0]
    for a in range(6):
        for b in range(6):
            X[a, b] = 0.0
    p0 = p1 = p2 = p3 = p4 = p5 = 0.0  # the child's bias force, carried to the parent
    for i in range(n - 1, -1, -1):
        Si, Vi, Ii, Ui, ci = S[i], V[i], inertia[i], U[i], c[i]
        _add_compact(X, Ii)  # IA_i = I_i + the child's articulated inertia
        h0, h1, h2, h3, h4, h5 = _imul(Ii, Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5])
        g0, g1, g2, g3, g4, g5 = _fcross(Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5], h0, h1, h2, h3, h4, h5)
        p0, p1, p2, p3, p4, p5 = p0 + g0, p1 + g1, p2 + g2, p3 + g3, p4 + g4, p5 + g5  # pA_i
        w = qd[i]
        m0, m1, m2, m3, m4, m5 = _mcross(Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5],
                                         Si[0], Si[1], Si[2], Si[3], Si[4], Si[5])
        ci[0], ci[1], ci[2], ci[3], ci[4], ci[5] = m0 * w, m1 * w, m2 * w, m3 * w, m4 * w, m5 * w
        Ui[0], Ui[1], Ui[2], Ui[3], Ui[4], Ui[5] = _mv(X, Si[0], Si[1], Si[2], Si[3], Si[4], Si[5])
        D = _dot6(Si, Ui[0], Ui[1], Ui[2], Ui[3], Ui[4], Ui[5]) + P[i, 31]
        u = tau[i] - _dot6(Si, p0, p1, p2, p3, p4, p5)
        d[i, 0], d[i, 1] = D, u
        if i == 0:
            break
        for a in range(6):  # Ia = IA_i - U U^T / D, symmetric
            ua = Ui[a] / D
            for b in range(a, 6):
                X[a, b] -= ua * Ui[b]
                X[b, a] = X[a, b]
        e0, e1, e2, e3, e4, e5 = _mv(X, ci[0], ci[1], ci[2], ci[3], ci[4], ci[5])
        r = u / D
        p0, p1, p2 = p0 + e0 + Ui[0] * r, p1 + e1 + Ui[1] * r, p2 + e2 + Ui[2] * r
        p3, p4, p5 = p3 + e3 + Ui[3] * r, p4 + e4 + Ui[4] * r, p5 + e5 + Ui[5] * r


@njit(**KOPTS)
def spatial_aba_w(P, q, qd, tau, ws, out):  # noqa: ANN001, ANN201
    """``out = qdd = M^-1 (tau - C qd - G)`` by Featherstone's articulated-body algorithm, in world coordinates.

    Backward: ``U_i = IA_i S_i``, ``D_i = S_i . U_i + A_i``, ``u_i = tau_i - S_i . pA_i``; the parent gains
    ``Ia = IA_i - U_i U_i^T / D_i`` and ``pA_i + Ia c_i + U_i u_i / D_i`` (``c_i = (V_i x S_i) qd_i``). Forward:
    ``qdd_i = (u_i - U_i . (a_{i-1} + c_i)) / D_i`` from ``a_0 = (0, -g)``.
    """
    R, p, S, V, inertia, c, U, d = ws[0], ws[1], ws[2], ws[3], ws[4], ws[6], ws[7], ws[8]
    n = q.shape[0]
    motion_w(P, q, qd, n, True, R, p, S, V)
    _inertias(P, R, p, n, inertia)
    _aba_backward(P, qd, tau, ws, n)
    a0, a1, a2, a3, a4, a5 = 0.0, 0.0, 0.0, -P[n, 0], -P[n, 1], -P[n, 2]
    for i in range(n):
        ci, Si = c[i], S[i]
        a0, a1, a2, a3, a4, a5 = a0 + ci[0], a1 + ci[1], a2 + ci[2], a3 + ci[3], a4 + ci[4], a5 + ci[5]
        x = (d[i, 1] - _dot6(U[i], a0, a1, a2, a3, a4, a5)) / d[i, 0]
        out[i] = x
        a0, a1, a2, a3, a4, a5 = a0 + Si[0] * x, a1 + Si[1] * x, a2 + Si[2] * x, \
            a3 + Si[3] * x, a4 + Si[4] * x, a5 + Si[5] * x


# -- energy --------------------------------------------------------------------------------------------
@njit(**KOPTS)
def spatial_energy_w(P, q, qd, ws):  # noqa: ANN001, ANN201
    """``(T, U)``: ``T = sum_i 1/2 V_i . I_i V_i + 1/2 A_i qd_i^2``, ``U = -sum_i m_i g . c_i`` (J)."""
    R, p, S, V, inertia = ws[0], ws[1], ws[2], ws[3], ws[4]
    n = q.shape[0]
    motion_w(P, q, qd, n, True, R, p, S, V)
    _inertias(P, R, p, n, inertia)
    kin = pot = 0.0
    gx, gy, gz = P[n, 0], P[n, 1], P[n, 2]
    for i in range(n):
        Vi, Ii = V[i], inertia[i]
        h = _imul(Ii, Vi[0], Vi[1], Vi[2], Vi[3], Vi[4], Vi[5])
        kin += 0.5 * (_dot6(Vi, h[0], h[1], h[2], h[3], h[4], h[5]) + P[i, 31] * qd[i] * qd[i])
        pot -= gx * Ii[1] + gy * Ii[2] + gz * Ii[3]  # m g . c, with h = m c
    return kin, pot


# -- the allocating forms (a fresh workspace per call) ---------------------------------------------------
@njit(cache=True)
def spatial_rnea_k(P, q, qd, qdd, out):  # noqa: ANN001, ANN201
    """:func:`spatial_rnea_w` with a fresh workspace."""
    spatial_rnea_w(P, q, qd, qdd, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_gravity_k(P, q, out):  # noqa: ANN001, ANN201
    """:func:`spatial_gravity_w` with a fresh workspace."""
    spatial_gravity_w(P, q, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_bias_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """:func:`spatial_bias_w` with a fresh workspace."""
    spatial_bias_w(P, q, qd, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_mass_k(P, q, out):  # noqa: ANN001, ANN201
    """:func:`spatial_mass_w` with a fresh workspace."""
    spatial_mass_w(P, q, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_coriolis_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """:func:`spatial_coriolis_w` with a fresh workspace."""
    spatial_coriolis_w(P, q, qd, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_aba_k(P, q, qd, tau, out):  # noqa: ANN001, ANN201
    """:func:`spatial_aba_w` with a fresh workspace."""
    spatial_aba_w(P, q, qd, tau, spatial_workspace(q.shape[0]), out)


@njit(cache=True)
def spatial_energy_k(P, q, qd, out):  # noqa: ANN001, ANN201
    """``out (2,) = (T, U)``: :func:`spatial_energy_w` with a fresh workspace."""
    out[0], out[1] = spatial_energy_w(P, q, qd, spatial_workspace(q.shape[0]))
