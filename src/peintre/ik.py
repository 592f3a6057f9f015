"""Position-level inverse kinematics: :func:`solve_ik` and its frozen :class:`IKResult`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._kernels import linalg as RK
from ._kernels import packed
from ._kernels.objectives import fk_jac
from ._validate import finite_vector, joint_array
from .errors import ArgumentTypeError, ConfigError
from .model import PlanarArm
from .tasks.end_effector import wrap_angle

__all__ = ["IKResult", "solve_ik", "workspace_radii", "IK_STATUSES"]

IK_STATUSES = ("converged", "max_iter", "unreachable", "limits")


@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of :func:`solve_ik`.

    Parameters
    ----------
    status : {"converged", "max_iter", "unreachable", "limits"}
        ``converged``: within tolerance; ``max_iter``: reachable but the iterations ran out;
        ``unreachable``: the target lies outside the workspace (``q`` is the closest pose found);
        ``limits``: the joint limits stop the arm short of the target (see ``joint``).
    success : bool
        True only when ``status == "converged"``.
    q : ndarray, shape (N,)
        Last configuration (rad), inside the limits when they were honoured.
    error : float
        Final position error ``||p_d - f(q)||`` (m).
    iterations : int
        Steps taken.
    message : str
        What happened, in words.
    joint : int or None
        For ``status == "limits"``: index (0-based) of the joint held at a limit.
    angle_error : float
        Final orientation error (rad), 0 for a position target.
    history : ndarray, shape (iterations + 1,)
        Error norm (position and angle together) before each step and at the end.
    iterates : ndarray, shape (iterations + 1, N)
        Every configuration visited, starting from the (possibly clipped) start.
    warnings : tuple of str
        E.g. a start outside the limits that was moved inside.
    """

    status: str
    success: bool
    q: np.ndarray
    error: float
    iterations: int
    message: str
    joint: int | None = None
    angle_error: float = 0.0
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterates: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    warnings: tuple[str, ...] = ()


def workspace_radii(lengths: Any) -> tuple[float, float]:
    """Inner and outer radius of the annulus a planar chain of these link lengths can reach (m).

    Notes
    -----
    Outer: ``sum l_i``; inner: ``max(0, 2 max l_i - sum l_i)`` (the longest link folded back on the others).

    Examples
    --------
    >>> workspace_radii([0.8, 0.6, 0.4, 0.2])
    (0.0, 2.0)
    >>> workspace_radii([1.0, 0.3])
    (0.7, 1.3)
    """
    la = np.asarray(lengths, dtype=float)
    total = float(la.sum())
    return max(0.0, 2.0 * float(la.max()) - total) if la.size else 0.0, total


def _joint_angles(arm: PlanarArm, theta: np.ndarray) -> np.ndarray:
    """The joint angles that give the absolute link angles ``theta``: ``q_i = s_i (theta_i - theta_{i-1} - o_i)``."""
    if arm.is_reference_form:
        return np.diff(np.concatenate([[0.0], theta]))
    return arm.axis_sign * (np.diff(np.concatenate([[arm.base_angle], theta])) - arm.offsets)


def _reachable(arm: PlanarArm, target: np.ndarray, tol: float) -> tuple[bool, str]:
    base = arm.base_position
    if target.shape[0] == 2:
        d = float(np.hypot(*(target - base)))
        lo, hi = workspace_radii(arm.lengths)
        if d > hi + tol:
            return False, f"the target is {d:.6g} m from the base, beyond the reach {hi:.6g} m"
        if d < lo - tol:
            return False, f"the target is {d:.6g} m from the base, inside the unreachable disc of radius {lo:.6g} m"
        return True, ""
    phi = target[2]
    wrist = target[:2] - base - arm.lengths[-1] * np.array([math.cos(phi), math.sin(phi)])
    d = float(np.hypot(*wrist))
    lo, hi = workspace_radii(arm.lengths[:-1]) if arm.n > 1 else (0.0, 0.0)
    if d > hi + tol or d < lo - tol:
        return False, (f"with the tip angle {phi:.6g} rad the wrist point lies {d:.6g} m from the base, "
                       f"outside the annulus [{lo:.6g}, {hi:.6g}] m the other links reach")
    return True, ""


