"""Elimination of the joint constraints: ``x = T z`` (DESIGN §4.3).

Every joint gives six rows ``u_B(P) - u_A(P) - H theta = 0`` with ``u_X(P) = G(P - x_X) u_X``.
Along the spanning tree the slave node of each connection is written in its master side
(exact and sparse: ``u_s = G(x_m - x_s) u_m +/- G(P - x_s)^{-1} H theta``, seed eq. 9, 13).
Loop-closure rows, written in the tree masters, are eliminated by choosing further slaves:
the flexible node of each loop joint when that is enough, otherwise a rank-revealing QR with
column pivoting, which also drops the redundant rows of over-constrained loops. Clamped (world)
nodes are zero. ``z`` holds the remaining nodal arrays and joint coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .connections import G_one
from .structure import Structure

_EYE = np.eye(6)
_EYE.setflags(write=False)

#: relative tolerance of the rank decision on loop-closure rows
RANK_RTOL = 1e-10


@dataclass(frozen=True)
class Elimination:
    """Result of the constraint elimination at one pose.

    Attributes:
        T: (n_raw, n_z) CSR map from independent coordinates to raw DOFs.
        z_of_raw: (n_raw,) column of each raw DOF that stayed independent, -1 otherwise.
        n_redundant: number of redundant loop-closure rows dropped (over-constrained loops).
    """

    T: sp.csr_matrix
    z_of_raw: np.ndarray
    n_redundant: int

    @property
    def n(self) -> int:
        return self.T.shape[1]


def _master_columns(st: Structure):
    lay = st.layout
    slave_nodes = {c.slave_node for c in lay.connections if c.kind != "loop"}
    z_of_raw = -np.ones(lay.n_raw, dtype=int)
    col = 0
    for k in range(lay.n_nodes):
        if not lay.clamped[k] and k not in slave_nodes:
            z_of_raw[6 * k:6 * k + 6] = np.arange(col, col + 6)
            col += 6
    for c in lay.connections:
        z_of_raw[c.theta] = np.arange(col, col + c.ndof)
        col += c.ndof
    return z_of_raw, col


def _tree_expressions(st: Structure, z_of_raw):
    """Each node's displacement as {first z column: (6, w) block}; clamped nodes are {}."""
    lay = st.layout
    by_slave = {c.slave_node: (i, c) for i, c in enumerate(lay.connections) if c.kind != "loop"}
    expr = {}

    def of(k):
        if k in expr:
            return expr[k]
        if lay.clamped[k]:
            e = {}
        elif k not in by_slave:
            e = {int(z_of_raw[6 * k]): _EYE}
        else:
            i, c = by_slave[k]
            m = c.master_node
            P = st.conn_P[i]
            Ginv = G_one(st.nodes[k] - P)  # G(P - x_s)^-1 = G(x_s - P)
            A = G_one(st.nodes[k] - st.nodes[m])  # G(x_s - x_m)
            em = of(m)
            e = {col: (A if blk is _EYE else A @ blk) for col, blk in em.items()}
            if c.ndof:
                sign = 1.0 if c.slave == "b" else -1.0
                e[int(z_of_raw[c.dof0])] = sign * (Ginv @ st.conn_H[i])
        expr[k] = e
        return e

    for k in range(lay.n_nodes):
        of(k)
    return expr


def _coo(expr, st, z_of_raw, n_z):
    rows, cols, vals = [], [], []
    for k, e in expr.items():
        for col, blk in e.items():
            w = blk.shape[1]
            rows.append(np.repeat(6 * k + np.arange(6), w))
            cols.append(np.tile(col + np.arange(w), 6))
            vals.append(blk.ravel())
    for c in st.layout.connections:
        if c.ndof:
            rows.append(c.theta)
            cols.append(z_of_raw[c.theta])
            vals.append(np.ones(c.ndof))
    if not rows:
        return sp.csr_matrix((st.layout.n_raw, n_z))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(st.layout.n_raw, n_z))


def _point_rows(st, expr, node, P, n_z, out, sign):
    G = G_one(P - st.nodes[node])
    for col, blk in expr[node].items():
        out[:, col:col + blk.shape[1]] += sign * (G @ blk)


def _loop_rows(st, expr, z_of_raw, n_z):
    loops = [(i, c) for i, c in enumerate(st.layout.connections) if c.kind == "loop"]
    C = np.zeros((6 * len(loops), n_z))
    preferred = []
    for r, (i, c) in enumerate(loops):
        blk = C[6 * r:6 * r + 6]
        _point_rows(st, expr, c.node_b, st.conn_P[i], n_z, blk, 1.0)
        _point_rows(st, expr, c.node_a, st.conn_P[i], n_z, blk, -1.0)
        if c.ndof:
            blk[:, z_of_raw[c.dof0]:z_of_raw[c.dof0] + c.ndof] -= st.conn_H[i]
        node = c.slave_node
        if z_of_raw[6 * node] >= 0:
            preferred.extend(range(z_of_raw[6 * node], z_of_raw[6 * node] + 6))
    return C, np.array(sorted(set(preferred)), dtype=int)


def _choose_loop_slaves(C, preferred):
    """Independent slave columns of the loop rows and the rank (drops redundant rows)."""
    s = np.linalg.svd(C, compute_uv=False)
    tol = RANK_RTOL * max(s[0] if s.size else 0.0, 1.0) * max(C.shape)
    rank = int(np.sum(s > tol))
    if len(preferred) == rank and rank > 0:
        sp_ = np.linalg.svd(C[:, preferred], compute_uv=False)
        if np.sum(sp_ > tol) == rank:
            return preferred, rank
    _, _, piv = sla.qr(C, mode="economic", pivoting=True)
    return np.sort(piv[:rank]), rank


def eliminate(st: Structure) -> Elimination:
    """Eliminate every joint constraint of the placed structure.

    Args:
        st: the structure at one pose.

    Returns:
        The :class:`Elimination` (``x_raw = T z``).
    """
    z_of_raw, n_z = _master_columns(st)
    expr = _tree_expressions(st, z_of_raw)
    T = _coo(expr, st, z_of_raw, n_z)
    if not any(c.kind == "loop" for c in st.layout.connections):
        return Elimination(T, z_of_raw, 0)
    C, preferred = _loop_rows(st, expr, z_of_raw, n_z)
    slaves, rank = _choose_loop_slaves(C, preferred)
    keep = np.setdiff1d(np.arange(n_z), slaves)
    # z_s = -C_s^+ C_keep z_keep (consistent: redundant rows are combinations of the others)
    X = -np.linalg.lstsq(C[:, slaves], C[:, keep], rcond=None)[0]
    TL = np.zeros((n_z, keep.size))
    TL[keep, np.arange(keep.size)] = 1.0
    TL[slaves] = X
    TL[np.abs(TL) < 1e-14 * max(1.0, np.abs(X).max(initial=0.0))] = 0.0
    new = -np.ones(n_z, dtype=int)
    new[keep] = np.arange(keep.size)
    z2 = np.where(z_of_raw >= 0, new[np.maximum(z_of_raw, 0)], -1)
    return Elimination((T @ sp.csr_matrix(TL)).tocsr(), z2, C.shape[0] - rank)
