"""Compiled kernels of redundancy resolution (internal; no validation: callers check their inputs).

One implementation serves both the public resolvers (:mod:`peintre.redundancy.resolvers`) and the
compiled CLIK loop (:mod:`peintre.simulation.clik`).

Level stacks are passed as one stacked matrix ``J`` (m, n), one stacked vector ``v`` (m,) and the row
offsets ``starts`` (L + 1,) of the L levels.

Methods (``method``, a :class:`~peintre._kernels.codes.ResolveMethod`; another value raises
:class:`~peintre._kernels.codes.UnknownKind`):

- ``AUGMENTED``: invert the whole stack at once, ``qd = J_A* v + P_A qd0``; with one level this is
  the pseudo-inverse (or null-space projection) resolver.
- ``PRIORITY``: Siciliano-Slotine recursion,
  ``qd_k = qd_{k-1} + (J_k P_{k-1})* (v_k - J_k qd_{k-1})``, ``P_k = P_{k-1} - (J_k P_{k-1})# (J_k P_{k-1})``.
- ``ROBUST``: Chiaverini's singularity-robust form, ``qd_k = qd_{k-1} + P_{k-1} J_k* v_k``.

``*`` is the (possibly damped) inverse, ``#`` the exact Moore-Penrose inverse (used for projectors).

Diagnostics are written to ``diag`` (L, 6), one row per level: residual ``||J_k qd - v_k||``, smallest
singular value of the matrix inverted for that level, its numerical rank, the damping used, its
condition number, and 1.0 when the augmented method switched to damped least squares.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .codes import ResolveMethod, UnknownKind

AUGMENTED = int(ResolveMethod.AUGMENTED)
PRIORITY = int(ResolveMethod.PRIORITY)
ROBUST = int(ResolveMethod.ROBUST)

#: Columns of the diagnostics array.
D_RESIDUAL, D_SIGMA, D_RANK, D_DAMPING, D_COND, D_SWITCHED = 0, 1, 2, 3, 4, 5
N_DIAG = 6

_JACOBI_TOL = 1e-14
_JACOBI_SWEEPS = 40


@njit(cache=True, _nrt=False)
def jacobi_k(A, work):  # pragma: no cover - compiled
    """One-sided (Hestenes) Jacobi rotations of ``A`` (m, n), allocation-free, into ``work`` (m + n + 1, k).

    With ``k = min(m, n)`` and ``length = max(m, n)``: rows ``0..length-1`` of ``work`` hold ``B``, the
    rotated columns of ``A^T`` (when ``m <= n``) or of ``A``; rows ``length..length+k-1`` the rotation
    ``W`` (k, k); row ``m + n`` the column norms of ``B``: the singular values, unsorted. Then
    ``A = W diag(s) Bn^T`` (``m <= n``) or ``A = Bn diag(s) W^T``, ``Bn`` the columns of ``B`` over ``s``.
    The one SVD of the package: :func:`svd_small` sorts and normalises it, :func:`resolve_augmented` uses
    it as it is.
    """
    m, n = A.shape
    trans = m <= n
    k = m if trans else n
    length = n if trans else m
    for i in range(length):
        for j in range(k):
            work[i, j] = A[j, i] if trans else A[i, j]
    for i in range(k):
        for j in range(k):
            work[length + i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):  # one function (not a sweep kernel): a first run compiles one layer less
        rotated = False
        for p in range(k - 1):
            for r in range(p + 1, k):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(length):
                    bp = work[i, p]
                    br = work[i, r]
                    alpha += bp * bp
                    beta += br * br
                    gamma += bp * br
                if gamma == 0.0 or abs(gamma) <= _JACOBI_TOL * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) > 1e150:
                    t = 0.5 / zeta
                else:
                    t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(length + k):  # the columns of B and of W
                    bp = work[i, p]
                    br = work[i, r]
                    work[i, p] = c * bp - s * br
                    work[i, r] = s * bp + c * br
        if not rotated:
            break
    for j in range(k):
        acc = 0.0
        for i in range(length):
            acc += work[i, j] * work[i, j]
        work[m + n, j] = math.sqrt(acc)


@njit(cache=True)
def svd_small(A):  # pragma: no cover - compiled
    """Thin SVD ``A = U diag(s) V^T`` of a small matrix (:func:`jacobi_k`, sorted).

    Returns ``U`` (m, k), ``s`` (k,) in decreasing order and ``V`` (n, k) with ``k = min(m, n)``.
    Columns of ``U`` / ``V`` that belong to a zero singular value are zero.
    """
    m, n = A.shape
    trans = m <= n
    k = m if trans else n
    length = n if trans else m
    work = np.empty((m + n + 1, k))
    jacobi_k(A, work)
    sv = work[m + n]
    order = _order_decreasing(sv)
    s_out = np.empty(k)
    Bn = np.zeros((length, k))
    Wo = np.empty((k, k))
    for jj in range(k):
        j = order[jj]
        s_out[jj] = sv[j]
        for i in range(k):
            Wo[i, jj] = work[length + i, j]
        if sv[j] > 0.0:
            for i in range(length):
                Bn[i, jj] = work[i, j] / sv[j]
    if trans:
        return Wo, s_out, Bn
    return Bn, s_out, Wo


@njit(cache=True)
def _order_decreasing(sv):  # pragma: no cover - compiled
    """Indices of ``sv`` by decreasing value (insertion sort: k is small, and numba's argsort costs ~1 s
    of compilation on first use)."""
    k = sv.shape[0]
    order = np.empty(k, dtype=np.int64)
    for j in range(k):
        order[j] = j
    for j in range(1, k):
        x = order[j]
        i = j - 1
        while i >= 0 and sv[order[i]] < sv[x]:
            order[i + 1] = order[i]
            i -= 1
        order[i + 1] = x
    return order


@njit(cache=True)
def damping_for(lam, eps, sigma_min):  # pragma: no cover - compiled
    """Damping ``lambda`` for one inversion: constant (``eps <= 0``) or variable.

    Variable: ``lambda^2 = lam^2 (1 - (sigma_min / eps)^2)`` when ``sigma_min < eps``, else 0.
    """
    if eps <= 0.0:
        return lam
    if sigma_min >= eps:
        return 0.0
    ratio = sigma_min / eps
    return lam * math.sqrt(1.0 - ratio * ratio)


@njit(cache=True)
def inverse_from_svd(U, s, V, lam, cutoff):  # pragma: no cover - compiled
    """``X = V diag(f(s)) U^T`` with ``f = s / (s^2 + lam^2)`` (``1/s`` when ``lam = 0``), 0 below cutoff."""
    n = V.shape[0]
    m = U.shape[0]
    X = np.zeros((n, m))
    for j in range(s.shape[0]):
        sj = s[j]
        if sj <= cutoff or sj == 0.0:
            continue
        f = 1.0 / sj if lam == 0.0 else sj / (sj * sj + lam * lam)
        for a in range(n):
            va = V[a, j] * f
            for b in range(m):
                X[a, b] += va * U[b, j]
    return X


@njit(cache=True)
def rank_of(s, cutoff):  # pragma: no cover - compiled
    r = 0
    for j in range(s.shape[0]):
        if s[j] > cutoff and s[j] > 0.0:
            r += 1
    return r


@njit(cache=True)
def remove_rowspace(P, V, r):  # pragma: no cover - compiled
    """``P - sum_{j < r} v_j v_j^T``, symmetrised."""
    n = P.shape[0]
    out = P.copy()
    for j in range(r):
        for a in range(n):
            va = V[a, j]
            for b in range(n):
                out[a, b] -= va * V[b, j]
    for a in range(n):
        for b in range(a + 1, n):
            avg = 0.5 * (out[a, b] + out[b, a])
            out[a, b] = avg
            out[b, a] = avg
    return out


@njit(cache=True)
def frobenius(A):  # pragma: no cover - compiled
    acc = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            acc += A[i, j] * A[i, j]
    return math.sqrt(acc)


@njit(cache=True)
def matvec(A, x):  # pragma: no cover - compiled
    """``A @ x`` for small arrays (avoids the BLAS call overhead)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        out[i] = acc
    return out


