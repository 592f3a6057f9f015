"""Articulated-body forward dynamics of the planar revolute chain (compiled, allocation-free, O(N)).

See :mod:`peintre._kernels` for the packed-parameter layout ``P``. Faster than the Cholesky
:func:`~peintre._kernels.planar_dynamics.forward_dynamics_k` at every N (N = 1: ~18 against ~31 ns; N = 4: ~85
against ~140 ns; N = 32: ~0.8 against ~4 us), equal to it to round-off (~1e-13 relative); the simulation
loops use it.

Planar spatial algebra at the joint points, world-aligned axes: a motion ``(alpha, a_x, a_y)`` is the
angular acceleration and the classical linear acceleration of the point ``p_i``; a force ``(n, f_x,
f_y)`` the moment about ``p_i`` and the force. Between ``p_i`` and ``p_{i+1} = p_i + r_i`` only a
translation acts: ``A_{i+1} = X_i A_i + kappa_i + S qdd_{i+1}`` with ``X_i = [[1, 0, 0], [-r_y, 1, 0],
[r_x, 0, 1]]``, ``kappa_i = (0, -omega_i^2 r_i)``, ``S = (1, 0, 0)``; forces go back with ``X_i^T``.
Link i's inertia about ``p_i``, with ``c_i = com_i u_i``, is ``[[I_i + m_i com_i^2, -m_i c_y, m_i c_x],
[-m_i c_y, m_i, 0], [m_i c_x, 0, m_i]]`` and its velocity-product force ``b_i = (0, -m_i omega_i^2
c_i)``. The articulated inertia ``IA_i = [[J, h_x, h_y], [h_x, K_xx, K_xy], [h_y, K_xy, K_yy]]`` and bias
``pA_i`` of links ``i..N-1`` give ``F_i = IA_i A_i + pA_i``. Projecting out joint i (``D_i = J``, ``U_i =
IA_i S``, ``u_i = tau_i - tau_f,i - pA_i[0]``) leaves ``Ia = IA_i - U U^T / D_i``, whose first row and
column vanish: only the 2 x 2 block ``K - h h^T / J`` is carried to ``p_{i-1}``:
``IA_{i-1} = I_{i-1} + X^T Ia X``, ``pA_{i-1} = b_{i-1} + X^T (pA_i + Ia kappa + U u_i / D_i)``. The
forward pass: ``qdd_i = (u_i - U_i . (X A_{i-1} + kappa)) / D_i``, the base accelerating by ``-g``.

The general chain: with a CoM across the link, ``c_i = com_i u_i + across_i z x u_i``. With a rotor
inertia ``I_r,i`` (``P[10, i]``, added to ``M_ii`` only), ``D_i = J + I_r,i`` and the first row and
column of ``Ia`` no longer vanish: ``Ia[0, 0] = J rho``, ``Ia[0, 1:] = h rho`` with ``rho = I_r,i /
D_i``; they enter ``IA_{i-1}`` as ``J += Ia[0, 0] + 2 Ia[0, 1:] . r_perp``, ``h += Ia[0, 1:]`` (``r_perp
= z x r``), ``pA[0]`` as ``U[0] u / D = u - I_r g`` plus ``Ia[0, 1:] . kappa``, and the forward pass
as ``qdd_i = u_i / D_i - (1 - rho_i) alpha_{i-1} - (h . a) / D_i``. With ``I_r = 0`` these terms are
exact zeros (the arithmetic of the reference arm is unchanged).
"""

from __future__ import annotations

import math

from numba import njit

from .planar_dynamics import friction_of

__all__ = ["forward_dynamics_aba_k", "forward_dynamics_energy_k", "tick_angles_k", "aba_from_angles_k"]


