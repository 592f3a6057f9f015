"""A progress bar driven by the loop: steps done, rate and time left, read from the running loop.

The loops publish the tick (or step) they reached in a small shared array while they run: the compiled
dynamic loop in ``logs.info[1]``, the compiled CLIK loop in ``logs.tick[0]`` (both release the GIL, so
another thread of this process can read it), the Python loops in the same places. :func:`watch`, which
:func:`~peintre.simulate` and :func:`~peintre.simulate_kinematic` open around their loop, starts a thread
that polls that counter a few times a second and redraws one line on the stream of the active
:func:`reporting` block (the command line opens one on stderr). Nothing is drawn outside such a block (the
API, the tests), nor when the stream is not a terminal, nor for a run that ends within ``delay`` seconds
or whose measured rate leaves less than ``min_left`` seconds: a bar appears for the long runs only, and
its numbers come from the loop, never from the plan's estimate. The loop pays one integer store per tick.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import IO, Any

__all__ = ["Reporter", "Watch", "reporting", "watch", "render", "active"]

#: Seconds between two reads of the counter.
INTERVAL = 0.25
#: A run is drawn once it has run this long (s) ...
DELAY = 1.0
#: ... and its measured rate leaves at least this much (s).
MIN_LEFT = 2.0
WIDTH = 30


def _clock(s: float) -> str:
    """``s`` seconds as ``12 s``, ``3 min 05 s`` or ``2 h 10 min``."""
    if s < 10:
        return f"{s:.1f} s"
    if s < 60:
        return f"{s:.0f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int(s % 3600 // 60):02d} min"


def _count(x: int) -> str:
    return str(x) if x < 100_000 else f"{x:.3g}"


def render(what: str, done: int, total: int, elapsed: float, unit: str = "ticks") -> str:
    """One line of the bar: share, steps done of the total, measured rate and time left.

    Parameters
    ----------
    what : str
        The run (``"simulate"``).
    done, total : int
        Ticks (steps) done and in the whole run.
    elapsed : float
        Wall time since the loop started (s).
    unit : str
        What is counted.

    Examples
    --------
    >>> render("simulate", 250_000, 1_000_000, 2.0)
    'simulate [#######.......................]  25 % 2.5e+05/1e+06 ticks, 1.25e+05 ticks/s, 6.0 s left'
    >>> render("simulate", 0, 1000, 0.5)
    'simulate [..............................]   0 % 0/1000 ticks, 0 ticks/s, time left unknown'
    >>> render("simulate", 1000, 1000, 80.0).split(", ")[-1]
    'done in 1 min 20 s'
    """
    total = max(int(total), 1)
    done = min(max(int(done), 0), total)
    frac = done / total
    n = int(WIDTH * frac)
    rate = done / elapsed if elapsed > 0 else 0.0
    left = f"{_clock((total - done) / rate)} left" if rate > 0 else "time left unknown"
    if done == total:
        left = f"done in {_clock(elapsed)}"
    return (f"{what} [{'#' * n}{'.' * (WIDTH - n)}] {100 * frac:3.0f} % {_count(done)}/{_count(total)} {unit}, "
            f"{rate:.3g} {unit}/s, {left}")


@dataclass
class Reporter:
    """Where and when bars are drawn (see :func:`reporting`)."""

    stream: IO[str]
    draw: bool
    interval: float = INTERVAL
    delay: float = DELAY
    min_left: float = MIN_LEFT
    busy: bool = False  # one bar at a time (a second concurrent run stays silent)


_ACTIVE: list[Reporter] = []
_LOCK = threading.Lock()


def active() -> Reporter | None:
    """The innermost :func:`reporting` block's reporter, or None."""
    return _ACTIVE[-1] if _ACTIVE else None


@contextlib.contextmanager
def reporting(stream: IO[str] | None = None, *, tty: bool | None = None, interval: float | None = None,
              delay: float | None = None, min_left: float | None = None) -> Iterator[Reporter]:
    """Draw the bars of the long runs started inside the block on ``stream`` (default ``sys.stderr``).

    ``tty`` None: only if ``stream.isatty()`` (a log file or a captured stream gets nothing). ``delay``,
    ``min_left``: a run is drawn once it has run ``delay`` s and its measured rate leaves ``min_left`` s;
    ``interval``: seconds between two reads (None: :data:`DELAY`, :data:`MIN_LEFT`, :data:`INTERVAL`).

    Examples
    --------
    >>> import io
    >>> with reporting(io.StringIO()) as rep:
    ...     rep.draw
    False
    """
    import sys

    out = sys.stderr if stream is None else stream
    draw = bool(getattr(out, "isatty", lambda: False)()) if tty is None else bool(tty)
    rep = Reporter(out, draw, INTERVAL if interval is None else interval, DELAY if delay is None else delay,
                   MIN_LEFT if min_left is None else min_left)
    _ACTIVE.append(rep)
    try:
        yield rep
    finally:
        _ACTIVE.remove(rep)


class Watch:
    """The bar of one run: a thread that polls ``read()`` (attached once the loop's logs exist).

    Use :func:`watch`. ``frames`` keeps every line drawn (for the tests and the final line).
    """

    def __init__(self, rep: Reporter | None, what: str, total: int, unit: str) -> None:
        self.rep, self.what, self.total, self.unit = rep, what, int(total), unit
        self.read: Callable[[], int] | None = None
        self.frames: list[str] = []
        self.t0 = time.monotonic()
        self._stop: threading.Event | None = None  # made only when a bar may be drawn
        self._thread: threading.Thread | None = None

    def attach(self, read: Callable[[], Any]) -> None:
        """The loop's counter (the tick reached), read by the thread."""
        self.read = lambda: int(read())
        self.t0 = time.monotonic()

    def done(self) -> int:
        """The ticks done so far (0 before the loop is attached)."""
        return self.read() if self.read is not None else 0

    def _show(self, done: int, elapsed: float) -> None:
        line = render(self.what, done, self.total, elapsed, self.unit)
        self.frames.append(line)
        self.rep.stream.write("\r" + line + "\033[K")
        self.rep.stream.flush()

    def _poll(self) -> None:
        rep = self.rep
        while not self._stop.wait(rep.interval):
            if self.read is None:
                continue
            elapsed = time.monotonic() - self.t0
            done = self.done()
            if not self.frames:  # not drawn yet: only a run that has lasted and still has a while to go
                rate = done / elapsed if elapsed > 0 else 0.0
                if elapsed < rep.delay or (rate > 0 and (self.total - done) / rate < rep.min_left):
                    continue
            self._show(done, elapsed)

    def __enter__(self) -> Watch:
        rep = self.rep
        if rep is not None and rep.draw:
            with _LOCK:
                if rep.busy:
                    self.rep = None
                    return self
                rep.busy = True
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._poll, name=f"peintre-progress-{self.what}", daemon=True)
            self._thread.start()
        else:
            self.rep = None
        return self

    def __exit__(self, *exc: object) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        if self.frames:  # the last line: where the loop ended, and the real rate
            self._show(self.done() if self.read is not None else 0, time.monotonic() - self.t0)
            self.rep.stream.write("\n")
            self.rep.stream.flush()
        with _LOCK:
            self.rep.busy = False


def watch(what: str, total: int, unit: str = "ticks") -> Watch:
    """The :class:`Watch` of a run of ``total`` ticks under the active :func:`reporting` block (if any).

    Examples
    --------
    >>> with watch("simulate", 10) as w:  # no reporting block: nothing is drawn
    ...     w.attach(lambda: 10)
    >>> w.frames
    []
    """
    return Watch(active(), what, total, unit)
