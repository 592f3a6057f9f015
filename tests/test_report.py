"""The report: metric catalogue, honest tables, reading thresholds, robot table, MathML, replay data."""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from peintre import io as pio
from peintre.errors import SimulationDiverged
from peintre.experiments import registry
from peintre.kinematics import forward_kinematics, jacobian
from peintre.metrics.catalogue import MET_DEFINITION, describe
from peintre.model import PlanarArm
from peintre.results import RunFinding
from peintre.study import load_study, run_experiment
from peintre.study import reading as rd
from peintre.study.report import metrics_table, render_report, robot_table
from peintre.study.runner import ExperimentReport
from peintre.viz.player import decimate_indices, player_script, run_payload, to_json

ARM = PlanarArm.default()
SHORT = {"duration": 0.4, "spline_duration": 0.2}


def _rep(id_: str, metrics: dict, *, name: str | None = None, warnings: tuple = (), part: str = "redundancy",
         meta: dict | None = None, findings: tuple = ()) -> ExperimentReport:
    """A report as a run leaves it: its ``findings`` (RunFinding) are in meta with their messages."""
    meta = {"warnings": list(warnings) + [f.message for f in findings], "findings": [f.to_json() for f in findings],
            **(meta or {})}
    return ExperimentReport(id=id_, name=name or id_, part=part, title="", equation="", params={}, status="ok",
                            metrics=metrics, meta=meta)


#: A run's finding that its integration crossed a singularity (the reading quotes its time, not its text).
JUMP = RunFinding("unreliable-integration", "unreliable integration: q3 moved 4.39 rad in one step at t = 5.129 s "
                  "(a speed of ...)", time=5.129, joint=2, value=4.39e3)


# -- the catalogue ---------------------------------------------------------------------------------------
def test_every_metric_of_the_default_study_has_a_unit_and_a_definition():
    """Run every experiment of the default study (shortened) and look each emitted key up."""
    missing = {}
    for spec in load_study().experiments:
        exp = registry.get(spec.name)
        short = {k: v for k, v in SHORT.items() if k in exp.defaults}
        outcome = exp.run(ARM, **{**spec.params, **short})
        for k, v in outcome.metrics.items():
            info = describe(k)
            if info is None or not info.unit or not info.definition:
                missing.setdefault(k, spec.id)
            assert isinstance(v, (int, float, str)), (spec.id, k, v)
    assert not missing, f"metrics without a catalogue entry: {missing}"


def test_catalogue_patterns_and_unknown_keys():
    assert describe("sigma_min_level3").unit == "1"
    assert "level 3" in describe("sigma_min_level3").definition
    assert describe("band_fraction_q2_q3").unit == "fraction"
    assert MET_DEFINITION in describe("level2_fraction_met").definition
    assert describe("joint_error_rms").definition != describe("joint_error_max").definition
    assert describe("nonsense_key") is None


# -- the reading: every word tied to a tested threshold ---------------------------------------------------
def test_words_switch_at_their_thresholds():
    assert rd.word_hold(rd.HOLD_TOL) == "holds the circle"
    assert rd.word_hold(rd.HOLD_TOL * 1.01) == "follows the circle"
    assert rd.word_graceful(rd.GRACEFUL_RAD) == "degrades gracefully"
    assert rd.word_graceful(rd.GRACEFUL_RAD * 1.01) == "degrades markedly"


def test_payload_reading_says_markedly_for_the_measured_error():
    reps = [_rep("track-computed-torque-payload", {"joint_error_max": 0.18, "joint_error_max_exact_model": 2e-5},
                 part="tracking")]
    text = " ".join(rd.reading_for("tracking", reps))
    assert "degrades markedly" in text and "gracefully" not in text
    assert "0.18 rad" in text and f"threshold {rd.GRACEFUL_RAD:g} rad" in text


def test_reading_for_energy_and_rest_uses_thresholds():
    reps = [_rep("free-fall", {"energy_drift_rel": 2 * rd.CONSERVED_REL}, part="dynamics"),
            _rep("constant-torque", {"static_drift": 0.0, "motion_from_q0": 6.2}, part="dynamics")]
    text = " ".join(rd.reading_for("dynamics", reps))
    assert "not conserved" in text and "stays at rest" in text and "moves it" in text


