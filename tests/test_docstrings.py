"""Every public name has a numpydoc docstring; public functions state parameters and show an example."""

from __future__ import annotations

import inspect

import pytest

import peintre

PUBLIC = [n for n in peintre.__all__ if inspect.isfunction(getattr(peintre, n)) or inspect.isclass(getattr(peintre, n))]
DATA_CLASSES_WITHOUT_EXAMPLES = {"BatchResult", "Diagnostics", "IKResult"}  # returned, not built by users


@pytest.mark.parametrize("name", PUBLIC)
def test_public_name_is_documented(name):
    obj = getattr(peintre, name)
    doc = inspect.getdoc(obj) or ""
    assert len(doc.splitlines()[0]) > 10 if doc else False, f"{name} has no summary line"
    if inspect.isclass(obj) and issubclass(obj, (Exception, Warning)):
        return
    if inspect.isfunction(obj):
        params = [p for p in inspect.signature(obj).parameters.values() if p.name not in ("self", "cls")]
        if params:
            assert "Parameters\n----------" in doc, f"{name}: no Parameters section"
            for p in params:
                if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                    continue
                assert p.name in doc, f"{name}: parameter {p.name!r} is not documented"
    if name not in DATA_CLASSES_WITHOUT_EXAMPLES:
        assert "Examples\n--------" in doc and ">>>" in doc, f"{name}: no doctested example"
