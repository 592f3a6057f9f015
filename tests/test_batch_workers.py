"""simulate_batch's workers: any number of threads, robots that diverge at different ticks, rows after a
divergence zeroed (the logs are allocated uninitialised), the same bits as one simulate per robot; and
the compiled loop's functions that must not allocate are compiled without the numba runtime."""

from __future__ import annotations

import numba
import numpy as np
import pytest

import peintre
from peintre._kernels import loop as _loop
from peintre._kernels.loop import _fetch_add
from peintre.simulation import batch as batch_module

ARM = peintre.PlanarArm.default()


def test_atomic_counter_hands_out_every_index_once() -> None:
    @numba.njit(parallel=True)
    def take_all(nb: int, out: np.ndarray, n_workers: int) -> None:
        counter = np.zeros(1, dtype=np.int64)
        for _w in numba.prange(n_workers):
            while True:
                b = _fetch_add(counter, 1)
                if b >= nb:
                    break
                out[b] += 1

    out = np.zeros(20_000, dtype=np.int64)
    take_all(out.shape[0], out, 2)
    assert np.all(out == 1)


@pytest.mark.parametrize("threads", [1, 2])
def test_mixed_divergence_rows_zeroed_and_bitwise_single_runs(threads: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Falling arms under a tight guard (|x| <= 20): hanging starts survive, the others stop at tick 0 or later.

    The logs come NaN-filled (instead of merely uninitialised) so that a row left unwritten shows."""
    def nan_logs(nb: int, kr: int, n: int) -> tuple[np.ndarray, ...]:
        return tuple(np.full((nb, kr, n), np.nan) for _ in range(3))

    monkeypatch.setattr(batch_module, "batch_logs", nan_logs)
    h = -np.pi / 2
    q0s = np.array([[h, 0, 0, 0], [h + 0.3, 0, 0, 0], [0, 0, 0, 0], [h + 0.8, 0.3, 0, 0], [h + 1.2, 0, 0, 0],
                    [h, 0.5, 0, 0]])
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        batch = peintre.simulate_batch(ARM, q0s, None, 0.5, max_abs=20.0, record_every=7, ignore_errors=True)
    finally:
        numba.set_num_threads(old)
    assert batch.diverged.any() and not batch.diverged.all()
    assert len({int(k) for k in batch.n_valid[batch.diverged]}) > 1  # stopped at different samples
    for b in range(q0s.shape[0]):
        k = int(batch.n_valid[b])
        assert np.all(batch.q[b, k:] == 0.0) and np.all(batch.qd[b, k:] == 0.0) and np.all(batch.tau[b, k:] == 0.0)
        single = peintre.simulate(ARM, q0s[b], None, 0.5, max_abs=20.0, ignore_errors=True)
        assert single.meta["success"] == (not batch.diverged[b])
        np.testing.assert_array_equal(batch.q[b, :k], single.q[::7][:k])
        np.testing.assert_array_equal(batch.qd[b, :k], single.qd[::7][:k])
        np.testing.assert_array_equal(batch.tau[b, :k], single.tau[::7][:k])


def test_hot_loop_functions_run_without_the_numba_runtime() -> None:
    """_nrt=False: numba refuses to compile an allocation in them, and they pay no reference counting."""
    for fn in (_loop._loop_flat, _loop.plant_advance, _loop.saturate, _loop.integral_mask, _loop.tick_apply,
               _loop.tick_sense, _loop.tick_advance):
        assert fn.targetoptions.get("_nrt") is False, fn
