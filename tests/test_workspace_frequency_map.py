"""First-frequency maps over the workspace: grid, IKP at every cell, Omega_1, executors."""

import numpy as np
import pytest
from conftest import FIVE_BAR_BOUNDS
from tolerances import EPS, ik_floor, w2_roundoff

import pkm_pin as pp
from pkm_pin.kinematics.residuals import closure_residual, task_residual
from pkm_pin.sweep.run import frequency_map
from pkm_pin.sweep.workspace import make_grid

BOUNDS = FIVE_BAR_BOUNDS


@pytest.fixture(scope="module")
def layout(five_bar_layout):
    return five_bar_layout


@pytest.fixture(scope="module")
def serial(five_bar_serial_map):
    return five_bar_serial_map


def test_grid_cells_are_cube_centres(layout):
    axes, fixed, targets = make_grid(layout.robot, 0.05, BOUNDS)
    # lo + step (i + 1/2) against its own sum: a few roundings of numbers <= 0.45 m
    tol = 4 * EPS * 0.45
    np.testing.assert_allclose(axes["x"], -0.175 + 0.05 * np.arange(8), rtol=0, atol=tol)
    np.testing.assert_allclose(axes["y"], 0.125 + 0.05 * np.arange(7), rtol=0, atol=tol)
    assert targets.shape == (56, 2) and fixed == {}


def test_every_reachable_cell_is_closed_and_on_target(layout, serial):
    assert 0 < serial.reachable.sum() < serial.reachable.size  # some cells are out of reach
    # the IKP of each cell ends at round-off (its stopping test is 1e-12, then a polishing
    # step): ik_floor, 9e-15 at the home pose's scale (measured <= 1e-15 over the cells)
    floor = ik_floor(layout.robot, layout.robot.q0)
    assert np.all(serial.loop_residual[serial.reachable] <= floor)
    assert np.all(serial.task_residual[serial.reachable] <= floor)
    assert np.all(np.isnan(serial.f1[~serial.reachable]))
    assert np.all(serial.f1[serial.reachable] > 0)


def test_cell_frequencies_equal_a_direct_computation(layout, serial):
    """Recompute one reachable cell from scratch: IKP, model, modes."""
    i = int(np.flatnonzero(serial.reachable)[len(np.flatnonzero(serial.reachable)) // 2])
    ik = pp.solve_ik(layout.robot, serial.targets[i])
    floor = ik_floor(layout.robot, ik.q)
    assert np.abs(closure_residual(layout.robot, ik.q)).max() <= floor
    assert np.abs(task_residual(layout.robot, ik.q, serial.targets[i])).max() <= floor
    md = pp.compute_modes(pp.build_model(layout, ik.q), 3)
    # the sweep's IKP starts from a neighbour, this one from home: the same q to round-off
    # (|J^-1| x the floors, ~1e-15 rad, which moves f by ~1e-15: |d ln f / dx| ~ 3 per m),
    # so the same frequencies to both eigensolves' round-off, half w2_roundoff each (~1e-10)
    b = 0.5 * w2_roundoff(md)
    f = md.frequencies_hz
    assert np.all(np.abs(serial.frequencies[i] - f) <= 2 * b * f), (serial.frequencies[i] - f) / f


def test_omega1_is_the_mean_over_reachable_cells(serial):
    """seed eq. 51 with equal cubes W_i."""
    f = serial.f1[serial.reachable]
    # np.mean against the weighted sum: the round-off of two sums of n positive terms
    ref = np.sum(f * 0.05**2) / (f.size * 0.05**2)
    assert serial.omega1 == pytest.approx(ref, rel=2 * (f.size + 2) * EPS, abs=0)


def test_process_and_dask_sweeps_equal_the_serial_sweep(layout, serial):
    procs = frequency_map(
        layout, step=0.05, bounds=BOUNDS, progress=False, executor="processes", workers=2
    )
    assert np.array_equal(procs.frequencies, serial.frequencies, equal_nan=True)
    assert np.array_equal(procs.reachable, serial.reachable)
    pytest.importorskip("dask.distributed")
    dask = frequency_map(
        layout, step=0.05, bounds=BOUNDS, progress=False, executor="dask", workers=2
    )
    assert np.array_equal(dask.frequencies, serial.frequencies, equal_nan=True)


def test_outputs(serial, tmp_path):
    d = serial.to_dict()
    assert d["n_reachable"] == int(serial.reachable.sum()) and d["omega1_hz"] == serial.omega1
    serial.save_npz(tmp_path / "m.npz")
    z = np.load(tmp_path / "m.npz")
    assert np.array_equal(z["frequencies"], serial.frequencies, equal_nan=True)
    pytest.importorskip("matplotlib")
    from pkm_pin.output.map_plots import plot_frequency_map

    fig = plot_frequency_map(serial, tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 10_000
    # a legend names the grey and the red-cross cells; the scale is the regular cells' f1
    texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert any("unreachable" in t for t in texts) and any("near-singular" in t for t in texts)
    regular = serial.reachable & ~serial.singular
    image = fig.axes[0].get_images()[0]
    assert image.get_clim() == (serial.f1[regular].min(), serial.f1[regular].max())


def test_bad_step(layout):
    with pytest.raises(pp.OptionError):
        frequency_map(layout, step=0.0, bounds=BOUNDS, progress=False)
    with pytest.raises(pp.OptionError):
        frequency_map(layout, step=0.05, bounds={"z": (0, 1)}, progress=False)
