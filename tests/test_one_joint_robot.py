"""A one-joint robot (nv = 1) through the kinematics: pinocchio 4.1 squeezes its (6, nv)
Jacobians to (6,) there, which every caller must undo (kinematics.residuals.frame_jacobian)."""

import json
from pathlib import Path

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.kinematics import Task
from pkm_pin.kinematics.mobility import platform_twist_basis

URDF = """<?xml version="1.0"?>
<robot name="carriage">
  <link name="base"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.2"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="carriage"/><child link="tool"/><origin xyz="0.1 0 0.05"/>
  </joint>
  <link name="tool"/>
</robot>
"""


@pytest.fixture(scope="module")
def carriage(tmp_path_factory):
    path = tmp_path_factory.mktemp("carriage") / "carriage.urdf"
    path.write_text(URDF, encoding="utf-8")
    robot = pp.load_robot(path, geometry=False)
    assert robot.model.nv == 1
    return robot


def test_ik_of_a_one_joint_robot(carriage):
    """x of the tool = slide + 0.1 m: the IKP finds slide = 0.2 m for x = 0.3 m (a linear
    problem: one Gauss-Newton step, exact to round-off of the sum, 4 eps)."""
    res = pp.solve_ik(carriage, [0.3], task=Task("tool", ("x",)))
    assert res.q == pytest.approx([0.2], rel=0, abs=4 * np.finfo(float).eps)


def test_twist_basis_of_a_one_joint_robot(carriage):
    T = platform_twist_basis(carriage, np.array([0.1]), frame="tool")
    np.testing.assert_array_equal(np.abs(T[:, 0]), [1.0, 0, 0, 0, 0, 0])


CANTILEVER = str(Path(__file__).parent / "data" / "cantilever.urdf")


@pytest.mark.parametrize(
    "argv",
    [
        ["modes", CANTILEVER],
        ["static", CANTILEVER, "--frame", "tip_frame", "--wrench", "0 0 -1 0 0 0"],
        ["compliance", CANTILEVER, "--frame", "tip_frame"],
        ["frf", CANTILEVER, "--frame", "tip_frame"],
        [
            "dynamics",
            CANTILEVER,
            "--from",
            "0",
            "--to",
            "0.5",
            "--frame",
            "tip_frame",
            "--duration",
            "0.1",
            "--settle",
            "0.05",
            "--dt",
            "0.0004",
        ],
        ["map", CANTILEVER, "--frame", "tip_frame", "--step", "0.3", "--no-progress"],
        ["sensitivity", CANTILEVER, "--param", "defaults.section.outer_diameter"],
    ],
    ids=lambda a: a[0],
)
def test_a_one_joint_robot_runs_through_every_command(argv, capsys):
    """nv = 1 through every model command (pinocchio squeezes its results there)."""
    from pkm_pin.cli import main

    assert main(argv) == 0, capsys.readouterr().err


def test_cli_ik_of_a_one_joint_robot(capsys):
    """A pose the one joint reaches (the tip at q = 0.3) is solved back to q = 0.3."""
    from pkm_pin.cli import main
    from pkm_pin.kinematics.task import task_values

    robot = pp.load_robot(CANTILEVER, geometry=False)
    task = Task("tip_frame", ("x", "y", "z"))
    pose = task_values(robot, np.array([0.3]), task)
    argv = ["ik", CANTILEVER, "--frame", "tip_frame", "--pose", " ".join(map(repr, pose.tolist()))]
    assert main([*argv, "--json"]) == 0
    q = json.loads(capsys.readouterr().out)["q"]
    assert q == pytest.approx([0.3], rel=0, abs=1e-9)  # the IK's tolerance, 1e-12, on a 1 m arm
