"""What is timed on peintre's side: its public functions, its kernels from an njit loop, the compiled
closed loop, the batch, the task-space circle.

Everything here is looked up at call time, so a piece of peintre that is not there yet (or renamed)
turns into a "not available" cell of the table instead of a crash.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from peintre._kernels import fk_k, forward_dynamics_k, inverse_dynamics_k, jac_k, mass_k

__all__ = [
    "public",
    "public_calls",
    "kernel_per_call",
    "closed_loop",
    "batch",
    "batch_starts",
    "circle_runs",
]


def public_calls(arm, q, qd, qdd, tau) -> dict[str, Callable[[], object] | str]:  # noqa: ANN001
    """``{name: zero-argument callable}`` of peintre's public functions (or the reason it is missing)."""
    wanted = {
        "fk": ("forward_kinematics", (arm, q)),
        "jacobian": ("jacobian", (arm, q)),
        "mass": ("mass_matrix", (arm, q)),
        "rnea": ("inverse_dynamics", (arm, q, qd, qdd)),
        "fd": ("forward_dynamics", (arm, q, qd, tau)),
    }
    out: dict[str, Callable[[], object] | str] = {}
    for key, (fname, args) in wanted.items():
        try:
            fn = public(fname)
        except AttributeError as exc:
            out[key] = str(exc)
        else:
            out[key] = lambda fn=fn, args=args: fn(*args)
    return out


def public(name: str) -> Callable:
    """``peintre.<name>``, else ``peintre.kinematics.<name>`` / ``peintre.dynamics.<name>``."""
    import importlib

    import peintre

    fn = getattr(peintre, name, None)
    for module in ("peintre.kinematics", "peintre.dynamics"):
        if fn is not None:
            break
        try:
            fn = getattr(importlib.import_module(module), name, None)
        except ImportError:
            continue
    if fn is None:
        raise AttributeError(f"peintre.{name} missing")
    return fn


# ------------------------------------------------------------------- kernels from an njit loop
# Each loop calls the kernel ``reps`` times on a state nudged by 1e-12 per call (so that nothing can be
# hoisted out of the loop) and returns a checksum; the nudge costs one add per call.
@njit(cache=True)
def _loop_fk(P, q, reps):  # noqa: ANN001, ANN202
    out = np.empty(2)
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        fk_k(P, q, out)
        s += out[0]
    return s


@njit(cache=True)
def _loop_jac(P, q, reps):  # noqa: ANN001, ANN202
    out = np.empty((2, q.shape[0]))
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        jac_k(P, q, out)
        s += out[0, 0]
    return s


@njit(cache=True)
def _loop_mass(P, q, reps):  # noqa: ANN001, ANN202
    n = q.shape[0]
    out = np.empty((n, n))
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        mass_k(P, q, out)
        s += out[n - 1, 0]
    return s


@njit(cache=True)
def _loop_rnea(P, q, qd, qdd, reps):  # noqa: ANN001, ANN202
    out = np.empty(q.shape[0])
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        inverse_dynamics_k(P, q, qd, qdd, out)
        s += out[0]
    return s


@njit(cache=True)
def _loop_fd(P, q, qd, tau, reps):  # noqa: ANN001, ANN202
    n = q.shape[0]
    work = np.empty((n, n + 1))
    out = np.empty(n)
    s = 0.0
    for _ in range(reps):
        q[0] += 1e-12
        forward_dynamics_k(P, q, qd, tau, work, out)
        s += out[0]
    return s


def kernel_per_call(arm, q, qd, qdd, tau, *, reps: int = 200_000, repeat: int = 5) -> dict[str, float]:  # noqa: ANN001
    """Median seconds per kernel call from inside an njit loop, per quantity."""
    import time

    from peintre._kernels import pack_arm

    P = pack_arm(arm)
    loops = {
        "fk": lambda r: _loop_fk(P, q.copy(), r),
        "jacobian": lambda r: _loop_jac(P, q.copy(), r),
        "mass": lambda r: _loop_mass(P, q.copy(), r),
        "rnea": lambda r: _loop_rnea(P, q.copy(), qd, qdd, r),
        "fd": lambda r: _loop_fd(P, q.copy(), qd, tau, r),
    }
    out = {}
    for key, fn in loops.items():
        fn(10)  # compile or load
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn(reps)
            runs.append((time.perf_counter() - t0) / reps)
        out[key] = float(np.median(runs))
    return out


