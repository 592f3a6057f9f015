"""The Dask side of a sweep: the LocalCluster a sweep starts, and the warm-up of every worker.

Imported only when a sweep runs on Dask (``dask.distributed`` takes ~0.5 s to import).

Measured on the 2-core machine (``benchmarks/sweep.py``, docs/sweeps.md "Where the time goes"): an idle
2-worker LocalCluster with Dask's defaults burns 0.1 core (the workers' statistical profiler samples the
running task every 10 ms, the event-loop tick every 20 ms, the system monitor every 0.5 s, the memory
monitor every 0.1 s); with :data:`QUIET` it burns 0.01 core. On 2 cores that tenth of a core is taken from
the workers, so a sweep's own cluster runs with :data:`QUIET` (a cluster given with ``scheduler=`` or
``client=`` keeps its own settings).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import dask
from dask.distributed import Client, LocalCluster, WorkerPlugin

from .kernel import warm_up
from .spec import SweepSpec

__all__ = ["QUIET", "WarmUp", "local_cluster", "warm_workers"]

#: Dask settings of a sweep's own LocalCluster: no statistical profiler, slow health and memory monitors
#: (a worker over its memory limit is still restarted, within a second instead of 0.1 s).
QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.client.scheduler-info-interval": "10s",
    "distributed.deploy.cluster-repr-interval": "10s",
}


def local_cluster(workers: int | None) -> tuple[LocalCluster, Client]:
    """A LocalCluster of ``workers`` single-threaded worker processes (default: one per core) with
    :data:`QUIET`, and its client."""
    with dask.config.set(QUIET):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=50)
        return cluster, Client(cluster)


class WarmUp(WorkerPlugin):
    """Load the sweep's compiled batch in a worker (numba's cache, ~0.3-1 s per process) when the worker
    starts or joins (a replaced worker too), before its first chunk, so that no chunk pays it; the worker
    then leaves Ctrl-C to the driver."""

    name = "peintre-sweep-warm-up"

    def __init__(self, spec: SweepSpec, point: Mapping[str, Any]) -> None:
        self.spec, self.point = spec, dict(point)

    def setup(self, worker: Any) -> None:  # noqa: ARG002 (Dask's signature)
        _leave_ctrl_c_to_the_driver()
        warm_up(self.spec, self.point)


def _leave_ctrl_c_to_the_driver() -> None:
    """A worker ignores SIGINT: Ctrl-C in the terminal reaches every process of the group, and a worker would
    print its KeyboardInterrupt traceback; the driver stops the workers itself (and exits 130)."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # where a handler can be set (a Nanny's worker)
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def warm_workers(client: Client, spec: SweepSpec, point: Mapping[str, Any]) -> None:
    """Register :class:`WarmUp` (running ``point``, a design row) on ``client``'s cluster: returns once every
    current worker has loaded the kernels; workers that join later load them when they join."""
    client.register_plugin(WarmUp(spec, point))
