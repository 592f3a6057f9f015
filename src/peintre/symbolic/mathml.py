"""The symbolic model as MathML (rendered natively by browsers, no network): transforms, FK, J, M, C, G.

The homogeneous transforms, forward kinematics and Jacobian are built here from the same convention as
:mod:`peintre.symbolic.derivation` (``T_{i-1,i} = Trans_x(l_{i-1}) Rot_z(q_i)``, absolute link angles
``theta_i = q_1 + ... + q_i``); ``M``, ``C`` and ``G`` are the derivation's own matrices (:func:`derive`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import sympy as sp
from sympy.printing.mathml import mathml as _sympy_mathml

from .derivation import derive, fold
from .latex import grouped_terms

__all__ = ["MathBlock", "to_mathml", "kinematics_symbolic", "study_mathml"]

_DOT = re.compile(r"<mi>qdot</mi>")
_ENTITIES = {"&InvisibleTimes;": "\u2062", "&ApplyFunction;": "\u2061", "&#x2062;": "\u2062"}


def to_mathml(expr: Any) -> str:
    """Presentation MathML of a sympy expression or matrix (without the ``<math>`` wrapper).

    ``qdot_i`` is printed as q with a dot over it.

    Examples
    --------
    >>> to_mathml(sp.Symbol("qdot_1", real=True))
    '<msub><mover><mi>q</mi><mo>˙</mo></mover><mi>1</mi></msub>'
    """
    text = _sympy_mathml(expr, printer="presentation", mat_delim="[")
    for entity, char in _ENTITIES.items():  # HTML entity names are not XML: write the characters
        text = text.replace(entity, char)
    return _DOT.sub("<mover><mi>q</mi><mo>˙</mo></mover>", text)


def _math(body: str, display: bool = True) -> str:
    mode = " display='block'" if display else ""
    return f"<math xmlns='http://www.w3.org/1998/Math/MathML'{mode}>{body}</math>"


def _eq(lhs: str, rhs: Any) -> str:
    return _math(f"<mrow>{lhs}<mo>=</mo>{rhs if isinstance(rhs, str) else to_mathml(rhs)}</mrow>")


def _sub(base: str, index: str) -> str:
    return f"<msub><mi>{base}</mi><mrow><mn>{index}</mn></mrow></msub>"


@dataclass(frozen=True)
class MathBlock:
    """One titled group of typeset equations (each a ``<math>`` element)."""

    title: str
    note: str
    equations: tuple[str, ...]


def kinematics_symbolic(n: int) -> dict[str, Any]:
    """Symbolic transforms, forward kinematics and Jacobian of the ``n``-joint planar arm.

    Returns
    -------
    dict
        ``transforms`` (list of 4 x 4 ``T_{i-1,i}``, the last one ``T_{N,E} = Trans_x(l_N)``), ``T0E``
        (4 x 4, folded to absolute angles), ``fk`` (2 x 1, m), ``J`` (2 x n, m/rad), ``q``, ``l``.

    Examples
    --------
    >>> k = kinematics_symbolic(2)
    >>> k["fk"][0]
    l_1*cos(q_1) + l_2*cos(q_1 + q_2)
    >>> k["J"].shape
    (2, 2)
    """
    sd = derive(n)
    q, l = sd.q, sd.l
    theta = [sp.Add(*q[: i + 1]) for i in range(n)]

    def link(qi: Any, shift: Any) -> Any:
        c, s = sp.cos(qi), sp.sin(qi)
        return sp.Matrix([[c, -s, 0, shift], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])

    transforms = [link(q[i], l[i - 1] if i else 0) for i in range(n)]
    transforms.append(sp.Matrix([[1, 0, 0, l[-1]], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]))
    total = sp.eye(4)
    for i, T in enumerate(transforms):
        total = total * T
        if i < n:
            folded = [theta[i - 1], q[i]] if i else [q[i]]
            total = total.applyfunc(lambda e, a=folded: fold(e, a))
    fk = sp.Matrix([total[0, 3], total[1, 3]])
    J = fk.jacobian(sp.Matrix(q)).applyfunc(sp.expand)
    return {"transforms": transforms, "T0E": total, "fk": fk, "J": J, "q": q, "l": l}


def _grouped(expr: Any) -> str:
    terms = grouped_terms(expr)
    if not terms:
        return "<mn>0</mn>"
    parts = [to_mathml(t) for t in terms]
    return "<mrow>" + "<mo>+</mo>".join(parts) + "</mrow>"


def _entries(name: str, mat: Any, *, symmetric: bool = False, vector: bool = False) -> tuple[str, ...]:
    out = []
    rows, cols = mat.shape
    for i in range(rows):
        for j in range(cols):
            if symmetric and j < i:
                continue
            idx = f"{i + 1}" if vector else f"{i + 1}{j + 1}"
            out.append(_eq(_sub(name, idx), _grouped(mat[i, j])))
    return tuple(out)


def study_mathml(n: int) -> list[MathBlock]:
    """The study's questions 2, 3 and 8 typeset: transforms, FK, Jacobian, then M, C, G entry by entry.

    Parameters
    ----------
    n : int
        Number of joints.

    Returns
    -------
    list of MathBlock

    Examples
    --------
    >>> blocks = study_mathml(2)
    >>> [b.title.split(" ")[0] for b in blocks]
    ['Homogeneous', 'Forward', 'Jacobian', 'Mass', 'Coriolis', 'Gravity']
    >>> all(e.startswith("<math") for b in blocks for e in b.equations)
    True
    """
    k = kinematics_symbolic(n)
    sd = derive(n)
    tr = []
    for i, T in enumerate(k["transforms"]):
        lhs = f"<msub><mi>T</mi><mrow><mn>{i}</mn><mo>,</mo><mn>{i + 1}</mn></mrow></msub>" if i < n else \
            f"<msub><mi>T</mi><mrow><mn>{n}</mn><mo>,</mo><mi>E</mi></mrow></msub>"
        tr.append(_eq(lhs, T))
    fk_lhs = "<mrow><mi>r</mi><mo>=</mo><mi>f</mi><mo>(</mo><mi>q</mi><mo>)</mo></mrow>"
    j_lhs = "<mrow><mi>J</mi><mo>(</mo><mi>q</mi><mo>)</mo><mo>=</mo><mfrac><mrow><mo>∂</mo><mi>f</mi></mrow>" \
            "<mrow><mo>∂</mo><mi>q</mi></mrow></mfrac></mrow>"
    blocks = [
        MathBlock("Homogeneous transforms (question 2)",
                  f"T_(i-1,i) = Trans_x(l_(i-1)) Rot_z(q_i); the tool frame T_(N,E) = Trans_x(l_N); T_0E = "
                  f"T_01 ... T_({n - 1},{n}) T_({n},E).", tuple(tr)),
        MathBlock("Forward kinematics (question 2)", "the translation of T_0E: the tip position in the plane (m).",
                  (_eq(fk_lhs, k["fk"]),)),
        MathBlock("Jacobian (question 3)", f"2 x {n}: rows x, y; columns the joints (m/rad).",
                  (_eq(j_lhs, k["J"]),)),
        MathBlock("Mass matrix M(q) (question 8)",
                  "M = d²T/dq̇², symmetric: the upper triangle (kg m²); l_i lengths, m_i masses, c_i CoM "
                  "distance from joint i, I_i inertia about the CoM.",
                  _entries("M", sd.M, symmetric=True)),
        MathBlock("Coriolis and centrifugal matrix C(q, q̇) (question 8)",
                  "Christoffel symbols C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k (kg m²/s).",
                  _entries("C", sd.C)),
        MathBlock("Gravity vector G(q) (question 8)", "G = ∂U/∂q with U = −Σ m_i g·p_ci (N m).",
                  _entries("G", sd.G, vector=True)),
    ]
    return blocks
