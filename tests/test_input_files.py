"""Files named by the user are read with a size bound, as regular files only: a spec, a CSV or
a robot file that is a device, a FIFO, a folder or too large is a clear refusal, never an
unbounded read; no refusal echoes the file's content."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.files import input_problem
from pkm_pin.kinematics.trajectory import load_csv

DATA = Path(__file__).parent / "data"


@pytest.fixture()
def fifo(tmp_path):
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)
    return path


def test_the_check(tmp_path, fifo):
    small = tmp_path / "a.txt"
    small.write_text("x")
    assert input_problem(small) is None
    assert "not a regular file" in input_problem(fifo)
    assert "not a regular file" in input_problem("/dev/zero")
    assert "not a regular file" in input_problem(tmp_path)
    assert "more than" in input_problem(small, limit=0)
    assert "does not open" in input_problem(tmp_path / "missing")


def test_a_spec_that_is_a_device_or_a_fifo_is_refused(fifo):
    for path in (fifo, Path("/dev/zero")):
        with pytest.raises(pp.SpecError, match="not a regular file"):
            pp.load_spec(path)


def test_a_csv_that_is_a_fifo_is_refused(tmp_path):
    path = tmp_path / "motion.csv"
    os.mkfifo(path)
    robot = pp.load_robot("ur5", geometry=False)
    with pytest.raises(pp.OptionError, match="not a regular file"):
        load_csv(robot, path, dt=0.01)


def test_a_robot_file_or_a_mesh_that_is_a_device_is_refused(tmp_path):
    with pytest.raises(pp.errors.RobotFileError, match="not a regular file"):
        pp.load_robot(Path("/dev/zero").with_name("zero"), geometry=False)
    urdf = tmp_path / "arm.urdf"
    text = (DATA / "cantilever.urdf").read_text(encoding="utf-8")
    mesh = '<visual><geometry><mesh filename="/dev/zero"/></geometry></visual>'
    urdf.write_text(text.replace("</inertial>", "</inertial>" + mesh, 1), encoding="utf-8")
    with pytest.raises(pp.errors.RobotFileError, match="not a regular file"):
        pp.load_robot(urdf)
    assert np.isfinite(pp.load_robot(urdf, geometry=False).model.nq)  # no meshes: no read
    shutil.rmtree(tmp_path, ignore_errors=True)
