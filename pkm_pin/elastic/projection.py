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

__all__ = ["sparse_T", "project_sparse"]


def sparse_T(el) -> sp.csr_matrix:
    """``T`` (n_raw, n) of an :class:`~pkm_pin.elastic.elimination.Elimination`, CSR."""
    n0 = el.master_raw.size
    r, c = el.plan.ts_pattern  # the slave rows' structural non-zeros (per layout)
    rows = np.concatenate([el.master_raw, el.slave_raw[r]])
    cols = np.concatenate([np.arange(n0), c])
    vals = np.concatenate([np.ones(n0), el.Ts[r, c]])
    T0 = sp.csr_matrix((vals, (rows, cols)), shape=(el.n_raw, n0))
    if el.TL_sparse is None:
        return T0
    return (T0 @ el.TL_sparse).tocsr()


def project_sparse(T: sp.csr_matrix, A) -> sp.csc_matrix:
    """``T^T A T`` of a sparse symmetric raw matrix, CSC (symmetric to round-off)."""
    return (T.T @ (sp.csr_matrix(A) @ T)).tocsc()
