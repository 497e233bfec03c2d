"""The steps of load_robot, each on its own: what to load, the pinocchio model, the geometry,
the poses; and load_robot as their composition."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pkm_pin.errors import OptionError, RobotFileError, UnknownNameError
from pkm_pin.kinematics.plans import RobotPlans
from pkm_pin.robot.erd_table import RobotEntry
from pkm_pin.robot.lazy_geometry import LazyGeometry, geometry_models, geometry_state
from pkm_pin.robot.load_steps import (
    pinocchio_model,
    read_only,
    resolve_source,
    srdf_configurations,
)
from pkm_pin.robot.loading import Robot, load_robot
from pkm_pin.robot.registry import ERD_ROBOTS, package_dirs, shipped_dir

DATA = Path(__file__).parent / "data"
FIVE_BAR = DATA / "loops" / "five_bar.urdf"
ONE_LINK = """<?xml version="1.0"?>
<robot name="one"><link name="only"><inertial><mass value="1"/>
<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>{mesh}</link></robot>
"""


def test_resolve_a_name_gives_its_entry_and_package_dirs():
    src = resolve_source("panda")
    assert src.name == "panda" and src.entry is ERD_ROBOTS["panda"]
    assert src.package_dirs == package_dirs() and src.path.is_file()
    assert src.free_flyer is False and src.xacro_path is None and src.xacro_args == {}
    assert resolve_source("talos").free_flyer is True  # the entry's default
    assert resolve_source("talos", base="fixed").free_flyer is False


def test_resolve_a_path_and_its_options(tmp_path: Path):
    src = resolve_source(FIVE_BAR, package_dirs=[tmp_path])
    assert src.name == "five_bar" and src.entry is None and src.path == FIVE_BAR.resolve()
    assert src.package_dirs == (str(tmp_path),)
    assert resolve_source(FIVE_BAR, free_flyer=True).free_flyer is True
    assert resolve_source("five_bar").package_dirs == (str(shipped_dir()),)


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(base="floating"), "base must be 'fixed' or 'free', got 'floating'"),
        (dict(base="free", free_flyer=False), "base='free' contradicts free_flyer=False"),
        (dict(xacro_args={"a": 1}), r"xacro arguments \{'a': '1'\} given for .*five_bar.urdf"),
    ],
)
def test_resolve_refuses_bad_options(options, message):
    with pytest.raises(OptionError, match=message):
        resolve_source(FIVE_BAR, **options)
    with pytest.raises(OptionError, match=message):  # the same message through load_robot
        load_robot(FIVE_BAR, geometry=False, **options)


def test_pinocchio_model_adds_free_flyer_and_loop_frames():
    parsed = pinocchio_model(resolve_source(FIVE_BAR))
    bare = pin.buildModelFromUrdf(str(FIVE_BAR))
    assert parsed.model.nq == bare.nq and parsed.root.tag == "robot"
    assert [lj.name for lj in parsed.pkm.loops] == ["c_joint"]
    for name in parsed.pkm.loops[0].frame_names:
        assert parsed.model.existFrame(name) and not bare.existFrame(name)
    floating = pinocchio_model(resolve_source(FIVE_BAR, free_flyer=True))
    assert floating.model.nq == bare.nq + 7 and floating.model.nv == bare.nv + 6


def test_pinocchio_model_of_a_single_link(tmp_path: Path):
    path = tmp_path / "one.urdf"
    path.write_text(ONE_LINK.format(mesh=""))
    assert pinocchio_model(resolve_source(path)).model.nq == 0
    parsed = pinocchio_model(resolve_source(path, free_flyer=True))
    assert parsed.model.nq == 7 and parsed.pkm.loops == () and parsed.pkm.task is None


def test_geometry_models_are_lazy_and_refuse_a_missing_mesh(tmp_path: Path):
    parsed = pinocchio_model(resolve_source(FIVE_BAR))
    visual, collision = geometry_models(parsed.root, parsed.model, FIVE_BAR, ())
    assert isinstance(visual, LazyGeometry) and isinstance(collision, LazyGeometry)
    assert visual.recipe[2] == pin.GeometryType.VISUAL
    assert collision.recipe[2] == pin.GeometryType.COLLISION
    assert [geometry_state(v) for v in (visual, None, collision.get())] == [
        "on demand",
        "none",
        "loaded",
    ]
    path = tmp_path / "one.urdf"
    mesh = '<visual><geometry><mesh filename="package://nowhere/x.stl"/></geometry></visual>'
    path.write_text(ONE_LINK.format(mesh=mesh))
    parsed = pinocchio_model(resolve_source(path, free_flyer=True))
    with pytest.raises(RobotFileError, match=r"could not be found.*\(URDF .*one.urdf, package_d"):
        geometry_models(parsed.root, parsed.model, path, (str(tmp_path),))


def test_srdf_configurations_of_an_entry():
    src = resolve_source("panda")
    model = pinocchio_model(src).model
    refs, q0 = srdf_configurations(model, src.entry)
    assert "default" in refs and not q0.flags.writeable
    np.testing.assert_array_equal(q0, refs["default"])
    assert q0 is not refs["default"] and all(not q.flags.writeable for q in refs.values())
    refs, q0 = srdf_configurations(model, None)
    assert refs == {} and not q0.flags.writeable
    np.testing.assert_array_equal(q0, pin.neutral(model))


def test_srdf_configurations_refuse_a_missing_file_or_posture():
    src = resolve_source("panda")
    model = pinocchio_model(src).model
    with pytest.raises(RobotFileError, match="SRDF file not found: .*nowhere.srdf"):
        srdf_configurations(model, RobotEntry(src.entry.urdf, "nowhere.srdf"))
    with pytest.raises(UnknownNameError, match="reference configuration"):
        srdf_configurations(model, dataclasses.replace(src.entry, ref_posture="no_such"))


def test_read_only_copies():
    q = np.arange(3)
    r = read_only(q)
    assert r.dtype == float and not r.flags.writeable and q.flags.writeable


def test_load_robot_is_the_composition_of_the_steps():
    rob = load_robot("five_bar", geometry=False)
    src = resolve_source("five_bar")
    parsed = pinocchio_model(src)
    assert (rob.name, rob.urdf_path, rob.package_dirs) == (src.name, src.path, src.package_dirs)
    assert rob.model.nq == parsed.model.nq and rob.model.nframes == parsed.model.nframes
    assert rob.loops[0].name == parsed.pkm.loops[0].name and rob.actuated == parsed.pkm.actuated
    assert list(rob.poses) == list(parsed.pkm.poses) and rob.q0 is rob.poses["home"]
    assert rob.visual_model is None and rob.collision_model is None


def test_robot_is_built_by_keywords_with_plans_of_its_own():
    ur5 = load_robot("ur5", geometry=False)
    names = [f.name for f in dataclasses.fields(Robot) if f.init]
    rob = Robot(**{name: getattr(ur5, name) for name in names})
    assert isinstance(rob.plans, RobotPlans) and rob.plans is not ur5.plans
    assert "plans" not in names and "plans" not in repr(rob)
    with pytest.raises(TypeError):
        Robot(**{name: getattr(ur5, name) for name in names}, plans=ur5.plans)
    assert dataclasses.replace(ur5, task=None).plans is not ur5.plans
