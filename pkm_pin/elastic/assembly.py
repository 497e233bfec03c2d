"""Raw stiffness and mass matrices over every nodal array and joint coordinate (seed §4-6).

``K_raw`` sums the beam elements (seed eq. 4-6, rotated to world; Euler-Bernoulli or, per link,
Timoshenko: :mod:`pkm_pin.elastic.beam`) and the joint springs
``1/2 theta^T K_theta theta`` (seed eq. 34); ``M_raw`` sums the beam masses (consistent,
seed eq. 39, or lumped, eq. 35-36), the rigid-body dyads at the centres of mass
``diag(m 1, R I_G R^T)`` (eq. 35) and point masses moved to their node by ``G^T M G``: the
spec's ``[[masses]]`` and the joints' own masses (seed §5.3, :mod:`pkm_pin.elastic.joints.masses`).
Both are dense arrays up to :data:`DENSE_ASSEMBLY` raw DOFs and scipy CSR matrices above,
scattered by one ``bincount`` (:mod:`~pkm_pin.elastic.scatter`); constraints are eliminated
afterwards.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.elastic.beam import (
    consistent_mass_local,
    lumped_mass_local,
    rotate_stacked,
    stack_local,
    stiffness_local,
    timoshenko_mass_local,
    timoshenko_stiffness_local,
)
from pkm_pin.elastic.scatter import scatter, scatter_plan
from pkm_pin.elastic.structure import Structure
from pkm_pin.elastic.urdf_inertia import with_urdf_inertia
from pkm_pin.geometry import G
from pkm_pin.options import check_choice

MASS_MODELS = ("consistent", "lumped")


#: raw systems up to this size are assembled dense and projected densely; above it the
#: pipeline is sparse from assembly to eigensolve (measured crossover: benchmarks/README.md)
DENSE_ASSEMBLY = 400


def element_matrices(st: Structure, mass: str = "consistent"):
    """World-axis element stiffness and mass matrices at the structure's pose.

    Args:
        st: the placed structure.
        mass: ``"consistent"`` (distributed, seed §5.2) or ``"lumped"`` (seed §5.1).

    Returns:
        (Ke, Me), each (n_el, 12, 12).
    """
    KM = _rotated_blocks(st, mass).transpose(3, 0, 4, 1, 5, 2).reshape(2, -1, 12, 12)
    return KM[0], KM[1]


def _rotated_blocks(st: Structure, mass: str):
    """Both world element matrices of every element in :func:`~.beam.rotate_stacked`'s
    layout (what the assembly scatters)."""
    check_choice("mass model", mass, MASS_MODELS)
    lay = st.layout
    if not len(st.el_L):
        return np.zeros((0, 3, 3, 2, 4, 4))
    # lengths are constant: nodes are fixed in their link frames
    X = lay.plans.once_keyed(  # with the links' URDF inertia kept (mass = "urdf-exact")
        "local_matrices",
        mass,
        lambda: _stacked(with_urdf_inertia(lay, _local_matrices(lay.el_props, st.el_L, mass))),
    )
    return rotate_stacked(X, st.el_R)


def _stacked(KM):
    X = stack_local(KM)
    X.setflags(write=False)
    return X


def _local_matrices(p, L, mass):
    """Local element K and M of the elements of properties ``p``
    (:class:`~pkm_pin.elastic.layout_records.ElementProps`) and lengths ``L`` (m)."""
    Kl = stiffness_local(p.E, p.G, p.A, p.Iy, p.Iz, p.J, L)
    fn = consistent_mass_local if mass == "consistent" else lumped_mass_local
    rot = p.rotary
    Ml = fn(p.rho, p.A, p.Iy, p.Iz, p.Ip, L, rotary_inertia=False)
    if np.any(rot):
        Mr = fn(p.rho, p.A, p.Iy, p.Iz, p.Ip, L, rotary_inertia=True)
        Ml = np.where(rot[:, None, None], Mr, Ml)
    timo = p.timoshenko
    if np.any(timo):
        _timoshenko_rows(p, L, mass, timo, Kl, Ml)
    KM = np.concatenate([Kl, Ml])
    KM.setflags(write=False)
    return KM


def _timoshenko_rows(p, L, mass, timo, Kl, Ml):
    """Overwrite, in place, the rows of the Timoshenko elements (mask ``timo``) of the local
    Euler-Bernoulli matrices ``Kl``, ``Ml``: shear-deformable stiffness, and the consistent
    Timoshenko mass or the lumped mass, both with the rotary inertia of the sections (part of
    Timoshenko's theory, whatever ``rotary_inertia`` says). The other rows are not touched."""
    E, G, rho, A, Iy, Iz, J, Ip, ky, kz = (
        p[k][timo] for k in ("E", "G", "rho", "A", "Iy", "Iz", "J", "Ip", "ky", "kz")
    )
    Lt = L[timo]
    Kl[timo] = timoshenko_stiffness_local(E, G, A, Iy, Iz, J, Lt, ky, kz)
    if mass == "consistent":
        Ml[timo] = timoshenko_mass_local(rho, E, G, A, Iy, Iz, Ip, Lt, ky, kz)
    else:
        Ml[timo] = lumped_mass_local(rho, A, Iy, Iz, Ip, Lt, rotary_inertia=True)


def rigid_dyads(st: Structure):
    """(n_rigid, 6, 6) mass dyads ``diag(m 1, R I_G R^T)`` of the rigid bodies in world axes."""
    lay = st.layout
    n = len(lay.rigid_nodes)
    D = np.zeros((n, 6, 6))
    if n:
        R = st.joint_R[lay.node_joint[lay.rigid_nodes]]
        D[:, [0, 1, 2], [0, 1, 2]] = lay.rigid_mass[:, None]
        D[:, 3:, 3:] = R @ lay.rigid_inertia @ R.transpose(0, 2, 1)
    return D


def point_mass_dyads(st: Structure, masses=None):
    """Point masses moved to their nodes: list of (node, 6x6 ``G(d)^T M_P G(d)``).

    Args:
        st: the placed structure.
        masses: :class:`~pkm_pin.elastic.layout_records.NodeMass` records; default the
            layout's point masses (``[[masses]]`` and joint masses).
    """
    out = []
    for node, j, p, m, I in st.layout.point_masses if masses is None else masses:
        R = st.joint_R[j]
        d = R @ p + st.joint_t[j] - st.nodes[node]
        Mp = np.zeros((6, 6))
        Mp[:3, :3] = m * np.eye(3)
        Mp[3:, 3:] = R @ I @ R.T
        Gd = G(d)
        out.append((node, Gd.T @ Mp @ Gd))
    return out


def raw_matrices(st: Structure, mass: str = "consistent", order=None, *, dense=None):
    """Assemble ``K_raw`` and ``M_raw`` (``n_raw x n_raw``).

    Args:
        st: the placed structure.
        mass: beam mass model, ``"consistent"`` or ``"lumped"``.
        order: optional (n_raw,) renumbering of the raw DOFs (``new = order[old]``; -1 drops
            a DOF, several DOFs may share a number: their entries add), used by the
            elimination to get its blocks as contiguous slices; the matrices then have
            ``order.max() + 1`` rows.
        dense: dense arrays (True) or CSR (False); default dense up to
            :data:`DENSE_ASSEMBLY` rows.

    Returns:
        (K_raw, M_raw): dense arrays up to :data:`DENSE_ASSEMBLY` raw DOFs, CSR above
        (:mod:`~pkm_pin.elastic.scatter`: one ``bincount`` for both).
    """
    lay = st.layout
    if dense is None:
        dense = (lay.n_raw if order is None else int(order.max()) + 1) <= DENSE_ASSEMBLY
    Y = _rotated_blocks(st, mass)
    pm = point_mass_dyads(st)
    key = (dense, None if order is None else order.tobytes())
    plan = lay.plans.once_keyed("scatter", key, lambda: scatter_plan(lay, len(pm), order, dense))
    extra = []
    if plan.springs.size:
        extra.append(plan.springs)
    if len(lay.rigid_nodes):
        extra.append(rigid_dyads(st).ravel())
    if pm:
        extra.append(np.array([b for _, b in pm]).ravel())
    return scatter(plan, np.concatenate([Y.ravel(), *extra]) if extra else Y.ravel())
