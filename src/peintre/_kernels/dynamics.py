"""Compiled dynamics kernels of the planar chain (one state, allocation-free, O(N) or O(N^2)).

See :mod:`peintre._kernels` for the packed-parameter layout ``P`` and the conventions. Notation:
``u_i = (cos theta_i, sin theta_i)``, ``z x u_i = (-sin theta_i, cos theta_i)``, ``p_i`` the origin of
joint i, ``pc_i = p_i + com_i u_i`` the CoM of link i, ``omega_i = qd_1 + ... + qd_i``.

Scratch: no kernel allocates. The kernels that need per-link values in a second pass either keep
them in the not-yet-written part of their own ``out`` (``mass_k``, ``coriolis_k``: ``cos theta_m`` in
``out[0, m]``, ``sin theta_m`` in ``out[m, m]``, link 0 in registers) or recompute ``cos``/``sin`` of the
absolute angles stored in ``out`` (the O(N) recursive Newton-Euler pass), which costs less than a
heap allocation (~8 ns per link against ~30 ns).

``forward_dynamics_k`` here forms M (composite rigid bodies) and solves by Cholesky, O(N^3); the O(N)
articulated-body version, faster at every N, is :mod:`peintre._kernels.articulated`.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "mass_k",
    "coriolis_k",
    "gravity_k",
    "bias_k",
    "friction_k",
    "forward_dynamics_k",
    "inverse_dynamics_k",
    "energy_k",
    "mass_upper_k",
    "rnea_k",
    "cholesky_solve_k",
]


@njit(cache=True, fastmath=False, _nrt=False)
def mass_upper_k(P, q, M):
    """Upper triangle (``j <= k``) of ``M(q)`` into ``M[:N, :N]`` (composite rigid bodies, O(N^2)).

    ``M`` may have more than N columns (the ``work`` array of the forward dynamics). The strict lower
    triangle is left unspecified.

    With, for the composite of links ``k..N`` about the joint ``p_k``, its inertia ``Ic_k`` and first
    moment ``h_k = sum_{i >= k} m_i (pc_i - p_k)``: ``M_jk = Ic_k + (p_k - p_j) . h_k`` for ``j <= k``.
    """
    n = q.shape[0]
    th = q[0]
    c0 = math.cos(th)
    s0 = math.sin(th)
    for m in range(1, n):
        th += q[m]
        M[0, m] = math.cos(th)
        M[m, m] = math.sin(th)
    s_mass = 0.0  # mass of links k+1..N
    hx = 0.0  # first moment of links > k, about p_{k+1}, then about p_k
    hy = 0.0
    ic = 0.0  # inertia of links > k about p_{k+1}, then about p_k
    for k in range(n - 1, -1, -1):
        if k == 0:
            c = c0
            s = s0
        else:
            c = M[0, k]
            s = M[k, k]
        lk = P[0, k]
        mk = P[1, k]
        ck = P[2, k]
        rx = lk * c
        ry = lk * s
        ic += 2.0 * (rx * hx + ry * hy) + s_mass * lk * lk
        hx += s_mass * rx
        hy += s_mass * ry
        ic += P[3, k] + mk * ck * ck
        hx += mk * ck * c
        hy += mk * ck * s
        s_mass += mk
        M[k, k] = ic
        dx = 0.0
        dy = 0.0
        for j in range(k - 1, 0, -1):
            lj = P[0, j]
            dx += lj * M[0, j]
            dy += lj * M[j, j]
            M[j, k] = ic + dx * hx + dy * hy
        if k > 0:
            l0 = P[0, 0]
            dx += l0 * c0
            dy += l0 * s0
            M[0, k] = ic + dx * hx + dy * hy


@njit(cache=True, fastmath=False, _nrt=False)
def mass_k(P, q, out):
    """Joint-space inertia matrix ``M(q)`` into ``out`` (N, N), symmetric."""
    mass_upper_k(P, q, out)
    n = q.shape[0]
    for k in range(1, n):
        for j in range(k):
            out[k, j] = out[j, k]


@njit(cache=True, fastmath=False, _nrt=False)
def coriolis_k(P, q, qd, out):
    """Coriolis matrix ``C(q, qd)`` (Christoffel form) into ``out`` (N, N), O(N^2).

    ``C = sum_i m_i Jc_i^T Jcdot_i``, i.e. ``C_ij = sum_{l >= max(i, j)} m_l (pc_l - p_i).(vc_l - v_j)``
    (the rotational part vanishes in the plane). With, for the composite ``L..N``, ``X_L = sum m (pc - p_L)
    .(vc - v_L)``, ``V_L = sum m (vc - v_L)`` and ``h_L = sum m (pc - p_L)``: ``C_LL = X_L``,
    ``C_iL = X_L + (p_L - p_i).V_L`` and ``C_Li = X_L + h_L.(v_L - v_i)`` for ``i < L``.
    """
    n = q.shape[0]
    th = q[0]
    c0 = math.cos(th)
    s0 = math.sin(th)
    om = qd[0]
    for m in range(1, n):
        th += q[m]
        om += qd[m]
        out[0, m] = math.cos(th)
        out[m, m] = math.sin(th)
    s_mass = 0.0
    hx = 0.0
    hy = 0.0
    vx = 0.0
    vy = 0.0
    x = 0.0
    for L in range(n - 1, -1, -1):
        if L == 0:
            c = c0
            s = s0
        else:
            c = out[0, L]
            s = out[L, L]
        lL = P[0, L]
        mL = P[1, L]
        cL = P[2, L]
        rx = lL * c
        ry = lL * s
        rvx = -lL * om * s
        rvy = lL * om * c
        x += rx * vx + ry * vy + hx * rvx + hy * rvy
        vx += s_mass * rvx
        vy += s_mass * rvy
        hx += s_mass * rx
        hy += s_mass * ry
        w = mL * cL
        vx -= w * om * s
        vy += w * om * c
        hx += w * c
        hy += w * s
        s_mass += mL
        out[L, L] = x
        dpx = 0.0
        dpy = 0.0
        dvx = 0.0
        dvy = 0.0
        omj = om
        for j in range(L - 1, -1, -1):
            omj -= qd[j + 1]
            if j == 0:
                cj = c0
                sj = s0
            else:
                cj = out[0, j]
                sj = out[j, j]
            lj = P[0, j]
            dpx += lj * cj
            dpy += lj * sj
            dvx -= lj * omj * sj
            dvy += lj * omj * cj
            out[j, L] = x + dpx * vx + dpy * vy
            out[L, j] = x + hx * dvx + hy * dvy
        om -= qd[L]


@njit(cache=True, fastmath=False, _nrt=False)
def gravity_k(P, q, out):
    """Gravity torque ``G(q) = dU/dq`` into ``out`` (N,): ``G_k = -h_k x g`` (2-D cross product)."""
    n = q.shape[0]
    gx = P[7, 0]
    gy = P[7, 1]
    th = 0.0
    for i in range(n):
        th += q[i]
        out[i] = th
    s_mass = 0.0
    hx = 0.0
    hy = 0.0
    for k in range(n - 1, -1, -1):
        c = math.cos(out[k])
        s = math.sin(out[k])
        lk = P[0, k]
        w = P[1, k] * P[2, k]
        hx += s_mass * lk * c + w * c
        hy += s_mass * lk * s + w * s
        s_mass += P[1, k]
        out[k] = hy * gx - hx * gy


@njit(cache=True, fastmath=False, _nrt=False)
def rnea_k(P, q, qd, qdd, with_qdd, out):
    """Recursive Newton-Euler: ``M qdd + C qd + G`` (or ``C qd + G`` if not ``with_qdd``) into ``out``.

    No friction. Gravity enters as an upward base acceleration ``-g``. The backward pass recomputes the
    joint accelerations by undoing the forward recursion ``a_{i+1} = a_i + l_i e_i`` (so it needs no
    storage), with ``e_i = alpha_i z x u_i - omega_i^2 u_i``.
    """
    n = q.shape[0]
    ax = -P[7, 0]
    ay = -P[7, 1]
    th = 0.0
    om = 0.0
    al = 0.0
    for i in range(n):
        th += q[i]
        om += qd[i]
        if with_qdd:
            al += qdd[i]
        c = math.cos(th)
        s = math.sin(th)
        o2 = om * om
        li = P[0, i]
        ax += li * (-al * s - o2 * c)
        ay += li * (al * c - o2 * s)
        out[i] = th
    fx = 0.0
    fy = 0.0
    nz = 0.0
    for i in range(n - 1, -1, -1):
        c = math.cos(out[i])
        s = math.sin(out[i])
        o2 = om * om
        ex = -al * s - o2 * c
        ey = al * c - o2 * s
        li = P[0, i]
        ci = P[2, i]
        mi = P[1, i]
        ax -= li * ex
        ay -= li * ey
        gx = mi * (ax + ci * ex)
        gy = mi * (ay + ci * ey)
        nz += li * (c * fy - s * fx) + ci * (c * gy - s * gx) + P[3, i] * al
        fx += gx
        fy += gy
        out[i] = nz
        om -= qd[i]
        if with_qdd:
            al -= qdd[i]


@njit(cache=True, fastmath=False, _nrt=False)
def bias_k(P, q, qd, out):
    """Bias torque ``C(q, qd) qd + G(q)`` into ``out`` (N,) (Newton-Euler with ``qdd = 0``, no friction)."""
    rnea_k(P, q, qd, qd, False, out)


@njit(cache=True, fastmath=False, _nrt=False)
def friction_k(P, qd, out):
    """Friction torque ``viscous qd + coulomb sign(qd)`` into ``out`` (N,) (``sign(0) = 0``)."""
    n = qd.shape[0]
    for i in range(n):
        v = qd[i]
        f = P[4, i] * v
        if v > 0.0:
            f += P[5, i]
        elif v < 0.0:
            f -= P[5, i]
        out[i] = f


@njit(cache=True, fastmath=False, _nrt=False)
def inverse_dynamics_k(P, q, qd, qdd, out):
    """Joint torque ``M qdd + C qd + G + tau_f`` into ``out`` (N,) (Newton-Euler, O(N))."""
    rnea_k(P, q, qd, qdd, True, out)
    n = q.shape[0]
    for i in range(n):
        v = qd[i]
        f = P[4, i] * v
        if v > 0.0:
            f += P[5, i]
        elif v < 0.0:
            f -= P[5, i]
        out[i] += f


@njit(cache=True, fastmath=False, _nrt=False)
def cholesky_solve_k(A, n, out):
    """Solve ``A[:n, :n] x = A[:n, n]`` in place (upper Cholesky ``A = R^T R``), ``x`` into ``out``.

    Reads only the upper triangle of ``A[:n, :n]``; overwrites it with ``R`` and ``A[:, n]`` with the
    intermediate solution. Returns False (and fills ``out`` with NaN) if ``A`` is not positive definite.
    """
    for k in range(n):
        d = A[k, k]
        for r in range(k):
            d -= A[r, k] * A[r, k]
        if not d > 0.0:
            for i in range(n):
                out[i] = math.nan
            return False
        rkk = math.sqrt(d)
        A[k, k] = rkk
        inv = 1.0 / rkk
        for j in range(k + 1, n):
            v = A[k, j]
            for r in range(k):
                v -= A[r, k] * A[r, j]
            A[k, j] = v * inv
        # forward substitution R^T y = b, row k (uses R[:k+1, k], final now)
        y = A[k, n]
        for r in range(k):
            y -= A[r, k] * A[r, n]
        A[k, n] = y * inv
    for k in range(n - 1, -1, -1):
        x = A[k, n]
        for j in range(k + 1, n):
            x -= A[k, j] * out[j]
        out[k] = x / A[k, k]
    return True


@njit(cache=True, fastmath=False, _nrt=False)
def forward_dynamics_k(P, q, qd, tau, work, out):
    """Joint acceleration ``qdd = M^-1 (tau - C qd - G - tau_f)`` into ``out`` (N,).

    ``work`` is an (N, N + 1) scratch array: ``M`` in its first N columns, the right-hand side in the
    last; solved by an in-place Cholesky factorisation (never an explicit inverse). NaN if ``M`` is not
    positive definite (cannot happen for a valid arm).

    One fused pass pair: the forward pass computes the angles (one ``cos``/``sin`` per link) and the
    velocity-product accelerations; the backward pass runs the Newton-Euler force recursion (``C qd +
    G``) and the composite-rigid-body recursion (``M``) together.
    """
    n = q.shape[0]
    ax = -P[7, 0]
    ay = -P[7, 1]
    th = q[0]
    om = qd[0]
    c0 = math.cos(th)
    s0 = math.sin(th)
    l0 = P[0, 0]
    ax -= l0 * om * om * c0
    ay -= l0 * om * om * s0
    for m in range(1, n):
        th += q[m]
        om += qd[m]
        c = math.cos(th)
        s = math.sin(th)
        work[0, m] = c
        work[m, m] = s
        w = P[0, m] * om * om
        ax -= w * c
        ay -= w * s
    fx = 0.0  # Newton-Euler: force of link k on link k+1
    fy = 0.0
    nz = 0.0
    s_mass = 0.0  # composite k+1..N: mass, first moment, inertia (about p_{k+1}, then p_k)
    hx = 0.0
    hy = 0.0
    ic = 0.0
    for k in range(n - 1, -1, -1):
        if k == 0:
            c = c0
            s = s0
        else:
            c = work[0, k]
            s = work[k, k]
        lk = P[0, k]
        mk = P[1, k]
        ck = P[2, k]
        # Newton-Euler (qdd = 0): undo a_{k+1} = a_k - l_k omega_k^2 u_k
        o2 = om * om
        ax += lk * o2 * c
        ay += lk * o2 * s
        gx = mk * (ax - ck * o2 * c)
        gy = mk * (ay - ck * o2 * s)
        nz += lk * (c * fy - s * fx) + ck * (c * gy - s * gx)
        fx += gx
        fy += gy
        v = qd[k]
        f = P[4, k] * v
        if v > 0.0:
            f += P[5, k]
        elif v < 0.0:
            f -= P[5, k]
        work[k, n] = tau[k] - nz - f
        om -= v
        # composite rigid body: column k of M (upper part). The recursion of mass_upper_k, repeated on purpose
        # (reported by `duplicates`): fused with the Newton-Euler pass it reuses each link's cos/sin.
        rx = lk * c
        ry = lk * s
        ic += 2.0 * (rx * hx + ry * hy) + s_mass * lk * lk
        hx += s_mass * rx
        hy += s_mass * ry
        ic += P[3, k] + mk * ck * ck
        hx += mk * ck * c
        hy += mk * ck * s
        s_mass += mk
        work[k, k] = ic
        dx = 0.0
        dy = 0.0
        for j in range(k - 1, 0, -1):
            lj = P[0, j]
            dx += lj * work[0, j]
            dy += lj * work[j, j]
            work[j, k] = ic + dx * hx + dy * hy
        if k > 0:
            dx += l0 * c0
            dy += l0 * s0
            work[0, k] = ic + dx * hx + dy * hy
    cholesky_solve_k(work, n, out)


@njit(cache=True, fastmath=False, _nrt=False)
def energy_k(P, q, qd):
    """``(T, U)``: kinetic ``sum 1/2 m |vc|^2 + 1/2 I omega^2`` and potential ``-sum m g . pc`` (J)."""
    n = q.shape[0]
    gx = P[7, 0]
    gy = P[7, 1]
    th = 0.0
    om = 0.0
    px = 0.0
    py = 0.0
    vx = 0.0
    vy = 0.0
    kin = 0.0
    pot = 0.0
    for i in range(n):
        th += q[i]
        om += qd[i]
        c = math.cos(th)
        s = math.sin(th)
        ci = P[2, i]
        mi = P[1, i]
        pcx = px + ci * c
        pcy = py + ci * s
        vcx = vx - ci * om * s
        vcy = vy + ci * om * c
        kin += 0.5 * (mi * (vcx * vcx + vcy * vcy) + P[3, i] * om * om)
        pot -= mi * (gx * pcx + gy * pcy)
        li = P[0, i]
        px += li * c
        py += li * s
        vx -= li * om * s
        vy += li * om * c
    return kin, pot
