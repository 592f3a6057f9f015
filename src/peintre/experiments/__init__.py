"""Named experiments: each is a function ``fn(arm, **params) -> Outcome``, registered with its defaults.

The study (``peintre.study``) runs them from TOML; the experiments themselves never plot.
Modules that define experiments are imported by :func:`load_all`.
"""

from __future__ import annotations

from .registry import EXPERIMENTS, Experiment, Outcome, experiment, get, load_all, names

__all__ = ["EXPERIMENTS", "Experiment", "Outcome", "experiment", "get", "load_all", "names"]
