"""What a serial chain can reach: the sphere around its first moving joint whose radius is the
chain's length, and the map box around it.

A serial arm's default map box is that sphere's box (:func:`reach_bounds`), not how far the
IKP follows straight lines from home (one branch, one direction per axis: the UR5's y swept 3
cells of its 0.85 m reach). The radius is the sum of the distances between consecutive joint
origins of the chain to the task frame, plus the strokes of its prismatic joints: no point of
the frame is farther from the first joint's origin (triangle inequality), so cells outside
the sphere are unreachable without an IKP (:func:`outside_reach`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from pkm_pin.geometry import frame_index, is_free_root
from pkm_pin.kinematics.task import Task

__all__ = ["chain_reach", "outside_reach", "reach_bounds"]

POSITION_DOFS = ("x", "y", "z")


def chain_reach(robot, task: Task) -> tuple[np.ndarray, float] | None:
    """``(centre (3,), radius)`` (m) of the sphere the task frame's origin stays in, or None
    for a chain it does not bound (a floating base, an unbounded prismatic joint, loops)."""
    model = robot.model
    if getattr(robot, "loops", ()):
        return None
    fid = frame_index(model, task.frame)
    chain = [j for j in model.supports[model.frames[fid].parentJoint] if j > 0]
    moving = [j for j in chain if model.joints[j].nv > 0]
    if not moving or any(is_free_root(model, j) for j in moving):
        return None
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.q0)
    points = [data.oMi[j].translation for j in moving] + [data.oMf[fid].translation]
    radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(points, points[1:]))
    for j in moving:
        if model.joints[j].shortname().startswith(("JointModelP", "JointModelPrismatic")):
            q = model.joints[j].idx_q
            stroke = float(model.upperPositionLimit[q] - model.lowerPositionLimit[q])
            if not math.isfinite(stroke):
                return None
            radius += stroke
    return np.array(points[0], float), radius


def reach_bounds(robot, step: float, task: Task, home: np.ndarray) -> dict | None:
    """The map box of a serial chain: its reach sphere's box along each swept position
    coordinate, widened to whole cells on home's grid (home a cell centre); None when the
    chain is not bounded (:func:`chain_reach`)."""
    reach = chain_reach(robot, task)
    if reach is None:
        return None
    centre, radius = reach
    out = {}
    for i, d in enumerate(task.dofs):
        if d not in POSITION_DOFS:
            continue
        c = centre[POSITION_DOFS.index(d)]
        below = math.ceil((home[i] - (c - radius)) / step - 0.5 - 1e-9)
        above = math.ceil(((c + radius) - home[i]) / step - 0.5 - 1e-9)
        out[d] = (home[i] - (max(below, 0) + 0.5) * step, home[i] + (max(above, 0) + 0.5) * step)
    return out


def outside_reach(robot, task: Task, targets: np.ndarray) -> np.ndarray:
    """(n,) cells of ``targets`` (task values) whose position no configuration reaches."""
    reach = chain_reach(robot, task)
    cols = [task.dofs.index(d) for d in POSITION_DOFS if d in task.dofs]
    if reach is None or len(cols) < 3:
        return np.zeros(len(targets), bool)
    centre, radius = reach
    return np.linalg.norm(np.asarray(targets)[:, cols] - centre, axis=1) > radius * (1 + 1e-12)
