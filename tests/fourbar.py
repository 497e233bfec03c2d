"""A planar four-bar linkage written as a URDF tree plus one loop joint (test helper)."""

import numpy as np
import pinocchio as pin

from pkm_pin.robot.loops import LoopJoint

LINK = """
  <link name="{n}"><inertial><origin xyz="{cx} {cy} 0"/><mass value="{m}"/>
    <inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>"""
JOINT = """
  <joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>
    <origin xyz="{x} {y} 0" rpy="0 0 {yaw}"/><axis xyz="0 0 1"/>
      <limit lower="-6" upper="6" effort="1" velocity="1"/></joint>"""


def fourbar_urdf(path, a=0.3, b=0.8, c=0.6, d=0.7, crank_angle=1.0):
    """Write a four-bar: ground pivots at (0,0) and (d,0); crank a, coupler b, rocker c.

    The URDF tree is ground -> crank -> coupler -> rocker; the rocker's far end closes on the
    ground pivot (d, 0) through a loop joint. Returns (path, q closing the loop, LoopJoint).
    """
    A = np.array([a * np.cos(crank_angle), a * np.sin(crank_angle)])
    D = np.array([d, 0.0])
    # B: intersection of circle(A, b) and circle(D, c), upper branch
    dist = np.linalg.norm(D - A)
    x = (b**2 - c**2 + dist**2) / (2 * dist)
    h = np.sqrt(b**2 - x**2)
    e = (D - A) / dist
    B = A + x * e + h * np.array([-e[1], e[0]])
    th1 = crank_angle
    th2 = np.arctan2(*(B - A)[::-1]) - th1
    th3 = np.arctan2(*(D - B)[::-1]) - th1 - th2
    body = "".join(
        LINK.format(n=n, cx=L / 2, cy=0, m=m)
        for n, L, m in (("crank", a, 1.0), ("coupler", b, 2.0), ("rocker", c, 1.5))
    )
    joints = (
        JOINT.format(n="j1", p="ground", c="crank", x=0, y=0, yaw=0)
        + JOINT.format(n="j2", p="crank", c="coupler", x=a, y=0, yaw=0)
        + JOINT.format(n="j3", p="coupler", c="rocker", x=b, y=0, yaw=0)
    )
    text = f"""<?xml version="1.0"?>
<robot name="fourbar">
  <link name="ground"/>{body}{joints}
</robot>
"""
    open(path, "w").write(text)
    loop = LoopJoint(
        "j4",
        "rocker",
        "ground",
        pin.SE3(np.eye(3), np.array([c, 0, 0])),
        pin.SE3(np.eye(3), np.array([d, 0, 0])),
        "revolute",
        (0, 0, 1),
    )
    return path, np.array([th1, th2, th3]), loop


def fourbar_urdf_cut_at_coupler(path, a=0.3, b=0.8, c=0.6, d=0.7, crank_angle=1.0):
    """The same four-bar with another spanning tree: ground -> crank -> coupler and
    ground -> rocker (pivot at (d, 0)); the loop closes coupler end on rocker end.

    Returns (path, q, LoopJoint) at the same closed configuration as :func:`fourbar_urdf`.
    """
    _, q0, _ = fourbar_urdf(path, a, b, c, d, crank_angle)
    th1, th2, th3 = q0
    rocker_abs = th1 + th2 + th3 + np.pi  # rocker direction from D towards B
    body = "".join(
        LINK.format(n=n, cx=L / 2, cy=0, m=m)
        for n, L, m in (("crank", a, 1.0), ("coupler", b, 2.0), ("rocker", c, 1.5))
    )
    joints = (
        JOINT.format(n="j1", p="ground", c="crank", x=0, y=0, yaw=0)
        + JOINT.format(n="j2", p="crank", c="coupler", x=a, y=0, yaw=0)
        + JOINT.format(n="j4", p="ground", c="rocker", x=d, y=0, yaw=0)
    )
    open(path, "w").write(f"""<?xml version="1.0"?>
<robot name="fourbar_b">
  <link name="ground"/>{body}{joints}
</robot>
""")
    loop = LoopJoint(
        "j3",
        "coupler",
        "rocker",
        pin.SE3(np.eye(3), np.array([b, 0, 0])),
        pin.SE3(np.eye(3), np.array([c, 0, 0])),
        "revolute",
        (0, 0, 1),
    )
    # the rocker link of the first tree points from B to D; here it points from D to B
    return path, np.array([th1, th2, rocker_abs]), loop
