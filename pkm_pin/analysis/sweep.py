"""Running a frequency map: serially, on local processes, or on a Dask cluster.

Rows of the grid (see :mod:`pkm_pin.analysis.workspace`) are independent tasks. Workers rebuild the
robot and layout once (cached per process) from the robot's URDF path and the spec, so only
small arguments travel. Results are bitwise those of the serial sweep.

Faults: rows lost with a worker process that died are solved again in fresh pools (bounded),
else a :class:`SweepError` carries the rows done; SIGINT / SIGTERM returns a partial map.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.workspace import (
    MapOptions,
    assemble_map,
    check_step,
    estimate_bounds,
    make_grid,
    rows_of,
    solve_row,
)
from pkm_pin.elastic.layout import build_layout
from pkm_pin.errors import OptionError, SweepError, require
from pkm_pin.kinematics.task import task_of
from pkm_pin.options import check_choice, check_count
from pkm_pin.robot.loading import load_robot

EXECUTORS = ("serial", "processes", "dask")
#: fresh process pools tried for the rows lost with a worker process that died
POOL_RETRIES = 2
_CACHE: dict = {}  # worker processes: (source, spec) -> layout, built once per process
_LOCK = threading.Lock()


class _Terminated(KeyboardInterrupt):
    """SIGTERM, turned into an interrupt while a map runs (never leaves this module)."""


def _raise_terminated(signum, frame):
    raise _Terminated


@contextlib.contextmanager
def _sigterm_interrupts():
    """While a map runs, SIGTERM raises :class:`_Terminated` (SIGINT: KeyboardInterrupt).

    Only in the main thread and when SIGTERM has its default action (a program's own handler
    or an ignored SIGTERM is left alone); the previous handler is restored afterwards."""
    install = (
        threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    )
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if install else None
    try:
        yield
    finally:
        if install:
            signal.signal(signal.SIGTERM, previous)


def _worker_init():
    """Pool workers leave Ctrl-C to the parent, which stops the map and keeps its rows."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _layout_for(source, spec):
    key = (source, spec)
    with _LOCK:
        if key not in _CACHE:
            path, free_flyer = source
            robot = load_robot(path, geometry=False, free_flyer=free_flyer)
            _CACHE.clear()
            _CACHE[key] = build_layout(robot, spec)
        return _CACHE[key]


def _row_task(source, spec, row_task, targets, q_home, step, options):
    """One row, in a worker process (the layout is rebuilt there once)."""
    return limited_blas(row_task)(_layout_for(source, spec), targets, q_home, step, options)


def _check_rebuildable(layout, source) -> None:
    """Workers rebuild the robot from its URDF: refuse what a rebuild would not reproduce."""
    robot = layout.robot
    path, free_flyer = source
    fresh = load_robot(path, geometry=False, free_flyer=free_flyer)
    own = {lj.name for lj in fresh.loops}
    used = {c.name for c in layout.connections if c.kind == "loop"}
    same = (
        own == used
        and fresh.task == robot.task
        and tuple(fresh.actuated) == tuple(robot.actuated)
        and np.array_equal(fresh.q0, robot.q0)
        and fresh.model.nq == robot.model.nq
    )
    if not same:
        raise OptionError(
            "process and Dask sweeps rebuild the robot from its URDF, but this robot or "
            "layout differs from its URDF (loop joints passed to build_layout, or a changed "
            "task, actuated joints or home pose): declare them in the URDF, or use "
            "executor='serial'"
        )


def _progress(total, enabled, desc):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # progress bars are optional
        return None
    return tqdm(total=total, desc=desc, unit="row", file=sys.stderr)


