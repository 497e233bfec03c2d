"""Loop-closure joints: the joints that a URDF's spanning tree cannot hold (DESIGN §5).

A :class:`LoopJoint` couples a frame on ``link_a`` to a frame on ``link_b``. In the elastic
model it is a joint like any other (seed §2: the MSA method does not care about topology):
its constraint rows are eliminated with the tree's (see :mod:`pkm_pin.elimination`). Loop
joints are passive unless the spec says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .errors import GeometryError, SpecError

LOOP_TYPES = ("revolute", "prismatic", "spherical", "universal", "fixed")


@dataclass(frozen=True)
class LoopJoint:
    """A loop-closure joint between two links.

    Args:
        name: joint name (unique among joints).
        link_a, link_b: the two URDF links it couples.
        placement_a: joint frame in the frame of ``link_a`` (pin.SE3).
        placement_b: joint frame in the frame of ``link_b`` (pin.SE3); at a closed
            configuration both frames coincide (up to the joint's own motion).
        type: one of :data:`LOOP_TYPES`.
        axis: joint axis in the joint frame (revolute, prismatic), or (2, 3) two axes
            (universal), ignored for spherical and fixed.
    """

    name: str
    link_a: str
    link_b: str
    placement_a: pin.SE3 = field(default_factory=pin.SE3.Identity)
    placement_b: pin.SE3 = field(default_factory=pin.SE3.Identity)
    type: str = "revolute"
    axis: tuple = (0.0, 0.0, 1.0)

    def __post_init__(self):
        if self.type not in LOOP_TYPES:
            raise SpecError(f"loop joint {self.name!r}: type must be one of {LOOP_TYPES}, got {self.type!r}")

    def motion_subspace(self) -> np.ndarray:
        """(6, m) joint matrix in the joint frame: ``[0; e]`` revolute, ``[e; 0]`` prismatic,
        ``[0; I]`` spherical, two revolute columns universal, none fixed (seed eq. 1-3)."""
        if self.type == "fixed":
            return np.zeros((6, 0))
        if self.type == "spherical":
            return np.vstack([np.zeros((3, 3)), np.eye(3)])
        axes = np.atleast_2d(np.asarray(self.axis, float))
        if self.type == "universal" and axes.shape != (2, 3):
            raise SpecError(f"universal loop joint {self.name!r} needs two axes, got {self.axis}")
        if self.type != "universal":
            axes = axes[:1]
        n = np.linalg.norm(axes, axis=1)
        if np.any(n < 1e-12):
            raise GeometryError(f"loop joint {self.name!r} has a zero axis")
        axes = axes / n[:, None]
        H = np.zeros((6, len(axes)))
        if self.type == "prismatic":
            H[:3] = axes.T
        else:
            H[3:] = axes.T
        return H
