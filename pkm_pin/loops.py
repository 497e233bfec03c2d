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
        pa, pb, Ra, Rb = Ma.translation, Mb.translation, Ma.rotation, Mb.rotation
        va, wa, vb, wb = Ja[:3], Ja[3:], Jb[:3], Jb[3:]
        d, Jd = pb - pa, vb - va
        if self.type in ("spherical", "fixed"):
            r, J = [d], [Jd]
            if self.type == "fixed":
                rho, Jrho = _rotation_rows(Ra, Rb, wa, wb)
                r, J = [d, rho], [Jd, Jrho]
        elif self.type == "universal":
            e1, e2 = _unit_axes(self)
            E1, E2 = Ra @ e1, Rb @ e2
            r, J = [d, [E1 @ E2 - e1 @ e2]], [Jd, (np.cross(E2, E1) @ (wb - wa))[None]]
        else:
            e = _unit_axes(self)[0]
            u = [Ra @ n for n in _perp(e)]
            if self.type == "revolute":
                r, J = [d, None], [Jd, None]
                r[1], J[1] = _swing_rows(Ra @ e, Rb @ e, u, wb - wa)
            else:  # prismatic: d(u_i . d) = u_i . (v_B - v_A) + (u_i x d) . w_A
                rho, Jrho = _rotation_rows(Ra, Rb, wa, wb)
                r = [[ui @ d for ui in u], rho]
                J = [np.array([ui @ Jd + np.cross(ui, d) @ wa for ui in u]), Jrho]
        return (np.concatenate([np.ravel(x) for x in r]),
                np.vstack([np.atleast_2d(x) for x in J]))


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


def _swing_rows(a, b, u, dw):
    """r_i = u_i . t, t = g(c) (a x b), g = phi / sin(phi), c = a . b = cos(phi); with
    w_i = u_i x a: r_i = g w_i . b and dr_i = [g'(c) (w_i . b) (b x a) + g (b x w_i)] . dw,
    dw = w_B - w_A (rad/s per joint rate)."""
    x, c = np.cross(a, b), float(a @ b)
    s = float(np.linalg.norm(x))
    w = [np.cross(ui, a) for ui in u]
    if s > 1e-4:
        g = np.arctan2(s, c) / s
        dg = (c * g - 1.0) / s**2
    elif c > 0:  # series at phi = 0: g = 1 + s^2/6 + ..., g' = -1/3 - 2 s^2/15 + ...
        g, dg = (np.arctan2(s, c) / s if s > 0 else 1.0), -1.0 / 3.0 - 2.0 * s**2 / 15.0
    else:  # axis flipped (phi ~ pi): t is undefined, push back along the tilt rows
        return np.array([np.pi, 0.0]), np.array([np.cross(b, wi) @ dw for wi in w])
    r = np.array([g * (wi @ b) for wi in w])
    J = np.array([(dg * (wi @ b) * np.cross(b, a) + g * np.cross(b, wi)) @ dw for wi in w])
    return r, J


def _rotation_rows(Ra, Rb, wa, wb):
    """rho = R_A log3(R_A^T R_B) and d rho = -[rho]x w_A + R_A Jlog3 R_B^T (w_B - w_A)."""
    Rrel = Ra.T @ Rb
    rho = Ra @ pin.log3(Rrel)
    return rho, -pin.skew(rho) @ wa + Ra @ pin.Jlog3(Rrel) @ Rb.T @ (wb - wa)
