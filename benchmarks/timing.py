"""Small timing helpers: medians of repeated runs (the machines are noisy; only ratios matter)."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = [
    "per_call",
    "per_call_interleaved",
    "wall",
    "wall_interleaved",
    "in_subprocess",
    "command",
    "Timing",
]


class Timing(dict):
    """``{"median": s, "min": s, "runs": [...], "unit": "s"}`` (a dict, so it is JSON-ready)."""

    @classmethod
    def of(cls, runs: list[float], **extra: object) -> Timing:
        arr = np.asarray(runs, float)
        return cls(median=float(np.median(arr)), min=float(arr.min()), runs=[float(r) for r in arr], **extra)


def per_call(fn: Callable[[], object], *, repeat: int = 7, target: float = 0.05) -> Timing:
    """Median time of one call of ``fn`` (s): ``repeat`` batches of as many calls as fill ``target`` s."""
    number = _calibrate(fn, target)  # warm (allocations, caches, JIT) and size the batches
    runs = []
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            runs.append((time.perf_counter() - t0) / number)
    finally:
        if gc_was:
            gc.enable()
    return Timing.of(runs, number=number)


def _calibrate(fn: Callable[[], object], target: float) -> int:
    """Number of calls of ``fn`` that take about ``target`` seconds (after one warm call)."""
    fn()
    number = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        dt = time.perf_counter() - t0
        if dt >= target / 5 or number >= 1 << 24:
            break
        number *= 4
    return max(1, int(number * target / max(dt, 1e-9)))


def per_call_interleaved(
    fns: dict[str, Callable[[], object]], *, repeat: int = 7, target: float = 0.05
) -> dict[str, Timing]:
    """:func:`per_call` of several functions measured in rounds (one batch of each per round), so that
    a change of the machine's load during the run hits them all alike."""
    numbers = {k: _calibrate(fn, target) for k, fn in fns.items()}
    runs: dict[str, list[float]] = {k: [] for k in fns}
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            for k, fn in fns.items():
                number = numbers[k]
                t0 = time.perf_counter()
                for _ in range(number):
                    fn()
                runs[k].append((time.perf_counter() - t0) / number)
    finally:
        if gc_was:
            gc.enable()
    return {k: Timing.of(v, number=numbers[k]) for k, v in runs.items()}


def wall_interleaved(fns: dict[str, Callable[[], object]], *, repeat: int = 5) -> dict[str, Timing]:
    """:func:`wall` of several functions in rounds (each warmed once first)."""
    for fn in fns.values():
        fn()
    runs: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            runs[k].append(time.perf_counter() - t0)
    return {k: Timing.of(v) for k, v in runs.items()}


def wall(fn: Callable[[], object], *, repeat: int = 5, warm: bool = True) -> Timing:
    """Median wall time of ``fn()`` (s) over ``repeat`` runs (after one warm-up run if ``warm``)."""
    if warm:
        fn()
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return Timing.of(runs)


def in_subprocess(code: str, *, env: dict[str, str] | None = None, timeout: float = 1800) -> dict:
    """Run ``code`` in a fresh Python; it must print one JSON object as its last stdout line.

    Returns that object plus ``"wall"``: the wall time of the whole subprocess (s), interpreter start
    and imports included.
    """
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    root = str(Path(__file__).resolve().parent.parent)
    full_env["PYTHONPATH"] = root + os.pathsep + full_env.get("PYTHONPATH", "")
    t0 = time.perf_counter()
    args = [sys.executable, "-c", code]
    proc = subprocess.run(args, capture_output=True, text=True, env=full_env, timeout=timeout, check=False)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"subprocess failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    lines = [ln for ln in proc.stdout.strip().splitlines() if ln.strip()]
    out = json.loads(lines[-1]) if lines else {}
    out["wall"] = elapsed
    return out


def command(args: list[str], *, env: dict[str, str] | None = None, timeout: float = 3600) -> dict:
    """Wall time (s) and exit code of a command."""
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=full_env, timeout=timeout, check=False)
    return {
        "wall": time.perf_counter() - t0,
        "returncode": proc.returncode,
        "stderr_tail": proc.stderr[-2000:] if proc.returncode else "",
    }
