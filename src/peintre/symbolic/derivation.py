"""Lagrange derivation of M, C, G for an N-link planar arm, with symbolic parameters.

The trigonometric products are folded exactly with the product-to-sum identities (no ``simplify``):
every quantity is a polynomial of degree at most 2 in the cosines and sines of the absolute link
angles, so ``cos a cos b = (cos(a - b) + cos(a + b)) / 2`` and its siblings give the closed forms
(``M_jk`` in ``cos(q_{b+1} + ... + q_a)``) in milliseconds. sympy is imported here only.

``general=True`` derives the general planar chain of :class:`~peintre.model.PlanarArm`: joint zero
offsets ``o_i`` (the base angle folded into ``o_1``), CoMs ``d_i`` across the links, rotor inertias
``J_i`` (``1/2 J_i qdot_i^2`` in T) and the base position ``(b_x, b_y)`` (in U only). The default is the
reference form of the study (all of these zero), whose printed equations stay short.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from . import _cache
from ._params import GENERAL_KEYS, PARAM_KEYS, check_n, param_arrays

__all__ = ["SymbolicDynamics", "derive", "symbolic_dynamics", "fold"]


# Alike in shape only: a frozen dataclass of tuple fields, as redundancy.resolvers.Diagnostics.
@dataclass(frozen=True)
class SymbolicDynamics:
    """The Lagrange equations ``M(q) qdd + C(q, qd) qd + G(q) = tau`` of an N-link planar arm.

    Parameters
    ----------
    n : int
        Number of joints N.
    q, qd : tuple of sympy.Symbol, length N
        Joint angles ``q_i`` (rad) and velocities ``qdot_i`` (rad/s; LaTeX ``\\dot{q}_{i}``).
    l, m, c, I : tuple of sympy.Symbol, length N
        Link lengths (m), masses (kg), CoM distances from joint i along link i (m) and inertias
        about the CoM, about z (kg m^2).
    g : tuple of sympy.Symbol, length 2
        Gravity acceleration ``(g_x, g_y)`` (m/s^2); the study has ``(0, -9.81)``.
    M : sympy.ImmutableMatrix, shape (N, N)
        Mass matrix ``d^2 T / d qd^2`` (kg m^2).
    C : sympy.ImmutableMatrix, shape (N, N)
        Coriolis/centrifugal matrix from the Christoffel symbols (kg m^2/s).
    G : sympy.ImmutableMatrix, shape (N, 1)
        Gravity torques ``dU/dq`` (N m).
    T, U : sympy.Expr
        Kinetic energy (J), as the sum over the links, and potential energy (J).
    values : dict or None
        The numeric parameter values substituted into M, C, G, T, U, or ``None`` (symbolic).

    Examples
    --------
    >>> sd = derive(1, disk_cache=False)
    >>> sd.M
    Matrix([[I_1 + c_1**2*m_1]])
    """

    n: int
    q: tuple[Any, ...]
    qd: tuple[Any, ...]
    l: tuple[Any, ...]
    m: tuple[Any, ...]
    c: tuple[Any, ...]
    I: tuple[Any, ...]  # noqa: E741 (the usual name of an inertia)
    g: tuple[Any, Any]
    M: Any
    C: Any
    G: Any
    T: Any
    U: Any
    values: dict[str, tuple[float, ...]] | None = None
    o: tuple[Any, ...] = ()
    d: tuple[Any, ...] = ()
    Jr: tuple[Any, ...] = ()
    b: tuple[Any, ...] = ()

    @property
    def general(self) -> bool:
        """True for the general chain (offsets ``o``, CoMs across ``d``, rotor inertias ``Jr``, base ``b``)."""
        return bool(self.o)

    @property
    def parameters(self) -> tuple[Any, ...]:
        """All parameter symbols: ``l, m, c, I`` (each N), ``g_x, g_y``, then ``o, d, Jr, b`` if general."""
        return (*self.l, *self.m, *self.c, *self.I, *self.g, *self.o, *self.d, *self.Jr, *self.b)


def symbols(n: int, general: bool = False) -> dict[str, tuple[Any, ...]]:
    """The symbols of an ``n``-joint arm, all real: ``q, qd, l, m, c, I, g`` (and ``o, d, Jr, b``)."""

    def seq(name: str) -> tuple[Any, ...]:
        return tuple(sp.Symbol(f"{name}_{i}", real=True) for i in range(1, n + 1))

    extra = {}
    if general:
        extra = {
            "o": seq("o"),
            "d": seq("d"),
            "Jr": tuple(sp.Symbol(f"J_r{i}", real=True) for i in range(1, n + 1)),
            "b": (sp.Symbol("b_x", real=True), sp.Symbol("b_y", real=True)),
        }
    return {
        **extra,
        "q": seq("q"),
        "qd": seq("qdot"),
        "l": seq("l"),
        "m": seq("m"),
        "c": seq("c"),
        "I": seq("I"),
        "g": (sp.Symbol("g_x", real=True), sp.Symbol("g_y", real=True)),
    }


# -- exact trigonometric folding -------------------------------------------------------------
def _product_to_sum(trig: list[tuple[str, int]], angles: list[Any]) -> Any:
    """``prod cos/sin(angles[i])`` for at most two factors, as a sum of single cosines/sines."""
    if not trig:
        return sp.S.One
    if len(trig) == 1:
        kind, i = trig[0]
        return (sp.cos if kind == "c" else sp.sin)(angles[i])
    if len(trig) > 2:
        raise AssertionError("a planar-arm term has at most two trigonometric factors")
    (k1, i), (k2, j) = sorted(trig)  # "c" sorts before "s"
    a, b = angles[i], angles[j]
    half = sp.S.Half
    if k1 == k2 == "c":
        return half * (sp.cos(a - b) + sp.cos(a + b))
    if k1 == k2 == "s":
        return half * (sp.cos(a - b) - sp.cos(a + b))
    return half * (sp.sin(a + b) - sp.sin(a - b))  # cos(a) sin(b)


def fold(expr: Any, angles: list[Any]) -> Any:
    """Rewrite products of ``cos``/``sin`` of ``angles`` with the product-to-sum identities, exactly.

    Notes
    -----
    ``cos a cos b = [cos(a-b) + cos(a+b)]/2``, ``sin a sin b = [cos(a-b) - cos(a+b)]/2``,
    ``cos a sin b = [sin(a+b) - sin(a-b)]/2``. After ``expand`` the terms that must cancel
    (``cos(a+b)`` in M, ``cos(theta - q)`` in the transforms) cancel identically.
    """
    cos_of = {sp.cos(a): i for i, a in enumerate(angles)}
    sin_of = {sp.sin(a): i for i, a in enumerate(angles)}
    out = []
    for term in sp.Add.make_args(sp.expand(expr)):
        rest, trig = [], []
        for factor in sp.Mul.make_args(term):
            base, e = factor.as_base_exp()
            if (base in cos_of or base in sin_of) and e.is_Integer and e > 0:
                kind, idx = ("c", cos_of[base]) if base in cos_of else ("s", sin_of[base])
                trig += [(kind, idx)] * int(e)
            else:
                rest.append(factor)
        out.append(sp.Mul(*rest) * _product_to_sum(trig, angles))
    return sp.expand(sp.Add(*out))


def _link_transform(qi: Any, shift: Any) -> Any:
    """``T_{i-1,i} = Trans_x(l_{i-1}) Rot_z(q_i)`` (homogeneous, 4 x 4)."""
    c, s = sp.cos(qi), sp.sin(qi)
    return sp.Matrix([[c, -s, 0, shift], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


# -- the derivation ------------------------------------------------------------------------
def _derive_fresh(n: int, general: bool = False) -> SymbolicDynamics:
    _cache.STATS["derive"] += 1
    s = symbols(n, general)
    q, qd, l, m, c, inertia, (gx, gy) = (s[k] for k in ("q", "qd", "l", "m", "c", "I", "g"))
    zeros = (sp.S.Zero,) * n
    o, d, jr = (s[k] if general else zeros for k in ("o", "d", "Jr"))
    rel = [q[i] + o[i] for i in range(n)]  # the joint angle with its zero offset
    theta = [sp.Add(*rel[: i + 1]) for i in range(n)]  # absolute link angles

    # CoM positions from the product of homogeneous transforms T_0i = T_01 T_12 ... T_{i-1,i}.
    T0 = sp.eye(4)
    if general:
        T0[0, 3], T0[1, 3] = s["b"]
    p_com = []
    for i in range(n):
        T0 = T0 * _link_transform(rel[i], l[i - 1] if i else 0)
        folded = [theta[i - 1], rel[i]] if i else [rel[i]]  # R_{0,i-1} Rot_z(q_i + o_i) = Rot_z(theta_i)
        T0 = T0.applyfunc(lambda e, a=folded: fold(e, a))
        p = T0 * sp.Matrix([c[i], d[i], 0, 1])
        p_com.append(sp.Matrix([p[0], p[1]]))

    # T = sum 1/2 m_i v_ci^T v_ci + 1/2 I_i omega_i^2 with v_ci = J_vci qd, omega_i = qd_1 + ... + qd_i.
    qd_vec = sp.Matrix(qd)
    kinetic = sp.S.Zero
    for i in range(n):
        v = p_com[i].jacobian(q) * qd_vec
        omega = sp.Add(*qd[: i + 1])
        kinetic += sp.S.Half * m[i] * (v[0] ** 2 + v[1] ** 2) + sp.S.Half * inertia[i] * omega**2
        kinetic += sp.S.Half * jr[i] * qd[i] ** 2
    potential = -sp.Add(*(m[i] * (gx * p_com[i][0] + gy * p_com[i][1]) for i in range(n)))

    # M = d^2 T / d qd^2 (symmetric: the upper triangle is mirrored).
    M = sp.zeros(n, n)
    for j in range(n):
        for k in range(j, n):
            M[j, k] = M[k, j] = fold(sp.diff(kinetic, qd[j], qd[k]), theta)

    # C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k.
    dM = [M.diff(qk) for qk in q]
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sp.expand(
                sp.Add(*(sp.S.Half * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n)))
            )
    G = sp.Matrix([sp.expand(potential.diff(qi)) for qi in q])
    return SymbolicDynamics(
        n=n,
        **s,
        M=sp.ImmutableMatrix(M),
        C=sp.ImmutableMatrix(C),
        G=sp.ImmutableMatrix(G),
        T=kinetic,
        U=sp.expand(potential),
    )


_MEMORY: dict[tuple[int, bool], SymbolicDynamics] = {}


def _namespace() -> dict[str, Any]:
    ns: dict[str, Any] = {}
    exec("from sympy import *", ns)  # the names srepr uses (Add, Mul, Symbol, Integer, ...)
    return ns


def _kind(general: bool) -> str:
    return "expr-general" if general else "expr"


def _load(n: int, general: bool = False) -> SymbolicDynamics | None:
    body = _cache.read(_kind(general), n)
    if body is None:
        return None
    try:
        M, C, G, T, U = eval(body, _namespace())  # written by _store: srepr of sympy objects
        s = symbols(n, general)
        known = {x for v in s.values() for x in v}
        if M.shape != (n, n) or C.shape != (n, n) or G.shape != (n, 1):
            raise ValueError("wrong shapes")
        if not all(e.free_symbols <= known for e in (M, C, G, T, U)):
            raise ValueError("foreign symbols")
        sd = SymbolicDynamics(n=n, **s, M=M, C=C, G=G, T=T, U=U)
    except Exception:  # noqa: BLE001 (any unusable file means: derive again)
        _cache.reject(_kind(general), n)
        return None
    return sd


def _store(sd: SymbolicDynamics) -> None:
    _cache.write(_kind(sd.general), sd.n, sp.srepr((sd.M, sd.C, sd.G, sd.T, sd.U)) + "\n")


def symbolic_dynamics(n: int, *, disk_cache: bool = True, general: bool = False) -> SymbolicDynamics:
    """The symbolic derivation for ``n`` joints: from memory, else the disk cache, else derived."""
    sd = _MEMORY.get((n, general))
    if sd is None and disk_cache:
        sd = _load(n, general)
    if sd is None:
        sd = _derive_fresh(n, general)
        if disk_cache:
            _store(sd)
    _MEMORY[(n, general)] = sd
    return sd


def derive(
    n: int, *, numeric_params: Any = None, disk_cache: bool = True, general: bool = False
) -> SymbolicDynamics:
    """Derive ``M(q)``, ``C(q, qd)``, ``G(q)`` of an N-link planar arm by the Lagrange method.

    Parameters
    ----------
    n : int
        Number of joints, 1 to 12.
    numeric_params : PlanarArm or mapping, optional
        Substitute these parameter values (``lengths, masses, com, inertia, gravity``); by default
        the parameters stay symbolic and the result holds for every arm.
    disk_cache : bool, optional
        Read and write the on-disk cache (see :func:`peintre.symbolic.cache_dir`). The in-process
        cache is always used.
    general : bool, optional
        Derive the general chain (offsets ``o_i``, CoMs across ``d_i``, rotor inertias ``J_ri``, base
        ``b_x, b_y``). Default: the reference form. An arm with any of these non-zero as
        ``numeric_params`` needs ``general=True`` (otherwise a ConfigError says so).

    Returns
    -------
    SymbolicDynamics
        Symbols and the matrices M (N, N), C (N, N), G (N, 1), energies T and U.

    Notes
    -----
    ``p_ci`` from the transforms ``T_{i-1,i} = Trans_x(l_{i-1}) Rot_z(q_i)``; ``v_ci = J_vci qd``;
    ``T = sum 1/2 m_i v_ci^T v_ci + 1/2 I_i (qd_1 + ... + qd_i)^2``; ``U = -sum m_i g . p_ci``;
    ``M = d^2 T / d qd^2``; ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``;
    ``G = dU/dq``. The trigonometric products are folded exactly (product-to-sum), with no
    ``simplify``: N = 4 takes well under a second.

    Examples
    --------
    >>> sd = derive(2, disk_cache=False)
    >>> sd.M[0, 1]
    I_2 + c_2**2*m_2 + c_2*l_1*m_2*cos(q_2)
    >>> sd.G[1]
    c_2*g_x*m_2*sin(q_1 + q_2) - c_2*g_y*m_2*cos(q_1 + q_2)
    """
    n = check_n(n)
    sd = symbolic_dynamics(n, disk_cache=disk_cache, general=general)
    if numeric_params is None:
        return sd
    vals = param_arrays(numeric_params, n, general=general)
    sub: dict[Any, Any] = {}
    groups = (sd.l, sd.m, sd.c, sd.I, sd.g, *((sd.o, sd.d, sd.Jr, sd.b) if general else ()))
    for syms, v in zip(groups, vals, strict=True):
        sub.update({s: sp.Float(x) for s, x in zip(syms, v, strict=True)})

    def put(e: Any) -> Any:
        return sp.expand(e.xreplace(sub))

    return SymbolicDynamics(
        n=n,
        q=sd.q,
        qd=sd.qd,
        l=sd.l,
        m=sd.m,
        c=sd.c,
        I=sd.I,
        g=sd.g,
        M=sd.M.applyfunc(put),
        C=sd.C.applyfunc(put),
        G=sd.G.applyfunc(put),
        T=put(sd.T),
        U=put(sd.U),
        values=dict(zip((*PARAM_KEYS, "gravity", *(GENERAL_KEYS if general else ())), vals, strict=True)),
        o=sd.o,
        d=sd.d,
        Jr=sd.Jr,
        b=sd.b,
    )
