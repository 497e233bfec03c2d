"""Determinism and input checks of modes, IK and workspace sweeps (review regressions)."""

import json
import threading

import numpy as np
import pytest
from tolerances import w2_roundoff

import pkm_pin as pp
from pkm_pin import _blas as blas
from pkm_pin._blas import BLAS_THREADS, _blas_libs, limited_blas
from pkm_pin.cli import main
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.sweep.workspace import MapOptions, make_grid


@pytest.fixture(scope="module")
def five_bar():
    robot = pp.load_robot("five_bar", geometry=False)
    return pp.build_layout(robot, resolve_spec(robot))


def test_sparse_solver_is_deterministic():
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    m = pp.build_model(pp.build_layout(robot, resolve_spec(robot)))
    a, b = (pp.compute_modes(m, 6) for _ in range(2))
    assert a.solver == "sparse" and np.array_equal(a.frequencies_hz, b.frequencies_hz)


def test_unreachable_map_gives_valid_json(capsys):
    code = main(["map", "five_bar", "--bounds", "3 3.2 3 3.2", "--json", "--no-progress"])
    out = capsys.readouterr().out

    def no_nan(c):
        raise ValueError(c)

    d = json.loads(out, parse_constant=no_nan)
    assert code == 0 and d["n_reachable"] == 0 and d["omega1_hz"] is None


@pytest.mark.parametrize(
    "argv", [["--count", "0"], ["--step", "inf"], ["--workers", "-1"], ["--bounds", "nan 0 0 1"]]
)
def test_map_cli_rejects_bad_numbers(capsys, argv):
    assert main(["map", "five_bar", "--no-progress", *argv]) == 2


def test_map_options_are_checked():
    for kw in ({"mass": "bogus"}, {"condensation": "nope"}, {"count": 0}, {"ik_tol": 0.0}):
        with pytest.raises(pp.OptionError):
            MapOptions(**kw)


def test_grid_inputs_are_checked(five_bar):
    robot = five_bar.robot
    with pytest.raises(pp.OptionError):
        make_grid(robot, 0.05, {"x": (0.1, -0.1)})  # reversed
    with pytest.raises(pp.OptionError):
        make_grid(robot, 0.05, {"x": (0.0, 0.01)})  # narrower than a cell
    with pytest.raises(pp.OptionError):
        make_grid(robot, 0.05, {"x": (-0.1, 0.1)}, fixed={"x": 0.0})  # swept and fixed
    with pytest.raises(pp.OptionError):
        make_grid(robot, 0.05, {"x": (-0.1, 0.1)}, fixed={"rz": 0.0})  # not a task dof
    s3 = pp.load_robot("schoenflies_3t1r", geometry=False)
    with pytest.raises(pp.OptionError):
        make_grid(s3, 0.05, {"rz": (-0.2, 0.2)})  # an angle is not swept as a position


def test_ik_inputs_are_checked(five_bar):
    robot = five_bar.robot
    with pytest.raises(pp.OptionError):
        pp.solve_ik(robot, [0.05, 0.25], q0=[0.0, 0.0])
    with pytest.raises(pp.OptionError):
        pp.solve_ik(robot, [np.nan, 0.25])
    with pytest.raises(pp.OptionError):
        pp.solve_ik(robot, [0.05, 0.25], q0=np.full(robot.model.nq, np.nan))


class _FakeBlas:
    """Stands for one BLAS library: its thread count and every change made to it."""

    def __init__(self, n):
        self.num_threads, self.log = n, []

    def set_num_threads(self, n):
        self.num_threads = n
        self.log.append(n)


