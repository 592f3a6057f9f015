"""The notebook display hook: the data classes' ``_repr_html_`` ask here for their HTML.

The classes stand low in the house (the arm in :mod:`peintre.model`, the Result just above it) while
their HTML needs higher rooms (the drawing of an arm needs its kinematics). :mod:`peintre.display`,
imported by ``import peintre``, registers one renderer per class here, so every import still points down.

Examples
--------
>>> class Probe:
...     pass
>>> html(Probe()) is None
True
>>> register(Probe, lambda obj: "<b>probe</b>")
>>> html(Probe())
'<b>probe</b>'
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["register", "html"]

_RENDERERS: dict[type, Callable[[Any], str]] = {}


def register(cls: type, renderer: Callable[[Any], str]) -> None:
    """Show instances of ``cls`` (and of its subclasses) in a notebook as ``renderer(obj)``."""
    _RENDERERS[cls] = renderer


def html(obj: Any) -> str | None:
    """The HTML of ``obj`` from the renderer of its class (or its nearest base), ``None`` if none is registered.

    ``None`` makes IPython fall back to the text ``repr``.
    """
    for cls in type(obj).__mro__:
        renderer = _RENDERERS.get(cls)
        if renderer is not None:
            return renderer(obj)
    return None
