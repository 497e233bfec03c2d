"""The loads of a rigid motion as a matrix of the pose times the motion's field parameters.

The loads of :func:`~pkm_pin.elastic.loads.motion_loads` are linear in the rigid field of each
body. With ``A = [alpha]x + S``, ``S = [w]x [w]x = w w^T - |w|^2 1`` (symmetric), a point ``P``
of the body of joint ``j`` accelerates as ``a_P - g = (a_O - g) + alpha x r + S r``
(``r = P - O``), an element's nodal rotations as ``alpha + e x (S e)`` (``|e| = 1``), and a
rigid body's gyroscopic moment ``w x I w`` is linear in ``w w^T = S - tr(S)/2 1``. So

    f_raw(q, v, a) = B(q) p(v, a),   p_j = [a_O,j - g; alpha_j; s_j]   (12 per joint),

``s = (S_xx, S_yy, S_zz, S_xy, S_xz, S_yz)``. ``B`` (n_raw, 12 njoints) depends on the pose
only; ``p`` is what pinocchio's forward kinematics of second order gives at each sample
(:func:`field_parameters`). :class:`LoadMatrix` keeps ``B`` by blocks (one 12 x 12 block a
beam element, 6 x 12 a rigid body or a point mass) and projects it, ``X^T B``, without
forming it (:meth:`LoadMatrix.project`): the reduced loads of a basis ``X`` at any sample are
then ``(X^T B) p`` (:mod:`pkm_pin.analysis.reduced.basis`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.elastic.assembly import element_matrices
from pkm_pin.geometry import G_batch, skew

__all__ = ["LoadMatrix", "field_parameters", "load_matrix"]

#: parameters of one joint's rigid field: [a_O - g (3), alpha (3), s (6)]
PER_JOINT = 12

#: the 3 x 3 matrix S of each of the six s parameters (xx, yy, zz, xy, xz, yz)
_S_BASIS = np.zeros((6, 3, 3))
for _k, (_i, _j) in enumerate([(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]):
    _S_BASIS[_k, _i, _j] = _S_BASIS[_k, _j, _i] = 1.0
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
#: w w^T of each s parameter: S - tr(S)/2 1
_WW_BASIS = _S_BASIS - 0.5 * np.einsum("kii->k", _S_BASIS)[:, None, None] * np.eye(3)


def field_parameters(motion, g) -> np.ndarray:
    """The field parameters ``p`` (12 njoints,) of a
    :class:`~pkm_pin.elastic.loads.RigidMotion` under gravity ``g`` (3,) (m/s^2, rad/s^2,
    rad^2/s^2; world axes); its arrays may carry leading sample axes, (..., njoints, 3),
    giving (..., 12 njoints)."""
    w = motion.omega
    ww = w[..., [0, 1, 2, 0, 0, 1]] * w[..., [0, 1, 2, 1, 2, 2]]
    ww[..., :3] -= np.sum(w * w, axis=-1)[..., None]  # S = w w^T - |w|^2 1
    p = np.concatenate([motion.acc - np.asarray(g, float), motion.alpha, ww], axis=-1)
    return p.reshape(p.shape[:-2] + (-1,))


def _point_rows(r) -> np.ndarray:
    """(n, 3, 12): ``a_P - g`` of points at offsets ``r`` (n, 3) from their joint origins."""
    n = r.shape[0]
    out = np.zeros((n, 3, PER_JOINT))
    out[:, :, :3] = np.eye(3)
    out[:, :, 3:6] = -skew(r)  # alpha x r
    out[:, :, 6:] = np.einsum("kij,nj->nik", _S_BASIS, r)  # S r
    return out


def _gyroscopic_rows(inertia) -> np.ndarray:
    """(n, 3, 6): ``w x I w`` of world inertias (n, 3, 3) as a map of the s parameters."""
    return np.einsum("ijk,nkl,bjl->nib", _EPS, inertia, _WW_BASIS)


def _body_rows(mass, inertia, r) -> np.ndarray:
    """(n, 6, 12): the d'Alembert wrench plus weight ``[-m (a_P - g); -(I alpha + w x I w)]``
    of bodies (mass (n,), world inertia (n, 3, 3) at ``P``, offset ``r`` of ``P``)."""
    out = np.zeros((len(mass), 6, PER_JOINT))
    out[:, :3] = -mass[:, None, None] * _point_rows(r)
    out[:, 3:, 3:6] = -inertia
    out[:, 3:, 6:] = -_gyroscopic_rows(inertia)
    return out


@dataclass(frozen=True, eq=False)
class LoadMatrix:
    """``B(q)`` of the module doc by blocks: ``rows[b]`` (6 or 12 raw DOFs) and the joint
    ``joint[b]`` whose 12 parameters the block ``blocks[b]`` reads.

    Attributes:
        n_raw: raw DOFs; njoints: joints of the robot model.
        groups: tuple of ``(rows (n_b, d), joint (n_b,), blocks (n_b, d, 12))``.
    """

    n_raw: int
    njoints: int
    groups: tuple

    def project(self, X) -> np.ndarray:
        """``X^T B`` (c, 12 njoints) of raw columns ``X`` (n_raw, c)."""
        X = np.asarray(X, float)
        c = X.shape[1]
        out = np.zeros((self.njoints, c * PER_JOINT))
        for rows, joint, blocks in self.groups:
            part = np.matmul(X[rows].transpose(0, 2, 1), blocks)  # (n_b, c, 12)
            owner = np.zeros((self.njoints, joint.size))  # each block summed into its joint
            owner[joint, np.arange(joint.size)] = 1.0
            out += owner @ part.reshape(joint.size, -1)
        return out.reshape(self.njoints, c, PER_JOINT).transpose(1, 0, 2).reshape(c, -1)

    def apply(self, p) -> np.ndarray:
        """Raw loads ``B p`` (n_raw, c) of field parameters ``p`` (12 njoints, c)."""
        p = np.asarray(p, float)
        c = p.shape[1] if p.ndim == 2 else 1
        p = p.reshape(self.njoints, PER_JOINT, c)
        out = np.zeros((self.n_raw, c))
        if not c:
            return out
        for rows, joint, blocks in self.groups:
            np.add.at(out, rows.ravel(), (blocks @ p[joint]).reshape(-1, p.shape[2]))
        return out

    def dense(self) -> np.ndarray:
        """``B`` (n_raw, 12 njoints) as an array (for checks; :meth:`project` forms none)."""
        return self.project(np.eye(self.n_raw))


def load_matrix(model) -> LoadMatrix:
    """:class:`LoadMatrix` of an :class:`~pkm_pin.elastic.model.ElasticModel` at its pose:
    ``motion_loads(model, q, v, a, gravity=g) == B @ field_parameters(rigid_motion(...), g)``.
    """
    st, lay = model.structure, model.layout
    nj = lay.robot.model.njoints
    groups = []
    el = lay.elements
    if len(el):
        _, Me = element_matrices(st, model.mass)
        j = lay.node_joint[el[:, 0]]
        O = st.joint_t[j]
        E = np.zeros((len(el), 12, PER_JOINT))
        E[:, 0:3] = _point_rows(st.nodes[el[:, 0]] - O)
        E[:, 6:9] = _point_rows(st.nodes[el[:, 1]] - O)
        e = st.el_R[:, :, 0]
        rot = np.zeros((len(el), 3, PER_JOINT))
        rot[:, :, 3:6] = np.eye(3)
        rot[:, :, 6:] = np.einsum("nij,kjl,nl->nik", skew(e), _S_BASIS, e)  # e x (S e)
        E[:, 3:6] = E[:, 9:12] = rot
        rows = (6 * el[:, :, None] + np.arange(6)).reshape(-1, 12)
        groups.append((rows, j, -Me @ E))
    if len(lay.rigid_nodes):
        nodes = lay.rigid_nodes
        j = lay.node_joint[nodes]
        R = st.joint_R[j]
        inertia = R @ lay.rigid_inertia @ R.transpose(0, 2, 1)
        blocks = _body_rows(
            np.asarray(lay.rigid_mass, float), inertia, st.nodes[nodes] - st.joint_t[j]
        )
        groups.append((6 * nodes[:, None] + np.arange(6), j, blocks))
    if lay.point_masses:
        node, jp, p, m, inertia = (np.array(v) for v in zip(*lay.point_masses))
        R = st.joint_R[jp]
        P = np.einsum("nij,nj->ni", R, p.reshape(-1, 3)) + st.joint_t[jp]
        world = R @ inertia.reshape(-1, 3, 3) @ R.transpose(0, 2, 1)
        body = _body_rows(m.astype(float), world, P - st.joint_t[jp])
        blocks = G_batch(P - st.nodes[node]).transpose(0, 2, 1) @ body
        groups.append((6 * node[:, None] + np.arange(6), jp, blocks))
    return LoadMatrix(lay.n_raw, nj, tuple(groups))
