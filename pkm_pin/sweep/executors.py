"""Where the rows of a frequency map are solved: local process pools (Dask clusters:
:mod:`~pkm_pin.sweep.dask_cluster`).

The unit of work sent to a worker is a *chunk*: a few consecutive rows (:func:`chunk_rows`),
each still solved on its own by the row function, so a chunk's results are bitwise those of
its rows solved one by one (serially, on processes or on Dask). What a worker needs to solve a
chunk travels once, not once per cell:

- the robot and its layout are rebuilt once per worker process from the URDF path and the
  spec (:func:`worker_layout`, cached per process, keyed by robot and spec); a process pool
  builds it in its initializer, a Dask worker on its first chunk of a map;
- a chunk carries the row function, the home pose, the step, the options and the targets of
  its rows; it returns one small dict of arrays per row;
- local worker processes (a pool's, a local Dask cluster's) start as
  :mod:`~pkm_pin.sweep.workers` says: on Linux forks of a fork server that imported the
  pipeline once (it starts importing while the map is planned); a pool's workers start while
  this process makes the row starts (:func:`start_pool`);
- each worker process runs one BLAS thread, set through the environment before numpy loads
  (:func:`pkm_pin._blas.blas_environment` around the start of the fork server, or of spawned
  workers, and the nanny's ``pre-spawn-environ`` on a local Dask cluster). A BLAS limit set at
  run time from a thread other than the main one is ignored by OpenBLAS, and Dask runs tasks
  on threads.

Faults: rows lost with a worker process that died are solved again in fresh pools
(:data:`POOL_RETRIES`, the last pass one row at a time); Dask retries on its own
(``KilledWorker``). A stop (KeyboardInterrupt) keeps every chunk done and ends the pool at once.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import NamedTuple

from pkm_pin._blas import blas_environment, limited_blas
from pkm_pin.elastic.layout import build_layout
from pkm_pin.robot.loading import load_robot
from pkm_pin.sweep.workers import mp_context

#: fresh process pools tried for the rows lost with a worker process that died
POOL_RETRIES = 2
#: cells a chunk of rows aims at: fewer, longer tasks (less scheduling per cell: a task costs
#: a local Dask cluster ~3 ms CPU, its client and its worker together, a pool ~0.3 ms)
CHUNK_CELLS = 64
#: at least this many chunks per worker, so that the last chunks even out the workers' loads
CHUNKS_PER_WORKER = 8
_CACHE: dict = {}  # (source, spec) -> layout, in a worker process (one entry)
_LOCK = threading.Lock()


def chunk_rows(row_cells: int, n_rows: int, workers: int) -> list[list[int]]:
    """Consecutive rows grouped into chunks of about :data:`CHUNK_CELLS` cells, with at least
    :data:`CHUNKS_PER_WORKER` chunks per worker when there are enough rows; the last
    ``2 * workers`` rows go one per chunk, so that the workers finish together.

    Args:
        row_cells: cells per row.
        n_rows: number of rows.
        workers: worker processes (or threads of a Dask cluster).

    Returns:
        Lists of row indices, in order, covering ``range(n_rows)`` once.
    """
    workers = max(workers, 1)
    size = math.ceil(CHUNK_CELLS / max(row_cells, 1))
    size = max(1, min(size, n_rows // (workers * CHUNKS_PER_WORKER)))
    bulk = max(n_rows - 2 * workers, 0) if size > 1 else n_rows
    chunks = [list(range(i, min(i + size, bulk))) for i in range(0, bulk, size)]
    return chunks + [[i] for i in range(bulk, n_rows)]


def worker_layout(source, spec):
    """The layout of the robot ``source = (urdf_path, free_flyer)`` with ``spec``, built once
    per process (a new robot or spec replaces the cached one)."""
    key = (source, spec)
    with _LOCK:
        if key not in _CACHE:
            path, free_flyer = source
            robot = load_robot(path, geometry=False, free_flyer=free_flyer)
            _CACHE.clear()
            _CACHE[key] = build_layout(robot, spec)
        return _CACHE[key]


@limited_blas
def solve_chunk(layout, row_task, q_home, step, options, targets, starts=None) -> list[dict]:
    """The rows ``targets`` (a list of (n, dofs) arrays), each solved on its own by
    ``row_task``, under one BLAS limit, from ``q_home`` or its own start configuration
    (``starts``: one per row, None for ``q_home``; :mod:`~pkm_pin.sweep.row_starts`)."""
    starts = starts or [None] * len(targets)
    return [
        row_task(layout, t, q_home if q is None else q, step, options)
        for t, q in zip(targets, starts)
    ]


_JOB: dict = {}  # in a pool worker process: the map's (source, spec)


def _pool_init(source, spec):
    """A pool worker: leaves Ctrl-C to the parent, builds the layout once. A failure is
    raised again by the first chunk (which builds it again), with its own message."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _JOB["job"] = (source, spec)
    with contextlib.suppress(Exception):
        worker_layout(source, spec)


