"""A map's records are named: a row's result (RowResult), a map's job and shared row inputs
(MapJob, RowCommon); nothing is read by position or by a key written twice."""

import pickle
from dataclasses import fields

import numpy as np
from conftest import FIVE_BAR_BOUNDS

from pkm_pin.sweep.executors import MapJob, RowCommon
from pkm_pin.sweep.grid import make_grid, rows_of
from pkm_pin.sweep.row_result import RowResult
from pkm_pin.sweep.row_starts import map_row_starts
from pkm_pin.sweep.workspace import MapOptions, solve_row


def test_a_row_gives_a_row_result_the_map_reads_by_name(five_bar_layout, five_bar_serial_map):
    robot = five_bar_layout.robot
    axes, _, targets = make_grid(robot, 0.05, FIVE_BAR_BOUNDS)
    rows = rows_of(targets, tuple(len(a) for a in axes.values()))
    options = MapOptions()
    starts = map_row_starts(robot, axes, targets, rows, robot.q0, 0.05, options.ik_tol, robot.task)
    start = robot.q0 if starts[3] is None else starts[3]  # where the map starts this row
    res = solve_row(five_bar_layout, targets[rows[3]], start, 0.05, options)
    assert isinstance(res, RowResult)
    assert [f.name for f in fields(res)] == [
        "reachable",
        "frequencies",
        "platform_mode",
        "loop_residual",
        "task_residual",
    ]
    fmap = five_bar_serial_map  # the same row, solved by the serial map: the same bits
    for name in ("reachable", "frequencies", "platform_mode", "loop_residual", "task_residual"):
        np.testing.assert_array_equal(getattr(res, name), getattr(fmap, name)[rows[3]])
    empty = RowResult.empty(4, 3)
    assert not empty.reachable.any() and np.isnan(empty.frequencies).all()
    assert empty.frequencies.shape == (4, 3) and empty.platform_mode.shape == (4, 6)


def test_the_job_and_the_common_inputs_pickle_by_name():
    job = MapJob(("robot.urdf", False), "spec", len)
    common = RowCommon(np.zeros(2), 0.05, MapOptions())
    job2, common2 = pickle.loads(pickle.dumps((job, common)))
    assert job2.source == ("robot.urdf", False) and job2.row_task is len
    assert common2.step == 0.05 and common2.options == MapOptions()
