"""The documentation site builds as `make docs` builds it: offline, no warning, everything on it.

One build (Sphinx, warnings as errors, the notebooks executed) with a real study report to link (a
one-experiment study here; `make docs` runs the default one); then the checks on what it wrote: every
guide and notebook is a page, the notebooks carry their outputs (the replay player among them), every
public module has its API page, the report is linked and copied, and no page loads anything remote.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from peintre.cli import main
from test_notebooks import NOTEBOOKS, check_executed

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SRC = ROOT / "src" / "peintre"
IN_CI = os.environ.get("CI") == "true"

if not IN_CI:
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_nb")

pytestmark = pytest.mark.slow

#: an element that makes the browser fetch something: a script, a stylesheet, an image, a frame
REMOTE = re.compile(r"<(?:script|link|img|iframe|source)\b[^>]*\b(?:src|href)\s*=\s*[\"']?(?:https?:)?//", re.I)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once per test run: xdist workers share it through a lock (a build writes docs/api)."""
    import fcntl

    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent  # pytest-N/, the same folder for every worker of this run (and of no other)
    with open(shared / "docs-site.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        tmp = shared / "docs-site"
        if not (tmp / "built").is_file():
            shutil.rmtree(tmp, ignore_errors=True)
            _build(tmp)
            (tmp / "built").touch()
    return tmp / "html"


def _build(tmp: Path) -> None:
    assert main(["study", "--only", "ik-pinv", "--no-video", "--no-figures", "--jobs", "1",
                 "--out", str(tmp / "study")]) == 0
    (tmp / "extra" / "study-report").mkdir(parents=True)
    shutil.copy2(tmp / "study" / "report.html", tmp / "extra" / "study-report" / "report.html")
    env = {**os.environ, "PEINTRE_DOCS_EXTRA": str(tmp / "extra"), "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT / "src"), os.environ.get("PYTHONPATH")]))}
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", str(DOCS),
                          str(tmp / "html")], cwd=ROOT, env=env, capture_output=True, text=True, timeout=1500)
    assert out.returncode == 0, f"the site does not build:\n{out.stderr[-6000:]}"
    assert "WARNING:" not in out.stderr, out.stderr[-6000:]  # Sphinx's (the kernels' TCP notice says "WARNING |")
    print(f"site built in {time.perf_counter() - start:.0f} s")


def test_make_docs_builds_offline_with_warnings_as_errors():
    recipe = (ROOT / "Makefile").read_text().split("\ndocs:", 1)[1].split("\n\n", 1)[0]
    assert "-W --keep-going" in recipe and "peintre study --no-video" in recipe and "PEINTRE_DOCS_EXTRA" in recipe
    conf = (DOCS / "conf.py").read_text()
    assert "sphinx.ext.intersphinx" not in conf  # nothing fetched at build time


def test_every_guide_is_a_page_of_the_site(site):
    for guide in sorted(DOCS.glob("*.md")):
        page = site / f"{guide.stem}.html"
        assert page.is_file(), f"{guide.name} is not on the site (add it to a toctree in docs/index.md)"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_notebook_executes_cleanly_and_shows_what_it_teaches(site, path):
    nbformat = pytest.importorskip("nbformat")
    executed = site.parent / "jupyter_execute" / "notebooks" / path.name
    assert executed.is_file(), f"the site's build did not execute {path.name}"
    check_executed(nbformat.read(executed, as_version=4), path.name)


def test_every_notebook_is_rendered_with_its_outputs(site):
    for nb in NOTEBOOKS:
        page = (site / "notebooks" / f"{nb.stem}.html").read_text(encoding="utf-8")
        source = nb.read_text(encoding="utf-8")
        assert "cell_output" in page, f"{nb.name}: rendered without outputs"
        if "viz.replay(" in source:
            assert "class='peintre-player-data'" in page and "window.peintrePlayers" in page, nb.name
        if "from_urdf(" in source or "PlanarArm.default()\\n" in source:
            assert "<svg" in page, f"{nb.name}: the arm is not drawn"


def _public_modules() -> list[str]:
    names = []
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts):
            continue
        names.append(".".join(parts))
    return names


def test_every_public_module_has_its_api_page(site):
    missing = [m for m in _public_modules() if not (site / "api" / f"{m}.html").is_file()]
    assert not missing, f"no API page for {missing}"
    display = (site / "api" / "peintre.display.html").read_text(encoding="utf-8")
    assert 'id="peintre.display.arm_html"' in display and "Examples" in display
    replay = (site / "api" / "peintre.viz.notebook.html").read_text(encoding="utf-8")
    assert 'id="peintre.viz.notebook.replay"' in replay


def test_the_default_study_report_is_linked_and_copied(site):
    assert 'href="study-report/report.html"' in (site / "index.html").read_text(encoding="utf-8")
    report = site / "study-report" / "report.html"
    assert report.is_file() and "peintre-player-data" in report.read_text(encoding="utf-8")


def test_no_page_of_the_site_loads_anything_remote(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 50
    remote = {str(p.relative_to(site)): m.group(0) for p in pages
              for m in [REMOTE.search(p.read_text(encoding="utf-8", errors="replace"))] if m}
    assert not remote, f"pages that fetch from the network: {remote}"