def frequency_map(
    layout,
    *,
    step: float = 0.05,
    bounds: dict | None = None,
    fixed: dict | None = None,
    options: MapOptions | None = None,
    executor: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    q0=None,
    task=None,
    row_task=solve_row,
):
    """First natural frequency over the constant-orientation workspace.

    SIGINT (Ctrl-C) or SIGTERM stops the sweep cleanly: the map of the rows done is returned,
    *partial* (``computed``, ``interrupted``), with a warning. Rows lost with a worker process
    that died are solved again in fresh pools (:data:`POOL_RETRIES`, with a warning).

    Args:
        layout: the elastic layout of a robot with a declared task (a PKM from ``urdf/``), or
            of any robot with ``task``.
        step: cube side of the grid (m); the seed uses 0.05.
        bounds: position coordinate -> (low, high) (m); default a box reaching as far as the
            IKP converges from the home pose along each axis.
        fixed: values of the non-swept task coordinates (default the home pose's).
        options: numerical choices (:class:`~pkm_pin.analysis.workspace.MapOptions`).
        executor: ``serial``, ``processes`` (local process pool) or ``dask``.
        workers: number of processes / local Dask workers (default: CPU count).
        scheduler: Dask scheduler address (``tcp://host:8786``), or ``"local"`` (default) for
            a local cluster started for the sweep.
        progress: show a progress bar on stderr.
        q0: home configuration (nq,) the sweep starts from (it selects the working mode);
            default the robot's home pose.
        task: the map's :class:`~pkm_pin.kinematics.task.Task`, overriding the robot's (a
            serial arm: ``Task("tool0", ("x", "y", "z", "rx", "ry", "rz"))`` sweeps x y z at
            the home orientation); carried to every row in ``options.task``.
        row_task: the function solving one row, ``row_task(layout, targets, q_home, step,
            options) -> dict`` (default :func:`~pkm_pin.analysis.workspace.solve_row`), a hook
            for instrumentation and fault tests; process and Dask maps pickle it: a
            module-level function (or a ``functools.partial`` of one).

    Returns:
        The :class:`~pkm_pin.analysis.workspace.FrequencyMap` (partial if interrupted).

    Raises:
        SweepError: rows still lost after the retries (it carries the partial map).
    """
    check_choice("executor", executor, EXECUTORS)
    check_step(step)
    if workers is not None:
        check_count("workers", workers)
    options = (options or MapOptions()).with_task(task)
    robot = layout.robot
    task = task_of(robot, options.task)
    if scheduler is not None and executor != "dask":
        raise OptionError(f"scheduler={scheduler!r} goes with executor='dask', not {executor!r}")
    q_home = _home(robot, q0)
    bounds = bounds or estimate_bounds(robot, step, q_home=q_home, tol=options.ik_tol, task=task)
    axes, fixed, targets = make_grid(robot, step, bounds, fixed, task)
    rows = rows_of(targets, tuple(len(a) for a in axes.values()))
    source = (str(robot.urdf_path), bool(robot.free_flyer))
    if executor != "serial":
        _check_rebuildable(layout, source)
    job = (source, layout.spec, row_task)
    args = [(targets[r], q_home, step, options) for r in rows]
    bar = _progress(len(rows), progress, f"f1 map {robot.name}")
    results = [None] * len(rows)
    stopped, lost = _run(executor, layout, job, args, results, bar, workers, scheduler)
    if bar:
        bar.close()
    fmap = assemble_map(robot, axes, fixed, targets, rows, results, step, options, stopped)
    if stopped:
        done = sum(r is not None for r in results)
        msg = f"the map was interrupted ({stopped}) after {done} of {len(rows)} rows"
        warnings.warn(f"{msg}: returning the partial map", RuntimeWarning, stacklevel=2)
    elif lost:
        raise SweepError(_lost_message(executor, lost, args, fmap.dofs, axes), lost, fmap)
    return fmap


def _run(executor, layout, job, args, results, bar, workers, scheduler):
    """Solve the rows into ``results`` (None: not done); stop cleanly on SIGINT / SIGTERM.
    Returns (``"SIGINT"`` / ``"SIGTERM"`` if a signal stopped the map, else None; rows lost)."""
    workers = workers or os.cpu_count() or 1
    with _sigterm_interrupts():
        try:
            if executor == "serial":  # this layout itself, no cache
                run = limited_blas(job[2])
                for i, a in enumerate(args):
                    results[i] = run(layout, *a)
                    bar and bar.update()
                return None, []
            if executor == "processes":
                return None, _process_rows(job, args, results, bar, workers)
            return None, _dask_rows(job, args, results, bar, workers, scheduler)
        except KeyboardInterrupt as exc:
            return ("SIGTERM" if isinstance(exc, _Terminated) else "SIGINT"), []


def _process_rows(job, args, results, bar, workers) -> list[int]:
    """Rows on local processes; rows lost with a dead worker go to a fresh pool, the last time
    one at a time (only a row that ends its worker by itself stays lost). Returns those."""
    lost = _pool_pass(job, args, range(len(args)), results, bar, workers)
    for attempt in range(1, POOL_RETRIES + 1):
        if not lost:
            break
        last = attempt == POOL_RETRIES
        msg = (
            f"a worker process died (killed or crashed): recomputing {len(lost)} of "
            f"{len(args)} rows in a fresh process pool{', one at a time' if last else ''} "
        )
        warnings.warn(msg + f"(retry {attempt} of {POOL_RETRIES})", RuntimeWarning, stacklevel=5)
        if last:
            lost = _single_pass(job, args, lost, results, bar)
        else:
            lost = _pool_pass(job, args, lost, results, bar, workers)
    return lost


