"""Running a sweep: points in chunks, one compiled batch per chunk, chunks on ``dask.distributed``.

A chunk (:func:`run_chunk`) builds the arrays of its points (:func:`~peintre.sweeps.binding.batch_arrays`),
runs ONE :func:`~peintre._kernels.sweep.sweep_batch` call per time grid (one call unless ``duration``, ``dt``,
``control_dt`` or ``integrator`` are factors) and writes its Parquet file. The driver (:func:`run_sweep`)
submits the chunks that have no file yet to a ``LocalCluster`` (one single-threaded worker process per
core, Dask's monitors slowed: :data:`peintre.sweeps._dask.QUIET`) or to the scheduler at ``scheduler``;
``scheduler="inline"`` runs them in this process (all numba threads), without Dask. Every worker loads the
compiled batch before its first chunk (:func:`warm_up`) and runs its chunks on exactly ``ChunkTask.threads``
numba threads (one in a Dask worker: an idle second numba thread spin-waits, ~6 % of a chunk's CPU). A worker
that dies is replaced by its nanny, warmed up again, and the scheduler reruns its chunk.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np

from .._kernels.codes import Status
from .._kernels.sweep import METRICS, want_mask
from ..errors import ArgumentTypeError, ConfigError, OutputPathError, locate
from ..io import check_output_dir
from . import storage
from .binding import STRUCTURAL, batch_arrays, binding, own_tables
from .design import Design, make_design
from .kernel import point_params, run_kernel
from .preflight import check_design_size, plan_sweep
from .spec import SweepSpec

__all__ = ["ChunkTask", "ChunkStats", "SweepRun", "run_chunk", "run_sweep", "default_chunk_size", "INLINE"]

#: ``scheduler=INLINE``: run the chunks in this process, without Dask.
INLINE = "inline"
#: Robot-steps per chunk the default chunk size aims at (~1-2 s of one core: Dask's ~1 ms per task vanishes).
CHUNK_STEPS = 2e6
#: Chunks submitted per worker ahead of their turn (the rest are made as chunks finish).
IN_FLIGHT = 4
#: Largest per-chunk memory of the noise and reference tables (bytes).
CHUNK_BYTES = 64e6


@dataclass(frozen=True)
class ChunkTask:
    """What a worker needs to run chunk ``index``: the spec, its points (from ``start``), the folder."""

    spec: SweepSpec
    index: int
    start: int
    points: Design
    out: str
    threads: int = 1


@dataclass(frozen=True)
class ChunkStats:
    """What a chunk reports: its points, robot-steps (control periods), wall and CPU time of its thread (s),
    divergences, the worker's process id, and when it started and ended (``time.time()``, s)."""

    index: int
    points: int
    steps: int
    seconds: float
    diverged: int
    pid: int
    cpu_s: float = math.nan
    t_start: float = math.nan
    t_end: float = math.nan


@dataclass(frozen=True)
class SweepRun:
    """Summary of :func:`run_sweep`.

    Parameters
    ----------
    out : Path
    n_points, n_chunks, chunk_size : int
    chunks_run, chunks_skipped : int
        Chunks computed now, and chunks found finished (resume).
    wall_s : float
        Wall time of the chunks' phase (s), from the first submission to the last file.
    robot_steps : int
        Control periods simulated now.
    compute_s : float
        Sum of the chunks' own times (s): ``compute_s / (wall_s x workers)`` is the workers' busy share.
    workers : int
    stats : list of ChunkStats
    startup_s : float
        Wall time before the first chunk (s): starting the cluster (if the sweep starts one) and loading the
        compiled batch in every worker (:func:`warm_up`).
    plan : SweepPlan
        The plan made before any work (:func:`peintre.sweeps.preflight.plan_sweep`): size, memory of a
        chunk, the preflight's counts of the points ``peintre run`` would refuse or warn about.
    plan_s : float
        Wall time of the plan (s): ~0.1 ms per point checked, at most :data:`~peintre.sweeps.preflight.CHECK_POINTS`.
    """

    out: Path
    n_points: int
    n_chunks: int
    chunk_size: int
    chunks_run: int
    chunks_skipped: int
    wall_s: float
    robot_steps: int
    compute_s: float
    workers: int
    stats: list[ChunkStats] = field(default_factory=list)
    startup_s: float = math.nan
    plan: Any = None
    plan_s: float = math.nan

    @property
    def robot_steps_per_s(self) -> float:
        """Throughput of this run (control periods per second of wall time)."""
        return self.robot_steps / self.wall_s if self.wall_s > 0 else math.nan


