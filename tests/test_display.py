"""Rich display in a notebook: the HTML of an arm, a Result and an Outcome, and the inline replay player."""

from __future__ import annotations

import dataclasses
import json
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from peintre import PlanarArm, Result, display, joint_positions
from peintre.errors import ArgumentTypeError, ConfigError
from peintre.experiments import Outcome, get
from peintre.metrics.catalogue import describe
from peintre.viz import replay
from peintre.viz.player import player_css, player_script, run_payload

ARM = PlanarArm.default()


def _svg(page: str) -> ET.Element:
    return ET.fromstring(re.search(r"<svg.*?</svg>", page, re.S).group(0))


def test_the_arm_drawing_puts_its_bars_where_the_kinematics_puts_the_joints():
    arm = ARM.replace(offsets=[0.4, -0.3, 0.8, 0.2], base_position=[0.1, -0.2], base_angle=0.3)
    q = np.array([0.2, -0.5, 0.9, 0.1])
    svg = _svg(display.arm_svg(arm, q))
    ns = "{http://www.w3.org/2000/svg}"
    bars = [ln for ln in svg.iter(f"{ns}line") if ln.get("stroke-linecap") == "round"]
    assert len(bars) == arm.n
    got = np.array([[float(b.get("x1")), -float(b.get("y1")), float(b.get("x2")), -float(b.get("y2"))] for b in bars])
    pts = joint_positions(arm, q)
    np.testing.assert_allclose(got[:, :2], pts[:-1], atol=1e-5)
    np.testing.assert_allclose(got[:, 2:], pts[1:], atol=1e-5)
    np.testing.assert_allclose([float(b.get("stroke-width")) for b in bars], arm.width, rtol=1e-5)
    reach = [c for c in svg.iter(f"{ns}circle") if c.get("stroke-dasharray")]
    assert len(reach) == 1 and float(reach[0].get("r")) == pytest.approx(arm.reach, rel=1e-5)


def test_the_arm_shows_its_table_with_the_models_units_and_names_what_is_at_its_default():
    page = ARM._repr_html_()
    assert page == display.arm_html(ARM) and page.count("<svg") == 1
    for f in dataclasses.fields(PlanarArm):
        if f.name in ("lengths", "masses", "com", "inertia", "gravity"):
            unit = f.metadata["unit"].replace("^2", "²")
            assert f"<td class='k'>{f.name}</td><td class='u'>{unit}</td>" in page
    assert "offsets = 0" in page and "<td class='k'>offsets</td>" not in page
    limited = ARM.replace(q_max=[1.0, 2.0, 2.0, 2.0], name="a <b> arm")
    page = limited._repr_html_()
    assert "<td class='k'>q_max</td>" in page and "q_max = inf" not in page
    assert "a &lt;b&gt; arm" in page and "<b> arm" not in page


def test_a_result_shows_status_units_and_warnings_escaped():
    r = Result(t=[0.0, 0.5, 1.0], q=[[0.0], [0.1], [0.2]], qd=[[0.2]] * 3, tau=[[1.0], [-3.0], [2.0]],
               series={"task_error": [0.3, 0.02, 0.004]}, meta={"success": True, "message": "completed",
                                                                "dt": 0.5, "warnings": ["dt <too> large"]})
    page = r._repr_html_()
    assert page == display.result_html(r)
    assert ">warning</b>" in page and "dt &lt;too&gt; large" in page and "<too>" not in page
    assert "a dynamic run" in page
    for row in (("duration", "1", "s"), ("step", "0.5", "s"), ("tip error, final", "0.004", "m"),
                ("tip error, largest", "0.3", "m"), ("torque peak max |τ|", "3", "N m")):
        assert "<td class='k'>{}</td><td>{}</td><td class='u'>{}</td>".format(*row) in page
    failed = r.with_meta(success=False, message="diverged at t = 0.7 s", warnings=[])
    assert ">failed</b> — diverged at t = 0.7 s" in failed._repr_html_()
    assert ">ok</b>" in r.with_meta(warnings=[])._repr_html_()


@pytest.fixture(scope="module")
def outcome() -> Outcome:
    return get("ik-pinv").run(ARM, duration=0.5)


def test_an_outcome_shows_every_metric_with_its_catalogue_unit_and_its_notes(outcome):
    page = outcome._repr_html_()
    assert page == display.outcome_html(outcome)
    assert "<b>ik-pinv</b>" in page and ">ok</b>" in page
    for key, value in outcome.metrics.items():
        info = describe(key)
        assert info is not None, key
        unit = "" if info.unit == "1" else info.unit
        shown = re.escape(f"{value:.4g}" if value else "0")
        assert re.search(rf"<td class='k' title='[^']*'>{key}</td><td>{shown}</td><td class='u'>{re.escape(unit)}</td>",
                         page), key
    for note in outcome.notes:
        assert note.replace("'", "&#x27;") in page
    assert f"parameters ({len(outcome.params)})" in page and "<b>Result</b>" in page


def test_the_notebook_replay_embeds_the_reports_player_and_the_runs_data(outcome):
    player = replay({"first": outcome, "second": outcome.result.head(100)})
    page = player._repr_html_()
    assert player.runs == ("first", "second")
    assert f"<script>{player_script()}</script>" in page and player_css() in page  # the same code, not a copy
    data = json.loads(re.search(r"class='peintre-player-data' data-target='([^']+)'>(.*?)</script>", page).group(2))
    assert data["runs"][0]["pts"] == run_payload("first", outcome.result, "")["pts"]
    assert [r["id"] for r in data["runs"]] == ["first", "second"]
    assert data["duration"] == pytest.approx(outcome.result.t[-1])
    other = replay(outcome.result)
    ids = [re.search(r"id='(peintre-replay-[0-9a-f]+)'", p.html).group(1) for p in (player, other)]
    assert ids[0] != ids[1]  # two players in one notebook never share an element
    assert other.runs == ("ik-pinv",)


def test_replay_refuses_what_it_cannot_draw(tmp_path):
    bare = Result(t=[0.0, 1.0], q=[[0.0], [1.0]], qd=[[1.0], [1.0]])
    with pytest.raises(ConfigError, match="no arm"):
        replay(bare)
    with pytest.raises(ConfigError, match="at least one"):
        replay([])
    with pytest.raises(ArgumentTypeError, match="got int"):
        replay([3])
    with pytest.raises(ArgumentTypeError, match="got str"):
        replay("ik-pinv")
    path = replay(bare.__class__(t=bare.t, q=bare.q, qd=bare.qd, arm=PlanarArm.from_bars([1.0], [1.0]))).save(
        tmp_path / "r.html")
    assert path.read_text().startswith("<!DOCTYPE html>") and "peintre-player-data" in path.read_text()


def test_a_study_run_shows_its_status_error_metrics_and_files(tmp_path):
    from peintre.study import load_study, run_experiment

    spec = next(s for s in load_study().experiments if s.name == "ik-pinv")
    ok = run_experiment(dataclasses.replace(spec, params={**spec.params, "duration": 0.3}), ARM, tmp_path,
                        video=(), figures=False)
    page = ok._repr_html_()
    assert f"<b>{ok.id}</b>: <b style='color:#1b7a33'>ok</b>" in page and "data.npz" in page
    assert "<td class='k' title=" in page and f"parameters ({len(ok.parameters)})" in page
    bad = run_experiment(dataclasses.replace(spec, params={"radius": 5.0}), ARM, tmp_path, video=(), figures=False)
    page = bad._repr_html_()
    assert bad.status == "failed" and ">failed</b>" in page and "<b>Infeasible</b>: " in page
