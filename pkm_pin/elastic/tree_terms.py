"""Every node's displacement along the spanning tree as a sum of rigid-offset terms.

Along the tree a slave node is written in its master side, ``u_s = G(x_s - x_m) u_m +/-
G(x_s - P) H theta`` (seed eq. 9, 13). Since offsets compose, ``G(a) G(b) = G(a + b)``, the
chain unrolls: the displacement of node ``k`` is

    u_k = sum_t G(x_k - p_t) B_t z[cols_t]

over its terms ``t``: one per tree master ``r`` above it (``p_t = x_r``, ``B_t = I``, the six
columns of ``r``) and one per joint between them (``p_t = P`` the joint point, ``B_t = +/- H``,
the joint's coordinates; + when the node is on the joint's ``b`` side). Which terms a node has
is topology (:func:`tree_terms`, once per layout); a pose only evaluates ``G(a - p_t) B_t`` for
all terms at once (:func:`term_blocks`) and scatters them into the slave rows ``Ts`` or the
loop-closure rows. Rows of a point ``a`` of node ``k`` (a loop joint's point) are the same
terms at ``a``: ``G(a - x_k) G(x_k - p_t) = G(a - p_t)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.geometry import G_batch

__all__ = ["RowPlan", "TreeTerms", "row_plan", "rows_at", "term_blocks", "tree_terms"]


@dataclass(frozen=True)
class TreeTerms:
    """The terms of every node (per layout).

    Attributes:
        start: (n_nodes + 1,) the terms of node ``k`` are ``start[k]:start[k + 1]``.
        col: (nt,) first column of ``z`` of each term; width: (nt,) its number of columns.
        ref_node: (nt,) the tree master of an identity term, else -1.
        conn: (nt,) the connection of a joint term, else -1; sign: (nt,) +1 or -1.
        width_max: the widest term (6, or a joint's coordinate count if larger).
    """

    start: np.ndarray
    col: np.ndarray
    width: np.ndarray
    ref_node: np.ndarray
    conn: np.ndarray
    sign: np.ndarray
    width_max: int

    def of(self, k: int) -> range:
        """Indices of node ``k``'s terms."""
        return range(int(self.start[k]), int(self.start[k + 1]))


def tree_terms(layout, z_of_raw) -> TreeTerms:
    """The terms of every node of a layout (``z_of_raw``: the tree column of each raw DOF)."""
    by_slave = {c.slave_node: (i, c) for i, c in enumerate(layout.connections) if c.kind != "loop"}
    terms: dict[int, list] = {}

    def of(k):  # (col, width, ref_node, conn, sign) of node k, masters first
        if k in terms:
            return terms[k]
        if layout.clamped[k]:
            t = []
        elif k not in by_slave:
            t = [(int(z_of_raw[6 * k]), 6, k, -1, 1.0)]
        else:
            i, c = by_slave[k]
            t = list(of(c.master_node))
            if c.ndof:
                t.append((int(z_of_raw[c.dof0]), c.ndof, -1, i, 1.0 if c.slave == "b" else -1.0))
        terms[k] = t
        return t

    rows = [of(k) for k in range(layout.n_nodes)]
    flat = [t for r in rows for t in r]
    cols = np.array([t[0] for t in flat], dtype=int).reshape(-1)
    width = np.array([t[1] for t in flat], dtype=int).reshape(-1)
    out = TreeTerms(
        np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(int),
        cols,
        width,
        np.array([t[2] for t in flat], dtype=int).reshape(-1),
        np.array([t[3] for t in flat], dtype=int).reshape(-1),
        np.array([t[4] for t in flat], dtype=float).reshape(-1),
        max(6, int(width.max(initial=6))),
    )
    for a in (out.start, out.col, out.width, out.ref_node, out.conn, out.sign):
        a.setflags(write=False)
    return out


@dataclass(frozen=True)
class RowPlan:
    """Where terms go in a dense block of rows (per layout): six rows per group, each group the
    terms of one node evaluated at one point (the node itself, or a connection's point) and
    scaled by +/-1; entries of several terms at one place add.

    Attributes:
        idx: (m,) term of each instance; node: (m,) node whose point it is evaluated at, or -1;
        conn: (m,) connection whose point it is evaluated at, or -1; scale: (m,) +/-1.
        src, dst: flat positions in the (m, 6, width_max) blocks and in the output.
        shape: (rows, columns) of the output.
    """

    idx: np.ndarray
    node: np.ndarray
    conn: np.ndarray
    scale: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    shape: tuple


def row_plan(terms: TreeTerms, groups, n_cols: int) -> RowPlan:
    """The :class:`RowPlan` of ``groups``: (first output row, node, point node or -1, point
    connection or -1, scale) per group of six rows."""
    w = terms.width_max
    idx, node, conn, scale, src, dst = [], [], [], [], [], []
    rows = 0
    for row0, k, at_node, at_conn, sc in groups:
        rows = max(rows, row0 + 6)
        for t in terms.of(k):
            m = len(idx)
            idx.append(t)
            node.append(at_node)
            conn.append(at_conn)
            scale.append(sc)
            a, b = np.meshgrid(np.arange(6), np.arange(terms.width[t]), indexing="ij")
            src.append((m * 6 * w + a * w + b).ravel())
            dst.append(((row0 + a) * n_cols + terms.col[t] + b).ravel())
    cat = (lambda x: np.concatenate(x)) if src else (lambda x: np.zeros(0, int))
    plan = RowPlan(
        np.array(idx, dtype=int),
        np.array(node, dtype=int),
        np.array(conn, dtype=int),
        np.array(scale, dtype=float),
        cat(src),
        cat(dst),
        (rows, n_cols),
    )
    for x in (plan.idx, plan.node, plan.conn, plan.scale, plan.src, plan.dst):
        x.setflags(write=False)
    return plan


def rows_at(st, terms: TreeTerms, plan: RowPlan, n_rows: int | None = None) -> np.ndarray:
    """The dense rows of a :class:`RowPlan` at the pose of ``st`` ((n_rows or plan rows,
    columns))."""
    n_rows = plan.shape[0] if n_rows is None else n_rows
    at = st.nodes[np.maximum(plan.node, 0)]
    on_conn = plan.node < 0
    at[on_conn] = st.conn_P[plan.conn[on_conn]]
    blocks = term_blocks(st, terms, plan.idx, at) * plan.scale[:, None, None]
    size = n_rows * plan.shape[1]
    out = np.bincount(plan.dst, blocks.ravel()[plan.src], minlength=size)
    return out.reshape(n_rows, plan.shape[1])


def term_blocks(st, terms: TreeTerms, idx: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``G(a - p_t) B_t`` of the terms ``idx`` at the points ``at`` (len(idx), 3): an array
    (len(idx), 6, width_max) whose first ``width[t]`` columns are the block."""
    ref, conn = terms.ref_node[idx], terms.conn[idx]
    eye = ref >= 0
    p = st.nodes[np.maximum(ref, 0)]
    p[~eye] = st.conn_P[conn[~eye]]
    Gt = G_batch(at - p)
    w = terms.width_max
    out = np.zeros((idx.size, 6, w))
    out[eye, :, :6] = Gt[eye]
    j = np.flatnonzero(~eye)
    if j.size:
        H = np.zeros((len(st.conn_H), 6, w))  # every connection's joint twists, padded
        for i, h in enumerate(st.conn_H):
            H[i, :, : h.shape[1]] = h
        out[j] = Gt[j] @ (H[conn[j]] * terms.sign[idx[j], None, None])
    return out
