"""Loop-closure residual rows and their Jacobians, vectorised over loop joints (docs §5).

Rows of one loop joint (joint frames A on ``link_a`` and B on ``link_b`` with world rotations
R_A, R_B and origins p_A, p_B; n1, n2 unit vectors with (n1, n2, e) right-handed orthonormal,
e the unit axis in the joint frame):

=========== ==== =====================================================================
type        rows residual (m for positions, rad for rotations, universal: cosines)
=========== ==== =====================================================================
revolute    5    p_B - p_A;  u_i . t,  u_i = R_A n_i,  t = phi (e_A x e_B) / |e_A x e_B|
prismatic   5    u_i . (p_B - p_A);  rho = R_A log3(R_A^T R_B)
spherical   3    p_B - p_A
universal   4    p_B - p_A;  (R_A e1) . (R_B e2) - e1 . e2   (e1 on A, e2 on B)
fixed       6    p_B - p_A;  rho
=========== ==== =====================================================================

For a revolute, e_A = R_A e and e_B = R_B e are the axis as carried by each side, and t is the
rotation vector (rad, world) of the smallest rotation taking e_A to e_B: phi = atan2(|e_A x
e_B|, e_A . e_B) in [0, pi], i.e. ``log3`` of the relative rotation with the joint's own
rotation about e removed, projected on the two directions the joint locks. Unlike the
projection of ``log3(R_A^T R_B)`` it is smooth at every joint angle (+-pi included), and unlike
the bare cross product ``e_A x e_B`` it vanishes only for e_B = +e_A (not for a flipped axis).

The loop joints are read duck-typed (``name``, ``type``, ``axis``): any object with those
attributes, such as :class:`pkm_pin.robot.loops.LoopJoint`.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import GeometryError, UrdfError
from pkm_pin.geometry import cross, dot, perpendicular
from pkm_pin.kinematics.closure_rows import (
    SERIES_SINE,
    rotation_jacobian,
    rotation_residual,
    swing_jacobian,
    swing_residual,
)

__all__ = [
    "CLOSURE_ROWS",
    "CLOSURE_TYPES",
    "LOOP_TYPES",
    "SERIES_SINE",
    "ClosurePlan",
    "ClosureType",
    "unit_axes",
]


def unit_axes(lj) -> np.ndarray:
    """(1, 3) or (2, 3) unit axes of a loop joint, in its joint frame(s).

    Raises:
        GeometryError: A zero axis.
    """
    axes = np.atleast_2d(np.asarray(lj.axis, float))
    n = np.linalg.norm(axes, axis=1)
    if np.any(n < 1e-12):
        raise GeometryError(f"loop joint {lj.name!r} has a zero axis")
    return axes / n[:, None]


class ClosureType:
    """The closure rows of one loop-joint type (a per-type contract, as pink's tasks).

    Subclasses set ``name`` and ``n_rows`` (6 minus the joint's degrees of freedom) and give
    the constants of a group of joints (computed once per :class:`ClosurePlan`), their residual
    and their Jacobian. The residual returns what the Jacobian reuses at the same q, so that a
    trial step of the IKP that is rejected costs the residual only.
    """

    name: str = ""
    n_rows: int = 0
    #: columns of :meth:`motion_subspace` that move with side B (the rest with side A)
    side_b_columns: int = 0

    def motion_subspace(self, lj) -> np.ndarray:
        """(6, 6 - n_rows) joint matrix ``H`` in the joint frame (seed eq. 1-3)."""
        raise NotImplementedError(f"{type(self).__name__} gives no motion subspace")

    def constants(self, loops) -> object:
        """Per-group constants of these loop joints (unit axes and perpendiculars), or None."""
        return None

    def residual(self, const, Ra, Rb, d, r) -> object:
        """Write the residual rows of k joints of this type.

        Args:
            const: :meth:`constants` of the group.
            Ra, Rb: (k, 3, 3) world rotations of the joint frames A and B.
            d: (k, 3) ``p_B - p_A`` (m).
            r: (k, n_rows) output.

        Returns:
            What :meth:`jacobian` reuses at the same configuration.
        """
        raise NotImplementedError

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        """Write the Jacobian rows of k joints of this type.

        Args:
            const, Ra, Rb, d: As in :meth:`residual`; ``aux`` its return value.
            Ja, Jb: (k, 6, nv) LOCAL_WORLD_ALIGNED Jacobians of the frames; ``dJ = Jb - Ja``.
            J: (k, n_rows, nv) output.
        """
        raise NotImplementedError

    def rows(self, const, Ra, Rb, d, Ja, Jb, dJ, r, J) -> None:
        """Write both (:meth:`residual` then :meth:`jacobian`)."""
        aux = self.residual(const, Ra, Rb, d, r)
        self.jacobian(const, aux, Ra, Rb, d, Ja, Jb, dJ, J)


class _Point(ClosureType):
    """Rows 0-2 of every type but the prismatic: the coincidence ``p_B - p_A`` of the points."""

    def residual(self, const, Ra, Rb, d, r) -> object:
        r[:, 0:3] = d
        return None

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        J[:, 0:3] = dJ[:, :3]


class Spherical(_Point):
    """``p_B - p_A`` (3 rows)."""

    name, n_rows = "spherical", 3

    def motion_subspace(self, lj) -> np.ndarray:
        """``[0; I]``: three rotations."""
        return np.vstack([np.zeros((3, 3)), np.eye(3)])


class Revolute(_Point):
    """``p_B - p_A`` and the two swing rows ``u_i . t`` (5 rows, module table)."""

    name, n_rows = "revolute", 5

    def motion_subspace(self, lj) -> np.ndarray:
        """``[0; e]``: the rotation about the axis."""
        return np.vstack([np.zeros((3, 1)), unit_axes(lj)[:1].T])

    def constants(self, loops):
        # columns e, n1, n2 of each joint (frame A): one batched product R_A B
        return np.array(
            [np.column_stack([e, *perpendicular(e)]) for e in (unit_axes(lj)[0] for lj in loops)]
        )

    def residual(self, const, Ra, Rb, d, r) -> object:
        super().residual(const, Ra, Rb, d, r)
        return swing_residual(Ra @ const, Rb @ const[:, :, :1], r[:, 3:])

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        super().jacobian(const, aux, Ra, Rb, d, Ja, Jb, dJ, J)
        swing_jacobian(aux, dJ[:, 3:], J[:, 3:])


class Universal(_Point):
    """``p_B - p_A`` and ``(R_A e1) . (R_B e2) - e1 . e2`` (4 rows)."""

    name, n_rows = "universal", 4
    side_b_columns = 1  # the second axis turns with side B

    @staticmethod
    def axes(lj) -> np.ndarray:
        """(2, 3) unit axes: e1 in frame A, e2 in frame B.

        Raises:
            UrdfError: Not two axes.
        """
        if np.shape(lj.axis) != (2, 3):
            raise UrdfError(f"universal loop joint {lj.name!r} needs two axes, got {lj.axis}")
        return unit_axes(lj)

    def motion_subspace(self, lj) -> np.ndarray:
        """Two revolute columns ``[0; e1]``, ``[0; e2]``."""
        return np.vstack([np.zeros((3, 2)), self.axes(lj).T])

    def constants(self, loops):
        e12 = np.array([self.axes(lj) for lj in loops])
        return e12[:, 0, :, None], e12[:, 1, :, None], np.array([a @ b for a, b in e12])

    def residual(self, const, Ra, Rb, d, r) -> object:
        super().residual(const, Ra, Rb, d, r)
        e1, e2, c12 = const
        E1, E2 = (Ra @ e1)[:, :, 0], (Rb @ e2)[:, :, 0]
        r[:, 3] = dot(E1, E2) - c12
        return E1, E2

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        super().jacobian(const, aux, Ra, Rb, d, Ja, Jb, dJ, J)
        E1, E2 = aux
        J[:, 3] = (cross(E2, E1)[:, None, :] @ dJ[:, 3:])[:, 0]


class Prismatic(ClosureType):
    """``u_i . (p_B - p_A)`` across the axis and the relative rotation ``rho`` (5 rows)."""

    name, n_rows = "prismatic", 5
    constants = Revolute.constants

    def motion_subspace(self, lj) -> np.ndarray:
        """``[e; 0]``: the translation along the axis."""
        return np.vstack([unit_axes(lj)[:1].T, np.zeros((3, 1))])

    def residual(self, const, Ra, Rb, d, r) -> object:
        U = np.swapaxes(Ra @ const[:, :, 1:], 1, 2)  # (k, 2, 3): u_1, u_2
        r[:, :2] = np.sum(U * d[:, None, :], axis=-1)
        return U, rotation_residual(Ra, Rb, r)

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        # d(u_i . d) = u_i . (v_B - v_A) + (u_i x d) . w_A
        U, rot = aux
        J[:, :2] = U @ dJ[:, :3] + cross(U, d[:, None, :]) @ Ja[:, 3:]
        rotation_jacobian(rot, Ra, Rb, Ja, Jb, J)


class Fixed(_Point):
    """``p_B - p_A`` and the relative rotation ``rho`` (6 rows)."""

    name, n_rows = "fixed", 6

    def motion_subspace(self, lj) -> np.ndarray:
        """No column."""
        return np.zeros((6, 0))

    def residual(self, const, Ra, Rb, d, r) -> object:
        super().residual(const, Ra, Rb, d, r)
        return rotation_residual(Ra, Rb, r)

    def jacobian(self, const, aux, Ra, Rb, d, Ja, Jb, dJ, J) -> None:
        super().jacobian(const, aux, Ra, Rb, d, Ja, Jb, dJ, J)
        rotation_jacobian(aux, Ra, Rb, Ja, Jb, J)


#: Loop-joint types, in the order their rows are computed.
CLOSURE_TYPES: dict[str, ClosureType] = {
    t.name: t for t in (Revolute(), Prismatic(), Spherical(), Universal(), Fixed())
}
LOOP_TYPES = tuple(CLOSURE_TYPES)
#: Closure residual rows per loop-joint type (6 minus the joint's degrees of freedom).
CLOSURE_ROWS = {name: t.n_rows for name, t in CLOSURE_TYPES.items()}


class ClosurePlan:
    """Closure rows of a sequence of loop joints, vectorised over the joints of each type.

    Built once per sequence (the unit axes and their perpendiculars precomputed); the rows
    are those of :meth:`~pkm_pin.robot.loops.LoopJoint.closure_rows` stacked in sequence order.

    Args:
        loops: The loop joints.

    Raises:
        GeometryError: A zero axis.
        UrdfError: A universal joint without two axes.
    """

    def __init__(self, loops):
        self.loops = tuple(loops)
        sizes = [CLOSURE_ROWS[lj.type] for lj in self.loops]
        self.n_rows = int(sum(sizes))
        offset = np.concatenate([[0], np.cumsum(sizes, dtype=int)])[:-1]
        #: (type, joint indices (slice if all), (k, rows) output rows or None if all, constants)
        self.groups = []
        single = len({lj.type for lj in self.loops}) == 1
        for name, typ in CLOSURE_TYPES.items():
            idx = np.array([i for i, lj in enumerate(self.loops) if lj.type == name], dtype=int)
            if idx.size == 0:
                continue
            const = typ.constants([self.loops[i] for i in idx])
            if single:  # one type: plain slices, the output seen as (k, rows)
                self.groups.append((typ, slice(None), None, const))
            else:
                self.groups.append((typ, idx, offset[idx][:, None] + np.arange(typ.n_rows), const))

    def residual(self, Ra, pa, Rb, pb) -> tuple[np.ndarray, list]:
        """Stacked closure residual, and what :meth:`jacobian` reuses at the same q.

        Args:
            Ra, Rb: (n, 3, 3) world rotations of the joint frames A and B, in loop order.
            pa, pb: (n, 3) their world origins (m).

        Returns:
            (r, state): (n_rows,) residual (m, rad) and the per-group state.
        """
        r = np.empty(self.n_rows)
        state = []
        if not self.loops:
            return r, state
        d = pb - pa
        k = len(self.loops)
        for typ, idx, rows, const in self.groups:
            if rows is None:  # the only type: write through a (k, rows) view
                r_, args = r.reshape(k, -1), (Ra, Rb, d)
            else:
                r_, args = np.empty(rows.shape), (Ra[idx], Rb[idx], d[idx])
            state.append((args, typ.residual(const, *args, r_)))
            if rows is not None:
                r[rows] = r_
        return r, state

    def jacobian(self, state: list, Ja, Jb) -> np.ndarray:
        """(n_rows, nv) closure Jacobian ``dr = J dq`` at the q of ``state`` (:meth:`residual`).

        Args:
            Ja, Jb: (n, 6, nv) LOCAL_WORLD_ALIGNED frame Jacobians ``[v; w]`` of the frames.
        """
        nv = Ja.shape[-1]
        J = np.empty((self.n_rows, nv))
        if not self.loops:
            return J
        dJ = Jb - Ja  # [v_B - v_A; w_B - w_A]
        k = len(self.loops)
        for (typ, idx, rows, const), (args, aux) in zip(self.groups, state):
            if rows is None:
                J_, jac = J.reshape(k, -1, nv), (Ja, Jb, dJ)
            else:
                J_, jac = np.empty(rows.shape + (nv,)), (Ja[idx], Jb[idx], dJ[idx])
            typ.jacobian(const, aux, *args, *jac, J_)
            if rows is not None:
                J[rows] = J_
        return J

    def rows(self, Ra, pa, Rb, pb, Ja, Jb) -> tuple[np.ndarray, np.ndarray]:
        """Stacked closure residual and Jacobian (:meth:`residual`, :meth:`jacobian`).

        Args:
            Ra, Rb: (n, 3, 3) world rotations of the joint frames A and B, in loop order.
            pa, pb: (n, 3) their world origins (m).
            Ja, Jb: (n, 6, nv) their LOCAL_WORLD_ALIGNED frame Jacobians ``[v; w]``.

        Returns:
            (r, J): (n_rows,) residual and (n_rows, nv) Jacobian, ``dr = J dq``.
        """
        r, state = self.residual(Ra, pa, Rb, pb)
        return r, self.jacobian(state, Ja, Jb)