def _warm() -> None:
    """A pool's first task: it only makes a worker start."""


def _pool_chunk(row_task, q_home, step, options, targets, starts=None):
    """A chunk in a pool worker, on the layout its initializer built."""
    layout = worker_layout(*_JOB["job"])
    return solve_chunk(layout, row_task, q_home, step, options, targets, starts)


class MapJob(NamedTuple):
    """What a worker process needs to solve a map's rows: how to rebuild the layout
    (``source = (urdf_path, free_flyer)`` and ``spec``) and the row function."""

    source: tuple
    spec: object
    row_task: Callable


class RowCommon(NamedTuple):
    """What every row of a map shares: the home configuration (rad, m), the grid step (m)
    and the :class:`~pkm_pin.sweep.workspace.MapOptions`."""

    q_home: object
    step: float
    options: object


class RowRunner:
    """The rows of one map and where their results go.

    Attributes:
        job: the :class:`MapJob` (what rebuilds the layout, the row function).
        common: the :class:`RowCommon` of every row.
        targets: (n, dofs) targets of each row.
        results: per row, its result dict, or None while not done.
        bar: a progress bar (``update(n)``) or None.
        starts: per row, the configuration it starts from (a row start), or None (``q_home``);
            computed on first use by ``prepare()`` when given (so that a process pool can
            start its workers meanwhile).
    """

    def __init__(self, job, common, targets, results=None, bar=None, starts=None, prepare=None):
        self.job, self.common, self.targets = job, common, targets
        self.results = [None] * len(targets) if results is None else results
        self.bar = bar
        self._starts, self._prepare = starts, prepare

    @property
    def starts(self) -> list:
        if self._starts is None:
            made = self._prepare() if self._prepare is not None else None
            self._starts = made if made is not None else [None] * len(self.targets)
        return self._starts

    def payload(self, rows):
        """What a worker gets for the chunk ``rows``: row function, common values, targets,
        start configurations."""
        return (
            self.job.row_task,
            *self.common,
            [self.targets[i] for i in rows],
            [self.starts[i] for i in rows],
        )

    def store(self, rows, chunk_results):
        """Keep a chunk's results (one dict of arrays per row) and advance the progress bar."""
        for i, r in zip(rows, chunk_results):
            self.results[i] = r
        self.bar and self.bar.update(len(rows))


def start_pool(workers: int, job: MapJob) -> ProcessPoolExecutor:
    """A process pool for the rows of ``job`` (a :class:`MapJob`) whose ``workers`` start now
    (forks of the fork server, or spawned, and their layout), while the caller goes on (the
    row starts); the caller ends it (``shutdown``, or :func:`stop_pool` at once)."""
    ctx = mp_context()
    ex = _pool(workers, job, ctx)
    if ctx.get_start_method() == "forkserver":  # a submit waits until the server is ready:
        # from a thread (the workers get the server's environment: one BLAS thread)
        threading.Thread(target=_start_workers, args=(ex, workers), daemon=True).start()
    else:
        _start_workers(ex, workers)  # spawned now, in the environment of one BLAS thread
    return ex