def _pool_pass(job, args, todo, results, bar, workers) -> list[int]:
    """Solve the rows ``todo`` on a fresh process pool; returns the rows lost with a worker.

    A stop (KeyboardInterrupt) or a row's error keeps every row done, ends the pool at once
    (:func:`_stop_pool`) and goes on up."""
    ex, lost = _pool(min(workers, len(todo))), []
    futs = {ex.submit(_row_task, *job, *args[i]): i for i in todo}
    try:
        for f in as_completed(futs):
            try:
                results[futs[f]] = f.result()
            except BrokenProcessPool:
                lost.append(futs[f])
                continue
            bar and bar.update()
    except BaseException:
        for f, i in futs.items():
            if results[i] is None and f.done() and not f.cancelled() and f.exception() is None:
                results[i] = f.result()
        _stop_pool(ex)
        raise
    ex.shutdown(wait=True)
    return sorted(lost)


def _single_pass(job, args, todo, results, bar) -> list[int]:
    """Solve the rows ``todo`` one at a time in a one-worker pool: a broken pool then names
    its row for sure (and is replaced). Returns the rows lost."""
    ex, lost = _pool(1), []  # its worker starts on the first row
    try:
        for i in todo:
            try:
                results[i] = ex.submit(_row_task, *job, *args[i]).result()
            except BrokenProcessPool:
                lost.append(i)
                ex.shutdown(wait=True)
                ex = _pool(1)  # a fresh pool for the next row
                continue
            bar and bar.update()
    except BaseException:
        _stop_pool(ex)
        raise
    ex.shutdown(wait=True)
    return lost


def _stop_pool(ex) -> None:
    """Cancel the rows not started and end the workers now: a stop waits for no row."""
    if hasattr(ex, "terminate_workers"):  # Python >= 3.14
        return ex.terminate_workers()
    procs = list((getattr(ex, "_processes", None) or {}).values())  # before 3.14: private
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()


def _pool(workers):
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    return ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_init)


def _lost_message(executor, lost, args, dofs, axes) -> str:
    """What :class:`SweepError` says: how many rows, which (by their fixed coordinates)."""
    swept = [dofs.index(d) for d in list(axes)[:-1]]  # a row: all swept coordinates but the last
    names = [" ".join(f"{dofs[k]}={args[i][0][0, k]:.6g}" for k in swept) for i in lost[:10]]
    shown = ", ".join(f"{i} ({n or 'the only row'})" for i, n in zip(lost, names))
    shown += " ..." if len(lost) > 10 else ""
    cause = (
        f"their worker process died again after {POOL_RETRIES} fresh pools (the last one "
        "solving one row at a time)"
        if executor == "processes"
        else "their Dask workers died (KilledWorker, after Dask's own retries)"
    )
    return (
        f"{len(lost)} of {len(args)} rows of the map lost: {cause}. Rows lost: {shown}. "
        "The rows computed are kept (SweepError.partial_map); run the rows lost with "
        "executor='serial' in a separate process to see what ends their worker"
    )


def _home(robot, q0) -> np.ndarray:
    """The sweep's start configuration, checked (closed loops, right size)."""
    q = np.array(robot.q0 if q0 is None else q0, float).ravel()
    nq = robot.model.nq
    if q.shape != (nq,) or not np.all(np.isfinite(q)):
        raise OptionError(f"q0 must be {nq} finite numbers for {robot.name}, got {q.size}")
    return q


#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 5.0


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


def _dask_rows(job, args, results, bar, workers, scheduler) -> list[int]:
    """Rows on a Dask cluster, into ``results``; returns the rows lost (KilledWorker)."""
    distributed = require("dask.distributed", "sweep", "executor='dask'")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    cluster = None
    if scheduler in (None, "local"):
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = _connect(Client, scheduler)
    try:
        futs = [client.submit(_row_task, *job, *a, pure=False) for a in args]
        index = {f.key: i for i, f in enumerate(futs)}
        lost = []
        for f in distributed.as_completed(futs):
            try:
                results[index[f.key]] = f.result()
            except distributed.KilledWorker:  # Dask has retried it on other workers
                lost.append(index[f.key])
                continue
            bar and bar.update()
        return sorted(lost)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
