"""On-disk cache of the symbolic derivation and of the generated code (internal).

Files live in ``$PEINTRE_CACHE_DIR/symbolic`` or, when that variable is unset,
``$XDG_CACHE_HOME/peintre/symbolic`` (default ``~/.cache/peintre/symbolic``). Every file starts with
a header line holding the SHA-256 of its body; a file whose header or checksum does not match (a
truncated, edited or foreign file) is ignored and rewritten. Files are written atomically.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

from ..io import atomic_write_text

#: Bump when the derivation or the generated code changes: old cache files are then ignored.
VERSION = "1"

_HEADER = "# peintre.symbolic cache"

#: Counters read by the tests (how often the expensive steps really ran).
STATS: dict[str, int] = {"derive": 0, "codegen": 0, "disk_read": 0, "disk_write": 0, "disk_rejected": 0}


def cache_dir() -> Path:
    """The folder of the symbolic cache (read from the environment at each call).

    Examples
    --------
    >>> cache_dir().name
    'symbolic'
    """
    root = os.environ.get("PEINTRE_CACHE_DIR")
    if root:
        return Path(root).expanduser() / "symbolic"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "peintre" / "symbolic"


def cache_path(kind: str, n: int) -> Path:
    """Path of the cache file of ``kind`` (``"expr"``, ``"expr-general"`` or ``"code"``) for ``n`` joints."""
    suffix = {"expr": "txt", "expr-general": "txt", "code": "py"}[kind]
    return cache_dir() / f"{kind}_n{n}_v{VERSION}.{suffix}"


def _header(kind: str, n: int, body: str) -> str:
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    return f"{_HEADER} kind={kind} n={n} version={VERSION} sha256={digest}\n"


def read(kind: str, n: int) -> str | None:
    """The body of a valid cache file, or ``None`` when it is missing or corrupt."""
    path = cache_path(kind, n)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    head, sep, body = text.partition("\n")
    if not sep or head + "\n" != _header(kind, n, body):
        STATS["disk_rejected"] += 1
        return None
    STATS["disk_read"] += 1
    return body


def reject(kind: str, n: int) -> None:
    """Count a cache file that passed the checksum but could not be used (it is rewritten later)."""
    STATS["disk_rejected"] += 1
    STATS["disk_read"] -= 1


def write(kind: str, n: int, body: str) -> None:
    """Write a cache file atomically; a folder that cannot be written only costs a warning."""
    path = cache_path(kind, n)
    try:
        atomic_write_text(path, _header(kind, n, body) + body)
    except OSError as exc:
        warnings.warn(f"peintre.symbolic: cannot write the cache file {path}: {exc}", stacklevel=3)
        return
    STATS["disk_write"] += 1