# ------------------------------------------------------------------------- closed loop, batch
def controller(spec):  # noqa: ANN001, ANN201
    """peintre's computed-torque controller on the spec's quintic with its gains."""
    from peintre.control import ComputedTorque

    return ComputedTorque(spec.spline(), gains=(spec.kp, spec.kd))


def _simulate():  # noqa: ANN202
    import peintre

    fn = getattr(peintre, "simulate", None)
    if fn is None or not callable(fn):
        from peintre.simulation.closed_loop import simulate as fn
    return fn


def _simulate_batch():  # noqa: ANN202
    import peintre

    fn = getattr(peintre, "simulate_batch", None)
    if fn is None:
        from peintre.simulation.closed_loop import simulate_batch as fn
    return fn


def closed_loop(arm, spec, duration: float | None = None):  # noqa: ANN001, ANN201
    """``peintre.simulate`` of the closed-loop task (a Result)."""
    simulate = _simulate()
    return simulate(
        arm,
        spec.q0(),
        None,
        spec.duration if duration is None else duration,
        dt=spec.dt,
        controller=controller(spec),
        integrator="rk4",
        control_dt=spec.dt,
    )


def batch_starts(n: int, size: int, *, spread: float = 0.3, seed: int = 3) -> np.ndarray:
    """``size`` scattered starts ``q0 ~ U(-spread, spread)^N`` (rad) around the reference start 0."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-spread, spread, (size, n))


def batch(arm, spec, q0s, duration: float, *, record_every: int = 1):  # noqa: ANN001, ANN201
    """``peintre.simulate_batch`` of the closed loop from the starts ``q0s`` (B, N)."""
    simulate_batch = _simulate_batch()
    return simulate_batch(
        arm,
        q0s,
        None,
        duration,
        controller=controller(spec),
        dt=spec.dt,
        integrator="rk4",
        control_dt=spec.dt,
        record_every=record_every,
    )


# --------------------------------------------------------------------------- task-space circle
def circle_runs() -> dict[str, Callable[[], object]]:
    """Zero-argument callables running the task-space one-layer circle (one turn, 10 s at 1 kHz).

    ``"experiment"``: the registered ``task-space-one-layer`` experiment (simulation and metrics, no
    figures), when it exists; ``"simulate"``: the same task from the public API (the study's circle,
    ``TaskSpaceOneLayer`` with its default gains, RK4 at 1 kHz, from a start on the circle).
    """
    import peintre
    from peintre.control import TaskSpaceOneLayer

    arm = peintre.PlanarArm.default()
    runs: dict[str, Callable[[], object]] = {}
    try:
        from peintre.experiments.registry import get

        exp = get("task-space-one-layer")
    except Exception:  # noqa: BLE001  (not there yet)
        pass
    else:
        runs["experiment"] = lambda: exp.run(arm)
    circle = _circle()
    ctrl = TaskSpaceOneLayer(circle)
    q0 = _circle_start(arm, circle)
    simulate = _simulate()

    def run():  # noqa: ANN202
        return simulate(arm, q0, None, 10.0, dt=1e-3, controller=ctrl, integrator="rk4", control_dt=1e-3)

    runs["simulate"] = run
    return runs


def _circle():  # noqa: ANN202
    import peintre

    return peintre.Circle()  # the study's circle: centre (0.5, 0.5), R = 0.5, one turn in 10 s


def _circle_start(arm, circle) -> np.ndarray:  # noqa: ANN001
    """A start configuration on the circle (damped least squares from a bent arm)."""
    import peintre

    target = circle.evaluate(np.array([0.0]))[0][0]
    q = np.array([0.3, 0.6, 0.6, 0.6])
    for _ in range(200):
        e = target - peintre.forward_kinematics(arm, q)
        J = peintre.jacobian(arm, q)
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(2), e)
    return q
