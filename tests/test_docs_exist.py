"""No file of the repository refers to a document that is not in the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("README.md", "docs", "src", "examples", "benchmarks", "tests", "Makefile", "pyproject.toml")
TEXT = {".md", ".py", ".toml", ".txt", ".cfg", ".ini", ".html", ".css", ".js", ".yml", ".yaml", ""}
SKIP = {"__pycache__", ".venv", "results", "build", "dist", ".pytest_cache", ".ruff_cache", "_build"}
#: folders the documentation build writes into docs/ (gitignored): the API pages and the notebooks' copies
BUILT = ("docs/api", "docs/notebooks")
#: ``something.md``: a path made of name characters, slashes and dots, ending in .md
MD = re.compile(r"(?<![\w/.-])((?:\.{1,2}/|[\w-]+/)*[\w.-]*\w\.md)\b")
#: markdown links to a relative file: ``[text](path)``
LINK = re.compile(r"\]\((?!https?:|mailto:|#)([^)\s#]+)")
#: files written at run time (gitignored), that the repository describes but does not hold
GENERATED = {"benchmarks/results/latest.md"}


def _files() -> list[Path]:
    out = []
    for name in SCANNED:
        p = ROOT / name
        paths = [p] if p.is_file() else sorted(p.rglob("*")) if p.is_dir() else []
        out += [f for f in paths if f.is_file() and f.suffix in TEXT and not SKIP & set(f.relative_to(ROOT).parts)
                and not str(f.relative_to(ROOT)).startswith(BUILT)]
    return out


def _references(text: str) -> set[str]:
    return set(MD.findall(text)) | {m for m in LINK.findall(text)}


def _resolves(ref: str, where: Path) -> bool:
    candidates = [where.parent / ref, ROOT / ref]
    if "/" not in ref:  # a bare name written in a folder's README or next to its file
        candidates += [ROOT / "docs" / ref]
    return any(c.resolve().is_file() or str(c.resolve().relative_to(ROOT)) in GENERATED for c in candidates
               if c.resolve().is_relative_to(ROOT))


def test_the_scan_finds_references_and_misses_none():
    text = "see docs/study.md, [the notes](../docs/notation.md) and NOWHERE.md; not file.mdx or x.md5"
    assert _references(text) == {"docs/study.md", "../docs/notation.md", "NOWHERE.md"}
    assert not _resolves("NOWHERE.md", ROOT / "README.md")
    assert _resolves("docs/study.md", ROOT / "README.md")


def test_every_scanned_tree_exists_and_holds_files():
    files = _files()
    assert len(files) > 50
    assert any(f.name == "architecture.md" for f in files)


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_referenced_document_is_in_the_repository(path):
    if path == Path(__file__).resolve():
        return  # this file names missing documents on purpose
    text = path.read_text(encoding="utf-8", errors="replace")
    missing = sorted(r for r in _references(text) if (r.endswith(".md") or "." in Path(r).name)
                     and not _resolves(r, path))
    assert not missing, f"{path.relative_to(ROOT)} refers to documents that are not in the repository: {missing}"