def solve_ik(
    arm: PlanarArm,
    target: Any,
    q0: Any,
    *,
    gain: float = 1.0,
    tol: float = 1e-6,
    angle_tol: float = 1e-6,
    max_iter: int = 200,
    damping: float = 0.05,
    epsilon: float = 0.05,
    limits: bool = False,
) -> IKResult:
    """Find joint angles that put the tip at ``target``, iterating damped Newton steps.

    Parameters
    ----------
    arm : PlanarArm
    target : array_like, shape (2,) or (3,)
        Tip position ``(x, y)`` (m), or pose ``(x, y, phi)`` with the tip angle (rad).
    q0 : array_like, shape (N,)
        Initial guess (rad).
    gain : float, optional
        Step gain ``alpha = K dt`` in (0, 2): near convergence the error shrinks by ``1 - alpha`` per
        step (1: Newton's method). Default 1.
    tol, angle_tol : float, optional
        Position (m) and angle (rad) tolerances. Default 1e-6.
    max_iter : int, optional
        Most steps. Default 200.
    damping, epsilon : float, optional
        Variable damped least squares: ``lambda`` rises to ``damping`` as ``sigma_min`` falls below
        ``epsilon`` (no damping away from singularities). Defaults 0.05, 0.05.
    limits : bool, optional
        Honour the arm's joint limits: every iterate stays inside them, a joint held at a limit
        leaves the step to the others. A start outside the limits is moved inside (a documented choice,
        reported in ``warnings``). Default False.

    Returns
    -------
    IKResult
        Never ``success=True`` for a target outside the workspace (``status="unreachable"``); ``q`` is then
        the closest pose visited: for a target beyond the reach the arm starts (and ends) stretched toward
        it, for one inside the unreachable inner disc folded with its longest link toward it.

    Notes
    -----
    ``q_{k+1} = q_k + alpha J*(q_k) e_k``, ``e = x_d - x(q)``, ``J* = J^T (J J^T + lambda^2 I)^-1``;
    the linearised error obeys ``e_{k+1} = (1 - alpha) e_k``.

    Examples
    --------
    >>> from peintre import PlanarArm, forward_kinematics
    >>> arm = PlanarArm.default()
    >>> res = solve_ik(arm, [0.5, 0.0], [0.5, 0.5, 0.5, 0.5])
    >>> res.status, res.success, res.error < 1e-6
    ('converged', True, True)
    >>> solve_ik(arm, [3.0, 0.0], [0.5, 0.5, 0.5, 0.5]).status
    'unreachable'
    """
    if not isinstance(arm, PlanarArm):
        raise ArgumentTypeError(f"expected a PlanarArm, got {type(arm).__name__}", key="arm", value=arm)
    n = arm.n
    tgt = finite_vector(target, None, "target")
    if tgt.shape[0] not in (2, 3):
        raise ConfigError(f"expected (x, y) or (x, y, phi), got {tgt.shape[0]} values", key="target", value=target)
    q = joint_array(q0, n, "q0").astype(float).reshape(n).copy()
    if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not (0 < gain < 2):
        raise ConfigError(
            f"expected 0 < gain < 2 (gain = K dt; at 2 or more the iteration e <- (1 - gain) e diverges), "
            f"got {gain!r}", key="gain", value=gain)
    for key, val in (("tol", tol), ("angle_tol", angle_tol), ("damping", damping), ("epsilon", epsilon)):
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not (val > 0 and math.isfinite(val)):
            raise ConfigError(f"expected a positive number, got {val!r}", key=key, value=val)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 0:
        raise ConfigError(f"expected a non-negative integer, got {max_iter!r}", key="max_iter", value=max_iter)
    m = tgt.shape[0]
    lo = arm.q_min.copy() if limits else np.full(n, -np.inf)
    hi = arm.q_max.copy() if limits else np.full(n, np.inf)
    warnings: list[str] = []
    outside = np.nonzero((q < lo) | (q > hi))[0]
    if outside.size:
        i = int(outside[0])
        warnings.append(f"q0[{i}] = {q[i]:.6g} rad was outside its limits [{lo[i]:.6g}, {hi[i]:.6g}]; "
                        "the start was moved inside")
        q = np.clip(q, lo, hi)
    reachable, why = _reachable(arm, tgt, tol)
    rel = tgt[:2] - arm.base_position
    if not reachable and m == 2 and np.hypot(*rel) > arm.reach:
        # The closest pose: stretched toward the target (within the limits when they apply).
        stretched = _joint_angles(arm, np.full(n, math.atan2(rel[1], rel[0])))
        if np.all((stretched >= lo) & (stretched <= hi)):
            q = stretched
    elif not reachable and m == 2:
        # Inside the unreachable disc: the closest pose points the longest link at the target and folds the
        # others back along it (the tip then lies at the inner radius, straight toward the target).
        phi = math.atan2(rel[1], rel[0])
        theta = np.full(n, phi + math.pi)
        theta[int(np.argmax(arm.lengths))] = phi
        folded = _joint_angles(arm, theta)
        if np.all((folded >= lo) & (folded <= hi)):
            q = folded

    def err(qv: np.ndarray) -> np.ndarray:
        x, _ = fk_jac(packed(arm), qv)
        e = tgt - x[:m]
        if m == 3:
            e[2] = float(wrap_angle(e[2]))
        return e

    def blocked(qv: np.ndarray, ev: np.ndarray) -> np.ndarray:
        """How hard the error gradient pushes each joint held at a limit outward (0 if it does not)."""
        _, Jf = fk_jac(packed(arm), qv)
        g = Jf[:m].T @ ev  # descent direction of ||e||^2 / 2
        return np.where(qv >= hi, np.maximum(g, 0.0), 0.0) + np.where(qv <= lo, np.maximum(-g, 0.0), 0.0)

    history = []
    iterates = [q.copy()]
    e = err(q)
    stall = 0
    status = ""
    for it in range(max_iter + 1):
        history.append(float(np.linalg.norm(e)))
        pos_ok = float(np.linalg.norm(e[:2])) <= tol
        ang_ok = m == 2 or abs(e[2]) <= angle_tol
        if pos_ok and ang_ok:
            status = "converged"
            break
        if it == max_iter:
            break
        _, Jfull = fk_jac(packed(arm), q)
        J = Jfull[:m]
        free = np.ones(n, dtype=bool)
        dq = np.zeros(n)
        for _ in range(n + 1):
            dq = np.zeros(n)
            if free.any():
                Jf = np.ascontiguousarray(J[:, free])
                U, s, V = RK.svd_small(Jf)
                lam = RK.damping_for(damping, epsilon, s[-1])
                X = RK.inverse_from_svd(U, s, V, lam, 1e-12 * max(s[0], 1e-300))
                dq[free] = gain * (X @ e)
            push = free & (((q <= lo) & (dq < 0)) | ((q >= hi) & (dq > 0)))
            if not push.any():
                break
            free &= ~push
        q_new = np.clip(q + dq, lo, hi)
        e_new = err(q_new)
        if np.linalg.norm(e_new) >= history[-1] * (1 - 1e-12):
            stall += 1
        else:
            stall = 0
        q, e = q_new, e_new
        iterates.append(q.copy())
        if stall >= 10:
            break
    steps = len(iterates) - 1
    if len(history) < steps + 1:
        history.append(float(np.linalg.norm(e)))
    history = history[: steps + 1]
    if not reachable and status != "converged":
        q = iterates[int(np.argmin(history))].copy()  # the closest pose visited, not the last one
        e = err(q)
    pos_err = float(np.linalg.norm(e[:2]))
    ang_err = float(abs(e[2])) if m == 3 else 0.0
    joint = None
    if status == "converged":
        message = f"converged in {steps} steps: error {pos_err:.3g} m"
    elif not reachable:
        status = "unreachable"
        message = f"unreachable: {why}; closest pose found is {pos_err:.6g} m away"
    elif limits and blocked(q, e).any():
        status = "limits"
        push = blocked(q, e)
        joint = int(np.argmax(push))
        side = "upper" if q[joint] >= hi[joint] else "lower"
        limit = hi[joint] if side == "upper" else lo[joint]
        message = (f"joint {joint} (q{joint + 1}) is held at its {side} limit {limit:.6g} rad; the target needs it "
                   f"beyond: error {pos_err:.3g} m after {steps} steps")
    else:
        status = "max_iter"
        message = f"not converged after {steps} steps: error {pos_err:.3g} m (tolerance {tol:g} m)"
        if stall >= 10:
            smin = float(RK.svd_small(np.ascontiguousarray(fk_jac(packed(arm), q)[1][:m]))[1][-1])
            message += (f"; the iteration stalled (sigma_min of J = {smin:.3g} m: at a singular pose J^T e can "
                        "vanish, e.g. the stretched arm aiming at the base); start from another pose")
    q_out = q.copy()
    q_out.setflags(write=False)
    hist = np.array(history)
    hist.setflags(write=False)
    its = np.array(iterates)
    its.setflags(write=False)
    return IKResult(status=status, success=status == "converged", q=q_out, error=pos_err, iterations=steps,
                    message=message, joint=joint, angle_error=ang_err, history=hist, iterates=its,
                    warnings=tuple(warnings))
