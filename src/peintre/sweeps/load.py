"""A sweep specification read and checked whole before any work: its keys and types (:mod:`.spec`), then its
values probed (:func:`.preflight.probe`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .preflight import probe
from .spec import SweepSpec, read_spec, read_spec_file

__all__ = ["load_spec", "parse_spec"]


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep TOML file (a ConfigError naming the file and key otherwise).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d, "s.toml")
    ...     _ = f.write_text('experiment = "track-computed-torque"\\n[factors]\\nomega = [10.0, 20.0]\\n')
    ...     load_spec(f).names
    ('omega',)
    """
    return probe(read_spec_file(path))


def parse_spec(data: Mapping[str, Any] | SweepSpec, *, source: str = "<spec>") -> SweepSpec:
    """Check a sweep given as a mapping (the parsed TOML) and return the :class:`SweepSpec`.

    Examples
    --------
    >>> s = parse_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"],
    ...                 "factors": {"omega": [10.0, 20.0], "payload": [0.0, 0.5, 1.0]}})
    >>> s.design, s.names
    ('grid', ('omega', 'payload'))
    """
    return data if isinstance(data, SweepSpec) else probe(read_spec(data, source=source))
