"""A robot from pinocchio's own objects: a ``pin.Model``, a ``pin.RobotWrapper`` or a
``(model, collision_model, visual_model)`` triple, as :func:`~pkm_pin.robot.loading.load_robot`
takes them beside names and files.

Such a robot has no file: no ``pkm:`` declarations (no loops, task or poses: a serial robot),
no SRDF (its reference posture is pinocchio's neutral configuration, as for a URDF without
one), no spec of its own, and no worker process can rebuild it from a path (maps run serially).
Its model is used as it is, never modified.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.geometry import is_free_root

__all__ = ["ROBOT_INPUTS", "floating", "pinocchio_parts", "reference_posture"]

#: what a robot may be given as (the TypeError for anything else says it)
ROBOT_INPUTS = (
    "a robot name (pkm_pin.available_robots()), a path to a .urdf or .xacro file, a pkm_pin "
    "Robot, a pinocchio Model, a pinocchio RobotWrapper, or a (model, collision_model, "
    "visual_model) triple"
)


def pinocchio_parts(robot):
    """``(model, collision_model, visual_model)`` of a pinocchio input, or None for any other
    input (a name, a path, a Robot: the loader's own). Geometry may be None."""
    if isinstance(robot, pin.Model):
        return robot, None, None
    if isinstance(getattr(robot, "model", None), pin.Model):  # a RobotWrapper
        return robot.model, getattr(robot, "collision_model", None), robot.visual_model
    if (
        isinstance(robot, tuple)
        and len(robot) == 3
        and isinstance(robot[0], pin.Model)
        and all(g is None or isinstance(g, pin.GeometryModel) for g in robot[1:])
    ):
        return robot
    return None


def reference_posture(model: pin.Model) -> np.ndarray:
    """The reference configuration of a model without SRDF: pinocchio's neutral one."""
    return pin.neutral(model)


def floating(model: pin.Model) -> bool:
    """Whether the model's first joint is a floating base's root."""
    return model.njoints > 1 and is_free_root(model, 1)
