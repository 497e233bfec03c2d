"""The sparse path of the projection ``K_z = T^T K_raw T`` (large models).

Above :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs the raw matrices are CSR and
the map ``x_raw = T z`` of the elimination is built as a sparse matrix from its parts: identity
rows of the tree coordinates, the slave rows ``Ts`` (one master node and a few joint
coordinates each) and, with loops, the loop map ``TL`` (identity plus a few dense slave rows):
``T = T_0 TL``. Two sparse products then cost ``O(nnz)`` instead of the ``O(n^2)`` to
``O(n^3)`` of dense blocks, and the result stays sparse for the condensation and the
eigensolver.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from pkm_pin.linalg.sparse_kernels import csr, matmat, to_csc, transpose

__all__ = ["identity_plus_rows", "project_pair", "sparse_T", "t0_pattern"]


def t0_pattern(master_raw, slave_raw, ts_pattern, n_raw: int):
    """CSR structure of the tree map ``T_0`` (per layout): ``(order, indices, indptr)`` such
    that a pose's values ``[1 ... 1, Ts[ts_pattern]][order]`` are its CSR data (rows, and the
    columns in each row, ascending: what the COO route gave)."""
    n0 = master_raw.size
    r, c = ts_pattern
    rows = np.concatenate([master_raw, slave_raw[r]])
    cols = np.concatenate([np.arange(n0), c])
    order = np.lexsort((cols, rows))
    indptr = np.searchsorted(rows[order], np.arange(n_raw + 1)).astype(np.int32)
    out = (order, cols[order].astype(np.int32), indptr)
    for a in out:
        a.setflags(write=False)
    return out


def sparse_T(el) -> sp.csr_matrix:
    """``T`` (n_raw, n) of an :class:`~pkm_pin.elastic.elimination.Elimination`, CSR."""
    n0 = el.master_raw.size
    r, c = el.plan.ts_pattern  # the slave rows' structural non-zeros (per layout)
    order, indices, indptr = el.plan.t0_csr
    vals = np.concatenate([np.ones(n0), el.Ts[r, c]])[order]
    T0 = csr(vals, indices, indptr, (el.n_raw, n0))
    if el.TL_sparse is None:
        return T0
    return matmat(T0, el.TL_sparse)


def project_pair(T: sp.csr_matrix, K, M) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """``(T^T K T, T^T M T)`` of two sparse symmetric raw matrices (CSR), CSC.

    ``T^T`` is formed once (CSR) for both and all products are CSR times CSR (no format
    conversions inside them), through :mod:`pkm_pin.linalg.sparse_kernels`. (Reading a result's CSR
    arrays as CSC, its transpose, would save the conversion, but the lowest frequencies of a
    stiff model see which triangle carries the round-off: the 3T1R's first frequency moved by
    1e-8.)
    """
    T = T if T.format == "csr" else sp.csr_matrix(T)
    Tt = transpose(T)
    K, M = (to_csc(matmat(Tt, matmat(sp.csr_matrix(A), T))) for A in (K, M))
    return K, M


def identity_plus_rows(X, keep, rows, n: int) -> sp.csr_matrix:
    """The (n, len(keep)) map that is the identity on the rows ``keep`` and ``X`` on the rows
    ``rows`` (both sorted, together ``0..n-1``), CSR from its parts: the loop map ``TL`` and
    the condensation's ``T_s``. Only the non-zeros of ``X`` are stored; no COO detour."""
    nz = X != 0
    counts = np.zeros(n, dtype=np.int64)
    counts[keep] = 1
    counts[rows] = nz.sum(axis=1)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    indices, data = np.empty(indptr[-1], np.int32), np.empty(indptr[-1])
    indices[indptr[keep]], data[indptr[keep]] = np.arange(len(keep)), 1.0
    r, c = np.nonzero(nz)  # row-major: row by row, columns ascending
    first = np.concatenate([[0], np.cumsum(counts[rows])])[:-1]
    at = indptr[rows][r] + np.arange(r.size) - first[r]
    indices[at], data[at] = c, X[r, c]
    return csr(data, indices, indptr, (n, len(keep)))
