"""Work and memory are bounded before they are allocated: a motion's time grid, a map's mode
count and the worker processes of a map are refused (or clipped) up front, with the estimate."""

import numpy as np
import pytest
from conftest import FIVE_BAR_BOUNDS

import pkm_pin as pp
from pkm_pin.kinematics.trajectory import from_samples


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def test_a_time_grid_that_would_not_fit_is_refused_with_its_estimate(ur5):
    with pytest.raises(pp.OptionError, match=r"motion of \d+ samples .* would need about .* GiB"):
        pp.quintic(ur5, ur5.q0, ur5.q0 + 0.1, 1e3, dt=1e-9)
    with pytest.raises(pp.OptionError, match="larger dt"):  # a CSV's span, resampled
        from_samples(ur5, [0.0, 1e4], np.tile(ur5.q0, (2, 1)), dt=1e-8)


def test_a_map_clips_its_mode_count_to_the_layouts_coordinates(five_bar_layout):
    fmap = pp.frequency_map(
        five_bar_layout,
        step=0.1,
        bounds={"x": (-0.05, 0.05), "y": (0.25, 0.35)},
        options=pp.MapOptions(count=10**9),
        progress=False,
    )
    assert fmap.frequencies.shape[1] == five_bar_layout.n_raw
    assert fmap.reachable.any()


def test_worker_processes_beyond_the_machine_are_refused(five_bar_layout):
    for executor in ("processes", "dask"):
        with pytest.raises(pp.OptionError, match=r"local worker processes would need about"):
            pp.frequency_map(
                five_bar_layout,
                step=0.05,
                bounds=FIVE_BAR_BOUNDS,
                executor=executor,
                workers=10**6,
                progress=False,
            )


def test_a_map_of_the_default_box_at_a_tiny_step_is_refused_with_its_estimate(capsys):
    """The default box of a serial arm (its reach sphere) at a tiny step: the cell count is
    exact (no int64 overflow: 2.5e6^3 cells for the UR5) and refused before any array of the
    grid is made. (A closed mechanism's default box is cut at ``estimate_bounds``' 200 cells
    a direction, with a warning.)"""
    from pkm_pin.cli import main

    assert main(["map", "ur5", "--frame", "tool0", "--step", "1e-6", "--no-progress"]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "cells" in last and "would need about" in last and "larger step" in last
