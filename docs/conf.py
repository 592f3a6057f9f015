"""Sphinx configuration of peintre's documentation site (``make docs``; offline, warnings are errors).

The site is built from the repository as it is: the guides of ``docs/`` (Markdown, read by MyST), the
worked notebooks of ``examples/`` (copied into ``docs/notebooks/`` and executed by myst-nb, since their
outputs are not committed), and the API reference generated from the numpydoc docstrings (autosummary,
into ``docs/api/``). ``make docs`` also runs the default study into ``_build/extra/study-report/``,
which the site links and copies as is (``PEINTRE_DOCS_EXTRA`` names that folder). Nothing is fetched:
no intersphinx, no remote theme asset, MathJax not loaded (the guides' mathematics is plain text and the
report's is MathML).
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))

import peintre  # noqa: E402

project = "peintre"
author = "peintre developers"
copyright = "peintre developers"  # noqa: A001 (Sphinx's name)
release = version = peintre.__version__

extensions = [
    "myst_nb",
    "numpydoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
]

# -- sources -----------------------------------------------------------------------------------------
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints", "jupyter_execute"]
templates_path = ["_templates"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3
suppress_warnings = [
    # the guides link files of the repository (src/..., tests/..., benchmarks/...) that are not pages
    "myst.xref_missing",
]

# -- the notebooks: copied from examples/ and executed at each build -----------------------------------
NOTEBOOKS = HERE / "notebooks"


def _copy_notebooks() -> None:
    NOTEBOOKS.mkdir(exist_ok=True)
    for old in NOTEBOOKS.glob("*.ipynb"):
        old.unlink()
    for nb in sorted((ROOT / "examples").glob("*.ipynb")):
        shutil.copy2(nb, NOTEBOOKS / nb.name)


_copy_notebooks()
nb_execution_mode = os.environ.get("PEINTRE_DOCS_EXECUTE", "force")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
nb_execution_in_temp = True

# -- the API reference -------------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autosummary_ignore_module_all = True  # every public module (the automodule pages still follow __all__)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # numpydoc's Parameters say the types, shapes and units

# -- output ------------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"peintre {release}"
html_static_path: list[str] = []
_EXTRA = os.environ.get("PEINTRE_DOCS_EXTRA", "")
_EXTRA_DIR = ROOT / _EXTRA  # a relative path is read from the repository's root, where make runs
html_extra_path = [str(_EXTRA_DIR)] if _EXTRA and _EXTRA_DIR.is_dir() else []
html_show_sourcelink = False
html_last_updated_fmt = None


def setup(app):  # noqa: ANN001, ANN201 (Sphinx's hook)
    """Say so when the study report the front page links is missing (``make docs`` runs the study first)."""
    if not html_extra_path:
        from sphinx.util import logging

        logging.getLogger("peintre.docs").warning(
            "PEINTRE_DOCS_EXTRA names no folder: index links study-report/report.html, which this build lacks "
            "(make docs runs the default study and sets it)")
