"""Declared poses closed: the loops of a named configuration closed to round-off."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError, UrdfError
from pkm_pin.kinematics.solver import actuated_values, solve_dk, solve_ik

__all__ = ["closed_poses"]


def closed_poses(robot, poses: dict) -> dict[str, np.ndarray]:
    """Declared poses closed: q alone -> DK at its actuated values (closure only if none
    actuated), q + task -> IKP from q, task alone -> IKP from the home pose or neutral.

    Args:
        robot: The Robot the poses belong to (loops, actuated joints, task, loop frames).
        poses: Declared poses (``PkmDeclarations.poses`` of :mod:`pkm_pin.robot.urdf_ext`:
            objects with ``name``, ``q``, ``task``).

    Returns:
        Name -> closed q (nq,), read-only, in declaration order.

    Raises:
        UrdfError: A pose cannot be closed (the message gives the residual).
    """
    out: dict[str, np.ndarray] = {}
    start = pin.neutral(robot.model)
    order = sorted(poses.values(), key=lambda p: (p.q is None, p.name != "home"))
    for p in order:
        try:
            if p.task is not None:
                q = solve_ik(robot, p.task, q0=p.q if p.q is not None else start).q
            elif not robot.loops:
                q = pin.normalize(robot.model, np.array(p.q, float))
            elif robot.actuated:
                q = solve_dk(robot, actuated_values(robot, p.q), q0=p.q).q
            else:
                q = solve_ik(robot, None, q0=p.q).q
        except KinematicsError as exc:
            raise UrdfError(f"pose {p.name!r} of {robot.name!r} cannot be closed: {exc}") from exc
        q = np.array(q)
        q.setflags(write=False)
        out[p.name] = q
        if p.name == "home":
            start = q
    return {name: out[name] for name in poses}