@njit(cache=True)
def matmul(A, B):  # pragma: no cover - compiled
    """``A @ B`` for small arrays."""
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            if a != 0.0:
                for j in range(B.shape[1]):
                    out[i, j] += a * B[k, j]
    return out


@njit(cache=True, _nrt=False)
def _fill_diag(diag, k, smax, smin, r, lam, switched):  # pragma: no cover - compiled
    diag[k, D_SIGMA] = smin
    diag[k, D_RANK] = r
    diag[k, D_DAMPING] = lam
    diag[k, D_COND] = smax / smin if smin > 0.0 else (np.inf if smax > 0.0 else np.nan)
    diag[k, D_SWITCHED] = switched


@njit(cache=True, _nrt=False)
def _residuals(J, v, starts, qd, diag):  # pragma: no cover - compiled
    """``diag[k, D_RESIDUAL] = ||J_k qd - v_k||`` for every level."""
    n = J.shape[1]
    for k in range(starts.shape[0] - 1):
        acc = 0.0
        for i in range(starts[k], starts[k + 1]):
            d = -v[i]
            for j in range(n):
                d += J[i, j] * qd[j]
            acc += d * d
        diag[k, D_RESIDUAL] = math.sqrt(acc)


@njit(cache=True, _nrt=False)
def resolve_augmented(J, v, starts, qd0, lam, eps, rcond, switch_cond, switch_lam, diag, work, out):  # pragma: no cover
    """:attr:`ResolveMethod.AUGMENTED`: ``qd = J_A* v + P_A qd0`` into ``out`` (N,) (see the module docstring).

    Allocation-free: ``work`` (m + n + 1, min(m, n)) is :func:`jacobi_k`'s scratch. With ``J = U S V^T``,
    ``qd = sum_j f(s_j) v_j (u_j . v) + qd0 - sum_{s_j > cutoff} v_j (v_j . qd0)``, ``f`` the damped inverse
    of :func:`inverse_from_svd`; the cut-off is ``rcond * s_max``.
    """
    m, n = J.shape
    trans = m <= n
    k = m if trans else n
    length = n if trans else m
    jacobi_k(J, work)
    smax = 0.0
    smin = np.inf
    for j in range(k):
        sj = work[m + n, j]
        if sj > smax:
            smax = sj
        if sj < smin:
            smin = sj
    cutoff = rcond * smax
    lk = damping_for(lam[0], eps[0], smin)
    switched = 0.0
    cond = smax / smin if smin > 0.0 else np.inf
    if lk == 0.0 and cond > switch_cond:
        lk = switch_lam
        switched = 1.0
    for a in range(n):
        out[a] = qd0[a]
    r = 0.0  # the rank (a float: the diagnostics are)
    for j in range(k):
        sj = work[m + n, j]
        if sj <= cutoff or sj == 0.0:
            continue
        r += 1.0
        f = 1.0 / sj if lk == 0.0 else sj / (sj * sj + lk * lk)
        # u_j . v and v_j . qd0, with u_j, v_j the columns of W and B / s_j (or the other way round)
        uv = 0.0
        for i in range(m):
            uv += (work[length + i, j] if trans else work[i, j] / sj) * v[i]
        vq = 0.0
        for i in range(n):
            vq += (work[i, j] / sj if trans else work[length + i, j]) * qd0[i]
        for a in range(n):
            va = work[a, j] / sj if trans else work[length + a, j]
            out[a] += va * (f * uv - vq)
    for lev in range(starts.shape[0] - 1):
        _fill_diag(diag, lev, smax, smin, r, lk, switched)
    _residuals(J, v, starts, out, diag)


