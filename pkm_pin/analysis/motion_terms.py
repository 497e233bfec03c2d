"""What the rigid motion adds to the elastic equations at speed (``model="ked-geometric"``).

Linear KED (:mod:`pkm_pin.analysis.dynamics`) carries the elastic coordinates with the bodies
(each node's ``[u; r]`` turns with its joint between samples), so its unknowns are the elastic
displacements seen in the bodies' frames. The acceleration of a material point of a body of
angular velocity ``W`` and angular acceleration ``A`` (world axes) is then

    a = a_rigid + (A x + W x W x) w + 2 W x w' + w'',

and its elastic equations gain, besides the prestress of the rigid loads,

* the **geometric stiffness** ``K_G`` of every beam under the axial force ``N`` of the rigid
  motion's d'Alembert and gravity loads (the quasi-static section forces of
  :mod:`pkm_pin.analysis.stress`, the element's mean): in each bending plane
  ``N / (30 L) [36, 3L, -36, 3L; 3L, 4L^2, -3L, -L^2; ...]`` (Przemieniecki, *Theory of Matrix
  Structural Analysis*, 1968, eq. 15.29): centrifugal stiffening, and the softening of a
  compressed link;
* the **spin softening** and Euler terms ``D = int rho N_u^T (A x + W x W x) N_u`` (symmetric
  ``W x W x``, negative semi-definite; skew ``A x``);
* the **gyroscopic** (Coriolis) terms ``G = 2 int rho N_u^T (W x) N_u`` (skew),

with ``N_u`` the translation field of the element's shape functions (linear axial, cubic
Hermite bending), integrated by 4-point Gauss-Legendre (exact for these cubics). Rigid bodies
and point masses add ``m Q`` at their centre (``Q`` = ``A x + W x W x`` or ``2 W x``), carried
to their node by ``G(d)^T (.) G(d)``. So

    M w'' + (C + G) w' + (K + K_G + D) w = f.

Left out: the torsional (Wagner) and bending-moment terms of the geometric stiffness, the
geometric stiffness of rigid arms and joints, and the rotary inertia of the sections and
rigid bodies in ``D`` and ``G`` (their translational inertia is in).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import scipy.sparse as sp

from pkm_pin.analysis.newmark import static_solve
from pkm_pin.analysis.stress import motion_accelerations, section_forces
from pkm_pin.elastic.beam import geometric_stiffness_local, to_world
from pkm_pin.elastic.loads import motion_loads, rigid_motion
from pkm_pin.geometry import G as G_map
from pkm_pin.linalg.decisions import dense

__all__ = ["MotionTerms", "motion_terms", "translation_shapes"]

#: the linear KED of today and the one with the motion-induced terms of this module
MODELS = ("ked", "ked-geometric")


@dataclass(frozen=True, eq=False)
class MotionTerms:
    """The motion-induced matrices of one sample in the model's coordinates (n, n).

    Attributes:
        K_G: geometric stiffness of the beams' axial forces (N/m ...), symmetric.
        D: spin softening ``W x W x`` (symmetric) plus the Euler term ``A x`` (skew) of the
            elastic displacements.
        G: gyroscopic matrix ``2 W x`` (skew) of the elastic velocities.
        axial: (n_el,) the axial force of every element the stiffness came from (N, tension
            positive).
    """

    K_G: np.ndarray
    D: np.ndarray
    G: np.ndarray
    axial: np.ndarray

    @property
    def stiffness(self) -> np.ndarray:
        """``K_G + D``: what the motion adds to ``K``."""
        return self.K_G + self.D


@cache
def translation_shapes():
    """Gauss points ``xi`` (4,), weights (4,) on [0, 1] and the translation field's shapes
    ``N_u(xi)`` (4, 3, 12, 2): the last axis splits each entry into its part independent of
    ``L`` and its part per unit ``L`` (the rotation DOFs' Hermite functions scale with L)."""
    g, w = np.polynomial.legendre.leggauss(4)
    xi, w = 0.5 * (g + 1.0), 0.5 * w
    N = np.zeros((4, 3, 12, 2))
    H1, H3 = 1 - 3 * xi**2 + 2 * xi**3, 3 * xi**2 - 2 * xi**3
    H2, H4 = xi - 2 * xi**2 + xi**3, -(xi**2) + xi**3  # times L
    N[:, 0, 0, 0], N[:, 0, 6, 0] = 1 - xi, xi
    N[:, 1, 1, 0], N[:, 1, 7, 0] = H1, H3
    N[:, 1, 5, 1], N[:, 1, 11, 1] = H2, H4
    N[:, 2, 2, 0], N[:, 2, 8, 0] = H1, H3
    N[:, 2, 4, 1], N[:, 2, 10, 1] = -H2, -H4  # w' = -ry
    for a in (xi, w, N):
        a.setflags(write=False)
    return xi, w, N


def _field_matrices(rhoA, L, Q):
    """(n_el, 12, 12) ``rho A L sum_g w_g N_g^T Q_e N_g`` in local axes (Q_e (n_el, 3, 3))."""
    _, w, N = translation_shapes()
    Ng = N[..., 0][None] + N[..., 1][None] * L[:, None, None, None]  # (e, g, 3, 12)
    QN = np.einsum("eij,egjk->egik", Q, Ng)
    return (rhoA * L)[:, None, None] * np.einsum("g,egil,egik->elk", w, Ng, QN)


def _skew(v):
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def motion_terms(model, q, v, a, *, gravity, data, loads=None) -> MotionTerms:
    """The :class:`MotionTerms` of the rigid motion ``(q, v, a)`` on ``model`` (built at q).

    Args:
        model: the sample's :class:`~pkm_pin.elastic.model.ElasticModel`.
        q, v, a: the rigid motion's configuration, velocity and acceleration.
        gravity: (3,) gravity (m/s^2, world).
        data: a pinocchio Data of the robot model.
        loads: the sample's raw loads ``motion_loads(model, q, v, a, gravity=...)`` if the
            caller has them (else computed here).
    """
    lay, st = model.layout, model.structure
    motion = rigid_motion(lay.robot.model, data, q, v, a)
    W, A = _skew(motion.omega), _skew(motion.alpha)
    spin, gyro = A + W @ W, 2.0 * W  # per joint, world axes
    n_raw, n_el = lay.n_raw, len(lay.elements)
    E = model.expand(np.eye(model.n_dofs))
    blocks, dofs = [], []
    axial = np.zeros(n_el)
    if n_el:
        axial = _axial_forces(model, q, v, a, gravity, data, loads)
        p, L, R = lay.el_props, st.el_L, st.el_R
        j = lay.node_joint[lay.elements[:, 0]]
        local = lambda X: np.einsum("eji,ejk,ekl->eil", R, X[j], R)  # noqa: E731
        Kg = to_world(geometric_stiffness_local(axial, L), R)
        D = to_world(_field_matrices(p.rho * p.A, L, local(spin)), R)
        Gy = to_world(_field_matrices(p.rho * p.A, L, local(gyro)), R)
        el_dofs = (6 * lay.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
        blocks.append(np.stack([Kg, D, Gy], axis=1))
        dofs.append(el_dofs)
    masses = [
        (n, lay.node_joint[n], st.nodes[n], m) for n, m in zip(lay.rigid_nodes, lay.rigid_mass)
    ]
    for node, jp, p_local, m, _ in lay.point_masses:
        R = st.joint_R[jp]
        masses.append((node, jp, R @ p_local + st.joint_t[jp], m))
    if masses:
        b = np.zeros((len(masses), 3, 6, 6))
        for i, (node, jp, P, m) in enumerate(masses):
            Gd = G_map(P - st.nodes[node])
            for k, Qm in ((1, spin[jp]), (2, gyro[jp])):
                b[i, k] = m * Gd[:3].T @ Qm @ Gd[:3]
        blocks.append(b)
        dofs.append(6 * np.array([n for n, *_ in masses])[:, None] + np.arange(6))
    K_G, D, Gm = (_project(E, n_raw, blocks, dofs, k) for k in range(3))
    return MotionTerms(0.5 * (K_G + K_G.T), D, 0.5 * (Gm - Gm.T), axial)  # exact symmetries


def _project(E, n_raw, blocks, dofs, k) -> np.ndarray:
    """``E^T A_raw E`` of the raw matrix assembled from ``blocks[..][:, k]`` on ``dofs``
    (a DOF of -1 is no DOF: its rows and columns are dropped)."""
    rows, cols, vals = [], [], []
    for b, d in zip(blocks, dofs):
        m = d.shape[1]
        r = np.broadcast_to(d[:, :, None], (len(d), m, m))
        c = np.broadcast_to(d[:, None, :], (len(d), m, m))
        keep = (r >= 0) & (c >= 0)
        rows.append(r[keep])
        cols.append(c[keep])
        vals.append(b[:, k][keep])
    if not rows:
        return np.zeros((E.shape[1], E.shape[1]))
    A = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_raw, n_raw)
    )
    return dense(E.T @ (A @ E))


def _axial_forces(model, q, v, a, gravity, data, loads=None) -> np.ndarray:
    """(n_el,) the mean axial force of every element (N, tension positive) under the rigid
    motion's loads at rest: ``K u = f`` (the quasi-static prestress)."""
    f = motion_loads(model, q, v, a, gravity=gravity, data=data) if loads is None else loads
    y = static_solve(
        dense(model.K), model.condensation.reduce_load(model.elimination.restrict(f)), 0.0
    )
    x = model.expand(y)
    acc = motion_accelerations(model, data, q, v, a, gravity, np.zeros_like(x))
    sf = section_forces(model, x, acc)
    return 0.5 * (sf.start[:, 0] + sf.end[:, 0])
