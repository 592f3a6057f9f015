"""The HTML report: one page organised like the study's questions, with no external resource.

The robot's parameters (question 1), its transforms, forward kinematics, Jacobian and M, C, G typeset
as MathML (questions 2, 3, 8), then each part: its equations, the reading, an interactive replay of its
runs (``player.js`` with the data embedded as compact JSON), the metric table (units, definitions,
starts, engine, rates, flags) and each experiment's figures (base64 PNG). Animations are the files next
to the page in the study folder.

The HTML comes from Jinja2 templates (:mod:`peintre.pages`: ``report.html.j2`` and the macros of
``macros.html.j2``, autoescaped); the Python side gives them plain data. The package, by job:
:mod:`~peintre.study.report.page` assembles the page and writes it, :mod:`~peintre.study.report.sections`
gives each section's data (the robot, the symbolic model, the summary, a part, an experiment),
:mod:`~peintre.study.report.tables` the metric tables, :mod:`~peintre.study.report.assets` what is embedded
(the stylesheet, figures, the replay's data) and :mod:`~peintre.study.report.cells` how one value is
written.
"""

from __future__ import annotations

from ...pages import macro
from .page import render_report, write_report
from .sections import _general_form_note as _general_form_note
from .sections import math_section, robot_table
from .tables import metrics_table


def _status_badge(status: str) -> str:
    """``ok`` in green, ``warning`` in amber, anything else (``failed``, ``interrupted``) in red.

    Examples
    --------
    >>> _status_badge("failed")
    "<span class='fail'>failed</span>"
    """
    return macro("status_badge", status)

__all__ = ["write_report", "render_report", "robot_table", "math_section", "metrics_table"]
