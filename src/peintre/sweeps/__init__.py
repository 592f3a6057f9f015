"""Sweeps: thousands to millions of closed-loop runs over gains, payloads, noise and starts, on Dask.

``peintre sweep SPEC --out DIR`` and :func:`sweep` run a control experiment at every point of a design
(:mod:`~peintre.sweeps.spec`, :mod:`~peintre.sweeps.design`), in chunks that are each one compiled batch
computing the metrics inside the batch (:mod:`~peintre._kernels.sweep`, :mod:`~peintre.sweeps.binding`), on
``dask.distributed`` (:mod:`~peintre.sweeps.execute`), into a Parquet dataset ``DIR/results/``
(:mod:`~peintre.sweeps.storage`) and a page ``DIR/sweep.html`` (:mod:`~peintre.sweeps.report`), after a plan
made before any work (:mod:`~peintre.sweeps.preflight`: size, memory, the points' feasibility).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from .execute import INLINE, ChunkStats, SweepRun, run_sweep
from .load import load_spec, parse_spec
from .spec import SweepSpec

__all__ = ["sweep", "SweepSpec", "SweepRun", "load_spec", "parse_spec", "INLINE"]


def sweep(spec: str | Path | Mapping[str, Any] | SweepSpec, out: str | Path = "sweep-output", *,
          scheduler: str | None = None, workers: int | None = None, client: Any = None,
          chunk_size: int | None = None, progress: bool = False, report: bool = True,
          on_chunk: Callable[[ChunkStats], None] | None = None) -> SweepRun:
    """Run a sweep: every point of ``spec``'s design, its metrics in ``out/results/``, and ``out/sweep.html``.

    Parameters
    ----------
    spec : path, mapping or SweepSpec
        A TOML file, its parsed table, or a checked spec (see :mod:`peintre.sweeps.spec`).
    out : path, optional
        The sweep's folder; a rerun with the same spec resumes there.
    scheduler : str, optional
        None: a new ``LocalCluster`` (one single-threaded worker process per core, ``workers`` of them);
        ``"inline"``: this process, no Dask; otherwise the address of a running Dask scheduler.
    workers : int, optional
        Worker processes of the LocalCluster (default: the number of cores).
    client : dask.distributed.Client, optional
        Run on this client instead (it is left open).
    chunk_size : int, optional
        Points per chunk (default from the spec, else ~2e6 robot-steps per chunk).
    progress : bool, optional
        Show a progress bar (points, robot-steps/s, time left).
    report : bool, optional
        Write ``out/sweep.html``.
    on_chunk : callable, optional
        Called with each chunk's :class:`~peintre.sweeps.execute.ChunkStats` as its file lands.

    Returns
    -------
    SweepRun
        Points, chunks run and found finished, wall time, robot-steps and throughput of this run.

    Raises
    ------
    ConfigError
        A bad spec (naming the key), before any point runs.

    Examples
    --------
    >>> import tempfile
    >>> spec = {"experiment": "track-computed-torque", "metrics": ["torque_peak", "diverged"],
    ...         "fixed": {"duration": 0.01, "spline_duration": 0.01}, "factors": {"omega": [10.0, 20.0]}}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     run = sweep(spec, d, scheduler="inline")
    ...     (run.n_points, run.chunks_run)
    (2, 2)
    """
    s = load_spec(spec) if isinstance(spec, (str, Path)) else parse_spec(spec)
    run = run_sweep(s, out, scheduler=scheduler, workers=workers, client=client, chunk_size=chunk_size,
                    progress=progress, on_chunk=on_chunk)
    if report:
        from .report import write_report

        write_report(out, s, run)
    return run
