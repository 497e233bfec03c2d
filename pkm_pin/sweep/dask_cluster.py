"""The rows of a frequency map on a Dask cluster: a local one started for the map, or one at
a scheduler's address (``frequency_map(..., executor="dask", scheduler=...)``).

The chunks are those of the process pools (:func:`~pkm_pin.sweep.executors.chunk_rows`),
each solved on a worker by the same row function on the layout the worker rebuilt once
(:func:`~pkm_pin.sweep.executors.worker_layout`): the map is bitwise the serial one. The
chunks go to the scheduler as one graph. A local cluster's workers are forks of this
package's fork server (:mod:`~pkm_pin.sweep.workers`), with ``distributed`` imported when
a Dask map started the server (:data:`LOCAL_PRELOAD`; the map starts it while it plans the
rows; a server a process pool started first has the pipeline only, and each worker imports
distributed itself), one thread and one BLAS thread each, and run with the settings of
:data:`LOCAL_DASK_CONFIG`. Against a process pool on the same map, such a
cluster costs a fixed ~0.8 s CPU of its own (importing distributed in this process and in
the fork server, ~0.2 s each; starting the scheduler, nannies, workers and client; ~3 ms a
chunk; heartbeats), and the same CPU per cell.
"""

from __future__ import annotations

import re
import sys

from pkm_pin._blas import blas_environment, blas_thread_env
from pkm_pin.errors import OptionError, require
from pkm_pin.sweep.executors import RowRunner, chunk_rows, solve_chunk, worker_layout
from pkm_pin.sweep.workers import mp_context

__all__ = [
    "CONNECT_TIMEOUT",
    "LOCAL_DASK_CONFIG",
    "LOCAL_PRELOAD",
    "ChunkRows",
    "dask_rows",
    "is_local",
]

#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 5.0
#: Dask settings of a local cluster started for a map: one BLAS thread per worker, no
#: ``MALLOC_TRIM_THRESHOLD_`` (setting it turns off glibc's dynamic mmap threshold: every
#: large temporary array is then mmapped and page-faulted afresh, +45% CPU per cell), no
#: statistical profiler sampling the task thread every 10 ms, no spilling to disk (a map's
#: worker holds one layout), the nannies' memory check (terminate at 95 %) every 1 s instead of
#: 100 ms, the system monitor every 5 s instead of 0.5 s,
#: the event loops' tick every 1 s instead of 20 ms, no work stealing (chunks are queued on
#: the scheduler and handed out as workers free up): ~0.4 s CPU of a 1694-cell 3T1R map; no
#: GIL-contention poll (a thread knocking every 1 ms when ``gilknocker`` is installed) and no
#: HTTP routes (the dashboard is off: a private cluster serves no metrics)
LOCAL_DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.target": False,
    "distributed.worker.memory.spill": False,
    "distributed.worker.memory.pause": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.tick.interval": "1s",
    "distributed.scheduler.work-stealing": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.scheduler.http.routes": [],
    "distributed.worker.http.routes": [],
}

#: modules the fork server imports besides the pipeline when a local cluster's map starts it
#: (:func:`~pkm_pin.sweep.workers.mp_context`): each worker is then a fork with them loaded
LOCAL_PRELOAD = ("distributed", __name__)


def _dask_chunk(source, spec, row_task, q_home, step, options, targets, starts=None):
    """A chunk on a Dask worker, on the layout of ``source`` and ``spec`` (built once)."""
    layout = worker_layout(source, spec)
    return ChunkRows(solve_chunk(layout, row_task, q_home, step, options, targets, starts))


class ChunkRows:
    """A chunk's row results (a :class:`~pkm_pin.sweep.row_result.RowResult` per row, or the
    dict of a row function of one's own: anything with ``values()``) as one object for Dask,
    which sizes every result it keeps: through ``__sizeof__`` here, instead of walking each
    row's arrays (~8000 dispatched calls of a 1694-cell 3T1R map per worker)."""

    __slots__ = ("rows",)

    def __init__(self, rows: list[dict]):
        self.rows = rows

    def __sizeof__(self) -> int:
        return 64 + sum(
            getattr(a, "nbytes", None) or sys.getsizeof(a) for r in self.rows for a in r.values()
        )


def _connect(Client, scheduler: str):
    """A Dask client of ``scheduler`` (``tcp://host:port``), or a clear error, fast."""
    if not re.fullmatch(r"(tcp|tls|inproc|ucx)://[^\s:/]+(:\d+)?/?", str(scheduler)):
        raise OptionError(
            f"scheduler {scheduler!r} is not an address such as "
            "tcp://127.0.0.1:8786 (or 'local' for a local cluster)"
        )
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        raise OptionError(
            f"no Dask scheduler answers at {scheduler} within "
            f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}): start one "
            "(dask scheduler) or use executor='processes'"
        ) from None
    except Exception as exc:  # noqa: BLE001 (something else answers there: not a scheduler)
        raise OptionError(
            f"what answers at {scheduler} is not a Dask scheduler ({type(exc).__name__}): "
            "give a scheduler's address or use executor='processes'"
        ) from None


def _local_cluster(distributed, workers):
    """A local cluster of ``workers`` processes with one thread and one BLAS thread each."""
    import dask

    # workers forked with distributed imported, or spawned (no fork server of this module's)
    # (distributed's first nanny sets the fork server's preload list itself: a private flag
    # of distributed.utils could keep ours and save ~0.25 s CPU a map, but the package writes
    # no private attribute of a dependency)
    method = mp_context(extra=LOCAL_PRELOAD).get_start_method()
    config = {
        **LOCAL_DASK_CONFIG,
        "distributed.nanny.pre-spawn-environ": blas_thread_env(),
        "distributed.worker.multiprocessing-method": method,
    }
    # nannies read both when created (the environment's values win over the config's) and
    # start their workers with them
    with dask.config.set(config), blas_environment():
        return distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )


def is_local(scheduler) -> bool:
    """Whether ``scheduler`` asks for a local cluster started for the map (None or "local")."""
    return scheduler is None or scheduler == "local"


def dask_rows(runner: RowRunner, workers: int, scheduler) -> list[int]:
    """Rows on a Dask cluster (``scheduler`` an address, or None / ``"local"``: a local
    cluster of ``workers`` processes started for the map); returns the rows lost
    (``KilledWorker``)."""
    distributed = require("dask.distributed", "sweep", "executor='dask'")
    n = len(runner.targets)
    if n == 0:
        return []
    cluster = None
    if is_local(scheduler):
        cluster = _local_cluster(distributed, workers)
        client = distributed.Client(cluster)
    else:
        client = _connect(distributed.Client, scheduler)
    try:
        row_cells = max(len(t) for t in runner.targets)
        width = workers if cluster is not None else max(sum(client.nthreads().values()), 1)
        source, spec = runner.job.source, runner.job.spec
        chunks = chunk_rows(row_cells, n, width)
        args = zip(*(runner.payload(c) for c in chunks))  # one graph for every chunk
        futs = client.map(
            _dask_chunk, [source] * len(chunks), [spec] * len(chunks), *args, pure=False
        )
        index = {f.key: c for f, c in zip(futs, chunks)}
        lost = []
        for f in distributed.as_completed(futs):
            try:  # result() waits again if the worker holding it died: Dask recomputes it
                runner.store(index[f.key], f.result().rows)
            except distributed.KilledWorker:  # Dask has retried it on other workers
                lost.extend(index[f.key])
            f.release()  # stored: a worker that dies later need not recompute it
        return sorted(lost)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
