"""A frequency map on a real ``dask.distributed`` cluster: a scheduler and two workers started as
separate processes on 127.0.0.1 (the ``dask scheduler`` / ``dask worker`` command lines), used
through the API (``scheduler="tcp://127.0.0.1:PORT"``) and the CLI (``--scheduler``). A row is
a deterministic unit of work, so the cluster's map must be bitwise the serial one: frequencies,
platform modes, residuals, reachable (IKP failures) and near-singular flags. Also: rows sent in
chunks of several rows give the same map, and worker processes start with one BLAS thread."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.sweep.dask_cluster import dask_rows
from pkm_pin.sweep.executors import MapJob, RowCommon, RowRunner, chunk_rows, process_rows
from pkm_pin.sweep.run import frequency_map
from pkm_pin.sweep.workspace import MapOptions

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'pkm_pin[sweep]')"
)

ROOT = Path(pp.__file__).resolve().parents[1]
# 8 rows of 7 cells (step 0.05), with unreachable cells at the far corners
BOUNDS = {"x": (-0.3, 0.3), "y": (0.05, 0.4)}
ARRAYS = ("reachable", "frequencies", "platform_mode", "singular", "loop_residual", "task_residual")
START_TIMEOUT = 30.0  # s, for the scheduler file and the two workers


def _start(args, log):
    """A process of its own session (its whole group is ended by :func:`_stop`)."""
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    env.pop("TQDM_DISABLE", None)
    out = open(log, "w")
    return subprocess.Popen(
        [sys.executable, "-m", *args],
        stdout=out,
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
    ), out


def _stop(proc, out):
    """End the process group that :func:`_start` made (SIGTERM, then SIGKILL)."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # a nanny's worker left behind
    except ProcessLookupError:
        pass
    proc.wait(timeout=10)
    out.close()


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """Address of a scheduler with two one-thread workers, each a separate process."""
    tmp = tmp_path_factory.mktemp("dask_cluster")
    sched_file = tmp / "scheduler.json"
    started = []
    try:
        started.append(
            _start(
                [
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",  # a free port, written to the scheduler file
                    "--no-dashboard",
                    "--scheduler-file",
                    str(sched_file),
                ],
                tmp / "scheduler.log",
            )
        )
        deadline = time.monotonic() + START_TIMEOUT
        while not sched_file.exists() or not sched_file.read_text().strip():
            assert started[0][0].poll() is None, (tmp / "scheduler.log").read_text()
            assert time.monotonic() < deadline, "no scheduler file"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            worker = [
                "distributed.cli.dask_worker",
                address,
                "--nthreads",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--name",
                f"w{k}",
            ]
            started.append(_start(worker, tmp / f"worker{k}.log"))
        with distributed.Client(address, timeout=START_TIMEOUT) as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT)
            pids = client.run(os.getpid)
        assert len(pids) == 2 and os.getpid() not in pids.values()
        yield address
    finally:
        for proc, out in reversed(started):
            _stop(proc, out)


@pytest.fixture(scope="module")
def layout(five_bar_layout):
    return five_bar_layout


@pytest.fixture(scope="module")
def serial(layout):
    return frequency_map(layout, step=0.05, bounds=BOUNDS, progress=False)


def test_the_serial_reference_has_reachable_and_unreachable_cells(serial):
    assert serial.shape == (12, 7)
    assert 0 < serial.reachable.sum() < serial.reachable.size  # IKP failures to compare


def test_a_map_on_a_remote_cluster_is_bitwise_the_serial_map(layout, serial, scheduler):
    fmap = frequency_map(
        layout, step=0.05, bounds=BOUNDS, progress=False, executor="dask", scheduler=scheduler
    )
    assert not fmap.partial and fmap.interrupted is None
    for key in ARRAYS:
        assert np.array_equal(getattr(fmap, key), getattr(serial, key), equal_nan=True), key
    assert np.array_equal(fmap.targets, serial.targets)


