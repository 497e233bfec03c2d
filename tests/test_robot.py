"""Tests of pkm_pin.robot: name table, loading, helpers and per-link inertias."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree
from tolerances import EPS, FACTOR

from pkm_pin.errors import PkmPinError, RobotFileError, UnknownNameError, UrdfError
from pkm_pin.robot import registry as robot_mod
from pkm_pin.robot.inertia import link_inertias
from pkm_pin.robot.loading import Robot, load_robot
from pkm_pin.robot.registry import ERD_ROBOTS, available_robots, package_dirs, robots_dir

# base_link (root) -- plate (fixed) ; base_link -j1 (revolute z)- link1 -fixed- tool -fixed- tip
TEST_URDF = """<?xml version="1.0"?>
<robot name="inertia_test">
  <link name="base_link">
    <inertial><origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0.002" iyy="0.02" iyz="0.003" izz="0.03"/></inertial>
  </link>
  <link name="plate">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0.5"/><mass value="0.7"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="plate_fix" type="fixed"><parent link="base_link"/><child link="plate"/>
    <origin xyz="0 0.3 0.1" rpy="0.3 0 0"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="tool">
    <inertial><origin xyz="0.02 -0.01 0.05" rpy="0.4 -0.2 0.7"/><mass value="0.3"/>
      <inertia ixx="0.0011" ixy="0.0001" ixz="-0.0002" iyy="0.0013" iyz="0.00015" izz="0.0009"/>
    </inertial>
  </link>
  <joint name="tool_fix" type="fixed"><parent link="link1"/><child link="tool"/>
    <origin xyz="0.05 0.0 0.4" rpy="0.5 0.6 -0.2"/></joint>
  <link name="tip">
    <inertial><origin xyz="0.0 0.0 0.01" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="tip_fix" type="fixed"><parent link="tool"/><child link="tip"/>
    <origin xyz="0 0.1 0.05" rpy="0 1.0 0"/></joint>
  <link name="empty"/>
  <joint name="empty_fix" type="fixed"><parent link="tip"/><child link="empty"/>
    <origin xyz="0.1 0 0"/></joint>
</robot>
"""


@pytest.fixture()
def test_urdf(tmp_path: Path) -> Path:
    path = tmp_path / "inertia_test.urdf"
    path.write_text(TEST_URDF)
    return path


def _urdf_inertias(path: Path) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Link -> (mass, CoM, rotational inertia about the CoM), all in the link frame."""
    out = {}
    for link in etree.parse(str(path)).getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        xyz = np.array([float(v) for v in origin.get("xyz").split()])
        rot = pin.rpy.rpyToMatrix(*[float(v) for v in origin.get("rpy").split()])
        a = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        tensor = np.array(
            [
                [a["ixx"], a["ixy"], a["ixz"]],
                [a["ixy"], a["iyy"], a["iyz"]],
                [a["ixz"], a["iyz"], a["izz"]],
            ]
        )
        mass = float(inertial.find("mass").get("value"))
        out[link.get("name")] = (mass, xyz, rot @ tensor @ rot.T)
    return out


# ---------------------------------------------------------------- name table and loading


def test_robots_dir_and_package_dirs():
    assert robots_dir().is_dir()
    assert (Path(package_dirs()[0]) / "example-robot-data" / "robots") == robots_dir()


@pytest.mark.parametrize("name", sorted(ERD_ROBOTS))
def test_every_erd_entry_loads(name: str):
    entry = ERD_ROBOTS[name]
    assert (robots_dir() / entry.urdf).is_file()
    assert entry.srdf is None or (robots_dir() / entry.srdf).is_file()
    rob = load_robot(name, geometry=False)
    assert isinstance(rob, Robot) and rob.name == name and rob.model.nq > 0
    assert rob.free_flyer == entry.free_flyer
    assert rob.collision_model is None and rob.visual_model is None
    assert rob.q0.shape == (rob.model.nq,) and not rob.q0.flags.writeable
    if entry.ref_posture is not None:
        np.testing.assert_array_equal(rob.q0, rob.reference_configurations[entry.ref_posture])
    else:
        np.testing.assert_array_equal(rob.q0, pin.neutral(rob.model))
    for q in rob.reference_configurations.values():
        assert q.shape == (rob.model.nq,) and not q.flags.writeable


