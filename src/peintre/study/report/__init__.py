"""The HTML report: one page organised like the study's questions, with no external resource.

The robot's parameters (question 1), its transforms, forward kinematics, Jacobian and M, C, G typeset
as MathML (questions 2, 3, 8), then each part: its equations, the reading, an interactive replay of its
runs (``player.js`` with the data embedded as compact JSON), the metric table (units, definitions,
starts, engine, rates, flags) and each experiment's figures (base64 PNG). Animations are the files next
to the page in the study folder.

The package, by job: :mod:`~peintre.study.report.page` assembles the page and writes it,
:mod:`~peintre.study.report.sections` writes each section (the robot, the symbolic model, the summary,
a part, an experiment), :mod:`~peintre.study.report.tables` the metric tables,
:mod:`~peintre.study.report.assets` what is embedded (the stylesheet, figures, the replay's data) and
:mod:`~peintre.study.report.cells` how one value or status is shown.
"""

from __future__ import annotations

from .cells import _status_badge as _status_badge
from .page import render_report, write_report
from .sections import _general_form_note as _general_form_note
from .sections import math_section, robot_table
from .tables import metrics_table

__all__ = ["write_report", "render_report", "robot_table", "math_section", "metrics_table"]
