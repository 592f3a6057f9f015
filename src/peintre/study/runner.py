"""Run experiments into folders, one folder per experiment, written atomically.

``DIR/<id>/`` holds ``metrics.json``, ``data.npz``, the figures (``*.png``) and the animation
(``animation.gif``, and ``animation.mp4``). Each experiment is built in a staging folder and swapped
into place whole, so an interrupt or a second run into the same folder never leaves a half-written one.
A failing experiment is recorded (with whatever partial result it produced) and the others still run.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import shutil
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from .. import display, errors
from .. import io as pio
from ..errors import Infeasible, PeintreError, RunTooLarge, UnknownNameError
from ..experiments import registry
from ..model import PlanarArm
from ..results import Result
from .config import ExperimentSpec, StudySpec

__all__ = ["ExperimentReport", "run_experiment", "run_study", "VIDEO_FORMATS"]

VIDEO_FORMATS = ("gif", "mp4")
_META_KEYS = (
    "integrator",
    "dt",
    "control_dt",
    "wall_time_s",
    "compile_time_s",
    "success",
    "message",
    "warnings",
    "findings",
    "energy_drift_rel",
    "sigma_min_min",
    "saturated_fraction",
    "engine",
    "engine_reason",
    "engine_parts",
    "status",
)


@dataclass(frozen=True)
class ExperimentReport:
    """What one experiment produced: status, metrics, notes, files (relative to the study folder)."""

    id: str
    name: str
    part: str
    title: str
    equation: str
    params: dict[str, Any]  # what the study or --set gave
    status: str  # "ok", "warning" (it ran, but a warning qualifies its numbers), "failed" or "interrupted"
    metrics: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)
    error: str = ""
    error_type: str = ""
    figures: tuple[str, ...] = ()
    animations: tuple[str, ...] = ()
    data: str = ""
    compute_s: float = 0.0
    render_s: float = 0.0
    #: every parameter the experiment ran with (defaults adapted to the robot, gains resolved to arrays)
    parameters: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """It ran to the end (``ok`` or ``warning``)."""
        return self.status in ("ok", "warning")

    @property
    def warnings(self) -> list[str]:
        """The warnings that qualify the numbers (preflight and run), as written to ``metrics.json``."""
        return [str(w) for w in self.meta.get("warnings", [])]

    @property
    def refused(self) -> bool:
        """Refused before it started (too large, or it cannot succeed): nothing ran, nothing was replaced."""
        return self.error_type in (RunTooLarge.__name__, Infeasible.__name__)

    @property
    def bad_input(self) -> bool:
        """It failed on a bad input (a :class:`~peintre.errors.ConfigError` or an ArgumentTypeError; exit 2).

        Refusals are bad inputs too. Such a failure never replaces what an earlier run wrote.
        """
        cls = getattr(errors, self.error_type, None) if self.error_type else None
        return isinstance(cls, type) and issubclass(cls, (errors.ConfigError, errors.ArgumentTypeError))

    def _repr_html_(self) -> str:
        """The run in a notebook: status, error, notes, metrics with units, parameters, files."""
        return display.report_html(self)

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["notes"] = list(self.notes)
        return pio.to_jsonable(d)


def _swap_into_place(staging: Path, final: Path) -> None:
    old = None
    if final.exists():
        old = final.with_name(f".old-{final.name}-{os.getpid()}-{time.monotonic_ns()}")
        os.replace(final, old)
    os.replace(staging, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _describe(exc: BaseException) -> str:
    if isinstance(exc, PeintreError):
        return f"{type(exc).__name__}: {exc}"
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename.split('/src/')[-1]}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def run_experiment(
    spec: ExperimentSpec,
    arm: PlanarArm,
    out: str | os.PathLike[str],
    *,
    video: Sequence[str] = VIDEO_FORMATS,
    figures: bool = True,
    fps: int = 25,
) -> ExperimentReport:
    """Run one experiment and write its folder ``out/<id>``; never raises for a failing experiment.

    ``metrics.json`` holds ``params`` (the values the study or ``--set`` gave) and ``parameters`` (every
    parameter the experiment ran with: the defaults, joint vectors adapted to the robot's N, the gains
    resolved to the ``kp``/``kd``/``ki`` arrays used).

    Parameters
    ----------
    spec : ExperimentSpec
        Which experiment, its folder id and parameter overrides.
    arm : PlanarArm
        The robot.
    out : path-like
        The study folder.
    video : sequence of {"gif", "mp4"}
        Animation formats to write (empty: none).
    figures : bool
        Write the PNG figures.
    fps : int
        Animation frame rate.

    Returns
    -------
    ExperimentReport
    """
    out = Path(out)
    exp = registry.get(spec.name)
    params = dict(spec.params)
    title = spec.title or exp.title
    base = dict(
        id=spec.id, name=spec.name, part=exp.part, title=title, equation=exp.equation, params=pio.to_jsonable(params)
    )
    pio.check_output_dir(out, source="out").mkdir(parents=True, exist_ok=True)
    staging = out / f".staging-{spec.id}-{os.getpid()}-{time.monotonic_ns()}"
    staging.mkdir()
    try:
        t0 = time.perf_counter()
        run = _compute(exp, arm, spec.params)
        compute_s = time.perf_counter() - t0
        meta = {k: run.result.meta[k] for k in _META_KEYS if run.result is not None and k in run.result.meta}
        if run.status == "ok" and meta.get("warnings"):
            run.status = "warning"  # it ran, but a warning says the numbers may not mean what they seem
        t1 = time.perf_counter()
        _render(run, spec.id, arm, staging, video=video, figures=figures, fps=fps)
        render_s = time.perf_counter() - t1
        report = ExperimentReport(
            **base,
            status=run.status,
            metrics=pio.to_jsonable(run.metrics),
            notes=run.notes,
            meta=pio.to_jsonable(meta),
            error=run.error,
            error_type=run.error_type,
            figures=tuple(run.figures),
            animations=tuple(run.animations),
            data=run.data,
            compute_s=compute_s,
            render_s=render_s,
            parameters=pio.to_jsonable(run.parameters),
        )
        _save_metrics(staging / "metrics.json", spec, arm, params, run, meta)
        if not (report.bad_input and (out / spec.id).exists()):  # a bad input keeps what an earlier run wrote
            _swap_into_place(staging, out / spec.id)
        return report
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


@dataclass
class _Run:
    """What one experiment's computation and rendering left (filled in by :func:`_compute`, :func:`_render`)."""

    result: Result | None
    parameters: dict[str, Any]
    status: str = "ok"
    error: str = ""
    error_type: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    figures: list[str] = field(default_factory=list)  # paths relative to the study folder
    animations: list[str] = field(default_factory=list)
    data: str = ""