def run_chunk(task: ChunkTask) -> ChunkStats:
    """Compute chunk ``task.index`` and write ``DIR/results/chunk-XXXXXX.parquet``; return its stats."""
    t0, c0, e0 = time.perf_counter(), time.thread_time(), time.time()
    spec = task.spec
    b = binding(spec.experiment, spec.arm)
    rows = task.points.rows(0, task.points.n)
    params = [point_params(spec, b, r) for r in rows]
    groups: dict[tuple, list[int]] = {}
    for j, p in enumerate(params):
        groups.setdefault(tuple(getattr(p, k) for k in STRUCTURAL), []).append(j)
    out = np.empty((len(params), len(METRICS)))
    infos = np.zeros((len(params), 5), dtype=np.int64)
    at = np.full(len(params), math.nan)
    steps = 0
    want = want_mask(spec.metrics)
    for members in groups.values():
        x = batch_arrays(b, [params[j] for j in members])
        out[members], infos[members] = run_kernel(x, want, task.threads, x.n_ticks)
        div = infos[members, 0] != Status.COMPLETED
        at[np.asarray(members)[div]] = np.minimum(infos[members, 1][div], x.n_ticks) * x.h
        steps += len(members) * x.n_ticks
    storage.write_chunk(Path(task.out), task.index, _columns(spec, task, rows, out, infos, at))
    n_div = int((infos[:, 0] != Status.COMPLETED).sum())
    return ChunkStats(task.index, len(params), steps, time.perf_counter() - t0, n_div, os.getpid(),
                      time.thread_time() - c0, e0, time.time())


def _columns(spec: SweepSpec, task: ChunkTask, rows: Sequence[Mapping[str, Any]], out: np.ndarray,
             infos: np.ndarray, at: np.ndarray) -> dict:
    cols: dict[str, Any] = {"index": np.arange(task.start, task.start + len(rows), dtype=np.int64),
                            "seed": np.array([r["seed"] for r in rows], dtype=np.int64)}
    for name in spec.names:
        if name != "seed":
            vals = [r[name] for r in rows]
            cols[name] = vals if isinstance(vals[0], (list, str)) else np.asarray(vals)
    diverged = infos[:, 0] != Status.COMPLETED
    for m in spec.metrics:
        if m == "diverged":
            cols[m] = diverged
        elif m == "diverged_at":
            cols[m] = at
        else:
            cols[m] = out[:, METRICS.index(m)]
    if "diverged" not in cols:
        cols["diverged"] = diverged
    return cols


def default_chunk_size(spec: SweepSpec, design: Design) -> int:
    """Points per chunk: ~:data:`CHUNK_STEPS` robot-steps, per-point tables (noise, reference) within
    :data:`CHUNK_BYTES`, and at least 16 chunks.

    Depends only on the spec (not on the workers), so that a resumed sweep keeps its chunks.
    """
    b = binding(spec.experiment, spec.arm)
    p = b.point({**b.defaults, **spec.fixed})
    ticks = max(1, round(float(p.duration) / float(p.control_dt)))
    noisy, own_reference = own_tables(b, spec.names, spec.fixed)
    per_point = 64 + 8 * (ticks + 1) * b.arm.n * (2 * noisy + 3 * own_reference)  # noise (2N), reference (3N)
    size = min(CHUNK_STEPS / ticks, CHUNK_BYTES / per_point, math.ceil(design.n / 16))
    return max(1, int(size))


def _tasks(spec: SweepSpec, design: Design, size: int, todo: Sequence[int], out: Path,
           threads: int) -> Iterator[ChunkTask]:
    """The chunks to run, made as they are submitted."""
    for c in todo:
        yield ChunkTask(spec, c, c * size, design.slice(c * size, (c + 1) * size), str(out), threads)


def run_sweep(spec: SweepSpec, out: str | Path, *, scheduler: str | None = None, workers: int | None = None,
              client: Any = None, chunk_size: int | None = None, progress: bool = True,
              on_chunk: Callable[[ChunkStats], None] | None = None) -> SweepRun:
    """Run the chunks of ``spec`` that ``out`` does not hold yet (see the module docstring).

    ``on_chunk(stats)`` is called in the driver after each chunk file is written (a KeyboardInterrupt
    raised there, as from Ctrl-C, cancels the rest: finished chunk files stay, temporaries are removed).
    """
    if not isinstance(out, (str, os.PathLike)):
        raise ArgumentTypeError(f"expected a folder path, got {type(out).__name__} {out!r}", key="out", value=out)
    out = Path(out)
    try:  # every refusal before the work names the spec file
        return _run_sweep(spec, out, scheduler, workers, client, chunk_size, progress, on_chunk)
    except ConfigError as exc:
        locate(exc, spec.source)
        raise


