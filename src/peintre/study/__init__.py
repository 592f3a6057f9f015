"""The study: experiments as data (TOML), run one or all, and the HTML report."""

from __future__ import annotations

from .config import ExperimentSpec, StudySpec, default_study_path, load_study, parse_override, parse_study
from .report import render_report, write_report
from .runner import ExperimentReport, run_experiment, run_study

__all__ = [
    "ExperimentSpec",
    "StudySpec",
    "default_study_path",
    "load_study",
    "parse_override",
    "parse_study",
    "render_report",
    "write_report",
    "ExperimentReport",
    "run_experiment",
    "run_study",
    "versions",
]


def versions() -> dict[str, str]:
    """Versions of peintre and the libraries a study depends on (recorded on the report)."""
    from importlib import metadata

    out = {}
    for pkg in ("peintre", "numpy", "scipy", "numba", "sympy", "matplotlib"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out
