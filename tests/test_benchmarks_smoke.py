"""Smoke test of benchmarks/: the modules import, each installed reference library agrees with peintre
(FK, Jacobian, M, RNEA, forward dynamics to 1e-9, and a short closed loop), and the report renders.

No timings here (those live in ``make bench``); each reference library that is not installed is
skipped on its own.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import cases, references, report  # noqa: E402

import peintre  # noqa: E402

LIB_MODULES = {
    "pinocchio": "pinocchio",
    "mujoco": "mujoco",
    "rtb": "roboticstoolbox",
    "modern_robotics": "modern_robotics",
}


@pytest.fixture(scope="module")
def arm() -> peintre.PlanarArm:
    return peintre.PlanarArm.default()


def _ref(name: str, arm: peintre.PlanarArm) -> references.Reference:
    pytest.importorskip(LIB_MODULES[name])
    return references.LIBRARIES[name](arm)


@pytest.mark.parametrize("name", list(references.LIBRARIES))
def test_reference_agrees_with_peintre(name: str, arm: peintre.PlanarArm) -> None:
    ref = _ref(name, arm)
    worst = cases.agreement(arm, ref, samples=4)  # raises AgreementError beyond 1e-9
    assert set(worst) == {"fk", "jacobian", "mass", "rnea", "fd"}
    assert max(worst.values()) <= cases.TOL


@pytest.mark.parametrize("name", list(references.LIBRARIES))
def test_agreement_detects_a_wrong_model(name: str, arm: peintre.PlanarArm) -> None:
    """The check can fail: a reference built from a heavier last link is refused."""
    ref = _ref(name, arm)
    heavier = peintre.PlanarArm.from_bars(arm.lengths, arm.masses + np.array([0, 0, 0, 1e-3]), width=0.05)
    wrong = references.LIBRARIES[name](heavier)
    with pytest.raises(cases.AgreementError, match=ref.name):
        cases.agreement(arm, wrong, samples=2)


@pytest.mark.parametrize("name", list(cases.LOOPS))
def test_closed_loop_matches_peintre_simulate(name: str, arm: peintre.PlanarArm) -> None:
    ref = _ref(name, arm)
    spec = cases.LoopSpec(duration=0.05)
    from benchmarks import peintre_side

    res = peintre_side.closed_loop(arm, spec)
    Q, QD, TAU = cases.LOOPS[name](ref, spec, *spec.reference())
    assert Q.shape == np.asarray(res.q).shape == (spec.steps + 1, arm.n)
    assert np.max(np.abs(Q - res.q)) <= cases.TOL
    assert np.max(np.abs(QD - res.qd)) <= cases.TOL
    assert np.max(np.abs(TAU[:-1] - np.asarray(res.tau)[:-1])) <= 1e-7  # N m, torques reach ~30


def test_pinocchio_from_urdf_equals_hand_built(arm: peintre.PlanarArm) -> None:
    pytest.importorskip("pinocchio")
    assert references.pinocchio_urdf_check(arm, np.random.default_rng(0), samples=3) <= cases.TOL


def test_mjcf_has_one_hinge_per_link() -> None:
    text = references.mjcf(peintre.PlanarArm.from_bars([1.0, 0.5, 0.25], [1.0, 1.0, 1.0]))
    assert text.count('type="hinge"') == 3 and 'contact="disable"' in text and "RK4" in text


def test_report_renders_a_synthetic_run() -> None:
    t = {"median": 1e-3, "min": 1e-3, "runs": [1e-3]}
    out = {
        "machine": {"date": "today", "cpu": "cpu", "nproc": 2, "python": "3.11", "versions": {}},
        "agreement": {
            "pinocchio": {
                "version": "4",
                "agrees": True,
                "max_abs_diff": dict.fromkeys(report.CALL_TITLES, 0.0),
            },
            "rtb": {"unavailable": "not installed"},
        },
        "closed_loop": {
            "duration": 5.0,
            "dt": 1e-3,
            "peintre": {"median": 1e-2},
            "pinocchio": {"median": 0.2},
        },
        "per_call": {
            "peintre": dict.fromkeys(report.CALL_TITLES, t),
            "pinocchio": dict.fromkeys(report.CALL_TITLES, t),
        },
    }
    table = report.render_table(out)
    assert "| closed loop" in table and "not installed" in table
    assert report.fmt_time(1.5e-6) == "1.5 us" and report.fmt_time(0.0123) == "12.3 ms"


def test_spatial_benchmark_agrees_with_pinocchio_and_its_calls_run() -> None:
    """benchmarks/spatial.py (issue 22): peintre's 7-joint arm and Pinocchio's reduced model agree to 1e-9 on
    every timed row, and each timed call and the batch row run (no timing)."""
    pytest.importorskip("pinocchio")
    from benchmarks import spatial

    worst = spatial.agreement(samples=2)
    assert set(worst) == set(spatial.CALLS) and max(worst.values()) <= spatial.TOL
    for fn in spatial.calls().values():
        fn()
    assert spatial.batch(size=4, quick=True)["size"] == 4
