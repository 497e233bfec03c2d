"""A walk over every robot that loads by name (and every unnamed URDF of example-robot-data, by
path): each loads with its geometry and gives its lowest modes with the embedded defaults, or
fails with a clear reason; and ``pkm-pin robots`` lists joints, base and PKM flag.

The whole walk loads every mesh of example-robot-data (about a minute on 2 cores).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from lxml import etree

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.errors import PkmPinError, RobotFileError, SpecError, UrdfError
from pkm_pin.robot.registry import (
    ERD_ROBOTS,
    available_robots,
    erd_urdfs,
    robots_dir,
    shipped_robots,
    unnamed_erd_urdfs,
)

# the embedded defaults turn segments shorter than their section into rigid offsets (warned,
# architecture 4.1): expected on many of these robots, not what this walk checks
pytestmark = [
    pytest.mark.filterwarnings("ignore:.*not an Euler-Bernoulli beam:UserWarning"),
    pytest.mark.filterwarnings("ignore:.*a negligible link.*:UserWarning"),
]

NO_DOF = "no degrees of freedom"

#: Robots whose embedded-default model is refused, with the link whose URDF inertia is not
#: physical (the message names it): their data, not the loader (principal moments that break the
#: triangle inequality on links of 0.05-0.2 kg). The dummy ``base`` links of the
#: Unitree/ANYbotics/IIT quadrupeds (1e-6 kg, moments [0, 0, 3e-6] kg m^2) are negligible: their
#: inertia is corrected with a warning, and those robots give modes.
NON_PHYSICAL_INERTIA = {
    "alex_psyonic_hands": "LeftPsyonicAbilityBaseLink",
    "anymal_c": "depth_camera_front_camera",
    "pr2": "sensor_mount_link",
}

#: Unnamed URDFs of example-robot-data (path relative to robots_dir) -> expected outcome of the
#: walk: None (modes), or (error type, part of the message).
UNNAMED = {
    "iris_description/robots/iris.urdf": (SpecError, NO_DOF),  # fixed, every joint fixed
    "romeo_description/urdf/romeo_laas_small.urdf": (RobotFileError, "Could not load resource"),
    "romeo_description/urdf/romeo_small.urdf": None,
    "talos_data/robots/talos_reduced_corrected.urdf": None,
    "ur_description/urdf/ur3.urdf": (UrdfError, "has no <link>"),  # an empty xacro output
}

#: The robots the issue names, which used to need a path.
ISSUE_NAMES = (
    "solo12 anymal go1 go2 a1 b1 hyq bolt icub romeo pr2 g1 allegro_left_hand "
    "allegro_right_hand centauro laikago"
).split()


def _check_modes(robot, modes) -> None:
    f = np.asarray(modes.frequencies_hz)
    assert f.shape == (3,) and np.all(np.isfinite(f)) and np.all(f >= 0)
    if robot.free_flyer:  # a floating robot: its 6 rigid-body modes come first, reported as 0
        assert modes.n_zero == 3 and np.all(f == 0)
    else:
        assert modes.n_zero == 0 and f[0] > 0


# ------------------------------------------------------------------------------- the table
def test_the_table_covers_the_data():
    root = robots_dir()
    assert len(erd_urdfs()) >= 69  # example-robot-data 6.0 ships 69 URDFs
    named = {(root / e.urdf).resolve() for e in ERD_ROBOTS.values()}
    unnamed = {p.relative_to(root).as_posix() for p in unnamed_erd_urdfs()}
    assert unnamed == set(UNNAMED)
    assert {p.resolve() for p in erd_urdfs()} == named | {(root / u).resolve() for u in unnamed}
    names = available_robots()
    assert set(ISSUE_NAMES) <= set(names)
    assert set(ERD_ROBOTS) | set(shipped_robots()) == set(names)


def test_reference_postures_and_bases_follow_upstream():
    rob = pp.load_robot("solo12", geometry=False)
    assert rob.free_flyer and rob.model.nq == 7 + 12
    np.testing.assert_array_equal(rob.q0, rob.reference_configurations["standing"])
    rob = pp.load_robot("centauro", geometry=False)
    np.testing.assert_array_equal(rob.q0, rob.reference_configurations["homing_balanced"])
    assert not pp.load_robot("allegro_right_hand", geometry=False).free_flyer
    assert pp.load_robot("ur3", geometry=False).urdf_path.name == "ur3_robot.urdf"  # the UR3


# -------------------------------------------------------------------------------- the walk
@pytest.mark.parametrize("name", available_robots())
def test_every_robot_gives_modes_or_a_clear_reason(name: str):
    robot = pp.load_robot(name)  # with geometry: the default sections are sized on the meshes
    assert robot.visual_model is not None and robot.collision_model is not None
    if name in NON_PHYSICAL_INERTIA:
        with pytest.raises(UrdfError) as info:
            pp.modes(robot, count=3)
        message = str(info.value)
        assert f"link {NON_PHYSICAL_INERTIA[name]!r}" in message
        assert "URDF inertia is not physical" in message
        return
    _check_modes(robot, pp.modes(robot, count=3))


@pytest.mark.parametrize("relative", sorted(UNNAMED))
def test_every_unnamed_urdf_loads_by_path(relative: str):
    path = robots_dir() / relative
    expected = UNNAMED[relative]
    if expected is None:
        robot = pp.load_robot(path)
        assert robot.name == path.stem and not robot.free_flyer
        _check_modes(robot, pp.modes(robot, count=3))
        return
    kind, part = expected
    with pytest.raises(kind, match=part) as info:
        pp.modes(pp.load_robot(path), count=3)
    assert isinstance(info.value, PkmPinError)


def test_robot_without_movable_joints_says_so():
    # the quadrotor has no joint: floating, its 6 rigid-body modes; clamped, nothing moves
    hector = pp.load_robot("hector")
    assert hector.movable_joint_names() == ["root_joint"]
    _check_modes(hector, pp.modes(hector, count=3))
    with pytest.raises(SpecError, match=NO_DOF):
        pp.modes(pp.load_robot("hector", base="fixed"), count=3)


def test_a_mesh_outside_the_data_is_named():
    path = robots_dir() / "romeo_description/urdf/romeo_laas_small.urdf"
    with pytest.raises(RobotFileError, match="TrunkYaw.mesh"):
        pp.load_robot(path)
    robot = pp.load_robot(path, geometry=False)  # kinematics and inertia need no mesh
    assert len(robot.movable_joint_names()) == 33


# ----------------------------------------------------------------------- pkm-pin robots
def _movable_urdf_joints(path) -> int:
    root = etree.parse(str(path)).getroot()
    return sum(1 for j in root.iter("joint") if j.get("type") not in ("fixed", None))


def test_cli_robots_lists_joints_base_and_pkm(capsys):
    assert main(["robots", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert list(table) == available_robots()
    assert table["ur5"] == {
        "joints": 6,
        "base": "fixed",
        "pkm": False,
        "source": "example-robot-data",
    }
    talos = table["talos"]
    assert talos["base"] == "free" and talos["pkm"] is False
    assert talos["joints"] == _movable_urdf_joints(robots_dir() / ERD_ROBOTS["talos"].urdf)
    pkm = table["schoenflies_3t1r"]
    assert pkm["pkm"] is True and pkm["base"] == "fixed" and pkm["source"] == "shipped"
    assert pkm["joints"] == len(pp.load_robot("schoenflies_3t1r", geometry=False).model.names) - 1
    assert table["hector"]["joints"] == 0 and table["hector"]["base"] == "free"
    assert all("error" not in row for row in table.values())
    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["name", "joints", "base", "pkm"]
    rows = {line.split()[0]: line.split()[1:] for line in lines[1:-1]}
    assert rows["ur5"] == ["6", "fixed", "no"] and rows["schoenflies_3t1r"][1:] == ["fixed", "yes"]
    assert rows["talos"][1:] == ["free", "no"] and len(rows) == len(table)
