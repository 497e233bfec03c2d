"""The angular closure rows of a loop joint, vectorised over joints: the two *swing* rows of
a revolute (the rotation taking its axis as carried by side A to side B, projected on the two
directions it locks) and the three relative-rotation rows ``rho = R_A log3(R_A^T R_B)`` of
prismatic and fixed joints, each with its Jacobian (:mod:`pkm_pin.kinematics.closure` has the
table and the per-type classes that use them)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.geometry import skew

__all__ = [
    "SERIES_SINE",
    "rotation_jacobian",
    "rotation_residual",
    "swing_jacobian",
    "swing_residual",
]


#: below this |a x b| the swing rows use the series of g = phi / sin(phi) at phi = 0
SERIES_SINE = 1e-4
# the columns (a, u_1, u_2) of B are right-handed: in their coordinates D = B^T b,
# w_i = u_i x a = (-u_2, u_1), b x w_i = (-D1, D0, 0), (-D2, 0, D0), b x a = (0, D2, -D1)
_BW_IDX, _BW_SIGN = np.array([[1, 0, 0], [2, 0, 0]]), np.array([[-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]])
_BA_IDX, _BA_SIGN = np.array([0, 2, 1]), np.array([0.0, 1.0, -1.0])
_WB_IDX, _WB_SIGN = np.array([2, 1]), np.array([-1.0, 1.0])


def swing_residual(B, b, r):
    """Swing rows of k revolute joints into r (k, 2); returns what :func:`swing_jacobian`
    needs.

    B (k, 3, 3): columns a = R_A e, u_1, u_2 (u_i = R_A n_i); b = R_B e (k, 3, 1).
    With D = B^T b (b in the joint's frame: D0 = c = a . b = cos(phi), |a x b| = s = |D1, D2|)
    and w_i = u_i x a: r_i = u_i . t = g w_i . b, t = g(c) (a x b), g = phi / sin(phi).
    """
    D = (np.swapaxes(b, 1, 2) @ B)[:, 0]
    c = D[:, 0]
    s = np.hypot(D[:, 1], D[:, 2])
    wb = D[:, _WB_IDX] * _WB_SIGN  # (k, 2): w_i . b
    flip = None
    if s.min() > SERIES_SINE:  # every joint tilted
        g = np.arctan2(s, c) / s
        dg = (c * g - 1.0) / (s * s)
    elif s.max() <= SERIES_SINE:  # none (the closed loops of a map): the series only
        # series at phi = 0: g = 1 + s^2/6 + ..., g' = -1/3 - 2 s^2/15 + ...
        g = np.arctan2(s, c) / s if s.min() > 0 else _g_series(s, c, s > 0)
        dg = -1.0 / 3.0 - 2.0 * s**2 / 15.0
        if not c.min() > 0:
            flip = ~(c > 0)  # axis flipped (phi ~ pi): t undefined, push back along the tilt
    else:
        big = s > SERIES_SINE  # some tilted: the series where not
        pos = s > 0
        g = np.arctan2(s, c) / s if pos.all() else _g_series(s, c, pos)
        dg = -1.0 / 3.0 - 2.0 * s**2 / 15.0
        dg = np.where(big, (c * g - 1.0) / np.where(big, s, 1.0) ** 2, dg)
        if not (big | (c > 0)).all():
            flip = ~big & ~(c > 0)  # axis flipped (phi ~ pi): t undefined, push back along the tilt
    np.multiply(g[:, None], wb, out=r)
    if flip is not None:
        r[flip] = (np.pi, 0.0)
    return B, D, wb, g, dg, flip


def _g_series(s, c, pos):
    """g = phi / sin(phi) where s > 0, its limit 1 where s = 0."""
    return np.where(pos, np.arctan2(s, c) / np.where(pos, s, 1.0), 1.0)


def swing_jacobian(aux, dw, J) -> None:
    """Swing rows' Jacobian into J (k, 2, nv); ``dw = w_B - w_A`` (k, 3, nv) (rad/s per joint
    rate), ``aux`` from :func:`swing_residual`.

    dr_i = [g'(c) (w_i . b) (b x a) + g (b x w_i)] . dw, the bracket written in the joint's
    frame (B^T) and turned to world by B: one (2, 3) @ (3, 3) @ (3, nv) product per joint.
    """
    B, D, wb, g, dg, flip = aux
    bW = D[:, _BW_IDX] * _BW_SIGN  # (k, 2, 3): b x w_i
    coef = (
        g[:, None, None] * bW
        + (dg[:, None] * wb)[:, :, None] * (D[:, _BA_IDX] * _BA_SIGN)[:, None, :]
    )
    if flip is not None:
        coef[flip] = bW[flip]
    np.matmul(coef @ np.swapaxes(B, 1, 2), dw, out=J)


def rotation_residual(Ra, Rb, r):
    """rho = R_A log3(R_A^T R_B) into the last 3 columns of r (k, rows); returns R_A^T R_B and
    rho per joint."""
    out = []
    for k in range(len(Ra)):
        Rrel = Ra[k].T @ Rb[k]
        rho = Ra[k] @ pin.log3(Rrel)
        r[k, -3:] = rho
        out.append((Rrel, rho))
    return out


def rotation_jacobian(rot, Ra, Rb, Ja, Jb, J) -> None:
    """d rho = -[rho]x w_A + R_A Jlog3 R_B^T (w_B - w_A) into the last 3 rows of J."""
    for k, (Rrel, rho) in enumerate(rot):
        wa, wb = Ja[k, 3:], Jb[k, 3:]
        J[k, -3:] = -skew(rho) @ wa + Ra[k] @ pin.Jlog3(Rrel) @ Rb[k].T @ (wb - wa)
