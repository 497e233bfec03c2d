"""Loads of a rigid motion on the elastic model: inertial loads and gravity (docs §11).

The rigid motion of each body is that of its pinocchio joint: angular velocity ``w``, angular
acceleration ``alpha`` and the classical acceleration ``a_O`` of the joint origin ``O``, all in
world axes (from ``pin.forwardKinematics(q, v, a)``: ``w = R w_l``, ``alpha = R alpha_l``,
``a_O = R (a_l + w_l x v_l)``). A point ``P`` of the body accelerates as

    a_P = a_O + alpha x r + w x (w x r),   r = P - O,

a field linear in ``P``: ``a_P = a_O + A r`` with ``A = [alpha]x + [w]x [w]x``. The loads are
what the rigid motion's d'Alembert forces and gravity ``g`` put on the nodes (N, N m, world):

* beam elements (consistent with their mass matrix): ``f_e = -M_e (a_e - g_e)`` with the nodal
  accelerations ``a_e`` that the element's shape functions need to reproduce the linear field
  exactly: translations ``a_P`` at both nodes, rotations ``e x (A e) + (alpha . e) e`` (the
  slope of the field across the element axis ``e``, and the torsion of the sections);
* rigid bodies at their centre of mass ``G``: ``[m (g - a_G); -(I alpha + w x I w)]``;
* point masses at their frame ``P``, moved to their node: ``G(P - x)^T [m (g - a_P);
  -(I alpha + w x I w)]``.

Joint coordinates carry no load (joints are massless).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.assembly import element_matrices
from pkm_pin.geometry import G, cross, joint_placements

__all__ = [
    "RigidMotion",
    "at_rest",
    "element_accelerations",
    "gravity_loads",
    "motion_loads",
    "rigid_motion",
]


@dataclass(frozen=True, eq=False)
class RigidMotion:
    """Velocity and acceleration fields of every joint's body, world axes.

    Attributes:
        origin: (njoints, 3) joint origins ``O`` (m).
        omega: (njoints, 3) angular velocities ``w`` (rad/s).
        alpha: (njoints, 3) angular accelerations (rad/s^2).
        acc: (njoints, 3) classical accelerations of the origins ``a_O`` (m/s^2).
    """

    origin: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    acc: np.ndarray

    def point_acceleration(self, joints, points) -> np.ndarray:
        """(n, 3) classical accelerations of points (n, 3) (m, world) of the bodies of
        ``joints`` (n,): ``a_O + alpha x r + w x (w x r)``."""
        j = np.asarray(joints)
        r = np.asarray(points, float) - self.origin[j]
        w = self.omega[j]
        return self.acc[j] + np.cross(self.alpha[j], r) + np.cross(w, np.cross(w, r))


def rigid_motion(model: pin.Model, data: pin.Data, q, v, a) -> RigidMotion:
    """The :class:`RigidMotion` of the robot at ``(q, v, a)`` (pinocchio forward kinematics
    of second order on ``data``)."""
    pin.forwardKinematics(
        model, data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
    )
    R, t = joint_placements(data)
    # [linear; angular] of every joint through the aligned vector's array interface (a
    # quarter of the time of reading .linear and .angular joint by joint)
    V, A = np.array(data.v.tolist()), np.array(data.a.tolist())
    vl, wl, al, bl = V[:, :3], V[:, 3:], A[:, :3], A[:, 3:]
    rot = lambda x: np.einsum("nij,nj->ni", R, x)  # noqa: E731
    return RigidMotion(t, rot(wl), rot(bl), rot(al + cross(wl, vl)))


def at_rest(njoints: int, origin) -> RigidMotion:
    """The :class:`RigidMotion` of bodies at rest (origins ``origin`` (njoints, 3), m)."""
    z = np.zeros((njoints, 3))
    return RigidMotion(np.asarray(origin, float), z, z, z)


def element_accelerations(st, motion: RigidMotion, g) -> np.ndarray:
    """(n_el, 12) nodal accelerations minus gravity ``a_e - g_e`` of the rigid field, per
    element, world axes (m/s^2, rad/s^2): the element's own loads are ``-M_e (a_e - g_e)``."""
    lay = st.layout
    el = lay.elements
    j = lay.node_joint[el[:, 0]]
    e = st.el_R[:, :, 0]  # element axes in world
    out = np.zeros((len(el), 12))
    for side in (0, 1):
        out[:, 6 * side : 6 * side + 3] = motion.point_acceleration(j, st.nodes[el[:, side]]) - g
    w, alpha = motion.omega[j], motion.alpha[j]
    Ae = np.cross(alpha, e) + np.cross(w, np.cross(w, e))
    rot = np.cross(e, Ae) + np.sum(alpha * e, axis=1)[:, None] * e
    out[:, 3:6] = out[:, 9:12] = rot
    return out


