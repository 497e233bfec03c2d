"""Pinocchio's own objects are robots too: a pin.Model, a pin.RobotWrapper and a (model,
collision, visual) triple give the results of loading the same URDF by path; anything else is a
TypeError saying what may be passed (it listed 67 robot names before)."""

import numpy as np
import pinocchio as pin
import pytest

import pkm_pin as pp
from pkm_pin.kinematics import Task
from pkm_pin.robot.registry import ERD_ROBOTS, package_dirs, robots_dir


@pytest.fixture(scope="module")
def ur5_parts():
    path = str(robots_dir() / ERD_ROBOTS["ur5"].urdf)
    model, collision, visual = pin.buildModelsFromUrdf(path, package_dirs=list(package_dirs()))
    return path, model, collision, visual


def test_a_model_gives_what_its_urdf_gives(ur5_parts):
    path, model, _, _ = ur5_parts
    by_path = pp.modes(pp.load_robot(path, geometry=False), q=np.full(6, 0.3), count=6)
    by_model = pp.modes(model, q=np.full(6, 0.3), count=6)
    # the same model, spec (the defaults: no collision geometry either way) and code: bit for bit
    np.testing.assert_array_equal(by_model.frequencies_hz, by_path.frequencies_hz)
    robot = pp.load_robot(model)
    assert robot.model is model and robot.urdf_path is None and not robot.loops
    np.testing.assert_array_equal(robot.q0, pin.neutral(model))


def test_a_wrapper_and_a_triple_carry_their_geometry(ur5_parts):
    path, model, collision, visual = ur5_parts
    wrapper = pin.RobotWrapper(model, collision, visual)
    by_path = pp.modes(path, q=np.full(6, 0.3), count=4)  # tubes sized from collision meshes
    for given in (wrapper, (model, collision, visual)):
        robot = pp.load_robot(given)
        assert robot.collision_model is collision and robot.visual_model is visual
        m = pp.modes(given, q=np.full(6, 0.3), count=4)
        np.testing.assert_array_equal(m.frequencies_hz, by_path.frequencies_hz)


def test_anything_else_is_a_type_error():
    with pytest.raises(TypeError, match="pinocchio RobotWrapper"):
        pp.load_robot(42)
    with pytest.raises(TypeError, match="a robot is"):
        pp.modes({"model": None})


def test_a_model_maps_serially_only(ur5_parts):
    _, model, _, _ = ur5_parts
    layout = pp.build_layout(pp.load_robot(model), pp.default_spec(pp.load_robot(model)))
    with pytest.raises(pp.OptionError, match="executor='serial'"):
        pp.frequency_map(
            layout,
            step=0.5,
            bounds={"x": (0.2, 0.3), "y": (0.1, 0.2), "z": (0.3, 0.4)},
            executor="processes",
            options=pp.MapOptions(task=Task("tool0", ("x", "y", "z", "rx", "ry", "rz"))),
            progress=False,
        )
