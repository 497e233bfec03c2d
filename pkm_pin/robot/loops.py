"""Loop-closure joints: the joints that a URDF's spanning tree cannot hold (docs §5).

A :class:`LoopJoint` couples a frame on ``link_a`` to a frame on ``link_b``. In the elastic
model it is a joint like any other (seed §2: the MSA method does not care about topology):
its constraint rows are eliminated with the tree's (see :mod:`pkm_pin.elastic.elimination`).
Its closure residual rows (the kinematics) are in :mod:`pkm_pin.kinematics.closure`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pkm_pin.errors import UnknownNameError, UrdfError
from pkm_pin.kinematics.closure import CLOSURE_ROWS, CLOSURE_TYPES, LOOP_TYPES, ClosurePlan

__all__ = ["LoopJoint", "add_loop_frames", "check_distinct", "loop_frame_names"]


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
            (universal: the first in frame A, moving with ``link_a``, the second in frame B,
            moving with ``link_b``), ignored for spherical and fixed.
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
            raise UrdfError(
                f"loop joint {self.name!r}: type must be one of "
                f"{', '.join(LOOP_TYPES)}, got {self.type!r}"
            )

    def motion_subspace(self) -> np.ndarray:
        """(6, m) joint matrix in the joint frame: ``[0; e]`` revolute, ``[e; 0]`` prismatic,
        ``[0; I]`` spherical, two revolute columns universal, none fixed (seed eq. 1-3): its
        type's (:class:`~pkm_pin.kinematics.closure.ClosureType`)."""
        return CLOSURE_TYPES[self.type].motion_subspace(self)

    @property
    def side_b_columns(self) -> int:
        """Columns of :meth:`motion_subspace` that move with ``link_b`` (a universal's second
        axis); the others move with ``link_a``."""
        return CLOSURE_TYPES[self.type].side_b_columns

    @property
    def frame_names(self) -> tuple[str, str]:
        """Names ``<loop>__a`` and ``<loop>__b`` of its two joint frames in the robot's model
        (OP_FRAMEs added by :func:`add_loop_frames`)."""
        return f"{self.name}__a", f"{self.name}__b"

    @property
    def n_rows(self) -> int:
        """Number of closure residual rows (:data:`CLOSURE_ROWS`)."""
        return CLOSURE_ROWS[self.type]

    def closure_rows(self, Ma: pin.SE3, Mb: pin.SE3, Ja: np.ndarray, Jb: np.ndarray):
        """Closure residual (module table) and its Jacobian from the two joint frames.

        Args:
            Ma, Mb: World placements of the joint frames A and B (m).
            Ja, Jb: Their (6, nv) LOCAL_WORLD_ALIGNED frame Jacobians ``[v; w]``.

        Returns:
            (r, J): (n_rows,) residual and (n_rows, nv) Jacobian, ``dr = J dq``.
        """
        return ClosurePlan((self,)).rows(
            Ma.rotation[None],
            Ma.translation[None],
            Mb.rotation[None],
            Mb.translation[None],
            np.asarray(Ja, float)[None],
            np.asarray(Jb, float)[None],
        )


def loop_frame_names(lj: LoopJoint) -> tuple[str, str]:
    """Names ``<loop>__a`` and ``<loop>__b`` of the two joint frames of a loop joint."""
    return lj.frame_names


def add_loop_frames(model: pin.Model, loops) -> pin.Model:
    """A copy of ``model`` with two ``OP_FRAME`` per loop joint (``model`` is not modified).

    Frame ``<loop>__a`` hangs from the BODY frame of ``link_a`` with placement (in the parent
    joint frame) ``M_link * placement_a``; ``<loop>__b`` likewise on ``link_b``.

    Raises:
        UnknownNameError: A loop link is not a link of the model.
        UrdfError: A frame of that name already exists.
    """
    out = pin.Model(model)
    links = {f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY}
    for lj in loops:
        for name, link, M in zip(
            lj.frame_names, (lj.link_a, lj.link_b), (lj.placement_a, lj.placement_b)
        ):
            if link not in links:
                raise UnknownNameError("link", link, links)
            if out.existFrame(name):
                raise UrdfError(f"loop joint {lj.name!r}: a frame {name!r} already exists")
            body = model.frames[links[link]]
            out.addFrame(
                pin.Frame(
                    name, body.parentJoint, links[link], body.placement * M, pin.FrameType.OP_FRAME
                )
            )
    return out


def check_distinct(loops, tol: float = 1e-9) -> None:
    """Refuse the same loop closed twice: two loop joints coupling the same two links at the
    same points (in either order), which would double the closure silently.

    Raises:
        UrdfError: Naming both loop joints.
    """
    seen = []
    for lj in loops:
        ends = (
            (lj.link_a, np.asarray(lj.placement_a.translation)),
            (lj.link_b, np.asarray(lj.placement_b.translation)),
        )
        for other, o_ends in seen:
            for a, b in (o_ends, o_ends[::-1]):
                if (a[0], b[0]) == (ends[0][0], ends[1][0]) and np.allclose(
                    [a[1], b[1]], [ends[0][1], ends[1][1]], atol=tol, rtol=0
                ):
                    raise UrdfError(
                        f"loop joints {other!r} and {lj.name!r} close the same loop twice "
                        f"(links {lj.link_a!r} and {lj.link_b!r} at the same points): keep one"
                    )
        seen.append((lj.name, ends))
