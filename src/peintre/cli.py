"""The command line: parse, call, print; every command returns an exit code.

Exit codes: 0 ok, 1 an experiment failed (or a simulation diverged; with ``--strict``, a warning), 2 bad
usage or configuration (a run refused before it started: too large, or it cannot succeed), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from .errors import ArgumentTypeError, ConfigError, PeintreError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # usage errors exit 2 without a traceback
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _arm(path: str | None, tip: str | None = None):
    from .model import PlanarArm

    if path is None:
        if tip is not None:
            raise ConfigError("applies to a URDF/MJCF robot file only; give FILE", source="--tip", value=tip)
        return PlanarArm.default()

    from .description import load_robot

    with _notes():  # an importer's notes, shown once, plainly
        return load_robot(path) if tip is None else load_robot(path, tip=tip)


@contextlib.contextmanager
def _notes():
    """Print the library's warnings (an importer's notes, a damaged chunk set aside) as ``note:`` lines on
    stderr, once each and without the warning's class and source line."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        try:
            yield
        finally:
            for msg in dict.fromkeys(str(w.message) for w in caught):
                print(f"note: {msg}", file=sys.stderr)


def _console():
    from rich.console import Console

    return Console(stderr=False, highlight=False)


def _guarded(args: argparse.Namespace):
    """The preflight limits and allowances of ``--max-memory``, ``--max-steps``, ``--allow-infeasible``."""
    from .simulation import plan

    stack = contextlib.ExitStack()
    stack.enter_context(plan.limits(max_memory=args.max_memory, max_steps=args.max_steps))
    if args.allow_infeasible:
        stack.enter_context(plan.allow("all"))
    return stack


#: Runs estimated to take longer than this (s) are announced (the bar comes from the loop's real progress).
LONG_RUN_S = 5.0


def _announce(plan) -> None:  # noqa: ANN001
    """Announce a long run with the plan's estimate (on a terminal, :mod:`peintre.simulation.progress` then
    draws the loop's own progress: steps done, rate and time left, read from the running loop)."""
    if plan.seconds >= LONG_RUN_S:
        print(f"peintre: a long run: {plan.describe()}", file=sys.stderr, flush=True)


def _print_warnings(con, reports: list) -> None:  # noqa: ANN001
    for rep in reports:
        for w in rep.warnings:
            con.print(f"[yellow]warning[/yellow] ({rep.id}): {w}", markup=True, highlight=False)


def _exit_code(reports: list, strict: bool) -> int:
    """1 if a run failed, 2 if the failures are refusals or bad configuration, 1 for a warning under --strict."""
    failed = [r for r in reports if not r.ok]
    if any(not _usage(r) for r in failed):
        return EXIT_FAILED
    if failed:
        return EXIT_USAGE
    return EXIT_FAILED if strict and any(r.status == "warning" for r in reports) else EXIT_OK


def _usage(rep) -> bool:  # noqa: ANN001
    return rep.bad_input


def _status(rep) -> str:  # noqa: ANN001
    return {"ok": "ok", "warning": "[yellow]warning[/yellow]"}.get(rep.status, f"[red]{rep.status}[/red]")


# -- commands ---------------------------------------------------------------------------------
def cmd_list(args: argparse.Namespace) -> int:
    from .experiments import registry
    from .experiments.parameters import type_name

    reg = registry.load_all()
    if args.json:
        print(
            json.dumps(
                {
                    n: {"part": e.part, "title": e.title, "equation": e.equation, "params": _jsonable(e.defaults),
                        "types": {k: type_name(t) for k, t in e.types.items()},
                        "forms": [[list(form) for form in setting] for setting in e.forms]}
                    for n, e in reg.items()
                },
                indent=2,
            )
        )
        return EXIT_OK
    from rich.table import Table

    table = Table(title="peintre experiments", show_lines=False)
    for col in ("name", "part", "title"):
        table.add_column(col)
    for n, e in reg.items():
        table.add_row(n, e.part, e.title)
    _console().print(table)
    return EXIT_OK


def _jsonable(obj: Any) -> Any:
    from .io import to_jsonable

    return to_jsonable(obj)


