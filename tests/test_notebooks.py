"""The worked notebooks of examples/: committed without outputs, and each executes cleanly (nbclient).

An executed notebook must show what it teaches (:func:`check_executed`): the arm's drawing, the Results'
and Outcomes' HTML, the replay player; no cell may fail or write to stderr (a warning in a tutorial is a
tutorial gone stale). Every notebook is executed once per test run, by the documentation site's build
(myst-nb, over nbclient), and checked there (tests/test_docs_site.py); here one runs in a plain kernel, and
tests/test_notebook_browser.py runs the first one again to open it in a browser.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "examples").glob("*.ipynb"))
TOPICS = ("kinematics-and-redundancy", "dynamics-and-control", "strict-hierarchy", "imported-robot", "sweep")
#: seconds a notebook may take (each is written to run in seconds once the kernels are compiled)
TIMEOUT = 600


def execute(path: Path, cwd: Path) -> nbformat.NotebookNode:
    """``path`` executed in a fresh kernel of this interpreter, with ``cwd`` as its working folder."""
    nb = nbformat.read(path, as_version=4)
    env_path = os.pathsep.join(filter(None, [str(ROOT / "src"), os.environ.get("PYTHONPATH")]))
    os.environ.setdefault("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(nb, timeout=TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd)}})
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = env_path  # the kernel imports this checkout's peintre
    try:
        client.execute()
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old
    return nb


def _outputs(nb: nbformat.NotebookNode) -> list[dict]:
    return [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]


def _html(nb: nbformat.NotebookNode) -> list[str]:
    return [str(o["data"]["text/html"]) for o in _outputs(nb) if "text/html" in o.get("data", {})]


def test_every_topic_has_its_notebook():
    names = [p.stem for p in NOTEBOOKS]
    for topic in TOPICS:
        assert any(n.endswith(topic) for n in names), f"no notebook on {topic} in examples/: {names}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_are_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: clear the outputs"


def check_executed(nb: nbformat.NotebookNode, name: str) -> None:
    """What an executed notebook must show: no error, nothing on stderr, each drawing and player it asks for."""
    outs = _outputs(nb)
    assert not [o for o in outs if o["output_type"] == "error"], f"{name}: a cell failed"
    stderr = [o["text"] for o in outs if o["output_type"] == "stream" and o["name"] == "stderr"]
    assert not stderr, f"{name} wrote to stderr: {stderr}"
    for cell in (c for c in nb.cells if c.cell_type == "code"):
        last = cell.source.strip().splitlines()[-1]
        html = "".join(str(o["data"].get("text/html", "")) for o in cell.outputs if "data" in o)
        if last == "arm":
            assert "<svg" in html and "<td class='k'>lengths</td>" in html, f"{name}: the arm is not drawn"
        if last.startswith("viz.replay("):
            assert html.count("class='peintre-player-data'") == 1, f"{name}: a replay cell shows no player"
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    if ".run(" in code:
        assert any("<td class='k' title=" in h for h in _html(nb)), f"{name}: no Outcome shown"
    assert any(o["output_type"] == "stream" and o["name"] == "stdout" for o in outs), f"{name} prints nothing"


@pytest.mark.slow
def test_a_notebook_executes_in_a_kernel_of_this_interpreter(tmp_path):
    """nbclient, as a user's Jupyter runs it; every notebook is executed by the site's build too (test_docs_site)."""
    path = next(p for p in NOTEBOOKS if p.stem.endswith("imported-robot"))
    check_executed(execute(path, tmp_path), path.name)
