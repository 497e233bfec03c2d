"""A one-joint robot (nv = 1) through the kinematics: pinocchio 4.1 squeezes its (6, nv)
Jacobians to (6,) there, which every caller must undo (kinematics.residuals.frame_jacobian)."""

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
