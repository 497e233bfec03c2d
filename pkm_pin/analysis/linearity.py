"""Where a linear answer stops being one: the small-displacement range of the elastic model.

The model is linear in the displacements: its stiffness and the joint matrices are those of the
undeformed pose. A static deflection, a mode shape at its shown amplitude or a dynamic deviation
is outside that range when a rotation exceeds :data:`MAX_ROTATION_RAD` (0.05 rad: the
second-order terms of a rotation, ``1 - cos(0.05) = 1.25e-3``, pass a tenth of a percent) or a
translation exceeds :data:`MAX_TRANSLATION_FRACTION` of
the robot's size (the geometry then moves enough to change the stiffness it was computed with).
:func:`small_displacement_issue` says so in words; the analyses warn with it
(:class:`SmallDisplacementWarning`).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "MAX_ROTATION_RAD",
    "MAX_TRANSLATION_FRACTION",
    "SmallDisplacementWarning",
    "robot_size",
    "small_displacement_issue",
]

#: the largest rotation (rad) of the small-displacement range (1 - cos = 1.25e-3)
MAX_ROTATION_RAD = 0.05
#: the largest translation of the small-displacement range, a fraction of the robot's size
MAX_TRANSLATION_FRACTION = 0.01


class SmallDisplacementWarning(UserWarning):
    """A linear answer outside the small-displacement range of the model."""


def robot_size(points: np.ndarray) -> float:
    """The robot's size (m): the diagonal of the box around its nodes ``points`` (n, 3)."""
    points = np.asarray(points, float).reshape(-1, 3)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) if points.size else 0.0


def small_displacement_issue(nodal: np.ndarray, size: float, what: str) -> str | None:
    """The sentence of a warning when displacements leave the small-displacement range.

    Args:
        nodal: (..., 6) displacements ``[u; r]`` (m, rad), any leading shape (nodes, samples).
        size: the robot's size (m), :func:`robot_size`.
        what: what the displacements are ("the static deflection", "mode 1 at its shown
            amplitude", "the dynamic deviation of tool0").

    Returns:
        None inside the range, else a sentence naming the largest rotation and translation and
        the criterion.
    """
    nodal = np.asarray(nodal, float).reshape(-1, 6)
    if not nodal.size:
        return None
    u = float(np.linalg.norm(nodal[:, :3], axis=1).max())
    r = float(np.linalg.norm(nodal[:, 3:], axis=1).max())
    if r <= MAX_ROTATION_RAD and u <= MAX_TRANSLATION_FRACTION * size:
        return None
    return (
        f"{what} leaves the small-displacement range of the linear model: largest rotation "
        f"{r:.3g} rad (range {MAX_ROTATION_RAD:g} rad), largest translation {u:.3g} m (range "
        f"{MAX_TRANSLATION_FRACTION:.0%} of the robot's size {size:.3g} m); the linear answer "
        "is no longer accurate there"
    )