def _run_sweep(spec: SweepSpec, out: Path, scheduler: str | None, workers: int | None, client: Any,
               chunk_size: int | None, progress: bool, on_chunk: Callable[[ChunkStats], None] | None) -> SweepRun:
    _check_options(out, scheduler, workers, client, spec.source)
    check_design_size(spec)
    design = make_design(spec)
    size = chunk_size or spec.chunk_size or default_chunk_size(spec, design)
    old = storage.read_manifest(out, None, source=spec.source)  # another spec's folder: refused below, after the plan
    old = old if old is not None and old.get("digest") == spec.digest() else None
    if old is not None and old["chunk_size"] != size and (chunk_size or spec.chunk_size):
        raise ConfigError(f"{out} was started with chunk_size = {old['chunk_size']}, not {size}: its chunk files are "
                          "kept; resume with that chunk_size or choose another --out folder",
                          source=spec.source, key="chunk_size", value=size)
    size = int(old["chunk_size"]) if old is not None else size
    inline = scheduler == INLINE and client is None
    local = 1 if inline or client is not None or scheduler else (workers or os.cpu_count() or 1)
    t_plan = time.perf_counter()
    plan = plan_sweep(spec, design, size, concurrent=local, threads=_inline_threads() if inline else 1)
    plan_s = time.perf_counter() - t_plan
    n_chunks = plan.n_chunks
    storage.check_manifest(out, {"digest": spec.digest(), "experiment": spec.experiment, "n_points": design.n,
                                 "chunk_size": size, "n_chunks": n_chunks}, source=spec.source)
    storage.clean_temporaries(out)
    done = storage.done_chunks(out)
    _set_aside_damaged(out, done, size, design.n)
    todo = [c for c in range(n_chunks) if c not in done]
    t_start = time.perf_counter()
    engine = _Engine(scheduler, workers, client, spec, design.point(0) if todo else None)
    try:
        t0 = time.perf_counter()
        stats = engine.run(_tasks(spec, design, size, todo, out, engine.threads), _Progress(progress, design, size,
                                                                                             len(done)), on_chunk)
        wall = time.perf_counter() - t0
    finally:
        engine.close()
        storage.clean_temporaries(out)
    return SweepRun(out, design.n, n_chunks, size, len(stats), len(done), wall, sum(s.steps for s in stats),
                    sum(s.seconds for s in stats), engine.workers, stats, t0 - t_start, plan, plan_s)


def _set_aside_damaged(out: Path, done: set[int], size: int, n: int) -> None:
    """A damaged chunk file (truncated, overwritten) is set aside under a hidden name, said with a warning,
    and dropped from ``done``: the chunk runs again (a run is deterministic, so it gives the same rows)."""
    import warnings

    for c, why in storage.damaged_chunks(out, done, lambda c: min(size, n - c * size)).items():
        aside = storage.set_aside(out, c)
        done.discard(c)
        warnings.warn(f"{storage.chunk_path(out, c)} is damaged ({why}): kept as {aside.name}, and the chunk "
                      "is run again", UserWarning, stacklevel=3)


def _inline_threads() -> int:
    import numba

    return numba.get_num_threads()


