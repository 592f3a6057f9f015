"""A notebook exported to HTML (nbconvert, JupyterLab's template) opened from file:// in headless chromium.

The first worked notebook, with a second replay cell, is executed, exported and opened with no server
and no network: the arm's drawing, the Outcome's and the Result's HTML are on the page, and each replay
player has started once, draws, follows its slider to the pose its data hold, steps and plays, with no
console error. The page's only remote resources are the exporter's own (require.js and MathJax from a
CDN, answered empty here): nothing that peintre put in the cells is fetched.
"""

from __future__ import annotations

import json
import os

import pytest

from browser import CHROMIUM, FLAGS, INK
from test_notebooks import NOTEBOOKS, execute

IN_CI = os.environ.get("CI") == "true"

if not IN_CI:
    pytest.importorskip("playwright.sync_api")
    pytest.importorskip("nbconvert")
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (`.ci/run` installs it)", allow_module_level=True)

pytestmark = [pytest.mark.browser, pytest.mark.slow]




@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    import nbformat
    from nbconvert import HTMLExporter

    path = next(p for p in NOTEBOOKS if p.stem.endswith("kinematics-and-redundancy"))
    folder = tmp_path_factory.mktemp("notebook")
    exporter = HTMLExporter(template_name="lab")
    nb = nbformat.read(path, as_version=4)
    # a second replay cell: each cell runs player.js again, and every player must still start exactly once
    nb.cells.append(nbformat.v4.new_code_cell('viz.replay(runs["ik-dls"])'))
    copy = folder / path.name
    nbformat.write(nb, copy)
    page, _ = exporter.from_notebook_node(execute(copy, folder))
    out = folder / "notebook.html"
    out.write_text(page, encoding="utf-8")
    return out, {exporter.require_js_url, exporter.mathjax_url}


def _check_player(page, i: int) -> None:
    assert page.evaluate(INK, i) > 300, f"player {i} draws nothing"
    data = json.loads(page.evaluate(f"document.querySelectorAll('script.peintre-player-data')[{i}].textContent"))
    run = data["runs"][0]
    k = len(run["t"]) // 2
    page.evaluate(f"""() => {{ const s = document.querySelectorAll('input.pp-slider')[{i}];
        s.value = String({run["t"][k]}); s.dispatchEvent(new Event('input')); }}""")
    t, frames, pose, dt = page.evaluate(f"""(() => {{ const p = window.peintrePlayers[{i}];
        return [p.time(), p.frames(), p.pose(), p.dt]; }})()""")
    assert abs(t - run["t"][k]) <= dt  # the slider snaps to its step
    shown = frames[run["id"]]["index"]
    assert run["t"][shown] <= t + 1e-9 and shown in (k - 1, k, k + 1)
    assert pose[run["id"]] == run["q"][shown]  # the slider shows the frame its data hold at that time
    assert page.evaluate(f"document.querySelectorAll('.pp-clock')[{i}].textContent") == f"t = {t:.3f} s"
    page.evaluate(f"document.querySelectorAll('button.pp-fwd')[{i}].click()")
    assert page.evaluate(f"window.peintrePlayers[{i}].time()") == pytest.approx(run["t"][shown + 1], abs=1e-9)
    page.evaluate(f"window.peintrePlayers[{i}].setTime(0)")
    page.evaluate(f"document.querySelectorAll('button.pp-play')[{i}].click()")
    page.wait_for_timeout(400)
    t = page.evaluate(f"window.peintrePlayers[{i}].time()")
    assert page.evaluate(f"window.peintrePlayers[{i}].playing()") or t == data["duration"]
    assert t > 0.05, "the player does not play"
    page.evaluate(f"window.peintrePlayers[{i}].pause()")


def test_an_exported_notebook_shows_the_html_and_plays_the_replay(exported):
    from playwright.sync_api import sync_playwright

    path, exporter_urls = exported
    remote: list[str] = []

    def route(r):
        url = r.request.url
        if url.startswith("file:"):
            return r.continue_()
        if url not in exporter_urls:
            remote.append(url)
        return r.fulfill(status=200, body="", content_type="application/javascript")

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.route("**/*", route)
            page.goto(path.resolve().as_uri())
            page.wait_for_load_state("load")
            shown = page.evaluate("Array.from(document.querySelectorAll('.peintre-html')).map(e => e.innerText)")
            svgs = page.evaluate("document.querySelectorAll('.peintre-html svg line').length")
            n_data = page.evaluate("document.querySelectorAll('script.peintre-player-data').length")
            n_players = page.evaluate("window.peintrePlayers.length")
            n_canvases = page.evaluate("document.querySelectorAll('canvas.pp-arm').length")
            n_nojs = page.evaluate("document.querySelectorAll('.pp-nojs').length")
            for i in range(n_data):
                _check_player(page, i)
        finally:
            browser.close()
    assert not errors, f"console errors: {errors}"
    assert not remote, f"the cells fetched remote resources: {remote}"
    assert any(t.startswith("peintre-4r: 4 revolute joints") for t in shown), shown
    assert svgs >= 4  # the arm's bars
    assert any("ik-nullspace: ok" in t and "band_fraction_q1_q4" in t for t in shown)  # the Outcome
    assert any(t.startswith("Result ik-pinv, a kinematic run") and "tip error, final" in t for t in shown)
    assert n_data == 2 and n_players == n_data == n_canvases  # one player per replay cell, none twice
    assert n_nojs == 0  # the "needs JavaScript" line is gone once the player runs
