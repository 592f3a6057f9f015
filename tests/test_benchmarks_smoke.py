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


# -- the spatial closed loop (benchmarks/spatial_loops.py) and the IK peers (benchmarks/peers_spatial.py) --------
def test_spatial_mjcf_is_peintres_model_and_the_reference_loops_agree() -> None:
    """MuJoCo's qM and qfrc_bias are peintre's M and C qd + G (1e-8); Pinocchio's and MuJoCo's loops agree."""
    pytest.importorskip("mujoco")
    pytest.importorskip("pinocchio")
    from benchmarks import spatial_loops as sl

    arm = sl.arm7()
    pin_h, mj_h = sl.pin_model(arm), sl.mujoco_model(arm)
    worst = sl.model_check(arm, mj_h, samples=3)
    assert max(worst.values()) <= sl.TOL
    assert mj_h[1].nv == arm.n and mj_h[1].nsite == len(arm.frames)
    assert mj_h[1].opt.integrator == mj_h[0].mjtIntegrator.mjINT_RK4
    ref = sl.reference(0.05)
    Qp, QDp, _ = sl.pinocchio_loop(pin_h, 0.05, ref)
    Qm, QDm, _ = sl.mujoco_loop(mj_h, 0.05, ref)
    assert Qp.shape == (51, 7) and np.abs(Qp - Qm).max() <= 1e-10 and np.abs(QDp - QDm).max() <= 1e-8


def test_spatial_mjcf_refuses_a_wrong_model() -> None:
    pytest.importorskip("mujoco")
    from benchmarks import spatial_loops as sl

    arm = sl.arm7()
    heavier = arm.replace(masses=np.asarray(arm.masses) + np.array([0, 0, 0, 0, 0, 0, 1e-3]))
    with pytest.raises(RuntimeError, match="not peintre's"):
        sl.model_check(arm, sl.mujoco_model(heavier), samples=2)


def test_spatial_loops_script_runs_and_agrees_with_simulate() -> None:
    """The script end to end (a fresh process: a crash of the compiled loop is a failure, not pytest's abort):
    peintre.simulate's trajectory equals the Pinocchio and MuJoCo loops' to 1e-8 before anything is timed."""
    pytest.importorskip("mujoco")
    pytest.importorskip("pinocchio")
    import json
    import os
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "res.json"
        env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
        proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "spatial_loops.py"), "--smoke",
                               "--out", str(out)], capture_output=True, text=True, env=env, timeout=900, check=False)
        assert proc.returncode == 0, proc.stderr[-2000:]
        res = json.loads(out.read_text())
    ag = res["closed_loop"]["agreement"]
    assert max(ag["pinocchio_q"], ag["pinocchio_qd"], ag["mujoco_q"], ag["mujoco_qd"]) <= 1e-8
    assert res["batch"]["batch_vs_simulate"] == 0.0 and res["batch"]["peintre"]["robot_steps_per_s"] > 0


@pytest.mark.parametrize("case", ["nominal", "elbow"])
def test_peers_spatial_hold_their_levels(case: str) -> None:
    """A few steps of each IK solver; peintre's strict hierarchy keeps its higher levels (limits, the elbow)."""
    from benchmarks import peers_spatial as ps

    s = ps.setup(case, duration=0.05)
    targets = ps._targets(s)
    mine = ps.errors(s, ps.run_peintre(s)["q"], targets)
    assert mine["limit_violation"] <= 1e-9 and mine["speed_violation"] <= 1e-9
    assert mine["position_error_max"] < 1e-3
    if case == "elbow":
        assert mine["elbow_error_max"] < 1e-5
    for name, run in (("pink", ps.run_pink), ("mink", ps.run_mink)):
        try:
            r = run(s, targets)
        except ImportError:
            continue  # that peer is not installed
        err = ps.errors(s, r["q"], targets)
        assert err["limit_violation"] <= 1e-9, name
        assert err["position_error_max"] < 1e-2, name