def _save_metrics(path: Path, spec: ExperimentSpec, arm: PlanarArm, params: dict[str, Any], run: _Run,
                  meta: dict[str, Any]) -> None:
    """The run's ``metrics.json``: what was asked (``params``), what ran (``parameters``), what it measured."""
    pio.save_json(
        path,
        {
            "experiment": spec.name,
            "id": spec.id,
            "status": run.status,
            "warnings": list(meta.get("warnings", [])),
            "error": run.error,
            "params": params,
            "parameters": run.parameters,
            "metrics": run.metrics,
            "notes": list(run.notes),
            "meta": meta,
            "robot": arm.name,
        },
    )


def _compute(exp: registry.Experiment, arm: PlanarArm, given: dict[str, Any]) -> _Run:
    """Run the experiment; a failure is recorded (with the partial result it carries), never raised."""
    try:
        outcome = exp.run(arm, **given)
    except Exception as exc:  # a failing experiment is reported, the others still run
        partial = getattr(exc, "result", None)
        return _Run(partial if isinstance(partial, Result) else None, _parameters_of_failed(exp, arm, given),
                    status="failed", error=_describe(exc), error_type=type(exc).__name__)
    return _Run(outcome.result, dict(outcome.params), metrics=dict(outcome.metrics), notes=tuple(outcome.notes))


def _render(run: _Run, run_id: str, arm: PlanarArm, staging: Path, *, video: Sequence[str], figures: bool,
            fps: int) -> None:
    """Save the run's data, figures and animations into ``staging``; a rendering error fails the run."""
    result = run.result
    if result is None or result.n_samples == 0:
        return
    if result.arm is None:
        result = replace(result, arm=arm)
    result = result.with_meta(experiment=run_id)
    pio.save_result(result, staging / "data.npz")
    run.data = f"{run_id}/data.npz"
    try:
        from .. import viz  # plotting only here, above the computation

        if figures:
            for p in viz.save_figures(result, staging):
                run.figures.append(f"{run_id}/{p.name}")
        for fmt in video:
            p = viz.animate(result, staging / f"animation.{fmt}", fps=fps)
            run.animations.append(f"{run_id}/{p.name}")
    except Exception as exc:
        if run.status != "failed":
            run.status, run.error = "failed", "rendering failed: " + _describe(exc)
            run.error_type = type(exc).__name__


