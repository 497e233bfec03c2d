"""One rule decides whether a link is a body or a frame (pkm_pin.robot.inertia.is_massless):
the default spec and the layout agree on a link of any mass."""

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.robot.inertia import MASSLESS_KG, is_massless

URDF = """<?xml version="1.0"?>
<robot name="flanged">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="arm"/><child link="flange"/><origin xyz="0.5 0 0"/>
  </joint>
  <link name="flange">
    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>
  </link>
</robot>
"""


@pytest.mark.parametrize("mass", [0.0, 1e-10, MASSLESS_KG, 1e-3])
def test_spec_and_layout_agree_on_a_light_flange(tmp_path, mass):
    path = tmp_path / "flanged.urdf"
    path.write_text(URDF.format(mass=mass, inertia=mass * 1e-4), encoding="utf-8")
    robot = pp.load_robot(path, geometry=False)
    spec = pp.default_spec(robot)
    layout = pp.build_layout(robot, spec)
    bodies = {b.name: b for b in layout.bodies}
    frame = is_massless(pp.robot.inertia.link_inertias(robot.model)["flange"])
    assert frame == (mass <= MASSLESS_KG)
    # a frame is merged into the arm (and is its beam's tip); a body is a rigid body of its own
    assert ("flange" in bodies) is not frame
    assert ("flange" in bodies["arm"].links) is frame
    if frame:
        ends = layout.node_local[list(bodies["arm"].nodes)]
        assert np.isclose(ends[:, 0].max(), 0.5, rtol=0, atol=1e-15)  # the beam runs to it
