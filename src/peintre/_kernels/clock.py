"""Clocks: a portable monotonic clock read from compiled code, and the time spent compiling kernels.

:func:`ticks` reads the operating system's monotonic clock from inside a numba kernel (``clock_gettime``
with ``CLOCK_MONOTONIC`` on POSIX systems, ``QueryPerformanceCounter`` on Windows) through a named
external symbol registered with LLVM at import, so the kernels that call it stay cacheable and contain no
processor-specific instruction (the LLVM cycle-counter intrinsic, for one, traps in user space on
Linux aarch64). One tick is :data:`TICK_SECONDS` seconds.

A numba event listener adds up the outermost holds of numba's global compiler lock: every compilation
and every load of a cached kernel happens under it, and it is taken only then. :func:`run_clock` starts
a clock whose :meth:`RunClock.meta` gives ``compile_time_s`` (compiling/loading kernels since the
start) and ``wall_time_s`` (the rest of the elapsed time: the run itself).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys
import threading
import time

from llvmlite import binding as _llvm
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core import event as _ev
from numba.extending import intrinsic

__all__ = ["compile_seconds", "run_clock", "RunClock", "ticks", "TICK_SECONDS"]

#: The name under which the operating system's clock function is known to the compiled code.
_SYMBOL = "peintre_os_monotonic_clock"
_WINDOWS = sys.platform == "win32"
if _WINDOWS:  # pragma: no cover - not the test platform
    _k32 = ctypes.WinDLL("kernel32")
    _freq = ctypes.c_int64()
    _k32.QueryPerformanceFrequency(ctypes.byref(_freq))
    _FN, TICK_SECONDS, _CLOCK_ID = _k32.QueryPerformanceCounter, 1.0 / _freq.value, 0
else:
    _libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
    #: Seconds per tick of :func:`ticks`.
    TICK_SECONDS = 1e-9
    _FN, _CLOCK_ID = _libc.clock_gettime, int(time.CLOCK_MONOTONIC)
#: The width of a field of ``struct timespec`` (``time_t tv_sec; long tv_nsec``: two C longs on the LP64 and
#: ILP32 POSIX platforms), bits.
_FIELD_BITS = 8 * ctypes.sizeof(ctypes.c_long)
_llvm.add_symbol(_SYMBOL, ctypes.cast(_FN, ctypes.c_void_p).value)


@intrinsic
def _os_ticks(typingctx):  # pragma: no cover - compiled
    """The OS monotonic clock (ns on POSIX, performance-counter counts on Windows) as an int64."""
    del typingctx

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202, ARG001
        i64, i32 = ir.IntType(64), ir.IntType(32)
        if _WINDOWS:
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i64.as_pointer()]), _SYMBOL)
            slot = cgutils.alloca_once(builder, i64)
            builder.call(fn, [slot])
            return builder.load(slot)
        field = ir.IntType(_FIELD_BITS)
        spec = ir.ArrayType(field, 2)  # struct timespec {time_t tv_sec; long tv_nsec;}
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i32, spec.as_pointer()]), _SYMBOL)
        slot = cgutils.alloca_once(builder, spec)
        builder.call(fn, [ir.Constant(i32, _CLOCK_ID), slot])
        sec = builder.load(builder.gep(slot, [ir.Constant(i32, 0), ir.Constant(i32, 0)]))
        nsec = builder.load(builder.gep(slot, [ir.Constant(i32, 0), ir.Constant(i32, 1)]))
        if _FIELD_BITS < 64:  # pragma: no cover - a 32-bit platform
            sec, nsec = builder.sext(sec, i64), builder.sext(nsec, i64)
        return builder.add(builder.mul(sec, ir.Constant(i64, 1_000_000_000)), nsec)

    return types.int64(), codegen


@njit(cache=True)
def ticks():  # pragma: no cover - compiled
    """The monotonic clock, read from compiled code (int64 ticks of :data:`TICK_SECONDS` s).

    Examples
    --------
    >>> a = ticks(); b = ticks()
    >>> 0 <= (b - a) * TICK_SECONDS < 1.0
    True
    """
    return _os_ticks()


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
