"""Loop-closure joints: the joints that a URDF's spanning tree cannot hold (DESIGN §5).

A :class:`LoopJoint` couples a frame on ``link_a`` to a frame on ``link_b``. In the elastic
model it is a joint like any other (seed §2: the MSA method does not care about topology):
its constraint rows are eliminated with the tree's (see :mod:`pkm_pin.elimination`). Loop
joints are passive unless the spec says otherwise.

Closure residual rows of one loop joint (:meth:`LoopJoint.closure_rows`; joint frames A on
``link_a`` and B on ``link_b`` with world rotations R_A, R_B and origins p_A, p_B; n1, n2 unit
vectors with (n1, n2, e) right-handed orthonormal, e the unit axis in the joint frame):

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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .errors import GeometryError, SpecError

LOOP_TYPES = ("revolute", "prismatic", "spherical", "universal", "fixed")
#: Closure residual rows per loop-joint type (6 minus the joint's degrees of freedom).
CLOSURE_ROWS = {"revolute": 5, "prismatic": 5, "spherical": 3, "universal": 4, "fixed": 6}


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
            Ma.rotation[None], Ma.translation[None], Mb.rotation[None], Mb.translation[None],
            np.asarray(Ja, float)[None], np.asarray(Jb, float)[None])


def _unit_axes(lj: LoopJoint) -> np.ndarray:
    axes = np.atleast_2d(np.asarray(lj.axis, float))
    n = np.linalg.norm(axes, axis=1)
    if np.any(n < 1e-12):
        raise GeometryError(f"loop joint {lj.name!r} has a zero axis")
    return axes / n[:, None]


def _perp(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit n1, n2 with (n1, n2, e) right-handed orthonormal."""
    n1 = np.cross(e, np.eye(3)[int(np.argmin(np.abs(e)))])
    n1 /= np.linalg.norm(n1)
    return n1, np.cross(e, n1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (as np.cross, without its overhead)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (..., 3) arrays."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


class ClosurePlan:
    """Closure rows of a sequence of loop joints, vectorised over the joints of each type.

    Built once per sequence (the unit axes and their perpendiculars precomputed); the rows
    are those of :meth:`LoopJoint.closure_rows` stacked in sequence order.

    Args:
        loops: The loop joints.

    Raises:
        GeometryError: A zero axis.
        SpecError: A universal joint without two axes.
    """

    def __init__(self, loops):
        self.loops = tuple(loops)
        sizes = [lj.n_rows for lj in self.loops]
        self.n_rows = int(sum(sizes))
        offset = np.concatenate([[0], np.cumsum(sizes, dtype=int)])[:-1]
        #: (type, joint indices (slice if all), (k, rows) output rows or None if all, constants)
        self.groups = []
        types = {lj.type for lj in self.loops}
        for typ in LOOP_TYPES:
            idx = np.array([i for i, lj in enumerate(self.loops) if lj.type == typ], dtype=int)
            if idx.size == 0:
                continue
            rows = offset[idx][:, None] + np.arange(CLOSURE_ROWS[typ])
            const = None
            if typ in ("revolute", "prismatic"):
                e = [_unit_axes(self.loops[i])[0] for i in idx]
                # columns e, n1, n2 of each joint (frame A): one batched product R_A B
                const = np.array([np.column_stack([ei, *_perp(ei)]) for ei in e])
            elif typ == "universal":
                e12 = []
                for i in idx:
                    axes = _unit_axes(self.loops[i])
                    if axes.shape != (2, 3):
                        raise SpecError(f"universal loop joint {self.loops[i].name!r} needs two "
                                        f"axes, got {self.loops[i].axis}")
                    e12.append(axes)
                e12 = np.array(e12)
                const = (e12[:, 0, :, None], e12[:, 1, :, None], np.array([a @ b for a, b in e12]))
            if len(types) == 1:  # one type: plain slices, the output seen as (k, rows)
                idx, rows = slice(None), None
            self.groups.append((typ, idx, rows, const))

    def rows(self, Ra, pa, Rb, pb, Ja, Jb) -> tuple[np.ndarray, np.ndarray]:
        """Stacked closure residual and Jacobian.

        Args:
            Ra, Rb: (n, 3, 3) world rotations of the joint frames A and B, in loop order.
            pa, pb: (n, 3) their world origins (m).
            Ja, Jb: (n, 6, nv) their LOCAL_WORLD_ALIGNED frame Jacobians ``[v; w]``.

        Returns:
            (r, J): (n_rows,) residual and (n_rows, nv) Jacobian, ``dr = J dq``.
        """
        nv = Ja.shape[-1]
        r = np.empty(self.n_rows)
        J = np.empty((self.n_rows, nv))
        if not self.loops:
            return r, J
        d, dJ = pb - pa, Jb - Ja  # dJ = [v_B - v_A; w_B - w_A]
        for typ, idx, rows, const in self.groups:
            if rows is None:  # the only type: write through (k, rows) views
                k = len(self.loops)
                r_, J_ = r.reshape(k, -1), J.reshape(k, -1, nv)
            else:
                r_, J_ = np.empty(rows.shape), np.empty(rows.shape + (nv,))
            if typ in ("spherical", "fixed", "universal", "revolute"):
                r_[:, 0:3] = d[idx]
                J_[:, 0:3] = dJ[idx, :3]
            if typ == "revolute":
                B = Ra[idx] @ const
                b = (Rb[idx] @ const[:, :, :1])[:, :, 0]
                _swing_rows(B, b, dJ[idx, 3:], r_[:, 3:], J_[:, 3:])
            elif typ == "universal":
                e1, e2, c12 = const
                E1, E2 = (Ra[idx] @ e1)[:, :, 0], (Rb[idx] @ e2)[:, :, 0]
                r_[:, 3] = _dot(E1, E2) - c12
                J_[:, 3] = (_cross(E2, E1)[:, None, :] @ dJ[idx, 3:])[:, 0]
            elif typ == "prismatic":  # d(u_i . d) = u_i . (v_B - v_A) + (u_i x d) . w_A
                U = np.swapaxes(Ra[idx] @ const[:, :, 1:], 1, 2)  # (k, 2, 3): u_1, u_2
                di = d[idx][:, None, :]
                r_[:, :2] = np.sum(U * di, axis=-1)
                J_[:, :2] = U @ dJ[idx, :3] + _cross(U, di) @ Ja[idx, 3:]
            if typ in ("prismatic", "fixed"):
                ii = np.arange(len(self.loops))[idx]
                for k, i in enumerate(ii):
                    r_[k, -3:], J_[k, -3:] = _rotation_rows(Ra[i], Rb[i], Ja[i, 3:], Jb[i, 3:])
            if rows is not None:
                r[rows], J[rows] = r_, J_
        return r, J


_SWAP = np.array([2, 1])  # w_1 = u_1 x a = -u_2, w_2 = u_2 x a = u_1 ((n1, n2, e) right-handed)
_SIGN = np.array([-1.0, 1.0])
#: skew(b) = b[..., _SKEW_IDX] * _SKEW_SIGN, flattened row-major
_SKEW_IDX = np.array([0, 2, 1, 2, 0, 0, 1, 0, 0])
_SKEW_SIGN = np.array([0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0])


def _swing_rows(B, b, dw, r, J) -> None:
    """Swing rows of k revolute joints into r (k, 2) and J (k, 2, nv).

    B (k, 3, 3): columns a = R_A e, u_1, u_2 (u_i = R_A n_i); b = R_B e (k, 3);
    dw = w_B - w_A (k, 3, nv) (rad/s per joint rate).

    r_i = u_i . t, t = g(c) (a x b), g = phi / sin(phi), c = a . b = cos(phi); with
    w_i = u_i x a: r_i = g w_i . b and dr_i = [g'(c) (w_i . b) (b x a) + g (b x w_i)] . dw."""
    k = len(b)
    C = np.swapaxes((b[:, _SKEW_IDX] * _SKEW_SIGN).reshape(k, 3, 3) @ B, 1, 2)
    # C (k, 3, 3) rows b x a, b x u_1, b x u_2; D (k, 3): b . a, b . u_1, b . u_2
    D = (b[:, None, :] @ B)[:, 0]
    c, ba = D[:, 0], C[:, 0]
    s = np.sqrt(_dot(ba, ba))  # |a x b|
    wb = D[:, _SWAP] * _SIGN  # (k, 2): w_i . b
    bW = C[:, _SWAP] * _SIGN[:, None]  # (k, 2, 3): b x w_i
    big = s > 1e-4
    flip = None
    if big.all():
        g = np.arctan2(s, c) / s
        dg = (c * g - 1.0) / s**2
    else:
        # series at phi = 0: g = 1 + s^2/6 + ..., g' = -1/3 - 2 s^2/15 + ...
        pos = s > 0
        if pos.all():
            g = np.arctan2(s, c) / s
        else:
            g = np.where(pos, np.arctan2(s, c) / np.where(pos, s, 1.0), 1.0)
        dg = -1.0 / 3.0 - 2.0 * s**2 / 15.0
        if big.any():
            dg = np.where(big, (c * g - 1.0) / np.where(big, s, 1.0) ** 2, dg)
        if not (big | (c > 0)).all():
            flip = ~big & ~(c > 0)  # axis flipped (phi ~ pi): t undefined, push back along the tilt
    np.multiply(g[:, None], wb, out=r)
    coef = (dg[:, None] * wb)[:, :, None] * ba[:, None, :] + g[:, None, None] * bW
    if flip is not None:
        r[flip] = (np.pi, 0.0)
        coef[flip] = bW[flip]
    np.matmul(coef, dw, out=J)


def _rotation_rows(Ra, Rb, wa, wb):
    """rho = R_A log3(R_A^T R_B) and d rho = -[rho]x w_A + R_A Jlog3 R_B^T (w_B - w_A)."""
    Rrel = Ra.T @ Rb
    rho = Ra @ pin.log3(Rrel)
    return rho, -pin.skew(rho) @ wa + Ra @ pin.Jlog3(Rrel) @ Rb.T @ (wb - wa)