@njit(cache=True, fastmath=False, _nrt=False)
def _aba_solve(P, qd, tau, work, out, c, s, om):
    """Backward and forward passes of the ABA, after the angles (see :func:`forward_dynamics_aba_k`).

    On entry ``work[i, 0], work[i, 1] = cos, sin theta_i`` for ``i < N - 1``; ``c, s, om``: cos, sin
    and ``omega`` of the last link. The backward pass leaves, for links ``i >= 1``, ``u_i / D_i`` in
    ``out[i]``, ``h_x / D_i, h_y / D_i`` in ``work[i, N - 1], work[i, N]`` and ``rho_i = I_r,i / D_i`` in
    ``work[0, i + 1]`` (these never meet the angle columns 0, 1 of a row that still needs them); link
    0's stay in registers.
    """
    n = qd.shape[0]
    m = P[1, n - 1]
    d = P[2, n - 1]
    e = P[9, n - 1]
    cx = d * c - e * s
    cy = d * s + e * c
    jj = P[3, n - 1] + m * d * d + m * e * e
    hx = -m * cy
    hy = m * cx
    kxx = m
    kxy = 0.0
    kyy = m
    o2 = om * om
    p0 = 0.0
    p1 = -m * o2 * cx
    p2 = -m * o2 * cy
    ex = 0.0
    ey = 0.0
    g = 0.0
    for i in range(n - 1, -1, -1):
        v = qd[i]
        f = friction_of(P, i, v)
        u = P[12, i] * tau[i] - P[12, i] * f - p0  # in the chain's coordinates s q
        ir = P[10, i]
        dd = jj + ir
        if not dd > 0.0:  # D_i >= I_i > 0 for a valid arm: only NaN (or a corrupt P) gets here
            for k in range(n):
                out[k] = math.nan
            return
        inv = 1.0 / dd
        ex = hx * inv
        ey = hy * inv
        g = u * inv
        if i == 0:
            break
        rho = ir * inv
        work[i, n - 1] = ex
        work[i, n] = ey
        work[0, i + 1] = rho
        out[i] = g
        # the first row of Ia (zero without a rotor)
        a00 = jj * rho
        b1 = hx * rho
        b2 = hy * rho
        # Ia = K - h h^T / J (the 2 x 2 block left after projecting out joint i)
        a11 = kxx - hx * ex
        a12 = kxy - hx * ey
        a22 = kyy - hy * ey
        om -= P[12, i] * v  # omega_{i-1}
        cp = work[i - 1, 0]
        sp = work[i - 1, 1]
        lp = P[0, i - 1]
        rx = lp * cp
        ry = lp * sp
        o2 = om * om
        kx = -o2 * rx  # kappa_{i-1}
        ky = -o2 * ry
        # pa = pA + Ia kappa + U u / D (its moment: pA[0] + u = tau_i - tau_f,i)
        pa0 = p0 + u - ir * g + (b1 * kx + b2 * ky)
        pa1 = p1 + a11 * kx + a12 * ky + hx * g
        pa2 = p2 + a12 * kx + a22 * ky + hy * g
        # IA_{i-1} = I_{i-1} + X^T Ia X, pA_{i-1} = b_{i-1} + X^T pa
        w1 = a12 * rx - a11 * ry
        w2 = a22 * rx - a12 * ry
        m = P[1, i - 1]
        d = P[2, i - 1]
        e = P[9, i - 1]
        cx = d * cp - e * sp
        cy = d * sp + e * cp
        jj = P[3, i - 1] + m * d * d + m * e * e + rx * w2 - ry * w1 + (a00 + 2.0 * (b2 * rx - b1 * ry))
        hx = w1 - m * cy + b1
        hy = w2 + m * cx + b2
        kxx = a11 + m
        kxy = a12
        kyy = a22 + m
        p0 = pa0 + rx * pa2 - ry * pa1
        p1 = pa1 - m * o2 * cx
        p2 = pa2 - m * o2 * cy
    # forward: the base accelerates upwards (-g); qdd_i = u_i / D_i - alpha_hat - (h . a_hat) / D_i
    ax = -P[7, 0]
    ay = -P[7, 1]
    al = g - ex * ax - ey * ay
    out[0] = al
    om = 0.0
    for i in range(n - 1):
        om += P[12, i] * qd[i]
        li = P[0, i]
        rx = li * work[i, 0]
        ry = li * work[i, 1]
        o2 = om * om
        ax -= al * ry + o2 * rx  # a_{i+1} = a_i + alpha_i z x r_i - omega_i^2 r_i
        ay += al * rx - o2 * ry
        j = i + 1
        a = out[j] - al + work[0, j + 1] * al - work[j, n - 1] * ax - work[j, n] * ay
        out[j] = a
        al += a
    if P[13, 0] != 0.0:  # back to the joints' own coordinates
        for i in range(n):
            out[i] *= P[12, i]


