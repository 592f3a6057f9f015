"""The 3-D replay of two spatial runs opened from file:// in headless chromium (playwright).

The page (``peintre.viz.replay(...).save``, the block the report embeds) logs no console error; the view
draws, fits the arm, changes when it is orbited (a mouse drag) and zoomed (the wheel); the slider shows the
frame data.npz holds at that time, and the tip is drawn where the camera's matrices, applied in Python to
``frame_pose`` of that sample, put it; play, frame steps and the run checkboxes work.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

from browser import CHROMIUM, FLAGS
from test_replay3d import spatial_run

IN_CI = os.environ.get("CI") == "true"

if not IN_CI:
    pytest.importorskip("playwright.sync_api")
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (`.ci/run` installs it)", allow_module_level=True)

pytestmark = pytest.mark.browser

#: ``(i) => n``: pixels of the i-th 3-D view that differ from its background
INK3D = """(i) => {
  const c = document.querySelectorAll('canvas.pp-arm3d')[i];
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let k = 0; k < d.length; k += 4) {
    if (Math.abs(d[k] - 251) + Math.abs(d[k + 1] - 252) + Math.abs(d[k + 2] - 254) > 30) n++;
  }
  return n;
}"""
PIXELS = "(i) => document.querySelectorAll('canvas.pp-arm3d')[i].toDataURL()"


def _matrices(cam):
    return np.asarray(cam["view"]).reshape(4, 4), np.asarray(cam["proj"]).reshape(4, 4)


def test_the_3d_replay_orbits_zooms_and_shows_the_pose_of_the_data(tmp_path):
    from playwright.sync_api import sync_playwright

    import peintre
    from peintre.viz import player, player3d, replay

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(os.path.join(os.path.dirname(__file__), "robots", "arm7_hand.urdf"),
                                 tip="arm7_hand_tcp")
    runs = {"slow": spatial_run(arm, 0.25), "fast": spatial_run(arm, 0.6, k=1501)}
    page_path = replay(runs, title="two swings").save(tmp_path / "replay3d.html")
    data = player3d.part_payload("notebook", "two swings", [player3d.run_payload(n, r, "") for n, r in runs.items()])
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.resolve().as_uri())
            page.wait_for_load_state("load")
            assert page.evaluate("window.peintrePlayers3d.length") == 1
            assert page.evaluate("(window.peintrePlayers || []).length") == 0
            assert page.evaluate(INK3D, 0) > 2000, "the 3-D view draws nothing"

            # the default camera is the one Python computes, and it fits every frame of both runs
            cam = page.evaluate("window.peintrePlayers3d[0].camera()")
            V, P = _matrices(cam)
            V0, P0 = player3d.camera_matrices(data["view"], cam["width"], cam["height"])
            np.testing.assert_allclose(V, V0, atol=1e-12)
            np.testing.assert_allclose(P, P0, atol=1e-12)
            for run in data["runs"]:
                px = player3d.project(np.asarray(run["pts"]).reshape(-1, 3), V, P, cam["width"], cam["height"])
                assert (px > 0).all() and (px[:, 0] < cam["width"]).all() and (px[:, 1] < cam["height"]).all()

            # the slider at a time t shows the sample data.npz holds at t, the tip where frame_pose puts it
            name, res = "fast", runs["fast"]
            run = next(r for r in data["runs"] if r["id"] == name)
            idx = player.decimate_indices(res.n_samples)
            k = len(run["t"]) // 3
            page.evaluate(f"""() => {{ const s = document.querySelector('input.pp-slider');
                s.value = String({run["t"][k]}); s.dispatchEvent(new Event('input')); }}""")
            t, frames, pose = page.evaluate("""(() => { const p = window.peintrePlayers3d[0];
                return [p.time(), p.frames(), p.pose()]; })()""")
            shown = frames[name]["index"]
            assert run["t"][shown] <= t + 1e-9 and shown in (k - 1, k, k + 1)
            sample = int(idx[shown])
            assert run["t"][shown] == round(float(res.t[sample]), 6)  # a sample, not an interpolation
            assert pose[name] == np.round(res.q[sample], 4).tolist()

            def check_tip():
                V, P = _matrices(page.evaluate("window.peintrePlayers3d[0].camera()"))
                shown_tip = page.evaluate("JSON.parse(document.querySelector('canvas.pp-arm3d')"
                                          ".getAttribute('data-tip-screen'))")
                for n, r in runs.items():
                    i = int(player.decimate_indices(r.n_samples)[frames[n]["index"]])
                    tip = peintre.frame_pose(arm, r.q[i])[:3, 3]
                    want = player3d.project(tip, V, P)
                    np.testing.assert_allclose(shown_tip[n], want, atol=0.5)  # rounding of 1e-4 m: < 0.5 px
                return shown_tip

            before_tip = check_tip()
            before = page.evaluate(PIXELS, 0)

            # orbit: a mouse drag over the view turns the camera and the picture
            box = page.locator("canvas.pp-arm3d").bounding_box()
            x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(x0, y0)
            page.mouse.down()
            page.mouse.move(x0 + 60, y0 + 25, steps=5)
            page.mouse.up()
            cam2 = page.evaluate("window.peintrePlayers3d[0].camera()")
            assert abs(cam2["azimuth"] - cam["azimuth"]) > 0.3 and cam2["elevation"] != cam["elevation"]
            assert page.evaluate(PIXELS, 0) != before
            V2, P2 = player3d.camera_matrices(data["view"], azimuth=cam2["azimuth"], elevation=cam2["elevation"])
            np.testing.assert_allclose(_matrices(cam2)[0], V2, atol=1e-12)
            assert check_tip() != before_tip  # the same frame, seen from elsewhere

            # zoom: the wheel moves the camera in (and the picture grows)
            page.mouse.move(x0, y0)
            page.mouse.wheel(0, -300)
            page.wait_for_timeout(100)
            cam3 = page.evaluate("window.peintrePlayers3d[0].camera()")
            assert cam3["distance"] < 0.9 * cam2["distance"]
            check_tip()
            page.evaluate("document.querySelector('button.pp-view').click()")
            assert page.evaluate("window.peintrePlayers3d[0].camera().distance") == cam["distance"]

            # a frame step, a run ticked off, ghosts, play
            page.evaluate("document.querySelector('button.pp-fwd').click()")
            assert page.evaluate("window.peintrePlayers3d[0].frames().fast.index") == shown + 1
            ink_two = page.evaluate(INK3D, 0)
            page.evaluate("document.querySelectorAll('input.pp-run')[1].click()")
            assert page.evaluate(INK3D, 0) < ink_two
            page.evaluate("document.querySelector('input.pp-ghosts').click()")
            page.evaluate("window.peintrePlayers3d[0].setTime(0)")
            page.evaluate("document.querySelector('button.pp-play').click()")
            page.wait_for_timeout(400)
            assert page.evaluate("window.peintrePlayers3d[0].time()") > 0.05, "the player does not play"
            page.evaluate("window.peintrePlayers3d[0].pause()")
            # the keys: with the player focused, the right arrow steps one frame
            page.evaluate("window.peintrePlayers3d[0].setTime(0)")
            page.focus(".peintre-player3d")
            page.keyboard.press("ArrowRight")
            assert page.evaluate("window.peintrePlayers3d[0].frames().slow.index") == 1
            assert page.evaluate("document.querySelector('canvas.pp-plot') !== null")
        finally:
            browser.close()
    assert errors == []


def test_a_report_with_a_planar_and_a_spatial_part_starts_both_players(tmp_path):
    from playwright.sync_api import sync_playwright

    import peintre
    from peintre import PlanarArm, Result
    from peintre.io import save_result
    from peintre.study.report import render_report
    from peintre.study.runner import ExperimentReport
    from peintre.viz import player3d

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = peintre.load_robot(os.path.join(os.path.dirname(__file__), "robots", "arm7_hand.urdf"),
                                 tip="arm7_hand_tcp")
    t = np.linspace(0.0, 2.0, 201)
    q = 0.5 * np.sin(np.outer(t, [1.0, 0.7, 0.4, 0.2]))
    runs = {"planar": ("regulation", Result(t=t, q=q, qd=np.gradient(q, t, axis=0), arm=PlanarArm.default())),
            "spatial": ("tracking", spatial_run(arm, 0.4, k=301, with_arm=False,
                                                meta={"chain": player3d.chain_dict(arm)}))}
    reps = []
    for name, (part, res) in runs.items():
        (tmp_path / name).mkdir()
        save_result(res, tmp_path / name / "data.npz")
        reps.append(ExperimentReport(id=name, name=name, part=part, title="", equation="", params={}, status="ok",
                                     data=f"{name}/data.npz"))
    page_path = tmp_path / "report.html"
    page_path.write_text(render_report(reps, tmp_path), encoding="utf-8")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.resolve().as_uri())
            page.wait_for_load_state("load")
            assert page.evaluate("[window.peintrePlayers.length, window.peintrePlayers3d.length]") == [1, 1]
            assert page.evaluate("document.querySelectorAll('canvas.pp-arm').length") == 1  # the planar one
            assert page.evaluate(INK3D, 0) > 2000
            page.evaluate("window.peintrePlayers3d[0].setTime(1.0)")
            assert page.evaluate("window.peintrePlayers3d[0].frames().spatial.t") <= 1.0
        finally:
            browser.close()
    assert errors == []
