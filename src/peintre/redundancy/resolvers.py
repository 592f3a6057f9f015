"""Redundancy resolvers: pure linear algebra on a stack of levels ``(J_k, v_k)``.

Each resolver maps levels (highest priority first) and an optional null-space velocity ``qd0`` to a
joint velocity and :class:`Diagnostics`. The same call serves the acceleration level
(:meth:`Resolver.resolve_acceleration`): there the levels are ``(J_k, xdd_k - Jdot_k qd)`` and the
null-space term is the damping ``-K_N qd``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._kernels import linalg as K
from .._kernels.codes import ResolveMethod
from ..engine import python_reason
from ..errors import ArgumentTypeError, ConfigError, ShapeError, UnknownNameError
from ..model import value_error
from .linalg import RCOND

# (peintre.redundancy re-exports these names and lists them again in its own __all__)
__all__ = [
    "Inverse",
    "Diagnostics",
    "Resolver",
    "PseudoInverse",
    "NullSpaceProjection",
    "TaskAugmentation",
    "TaskPriority",
    "SingularityRobustPriority",
    "make_resolver",
    "RESOLVERS",
]


@dataclass(frozen=True)
class Inverse:
    """How a level is inverted: Moore-Penrose, constant damping, or damping rising near singularities.

    Parameters
    ----------
    damping : float, optional
        ``lambda`` (task units: m for a position, rad for a joint), or ``lambda_max`` when
        ``epsilon > 0``. Default 0: the exact pseudo-inverse.
    epsilon : float, optional
        If > 0, variable damping: ``lambda^2 = damping^2 (1 - (sigma_min / epsilon)^2)`` when
        ``sigma_min < epsilon``, else 0. Default 0 (constant damping).

    Examples
    --------
    >>> Inverse.variable(0.05, 0.1)
    Inverse(damping=0.05, epsilon=0.1)
    >>> Inverse().kind
    'pinv'
    """

    damping: float = 0.0
    epsilon: float = 0.0

    def __post_init__(self) -> None:
        for key in ("damping", "epsilon"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise value_error(v)(f"expected a non-negative finite number, got {v!r}", key=key, value=v)
        if self.epsilon > 0 and self.damping == 0:
            raise ConfigError("variable damping (epsilon > 0) needs damping (lambda_max) > 0", key="damping")

    @classmethod
    def pinv(cls) -> Inverse:
        """The exact Moore-Penrose pseudo-inverse."""
        return cls()

    @classmethod
    def dls(cls, damping: float) -> Inverse:
        """Damped least squares with constant ``lambda = damping``."""
        return cls(float(damping), 0.0)

    @classmethod
    def variable(cls, lambda_max: float, epsilon: float) -> Inverse:
        """Damped least squares whose damping rises from 0 (at ``sigma_min = epsilon``) to ``lambda_max``."""
        return cls(float(lambda_max), float(epsilon))

    @property
    def kind(self) -> str:
        """``"pinv"``, ``"dls"`` or ``"variable-dls"``."""
        if self.damping == 0:
            return "pinv"
        return "variable-dls" if self.epsilon > 0 else "dls"


@dataclass(frozen=True)
class Diagnostics:
    """What a resolution step did, for each level and each matrix inverted.

    Parameters
    ----------
    method : str
        Resolver name.
    residuals : tuple of float
        ``||J_k qd - v_k||`` for each level (task units per second).
    sigma_min : tuple of float
        Smallest singular value of the matrix inverted for each level (the augmented method inverts one
        matrix, repeated for every level): ``J_k P_{k-1}`` for task priority, ``J_k`` for the
        singularity-robust form, ``J_A`` for augmentation.
    rank : tuple of int
        Numerical rank of each of those matrices.
    damping : tuple of float
        ``lambda`` used for each inversion (0 for the exact pseudo-inverse).
    cond : tuple of float
        Condition number of each matrix inverted (inf when rank deficient).
    warnings : tuple of str
        Algorithmic singularities met and what was done about them.
    """

    method: str
    residuals: tuple[float, ...]
    sigma_min: tuple[float, ...]
    rank: tuple[int, ...]
    damping: tuple[float, ...]
    cond: tuple[float, ...]
    warnings: tuple[str, ...] = field(default=())

    def as_array(self, n_levels: int) -> np.ndarray:
        """The raw diagnostics array (L, 6) of :meth:`Resolver.velocity` (a one-matrix method repeats its row).

        Examples
        --------
        >>> d = Diagnostics("m", (0.0, 0.5), (1.0,), (2,), (0.0,), (1.0,))
        >>> d.as_array(2)[:, :5].tolist()
        [[0.0, 1.0, 2.0, 0.0, 1.0], [0.5, 1.0, 2.0, 0.0, 1.0]]
        """
        out = np.zeros((n_levels, K.N_DIAG))
        for col, values in ((K.D_RESIDUAL, self.residuals), (K.D_SIGMA, self.sigma_min), (K.D_RANK, self.rank),
                            (K.D_DAMPING, self.damping), (K.D_COND, self.cond)):
            v = np.asarray(values, dtype=float).reshape(-1)
            out[:, col] = v if v.shape[0] == n_levels else v[:1]
        return out

    @property
    def worst_sigma_min(self) -> float:
        """The smallest singular value over all inversions."""
        return float(min(self.sigma_min))

    @property
    def worst_cond(self) -> float:
        """The largest condition number over all inversions."""
        return float(max(self.cond))


def _stack(levels: Sequence[Any], n: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate and stack levels ``(J_k, v_k)`` into ``J`` (m, n), ``v`` (m,), ``starts`` (L + 1,)."""
    if isinstance(levels, tuple) and len(levels) == 2 and np.ndim(levels[0]) == 2:
        levels = [levels]
    if len(levels) == 0:
        raise ShapeError("levels: expected at least one level (J, v), got none")
    Js, vs, starts = [], [], [0]
    for k, lev in enumerate(levels):
        try:
            Jk, vk = lev
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"levels[{k}]: expected a pair (J, v), got {lev!r}") from exc
        Jk = np.atleast_2d(np.asarray(Jk, dtype=float))
        vk = np.atleast_1d(np.asarray(vk, dtype=float))
        if Jk.ndim != 2 or vk.ndim != 1 or vk.shape[0] != Jk.shape[0]:
            raise ShapeError(
                f"levels[{k}]: expected J of shape (m, N) and v of shape (m,), got {Jk.shape} and {vk.shape}"
            )
        if n is None:
            n = Jk.shape[1]
        if Jk.shape[1] != n:
            raise ShapeError(f"levels[{k}]: expected {n} columns (one per joint), got {Jk.shape[1]}")
        if not (np.all(np.isfinite(Jk)) and np.all(np.isfinite(vk))):
            raise ShapeError(f"levels[{k}]: holds a non-finite value")
        Js.append(Jk)
        vs.append(vk)
        starts.append(starts[-1] + Jk.shape[0])
    return np.ascontiguousarray(np.vstack(Js)), np.concatenate(vs), np.array(starts, dtype=np.int64)


