"""Elimination of the loop-closure rows: ``z0 = TL z`` (docs/architecture.md §4.3).

Each loop joint gives six rows ``u_B(P) - u_A(P) - H theta = 0`` written in the tree
coordinates ``z0`` (each side's tree terms at the loop point,
:mod:`~pkm_pin.elastic.tree_terms`). Further slaves are chosen: the flexible node of each loop
joint when that is enough, otherwise a rank-revealing QR with column pivoting, which also drops
the redundant rows of over-constrained loops. Then
``z_s = -C_s^+ C_keep z_keep`` and ``TL`` is the identity on the kept coordinates plus those
dense slave rows (0.1-1 % non-zero on the shipped PKMs), kept dense and as a sparse copy.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from pkm_pin.elastic.projection import identity_plus_rows
from pkm_pin.elastic.tree_terms import rows_at
from pkm_pin.linalg.decisions import complement

__all__ = ["RANK_RTOL", "loop_map"]

#: relative tolerance of the rank decision on loop-closure rows
RANK_RTOL = 1e-10


def loop_map(st, plan, z_of_raw, n_z):
    """The loop map of a placed structure.

    Args:
        st: the placed structure; plan: the elimination's per-layout
            :class:`~pkm_pin.elastic.elimination.SplitPlan` (its tree terms and loop rows);
        z_of_raw: (n_raw,) tree column of each raw DOF; n_z: number of tree coordinates.

    Returns:
        (TL (n_z, n_keep) as CSR, kept tree columns (n_keep,), number of redundant loop rows
        dropped).
    """
    C, preferred = _loop_rows(st, plan, z_of_raw)
    slaves, rank = _choose_loop_slaves(C, preferred)
    keep = complement(n_z, slaves)
    # z_s = -C_s^+ C_keep z_keep (consistent: redundant rows are combinations of the others)
    X = _slave_rows(C[:, slaves], C[:, keep])
    return identity_plus_rows(X, keep, slaves, n_z), keep, C.shape[0] - rank


def _loop_rows(st, plan, z_of_raw):
    """The loop-closure rows ``u_B(P) - u_A(P) - H theta`` in ``z0`` (both sides' tree terms
    at the loop point, minus the loop joint's own twists) and the preferred slave columns."""
    C = rows_at(st, plan.terms, plan.loop_rows)
    loops = [(i, c) for i, c in enumerate(st.layout.connections) if c.kind == "loop"]
    preferred = []
    for r, (i, c) in enumerate(loops):
        if c.ndof:
            col = z_of_raw[c.dof0]
            C[6 * r : 6 * r + 6, col : col + c.ndof] -= st.conn_H[i]
        node = c.slave_node
        if z_of_raw[6 * node] >= 0:
            preferred.extend(range(z_of_raw[6 * node], z_of_raw[6 * node] + 6))
    return C, np.array(sorted(set(preferred)), dtype=int)


def _choose_loop_slaves(C, preferred):
    """Independent slave columns of the loop rows and the rank (drops redundant rows).

    The common case is decided on the square block of the preferred columns alone: when it
    has as many columns as ``C`` has rows and its smallest singular value clears the rank
    tolerance computed with ``|C|_F >= s_max(C)`` (a stricter bound than the full test's),
    ``C`` has full row rank and those columns are the slaves — the same decision as the full
    SVD, without it.
    """
    n_rows = C.shape[0]
    if len(preferred) == n_rows and n_rows > 0:
        s_pref = np.linalg.svd(C[:, preferred], compute_uv=False)
        bound = RANK_RTOL * max(float(np.linalg.norm(C)), 1.0) * max(C.shape)
        if s_pref[-1] > bound:
            return preferred, n_rows
    s = np.linalg.svd(C, compute_uv=False)
    tol = RANK_RTOL * max(s[0] if s.size else 0.0, 1.0) * max(C.shape)
    rank = int(np.sum(s > tol))
    if len(preferred) == rank and rank > 0:
        sp_ = np.linalg.svd(C[:, preferred], compute_uv=False)
        if np.sum(sp_ > tol) == rank:
            return preferred, rank
    _, _, piv = sla.qr(C, mode="economic", pivoting=True)
    return np.sort(piv[:rank]), rank


def _slave_rows(Cs, Ck):
    """``X = -Cs^+ Ck``: an LU solve when ``Cs`` is square (full row rank, no redundant
    rows), least squares otherwise (consistent: redundant rows combine the others)."""
    if Cs.shape[0] == Cs.shape[1]:
        return -sla.solve(Cs, Ck, check_finite=False)
    return -np.linalg.lstsq(Cs, Ck, rcond=None)[0]
