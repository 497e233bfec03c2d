"""Robots: loading (pinocchio models and geometry), the example-robot-data registry, the shipped
robots, the link tree, per-link inertias and the ``urn:pkm_pin`` URDF extension (loop joints,
actuated joints, task, poses)."""

from pkm_pin.robot.inertia import link_inertias
from pkm_pin.robot.loading import Robot, load_robot
from pkm_pin.robot.loops import LoopJoint, add_loop_frames, loop_frame_names
from pkm_pin.robot.registry import (
    ERD_ROBOTS,
    RobotEntry,
    available_robots,
    package_dirs,
    robots_dir,
    shipped_dir,
    shipped_robots,
)
from pkm_pin.robot.tree import LinkTree
from pkm_pin.robot.urdf_ext import NS, PkmDeclarations, Pose, parse_pkm

__all__ = [
    "ERD_ROBOTS",
    "NS",
    "LinkTree",
    "LoopJoint",
    "PkmDeclarations",
    "Pose",
    "Robot",
    "RobotEntry",
    "add_loop_frames",
    "available_robots",
    "link_inertias",
    "load_robot",
    "loop_frame_names",
    "package_dirs",
    "parse_pkm",
    "robots_dir",
    "shipped_dir",
    "shipped_robots",
]
