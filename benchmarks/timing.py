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

__all__ = ["per_call", "wall", "in_subprocess", "Timing"]


class Timing(dict):
    """``{"median": s, "min": s, "runs": [...], "unit": "s"}`` (a dict, so it is JSON-ready)."""

    @classmethod
    def of(cls, runs: list[float], **extra: object) -> Timing:
        arr = np.asarray(runs, float)
        return cls(median=float(np.median(arr)), min=float(arr.min()), runs=[float(r) for r in arr], **extra)


def per_call(fn: Callable[[], object], *, repeat: int = 7, target: float = 0.05) -> Timing:
    """Median time of one call of ``fn`` (s): ``repeat`` batches of as many calls as fill ``target`` s."""
    fn()  # warm (allocations, caches, JIT)
    number = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        dt = time.perf_counter() - t0
        if dt >= target / 5 or number >= 1 << 24:
            break
        number *= 4
    number = max(1, int(number * target / max(dt, 1e-9)))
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