def test_the_cli_map_on_a_remote_cluster_is_bitwise_the_serial_map(serial, scheduler, tmp_path):
    npz = tmp_path / "map.npz"
    cmd = [sys.executable, "-m", "pkm_pin", "map", "five_bar", "--step", "0.05"]
    cmd += ["--bounds", "-0.3 0.3 0.05 0.4", "--executor", "dask", "--scheduler", scheduler]
    cmd += ["--npz", str(npz), "--json", "--no-progress"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["n_reachable"] == int(serial.reachable.sum())
    with np.load(npz) as z:
        assert not bool(z["partial"])
        for key in ARRAYS:
            assert np.array_equal(z[key], getattr(serial, key), equal_nan=True), key


# 16 rows of 6 cells (step 0.025): one worker gets chunks of 2 rows, then single rows
CHUNKED = {"x": (-0.2, 0.2), "y": (0.1, 0.25)}


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_rows_sent_in_chunks_give_bitwise_the_serial_map(layout, executor):
    ref = frequency_map(layout, step=0.025, bounds=CHUNKED, progress=False)
    n_rows, row_cells = ref.shape
    assert (n_rows, row_cells) == (16, 6)
    chunks = chunk_rows(row_cells, n_rows, 1)
    assert max(len(c) for c in chunks) > 1 and sum(chunks, []) == list(range(n_rows))
    fmap = frequency_map(
        layout, step=0.025, bounds=CHUNKED, progress=False, executor=executor, workers=1
    )
    for key in ARRAYS:
        assert np.array_equal(getattr(fmap, key), getattr(ref, key), equal_nan=True), key


def environment_row(layout, targets, q_home, step, options):
    """Test support (a ``row_task``): what the worker process runs with."""
    keys = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_")
    return {"pid": os.getpid(), "env": {k: os.environ.get(k) for k in keys}}


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_worker_processes_start_with_one_blas_thread(layout, executor, monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")  # the parent's own setting, kept
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    source = (str(layout.robot.urdf_path), False)
    targets = [np.zeros((1, 2)), np.zeros((1, 2))]
    results = [None, None]
    common = RowCommon(layout.robot.q0, 0.05, MapOptions())
    job = MapJob(source, layout.spec, environment_row)
    runner = RowRunner(job, common, targets, results, None)
    lost = process_rows(runner, 2) if executor == "processes" else dask_rows(runner, 1, None)
    assert lost == [] and all(r["pid"] != os.getpid() for r in results)
    for r in results:  # read by the BLAS library when it loads: set before the worker starts
        assert r["env"] == {
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MALLOC_TRIM_THRESHOLD_": None,  # it would turn off glibc's adaptive mmap threshold
        }
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3" and "OMP_NUM_THREADS" not in os.environ


def test_dask_sizes_a_chunk_by_its_arrays_without_walking_them():
    """A chunk's rows go back as one ChunkRows, which Dask sizes through __sizeof__."""
    from dask.sizeof import sizeof

    from pkm_pin.sweep.dask_cluster import ChunkRows

    rows = [{"reachable": np.ones(7, bool), "frequencies": np.zeros((7, 3))} for _ in range(4)]
    chunk, nbytes = ChunkRows(rows), 4 * (7 + 7 * 3 * 8)
    assert sizeof(chunk) == sys.getsizeof(chunk)  # the object's own size, not a walk
    assert 0 < sizeof(chunk) - nbytes < 200
    # a row function of the caller's may return other values: sized by sys.getsizeof
    assert sizeof(ChunkRows([{"note": "x" * 100, "n": 3}])) > 100


def fragile_row(layout, targets, q_home, step, options):
    """Test support (a ``row_task``): ends its worker process on a target at x = 1, raises on
    one at x = 2, else returns the target's x."""
    x = float(targets[0, 0])
    if x == 1.0:
        os._exit(3)
    if x == 2.0:
        raise ValueError("a row function's own error")
    return {"x": np.array([x])}


def _fragile_runner(layout, xs):
    targets = [np.array([[x, 0.0]]) for x in xs]
    source = (str(layout.robot.urdf_path), False)
    common = RowCommon(layout.robot.q0, 0.05, MapOptions())
    job = MapJob(source, layout.spec, fragile_row)
    return RowRunner(job, common, targets, [None] * len(xs), None)


def test_dask_reports_the_rows_whose_worker_died_and_keeps_the_others(layout):
    """A row that kills its worker at every try comes back as lost (Dask's KilledWorker), the
    other rows are solved; a row function's own exception reaches the caller."""
    import faulthandler

    import dask

    faulthandler.dump_traceback_later(300, exit=True)  # a hung cluster fails, with its stacks
    try:
        runner = _fragile_runner(layout, [0.0, 1.0, 3.0])
        # one task at a time on the one worker: only the killing row is running when it dies
        cfg = {
            "distributed.scheduler.allowed-failures": 1,
            "distributed.scheduler.worker-saturation": 1.0,
        }
        with dask.config.set(cfg):
            lost = dask_rows(runner, 1, None)
        assert lost == [1]
        assert runner.results[1] is None
        assert [float(runner.results[i]["x"][0]) for i in (0, 2)] == [0.0, 3.0]
        with pytest.raises(ValueError, match="own error"):
            dask_rows(_fragile_runner(layout, [0.0, 2.0]), 1, None)
    finally:
        faulthandler.cancel_dump_traceback_later()
