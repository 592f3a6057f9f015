"""Compiled dynamics kernels of the planar chain (one state, allocation-free, O(N) or O(N^2)).

See :mod:`peintre._kernels` for the packed-parameter layout ``P`` and the conventions. Notation:
``u_i = (cos theta_i, sin theta_i)``, ``z x u_i = (-sin theta_i, cos theta_i)``, ``p_i`` the origin of
joint i, ``pc_i = p_i + com_i u_i + across_i z x u_i`` the CoM of link i (``com_i = P[2, i]``,
``across_i = P[9, i]``), ``omega_i = qd_1 + ... + qd_i``. The rotor inertia ``P[10, i]`` adds
``I_r,i qdd_i`` to joint i's torque only (``M_ii += I_r,i``): a reflected motor inertia without
gyroscopic coupling, as MuJoCo's ``armature`` and Pinocchio's ``model.armature``.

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
    "inverse_dynamics_angles_k",
    "friction_of",
    "energy_k",
    "mass_upper_k",
    "rnea_k",
    "cholesky_solve_k",
]


@njit(cache=True, fastmath=False, _nrt=False)
def _angles_into(P, q, qd, out):
    """The angle pass of the O(N^2) kernels: ``cos, sin theta_m`` into ``out[0, m], out[m, m]`` for ``m >= 1``
    (the part of their ``out`` written last); returns ``(cos theta_0, sin theta_0, omega_N)``."""
    n = q.shape[0]
    th = P[12, 0] * q[0] + P[8, 0]
    c0 = math.cos(th)
    s0 = math.sin(th)
    om = P[12, 0] * qd[0]
    for m in range(1, n):
        th += P[12, m] * q[m] + P[8, m]
        om += P[12, m] * qd[m]
        out[0, m] = math.cos(th)
        out[m, m] = math.sin(th)
    return c0, s0, om


@njit(cache=True, fastmath=False, _nrt=False)
def mass_upper_k(P, q, M):
    """Upper triangle (``j <= k``) of ``M(q)`` into ``M[:N, :N]`` (composite rigid bodies, O(N^2)).

    ``M`` may have more than N columns (the ``work`` array of the forward dynamics). The strict lower
    triangle is left unspecified.

    With, for the composite of links ``k..N`` about the joint ``p_k``, its inertia ``Ic_k`` and first
    moment ``h_k = sum_{i >= k} m_i (pc_i - p_k)``: ``M_jk = Ic_k + (p_k - p_j) . h_k`` for ``j <= k``.
    """
    n = q.shape[0]
    c0, s0, _ = _angles_into(P, q, q, M)  # no speeds here: omega (from q) unused
    s_mass = 0.0  # mass of links k+1..N
    hx = 0.0  # first moment of links > k, about p_{k+1}, then about p_k
    hy = 0.0
    ic = 0.0  # inertia of links > k about p_{k+1}, then about p_k
    # the composite-rigid-body recursion, repeated in forward_dynamics_k on purpose (fused there with the
    # Newton-Euler pass: one cos/sin per link); tests/test_kernels.py checks both against M qdd + C qd + G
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
        dk = P[9, k]
        ic += P[3, k] + mk * ck * ck + mk * dk * dk
        hx += mk * ck * c - mk * dk * s
        hy += mk * ck * s + mk * dk * c
        s_mass += mk
        M[k, k] = ic + P[10, k]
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
    if P[13, 0] != 0.0:  # to the joints' own coordinates: M_jk s_j s_k
        for k in range(n):
            for j in range(k):
                M[j, k] *= P[12, j] * P[12, k]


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
    c0, s0, om = _angles_into(P, q, qd, out)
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
        wd = mL * P[9, L]
        vx -= w * om * s + wd * om * c
        vy += w * om * c - wd * om * s
        hx += w * c - wd * s
        hy += w * s + wd * c
        s_mass += mL
        out[L, L] = x
        dpx = 0.0
        dpy = 0.0
        dvx = 0.0
        dvy = 0.0
        omj = om
        for j in range(L - 1, -1, -1):
            omj -= P[12, j + 1] * qd[j + 1]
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
        om -= P[12, L] * qd[L]
    if P[13, 0] != 0.0:  # to the joints' own coordinates: C_ij s_i s_j
        for i in range(n):
            for j in range(n):
                if i != j:
                    out[i, j] *= P[12, i] * P[12, j]


@njit(cache=True, fastmath=False, _nrt=False)
def gravity_k(P, q, out):
    """Gravity torque ``G(q) = dU/dq`` into ``out`` (N,): ``G_k = -h_k x g`` (2-D cross product)."""
    n = q.shape[0]
    gx = P[7, 0]
    gy = P[7, 1]
    th = 0.0
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        out[i] = th
    s_mass = 0.0
    hx = 0.0
    hy = 0.0
    for k in range(n - 1, -1, -1):
        c = math.cos(out[k])
        s = math.sin(out[k])
        lk = P[0, k]
        w = P[1, k] * P[2, k]
        wd = P[1, k] * P[9, k]
        hx += s_mass * lk * c + w * c - wd * s
        hy += s_mass * lk * s + w * s + wd * c
        s_mass += P[1, k]
        out[k] = P[12, k] * (hy * gx - hx * gy)


@njit(cache=True, fastmath=False, _nrt=False)
def rnea_k(P, q, qd, qdd, with_qdd, out):
    """Recursive Newton-Euler: ``M qdd + C qd + G`` (or ``C qd + G`` if not ``with_qdd``) into ``out``.

    No friction. Gravity enters as an upward base acceleration ``-g``. The backward pass recomputes the
    joint accelerations by undoing the forward recursion ``a_{i+1} = a_i + l_i e_i`` (so it needs no
    storage), with ``e_i = alpha_i z x u_i - omega_i^2 u_i``.

    Repeated on purpose in :func:`inverse_dynamics_angles_k` (which reads the tick's cos/sin instead of
    computing them twice); tests/test_fused_tick.py checks both bit for bit.
    """
    n = q.shape[0]
    ax = -P[7, 0]
    ay = -P[7, 1]
    th = 0.0
    om = 0.0
    al = 0.0
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        om += P[12, i] * qd[i]
        if with_qdd:
            al += P[12, i] * qdd[i]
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
        di = P[9, i]
        mi = P[1, i]
        ax -= li * ex
        ay -= li * ey
        # the CoM accelerates by a_i + ci e_i + di (alpha z x n_i - omega^2 n_i), n_i = z x u_i
        gx = mi * (ax + ci * ex + di * (-al * c + o2 * s))
        gy = mi * (ay + ci * ey + di * (-al * s - o2 * c))
        nz += li * (c * fy - s * fx) + ci * (c * gy - s * gx) + di * (-s * gy - c * gx) + P[3, i] * al
        fx += gx
        fy += gy
        if with_qdd:
            out[i] = P[12, i] * nz + P[10, i] * qdd[i]
        else:
            out[i] = P[12, i] * nz
        om -= P[12, i] * qd[i]
        if with_qdd:
            al -= P[12, i] * qdd[i]


@njit(cache=True, fastmath=False, _nrt=False)
def bias_k(P, q, qd, out):
    """Bias torque ``C(q, qd) qd + G(q)`` into ``out`` (N,) (Newton-Euler with ``qdd = 0``, no friction)."""
    rnea_k(P, q, qd, qd, False, out)


@njit(inline="always", fastmath=False, _nrt=False)
def friction_of(P, i, v):
    """Friction torque of joint i at the speed ``v``: ``viscous_i v + coulomb_i sign(v)`` (``sign(0) = 0``).

    Inlined into its callers by numba (``inline="always"``): called per link in the forward and inverse
    dynamics, a compiled call measured ~25 % of the articulated-body solve.
    """
    f = P[4, i] * v
    if v > 0.0:
        f += P[5, i]
    elif v < 0.0:
        f -= P[5, i]
    return f


@njit(cache=True, fastmath=False, _nrt=False)
def friction_k(P, qd, out):
    """Friction torque ``viscous qd + coulomb sign(qd)`` into ``out`` (N,) (``sign(0) = 0``)."""
    for i in range(qd.shape[0]):
        out[i] = friction_of(P, i, qd[i])


@njit(cache=True, fastmath=False, _nrt=False)
def inverse_dynamics_k(P, q, qd, qdd, out):
    """Joint torque ``M qdd + C qd + G + tau_f`` into ``out`` (N,) (Newton-Euler, O(N))."""
    rnea_k(P, q, qd, qdd, True, out)
    for i in range(q.shape[0]):
        out[i] += friction_of(P, i, qd[i])


@njit(cache=True, fastmath=False, _nrt=False)
def inverse_dynamics_angles_k(P, work, qd, qdd, out):
    """:func:`inverse_dynamics_k` at the ``q`` whose ``cos, sin theta_i`` are in ``work[i, 0], work[i, 1]``
    (as :func:`~peintre._kernels.articulated.tick_angles_k` leaves them): the same torque, bit for bit, with
    no ``cos``/``sin`` (``P`` may be another model of the arm with the same offsets and axis signs, rows 8, 12).

    The recursion of :func:`rnea_k`, repeated on purpose (reported by ``duplicates``): reading the tick's
    angles, a computed-torque law and the plant share one cos/sin per link (rnea_k takes two);
    tests/test_aba.py checks both bit for bit.
    """
    n = qd.shape[0]
    ax = -P[7, 0]
    ay = -P[7, 1]
    om = 0.0
    al = 0.0
    for i in range(n):
        om += P[12, i] * qd[i]
        al += P[12, i] * qdd[i]
        c = work[i, 0]
        s = work[i, 1]
        o2 = om * om
        li = P[0, i]
        ax += li * (-al * s - o2 * c)
        ay += li * (al * c - o2 * s)
    fx = 0.0
    fy = 0.0
    nz = 0.0
    for i in range(n - 1, -1, -1):
        c = work[i, 0]
        s = work[i, 1]
        o2 = om * om
        ex = -al * s - o2 * c
        ey = al * c - o2 * s
        li = P[0, i]
        ci = P[2, i]
        di = P[9, i]
        mi = P[1, i]
        ax -= li * ex
        ay -= li * ey
        gx = mi * (ax + ci * ex + di * (-al * c + o2 * s))
        gy = mi * (ay + ci * ey + di * (-al * s - o2 * c))
        nz += li * (c * fy - s * fx) + ci * (c * gy - s * gx) + di * (-s * gy - c * gx) + P[3, i] * al
        fx += gx
        fy += gy
        out[i] = P[12, i] * nz + P[10, i] * qdd[i] + friction_of(P, i, qd[i])
        om -= P[12, i] * qd[i]
        al -= P[12, i] * qdd[i]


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
    th = P[12, 0] * q[0] + P[8, 0]
    om = P[12, 0] * qd[0]
    c0 = math.cos(th)
    s0 = math.sin(th)
    l0 = P[0, 0]
    ax -= l0 * om * om * c0
    ay -= l0 * om * om * s0
    for m in range(1, n):
        th += P[12, m] * q[m] + P[8, m]
        om += P[12, m] * qd[m]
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
        dk = P[9, k]
        gx = mk * (ax - ck * o2 * c + dk * o2 * s)
        gy = mk * (ay - ck * o2 * s - dk * o2 * c)
        nz += lk * (c * fy - s * fx) + ck * (c * gy - s * gx) + dk * (-s * gy - c * gx)
        fx += gx
        fy += gy
        v = qd[k]
        f = friction_of(P, k, v)
        sk = P[12, k]
        work[k, n] = sk * tau[k] - nz - sk * f  # in the chain's coordinates s q
        om -= sk * v
        # composite rigid body: column k of M (upper part). The recursion of mass_upper_k, repeated on purpose
        # (reported by `duplicates`): fused with the Newton-Euler pass it reuses each link's cos/sin
        # (tests/test_kernels.py checks both against M qdd + C qd + G).
        rx = lk * c
        ry = lk * s
        ic += 2.0 * (rx * hx + ry * hy) + s_mass * lk * lk
        hx += s_mass * rx
        hy += s_mass * ry
        ic += P[3, k] + mk * ck * ck + mk * dk * dk
        hx += mk * ck * c - mk * dk * s
        hy += mk * ck * s + mk * dk * c
        s_mass += mk
        work[k, k] = ic + P[10, k]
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
    if P[13, 0] != 0.0:
        for i in range(n):
            out[i] *= P[12, i]


@njit(cache=True, fastmath=False, _nrt=False)
def energy_k(P, q, qd):
    """``(T, U)``: kinetic ``sum 1/2 m |vc|^2 + 1/2 I omega^2 + 1/2 I_r qd^2``, potential ``-sum m g . pc`` (J).

    Repeated on purpose in :func:`~peintre._kernels.articulated.tick_angles_k` (fused there with the
    plant's angle pass and the tip); tests/test_aba.py and tests/test_fused_tick.py check it bit for bit.
    """
    n = q.shape[0]
    gx = P[7, 0]
    gy = P[7, 1]
    th = 0.0
    om = 0.0
    px = P[11, 0]
    py = P[11, 1]
    vx = 0.0
    vy = 0.0
    kin = 0.0
    pot = 0.0
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        om += P[12, i] * qd[i]
        c = math.cos(th)
        s = math.sin(th)
        ci = P[2, i]
        di = P[9, i]
        mi = P[1, i]
        pcx = px + ci * c - di * s
        pcy = py + ci * s + di * c
        vcx = vx - ci * om * s - di * om * c
        vcy = vy + ci * om * c - di * om * s
        kin += 0.5 * (mi * (vcx * vcx + vcy * vcy) + P[3, i] * om * om + P[10, i] * qd[i] * qd[i])
        pot -= mi * (gx * pcx + gy * pcy)
        li = P[0, i]
        px += li * c
        py += li * s
        vx -= li * om * s
        vy += li * om * c
    return kin, pot
