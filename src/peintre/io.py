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

from .model import LINK_FIELDS, PlanarArm
from .results import Result

__all__ = ["atomic_write_bytes", "atomic_write_text", "save_result", "load_result", "save_json", "to_jsonable"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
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


def _arm_dict(arm: PlanarArm) -> dict[str, Any]:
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
    """Load a :class:`Result` written by :func:`save_result`."""
    with np.load(Path(path), allow_pickle=False) as z:
        header = json.loads(bytes(z["__header__"]).decode())
        series = {k.split("/", 1)[1]: z[k] for k in z.files if k.startswith("series/")}
        arm = None
        if header.get("arm"):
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
