"""Which samples a run records: ``record_every`` of :func:`~peintre.simulate` and
:func:`~peintre.simulate_kinematic`.

A run of ``n`` ticks (or steps) records the ticks ``0, r, 2 r, ...`` and always the last one, ``n``: its
logs have ``ceil(n / r) + 1`` rows. The loops write every tick into row ``ceil(k / r)`` (a tick between two
recorded ones is overwritten by the next recorded one), so the compiled and the Python loops record the
same rows, and ``record_every = r`` gives exactly the rows ``0, r, 2 r, ..., n`` of ``record_every = 1``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ..errors import ConfigError

__all__ = ["check_record_every", "recorded_rows", "recorded_ticks", "thinning_warning"]


def check_record_every(value: Any, key: str = "record_every") -> int:
    """``record_every`` as an int >= 1, or a :class:`~peintre.errors.ConfigError` naming it.

    Integers and integral floats (``10.0``, ``1e3``, as a study file or ``--set`` may give them) are
    accepted; booleans, fractions, zero, negatives, NaN and text are not.

    Examples
    --------
    >>> check_record_every(10), check_record_every(1e3)
    (10, 1000)
    >>> check_record_every(0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    peintre.errors.ConfigError: record_every: expected a whole number of samples >= 1 (...), got 0
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if ok:
        f = float(value)
        ok = math.isfinite(f) and f == int(f) and f >= 1
    if not ok:
        raise ConfigError(f"expected a whole number of samples >= 1 (1 records every sample, 10 one in ten), got "
                          f"{value!r}", key=key, value=value)
    return int(value)


def recorded_rows(n_ticks: int, every: int) -> int:
    """Rows of the logs of a run of ``n_ticks`` ticks recorded every ``every``: ``ceil(n_ticks / every) + 1``.

    Examples
    --------
    >>> recorded_rows(10, 1), recorded_rows(10, 3), recorded_rows(9, 3), recorded_rows(10, 50)
    (11, 5, 4, 2)
    """
    return -(-int(n_ticks) // int(every)) + 1


def recorded_ticks(last: int, every: int) -> np.ndarray:
    """The ticks held by the rows of a run whose last logged tick is ``last`` (-1: none).

    Examples
    --------
    >>> recorded_ticks(10, 3).tolist(), recorded_ticks(9, 3).tolist(), recorded_ticks(-1, 3).tolist()
    ([0, 3, 6, 9, 10], [0, 3, 6, 9], [])
    """
    if last < 0:
        return np.zeros(0, dtype=np.int64)
    ticks = np.arange(0, last + 1, every, dtype=np.int64)
    return ticks if ticks[-1] == last else np.append(ticks, np.int64(last))


def thinning_warning(n_ticks: int, every: int, what: str = "ticks") -> list[str]:
    """A warning when ``every`` leaves only the first and the last sample (it exceeds the run).

    Examples
    --------
    >>> thinning_warning(100, 10)
    []
    >>> thinning_warning(100, 500)[0][:40]
    'record_every = 500 exceeds the run (100 '
    """
    if every <= n_ticks:
        return []
    return [f"record_every = {every} exceeds the run ({n_ticks} {what}): only the first and the last samples are "
            "recorded, so the series and the metrics computed from them say little"]
