"""The forward-dynamics experiments: free-fall and constant-torque (docs/study.md section 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import peintre
from peintre.errors import ConfigError
from peintre.experiments import registry

ARM = peintre.PlanarArm.default()


def _toml_able(v: object) -> bool:
    if isinstance(v, (bool, int, float, str)):
        return True
    return isinstance(v, (list, tuple)) and all(_toml_able(x) for x in v)


@pytest.mark.parametrize("name", ["free-fall", "constant-torque"])
def test_registered_with_toml_able_defaults(name: str) -> None:
    exp = registry.get(name)
    assert exp.part == "dynamics" and exp.title and exp.equation
    assert all(_toml_able(v) for v in exp.defaults.values()), exp.defaults


def test_free_fall_conserves_energy() -> None:
    out = registry.get("free-fall").run(ARM)
    m = out.metrics
    assert m["energy_drift_rel"] <= 1e-5
    assert m["tip_drop"] > 1.0 and m["qd_max"] > 3.0
    res = out.result
    assert res.n_samples == 10001 and np.all(res.tau == 0)
    assert res.meta["experiment"] == "free-fall" and out.notes
    assert all(math.isfinite(v) for v in m.values())


def test_free_fall_adaptive_and_other_arms() -> None:
    out = registry.get("free-fall").run(ARM, duration=2.0, integrator="dop853")
    assert out.metrics["energy_drift_rel"] <= 1e-8
    two = peintre.PlanarArm.from_bars([1.0, 0.5], [2.0, 1.0])
    assert registry.get("free-fall").run(two, duration=1.0).metrics["energy_drift_rel"] <= 1e-6


def test_constant_torque_rest_and_motion() -> None:
    out = registry.get("constant-torque").run(ARM)
    m = out.metrics
    assert m["static_drift"] < 1e-9
    assert m["motion_from_q0"] > 0.05
    assert m["energy_drift_rel"] <= 1e-6 and m["energy_drift_rel_at_q_star"] <= 1e-9
    res = out.result
    q_star = np.full(4, -math.pi / 4)
    np.testing.assert_allclose(res["q_from_q_star"], np.broadcast_to(q_star, res.q.shape), atol=1e-9)
    np.testing.assert_allclose(res.tau[0], peintre.gravity_vector(ARM, q_star), rtol=1e-12)


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ConfigError, match="q0"):
        registry.get("free-fall").run(ARM, q0=[0.0, 0.0])
    with pytest.raises(ConfigError, match="did you mean"):
        registry.get("constant-torque").run(ARM, q_str=0.1)