def test_blas_limit_restored_after_overlapping_threads(monkeypatch):
    """The first call in limits, the last one out restores: the short call, ending while the
    long one runs, must not restore. Checked on stand-in libraries: the real OpenBLAS ignores
    openblas_set_num_threads from a worker thread once the main thread has set it (0.3.30/31),
    so the real thread counts cannot show an early restore from a worker thread."""
    libs = [_FakeBlas(3), _FakeBlas(3)]
    monkeypatch.setattr(blas, "_blas_libs", lambda: libs)
    gate = threading.Barrier(2)
    seen = []

    @limited_blas
    def work(wait):
        gate.wait()
        threading.Event().wait(wait)
        seen.append([lib.num_threads for lib in libs])

    ts = [threading.Thread(target=work, args=(w,)) for w in (0.05, 0.2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert seen == [[BLAS_THREADS] * 2] * 2  # both calls ran limited, the long one to its end
    assert [lib.log for lib in libs] == [[BLAS_THREADS, 3]] * 2  # limited once, restored once


def test_blas_limit_on_the_real_libraries():
    libs = _blas_libs()
    assert libs  # numpy's and scipy's OpenBLAS: otherwise nothing below is checked
    saved = [lib.num_threads for lib in libs]
    try:
        for lib in libs:
            lib.set_num_threads(3)  # differs from the limit: "restored" is not "never changed"

        @limited_blas
        def work():
            return [lib.num_threads for lib in libs]

        assert work() == [BLAS_THREADS] * len(libs)
        assert [lib.num_threads for lib in libs] == [3] * len(libs)
    finally:
        for lib, n in zip(libs, saved):
            lib.set_num_threads(n)


def test_process_sweep_refuses_a_robot_its_urdf_does_not_describe(five_bar):
    import dataclasses

    from pkm_pin.kinematics.task import Task

    robot = dataclasses.replace(five_bar.robot, task=Task("left_distal", ("x", "y")))
    lay = pp.build_layout(robot, five_bar.spec)
    with pytest.raises(pp.OptionError):
        pp.frequency_map(
            lay,
            step=0.05,
            bounds={"x": (-0.1, 0.1), "y": (0.2, 0.3)},
            executor="processes",
            workers=1,
            progress=False,
        )


def test_a_sparse_path_map_with_row_starts_is_bitwise_the_same_on_processes():
    """The 3T1R (568 raw DOFs: the sparse pipeline) on a 3 x 3 x 4 grid around home: its rows
    start from seeds over the plane through home and are solved outward; the process pool (rows
    in chunks, layouts rebuilt in the workers) gives bitwise the serial map, and every cell
    equals a direct IKP from home by continuation + model + modes to round-off."""
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    layout = pp.build_layout(robot, resolve_spec(robot))
    assert layout.n_raw > pp.elastic.assembly.DENSE_ASSEMBLY
    bounds = {"x": (-0.075, 0.075), "y": (-0.075, 0.075), "z": (-0.6, -0.4)}
    kw = {"step": 0.05, "bounds": bounds, "progress": False}
    serial = pp.frequency_map(layout, **kw)
    pool = pp.frequency_map(layout, executor="processes", workers=2, **kw)
    assert serial.reachable.all() and serial.frequencies.shape == (36, 3)
    for name in ("frequencies", "reachable", "singular", "platform_mode", "loop_residual"):
        assert np.array_equal(getattr(serial, name), getattr(pool, name), equal_nan=True), name
    for i in (0, 17, 35):  # corners and a middle cell, solved independently
        q = pp.solve_ik(robot, serial.targets[i], q0=robot.q0).q
        md = pp.compute_modes(pp.build_model(layout, q), 3)
        # the same q to the IKP's round-off floor (~1e-14 rad, which moves f by ~1e-14), so
        # the same frequencies to both sparse solves' w2_roundoff halves (the stopping test
        # 1e-10 and the 3T1R's round-off, ~3e-8)
        f, tol = md.frequencies_hz, w2_roundoff(md)
        assert np.all(np.abs(serial.frequencies[i] - f) <= tol * f), (serial.frequencies[i] - f) / f


def test_pool_workers_run_one_blas_thread(five_bar, monkeypatch):
    """Pool workers (forks of the fork server where there is one) load their BLAS with one
    thread: it is the environment when the server, or a spawned worker, starts (whatever the
    parent's own setting)."""
    import os

    import threadpoolctl

    from pkm_pin.sweep import executors

    if len(os.sched_getaffinity(0)) < 2:  # OpenBLAS caps its threads at the CPUs it may use
        pytest.skip("needs two CPUs to see more than one BLAS thread")
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")

    robot = five_bar.robot
    job = executors.MapJob((str(robot.urdf_path), bool(robot.free_flyer)), five_bar.spec, None)
    ex = executors.start_pool(1, job)
    try:
        info = ex.submit(threadpoolctl.threadpool_info).result(timeout=120)
    finally:
        executors.stop_pool(ex)
    libs = [i for i in info if i["user_api"] == "blas"]
    assert libs and all(i["num_threads"] == BLAS_THREADS for i in libs)


def test_a_fork_server_started_by_other_code_is_not_used(monkeypatch):
    """Workers fork only from the fork server this package started (with one BLAS thread in
    its environment); another one (Python 3.14's default start method, a user's pool) has an
    unknown environment: workers are spawned instead."""
    from multiprocessing import forkserver

    from pkm_pin.sweep import workers

    if workers.START_METHOD != "forkserver":
        pytest.skip("no fork server on this platform")
    monkeypatch.setattr(forkserver._forkserver, "_forkserver_pid", -12345)  # someone else's
    assert workers.mp_context().get_start_method() == "spawn"