@njit(cache=True)
def _resolve_stack(J, v, starts, qd0, robust, lam, eps, rcond, diag, out):  # pragma: no cover - compiled
    """The level-by-level recursions: :attr:`ResolveMethod.PRIORITY` (``robust = False``) or ``ROBUST``."""
    n = J.shape[1]
    qd = np.zeros(n)
    P = np.eye(n)
    for k in range(starts.shape[0] - 1):
        Jk = J[starts[k] : starts[k + 1], :].copy()
        vk = v[starts[k] : starts[k + 1]].copy()
        cutoff = rcond * frobenius(Jk)
        if robust:
            U, s, V = svd_small(Jk)
            lk = damping_for(lam[k], eps[k], s[s.shape[0] - 1])
            X = inverse_from_svd(U, s, V, lk, cutoff)
            qd = qd + matvec(P, matvec(X, vk))
            _fill_diag(diag, k, s[0], s[s.shape[0] - 1], rank_of(s, cutoff), lk, 0.0)
            _, sp, Vp = svd_small(matmul(Jk, P))
            P = remove_rowspace(P, Vp, rank_of(sp, cutoff))
        else:
            U, s, V = svd_small(matmul(Jk, P))
            lk = damping_for(lam[k], eps[k], s[s.shape[0] - 1])
            X = inverse_from_svd(U, s, V, lk, cutoff)
            qd = qd + matvec(X, vk - matvec(Jk, qd))
            r = rank_of(s, cutoff)
            _fill_diag(diag, k, s[0], s[s.shape[0] - 1], r, lk, 0.0)
            P = remove_rowspace(P, V, r)
    qd = qd + matvec(P, qd0)
    _residuals(J, v, starts, qd, diag)
    for a in range(n):
        out[a] = qd[a]