def cmd_run(args: argparse.Namespace) -> int:
    from .experiments import registry
    from .study import ExperimentSpec, parse_override, run_experiment

    for ref in args.plugin or []:
        registry.load_plugin(ref, source="--plugin")
    exp = registry.get(args.name)
    params = dict(parse_override(s) for s in args.set or [])
    exp.check_names(params, source="--set")  # by name and form before anything runs (types: when it binds)
    out = _out_dir(args.out)
    arm = _arm(args.robot, args.tip)
    video = () if args.no_video else ("gif",)
    from .simulation.plan import observe
    from .simulation.progress import reporting

    had = (out / args.name / "metrics.json").exists()
    with _guarded(args), observe(_announce), reporting():
        rep = run_experiment(ExperimentSpec(name=args.name, id=args.name, params=params), arm, out, video=video,
                             figures=not args.no_figures)
    if args.json:
        print(json.dumps(rep.to_json(), indent=2, sort_keys=True))
    else:
        from rich.table import Table

        table = Table(title=f"{args.name}: {_status(rep)}")
        table.add_column("metric")
        table.add_column("value", justify="right")
        for k, v in rep.metrics.items():
            table.add_row(k, f"{v:.6g}" if isinstance(v, (int, float)) else str(v))
        ran = Table(title="parameters it ran with")
        ran.add_column("parameter")
        ran.add_column("value", justify="right")
        for k, v in rep.parameters.items():
            ran.add_row(k, json.dumps(v))
        con = _console()
        if rep.metrics:
            con.print(table)
        else:
            con.print(table.title)
        con.print(ran)
        _print_warnings(con, [rep])
        if rep.error:
            con.print(f"[red]{rep.error}[/red]")
        if rep.refused and not had:
            con.print(f"nothing was run (the refusal is recorded in {out / args.name}/metrics.json)")
        elif rep.refused:
            con.print(f"nothing was run; the earlier results in {out / args.name}/ are kept")
        elif rep.bad_input and had:
            con.print(f"the earlier results in {out / args.name}/ are kept (a bad input does not replace them)")
        else:
            con.print(f"written to {out / args.name}/")
    return _exit_code([rep], args.strict)


def cmd_study(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from .study import load_study, run_study, versions, write_report
    from .study.runner import select

    study = load_study(args.study)
    robot = args.robot or (str(study.robot) if study.robot else None)
    out = _out_dir(args.out)
    arm = _arm(robot, args.tip)
    video = () if args.no_video else tuple(args.video.split(","))
    for v in video:
        if v not in ("gif", "mp4"):
            raise ConfigError(f"expected gif and/or mp4, got {v!r}", source="--video", value=v)
    done: list = []
    t0 = time.perf_counter()
    kw = dict(title=study.title, robot=arm.name, versions=versions(), arm=arm, robot_file=robot,
              description=study.description)
    n_total = len(select(study.experiments, args.only)) if args.only else len(study.experiments)
    interrupted = False
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=_console(),
        transient=False,
    ) as progress:
        task = progress.add_task("study", total=n_total)

        def on_done(rep) -> None:
            done.append(rep)
            mark = _status(rep)
            progress.console.print(
                f"  {rep.id}: {mark} ({rep.compute_s:.2f} s + render {rep.render_s:.2f} s)"
                + (f" — {rep.error}" if rep.error else "")
            )
            progress.advance(task)

        try:
            with _guarded(args):
                run_study(study, arm, out, only=args.only, video=video, jobs=args.jobs, on_done=on_done,
                          figures=not args.no_figures)
        except KeyboardInterrupt:
            interrupted = True
    # the page is written once, at the end (or on Ctrl-C): rewriting it after every experiment re-encoded every
    # image each time, a cost that grew with the square of the study's length
    page = write_report(_ordered(done, study), out, interrupted=interrupted, **kw)
    failed = [r for r in done if not r.ok]
    warned = [r for r in done if r.status == "warning"]
    con = _console()
    _print_warnings(con, _ordered(warned, study))
    con.print(f"{len(done)} experiments in {time.perf_counter() - t0:.1f} s, {len(failed)} failed, {len(warned)} with "
              f"warnings; report: {page}")
    if interrupted:
        con.print("[red]interrupted: the finished experiments are whole and on the report[/red]")
        return EXIT_INTERRUPTED
    return _exit_code(done, args.strict)


def _ordered(done: list, study) -> list:
    order = {s.id: i for i, s in enumerate(study.experiments)}
    return sorted(done, key=lambda r: order.get(r.id, 1 << 30))


def cmd_derive(args: argparse.Namespace) -> int:
    from . import symbolic

    _out_file(args.latex, "--latex")
    t0 = time.perf_counter()
    tex = symbolic.derive_latex(args.n)
    dt = time.perf_counter() - t0
    _write_or_print(tex, args.latex, f"M, C, G of the {args.n}-link arm ({dt:.2f} s)")
    return EXIT_OK


