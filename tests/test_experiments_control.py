"""The control experiments: regulation, tracking, task space, robustness (docs/study.md sections 7-10)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import peintre
from peintre import io as pio
from peintre.errors import SimulationDiverged
from peintre.experiments import registry

ARM = peintre.PlanarArm.default()
PARTS = {
    "reg-pd": "regulation",
    "reg-pid": "regulation",
    "reg-pd-gravity": "regulation",
    "track-pd-gravity": "tracking",
    "track-pd-ffw": "tracking",
    "track-computed-torque": "tracking",
    "track-computed-torque-payload": "tracking",
    "task-space-two-layer": "task-space",
    "task-space-one-layer": "task-space",
}
KEYS = {
    "regulation": {"steady_state_error", "settling_time", "overshoot", "torque_peak", "torque_rms"},
    "tracking": {"joint_error_max", "joint_error_rms", "task_error_max", "torque_peak", "torque_rms"},
    "task-space": {"task_error_max", "task_error_rms", "joint_error_rms", "wall_time_s"},
}


@pytest.fixture(scope="module")
def outcomes() -> dict[str, registry.Outcome]:
    return {name: registry.get(name).run(ARM) for name in PARTS}


def test_registered(outcomes: dict) -> None:
    for name, part in PARTS.items():
        exp = registry.get(name)
        assert exp.part == part and exp.title and exp.equation
        # a TOML value, or None for a form of the gains that another form (the default one) replaces
        alternative = {k for setting in exp.forms for form in setting for k in form}
        assert all(isinstance(v, (bool, int, float, str, list)) or (v is None and k in alternative)
                   for k, v in exp.defaults.items())


@pytest.mark.parametrize("name", list(PARTS))
def test_metrics_of_each_part(outcomes: dict, name: str) -> None:
    out = outcomes[name]
    assert KEYS[PARTS[name]] <= set(out.metrics)
    assert out.result.meta["experiment"] == name and out.result.meta["success"]
    json.dumps(pio.to_jsonable(dict(out.metrics)))  # metrics.json-able (inf becomes a string)
    assert out.notes


def test_regulation_results(outcomes: dict) -> None:
    pd = outcomes["reg-pd"].metrics
    assert abs(pd["steady_state_error"] - pd["steady_state_error_predicted"]) <= 1e-6
    assert pd["steady_state_error"] > 0.01
    assert outcomes["reg-pd-gravity"].metrics["steady_state_error"] <= 1e-6
    assert outcomes["reg-pid"].metrics["steady_state_error"] <= 1e-4
    assert math.isfinite(pd["settling_time"])  # PD settles, at its offset


def test_tracking_results(outcomes: dict) -> None:
    e = {k: outcomes[k].metrics["joint_error_max"] for k in PARTS if k.startswith("track")}
    assert e["track-pd-ffw"] < e["track-pd-gravity"]
    assert e["track-computed-torque"] <= e["track-pd-ffw"]
    pay = outcomes["track-computed-torque-payload"].metrics
    assert pay["joint_error_max_exact_model"] == pytest.approx(e["track-computed-torque"], rel=1e-12)
    assert pay["degradation"] > 10 and pay["joint_error_max"] < 0.5
    q_d = outcomes["track-pd-ffw"].result["q_d"]
    assert np.allclose(q_d[:, 1:], q_d[0, 1:]) and q_d[-1, 0] - q_d[0, 0] == pytest.approx(math.pi / 2)


def test_task_space_results(outcomes: dict) -> None:
    for name in ("task-space-two-layer", "task-space-one-layer"):
        m = outcomes[name].metrics
        assert m["task_error_max"] <= 1e-4 and m["wall_time_s"] > 0
        res = outcomes[name].result
        np.testing.assert_allclose(res["r_d"][0], [0.5, 0.0], atol=1e-12)
        assert res.n_samples == 10001


@pytest.mark.allow_infeasible("gains")
def test_report_gains_stop_with_a_partial_result() -> None:
    with pytest.raises(SimulationDiverged) as info:
        registry.get("reg-pd").run(ARM, gains="report")
    assert info.value.result.n_samples > 0 and np.all(np.isfinite(info.value.result.q))


def test_robustness_parameters() -> None:
    exp = registry.get("track-computed-torque")
    a = exp.run(ARM, sensor_noise=1e-3, sensor_noise_qd=1e-2, seed=3)
    b = exp.run(ARM, sensor_noise=1e-3, sensor_noise_qd=1e-2, seed=3)
    assert np.array_equal(a.result.q, b.result.q)
    assert any("noise" in n for n in a.notes)
    lim = exp.run(ARM, tau_max=40.0)
    assert np.max(np.abs(lim.result.tau)) <= 40.0 and lim.result.meta["saturated_fraction"] > 0
    two = registry.get("task-space-two-layer").run(ARM, inner="pd-feedforward", q0_offset=0.1, duration=5.0)
    err = two.result["task_error"]
    assert err[0] > 0.01 and err[-1] < 1e-3  # the initial error is corrected
    one = registry.get("task-space-one-layer").run(ARM, payload=0.2, duration=5.0)
    assert 1e-4 < one.metrics["task_error_max"] < 0.05