def _parameters_of_failed(exp: registry.Experiment, arm: PlanarArm, given: dict[str, Any]) -> dict[str, Any]:
    """What a failed experiment was run with: resolved when the parameters themselves were fine."""
    try:
        return exp.parameters(arm, **given)
    except PeintreError:  # the parameters were the mistake: record them as given over the defaults
        return {**exp.defaults, **given}


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops them and keeps what is finished."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _cleanup(out: Path) -> None:
    """Remove staging folders; put back a folder whose replacement was cut off mid-swap."""
    for stale in out.glob(".staging-*"):
        shutil.rmtree(stale, ignore_errors=True)
    for old in out.glob(".old-*"):
        name = old.name[len(".old-"):].rsplit("-", 2)[0]
        if not (out / name).exists():
            os.replace(old, out / name)
        else:
            shutil.rmtree(old, ignore_errors=True)


def _worker(args: tuple) -> ExperimentReport:
    spec, arm, out, video, figures, fps = args
    os.environ.setdefault("MPLBACKEND", "Agg")
    return run_experiment(spec, arm, out, video=video, figures=figures, fps=fps)


def select(specs: Sequence[Any], only: Sequence[str]) -> list[Any]:
    """The entries of a study that ``--only`` names, in study order.

    A name that is an entry's id selects that entry alone (``reg-pd`` is not also its variant
    ``reg-pd-course-gains``); a name that is no id selects every entry of that experiment.

    Examples
    --------
    >>> from types import SimpleNamespace as E
    >>> specs = [E(id="reg-pd", name="reg-pd"), E(id="reg-pd-course-gains", name="reg-pd"),
    ...          E(id="a", name="ik-pinv"), E(id="b", name="ik-pinv")]
    >>> [s.id for s in select(specs, ["reg-pd", "ik-pinv"])]
    ['reg-pd', 'a', 'b']
    """
    ids = {s.id for s in specs}
    return [s for s in specs if s.id in only or (s.name in only and s.name not in ids)]


def run_study(
    study: StudySpec,
    arm: PlanarArm,
    out: str | os.PathLike[str],
    *,
    only: Sequence[str] | None = None,
    video: Sequence[str] = VIDEO_FORMATS,
    figures: bool = True,
    jobs: int | None = None,
    fps: int = 25,
    on_done: Callable[[ExperimentReport], None] | None = None,
) -> list[ExperimentReport]:
    """Run the experiments of a study, in parallel over ``jobs`` processes, in study order.

    Parameters
    ----------
    study : StudySpec
    arm : PlanarArm
    out : path-like
        The study folder.
    only : sequence of str, optional
        Ids or names to run (default all); an unknown one is a :class:`ConfigError`.
    video, figures, fps
        As for :func:`run_experiment`.
    jobs : int, optional
        Worker processes (default: the number of cores, at most the number of experiments).
    on_done : callable, optional
        Called with each report as it completes (progress, incremental report).

    Returns
    -------
    list of ExperimentReport
        In study order. On KeyboardInterrupt the finished ones are returned through ``on_done``
        before the interrupt propagates.
    """
    specs = list(study.experiments)
    if only:
        known = {s.id for s in specs} | {s.name for s in specs}
        for o in only:
            if o not in known:
                import difflib

                close = difflib.get_close_matches(o, sorted(known), n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise UnknownNameError(f"no experiment {o!r} in this study{hint}", source="--only", value=o)
        specs = select(specs, only)
    out = pio.check_output_dir(out, source="out")
    out.mkdir(parents=True, exist_ok=True)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(specs)))
    reports: dict[str, ExperimentReport] = {}

    def done(r: ExperimentReport) -> None:
        reports[r.id] = r
        if on_done:
            on_done(r)

    if jobs == 1:
        for s in specs:
            done(run_experiment(s, arm, out, video=video, figures=figures, fps=fps))
    else:
        ctx = mp.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_ignore_sigint) as pool:
            futs = {pool.submit(_worker, (s, arm, out, tuple(video), figures, fps)): s for s in specs}
            try:
                for fut in cf.as_completed(futs):
                    s = futs[fut]
                    try:
                        done(fut.result())
                    except Exception as exc:  # a worker died: record it, go on
                        exp = registry.get(s.name)
                        done(
                            ExperimentReport(
                                id=s.id,
                                name=s.name,
                                part=exp.part,
                                title=s.title or exp.title,
                                equation=exp.equation,
                                params=pio.to_jsonable(s.params),
                                status="failed",
                                error=_describe(exc),
                            )
                        )
            except KeyboardInterrupt:
                for proc in list(getattr(pool, "_processes", {}).values()):
                    proc.terminate()  # stop now; unfinished experiments leave only staging folders
                pool.shutdown(wait=True, cancel_futures=True)
                raise
            finally:
                _cleanup(out)
    return [reports[s.id] for s in specs if s.id in reports]
