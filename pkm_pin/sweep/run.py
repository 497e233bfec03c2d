"""Running a frequency map: serially, on local processes, or on a Dask cluster.

Rows of the grid (see :mod:`pkm_pin.sweep.workspace`) are independent units of work. Process
and Dask workers get them in chunks of rows, rebuild the robot and layout once per worker process
from the robot's URDF path and the spec, and run one BLAS thread each
(:mod:`pkm_pin.sweep.executors`), so only small arguments travel. Results are bitwise those
of the serial sweep.

Faults: rows lost with a worker process that died are solved again in fresh pools (bounded),
else a :class:`SweepError` carries the rows done; SIGINT / SIGTERM returns a partial map.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import replace

import numpy as np

from pkm_pin._blas import limited_blas
from pkm_pin.errors import OptionError, SweepError
from pkm_pin.interrupts import signal_name, sigterm_raises
from pkm_pin.kinematics.task import task_of
from pkm_pin.options import check_choice, check_configuration, check_count
from pkm_pin.progress import progress_bar
from pkm_pin.resources import check_memory
from pkm_pin.robot.loading import load_robot
from pkm_pin.sweep.dask_cluster import CONNECT_TIMEOUT, LOCAL_PRELOAD, dask_rows, is_local
from pkm_pin.sweep.executors import (
    POOL_RETRIES,
    MapJob,
    RowCommon,
    RowRunner,
    mp_context,
    process_rows,
)
from pkm_pin.sweep.reach import reach_bounds
from pkm_pin.sweep.row_starts import map_row_starts
from pkm_pin.sweep.workspace import (
    MapOptions,
    assemble_map,
    check_step,
    estimate_bounds,
    home_target,
    make_grid,
    rows_of,
    solve_row,
)

__all__ = ["CONNECT_TIMEOUT", "EXECUTORS", "POOL_RETRIES", "frequency_map"]

EXECUTORS = ("serial", "processes", "dask")
#: memory of one local worker process (bytes): the pipeline's imports and a layout (~64-100 MiB
#: measured, Dask's workers included), rounded up
WORKER_BYTES = 128 * 2**20


def _check_rebuildable(layout, source) -> None:
    """Workers rebuild the robot from its URDF: refuse what a rebuild would not reproduce."""
    robot = layout.robot
    path, free_flyer = source
    if robot.urdf_path is None:
        raise OptionError(
            f"robot {robot.name!r} was given as pinocchio objects: process and Dask sweeps "
            "rebuild the robot from its URDF file, which it has none of; use executor='serial'"
        )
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
    return progress_bar(total, desc, "row", enabled=enabled)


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
        options: numerical choices (:class:`~pkm_pin.sweep.workspace.MapOptions`).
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
            options) -> dict`` (default :func:`~pkm_pin.sweep.workspace.solve_row`), a hook
            for instrumentation and fault tests; process and Dask maps pickle it: a
            module-level function (or a ``functools.partial`` of one).

    Returns:
        The :class:`~pkm_pin.sweep.workspace.FrequencyMap` (partial if interrupted).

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
    source = (str(robot.urdf_path), bool(robot.free_flyer))
    if executor != "serial":
        _check_rebuildable(layout, source)
    workers = workers or os.cpu_count() or 1
    if executor == "processes" or (executor == "dask" and is_local(scheduler)):
        check_memory(
            f"{workers} local worker processes",
            WORKER_BYTES * workers,
            f"give fewer workers (each holds the pipeline and a layout, ~{WORKER_BYTES >> 20} MiB)",
        )
    if options.count > layout.n_raw:  # no model of the layout has more modes (as modes clips)
        options = replace(options, count=layout.n_raw)
    if executor == "processes" or (executor == "dask" and is_local(scheduler)):
        # a fork server starts importing the pipeline (and Dask's) while the map is planned
        mp_context(extra=LOCAL_PRELOAD if executor == "dask" else ())
    if not bounds:  # a serial chain: the box of its reach; a closed mechanism: as the IKP goes
        home = home_target(robot, q_home, task)
        bounds = reach_bounds(robot, step, task, home) or estimate_bounds(
            robot, step, q_home=q_home, tol=options.ik_tol, task=task
        )
    # per cell: its results, the assembled map's copies of them, a row start's q
    cell_bytes = 8.0 * (3 * (options.count + 9) + robot.model.nq)
    axes, fixed, targets = make_grid(robot, step, bounds, fixed, task, cell_bytes)
    rows = rows_of(targets, tuple(len(a) for a in axes.values()))
    bar = _progress(len(rows), progress, f"f1 map {robot.name}")
    results = [None] * len(rows)
    runner = RowRunner(
        MapJob(source, layout.spec, row_task),
        RowCommon(q_home, step, options),
        [targets[r] for r in rows],
        results,
        bar,
        prepare=lambda: map_row_starts(
            robot, axes, targets, rows, q_home, step, options.ik_tol, task
        ),  # the row starts, made in this process inside _run (under its signal handling)
    )
    stopped, lost = _run(executor, layout, runner, workers, scheduler)
    if bar:
        bar.close()
    fmap = assemble_map(robot, axes, fixed, targets, rows, results, step, options, stopped)
    if stopped:
        done = sum(r is not None for r in results)
        msg = f"the map was interrupted ({stopped}) after {done} of {len(rows)} rows"
        warnings.warn(f"{msg}: returning the partial map", RuntimeWarning, stacklevel=2)
    elif lost:
        raise SweepError(_lost_message(executor, lost, runner.targets, fmap.dofs, axes), lost, fmap)
    return fmap


def _run(executor, layout, runner, workers, scheduler):
    """Solve the rows into ``runner.results`` (None: not done); stop cleanly on SIGINT /
    SIGTERM. Returns (``"SIGINT"`` / ``"SIGTERM"`` if a signal stopped the map, else None;
    rows lost)."""
    with sigterm_raises():
        try:
            if executor == "serial":  # this layout itself, no cache; one BLAS limit
                limited_blas(_serial_rows)(layout, runner)
                return None, []
            if executor == "processes":
                return None, process_rows(runner, workers)
            return None, dask_rows(runner, workers, scheduler)
        except KeyboardInterrupt as exc:
            return signal_name(exc), []


def _serial_rows(layout, runner) -> None:
    row_task = runner.job.row_task
    q_home, step, options = runner.common
    for i, (t, q) in enumerate(zip(runner.targets, runner.starts)):
        runner.store([i], [row_task(layout, t, q_home if q is None else q, step, options)])


def _lost_message(executor, lost, row_targets, dofs, axes) -> str:
    """What :class:`SweepError` says: how many rows, which (by their fixed coordinates)."""
    swept = [dofs.index(d) for d in list(axes)[:-1]]  # a row: all swept coordinates but the last
    names = [" ".join(f"{dofs[k]}={row_targets[i][0, k]:.6g}" for k in swept) for i in lost[:10]]
    shown = ", ".join(f"{i} ({n or 'the only row'})" for i, n in zip(lost, names))
    shown += " ..." if len(lost) > 10 else ""
    cause = (
        f"their worker process died again after {POOL_RETRIES} fresh pools (the last one "
        "solving one row at a time)"
        if executor == "processes"
        else "their Dask workers died (KilledWorker, after Dask's own retries)"
    )
    return (
        f"{len(lost)} of {len(row_targets)} rows of the map lost: {cause}. Rows lost: {shown}. "
        "The rows computed are kept (SweepError.partial_map); run the rows lost with "
        "executor='serial' in a separate process to see what ends their worker"
    )


def _home(robot, q0) -> np.ndarray:
    """The sweep's start configuration, checked (closed loops, right size)."""
    return check_configuration("q0", robot.q0 if q0 is None else q0, robot.model, robot.name)