def _check_options(out: Path, scheduler: str | None, workers: int | None, client: Any, source: str) -> None:
    """Refuse contradictory or impossible options (ConfigError naming the option) before any work."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"expected a whole number of worker processes >= 1, got {workers!r}", key="workers",
                          value=workers)
    if workers is not None and (scheduler or client is not None):
        where = "--scheduler inline runs in this process" if scheduler == INLINE else (
            "the cluster at --scheduler (or the given client) has its own workers")
        raise ConfigError(f"--workers sets the worker processes of the LocalCluster a sweep starts; {where}: drop "
                          "--workers or --scheduler", key="workers", value=workers)
    if scheduler is not None and client is not None:
        raise ConfigError("give a scheduler address or a client, not both", key="scheduler", value=scheduler)
    if scheduler is not None and scheduler != INLINE:
        check_scheduler(scheduler, source)
    try:
        check_output_dir(out, source=None)
    except OutputPathError as exc:  # the spec file and the key named too
        raise OutputPathError(f"--out {exc}", source=source, key="out", value=str(out)) from exc


#: Seconds a scheduler address is given to answer before the sweep is refused (nothing written yet).
SCHEDULER_TIMEOUT_S = 3.0
_SCHEMES = {"tcp": 8786, "tls": 8786, "ws": 8786, "wss": 8786}


def check_scheduler(address: Any, source: str) -> None:
    """Refuse (ConfigError, key ``scheduler``) an address that is malformed or where nothing answers within
    :data:`SCHEDULER_TIMEOUT_S`, before the sweep writes anything (its ``sweep.json`` included)."""
    import re
    import socket

    want = ("expected the address of a running Dask scheduler such as tcp://127.0.0.1:8786 (`dask scheduler` "
            "prints it), or 'inline' to run in this process")
    m = re.fullmatch(r"(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+)(?::(?P<port>[0-9]+))?",
                     address) if isinstance(address, str) else None
    if m is None or (m["scheme"] or "tcp") not in _SCHEMES or (m["port"] and not 0 < int(m["port"]) < 65536):
        raise ConfigError(f"--scheduler {address!r} is not an address: {want}", source=source, key="scheduler",
                          value=address)
    host, port = m["host"].strip("[]"), int(m["port"] or _SCHEMES[m["scheme"] or "tcp"])
    try:
        socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        why = f"no answer within {SCHEDULER_TIMEOUT_S:g} s" if isinstance(exc, TimeoutError) else (
            exc.strerror or str(exc))
        raise ConfigError(f"--scheduler {address}: no Dask scheduler answers at {host}:{port} ({why}): {want}; "
                          "nothing was written", source=source, key="scheduler", value=address) from exc


class _Progress:
    """A rich progress bar: points done, robot-steps/s, time left (or nothing when ``show`` is False)."""

    def __init__(self, show: bool, design: Design, size: int, n_done: int) -> None:
        self.show, self.total = show, design.n
        self.done = min(n_done * size, design.n)
        self.steps, self.t0, self.bar, self.task = 0, time.perf_counter(), None, None

    def __enter__(self) -> _Progress:
        if self.show:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("points"),
                                TextColumn("{task.fields[rate]}"), TimeRemainingColumn())
            self.bar.start()
            self.task = self.bar.add_task("sweep", total=self.total, completed=self.done, rate="")
        return self

    def update(self, s: ChunkStats) -> None:
        self.steps += s.steps
        self.done += s.points
        if self.bar is not None:
            rate = self.steps / max(time.perf_counter() - self.t0, 1e-9)
            self.bar.update(self.task, completed=self.done, rate=f"{rate:.3g} robot-steps/s")

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.stop()


class _Engine:
    """Where the chunks run: in this process, a new LocalCluster, an existing scheduler or a given Client;
    on Dask, every worker loads the compiled batch (with ``point``, a design row) before the first chunk."""

    def __init__(self, scheduler: str | None, workers: int | None, client: Any, spec: SweepSpec,
                 point: Mapping[str, Any] | None) -> None:
        self.client, self.cluster, self.own = client, None, client is None
        if scheduler == INLINE and client is None:
            import numba

            self.threads, self.workers = numba.get_num_threads(), 1
            return
        self.threads = 1
        from . import _dask

        if client is None:
            if scheduler:
                from dask.distributed import Client

                self.client = Client(scheduler, timeout=f"{10 * SCHEDULER_TIMEOUT_S:g}s")
            else:
                self.cluster, self.client = _dask.local_cluster(workers)
        if point is not None:
            _dask.warm_workers(self.client, spec, point)
        self.workers = len(self.client.scheduler_info()["workers"])

    def run(self, tasks: Iterator[ChunkTask], bar: _Progress, on_chunk: Any) -> list[ChunkStats]:
        """Run the chunks, at most :data:`IN_FLIGHT` per worker submitted at a time."""
        stats: list[ChunkStats] = []
        with bar:
            if self.client is None:
                for t in tasks:
                    stats.append(run_chunk(t))
                    bar.update(stats[-1])
                    if on_chunk is not None:
                        on_chunk(stats[-1])
                return stats
            from dask.distributed import as_completed

            futures = {self.client.submit(run_chunk, t, pure=False) for t in islice(tasks, IN_FLIGHT * self.workers)}
            pending = as_completed(futures)
            try:
                for fut in pending:
                    futures.discard(fut)
                    stats.append(fut.result())
                    for t in islice(tasks, 1):
                        nxt = self.client.submit(run_chunk, t, pure=False)
                        futures.add(nxt)
                        pending.add(nxt)
                    bar.update(stats[-1])
                    if on_chunk is not None:
                        on_chunk(stats[-1])
            except BaseException as exc:
                self.client.cancel(list(futures))
                interrupt = _interrupt_of(exc)
                if interrupt is not None:  # Ctrl-C, however deep in Dask's waiting it landed: the user's own
                    raise interrupt from None
                raise
        return stats

    def close(self) -> None:
        if self.own and self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _interrupt_of(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C behind ``exc``: ``exc`` itself, or the KeyboardInterrupt that was being handled when it was
    raised (the interrupt can land inside ``as_completed``'s condition variable, whose exit then fails with
    "cannot release un-acquired lock": the user pressed Ctrl-C, the sweep must exit 130, not report a crash);
    None for any other error."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__context__
    return None