def _start_workers(ex, workers) -> None:
    """Make the pool's workers start (a worker starts on a submit)."""
    with blas_environment(), contextlib.suppress(RuntimeError):  # a pool already shut down
        for _ in range(workers):
            ex.submit(_warm)


def process_rows(runner: RowRunner, workers: int) -> list[int]:
    """Rows on local processes; rows lost with a dead worker go to a fresh pool, the last time
    one at a time (only a row that ends its worker by itself stays lost). Returns those."""
    n = len(runner.targets)
    row_cells = max(len(t) for t in runner.targets) if n else 1
    lost = _pool_pass(runner, chunk_rows(row_cells, n, workers), workers)
    for attempt in range(1, POOL_RETRIES + 1):
        if not lost:
            break
        last = attempt == POOL_RETRIES
        msg = (
            f"a worker process died (killed or crashed): recomputing {len(lost)} of "
            f"{n} rows in a fresh process pool{', one at a time' if last else ''} "
        )
        warnings.warn(msg + f"(retry {attempt} of {POOL_RETRIES})", RuntimeWarning, stacklevel=4)
        if last:
            lost = _single_pass(runner, lost)
        else:
            lost = _pool_pass(runner, chunk_rows(row_cells, len(lost), workers), workers, lost)
    return lost


def _pool_pass(runner, chunks, workers, rows=None) -> list[int]:
    """Solve the chunks (of positions in ``rows``, default every row) on a fresh pool; returns
    the rows lost with a worker. A stop or a row's error keeps every chunk done, ends the pool
    at once (:func:`stop_pool`) and goes on up."""
    rows = list(range(len(runner.targets))) if rows is None else rows
    chunks = [[rows[k] for k in c] for c in chunks]
    lost = []
    # the workers start (layout) while this process makes the row starts (in payload)
    ex = start_pool(min(workers, len(chunks)), runner.job)
    try:
        futs = {ex.submit(_pool_chunk, *runner.payload(c)): c for c in chunks}
    except BaseException:
        stop_pool(ex)
        raise
    try:
        for f in as_completed(futs):
            try:
                runner.store(futs[f], f.result())
            except BrokenProcessPool:
                lost.extend(futs[f])
    except BaseException:
        for f, c in futs.items():
            if runner.results[c[0]] is None and f.done() and not f.cancelled():
                if f.exception() is None:
                    runner.store(c, f.result())
        stop_pool(ex)
        raise
    ex.shutdown(wait=True)
    return sorted(lost)


def _single_pass(runner, todo) -> list[int]:
    """Solve the rows ``todo`` one at a time in a one-worker pool: a broken pool then names
    its row for sure (and is replaced). Returns the rows lost."""
    lost = []
    with blas_environment():  # every worker of this pass spawns in here
        ex = _pool(1, runner.job)  # its worker starts on the first row
        try:
            for i in todo:
                try:
                    runner.store([i], ex.submit(_pool_chunk, *runner.payload([i])).result())
                except BrokenProcessPool:
                    lost.append(i)
                    ex.shutdown(wait=True)
                    ex = _pool(1, runner.job)  # a fresh pool for the next row
        except BaseException:
            stop_pool(ex)
            raise
    ex.shutdown(wait=True)
    return lost


def stop_pool(ex) -> None:
    """Cancel the chunks not started and end the workers now: a stop waits for no row."""
    if hasattr(ex, "terminate_workers"):  # Python >= 3.14
        return ex.terminate_workers()
    procs = list((getattr(ex, "_processes", None) or {}).values())  # before 3.14: private
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()


def _pool(workers, job, ctx=None):
    return ProcessPoolExecutor(
        workers,
        mp_context=ctx or mp_context(),
        initializer=_pool_init,
        initargs=(job.source, job.spec),
    )