def test_a_warned_run_is_quoted_only_through_its_robust_metrics():
    reps = [_rep("ik-augmented-conflict", {"jacobian_cond_max": 32835.0, "joint_speed_max": 5555.0,
                                           "task_error_max": 1.63, "task_lost_fraction": 0.29}, findings=(JUMP,))]
    text = " ".join(rd.reading_for("redundancy", reps))
    assert "29 %" in text and "t = 5.129 s" in text
    for number in ("3.28e+04", "32835", "5555", "5.55e+03", "1.63"):
        assert number not in text
    page = metrics_table(reps, ("jacobian_cond_max", "task_lost_fraction"))
    row = {line.split("</td>")[0].rsplit(">", 1)[-1]: line for line in page.split("<tr>")}
    assert "⚠" in row["jacobian_cond_max"] and "⚠" not in row["task_lost_fraction"]


def test_runs_from_different_starts_are_not_compared():
    reps = [_rep("ik-pinv", {"task_error_max_tracking": 1e-13, "band_fraction_q1_q4": 0.0}),
            _rep("ik-nullspace", {"task_error_max_tracking": 1e-13, "band_fraction_q1_q4": 0.9}),
            _rep("ik-dls", {"task_error_max_tracking": 1.3e-13, "joint_speed_max": 55.3})]
    same = {"ik-pinv": (0.5,) * 4, "ik-nullspace": (0.5,) * 4, "ik-dls": (0.5,) * 4}
    other = {**same, "ik-nullspace": (0.0,) * 4, "ik-dls": (0.0,) * 4}
    assert "same start" in " ".join(rd.reading_for("redundancy", reps, same))
    text = " ".join(rd.reading_for("redundancy", reps, other))
    assert "same start" not in text and "another start" in text
    assert "small task error" not in text  # the old claim; the number says 1.3e-13 m
    table = metrics_table(reps, (), other)
    assert table.count("class='diff'") == 1  # the run off the most common start


def test_met_is_stated_next_to_the_number():
    table = metrics_table([_rep("ik-priority", {"level3_fraction_met": 0.656})], ())
    assert "0.656 <span class='met'>(≤ 0.001, 2nd half)</span>" in table


def test_table_has_units_definitions_engine_rate_and_status():
    reps = [_rep("reg-pd", {"steady_state_error": 0.06, "wall_time_s": 0.01, "compile_time_s": 2.0},
                 part="regulation", meta={"engine": "compiled", "control_dt": 1e-4, "status": "warning"})]
    t = metrics_table(reps, ("steady_state_error",))
    assert "<td class='u'>rad</td>" in t and "norm of the final joint error" in t
    assert "compiled" in t and "<td>10000</td>" in t and "warning" in t and "compile_time_s" in t
    assert "no definition" not in t


# -- the robot and the symbolic model --------------------------------------------------------------------
def test_robot_table_is_generic_over_the_fields():
    @dataclasses.dataclass(frozen=True, eq=False)
    class RotorArm(PlanarArm):
        rotor_inertia: np.ndarray = dataclasses.field(default_factory=lambda: np.full(4, 0.01))

    arm = RotorArm(lengths=ARM.lengths, masses=ARM.masses, com=ARM.com, inertia=ARM.inertia)
    html_ = robot_table(arm, "my_arm.toml")
    assert "<td class='k'>rotor_inertia</td>" in html_ and "my_arm.toml" in html_
    for f in dataclasses.fields(PlanarArm):
        if f.name not in ("name", "source"):  # the source is named in the sentence above the table
            assert f"{f.name}</" in html_


