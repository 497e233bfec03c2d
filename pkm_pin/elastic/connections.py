"""Joints of the elastic model as records: which nodes a joint couples, its state and
coordinates (seed §3.1), one frozen type per kind of connection.

A :class:`Connection` couples a point ``P`` of body A (the parent side) to the same point of
body B: ``u_B(P) = u_A(P) + H theta`` with ``u_X(P) = G(P - x_X) u_X`` (seed eq. 1, 7, 9).
Locked joints (and fixed URDF joints) have no coordinates, ``theta`` is empty.

======================= ========== ===========================================================
type                    ``kind``   ``H`` from
======================= ========== ===========================================================
:class:`JointConnection` ``joint``  the motion subspaces of a chain of pinocchio joints (one,
                                   or several through massless intermediate links)
:class:`FixedConnection` ``fixed``  none: a fixed URDF joint, always locked
:class:`LoopConnection`  ``loop``   the loop joint's own columns, in the frames of its sides
======================= ========== ===========================================================

The *slave* of each connection is the side eliminated by the constraint (one policy for tree
and loop joints, :func:`pkm_pin.elastic.connect.choose_slave`). The connections are built by
:mod:`pkm_pin.elastic.connect`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = [
    "ELASTIC",
    "LOCKED",
    "PASSIVE",
    "Connection",
    "FixedConnection",
    "JointConnection",
    "LoopConnection",
]

#: joint states of the elastic model
LOCKED, PASSIVE, ELASTIC = "locked", "passive", "elastic"


@dataclass(frozen=True, kw_only=True)
class Connection:
    """What every joint of the elastic model has (the base of the three kinds).

    Attributes:
        kind: ``"joint"``, ``"fixed"`` or ``"loop"`` (one per type, a class constant).
        joints: names of the joints it is made of: one URDF joint (or fixed-joint frame, or
            loop joint), or the pinocchio joints of a composite chain from the parent side down.
        point_joint: pinocchio joint whose frame carries the joint point.
        point_local: joint point in that frame (m).
        node_a, node_b: parent-side and child-side nodes.
        slave: ``"a"`` or ``"b"``, the node the constraint eliminates.
        dof0: index of the first joint coordinate in the raw DOF vector.
        state: ``locked``, ``passive`` or ``elastic``.
        ndof: number of joint coordinates kept (0 when locked).
        stiffness: (ndof,) joint stiffness (N m/rad or N/m) for elastic joints, else None.
        condense_node: node condensed by ``condensation="cammarata"`` (-1 if none).
    """

    kind: ClassVar[str]

    joints: tuple[str, ...]
    point_joint: int
    point_local: np.ndarray
    node_a: int
    node_b: int
    slave: str
    dof0: int
    state: str = LOCKED
    ndof: int = 0
    stiffness: np.ndarray | None = None
    condense_node: int = -1

    @property
    def name(self) -> str:
        """The joint's name as printed: its joints joined by ``+`` (``"a+b"`` for a chain)."""
        return "+".join(self.joints)

    @property
    def coordinates(self) -> slice:
        """Raw DOF slice of the joint coordinates."""
        return slice(self.dof0, self.dof0 + self.ndof)

    @property
    def theta(self) -> np.ndarray:
        """Raw DOF indices of the joint coordinates."""
        return np.arange(self.dof0, self.dof0 + self.ndof)

    def joint_dofs(self, joint: str) -> np.ndarray | None:
        """Raw DOF indices of the coordinates of joint ``joint`` (one of :attr:`joints`), or
        None when it is not one of them."""
        return self.theta if joint in self.joints else None

    @property
    def slave_node(self) -> int:
        return self.node_b if self.slave == "b" else self.node_a

    @property
    def master_node(self) -> int:
        return self.node_a if self.slave == "b" else self.node_b


@dataclass(frozen=True, kw_only=True)
class JointConnection(Connection):
    """A movable URDF joint, or a chain of them through massless intermediate links (a
    composite joint, as pinocchio's): ``H`` stacks the kept columns of their motion subspaces.

    Attributes:
        chain: pinocchio joints whose motion subspaces make H, from the parent side down; the
            joint point is the origin of the last one (``point_joint``).
        chain_cols: per chain joint, which columns of its motion subspace are kept (not locked).
    """

    kind: ClassVar[str] = "joint"

    chain: tuple[int, ...]
    chain_cols: tuple[tuple[bool, ...], ...]

    @property
    def joint_coordinates(self) -> tuple[slice, ...]:
        """Per chain joint, the raw DOF slice of its kept coordinates (in :attr:`theta`)."""
        out, start = [], self.dof0
        for cols in self.chain_cols:
            n = int(sum(cols))
            out.append(slice(start, start + n))
            start += n
        return tuple(out)

    def joint_dofs(self, joint: str) -> np.ndarray | None:
        if joint not in self.joints:
            return None
        if len(self.joints) == 1:
            return self.theta
        s = self.joint_coordinates[self.joints.index(joint)]
        return np.arange(s.start, s.stop)


@dataclass(frozen=True, kw_only=True)
class FixedConnection(Connection):
    """A fixed URDF joint between two bodies: always locked, no coordinates (``joints`` holds
    the name of its ``FIXED_JOINT`` frame)."""

    kind: ClassVar[str] = "fixed"


@dataclass(frozen=True, kw_only=True)
class LoopConnection(Connection):
    """A loop-closure joint (:class:`~pkm_pin.robot.loops.LoopJoint`) between two links.

    Attributes:
        H_local: (6, m_a) columns of H that move with side a, in the frame of pinocchio joint
            ``point_joint`` (side a's joint).
        joint_b: pinocchio joint carrying side b's joint frame.
        H_local_b: (6, m_b) columns of H that move with side b (the second axis of a universal
            loop joint), in the frame of ``joint_b``; None when there are none.
    """

    kind: ClassVar[str] = "loop"

    H_local: np.ndarray
    joint_b: int
    H_local_b: np.ndarray | None = None
