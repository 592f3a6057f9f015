"""One compiled sweep batch: a design's points run by :func:`~peintre._kernels.sweep.sweep_batch` on a chosen
number of numba threads, and the warm-up that loads it in a process before its first chunk."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._kernels.sweep import METRICS, sweep_batch, want_mask
from .binding import Binding, batch_arrays, binding
from .spec import SweepSpec

__all__ = ["point_params", "run_kernel", "warm_up"]


def point_params(spec: SweepSpec, b: Binding, row: Mapping[str, Any]) -> Any:
    """A point's parameters (the experiment's :class:`~peintre.experiments.parameters.Parameters`): its
    defaults, the spec's fixed values, then the design row."""
    return b.point({**b.defaults, **spec.fixed, **row})


def run_kernel(x: Any, want: int, threads: int, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """One :func:`~peintre._kernels.sweep.sweep_batch` call on the batch ``x`` for ``n_ticks`` control periods,
    on exactly ``threads`` numba threads (restored after): the metrics (B, len(METRICS)) and infos (B, 5)."""
    import numba

    nb = x.Q0.shape[0]
    o = np.empty((nb, len(METRICS)))
    inf = np.zeros((nb, 5), dtype=np.int64)
    use = max(1, min(threads, nb, numba.config.NUMBA_NUM_THREADS))
    before = numba.get_num_threads()
    numba.set_num_threads(use)
    try:
        sweep_batch(x.kind, x.Pm, x.tref, x.fpar, x.tau_c, x.flags, x.Ps, x.G, x.TL, x.Q0, x.QD0, x.jrefs, x.jidx,
                    x.noises, x.nidx, x.elims, n_ticks, x.nsub, x.dt, x.integ, x.max_abs, want, o, inf, use)
    finally:
        numba.set_num_threads(before)
    return o, inf


def warm_up(spec: SweepSpec, point: Mapping[str, Any]) -> None:
    """Load the compiled sweep batch in this process (numba's cache) by running ``point`` (a design row) for
    two control periods; nothing is written. A Dask worker does it once, before its first chunk."""
    b = binding(spec.experiment, spec.arm)
    p = point_params(spec, b, point)
    x = batch_arrays(b, [p])
    run_kernel(x, want_mask(spec.metrics), 1, min(2, x.n_ticks))


