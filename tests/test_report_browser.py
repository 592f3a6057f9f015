"""The report opened in a real headless browser (Debian's chromium, driven by playwright).

Runs a small real study (figures and GIF animations), opens report.html and checks that every image and
animation loads, that every replay player draws, follows its slider to the pose data.npz holds and plays,
and that the page logs no console error; and that the page opens without animations (--no-video).
In CI (CI=true) a missing browser is a failure,
not a skip: `.ci/run` installs chromium.
"""

from __future__ import annotations

import os

import pytest

from browser import CHROMIUM, FLAGS, INK
from peintre.cli import main

IN_CI = os.environ.get("CI") == "true"

if not IN_CI:
    pytest.importorskip("playwright.sync_api")
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (`.ci/run` installs it)", allow_module_level=True)

pytestmark = pytest.mark.browser



def test_report_loads_in_a_real_browser(tmp_path):
    from playwright.sync_api import sync_playwright

    from peintre.experiments import registry

    reg = registry.load_all()
    wanted = [n for n in ("ik-pinv", "ik-nullspace", "free-fall") if n in reg]  # names without variants
    assert wanted, "no experiment registered to build a report from"
    out = tmp_path / "study"
    code = main(["study", "--only", *wanted, "--out", str(out), "--video", "gif", "--jobs", "2"])
    assert code == 0
    page_path = out / "report.html"
    assert page_path.exists()
    n_gif = len(list(out.glob("*/animation.gif")))
    assert n_gif == len(wanted)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.resolve().as_uri())
            page.wait_for_load_state("load")
            images = page.evaluate("Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])")
            broken = [alt for alt, complete, width in images if not complete or width == 0]
            gifs = page.evaluate("Array.from(document.images).filter(i => i.src.endsWith('.gif')).length")
            headings = page.evaluate("Array.from(document.querySelectorAll('h2')).map(h => h.textContent)")
            _check_players(page, out)
        finally:
            browser.close()
    assert not errors, f"console errors: {errors}"
    assert len(images) >= 2 * len(wanted)  # at least a figure and an animation each
    assert not broken, f"images that did not load: {broken}"
    assert gifs == len(wanted)
    assert len(headings) >= 2




def _check_players(page, out):
    import numpy as np

    from peintre import io as pio

    n = page.evaluate("window.peintrePlayers.length")
    assert n == page.evaluate("document.querySelectorAll('script.peintre-player-data').length") >= 2
    for i in range(n):
        assert page.evaluate(INK, i) > 300, f"player {i} draws nothing"
        # the slider, moved as a user does, redraws the pose data.npz holds at that time
        t_target = 0.37 * page.evaluate(f"window.peintrePlayers[{i}].data.duration")
        before = page.evaluate(f"window.peintrePlayers[{i}].drawn()")
        page.evaluate(f"""() => {{ const s = document.querySelectorAll('input.pp-slider')[{i}];
            s.value = String({t_target}); s.dispatchEvent(new Event('input')); }}""")
        assert page.evaluate(f"window.peintrePlayers[{i}].drawn()") > before
        t_now = page.evaluate(f"window.peintrePlayers[{i}].time()")  # the slider snaps to its step
        assert abs(t_now - t_target) <= page.evaluate(f"window.peintrePlayers[{i}].dt")
        frames = page.evaluate(f"window.peintrePlayers[{i}].frames()")
        poses = page.evaluate(f"window.peintrePlayers[{i}].pose()")
        for run_id, f in frames.items():
            res = pio.load_result(out / run_id / "data.npz")
            k = int(np.argmin(np.abs(res.t - f["t"])))
            assert abs(res.t[k] - f["t"]) < 1e-9 and f["t"] <= t_now + 1e-9
            assert res.t[-1] < t_now or t_now - f["t"] < 0.05  # the frame shown is the one at t
            np.testing.assert_allclose(poses[run_id], res.q[k], atol=6e-5)
        # step by frame, then play advances time
        page.evaluate(f"document.querySelectorAll('button.pp-fwd')[{i}].click()")
        t1 = page.evaluate(f"window.peintrePlayers[{i}].time()")
        assert t1 > max(f["t"] for f in frames.values())
        page.evaluate(f"document.querySelectorAll('button.pp-play')[{i}].click()")
        page.wait_for_timeout(400)
        assert page.evaluate(f"window.peintrePlayers[{i}].time()") > t1
        page.evaluate(f"window.peintrePlayers[{i}].pause()")
        # the keyboard: the right arrow steps one frame on
        t2 = page.evaluate(f"window.peintrePlayers[{i}].time()")
        page.evaluate(f"document.querySelectorAll('div.player')[{i}].focus()")
        page.keyboard.press("ArrowRight")
        assert page.evaluate(f"window.peintrePlayers[{i}].time()") > t2
        # the plot switched to the joint angles of the first run still draws (and logs no error)
        page.evaluate(f"""() => {{ const s = document.querySelectorAll('select.pp-series')[{i}];
            s.value = '0'; s.dispatchEvent(new Event('change')); }}""")
        assert page.evaluate(INK.replace("canvas.pp-arm", "canvas.pp-plot"), i) > 300


def test_report_opens_without_animations(tmp_path):
    from playwright.sync_api import sync_playwright

    out = tmp_path / "study"
    assert main(["study", "--only", "ik-pinv", "--out", str(out), "--no-video", "--no-figures", "--jobs", "1"]) == 0
    assert not list(out.glob("*/animation.*"))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto((out / "report.html").resolve().as_uri())
            page.wait_for_load_state("load")
            assert page.evaluate("window.peintrePlayers.length") == 1
            assert page.evaluate(INK, 0) > 300
            assert page.evaluate("document.querySelectorAll('math').length") > 10
        finally:
            browser.close()
    assert not errors, f"console errors: {errors}"