def cmd_animate(args: argparse.Namespace) -> int:
    from . import viz
    from .io import load_result

    path = Path(args.result)
    if path.is_dir():
        path = path / "data.npz"
    if not path.exists():
        raise ConfigError("no such result file (expected a data.npz written by `peintre run`)", source=str(path))
    result = load_result(path)  # a damaged or foreign file: DamagedFile naming it (exit 2)
    out = _out_file(Path(args.out) if args.out else path.with_name("animation.gif"), "--out")
    if result.arm is None:
        result = dataclasses.replace(result, arm=_arm(args.robot))
    p = viz.animate(result, out, fps=args.fps)
    print(f"animation written to {p}")
    return EXIT_OK


def cmd_robot(args: argparse.Namespace) -> int:
    _out_file(args.out, "--out")
    arm = _arm(args.file, args.tip)
    if args.action == "show":
        if hasattr(arm, "summary"):  # a spatial chain: its joints, locked joints and frames
            print(arm.summary())
            return EXIT_OK
        print(arm)
        print(f"reach {arm.reach:.6g} m, total mass {float(arm.masses.sum()):.6g} kg")
        return EXIT_OK
    if args.action == "toml":
        from .description import robot_to_toml

        text, what = robot_to_toml(arm), "robot file"
    else:
        from .description.urdf import to_urdf

        text, what = to_urdf(arm), "URDF"
    _write_or_print(text, args.out, what)
    return EXIT_OK


def _out_dir(path: str) -> Path:
    """The output folder of ``--out``, checked before any work (a file, a read-only folder: exit 2)."""
    from .io import check_output_dir

    return check_output_dir(path, source="--out")


def _out_file(path: str | Path | None, option: str) -> Path | None:
    """The file of ``option``, checked before any work (a folder, a path under a file: exit 2)."""
    if path is None:
        return None
    from .io import check_output_file

    return check_output_file(path, source=option)


def _write_or_print(text: str, out: str | None, what: str) -> None:
    """Write ``text`` to the file ``out`` (atomically, saying so) or print it when no file is given."""
    if out:
        from .io import atomic_write_text

        atomic_write_text(out, text)
        print(f"{what} written to {out}")
    else:
        print(text)


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweeps import load_spec, sweep

    with _guarded(args), _notes():  # a bad spec, a refused plan: exit 2 here, before any work
        spec = load_spec(args.spec)
        run = sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet)
    print(f"{run.n_points} points, {run.chunks_run} chunks run, {run.chunks_skipped} already done, "
          f"{run.wall_s:.1f} s, {run.robot_steps_per_s:.3g} robot-steps/s; written to {Path(args.out) / 'results'}/ "
          f"and {Path(args.out) / 'sweep.html'}")
    note = run.plan.feasibility()
    if note:
        print(f"warning: {note}", file=sys.stderr)
    return EXIT_FAILED if note and args.strict else EXIT_OK


