"""The points of a sweep: a full grid, a seeded random sample, or a seeded Latin hypercube.

A design is a table: one column per factor and the ``seed`` column (the noise seed each point runs with),
``n`` rows in a fixed order. It depends only on the spec (never on the chunking or the workers), so a
point's index names the same parameters in every run of the same spec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .spec import Factor, SweepSpec

__all__ = ["Design", "make_design"]


@dataclass(frozen=True)
class Design:
    """The design table: ``columns[name]`` has ``n`` entries (float, int, str or a joint list)."""

    n: int
    columns: dict[str, np.ndarray]
    seeds: np.ndarray

    def point(self, i: int) -> dict[str, Any]:
        """The factor values of point ``i`` as plain Python values, with its ``seed``."""
        out = {k: _plain(v[i]) for k, v in self.columns.items()}
        out["seed"] = int(self.seeds[i])
        return out

    def rows(self, start: int, stop: int) -> list[dict[str, Any]]:
        """Points ``start .. stop - 1``."""
        return [self.point(i) for i in range(start, stop)]

    def slice(self, start: int, stop: int) -> Design:
        """The design of points ``start .. stop - 1`` (compact columns: what a chunk ships to a worker)."""
        stop = min(stop, self.n)
        return Design(stop - start, {k: v[start:stop] for k, v in self.columns.items()}, self.seeds[start:stop])


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return list(v) if isinstance(v, (list, tuple)) else v


def _levels(f: Factor, idx: np.ndarray) -> np.ndarray:
    levels = f.levels or ()
    if all(isinstance(x, float) for x in levels):
        return np.asarray(levels, dtype=float)[idx]
    if all(isinstance(x, int) for x in levels):
        return np.asarray(levels, dtype=np.int64)[idx]
    arr = np.empty(len(levels), dtype=object)
    arr[:] = list(levels)
    return arr[idx]


def _from_unit(f: Factor, u: np.ndarray) -> np.ndarray:
    """Map ``u`` in [0, 1) onto the factor's levels or range."""
    if f.levels is not None:
        return _levels(f, np.minimum((u * len(f.levels)).astype(np.int64), len(f.levels) - 1))
    if f.distribution == "uniform":
        return f.low + u * (f.high - f.low)
    if f.distribution == "loguniform":
        return np.exp(math.log(f.low) + u * (math.log(f.high) - math.log(f.low)))
    lo, hi = int(f.low), int(f.high)
    return np.minimum(lo + np.floor(u * (hi - lo)).astype(np.int64), hi - 1)


def design_points(spec: SweepSpec) -> int:
    """The number of points of ``spec``'s design, without making it (a grid: the product of the levels).

    Examples
    --------
    >>> from peintre.sweeps import parse_spec
    >>> design_points(parse_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"],
    ...                           "factors": {"omega": [10.0, 20.0], "payload": [0.0, 0.5, 1.0]}}))
    6
    """
    if spec.design == "grid":
        return math.prod(len(f.levels or ()) for f in spec.factors)
    return int(spec.samples)


def make_design(spec: SweepSpec) -> Design:
    """The points of ``spec``.

    Notes
    -----
    * grid: every combination of the levels, the last factor varying fastest (``itertools.product``).
    * random: factor by factor, ``numpy.random.default_rng(seed)`` draws levels uniformly, ``uniform`` and
      ``integers`` ranges uniformly, ``loguniform`` uniformly in ``log``.
    * latin: factor by factor, ``u_i = (pi(i) + v_i) / n`` with a random permutation ``pi`` and uniform
      ``v_i`` (one point in each of the n strata of every factor), mapped as for random.

    Seeds: the ``seed`` factor if there is one; ``noise_seeds = "per-point"``: independent seeds drawn from
    ``default_rng([seed, 1])``; otherwise the experiment's ``seed`` (common random numbers).

    Examples
    --------
    >>> from peintre.sweeps import parse_spec
    >>> s = parse_spec({"experiment": "track-computed-torque", "metrics": ["torque_peak"],
    ...                 "factors": {"omega": [10.0, 20.0], "payload": [0.0, 0.5, 1.0]}})
    >>> d = make_design(s)
    >>> d.n, d.point(1)["payload"], d.point(3)["omega"]
    (6, 0.5, 20.0)
    """
    cols: dict[str, np.ndarray] = {}
    if spec.design == "grid":
        shape = tuple(len(f.levels or ()) for f in spec.factors)
        n = int(np.prod(shape))
        idx = np.unravel_index(np.arange(n), shape)
        for f, ix in zip(spec.factors, idx, strict=True):
            cols[f.name] = _levels(f, ix)
    else:
        n = spec.samples
        rng = np.random.default_rng(spec.seed)
        for f in spec.factors:
            u = rng.random(n) if spec.design == "random" else (rng.permutation(n) + rng.random(n)) / n
            cols[f.name] = _from_unit(f, u)
    if "seed" in cols:
        seeds = np.asarray(cols["seed"], dtype=np.int64)
    elif spec.noise_seeds == "per-point":
        seeds = np.random.default_rng([spec.seed, 1]).integers(0, 2**31 - 1, size=n, dtype=np.int64)
    else:
        from .binding import binding

        seeds = np.full(n, int(spec.fixed.get("seed", binding(spec.experiment, spec.arm).defaults["seed"])))
    return Design(n=n, columns=cols, seeds=seeds)