def test_mathml_is_well_formed_and_matches_the_numeric_kinematics():
    import sympy as sp

    from peintre.symbolic.mathml import kinematics_symbolic, study_mathml

    blocks = study_mathml(3)
    for b in blocks:
        for eq in b.equations:
            ET.fromstring(eq)  # well-formed XML
    assert [len(b.equations) for b in blocks] == [4, 1, 1, 6, 9, 3]
    k = kinematics_symbolic(3)
    arm = PlanarArm(lengths=[0.7, 0.5, 0.3], masses=[1, 1, 1], com=[0.35, 0.25, 0.15], inertia=[0.1, 0.1, 0.1])
    q = np.array([0.3, -1.1, 0.7])
    subs = {**dict(zip(k["q"], q, strict=True)), **dict(zip(k["l"], arm.lengths, strict=True))}
    fk = np.array(k["fk"].subs(subs).evalf(), dtype=float).ravel()
    J = np.array(k["J"].subs(subs).evalf(), dtype=float)
    np.testing.assert_allclose(fk, forward_kinematics(arm, q), atol=1e-12)
    np.testing.assert_allclose(J, jacobian(arm, q), atol=1e-12)
    T = np.array(k["T0E"].subs(subs).evalf(), dtype=float)
    np.testing.assert_allclose(T[:2, 3], fk, atol=1e-12)
    np.testing.assert_allclose(math.atan2(T[1, 0], T[0, 0]), q.sum(), atol=1e-12)
    assert sp.Matrix(k["transforms"][0]).shape == (4, 4)


# -- experiments the report needs ------------------------------------------------------------------------
def test_ik_plan_drift_is_the_integrators():
    plan = registry.get("ik-plan")
    a = plan.run(ARM, duration=2.0, dt=2e-3).metrics
    b = plan.run(ARM, duration=2.0, dt=1e-3).metrics
    assert a["drift_max"] < 1e-9 and b["drift_max"] < 1e-9  # RK4, no feedback
    assert b["drift_max_check"] > 1e-6  # explicit Euler drifts ...
    assert 1.6 < a["drift_max_check"] / b["drift_max_check"] < 2.4  # ... at first order in dt
    assert a["drift_max_discrete"] > 1e-2  # the report's 1 s update misses the circle


def test_course_gains_are_refused_at_1khz_and_run_at_10khz():
    from peintre.errors import Infeasible

    reg = registry.get("reg-pd")
    with pytest.raises(Infeasible, match="control"):  # the preflight's stiffness rule, before any step
        reg.run(ARM, gains="report", dt=1e-3, control_dt=1e-3, duration=0.2)
    ok = reg.run(ARM, gains="report", dt=1e-4, control_dt=1e-4, duration=1.0)
    assert ok.result.meta["control_dt"] == 1e-4 and math.isfinite(ok.metrics["steady_state_error"])


@pytest.mark.allow_infeasible("gains")
def test_course_gains_really_diverge_at_1khz():
    """What the preflight refusal predicts: let through, the run diverges."""
    with pytest.raises(SimulationDiverged):
        registry.get("reg-pd").run(ARM, gains="report", dt=1e-3, control_dt=1e-3, duration=0.2)


def test_priority_logs_each_levels_matrix():
    """sigma_min of level 3 against an independent projector built from q with numpy."""
    out = registry.get("ik-priority").run(ARM, duration=6.0)
    res, m = out.result, out.metrics
    assert m["cond_max_level1"] < 10 and m["sigma_min_level3"] < 1e-3
    assert m["jacobian_cond_max"] < 10  # why the per-level rows are needed
    for k in (1000, 3000, 5500):
        q = res.q[k]
        A = np.vstack([jacobian(ARM, q), np.eye(4)[3]])
        P2 = np.eye(4) - np.linalg.pinv(A) @ A
        assert res["sigma_min_level3"][k] == pytest.approx(np.linalg.norm(np.eye(4)[0] @ P2), abs=1e-9)
    assert any(f"{100 * m['level3_fraction_met']:.1f} %" in n for n in out.notes)  # one "met" on the page


# -- replay data -----------------------------------------------------------------------------------------
def test_decimated_frames_are_samples_of_the_run(tmp_path):
    spec = load_study().experiments[1]  # ik-pinv
    rep = run_experiment(spec, ARM, tmp_path, video=(), figures=False)
    res = pio.load_result(tmp_path / rep.data)
    payload = run_payload(rep.id, res, "redundancy")
    assert len(payload["t"]) <= 400 and payload["t"][0] == 0.0 and payload["t"][-1] == pytest.approx(res.t[-1])
    for i, t in enumerate(payload["t"][::97]):
        k = int(np.argmin(np.abs(res.t - t)))
        np.testing.assert_allclose(payload["q"][i * 97], res.q[k], atol=5.1e-5)
    assert len(to_json(payload)) < 80_000  # compact: a 10001-sample run in < 80 kB
    assert decimate_indices(10001, 400)[-1] == 10000


