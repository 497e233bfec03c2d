"""Faults during a frequency map: a worker process that dies, SIGINT / SIGTERM of a long map.

A row is a deterministic unit of work, so whatever is recomputed (a row lost with a dead worker)
must give bitwise the serial map, and whatever was finished before a stop must be kept.
"""

import functools
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from children import default_sigint
from conftest import FIVE_BAR_BOUNDS

import pkm_pin as pp
from pkm_pin.errors import SweepError
from pkm_pin.sweep.run import POOL_RETRIES, frequency_map
from pkm_pin.sweep.workspace import solve_row

BOUNDS = FIVE_BAR_BOUNDS
ROW_X = -0.175 + 0.05 * np.arange(8)  # x of each row's cells
ARRAYS = ("reachable", "frequencies", "platform_mode", "loop_residual", "task_residual")


@pytest.fixture(scope="module")
def layout(five_bar_layout):
    return five_bar_layout


@pytest.fixture(scope="module")
def serial(five_bar_serial_map):
    return five_bar_serial_map


#: a row is recognised by its x: the grid's x values are 0.05 m apart and computed to ~1e-17 m,
#: so any threshold between those picks exactly one row
ROW_MATCH = 1e-9


def die_once(marker, row_x, layout, targets, q_home, step, options):
    """Test support (a ``row_task``): kill this worker process (``os._exit``, as a segfault
    would) the first time the row at ``x = row_x`` is solved; ``marker`` is the file that
    records that first time (created exclusively, so one worker only dies)."""
    if abs(targets[0, 0] - row_x) < ROW_MATCH:
        try:
            open(marker, "x").close()
        except FileExistsError:
            pass
        else:
            os._exit(1)
    return solve_row(layout, targets, q_home, step, options)


def die_always(row_x, layout, targets, q_home, step, options):
    """Test support (a ``row_task``): the row at ``x = row_x`` kills its worker every time."""
    if abs(targets[0, 0] - row_x) < ROW_MATCH:
        os._exit(1)
    return solve_row(layout, targets, q_home, step, options)


def interrupt_at(row_x, layout, targets, q_home, step, options):
    """Test support (a ``row_task``): the row at ``x = row_x`` is stopped by a Ctrl-C."""
    if abs(targets[0, 0] - row_x) < ROW_MATCH:
        raise KeyboardInterrupt
    return solve_row(layout, targets, q_home, step, options)


def same_cells(fmap, ref, cells):
    """The map's arrays on ``cells`` are bitwise those of ``ref``."""
    return all(
        np.array_equal(getattr(fmap, k)[cells], getattr(ref, k)[cells], equal_nan=True)
        for k in ARRAYS
    )


def not_computed(fmap, cells):
    return not fmap.reachable[cells].any() and np.all(np.isnan(fmap.frequencies[cells]))


def test_a_dead_worker_is_replaced_and_the_map_is_bitwise_the_serial_one(layout, serial, tmp_path):
    marker = tmp_path / "died"
    task = functools.partial(die_once, str(marker), ROW_X[3])
    with pytest.warns(RuntimeWarning, match=r"worker process died.* recomputing \d+ of 8 rows"):
        fmap = frequency_map(
            layout,
            step=0.05,
            bounds=BOUNDS,
            progress=False,
            executor="processes",
            workers=2,
            row_task=task,
        )
    assert marker.exists()  # a worker did die
    assert not fmap.partial and fmap.computed.all() and fmap.interrupted is None
    assert same_cells(fmap, serial, slice(None))
    assert np.array_equal(fmap.singular, serial.singular)


def test_a_row_that_always_kills_its_worker_is_a_clear_error_keeping_the_rest(layout, serial):
    task = functools.partial(die_always, ROW_X[5])
    with pytest.warns(RuntimeWarning, match="worker process died"):
        with pytest.raises(SweepError, match=r"1 of 8 rows of the map lost.*2 fresh pools") as info:
            frequency_map(
                layout,
                step=0.05,
                bounds=BOUNDS,
                progress=False,
                executor="processes",
                workers=2,
                row_task=task,
            )
    err = info.value
    assert isinstance(err, pp.PkmPinError) and POOL_RETRIES == 2
    # the last retry solves one row at a time: only the row that kills its worker is lost,
    # named by its index and coordinates
    assert err.rows == [5] and "Rows lost: 5 (x=0.075)" in str(err)
    part = err.partial_map
    lost = np.zeros(part.computed.size, bool)
    for r in err.rows:
        lost[r * 7 : (r + 1) * 7] = True
    assert part.partial and np.array_equal(part.computed, ~lost)
    assert same_cells(part, serial, ~lost) and not_computed(part, lost)


