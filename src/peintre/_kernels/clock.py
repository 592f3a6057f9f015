"""Time spent compiling (or loading from numba's cache) the kernels, apart from the time of a run.

A numba event listener adds up the outermost holds of numba's global compiler lock: every compilation
and every load of a cached kernel happens under it, and it is taken only then. :func:`run_clock` starts
a clock whose :meth:`RunClock.meta` gives ``compile_time_s`` (compiling/loading kernels since the
start) and ``wall_time_s`` (the rest of the elapsed time: the run itself).
"""

from __future__ import annotations

import threading
import time

from numba.core import event as _ev

__all__ = ["compile_seconds", "run_clock", "RunClock"]


class _CompileListener(_ev.Listener):
    """Adds up the outermost ``numba:compiler_lock`` intervals (the lock is re-entrant: nested ones count once)."""

    def __init__(self) -> None:
        self.depth = 0
        self.t0 = 0.0
        self.total = 0.0
        self.lock = threading.Lock()

    def on_start(self, event: _ev.Event) -> None:  # noqa: ARG002
        with self.lock:
            if self.depth == 0:
                self.t0 = time.perf_counter()
            self.depth += 1

    def on_end(self, event: _ev.Event) -> None:  # noqa: ARG002
        with self.lock:
            self.depth -= 1
            if self.depth == 0:
                self.total += time.perf_counter() - self.t0


_LISTENER = _CompileListener()
_ev.register("numba:compiler_lock", _LISTENER)


def compile_seconds() -> float:
    """Seconds this process has spent compiling or loading numba kernels so far.

    Examples
    --------
    >>> compile_seconds() >= 0.0
    True
    """
    return _LISTENER.total


class RunClock:
    """A wall clock that sets apart the kernels' compile/load time (see :func:`run_clock`)."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.c0 = compile_seconds()

    def meta(self) -> dict[str, float]:
        """``{"wall_time_s": elapsed - compile, "compile_time_s": compile}`` since the clock started (s)."""
        elapsed = time.perf_counter() - self.t0
        comp = min(compile_seconds() - self.c0, elapsed)
        return {"wall_time_s": elapsed - comp, "compile_time_s": comp}


def run_clock() -> RunClock:
    """Start a :class:`RunClock`.

    Examples
    --------
    >>> sorted(run_clock().meta())
    ['compile_time_s', 'wall_time_s']
    """
    return RunClock()
