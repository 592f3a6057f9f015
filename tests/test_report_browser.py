"""The report opened in a real headless browser (Debian's chromium, driven by playwright).

Runs a small real study (figures and GIF animations), opens report.html and checks that every image and
animation loads and that the page logs no console error. In CI (CI=true) a missing browser is a failure,
not a skip: `.ci/run` installs chromium.
"""

from __future__ import annotations

import os
import shutil

import pytest

from peintre.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
IN_CI = os.environ.get("CI") == "true"

if not IN_CI:
    pytest.importorskip("playwright.sync_api")
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (`.ci/run` installs it)", allow_module_level=True)

pytestmark = pytest.mark.browser

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]


def test_report_loads_in_a_real_browser(tmp_path):
    from playwright.sync_api import sync_playwright

    from peintre.experiments import registry

    reg = registry.load_all()
    wanted = [n for n in ("ik-pinv", "free-fall", "reg-pd-gravity") if n in reg]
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
        finally:
            browser.close()
    assert not errors, f"console errors: {errors}"
    assert len(images) >= 2 * len(wanted)  # at least a figure and an animation each
    assert not broken, f"images that did not load: {broken}"
    assert gifs == len(wanted)
    assert len(headings) >= 2
