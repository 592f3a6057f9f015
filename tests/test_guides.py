"""Every guide of docs/ starts from a runnable example: a python block before its first section, that runs.

Each opening example runs in a fresh namespace in a temporary folder (it may write files there) and
prints what it shows. The guides' other blocks are checked where they are specified (the extending
recipes by tests/test_extending_doc.py, the README's tour by tests/test_readme.py).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
#: pages of the site that are not guides: its front page and the generated API reference
SITE_PAGES = {"index.md", "api.md"}
GUIDES = sorted(p for p in DOCS.glob("*.md") if p.name not in SITE_PAGES)
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)


def opening(path: Path) -> tuple[str, str, int]:
    """The language and code of the guide's first code block, and its position in the text."""
    text = path.read_text(encoding="utf-8")
    m = FENCE.search(text)
    assert m is not None, f"{path.name} has no code block"
    return m.group(1), m.group(2), m.start()


def test_there_are_guides():
    assert len(GUIDES) >= 10 and (DOCS / "index.md").is_file()


@pytest.mark.parametrize("path", GUIDES, ids=lambda p: p.name)
def test_the_guide_opens_with_a_python_example(path):
    lang, _, at = opening(path)
    text = path.read_text(encoding="utf-8")
    first_section = re.search(r"^## ", text, re.M)
    assert lang == "python", f"{path.name}: its first block is {lang or 'plain'}, not a runnable python example"
    assert first_section is None or at < first_section.start(), f"{path.name}: the example comes after a section"


@pytest.mark.parametrize("path", GUIDES, ids=lambda p: p.name)
def test_the_opening_example_runs(path, tmp_path, monkeypatch, capsys):
    _, code, _ = opening(path)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"{path}:opening", "exec"), {"__name__": f"guide_{path.stem}"})
    assert capsys.readouterr().out.strip(), f"{path.name}: the opening example prints nothing"