def _body_wrench(mass, inertia, acc, alpha, omega, g) -> np.ndarray:
    """(n, 6) d'Alembert wrench plus weight ``[m (g - a); -(I alpha + w x I w)]``."""
    Iw = np.einsum("nij,nj->ni", inertia, omega)
    return np.hstack(
        [
            mass[:, None] * (g - acc),
            -(np.einsum("nij,nj->ni", inertia, alpha) + np.cross(omega, Iw)),
        ]
    )


def motion_loads(model, q, v, a, *, gravity=None, data: pin.Data | None = None) -> np.ndarray:
    """Raw nodal loads (n_raw,) of a rigid motion ``(q, v, a)`` on an elastic model built at q.

    Args:
        model: The :class:`~pkm_pin.elastic.model.ElasticModel` (its structure at ``q``).
        q, v, a: Configuration, joint velocity and acceleration (pinocchio, rad, rad/s, ...).
        gravity: (3,) gravity (m/s^2, world); default the robot model's, None-like ``0``
            leaves it out (pass ``np.zeros(3)``).
        data: Optional pinocchio Data to reuse.

    Returns:
        (n_raw,) loads on every nodal array ``[F; C]`` (N, N m, world), joint coordinates 0.
    """
    st, lay = model.structure, model.layout
    robot_model = lay.robot.model
    g = np.array(robot_model.gravity.linear if gravity is None else gravity, float)
    data = robot_model.createData() if data is None else data
    motion = rigid_motion(robot_model, data, q, v, a)
    f = np.zeros(lay.n_raw)
    if len(lay.elements):
        _, Me = element_matrices(st, model.mass)
        fe = -np.einsum("nij,nj->ni", Me, element_accelerations(st, motion, g))
        dofs = (6 * lay.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
        f += np.bincount(dofs.ravel(), weights=fe.ravel(), minlength=lay.n_raw)
    if len(lay.rigid_nodes):
        nodes, j = lay.rigid_nodes, lay.node_joint[lay.rigid_nodes]
        R = st.joint_R[j]
        inertia = R @ lay.rigid_inertia @ R.transpose(0, 2, 1)
        acc = motion.point_acceleration(j, st.nodes[nodes])
        w = _body_wrench(lay.rigid_mass, inertia, acc, motion.alpha[j], motion.omega[j], g)
        f += np.bincount(
            (6 * nodes[:, None] + np.arange(6)).ravel(), weights=w.ravel(), minlength=lay.n_raw
        )
    for node, jp, p, m, I in lay.point_masses:  # p, I in the frame of the point's joint jp
        R = st.joint_R[jp]
        P = R @ p + st.joint_t[jp]
        acc = motion.point_acceleration([jp], P[None])
        w = _body_wrench(
            np.array([m]), (R @ I @ R.T)[None], acc, motion.alpha[[jp]], motion.omega[[jp]], g
        )[0]
        f[6 * node : 6 * node + 6] += G(P - st.nodes[node]).T @ w
    return f


def gravity_loads(model, gravity=None) -> np.ndarray:
    """Raw nodal loads (n_raw,) of gravity alone on the model at rest (the self-weight)."""
    nv = model.layout.robot.model.nv
    return motion_loads(model, model.q, np.zeros(nv), np.zeros(nv), gravity=gravity)
