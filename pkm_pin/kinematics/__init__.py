"""Kinematics on pinocchio: loop-closure rows, the task, IK / DK, mobility, closed poses.

Works on any robot-like object with a pinocchio ``model``, ``loops`` (loop joints with
``name``, ``type``, ``axis``, ``frame_names``), ``task``, ``actuated`` and ``q0``, such as
:class:`pkm_pin.robot.Robot`; it imports nothing from the robot loader.
"""

from pkm_pin.kinematics.closure import CLOSURE_ROWS, LOOP_TYPES, ClosurePlan
from pkm_pin.kinematics.mobility import mobility, platform_twist_basis
from pkm_pin.kinematics.residuals import (
    closure_jacobian,
    closure_residual,
    task_jacobian,
    task_residual,
)
from pkm_pin.kinematics.solver import (
    IKResult,
    actuated_indices,
    actuated_values,
    continuation,
    solve_dk,
    solve_ik,
)
from pkm_pin.kinematics.task import TASK_DOFS, Task, task_of, task_values

__all__ = [
    "CLOSURE_ROWS",
    "LOOP_TYPES",
    "TASK_DOFS",
    "ClosurePlan",
    "IKResult",
    "Task",
    "actuated_indices",
    "actuated_values",
    "closure_jacobian",
    "closure_residual",
    "continuation",
    "mobility",
    "platform_twist_basis",
    "solve_dk",
    "solve_ik",
    "task_jacobian",
    "task_of",
    "task_residual",
    "task_values",
]