def count_then_interrupt(k):
    """A serial ``row_task`` that solves ``k`` rows, then is stopped by a Ctrl-C."""
    done = []

    def task(layout, targets, q_home, step, options):
        if len(done) == k:
            raise KeyboardInterrupt
        done.append(1)
        return solve_row(layout, targets, q_home, step, options)

    return task


def test_an_interrupted_serial_map_keeps_exactly_the_rows_done(layout, serial):
    with pytest.warns(RuntimeWarning, match=r"interrupted \(SIGINT\).* 3 of 8 rows"):
        part = frequency_map(
            layout, step=0.05, bounds=BOUNDS, progress=False, row_task=count_then_interrupt(3)
        )
    done = np.arange(56) < 3 * 7
    assert part.partial and part.interrupted == "SIGINT"
    assert np.array_equal(part.computed, done)
    assert same_cells(part, serial, done) and not_computed(part, ~done)
    d = part.to_dict()
    assert d["partial"] is True and d["n_computed"] == 21 and d["interrupted"] == "SIGINT"
    assert d["computed"] == done.tolist()
    assert serial.to_dict()["partial"] is False and serial.to_dict()["n_computed"] == 56


def test_an_interrupted_process_map_keeps_what_its_workers_finished(layout, serial):
    task = functools.partial(interrupt_at, ROW_X[6])
    with pytest.warns(RuntimeWarning, match="interrupted"):
        part = frequency_map(
            layout,
            step=0.05,
            bounds=BOUNDS,
            progress=False,
            executor="processes",
            workers=2,
            row_task=task,
        )
    row6 = np.arange(56) // 7 == 6
    assert part.partial and not part.computed[row6].any() and part.computed.any()
    assert same_cells(part, serial, part.computed) and not_computed(part, ~part.computed)


def stop_cli_map(tmp_path, sig, *argv):
    """Run ``pkm-pin map five_bar --step 0.01`` (61 rows), send ``sig`` once a row is done."""
    pytest.importorskip("tqdm")  # the progress bar tells when the map runs
    npz = tmp_path / "out.npz"
    err, out = tmp_path / "err.txt", tmp_path / "out.txt"
    cmd = [sys.executable, "-m", "pkm_pin", "map", "five_bar", "--step", "0.01", "--npz"]
    with open(out, "w") as fo, open(err, "w") as fe:
        p = subprocess.Popen(
            [*cmd, str(npz), *argv],
            stdout=fo,
            stderr=fe,
            preexec_fn=default_sigint,
        )
        try:
            deadline = time.monotonic() + 120
            while not re.search(r"\b[1-9]\d*/61\b", err.read_text()):
                assert p.poll() is None and time.monotonic() < deadline, err.read_text()
                time.sleep(0.05)
            p.send_signal(sig)
            code = p.wait(timeout=120)
        finally:
            if p.poll() is None:
                p.kill()
    return code, npz, out.read_text(), err.read_text()


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigint_of_the_cli_map_writes_the_partial_map(tmp_path):
    code, npz, out, err = stop_cli_map(tmp_path, signal.SIGINT, "--json")
    assert code == 130, err
    assert "partial" in err and "SIGINT" in err
    d = json.loads(out)
    assert d["partial"] is True and 0 < d["n_computed"] < d["n_cells"] == 61 * 97
    z = np.load(npz)
    assert bool(z["partial"]) and str(z["interrupted"]) == "SIGINT"
    assert int(z["computed"].sum()) == d["n_computed"]
    assert not z["reachable"][~z["computed"]].any()


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigterm_of_the_cli_process_map_writes_the_partial_map(tmp_path):
    code, npz, out, err = stop_cli_map(
        tmp_path, signal.SIGTERM, "--executor", "processes", "--workers", "2"
    )
    assert code == 143, err
    assert "partial" in err and "SIGTERM" in err
    assert re.search(r"partial map: \d+ of 5917 cells computed", out), out
    z = np.load(npz)
    assert bool(z["partial"]) and 0 < z["computed"].sum() < z["computed"].size


def test_something_else_at_the_scheduler_address_is_a_clear_error(layout):
    """A service that answers with garbage where a Dask scheduler was given (the frame length
    it sends made distributed try to allocate 3 EiB): an OptionError, no traceback."""
    pytest.importorskip("distributed")
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    port = server.getsockname()[1]

    def answer():
        server.settimeout(20)
        try:
            while True:
                conn, _ = server.accept()
                conn.sendall(b"\xff" * 64)
                conn.close()
        except OSError:
            pass

    threading.Thread(target=answer, daemon=True).start()
    try:
        with pytest.raises(pp.OptionError, match="is not a Dask scheduler"):
            frequency_map(
                layout,
                step=0.1,
                bounds=FIVE_BAR_BOUNDS,
                executor="dask",
                scheduler=f"tcp://127.0.0.1:{port}",
                progress=False,
            )
    finally:
        server.close()