def test_available_robots():
    names = available_robots()
    assert names == sorted(names)
    for n in ("ur3", "ur5", "ur10", "panda", "talos_arm", "talos", "kinova", "z1", "xarm7"):
        assert n in names


def test_unknown_robot_lists_valid_names():
    with pytest.raises(UnknownNameError) as info:
        load_robot("ur55")
    assert isinstance(info.value, KeyError) and isinstance(info.value, PkmPinError)
    assert info.value.valid == available_robots()
    assert "ur5" in str(info.value) and "panda" in str(info.value)


def test_robot_is_returned_unchanged():
    rob = load_robot("ur5", geometry=False)
    assert load_robot(rob) is rob


def test_load_from_path(test_urdf: Path):
    for arg in (test_urdf, str(test_urdf)):
        rob = load_robot(arg, geometry=False)
        assert rob.name == "inertia_test" and rob.urdf_path == test_urdf.resolve()
        assert rob.model.nq == 1 and not rob.free_flyer
        assert rob.reference_configurations == {}
    erd = load_robot(robots_dir() / ERD_ROBOTS["ur5"].urdf, geometry=False)
    # a registry file by path is the same robot as by name (name, postures, base)
    by_name = load_robot("ur5", geometry=False)
    assert erd.model.nq == 6 and erd.name == "ur5"
    assert list(erd.reference_configurations) == list(by_name.reference_configurations)


def test_missing_path_raises(tmp_path: Path):
    with pytest.raises(RobotFileError, match="not found") as info:
        load_robot(tmp_path / "nope.urdf")
    assert isinstance(info.value, PkmPinError) and isinstance(info.value, FileNotFoundError)


def test_unresolved_mesh_raises(tmp_path: Path):
    path = tmp_path / "mesh.urdf"
    mesh = '<visual><geometry><mesh filename="package://nowhere/x.stl"/></geometry></visual>'
    path.write_text(TEST_URDF.replace('<link name="empty"/>', f'<link name="empty">{mesh}</link>'))
    assert load_robot(path, geometry=False).visual_model is None
    with pytest.raises(RobotFileError, match="could not be found"):
        load_robot(path)


def test_invalid_urdf_raises_urdf_error():
    # example-robot-data ships ur3.urdf as an empty xacro stub: no link to load
    with pytest.raises(UrdfError, match="has no <link>"):
        load_robot(robots_dir() / "ur_description/urdf/ur3.urdf", geometry=False)


def test_free_flyer_override():
    rob = load_robot("ur5", geometry=False, free_flyer=True)
    assert rob.free_flyer and rob.model.nq == 13 and rob.model.nv == 12
    assert rob.model.joints[1].shortname() == "JointModelFreeFlyer"
    talos = load_robot("talos", geometry=False)
    assert talos.free_flyer and talos.model.names[1] == "root_joint"
    assert not load_robot("talos", geometry=False, free_flyer=False).free_flyer


def test_shipped_urdf_loads_by_stem(tmp_path: Path, test_urdf: Path, monkeypatch):
    shipped = tmp_path / "urdf"
    shipped.mkdir()
    (shipped / "my_pkm.urdf").write_text(TEST_URDF)
    monkeypatch.setattr(robot_mod, "shipped_dir", lambda: shipped)
    assert "my_pkm" in available_robots()
    rob = load_robot("my_pkm", geometry=False)
    assert rob.urdf_path == shipped / "my_pkm.urdf" and rob.package_dirs == (str(shipped),)


