"""Elimination of the joint constraints: ``x = T z`` (docs/architecture.md §4.3).

Every joint gives six rows ``u_B(P) - u_A(P) - H theta = 0`` with ``u_X(P) = G(P - x_X) u_X``.
Along the spanning tree the slave node of each connection is written in its master side
(exact and sparse: ``u_s = G(x_m - x_s) u_m +/- G(P - x_s)^{-1} H theta``, seed eq. 9, 13).
Loop-closure rows, written in the tree masters, are eliminated by choosing further slaves:
the flexible node of each loop joint when that is enough, otherwise a rank-revealing QR with
column pivoting, which also drops the redundant rows of over-constrained loops. Clamped (world)
nodes are zero. ``z`` holds the remaining nodal arrays and joint coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from pkm_pin.elastic.assembly import DENSE_ASSEMBLY
from pkm_pin.elastic.loop_map import loop_map
from pkm_pin.elastic.projection import sparse_T, t0_pattern
from pkm_pin.elastic.structure import Structure
from pkm_pin.elastic.tree_terms import RowPlan, TreeTerms, row_plan, rows_at, tree_terms
from pkm_pin.linalg.sparse_kernels import matvecs


@dataclass(frozen=True)
class Elimination:
    """Result of the constraint elimination at one pose: ``x_raw = T z``.

    ``T`` is kept split: raw DOFs that stayed independent map one-to-one on the tree
    coordinates ``z0`` (``x[master_raw] = z0``), slave nodes are dense rows
    (``x[slave_raw] = Ts z0``), clamped nodes are zero, and loop closures add
    ``z0 = TL z``. Products with ``T`` use this split (a few dense rows instead of a sparse
    matrix product), which is what makes a pose cheap; above
    :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs (:attr:`sparse`) they use the
    sparse ``T`` the model is projected with. Which of the two runs is decided when the
    elimination is made: the lazily evaluated parts (:attr:`Ts`, :attr:`TL`, :attr:`T`) are
    per-pose caches, and reading one never changes the arithmetic of another call.

    Attributes:
        n_raw: number of raw DOFs.
        z_of_raw: (n_raw,) column of ``z`` of each raw DOF that stayed independent, else -1.
        master_raw: (n_z0,) raw DOF of each tree coordinate.
        slave_raw: (n_s,) raw DOFs of the slave nodes; :attr:`Ts` their rows.
        TL_sparse: (n_z0, n_z) loop-closure map (CSR), or None without loops; :attr:`TL` is
            the same map dense.
        n_redundant: number of redundant loop-closure rows dropped (over-constrained loops).
        plan: the per-layout :class:`SplitPlan` (which slave rows fold into their master,
            which are held by the ground, and the renumbering :attr:`SplitPlan.order`).
        structure: the placed structure the rows are evaluated on.
        sparse: :meth:`apply` and :meth:`restrict` go through the sparse :attr:`T` (one
            product; the path of a model assembled sparse) instead of the split rows.
    """

    n_raw: int
    z_of_raw: np.ndarray
    master_raw: np.ndarray
    slave_raw: np.ndarray
    TL_sparse: sp.csr_matrix | None
    n_redundant: int
    plan: SplitPlan
    structure: Structure = field(repr=False)
    sparse: bool = False

    @cached_property
    def Ts(self) -> np.ndarray:
        """(n_s, n_z0) rows of the slave nodes, ``x[slave_raw] = Ts z0``: evaluated on first
        use (a dense pose whose slave rows all fold into their masters, a serial arm's locked
        joints, projects without them); the same rows whenever they are read."""
        plan = self.plan
        return rows_at(self.structure, plan.terms, plan.ts_rows, plan.slave_raw.size)

    @property
    def n(self) -> int:
        return self.master_raw.size if self.TL_sparse is None else self.TL_sparse.shape[1]

    @cached_property
    def TL(self) -> np.ndarray | None:
        """The loop map as a dense array (built on first use: the dense projection's), or None
        without loops."""
        return None if self.TL_sparse is None else self.TL_sparse.toarray()

    def apply(self, z):
        """Raw DOFs ``x = T z`` of (n,) or (n, k) coordinates (the path of :attr:`sparse`,
        whatever was read before)."""
        z = np.asarray(z, float)
        if self.sparse:  # large models: the sparse map (built on first use), one product
            return matvecs(self.T, z)
        z0 = z if self.TL_sparse is None else self.TL_sparse @ z
        x = np.zeros((self.n_raw,) + z.shape[1:])
        x[self.master_raw] = z0
        x[self.slave_raw] = self.Ts @ z0
        return x

    def restrict(self, f):
        """Generalized load ``T^T f`` of (n_raw,) or (n_raw, k) raw loads (the path of
        :attr:`sparse`, as :meth:`apply`)."""
        f = np.asarray(f, float)
        if self.sparse:  # as in apply
            return self.T.T @ f
        f0 = f[self.master_raw] + self.Ts.T @ f[self.slave_raw]
        return f0 if self.TL_sparse is None else self.TL_sparse.T @ f0

    @property
    def order(self) -> np.ndarray:
        """(n_raw,) renumbering of the raw DOFs for :meth:`project_ordered` (see
        :class:`SplitPlan`)."""
        return self.plan.order

    def _combine(self, Amm, Ams, Ass, Ts) -> np.ndarray:
        """``Amm + Ams Ts + Ts^T Ams^T + Ts^T Ass Ts`` (then the loop map), dense result."""
        K = np.array(Amm, dtype=float)
        X = Ams @ Ts
        K += X
        K += X.T
        K += Ts.T @ (Ass @ Ts)  # symmetric to round-off: A is, and the products keep it
        return self._loop_project(K)

    def _loop_project(self, K) -> np.ndarray:
        """``TL^T K TL`` of a dense (n_z0, n_z0) matrix (large models take the sparse path of
        :mod:`pkm_pin.elastic.projection` instead)."""
        return K if self.TL is None else self.TL.T @ K @ self.TL

    def project_ordered(self, A) -> np.ndarray:
        """Dense ``T^T A T`` of a dense symmetric matrix assembled in :attr:`order`."""
        keep = self.plan.keep_rows
        nm, ns = self.master_raw.size, keep.size
        if not ns:  # every slave row folded or held: the assembled matrix is the answer
            return self._loop_project(A[:nm, :nm])
        return self._combine(
            A[:nm, :nm], A[:nm, nm : nm + ns], A[nm : nm + ns, nm : nm + ns], self.Ts[keep]
        )

    @cached_property
    def T(self) -> sp.csr_matrix:
        """The map ``T`` as a sparse matrix (n_raw, n), built from its parts."""
        return sparse_T(self)


def _master_columns(st: Structure):
    """(z_of_raw, n_z) of the tree elimination (per layout)."""
    return st.layout.plans.once("columns", lambda: _columns(st.layout))


def _columns(lay):
    slave_nodes = {c.slave_node for c in lay.connections if c.kind != "loop"}
    z_of_raw = -np.ones(lay.n_raw, dtype=int)
    col = 0
    for k in range(lay.n_nodes):
        if not lay.clamped[k] and k not in slave_nodes:
            z_of_raw[6 * k : 6 * k + 6] = np.arange(col, col + 6)
            col += 6
    for c in lay.connections:
        z_of_raw[c.theta] = np.arange(col, col + c.ndof)
        col += c.ndof
    z_of_raw.setflags(write=False)
    return z_of_raw, col


#: pinocchio joints whose motion keeps the joint point fixed (no translational subspace)
_ROTATIONAL = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
    "JointModelSpherical",
    "JointModelSphericalZYX",
)


@dataclass(frozen=True)
class SplitPlan:
    """Per-layout structure of the tree elimination (decided once, valid at every pose).

    Attributes:
        master_raw: (n_z0,) raw DOF of each tree coordinate.
        slaves: slave node indices; slave_raw: their raw DOFs (6 per node).
        fold: (n_s,) slave rows that copy one master DOF at every pose: a locked joint that
            cannot translate, with both nodes at the joint point (``u_s = u_m``).
        zero: (n_s,) slave rows that are identically zero (held by the ground, no coordinate).
        keep_rows: indices of the other slave rows (the ones multiplied by ``Ts``).
        order: (n_raw,) renumbering for :meth:`Elimination.project_ordered`: tree coordinates
            first, then the kept slave rows; folded rows share their master's number; clamped
            and zero rows are -1 (dropped).
        ts_pattern: (rows, cols) of the structural non-zeros of ``Ts`` (each slave node's
            blocks: the same at every pose), so the sparse ``T`` gathers them without a scan;
            t0_csr: the CSR structure of the tree map (:func:`~.projection.t0_pattern`).
        terms: every node's :class:`~pkm_pin.elastic.tree_terms.TreeTerms`.
        ts_rows: where the slave nodes' terms go in ``Ts``; loop_rows: where the loop nodes'
            terms go in the loop-closure rows (None without loops).
    """

    master_raw: np.ndarray
    slaves: tuple
    slave_raw: np.ndarray
    fold: np.ndarray
    zero: np.ndarray
    keep_rows: np.ndarray
    order: np.ndarray
    ts_pattern: tuple
    t0_csr: tuple
    terms: TreeTerms
    ts_rows: RowPlan
    loop_rows: RowPlan | None


def _cannot_translate(model, c) -> bool:
    return c.kind == "fixed" or (
        c.kind == "joint" and all(model.joints[k].shortname() in _ROTATIONAL for k in c.chain)
    )


def _plan(st, z_of_raw, n_z) -> SplitPlan:
    lay = st.layout
    terms = tree_terms(lay, z_of_raw)
    model = lay.robot.model
    master_raw = np.empty(n_z, dtype=int)
    ok = z_of_raw >= 0
    master_raw[z_of_raw[ok]] = np.flatnonzero(ok)
    slaves = tuple(k for k in range(lay.n_nodes) if not lay.clamped[k] and z_of_raw[6 * k] < 0)
    slave_raw = (6 * np.array(slaves, dtype=int)[:, None] + np.arange(6)).ravel()
    by_slave = {c.slave_node: (i, c) for i, c in enumerate(lay.connections) if c.kind != "loop"}
    fold, zero, src = np.zeros(len(slaves), bool), np.zeros(len(slaves), bool), {}
    for i, k in enumerate(slaves):
        ci, c = by_slave[k]
        m, P = c.master_node, st.conn_P[ci]
        tol = 1e-12 * (1.0 + np.abs(P).max())
        zero[i] = not terms.of(k)  # no column at all: clamped master, no joint coordinate
        fold[i] = (
            c.ndof == 0
            and not lay.clamped[m]
            and z_of_raw[6 * m] >= 0
            and _cannot_translate(model, c)
            and np.linalg.norm(st.nodes[k] - P) <= tol
            and np.linalg.norm(st.nodes[m] - P) <= tol
        )
        if fold[i]:
            src[k] = m
    fold6, zero6 = np.repeat(fold, 6), np.repeat(zero, 6)
    keep_rows = np.flatnonzero(~fold6 & ~zero6)
    nm = master_raw.size
    order = np.full(lay.n_raw, -1)
    order[master_raw] = np.arange(nm)
    order[slave_raw[keep_rows]] = nm + np.arange(keep_rows.size)
    for k, m in src.items():
        order[6 * k : 6 * k + 6] = order[6 * m : 6 * m + 6]
    ts_rows = row_plan(terms, [(6 * i, k, k, -1, 1.0) for i, k in enumerate(slaves)], n_z)
    flat = np.unique(ts_rows.dst)
    pattern = (flat // n_z, flat % n_z)
    loops = [(i, c) for i, c in enumerate(lay.connections) if c.kind == "loop"]
    groups = [(6 * r, c.node_b, -1, i, 1.0) for r, (i, c) in enumerate(loops)]
    groups += [(6 * r, c.node_a, -1, i, -1.0) for r, (i, c) in enumerate(loops)]
    loop_rows = row_plan(terms, groups, n_z) if loops else None
    for a in (fold6, zero6, keep_rows, order, master_raw, slave_raw, *pattern):
        a.setflags(write=False)
    return SplitPlan(
        master_raw,
        slaves,
        slave_raw,
        fold6,
        zero6,
        keep_rows,
        order,
        pattern,
        t0_pattern(master_raw, slave_raw, pattern, lay.n_raw),
        terms,
        ts_rows,
        loop_rows,
    )


def _split_plan(st, z_of_raw, n_z) -> SplitPlan:
    """The per-layout plan of the tree elimination."""
    return st.layout.plans.once("split", lambda: _plan(st, z_of_raw, n_z))


def eliminate(st: Structure) -> Elimination:
    """Eliminate every joint constraint of the placed structure.

    Args:
        st: the structure at one pose.

    Returns:
        The :class:`Elimination` (``x_raw = T z``); :attr:`~Elimination.sparse` above
        :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs, as the model's assembly.
    """
    lay = st.layout
    z_of_raw, n_z = _master_columns(st)
    plan = _split_plan(st, z_of_raw, n_z)
    master_raw, slave_raw = plan.master_raw, plan.slave_raw
    big = lay.n_raw > DENSE_ASSEMBLY
    if not any(c.kind == "loop" for c in lay.connections):
        return Elimination(lay.n_raw, z_of_raw, master_raw, slave_raw, None, 0, plan, st, big)
    TLs, keep, n_red = loop_map(st, plan, z_of_raw, n_z)
    new = -np.ones(n_z, dtype=int)
    new[keep] = np.arange(keep.size)
    z2 = np.where(z_of_raw >= 0, new[np.maximum(z_of_raw, 0)], -1)
    return Elimination(lay.n_raw, z2, master_raw, slave_raw, TLs, n_red, plan, st, big)
