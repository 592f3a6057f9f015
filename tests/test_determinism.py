"""Determinism (issue 8 part 2, TESTING I 38): the same inputs and seed give bit-identical outputs.

Compared exactly (``np.array_equal``, NaN equal to NaN): every array of a Result (``t, q, qd, qdd, tau``
and every series), its meta and an experiment's metrics, excluding only the wall-clock timings.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import peintre
from peintre import Circle, JointSpline, PlanarArm, simulate, simulate_batch, simulate_kinematic
from peintre.control import PID, ComputedTorque, PDGravity, TaskSpaceTwoLayer
from peintre.experiments import registry
from peintre.redundancy import Inverse, PseudoInverse, TaskPriority
from peintre.tasks import EndEffectorTask, JointRange, JointTask

ARM = PlanarArm.default()
Q0 = np.array([0.3, 0.5, -0.4, 0.8])
CIRCLE = Circle((0.5, 0.5), 0.5, 1.0)
Q_CIRCLE = peintre.solve_ik(ARM, CIRCLE.evaluate(0.0)[0], [0.3, 0.5, 0.5, 0.5]).q
TIMING = ("wall_time_s", "compile_time_s", "loop_time_s", "robot_steps_per_s")


def same(a: Any, b: Any) -> bool:
    """Exact equality of nested metadata / metrics (floats bitwise, NaN == NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    return a == b


def untimed(meta: Any) -> dict[str, Any]:
    return {k: v for k, v in dict(meta).items() if k not in TIMING and "wall_time" not in k}


def assert_identical(a: peintre.Result, b: peintre.Result) -> None:
    for key in ("t", "q", "qd", "qdd", "tau"):
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None and y is None) or np.array_equal(x, y, equal_nan=True), key
    assert a.series.keys() == b.series.keys()
    for key in a.series:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    assert same(untimed(a.meta), untimed(b.meta))


SPLINE = JointSpline(Q0, [0.1, 0.6, 0.4, 0.2], 0.5)
DYNAMIC = {
    "compiled-pid": lambda: simulate(ARM, Q0, None, 0.5, controller=PID([0.1, 0.6, 0.4, 0.2])),
    "compiled-noise": lambda: simulate(ARM, Q0, None, 0.5, controller=ComputedTorque(SPLINE),
                                       sensor_noise=(1e-3, 1e-2), seed=11),
    "python-noise": lambda: simulate(ARM, Q0, None, 0.5, sensor_noise=(1e-3, 1e-2), seed=5,
                                     controller=lambda t, q, qd: np.array([200, 50, 10, 2.0]) * (0.2 - q) - qd),
    "adaptive-python": lambda: simulate(ARM, Q0, None, 0.2, integrator="dop853",
                                        controller=lambda t, q, qd: np.array([20, 5, 1, 0.2]) * (0.2 - q)),
    "adaptive-pd-gravity": lambda: simulate(ARM, Q0, None, 0.2, integrator="radau", controller=PDGravity(Q0)),
    "two-layer-substeps": lambda: simulate(ARM, Q_CIRCLE, None, 0.5, dt=2.5e-4,
                                           controller=TaskSpaceTwoLayer(CIRCLE)),
}


@pytest.mark.parametrize("name", list(DYNAMIC))
def test_simulate_twice_is_bit_identical(name):
    assert_identical(DYNAMIC[name](), DYNAMIC[name]())


def test_the_noise_seed_matters():
    """The identity above is not vacuous: another seed gives another run."""
    a = simulate(ARM, Q0, None, 0.2, controller=ComputedTorque(SPLINE), sensor_noise=(1e-3, 1e-2), seed=11)
    b = simulate(ARM, Q0, None, 0.2, controller=ComputedTorque(SPLINE), sensor_noise=(1e-3, 1e-2), seed=12)
    assert not np.array_equal(a.q, b.q)


def test_simulate_batch_twice_is_bit_identical_across_threads():
    q0s = Q0 + np.linspace(-0.5, 0.5, 16)[:, None]
    a = simulate_batch(ARM, q0s, None, 0.3, controller=PDGravity(Q0))
    b = simulate_batch(ARM, q0s, None, 0.3, controller=PDGravity(Q0))
    for key in ("t", "q", "qd", "tau", "n_valid", "diverged"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert same(untimed(a.meta), untimed(b.meta))


KINEMATIC = {
    "compiled-priority": dict(tasks=[EndEffectorTask(CIRCLE), JointTask(3, 1.5), JointTask(0, 0.0)],
                              resolver=TaskPriority(), engine="compiled"),
    "python-nullspace": dict(tasks=EndEffectorTask(CIRCLE), resolver=PseudoInverse(), objectives=JointRange([0, 3]),
                             engine="python"),
    "adaptive-dls": dict(tasks=EndEffectorTask(CIRCLE), resolver=PseudoInverse(Inverse.variable(0.05, 0.05)),
                         integrator="rk45"),
}


@pytest.mark.parametrize("name", list(KINEMATIC))
def test_simulate_kinematic_twice_is_bit_identical(name):
    runs = [simulate_kinematic(ARM, q0=Q_CIRCLE, duration=0.3, **KINEMATIC[name]) for _ in range(2)]
    assert_identical(*runs)


#: Experiments run with other parameters than the study's to keep this test short: none since the HQP
#: experiments run compiled (ik-hqp-band, ik-hqp-limits: the whole tick; task-space-hqp-torque: one compiled
#: call per tick, 10 s in ~1.5 s); they used to run over 1 s here.
SHORTENED: dict[str, dict] = {}


def test_every_experiment_twice_gives_identical_metrics_notes_and_data():
    for name in registry.names():
        exp = registry.get(name)
        params = SHORTENED.get(name, {})
        a, b = exp.run(ARM, **params), exp.run(ARM, **params)
        assert same(untimed(a.metrics), untimed(b.metrics)), name
        keep = [n for n in a.notes if "wall time" not in n]
        assert keep == [n for n in b.notes if "wall time" not in n], name
        assert_identical(a.result, b.result)


def test_an_experiment_with_seeded_noise_twice_is_identical():
    exp = registry.get("track-computed-torque")
    a, b = (exp.run(ARM, sensor_noise=1e-3, sensor_noise_qd=1e-2, seed=3, payload=0.3) for _ in range(2))
    assert same(untimed(a.metrics), untimed(b.metrics))
    assert_identical(a.result, b.result)