def test_player_is_inlinable_and_page_embeds_it(tmp_path):
    assert "</" not in player_script()
    assert "<\\/script>" in to_json({"a": "</script>"})
    spec = load_study().experiments[1]
    rep = run_experiment(spec, ARM, tmp_path, video=(), figures=False)
    page = render_report([rep], tmp_path, arm=ARM, robot_file="x.toml")
    assert page.count("class='peintre-player-data'") == 1 and "window.peintrePlayers" in page
    assert "<math" in page and "The robot" in page and "x.toml" in page
    data = page.split("class='peintre-player-data' data-target='player-redundancy'>")[1].split("</script>")[0]
    assert json.loads(data)["runs"][0]["id"] == "ik-pinv"


def test_summary_marks_warned_runs_and_the_page_flags_their_notes(tmp_path):
    reps = [_rep("ik-augmented-conflict", {"task_lost_fraction": 0.29, "jacobian_cond_max": 3.3e4}, findings=(JUMP,)),
            _rep("reg-pd", {"steady_state_error": 0.06}, part="regulation", meta={"status": "warning"})]
    page = render_report(reps, tmp_path)
    summary = page.split("<h2 id='summary'>")[1].split("<h2")[0]
    assert "href='#ik-augmented-conflict'>ik-augmented-conflict</a> ⚠" in summary
    assert "href='#reg-pd'>reg-pd</a> ⚠" in summary
    assert "3.3e+04" not in summary and "29 %" in summary
    assert "⚠ The integration of this run warned at t = 5.129 s" in page


def test_default_study_runs_the_course_gains_for_every_control_experiment_at_a_stated_rate():
    specs = load_study().experiments
    with_gains = {s.name for s in specs if "gains" in registry.get(s.name).defaults
                  and "payload" not in s.name and registry.get(s.name).defaults.get("payload", 0) == 0}
    course = {s.name: s for s in specs if s.params.get("gains") == "report"}
    assert with_gains and with_gains <= set(course), with_gains - set(course)
    for s in course.values():
        dt = s.params["control_dt"]
        assert s.params["dt"] <= dt and f"{1 / dt / 1000:g} kHz" in s.title, s.id
    assert any(s.name == "ik-plan" for s in specs)


def test_an_unreadable_data_file_leaves_the_run_out_of_the_replay_only(tmp_path):
    spec = load_study().experiments[1]
    rep = run_experiment(spec, ARM, tmp_path, video=(), figures=False)
    (tmp_path / rep.data).write_bytes(b"not a npz")
    with pytest.warns(UserWarning, match="left out of the replay"):
        page = render_report([rep], tmp_path)
    assert "peintre-player-data" not in page.split("<script>")[0] and "ik-pinv" in page


def test_a_general_arm_is_said_to_differ_from_the_typeset_reference_form():
    from peintre import PlanarArm
    from peintre.study.report import _general_form_note

    ref = PlanarArm.default()
    assert _general_form_note(ref) == ""
    general = ref.replace(offsets=[0.1, 0.0, 0.0, 0.0])
    assert not general.is_reference_form
    assert "general planar form" in _general_form_note(general)


def test_the_status_badge_has_three_colours():
    from peintre.study.report import _status_badge

    assert "class='ok'" in _status_badge("ok")
    assert "class='warn'" in _status_badge("warning") and "warning" in _status_badge("warning")
    assert "class='fail'" in _status_badge("failed")


def test_the_robot_table_takes_units_from_the_model_and_names_the_source():
    from peintre import PlanarArm
    from peintre.study.report import robot_table

    t = robot_table(PlanarArm.default())
    for name, unit in (("com_across", "m"), ("offsets", "rad"), ("rotor_inertia", "kg m²"), ("masses", "kg")):
        assert f"<td class='k'>{name}</td><td class='u'>{unit}</td>" in t
    assert "<code>source</code>" not in t
    named = robot_table(PlanarArm.default().replace(source="arm3.urdf"))
    assert "from the robot file <code>arm3.urdf</code>" in named
