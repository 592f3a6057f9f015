"""Saving and loading results and metrics, atomically (no half-written file is ever left)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArgumentTypeError, DamagedFile, OutputPathError
from .model import LINK_FIELDS, PlanarArm
from .model_spatial import SpatialArm
from .results import Result

__all__ = ["atomic_write_bytes", "atomic_write_text", "save_result", "load_result", "save_json", "to_jsonable",
           "check_output_dir", "check_output_file"]


def _existing_ancestor(p: Path, source: str | None) -> Path:
    """The nearest existing folder above ``p``; an ancestor that is a file is refused by name."""
    for parent in p.parents:
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise OutputPathError(f"{p} lies under {parent}, which is a file, not a folder: expected a path "
                                      "inside a folder (the file is left as it is)", source=source, value=str(p))
            return parent
    return Path(".")


def _probe_writable(folder: Path, p: Path, source: str | None) -> None:
    """Create and remove a hidden file in ``folder``: a read-only or immutable folder is refused by name."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".peintre-probe-", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OutputPathError(f"cannot write into the folder {folder} ({exc.strerror or exc}): expected a folder "
                              "this user can write to (check its permissions, `lsattr` for an immutable one)",
                              source=source, value=str(p)) from exc


def check_output_dir(path: str | os.PathLike[str], *, source: str | None = "--out") -> Path:
    """Check that the folder ``path`` can be created or written into, before any work; writes nothing.

    Raises
    ------
    OutputPathError
        ``path`` is a file, lies under a file, or its folder (or the nearest existing one above it) cannot be
        written (read-only, immutable). ``source`` names the option for the message.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputPathError(f"{p} is a file, not a folder: expected a folder to write into (choose another "
                              "folder; the file is left as it is)", source=source, value=str(p))
    _probe_writable(p if p.is_dir() else _existing_ancestor(p, source), p, source)
    return p


def check_output_file(path: str | os.PathLike[str], *, source: str | None = "--out") -> Path:
    """Check that the file ``path`` can be written (atomically, beside itself), before any work; writes nothing.

    Raises
    ------
    OutputPathError
        ``path`` is a folder, lies under a file, or its folder cannot be written.
    """
    p = Path(path)
    if p.is_dir():
        raise OutputPathError(f"{p} is a folder: expected the name of a file to write (such as {p / 'FILE'})",
                              source=source, value=str(p))
    parent = p.parent if p.parent.is_dir() else _existing_ancestor(p, source)
    _probe_writable(parent, p, source)
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Raises
    ------
    OutputPathError
        ``path`` is a folder, lies under a file, or cannot be written; a file it would replace is kept.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"{path} is a folder: expected a file name to write", value=str(path))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        _existing_ancestor(path, None)  # a path under a file: said so
        raise OutputPathError(f"cannot write {path} ({exc.strerror or exc})", value=str(path)) from exc
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise OutputPathError(f"cannot write {path} ({exc.strerror or exc}): the file it would replace is kept",
                              value=str(path)) from exc
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write text (UTF-8) atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars and arrays (and non-finite floats, as strings) to plain JSON values."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else str(v)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def save_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented, key-sorted JSON, atomically."""
    return atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2, sort_keys=True) + "\n")


def _arm_dict(arm: PlanarArm | SpatialArm) -> dict[str, Any]:
    if isinstance(arm, SpatialArm):
        return {"kind": "spatial", **arm.to_dict()}
    d: dict[str, Any] = {k: getattr(arm, k).tolist() for k in LINK_FIELDS}
    d["gravity"] = arm.gravity.tolist()
    d["base_position"] = arm.base_position.tolist()
    d["base_angle"] = arm.base_angle
    d["name"] = arm.name
    d["source"] = arm.source
    return d


def save_result(result: Result, path: str | os.PathLike[str]) -> Path:
    """Save a :class:`Result` as one ``.npz`` file (arrays, with metadata and arm as JSON inside).

    Parameters
    ----------
    result : Result
    path : path-like
        Target file; ``.npz`` is appended when missing.

    Returns
    -------
    Path
        The written file.
    """
    import io as _io

    if not isinstance(result, Result):
        raise ArgumentTypeError(f"expected a Result, got {type(result).__name__}", key="result", value=result)
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    arrays: dict[str, np.ndarray] = {"t": result.t, "q": result.q, "qd": result.qd}
    if result.qdd is not None:
        arrays["qdd"] = result.qdd
    if result.tau is not None:
        arrays["tau"] = result.tau
    for k, v in result.series.items():
        arrays[f"series/{k}"] = v
    header = {"meta": to_jsonable(result.meta), "arm": _arm_dict(result.arm) if result.arm else None}
    arrays["__header__"] = np.frombuffer(json.dumps(header, sort_keys=True).encode(), dtype=np.uint8)
    buf = _io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def load_result(path: str | os.PathLike[str]) -> Result:
    """Load a :class:`Result` written by :func:`save_result`.

    Raises
    ------
    DamagedFile
        The file is not an npz archive written by :func:`save_result`, or it is truncated or damaged (the
        message names the file and what could not be read).
    """
    import zipfile
    import zlib

    path = Path(path)
    what = "expected a data.npz written by peintre (`peintre run` or save_result)"
    if not zipfile.is_zipfile(path):
        raise DamagedFile(f"not an npz archive (truncated, damaged or another kind of file): {what}",
                          source=str(path), value=str(path))
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in ("__header__", "t", "q", "qd") if k not in z.files]
            if missing:
                raise DamagedFile(f"holds no {missing[0]!r} array: {what}", source=str(path), value=str(path))
            return _result_of(z)
    except DamagedFile:
        raise
    except (OSError, EOFError, ValueError, KeyError, TypeError, zipfile.BadZipFile, zlib.error) as exc:
        raise DamagedFile(f"cannot be read ({type(exc).__name__}: {exc}): the file is truncated or damaged; "
                          f"{what}", source=str(path), value=str(path)) from exc


def _result_of(z: Any) -> Result:
    header = json.loads(bytes(z["__header__"]).decode())
    series = {k.split("/", 1)[1]: z[k] for k in z.files if k.startswith("series/")}
    arm = None
    if header.get("arm") and header["arm"].get("kind") == "spatial":
        arm = SpatialArm.from_dict({k: v for k, v in header["arm"].items() if k != "kind"})
    elif header.get("arm"):
        a = header["arm"]
        plain = ("name", "source", "base_angle")
        arm = PlanarArm(
            **{k: np.array(v, dtype=float) for k, v in a.items() if k not in plain},
            **{k: a[k] for k in plain if k in a},
        )
    return Result(
        t=z["t"], q=z["q"], qd=z["qd"],
        qdd=z["qdd"] if "qdd" in z.files else None,
        tau=z["tau"] if "tau" in z.files else None,
        series=series, meta=header.get("meta", {}), arm=arm,
    )