class Resolver:
    """Base of the resolvers: ``resolve(levels, qd0=None) -> (qd, Diagnostics)``.

    Subclasses set the method code, the inverse of level 1 and of the lower levels, and what the
    augmented method does at an algorithmic singularity. ``rcond`` is the relative rank cut-off
    (relative to the norm of each level's own Jacobian).
    """

    name = "resolver"
    _method = ResolveMethod.AUGMENTED
    max_levels: int | None = None
    #: The methods the compiled form stands for: a subclass overriding one of them runs in Python.
    MATHS = ("velocity", "resolve", "resolve_acceleration")

    def __init__(self, inverse: Inverse | None = None, *, lower: Inverse | None = None, rcond: float = RCOND):
        self.inverse = inverse if inverse is not None else Inverse()
        self.lower = lower if lower is not None else self.inverse
        for key, inv in (("inverse", self.inverse), ("lower", self.lower)):
            if not isinstance(inv, Inverse):
                raise ArgumentTypeError(f"expected an Inverse, got {inv!r}", key=key, value=inv)
        if not (isinstance(rcond, (int, float)) and 0 < rcond < 1):
            raise ConfigError(f"expected 0 < rcond < 1, got {rcond!r}", key="rcond", value=rcond)
        self.rcond = float(rcond)
        self.warn_cond = math.inf
        self.switch_to_dls = False
        self.fallback_damping = 0.0

    # -- the compiled form ----------------------------------------------------------------------
    def compiled_form(self, n_levels: int) -> tuple[int, np.ndarray, np.ndarray, float, float, float] | None:
        """The parameters the compiled loops run (:meth:`kernel_params`), or None without a compiled form.

        A subclass that overrides :meth:`velocity`, :meth:`resolve` or :meth:`resolve_acceleration` without
        declaring a ``compiled_form`` of its own has none (see :mod:`peintre.engine`): it runs in Python.

        Examples
        --------
        >>> class Frozen(PseudoInverse):
        ...     def velocity(self, levels, *, qd0=None):
        ...         return np.zeros(2), np.zeros((1, 6))
        >>> PseudoInverse().compiled_form(1)[0] == Frozen().kernel_params(1)[0], Frozen().compiled_form(1)
        (True, None)
        """
        return None if self.engine_reason() else self.kernel_params(n_levels)

    def engine_reason(self) -> str | None:
        """Why this resolver runs in Python (e.g. ``"FreezeJoint overrides velocity()"``), or None."""
        return python_reason(self, self.MATHS)

    # -- the arrays the compiled kernel needs ----------------------------------------------------
    def kernel_params(self, n_levels: int) -> tuple[int, np.ndarray, np.ndarray, float, float, float]:
        """``(method, lam (L,), eps (L,), rcond, switch_cond, switch_lam)`` for the compiled kernel."""
        self.check_levels(n_levels)
        lam = np.array([self.inverse.damping] + [self.lower.damping] * (n_levels - 1), dtype=float)
        eps = np.array([self.inverse.epsilon] + [self.lower.epsilon] * (n_levels - 1), dtype=float)
        switch = self.warn_cond if self.switch_to_dls else math.inf
        return int(self._method), lam, eps, self.rcond, switch, float(self.fallback_damping)

    def check_levels(self, n_levels: int) -> None:
        """Raise a :class:`ConfigError` if this resolver cannot take ``n_levels`` levels."""
        if self.max_levels is not None and n_levels > self.max_levels:
            raise ConfigError(
                f"the {self.name} resolver takes {self.max_levels} level, got {n_levels}; "
                "use TaskAugmentation or TaskPriority for several tasks",
                key="tasks",
            )

    def _prepare_qd0(self, qd0: Any, n: int) -> np.ndarray:
        if qd0 is None:
            return np.zeros(n)
        a = np.asarray(qd0, dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ShapeError(f"qd0: expected a finite vector of shape ({n},), got {a.shape}")
        return a

    def resolve(self, levels: Sequence[Any], *, qd0: Any = None) -> tuple[np.ndarray, Diagnostics]:
        """Joint velocity for a stack of levels.

        Parameters
        ----------
        levels : sequence of (J_k, v_k)
            ``J_k`` of shape (m_k, N) and desired task velocity ``v_k`` of shape (m_k,), highest priority
            first. A single pair may be passed as is.
        qd0 : array_like, shape (N,), optional
            Joint velocity projected into the null space left by all levels (e.g. ``-k0 grad H``).

        Returns
        -------
        qd : ndarray, shape (N,)
            Joint velocity (rad/s).
        diagnostics : Diagnostics
            Residuals, smallest singular values, ranks, damping and condition numbers.
        """
        qd, diag = self.velocity(levels, qd0=qd0)
        return qd, self.diagnostics(diag)

    def velocity(self, levels: Sequence[Any], *, qd0: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`resolve`, with the raw diagnostics array (L, 6) instead of :class:`Diagnostics`.

        Columns: residual, sigma_min, rank, damping, cond, switched (see :mod:`peintre.redundancy._kernels`).

        Examples
        --------
        >>> qd, diag = TaskPriority().velocity([([[1.0, 0.0]], [1.0]), ([[0.0, 1.0]], [2.0])])
        >>> qd.tolist(), diag.shape
        ([1.0, 2.0], (2, 6))
        """
        J, v, starts = _stack(levels)
        n_levels = starts.shape[0] - 1
        method, lam, eps, rcond, switch_cond, switch_lam = self.kernel_params(n_levels)
        diag = np.zeros((n_levels, K.N_DIAG))
        qd = K.resolve(J, v, starts, self._prepare_qd0(qd0, J.shape[1]), method, lam, eps, rcond,
                       switch_cond, switch_lam, diag)
        return qd, diag

    def resolve_acceleration(
        self, levels: Sequence[Any], qd: Any, *, null_damping: Any = 1.0, qdd0: Any = None
    ) -> tuple[np.ndarray, Diagnostics]:
        """Joint acceleration for a stack of acceleration-level tasks.

        Parameters
        ----------
        levels : sequence of (J_k, Jdot_qd_k, xdd_k)
            Task Jacobian (m_k, N), the product ``Jdot_k qd`` (m_k,) and the desired task acceleration
            with its feedback ``xdd_k`` (m_k,) (e.g. ``rdd_d + Kd edot + Kp e``).
        qd : array_like, shape (N,)
            Current joint velocity (rad/s).
        null_damping : float or array_like, shape (N,)
            ``K_N`` (1/s): the null-space term ``-K_N qd`` keeps self-motion from drifting.
        qdd0 : array_like, shape (N,), optional
            A further null-space acceleration added to ``-K_N qd``.

        Returns
        -------
        qdd : ndarray, shape (N,)
            Joint acceleration (rad/s^2).
        diagnostics : Diagnostics

        Notes
        -----
        ``qdd = J# (xdd - Jdot qd) + P (-K_N qd)``, and the same recursion as :meth:`resolve` with
        ``v_k = xdd_k - Jdot_k qd`` for several levels.

        Examples
        --------
        >>> J = np.array([[1.0, 1.0]])
        >>> qdd, _ = PseudoInverse().resolve_acceleration([(J, [0.0], [2.0])], [0.5, -0.5], null_damping=1.0)
        >>> qdd.round(12).tolist()
        [0.5, 1.5]
        """
        if isinstance(levels, tuple) and len(levels) == 3 and np.ndim(levels[0]) == 2:
            levels = [levels]
        pairs = []
        for k, lev in enumerate(levels):
            try:
                Jk, jdqd, xdd = lev
            except (TypeError, ValueError) as exc:
                raise ShapeError(f"levels[{k}]: expected a triple (J, Jdot qd, xdd), got {lev!r}") from exc
            pairs.append((Jk, np.atleast_1d(np.asarray(xdd, float)) - np.atleast_1d(np.asarray(jdqd, float))))
        J0 = np.atleast_2d(np.asarray(pairs[0][0], dtype=float)) if pairs else np.zeros((0, 0))
        n = J0.shape[1]
        qda = self._prepare_qd0(qd, n)
        kn = np.asarray(null_damping, dtype=float)
        if kn.shape not in ((), (n,)) or not np.all(np.isfinite(kn)) or np.any(kn < 0):
            raise ConfigError(f"expected a non-negative number or {n} of them, got {null_damping!r}",
                              key="null_damping", value=null_damping)
        z = -kn * qda + (self._prepare_qd0(qdd0, n) if qdd0 is not None else 0.0)
        return self.resolve(pairs, qd0=z)

    # -- diagnostics ----------------------------------------------------------------------------
    def diagnostics(self, diag: np.ndarray) -> Diagnostics:
        """Build :class:`Diagnostics` from the kernel's array (L, 6)."""
        rows = diag[:1] if self._method is ResolveMethod.AUGMENTED else diag
        warnings: list[str] = []
        cond = tuple(float(c) for c in rows[:, K.D_COND])
        if self._method is ResolveMethod.AUGMENTED and cond[0] > self.warn_cond:
            what = "J_A" if diag.shape[0] > 1 else "J"
            msg = (f"algorithmic singularity: cond({what}) = {cond[0]:.3g} > {self.warn_cond:.3g}, "
                   f"sigma_min = {rows[0, K.D_SIGMA]:.3g}")
            if rows[0, K.D_SWITCHED]:
                msg += f"; switched to damped least squares (lambda = {rows[0, K.D_DAMPING]:g})"
            warnings.append(msg)
        return Diagnostics(
            method=self.name,
            residuals=tuple(float(x) for x in diag[:, K.D_RESIDUAL]),
            sigma_min=tuple(float(x) for x in rows[:, K.D_SIGMA]),
            rank=tuple(int(x) for x in rows[:, K.D_RANK]),
            damping=tuple(float(x) for x in rows[:, K.D_DAMPING]),
            cond=cond,
            warnings=tuple(warnings),
        )

    def describe(self) -> dict[str, Any]:
        """Plain parameters (for result metadata)."""
        return {"method": self.name, "inverse": self.inverse.kind, "damping": self.inverse.damping,
                "epsilon": self.inverse.epsilon, "lower_inverse": self.lower.kind,
                "lower_damping": self.lower.damping, "lower_epsilon": self.lower.epsilon,
                "rcond": self.rcond}

    def __repr__(self) -> str:
        return f"{type(self).__name__}(inverse={self.inverse!r}, lower={self.lower!r}, rcond={self.rcond:g})"


class PseudoInverse(Resolver):
    """One task, resolved by the (damped) pseudo-inverse: ``qd = J* v (+ P qd0)``.

    Parameters
    ----------
    inverse : Inverse, optional
        Moore-Penrose (default) or damped least squares.
    rcond : float, optional
        Relative rank cut-off.

    Notes
    -----
    ``qd = J# v`` is the minimum-norm solution of ``J qd = v``; ``P = I - J# J``.

    Examples
    --------
    >>> qd, d = PseudoInverse().resolve(([[1.0, 1.0]], [2.0]))
    >>> qd.tolist(), d.residuals
    ([1.0, 1.0], (0.0,))
    """

    name = "pinv"
    max_levels = 1

    def __init__(self, inverse: Inverse | None = None, *, rcond: float = RCOND):
        super().__init__(inverse, rcond=rcond)


class NullSpaceProjection(PseudoInverse):
    """Pseudo-inverse plus a null-space velocity: ``qd = J* v + (I - J# J) qd0``, ``qd0 = -k0 grad H``.

    The null-space velocity is required: this is gradient projection of an objective.

    Examples
    --------
    >>> qd, _ = NullSpaceProjection().resolve(([[1.0, 0.0]], [1.0]), qd0=[5.0, 2.0])
    >>> qd.tolist()
    [1.0, 2.0]
    """

    name = "nullspace"

    def compiled_form(self, n_levels: int) -> tuple[int, np.ndarray, np.ndarray, float, float, float] | None:
        """As :meth:`Resolver.compiled_form`: this class's :meth:`resolve` only checks that ``qd0`` is given."""
        return super().compiled_form(n_levels)

    def resolve(self, levels: Sequence[Any], *, qd0: Any = None) -> tuple[np.ndarray, Diagnostics]:
        if qd0 is None:
            raise ConfigError("null-space projection needs a null-space velocity qd0 (an objective)", key="qd0")
        return super().resolve(levels, qd0=qd0)


class TaskAugmentation(Resolver):
    """All tasks stacked in one extended Jacobian: ``qd = J_A* [v_1; ...; v_L] + P_A qd0``.

    Parameters
    ----------
    inverse : Inverse, optional
        How ``J_A`` is inverted (default Moore-Penrose).
    warn_cond : float, optional
        Report an algorithmic singularity when ``cond(J_A)`` exceeds it. Default 1e6.
    switch_to_dls : bool, optional
        Above ``warn_cond``, invert with damped least squares (``fallback_damping``) instead of the
        exact pseudo-inverse (only when ``inverse`` is undamped). Default True.
    fallback_damping : float, optional
        ``lambda`` of that fallback. Default 0.01.

    Notes
    -----
    ``J_A = [J_1; ...; J_L]``; when the tasks conflict, ``J_A`` loses rank while every ``J_k`` keeps
    it (an algorithmic singularity) and ``J_A#`` grows like ``1 / sigma_min(J_A)``.

    Examples
    --------
    >>> qd, d = TaskAugmentation().resolve([([[1.0, 0.0]], [1.0]), ([[0.0, 1.0]], [2.0])])
    >>> qd.tolist(), d.cond
    ([1.0, 2.0], (1.0,))
    """

    name = "augmented"

    def __init__(self, inverse: Inverse | None = None, *, warn_cond: float = 1e6, switch_to_dls: bool = True,
                 fallback_damping: float = 0.01, rcond: float = RCOND):
        super().__init__(inverse, rcond=rcond)
        if not (isinstance(warn_cond, (int, float)) and warn_cond > 1):
            raise ConfigError(f"expected a number > 1, got {warn_cond!r}", key="warn_cond", value=warn_cond)
        if not (isinstance(fallback_damping, (int, float)) and fallback_damping > 0):
            raise ConfigError(f"expected a positive number, got {fallback_damping!r}", key="fallback_damping")
        self.warn_cond = float(warn_cond)
        self.switch_to_dls = bool(switch_to_dls)
        self.fallback_damping = float(fallback_damping)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "warn_cond": self.warn_cond, "switch_to_dls": self.switch_to_dls,
                "fallback_damping": self.fallback_damping}


# (TaskPriority and SingularityRobustPriority document the same parameters: numpydoc, each class its own)
class TaskPriority(Resolver):
    """Task priority with any number of levels (Siciliano-Slotine recursion).

    Parameters
    ----------
    inverse : Inverse, optional
        Inverse of level 1 (default Moore-Penrose).
    lower : Inverse, optional
        Inverse of ``J_k P_{k-1}`` for the lower levels (default: as ``inverse``). Damping there never
        disturbs a higher level: the update stays in the range of ``P_{k-1}``.

    Notes
    -----
    ``qd_1 = J_1* v_1``, ``qd_k = qd_{k-1} + (J_k P_{k-1})* (v_k - J_k qd_{k-1})``,
    ``P_k = P_{k-1} - (J_k P_{k-1})# (J_k P_{k-1})`` with ``P_0 = I``; finally ``qd = qd_L + P_L qd0``.

    Examples
    --------
    >>> qd, d = TaskPriority().resolve([([[1.0, 1.0]], [2.0]), ([[1.0, 0.0]], [3.0])])
    >>> qd.round(12).tolist(), d.residuals
    ([3.0, -1.0], (0.0, 0.0))
    """

    name = "priority"
    _method = ResolveMethod.PRIORITY


# (SingularityRobustPriority and TaskPriority document the same parameters: numpydoc, each class its own)
class SingularityRobustPriority(Resolver):
    """Chiaverini's singularity-robust task priority.

    Parameters
    ----------
    inverse : Inverse, optional
        Inverse of level 1 (default Moore-Penrose).
    lower : Inverse, optional
        Inverse of each lower ``J_k`` (default variable damped least squares, ``lambda_max = 0.05``,
        ``epsilon = 0.05``).

    Notes
    -----
    ``qd = J_1* v_1 + P_1 J_2* v_2 + P_2 J_3* v_3 + ... + P_L qd0``, ``P_k`` the projector onto the null
    space of ``[J_1; ...; J_k]``. Lower tasks are no longer compensated for the motion of the higher
    ones (their error is left to their feedback), but no ``(J_k P_{k-1})#`` appears, so the velocity
    stays bounded at algorithmic singularities.

    Examples
    --------
    >>> qd, d = SingularityRobustPriority(lower=Inverse()).resolve([([[1.0, 0.0]], [1.0]), ([[1.0, 1.0]], [3.0])])
    >>> qd.round(12).tolist()
    [1.0, 1.5]
    """

    name = "priority-sr"
    _method = ResolveMethod.ROBUST

    def __init__(self, inverse: Inverse | None = None, *, lower: Inverse | None = None, rcond: float = RCOND):
        super().__init__(inverse, lower=lower if lower is not None else Inverse.variable(0.05, 0.05), rcond=rcond)


RESOLVERS: dict[str, type[Resolver]] = {
    "pinv": PseudoInverse,
    "nullspace": NullSpaceProjection,
    "augmented": TaskAugmentation,
    "priority": TaskPriority,
    "priority-sr": SingularityRobustPriority,
}


def make_resolver(name: str, **options: Any) -> Resolver:
    """A resolver by name (``pinv``, ``nullspace``, ``augmented``, ``priority``, ``priority-sr``).

    Parameters
    ----------
    name : str
        The resolver's name.
    **options
        Keyword arguments of the resolver's constructor (e.g. ``inverse``).

    Returns
    -------
    Resolver

    Examples
    --------
    >>> make_resolver("priority").name
    'priority'
    """
    if name not in RESOLVERS:
        raise UnknownNameError(f"expected one of {', '.join(RESOLVERS)}, got {name!r}", key="method", value=name)
    return RESOLVERS[name](**options)
