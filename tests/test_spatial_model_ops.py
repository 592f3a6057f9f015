"""What a SpatialArm offers besides its kinematics: payloads, copies, its reach, saving it with a Result."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import peintre
from peintre import io
from peintre.errors import ConfigError
from peintre.model_spatial import SpatialArm

ROBOTS = Path(__file__).parent / "robots"


@pytest.fixture(scope="module")
def arm7() -> SpatialArm:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return peintre.load_robot(ROBOTS / "arm7_hand.urdf", tip="arm7_hand_tcp")


def test_a_payload_is_the_planar_payload_on_a_planar_twin():
    planar = peintre.PlanarArm.default().replace(com_across=[0.0, 0.01, -0.02, 0.03])
    a, b = SpatialArm.from_planar(planar.with_payload(0.7)), SpatialArm.from_planar(planar).with_payload(0.7)
    for q in np.random.default_rng(1).normal(size=(5, 4)):
        assert np.abs(peintre.mass_matrix(a, q) - peintre.mass_matrix(b, q)).max() <= 1e-12
        assert np.abs(peintre.gravity_vector(a, q) - peintre.gravity_vector(b, q)).max() <= 1e-12


def test_a_payload_at_the_tip_adds_its_weight_times_the_lever(arm7):
    """G gains m_p g^T dp/dq: the Jacobian of the tip's origin carries the payload's weight."""
    ready = np.where(np.isfinite(arm7.q_min), 0.5 * (arm7.q_min + arm7.q_max), 0.0)
    q = np.random.default_rng(2).uniform(-0.5, 0.5, 7) + ready
    heavy = arm7.with_payload(1.5)
    dG = peintre.gravity_vector(heavy, q) - peintre.gravity_vector(arm7, q)
    expected = -1.5 * peintre.frame_jacobian(arm7, q)[:3].T @ arm7.gravity
    assert np.abs(dG - expected).max() <= 1e-10 * np.abs(expected).max()
    with pytest.raises(ConfigError, match="payload"):
        arm7.with_payload(-1.0)


def test_a_result_saves_and_loads_its_spatial_arm(arm7, tmp_path):
    res = peintre.simulate(arm7, np.where(np.isfinite(arm7.q_min), 0.5 * (arm7.q_min + arm7.q_max), 0.0), None, 0.01)
    back = io.load_result(io.save_result(res, tmp_path / "data.npz"))
    assert isinstance(back.arm, SpatialArm) and back.arm.tip == arm7.tip and back.arm.notes == arm7.notes
    q = res.q[-1]
    assert np.array_equal(peintre.mass_matrix(back.arm, q), peintre.mass_matrix(arm7, q))
    assert np.array_equal(back.arm.q_max, arm7.q_max) and np.array_equal(back.series["r"], res.series["r"])


def test_replace_validates_and_reach_bounds_the_tip(arm7):
    with pytest.raises(ConfigError):
        arm7.replace(masses=-arm7.masses)
    tips = peintre.frame_pose(arm7, np.random.default_rng(3).uniform(-3, 3, (200, 7)))[:, :3, 3]
    first = peintre.frame_pose(arm7, np.zeros(7), arm7.link_names[0])[:3, 3]
    assert np.linalg.norm(tips - first, axis=1).max() <= arm7.reach
