"""Running a frequency map: serially, on local processes, or on a Dask cluster.

Rows of the grid (see :mod:`pkm_pin.analysis.workspace`) are independent tasks. Workers rebuild the
robot and layout once (cached per process) from the robot's URDF path and the spec, so only
small arguments travel. Results are bitwise those of the serial sweep.
"""

from __future__ import annotations

import os
import re
import sys
import threading
from concurrent.futures import ProcessPoolExecutor, as_completed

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
from pkm_pin.errors import OptionError, require
from pkm_pin.options import check_choice, check_count
from pkm_pin.robot.loading import load_robot

EXECUTORS = ("serial", "processes", "dask")
_CACHE: dict = {}  # worker processes: (source, spec) -> layout, built once per process
_LOCK = threading.Lock()


def _layout_for(source, spec):
    key = (source, spec)
    with _LOCK:
        if key not in _CACHE:
            path, free_flyer = source
            robot = load_robot(path, geometry=False, free_flyer=free_flyer)
            _CACHE.clear()
            _CACHE[key] = build_layout(robot, spec)
        return _CACHE[key]


def _row_task(source, spec, targets, q_home, step, options):
    """One row, in a worker process (the layout is rebuilt there once)."""
    return limited_blas(solve_row)(_layout_for(source, spec), targets, q_home, step, options)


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
):
    """First natural frequency over the constant-orientation workspace.

    Args:
        layout: the elastic layout of a robot with a declared task (a PKM from ``urdf/``).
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

    Returns:
        The :class:`~pkm_pin.analysis.workspace.FrequencyMap`.
    """
    check_choice("executor", executor, EXECUTORS)
    check_step(step)
    if workers is not None:
        check_count("workers", workers)
    options = options or MapOptions()
    robot = layout.robot
    if scheduler is not None and executor != "dask":
        raise OptionError(f"scheduler={scheduler!r} goes with executor='dask', not {executor!r}")
    q_home = _home(robot, q0)
    bounds = bounds or estimate_bounds(robot, step, q_home=q_home, tol=options.ik_tol)
    axes, fixed, targets = make_grid(robot, step, bounds, fixed)
    shape = tuple(len(a) for a in axes.values())
    rows = rows_of(targets, shape)
    source = (str(robot.urdf_path), bool(robot.free_flyer))
    if executor != "serial":
        _check_rebuildable(layout, source)
    args = [(source, layout.spec, targets[r], q_home, step, options) for r in rows]
    bar = _progress(len(rows), progress, f"f1 map {robot.name}")
    results = [None] * len(rows)
    if executor == "serial":  # this layout itself, no cache
        run = limited_blas(solve_row)
        for i, a in enumerate(args):
            results[i] = run(layout, *a[2:])
            bar and bar.update()
    elif executor == "processes":
        import multiprocessing as mp

        with ProcessPoolExecutor(
            workers or os.cpu_count(), mp_context=mp.get_context("spawn")
        ) as ex:
            futs = {ex.submit(_row_task, *a): i for i, a in enumerate(args)}
            for f in as_completed(futs):
                results[futs[f]] = f.result()
                bar and bar.update()
    else:
        results = _dask_rows(args, workers, scheduler, bar)
    if bar:
        bar.close()
    return assemble_map(robot, axes, fixed, targets, rows, results, step, options)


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


def _dask_rows(args, workers, scheduler, bar):
    distributed = require("dask.distributed", "sweep", "executor='dask'")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    das_completed = distributed.as_completed
    cluster = None
    if scheduler in (None, "local"):
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count(),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = _connect(Client, scheduler)
    try:
        futs = [client.submit(_row_task, *a, pure=False) for a in args]
        index = {f.key: i for i, f in enumerate(futs)}
        results = [None] * len(args)
        for f in das_completed(futs):
            results[index[f.key]] = f.result()
            bar and bar.update()
        return results
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
