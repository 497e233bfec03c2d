"""Raw stiffness and mass matrices over every nodal array and joint coordinate (seed §4-6).

``K_raw`` sums the beam elements (seed eq. 4-6, rotated to world; Euler-Bernoulli or, per link,
Timoshenko: :mod:`pkm_pin.elastic.beam`) and the joint springs
``1/2 theta^T K_theta theta`` (seed eq. 34); ``M_raw`` sums the beam masses (consistent,
seed eq. 39, or lumped, eq. 35-36), the rigid-body dyads at the centres of mass
``diag(m 1, R I_G R^T)`` (eq. 35) and point masses moved to their node by ``G^T M G``: the
spec's ``[[masses]]`` and the joints' own masses (seed §5.3, :mod:`pkm_pin.elastic.joint_masses`).
Both are scipy CSR matrices of size ``n_raw``; constraints are eliminated afterwards.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.elastic.beam import (
    consistent_mass_local,
    lumped_mass_local,
    stiffness_local,
    timoshenko_mass_local,
    timoshenko_stiffness_local,
    to_world,
)
from pkm_pin.elastic.structure import Structure
from pkm_pin.elastic.urdf_inertia import with_urdf_inertia
from pkm_pin.geometry import G
from pkm_pin.options import check_choice
from pkm_pin.sparse_kernels import csr

MASS_MODELS = ("consistent", "lumped")


def _element_dofs(elements):
    """(n_el, 12) raw DOF indices of the two nodes of each element."""
    base = 6 * np.asarray(elements)
    off = np.arange(6)
    return np.concatenate([base[:, :1] + off, base[:, 1:] + off], axis=1)


#: raw systems up to this size are assembled dense and projected densely; above it the
#: pipeline is sparse from assembly to eigensolve (measured crossover: benchmarks/README.md)
DENSE_ASSEMBLY = 400


def _pairs(dofs):
    """Row and column indices of the entries of (k, m, m) blocks on (k, m) DOF rows."""
    dofs = np.asarray(dofs, dtype=int)
    if dofs.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    dofs = dofs.reshape(len(dofs), -1)
    m = dofs.shape[1]
    return np.repeat(dofs, m, axis=1).ravel(), np.tile(dofs, (1, m)).ravel()


def _scatter_plan(lay, pm, order):
    """Index arrays (rows, cols) of every K and M entry, in the order of their values."""
    ren = (lambda d: d) if order is None else (lambda d: order[d])
    edofs = _element_dofs(lay.elements)
    kd = [d for c in lay.connections if c.stiffness is not None for d in c.theta]
    rK, cK = (
        np.concatenate(a)
        for a in zip(_pairs(ren(edofs)), _pairs(ren(np.array(kd, dtype=int)[:, None])))
    )
    parts = [_pairs(ren(edofs))]
    if len(lay.rigid_nodes):
        parts.append(_pairs(ren(6 * lay.rigid_nodes[:, None] + np.arange(6))))
    if pm:
        parts.append(_pairs(ren(np.array([6 * k + np.arange(6) for k, _ in pm]))))
    rM, cM = (np.concatenate(a) for a in zip(*parts))
    # renumbered DOFs < 0 are dropped (clamped nodes): keep masks on the values
    kK, kM = (rK >= 0) & (cK >= 0), (rM >= 0) & (cM >= 0)
    return (rK[kK], cK[kK], kK), (rM[kM], cM[kM], kM)


def element_matrices(st: Structure, mass: str = "consistent"):
    """World-axis element stiffness and mass matrices at the structure's pose.

    Args:
        st: the placed structure.
        mass: ``"consistent"`` (distributed, seed §5.2) or ``"lumped"`` (seed §5.1).

    Returns:
        (Ke, Me), each (n_el, 12, 12).
    """
    check_choice("mass model", mass, MASS_MODELS)
    lay = st.layout
    if len(st.el_L) == 0:
        return np.zeros((0, 12, 12)), np.zeros((0, 12, 12))
    # lengths are constant: nodes are fixed in their link frames
    KMl = lay.plans.once_keyed(  # with the links' URDF inertia kept (mass = "urdf-exact")
        "local_matrices",
        mass,
        lambda: with_urdf_inertia(lay, _local_matrices(lay.el_props, st.el_L, mass)),
    )
    n = KMl.shape[0] // 2
    KMw = to_world(KMl, np.concatenate([st.el_R, st.el_R]))  # K and M in one batched product
    return KMw[:n], KMw[n:]


def _local_matrices(p, L, mass):
    Kl = stiffness_local(p["E"], p["G"], p["A"], p["Iy"], p["Iz"], p["J"], L)
    fn = consistent_mass_local if mass == "consistent" else lumped_mass_local
    rot = p["rotary"]
    Ml = fn(p["rho"], p["A"], p["Iy"], p["Iz"], p["Ip"], L, rotary_inertia=False)
    if np.any(rot):
        Mr = fn(p["rho"], p["A"], p["Iy"], p["Iz"], p["Ip"], L, rotary_inertia=True)
        Ml = np.where(rot[:, None, None], Mr, Ml)
    timo = p.get("timoshenko")
    if timo is not None and np.any(timo):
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
        masses: ``(node, joint, p, m, I)`` tuples, ``p`` (m) and ``I`` (kg m^2) in the frame of
            the point's own joint; default the layout's point masses (``[[masses]]`` and joint
            masses).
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
        (K_raw, M_raw, (Ke, Me)) with the world element matrices for reuse; dense arrays up to
        :data:`DENSE_ASSEMBLY` raw DOFs, CSR above.
    """
    lay = st.layout
    n = lay.n_raw if order is None else int(order.max()) + 1
    Ke, Me = element_matrices(st, mass)
    pm = point_mass_dyads(st)
    kv = [k for c in lay.connections if c.stiffness is not None for k in c.stiffness]
    blocks_M = [Me]
    if len(lay.rigid_nodes):
        blocks_M.append(rigid_dyads(st))
    if pm:
        blocks_M.append(np.array([b for _, b in pm]))
    dense = n <= DENSE_ASSEMBLY if dense is None else dense
    key = None if order is None else order.tobytes()
    (rK, cK, kK), (rM, cM, kM) = lay.plans.once_keyed(
        "scatter", key, lambda: _scatter_plan(lay, pm, order)
    )
    vK = np.concatenate([Ke.ravel(), np.asarray(kv, float)])[kK]
    vM = np.concatenate([b.ravel() for b in blocks_M])[kM]
    if dense:
        K = (
            np.bincount(rK * n + cK, weights=vK, minlength=n * n)
            .astype(float, copy=False)
            .reshape(n, n)
        )
        M = (
            np.bincount(rM * n + cM, weights=vM, minlength=n * n)
            .astype(float, copy=False)
            .reshape(n, n)
        )
    else:
        (sK, pK), (sM, pM) = lay.plans.once_keyed(
            "scatter", ("csr", key), lambda: (_csr_plan(rK, cK, n), _csr_plan(rM, cM, n))
        )
        K, M = _csr(sK, pK, vK, n), _csr(sM, pM, vM, n)
    return K, M, (Ke, Me)


def _csr_plan(rows, cols, n):
    """(slot of each entry, (indices, indptr)) of the CSR pattern of the (rows, cols) entries:
    duplicates share a slot, so a pose sums its values with one ``bincount``."""
    keys, slot = np.unique(rows.astype(np.int64) * n + cols, return_inverse=True)
    r = keys // n
    indptr = np.searchsorted(r, np.arange(n + 1)).astype(np.int32)
    indices = (keys - r * n).astype(np.int32)
    for a in (slot, indptr, indices):
        a.setflags(write=False)
    return slot.ravel(), (indices, indptr)


def _csr(slot, pattern, values, n):
    data = np.bincount(slot, weights=values, minlength=pattern[0].size)
    return csr(data, *pattern, (n, n))