def test_panda_q0_is_srdf_default():
    rob = load_robot("panda", geometry=False)
    root = etree.parse(str(robots_dir() / ERD_ROBOTS["panda"].srdf)).getroot()
    state = next(s for s in root.iter("group_state") if s.get("name") == "default")
    joints = state.findall("joint")
    assert joints
    for joint in joints:
        idx = rob.model.joints[rob.joint_id(joint.get("name"))].idx_q
        # the same decimal string parsed by pinocchio's SRDF reader: to its last bit
        assert rob.q0[idx] == pytest.approx(float(joint.get("value")), rel=EPS, abs=0)
    assert np.abs(rob.q0 - pin.neutral(rob.model)).max() > 1.0
    with pytest.raises(ValueError):
        rob.q0[0] = 1.0


def test_ur5_meshes_resolve():
    rob = load_robot("ur5")
    assert rob.package_dirs == package_dirs()
    for geom in (rob.visual_model, rob.collision_model):
        meshes = [Path(o.meshPath) for o in geom.geometryObjects if "/" in o.meshPath]
        assert len(meshes) >= 6  # plus primitives such as the collision BOX of the base
        for mesh in meshes:
            assert mesh.is_file() and mesh.is_relative_to(robots_dir() / "ur_description"), mesh


# ---------------------------------------------------------------- helpers


def test_frame_and_joint_ids():
    rob = load_robot("ur5", geometry=False)
    assert rob.frame_id("tool0") == rob.model.getFrameId("tool0")
    with pytest.raises(UnknownNameError) as info:
        rob.frame_id("tool1")
    assert "tool0" in info.value.valid and "tool0" in str(info.value)
    assert rob.joint_id("elbow_joint") == 3
    with pytest.raises(UnknownNameError) as info:
        rob.joint_id("universe")
    assert "elbow_joint" in info.value.valid and "universe" not in info.value.valid
    assert rob.movable_joint_names() == list(rob.model.names)[1:]
    links = rob.link_names()
    assert "shoulder_link" in links and "tool0" in links and "elbow_joint" not in links


# ---------------------------------------------------------------- link inertias