# -- parser -----------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="peintre",
        description="Redundant planar robot arms: kinematics, redundancy resolution, "
        "dynamics, control, and a one-command study report.",
        epilog="Exit codes: 0 ok, 1 an experiment failed, 2 bad usage or configuration.",
    )
    p.add_argument("--version", action="version", version=f"peintre {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    _add_list(sub)
    _add_run(sub)
    _add_study(sub)

    s = sub.add_parser("sweep", help="run a control experiment over a design of parameters (Dask)")
    s.add_argument("spec", help="sweep TOML file (experiment, design, metrics, [factors])")
    s.add_argument("--out", default="sweep-output", metavar="DIR", help="output folder (default sweep-output)")
    s.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (default: a LocalCluster; "
                   "'inline': this process)")
    s.add_argument("--workers", type=int, metavar="N", help="LocalCluster worker processes (default: cores)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    _preflight_options(s)  # --strict: exit 1 when the preflight would refuse or warn about some points
    s.set_defaults(fn=cmd_sweep)

    _add_derive(sub)
    _add_animate(sub)
    _add_robot(sub)
    return p


def _add_list(sub: Any) -> None:
    """``peintre list``: the experiments."""
    s = sub.add_parser("list", help="list the experiments")
    s.add_argument("--json", action="store_true", help="print JSON (names, parts, parameters)")
    s.set_defaults(fn=cmd_list)


def _add_run(sub: Any) -> None:
    """``peintre run NAME``: one experiment."""
    s = sub.add_parser("run", help="run one experiment")
    s.add_argument("name", help="experiment name (see `peintre list`)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter (TOML value)")
    s.add_argument("--robot", metavar="FILE", help="robot file, TOML, URDF or MJCF (default: the reference arm)")
    s.add_argument("--tip", metavar="NAME", help="URDF link or MJCF site/body taken as the tip of --robot")
    s.add_argument("--out", default="peintre-out", metavar="DIR", help="output folder (default peintre-out)")
    s.add_argument("--json", action="store_true", help="print the report as JSON")
    s.add_argument("--no-video", action="store_true", help="skip the animation")
    s.add_argument("--no-figures", action="store_true", help="skip the figures")
    s.add_argument("--plugin", action="append", metavar="MODULE", help="import your experiments from a module "
                   "or .py file first (also: $PEINTRE_PLUGINS)")
    _preflight_options(s)
    s.set_defaults(fn=cmd_run)


def _add_study(sub: Any) -> None:
    """``peintre study``: the whole study and its report."""
    s = sub.add_parser("study", help="run the whole study and write DIR/report.html")
    s.add_argument("--out", default="study-output", metavar="DIR", help="output folder (default study-output)")
    s.add_argument(
        "--robot", metavar="FILE", help="robot file (TOML, URDF or MJCF) replacing the default arm everywhere"
    )
    s.add_argument("--tip", metavar="NAME", help="URDF link or MJCF site/body taken as the tip of --robot")
    s.add_argument("--study", metavar="FILE", help="a study TOML file (default: the shipped study)")
    s.add_argument("--only", nargs="+", metavar="NAME", help="run only these experiments (ids or names)")
    s.add_argument("--no-video", action="store_true", help="skip the animations")
    s.add_argument("--no-figures", action="store_true", help="skip the figures")
    s.add_argument("--video", default="gif,mp4", help="animation formats: gif, mp4 or gif,mp4 (default)")
    s.add_argument("--jobs", type=int, default=None, metavar="N", help="parallel processes (default: cores)")
    _preflight_options(s)
    s.set_defaults(fn=cmd_study)


def _add_derive(sub: Any) -> None:
    """``peintre derive``: M, C, G symbolically, as LaTeX."""
    s = sub.add_parser("derive", help="derive M, C, G symbolically (sympy, Lagrange) and print LaTeX")
    s.add_argument("--n", type=int, default=4, help="number of links (default 4)")
    s.add_argument("--latex", metavar="FILE", help="write the LaTeX to FILE")
    s.set_defaults(fn=cmd_derive)


def _add_animate(sub: Any) -> None:
    """``peintre animate``: a saved result as an animation."""
    s = sub.add_parser("animate", help="animate a saved result (data.npz or its folder)")
    s.add_argument("result", help="data.npz written by `peintre run` / `peintre study`, or its folder")
    s.add_argument("--out", metavar="FILE", help="animation file (.gif or .mp4; default beside the data)")
    s.add_argument("--fps", type=int, default=25)
    s.add_argument("--robot", metavar="FILE", help="robot file, if the result does not carry its arm")
    s.set_defaults(fn=cmd_animate)


def _add_robot(sub: Any) -> None:
    """``peintre robot``: show or export a robot file."""
    s = sub.add_parser("robot", help="show a robot file (TOML, URDF or MJCF) or export it as URDF or TOML")
    s.add_argument("action", choices=("show", "urdf", "toml"))
    s.add_argument(
        "file", nargs="?", default=None,
        help="robot file: TOML, URDF or MJCF, told apart by content (default: the reference arm)",
    )
    s.add_argument("--tip", metavar="NAME", help="URDF link or MJCF site/body taken as the tip")
    s.add_argument("--out", metavar="FILE", help="file to write (default: print)")
    s.set_defaults(fn=cmd_robot)


def _preflight_options(s: argparse.ArgumentParser) -> None:
    s.add_argument("--strict", action="store_true", help="exit 1 when a run carries a warning")
    s.add_argument("--max-memory", metavar="SIZE", help="memory a run may take, e.g. 4G (default: 2 GiB or half "
                   "of the available memory, whichever is lower)")
    s.add_argument("--max-steps", metavar="N", help="integration steps a run may take (default 1e9)")
    s.add_argument("--allow-infeasible", action="store_true",
                   help="run what the feasibility checks refuse (out of reach, unstable gains...), with a warning")


def _version() -> str:
    from . import __version__

    return __version__


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``peintre``; returns the exit code."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.fn(args))
    except (ConfigError, ArgumentTypeError) as exc:
        print(f"peintre: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PeintreError as exc:
        print(f"peintre: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("peintre: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
