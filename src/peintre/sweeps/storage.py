"""Sweep results on disk: a Parquet dataset ``DIR/results/`` of one file per chunk, and ``DIR/sweep.json``.

A chunk file is written under a hidden temporary name (``.chunk-000012.parquet.<pid>.tmp``, which Parquet
readers skip) and renamed in one step: a file named ``chunk-*.parquet`` is always whole. The manifest
``sweep.json`` holds the spec's digest and the chunking; a rerun with the same spec resumes (finished
chunks are kept), a different spec in the same folder is refused.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError

__all__ = ["chunk_path", "write_chunk", "done_chunks", "read_results", "check_manifest", "read_manifest",
           "clean_temporaries", "damaged_chunks", "set_aside"]

RESULTS = "results"
MANIFEST = "sweep.json"


def chunk_path(out: Path, c: int) -> Path:
    """``DIR/results/chunk-000012.parquet``."""
    return Path(out) / RESULTS / f"chunk-{c:06d}.parquet"


def _arrow_column(values: Any) -> Any:
    import pyarrow as pa

    arr = np.asarray(values) if not isinstance(values, list) else None
    if arr is not None and arr.dtype != object:
        return pa.array(arr)
    seq = list(values)
    if seq and isinstance(seq[0], (list, tuple)):
        return pa.array([[float(x) for x in v] for v in seq], type=pa.list_(pa.float64()))
    return pa.array(seq)


def write_chunk(out: Path, c: int, columns: Mapping[str, Any]) -> Path:
    """Write one chunk's rows (columns of equal length) atomically; returns the final path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    final = chunk_path(out, c)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    table = pa.table({k: _arrow_column(v) for k, v in columns.items()})
    pq.write_table(table, tmp)
    os.replace(tmp, final)
    return final


def done_chunks(out: Path) -> set[int]:
    """Indices of the chunks whose file exists (whole, by construction)."""
    folder = Path(out) / RESULTS
    if not folder.is_dir():
        return set()
    return {int(p.stem.split("-")[1]) for p in folder.glob("chunk-*.parquet")}


def damaged_chunks(out: Path, chunks: set[int], rows: Callable[[int], int]) -> dict[int, str]:
    """The chunk files among ``chunks`` that cannot be read whole, or hold another number of rows than
    ``rows(c)`` or other points: ``{chunk: what is wrong}`` (a chunk file is whole by construction, unless
    something outside peintre damaged it)."""
    import pyarrow.parquet as pq

    bad: dict[int, str] = {}
    for c in sorted(chunks):
        try:
            table = pq.read_table(chunk_path(out, c))
            index = table.column("index").to_numpy() if "index" in table.column_names else None
        except Exception as exc:  # noqa: BLE001 (pyarrow raises several kinds for a damaged file)
            bad[c] = f"{type(exc).__name__}: {exc}"
            continue
        if table.num_rows != rows(c):
            bad[c] = f"{table.num_rows} rows, expected {rows(c)}"
        elif index is None or (index.size and (int(index.min()) != c * rows(0) or int(index.max()) !=
                                                c * rows(0) + rows(c) - 1)):
            bad[c] = "not the points of this chunk (its 'index' column)"
    return bad


def set_aside(out: Path, c: int) -> Path:
    """Rename a damaged chunk file to a hidden name that Parquet readers skip (kept, never deleted)."""
    src = chunk_path(out, c)
    dst = src.with_name(f".damaged-{src.name}")
    k = 1
    while dst.exists():
        dst, k = src.with_name(f".damaged-{k}-{src.name}"), k + 1
    os.replace(src, dst)
    return dst


def clean_temporaries(out: Path) -> int:
    """Remove the temporary files an interrupted run left; returns how many."""
    folder = Path(out) / RESULTS
    gone = 0
    for p in folder.glob(".chunk-*.tmp") if folder.is_dir() else ():
        p.unlink(missing_ok=True)
        gone += 1
    return gone


def read_results(out: Path) -> Any:
    """The whole dataset as one ``pyarrow.Table`` sorted by point index."""
    import pyarrow.dataset as ds

    table = ds.dataset(Path(out) / RESULTS, format="parquet").to_table()
    return table.sort_by("index")


def check_manifest(out: Path, manifest: Mapping[str, Any], *, source: str) -> dict[str, Any]:
    """Write ``DIR/sweep.json`` or check it against ``manifest`` (same digest); returns the stored one.

    The chunk size of a resumed sweep is the stored one (so finished chunks keep their meaning).
    """
    old = read_manifest(out, manifest["digest"], source=source)
    if old is not None:
        return old
    path = Path(out) / MANIFEST
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(dict(manifest), indent=2, sort_keys=True))
    os.replace(tmp, path)
    return dict(manifest)


def read_manifest(out: Path, digest: str | None, *, source: str) -> dict[str, Any] | None:
    """The stored manifest of ``out`` (None if there is none), refused (ConfigError, key ``out``) when it
    cannot be read or belongs to another spec than ``digest`` (not checked if None); writes nothing."""
    path = Path(out) / MANIFEST
    if not path.exists():
        return None
    try:
        old = json.loads(path.read_text())
        stored = old.get("digest")
    except (OSError, ValueError, AttributeError) as exc:
        raise ConfigError(f"{path} is not a sweep manifest ({exc}): choose another --out folder or delete that one",
                          source=source, key="out") from exc
    if digest is not None and stored != digest:
        raise ConfigError(
            f"{path} belongs to another sweep (digest {stored}, this spec {digest}): its "
            f"{len(done_chunks(out))} chunk files are kept; choose another --out folder, or delete that one to "
            "start over", source=source, key="out")
    return old


def columns_of(rows: Sequence[Mapping[str, Any]], names: Sequence[str]) -> dict[str, list[Any]]:
    """Rows (dicts) to columns ``names``."""
    return {k: [r[k] for r in rows] for k in names}
