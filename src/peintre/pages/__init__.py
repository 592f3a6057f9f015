"""The HTML pages' template engine: Jinja2, autoescaped, the templates under ``peintre/pages/templates``.

The study's report (``report.html.j2`` and the macros of its sections, ``macros.html.j2``) and a sweep's page
(``sweep.html.j2``) are written from these templates; the Python side gives them plain data, and every value
is escaped unless a template marks it ``|safe`` (markup peintre made itself: its stylesheet, the player's
script and JSON data, the MathML of the symbolic model, figures as data URIs).
"""

from __future__ import annotations

import functools
from typing import Any

import jinja2

__all__ = ["environment", "render", "macro"]


@functools.cache
def environment() -> jinja2.Environment:
    """The one environment of the pages' templates (autoescaped; an undefined name is an error)."""
    return jinja2.Environment(loader=jinja2.PackageLoader("peintre.pages", "templates"),
                              autoescape=jinja2.select_autoescape(("html", "j2")), undefined=jinja2.StrictUndefined,
                              keep_trailing_newline=True)


def render(name: str, **context: Any) -> str:
    """Template ``name`` rendered with ``context``."""
    return environment().get_template(name).render(**context)


def macro(name: str, *args: Any) -> str:
    """The macro ``name`` of ``macros.html.j2`` called with ``args`` (a fragment of the page, escaped).

    Examples
    --------
    >>> macro("status_badge", "warning")
    "<span class='warn'>warning</span>"
    """
    return str(getattr(environment().get_template("macros.html.j2").module, name)(*args))