@pytest.mark.parametrize("name", ["ur5", "panda", "talos_arm", "talos"])
def test_link_masses_sum_to_total(name: str):
    model = load_robot(name, geometry=False).model
    inertias = link_inertias(model)
    assert set(inertias) == {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    total = pin.computeTotalMass(model) + model.inertias[0].mass
    # sums of positive masses in two orders, after the fixed children's subtractions: one
    # rounding per term of each (relative to the total)
    rel = 2 * (len(inertias) + model.njoints) * EPS
    assert sum(i.mass for i in inertias.values()) == pytest.approx(total, rel=rel, abs=0)
    # whole spatial inertia in world frame, at a random configuration
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    pin.framesForwardKinematics(model, data, q)
    by_links = sum(
        (data.oMf[model.getFrameId(n, pin.FrameType.BODY)].act(i) for n, i in inertias.items()),
        pin.Inertia.Zero(),
    )
    by_joints = sum(
        (data.oMi[j].act(model.inertias[j]) for j in range(model.njoints)), pin.Inertia.Zero()
    )
    # two sums of the same spatial inertias (world frame, at a random q): each of the n terms
    # rounded by its transform (~FACTOR eps) and the sums by n eps (Higham's gamma_n), relative
    # to the sum of the terms' sizes (kg, kg m, kg m^2 entries)
    terms = sum(np.abs(data.oMi[j].act(model.inertias[j]).matrix()) for j in range(model.njoints))
    atol = (FACTOR + len(inertias) + model.njoints) * EPS * float(terms.max())
    np.testing.assert_allclose(by_links.matrix(), by_joints.matrix(), rtol=0, atol=atol)


@pytest.mark.parametrize("free_flyer", [False, True])
def test_link_inertias_match_urdf_exactly(test_urdf: Path, free_flyer: bool):
    model = load_robot(test_urdf, geometry=False, free_flyer=free_flyer).model
    got = link_inertias(model)
    expected = _urdf_inertias(test_urdf)
    assert set(got) == set(expected) | {"empty"}
    assert got["empty"].mass == 0.0
    # each link's inertia is its joint's merged inertia minus the fixed children's: round-off
    # of the merged ones (total mass m_t = 4.6 kg, lever arms <= 1 m), a few roundings each
    m_t = sum(m for m, _, _ in expected.values())
    for link, (mass, com, rot) in expected.items():
        inertia = got[link]
        assert inertia.mass == pytest.approx(mass, rel=0, abs=FACTOR * EPS * m_t), link
        atol = FACTOR * EPS * m_t / mass  # m: the first moment (<= m_t x 1 m) over the mass
        np.testing.assert_allclose(inertia.lever, com, rtol=0, atol=atol, err_msg=link)
        atol = FACTOR * EPS * m_t  # kg m^2: the parallel-axis terms (<= m_t x 1 m^2)
        np.testing.assert_allclose(inertia.inertia, rot, rtol=0, atol=atol, err_msg=link)


# ---------------------------------------------------------------- pkm: declarations

LOOPS_DIR = Path(__file__).resolve().parent / "data" / "loops"


def test_pkm_declarations_are_loaded():
    rob = load_robot(LOOPS_DIR / "five_bar.urdf")
    assert [lj.name for lj in rob.loops] == ["c_joint"]
    assert rob.actuated == ("left_base", "right_base")
    assert rob.task.frame == "tcp" and rob.task.dofs == ("x", "y")
    assert list(rob.poses) == ["home", "left"]
    assert rob.q0 is rob.poses["home"] and not rob.q0.flags.writeable
    for q in rob.poses.values():
        assert q.shape == (rob.model.nq,) and not q.flags.writeable
    for side, link in (("a", "left_distal"), ("b", "right_distal")):
        f = rob.model.frames[rob.frame_id(f"c_joint__{side}")]
        assert f.type == pin.FrameType.OP_FRAME and rob.model.frames[f.parentFrame].name == link
    assert "c_joint__a" not in rob.link_names()
    assert rob.visual_model is not None  # geometry built on the model with the loop frames
    # the loop frames carry no inertia: per-link inertias are unchanged
    bare = pin.buildModelFromUrdf(str(LOOPS_DIR / "five_bar.urdf"))
    assert set(link_inertias(rob.model)) == set(link_inertias(bare))


def test_robots_without_declarations_get_empty_values(test_urdf: Path):
    for rob in (load_robot("ur5", geometry=False), load_robot(test_urdf, geometry=False)):
        assert rob.loops == () and rob.actuated == () and rob.task is None and rob.poses == {}
    ur5 = load_robot("ur5", geometry=False)
    old = Robot(
        **{
            f: getattr(ur5, f)
            for f in (
                "name",
                "urdf_path",
                "model",
                "collision_model",
                "visual_model",
                "package_dirs",
                "q0",
                "reference_configurations",
                "free_flyer",
            )
        }
    )
    assert old.loops == () and old.poses == {}


def test_pose_that_cannot_be_closed_raises(tmp_path: Path):
    text = (LOOPS_DIR / "five_bar.urdf").read_text().replace('task="0 0.35"', 'task="0 0.7"')
    path = tmp_path / "far.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match="pose 'home' .* cannot be closed.*out of reach"):
        load_robot(path, geometry=False)


def test_bad_declaration_raises_on_load(tmp_path: Path):
    text = (LOOPS_DIR / "five_bar.urdf").read_text()
    text = text.replace('<pkm:link_b link="right_distal"', '<pkm:link_b link="rd"')
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(UnknownNameError, match="right_distal"):
        load_robot(path, geometry=False)