# The three methods share one signature (the CLIK loop calls the one its run uses); ``work`` is
# resolve_augmented's scratch, unused by the recursions (they allocate theirs).
@njit(cache=True)
def resolve_priority(J, v, starts, qd0, lam, eps, rcond, switch_cond, switch_lam, diag, work, out):  # pragma: no cover
    """:attr:`ResolveMethod.PRIORITY` (Siciliano-Slotine) into ``out`` (N,); ``switch_*``, ``work`` unused."""
    _resolve_stack(J, v, starts, qd0, False, lam, eps, rcond, diag, out)


@njit(cache=True)
def resolve_robust(J, v, starts, qd0, lam, eps, rcond, switch_cond, switch_lam, diag, work, out):  # pragma: no cover
    """:attr:`ResolveMethod.ROBUST` (Chiaverini) into ``out`` (N,); ``switch_*``, ``work`` unused."""
    _resolve_stack(J, v, starts, qd0, True, lam, eps, rcond, diag, out)


def work_shape(m: int, n: int) -> tuple[int, int]:
    """The shape of the ``work`` scratch of the resolver kernels for a stack ``J`` of shape (m, n).

    Examples
    --------
    >>> work_shape(2, 4)
    (7, 2)
    """
    return m + n + 1, min(m, n)


def resolve(J, v, starts, qd0, method, lam, eps, rcond, switch_cond, switch_lam, diag):  # noqa: ANN001, ANN201
    """Joint velocity (N,) from a stack of levels by ``method``; see the module docstring. Writes ``diag`` (L, 6).

    The compiled CLIK loop calls the method's own kernel (so a run compiles only the method it uses);
    this dispatch serves the Python resolvers. An unknown method raises :class:`UnknownKind`.
    """
    try:
        kernel = _METHODS[ResolveMethod(method)]
    except ValueError:
        raise UnknownKind(f"resolve: {method!r} is not a ResolveMethod "
                          f"({', '.join(m.name for m in ResolveMethod)})") from None
    out = np.empty(J.shape[1])
    kernel(J, v, starts, qd0, lam, eps, rcond, switch_cond, switch_lam, diag, np.empty(work_shape(*J.shape)), out)
    return out


_METHODS = {ResolveMethod.AUGMENTED: resolve_augmented, ResolveMethod.PRIORITY: resolve_priority,
            ResolveMethod.ROBUST: resolve_robust}