@njit(cache=True, fastmath=False, _nrt=False)
def forward_dynamics_aba_k(P, q, qd, tau, work, out):
    """Joint acceleration ``qdd = M^-1 (tau - C qd - G - tau_f)`` into ``out`` (N,), O(N).

    The articulated-body algorithm of the planar revolute chain (3 x 3 articulated inertias, scalar
    joint inertias ``D_i``): one pass for the angles (one ``cos``/``sin`` per link), one backward pass
    for the articulated inertias and biases, one forward pass for the accelerations. Same result as
    :func:`forward_dynamics_k` to round-off (~1e-13 relative), same scratch: ``work`` (N, W) with
    ``W >= N + 1`` (uses columns 0, 1, N - 1, N). NaN if an articulated joint inertia is not positive
    (only for NaN inputs: ``D_i >= I_i > 0``).
    """
    n = q.shape[0]
    th = 0.0
    om = 0.0
    c = 1.0
    s = 0.0
    # the angle pass of tick_angles_k without the energy and tip (the RK4 stages need neither); repeated on
    # purpose, tests/test_fused_tick.py checks the two bit for bit
    for i in range(n):
        th += P[12, i] * q[i] + P[8, i]
        om += P[12, i] * qd[i]
        c = math.cos(th)
        s = math.sin(th)
        if i < n - 1:
            work[i, 0] = c
            work[i, 1] = s
    _aba_solve(P, qd, tau, work, out, c, s, om)


@njit(cache=True, fastmath=False, _nrt=False)
def tick_angles_k(P, q, qd, work, tip):
    """The angle pass of a loop's tick: ``cos, sin theta_i`` into ``work[i, 0], work[i, 1]`` (every link),
    the tip of :func:`fk_k <peintre._kernels.fk_k>` into ``tip`` (2,); returns ``(T, U, omega_N)``.

    ``(T, U)`` with the arithmetic of :func:`energy_k <peintre._kernels.energy_k>`, bit for bit; ``omega_N``
    the absolute angular velocity of the last link. What :func:`aba_from_angles_k` and
    :func:`inverse_dynamics_angles_k <peintre._kernels.planar_dynamics.inverse_dynamics_angles_k>` read, so that the
    control law and the plant of one tick share one ``cos``/``sin`` per link.

    The angle pass repeats those of :func:`forward_dynamics_aba_k` and :func:`energy_k` on purpose
    (reported by ``duplicates``): fused, the tick computes one cos/sin per link instead of three
    (tests/test_aba.py checks the three bit for bit).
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
        work[i, 0] = c
        work[i, 1] = s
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
    tip[0] = px
    tip[1] = py
    return kin, pot, om


@njit(cache=True, fastmath=False, _nrt=False)
def aba_from_angles_k(P, qd, tau, work, out, om):
    """:func:`forward_dynamics_aba_k` after :func:`tick_angles_k` (same ``q``, its ``work`` and ``omega_N``):
    the same ``qdd`` into ``out``, bit for bit, without the angle pass."""
    n = qd.shape[0]
    _aba_solve(P, qd, tau, work, out, work[n - 1, 0], work[n - 1, 1], om)


@njit(cache=True, fastmath=False, _nrt=False)
def forward_dynamics_energy_k(P, q, qd, tau, work, out, tip):
    """:func:`forward_dynamics_aba_k` into ``out``, and the energy and tip from the same sines/cosines.

    What a simulation loop needs at each control tick: returns ``(T, U)`` with the arithmetic of
    :func:`energy_k` and writes the tip position of :func:`fk_k <peintre._kernels.fk_k>` into ``tip``
    (2,), both bit for bit; ``out`` as :func:`forward_dynamics_aba_k` (bit for bit):
    :func:`tick_angles_k` then :func:`aba_from_angles_k`.
    """
    kin, pot, om = tick_angles_k(P, q, qd, work, tip)
    aba_from_angles_k(P, qd, tau, work, out, om)
    return kin, pot
