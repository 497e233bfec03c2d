"""Sparse products of a pose through scipy's public operators, with int32 indices.

A 3T1R pose projects and condenses its raw matrices in about ten sparse products and format
conversions of a few hundred rows each. They go through scipy's public API only (``@``,
``.tocsc()``, the CSR/CSC constructors): an earlier version called scipy's private kernels
(``scipy.sparse._sparsetools``) and built matrices by writing their private attributes, for
about half the cost of these calls, which a scipy release may break. The functions keep the
names the pipeline calls (:func:`csr`, :func:`matmat`, ...), so a faster plan of the package's
own can replace them in one place.

Matrices are scipy CSR / CSC with ``int32`` indices (a pose's sizes are far below 2^31).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["csc", "csr", "csr_columns", "matmat", "matvecs", "to_csc", "transpose"]

_I = np.int32


def csr(data, indices, indptr, shape) -> sp.csr_matrix:
    """A CSR matrix of valid arrays (``indptr[-1] == len(data)``), int32 indices."""
    return sp.csr_matrix(
        (data, np.asarray(indices, _I), np.asarray(indptr, _I)), shape=tuple(shape)
    )


def csc(data, indices, indptr, shape) -> sp.csc_matrix:
    """A CSC matrix of valid arrays (as :func:`csr`)."""
    return sp.csc_matrix(
        (data, np.asarray(indices, _I), np.asarray(indptr, _I)), shape=tuple(shape)
    )


def matmat(A, B) -> sp.csr_matrix:
    """``A @ B`` as CSR (row indices unsorted, as scipy leaves them).

    Raises:
        ValueError: the shapes do not match.
    """
    if A.shape[1] != B.shape[0]:
        raise ValueError(f"matmat: shapes {A.shape} and {B.shape} do not match")
    return sp.csr_matrix(A @ B)


def matvecs(A, X: np.ndarray) -> np.ndarray:
    """``A @ X`` of a sparse matrix and a dense (n,) or (n, k) array."""
    if A.shape[1] != np.shape(X)[0]:
        raise ValueError(f"matvecs: shapes {A.shape} and {np.shape(X)} do not match")
    return A @ X


def to_csc(A) -> sp.csc_matrix:
    """``A.tocsc()`` (sorted row indices)."""
    return A.tocsc()


def transpose(A) -> sp.csr_matrix:
    """``A.T.tocsr()``: the transpose as CSR (sorted column indices)."""
    return A.T.tocsr()


def csr_columns(A, cols: np.ndarray) -> sp.csr_matrix:
    """The columns ``cols`` (sorted, distinct) of a sparse matrix as CSR, renumbered
    ``0..len-1``, with each row's entries in ``A``'s CSR order (the values are ``A``'s)."""
    A = A if A.format == "csr" else sp.csr_matrix(A)
    where = np.full(A.shape[1], -1, dtype=_I)
    where[cols] = np.arange(len(cols), dtype=_I)
    pos = where[A.indices]
    hit = pos >= 0
    before = np.concatenate([[0], np.cumsum(hit)])  # hits before each stored entry
    indptr = before[A.indptr].astype(_I)
    return csr(A.data[hit], pos[hit], indptr, (A.shape[0], len(cols)))
