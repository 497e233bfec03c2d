"""Sparse products of a pose through scipy's own C kernels, without its Python layer.

A 3T1R pose projects and condenses its raw matrices in about ten sparse products and format
conversions of a few hundred rows each. scipy's C kernels (``csr_matmat``, ``csr_tocsc``) take
~20-40 us of each; the Python around them (index-dtype checks, format conversions, the
validating constructor) as much again. These functions call the same kernels on the same
arrays in the same order, so the results are bit for bit those of the ``@`` and ``.tocsc()``
they replace (tests/test_sparse_kernels.py), at about half the cost.

Matrices are scipy CSR / CSC with ``int32`` indices (a pose's sizes are far below 2^31).
The kernels come from ``scipy.sparse._sparsetools``, scipy's private extension module, stable
since scipy 0.14; if a scipy release moves it, the public operators are used instead
(:data:`KERNELS` is False, also when the kernels fail a check of each of them at import)
with the same results. Operands the kernels do not take as they are (not CSR, not float64)
go through scipy's operators too. Results are wrapped without scipy's validating
constructor (~10 us each, twenty times a pose) by :func:`csr` and :func:`csc`, which set the
attributes that constructor sets; that they are the same attributes is checked when this
module loads, and the constructor is used if not (:data:`FAST_WRAP`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

try:
    from scipy.sparse._sparsetools import (
        csc_matvecs,
        csr_matmat,
        csr_matmat_maxnnz,
        csr_matvecs,
        csr_tocsc,
    )

    KERNELS = True
except ImportError:  # pragma: no cover - a scipy that moved its kernels
    KERNELS = False

__all__ = [
    "FAST_WRAP",
    "KERNELS",
    "csc",
    "csr",
    "csr_columns",
    "matmat",
    "matvecs",
    "to_csc",
    "transpose",
]

_I = np.int32


def _ix(a) -> np.ndarray:
    return np.asarray(a, dtype=_I)


def _wrap(cls, data, indices, indptr, shape):
    A = cls.__new__(cls)
    A._shape, A.maxprint = shape, _MAXPRINT
    A.indices, A.indptr, A.data = indices, indptr, data
    return A


def _kernels_work() -> bool:
    """Whether the kernels, called as this module calls them, give scipy's own results (a
    product, its pattern bound, a conversion, both multi-vector products)."""
    if not KERNELS:  # pragma: no cover
        return False
    try:
        A = sp.csr_matrix(np.array([[1.0, 0.0, 2.0], [0.0, 3.0, 0.0]]))
        B = sp.csr_matrix(np.array([[0.0, 1.0], [4.0, 0.0], [5.0, 6.0]]))
        nnz = int(csr_matmat_maxnnz(2, 2, A.indptr, A.indices, B.indptr, B.indices))
        ip, ix, d = np.empty(3, _I), np.empty(nnz, _I), np.empty(nnz)
        csr_matmat(2, 2, A.indptr, A.indices, A.data, B.indptr, B.indices, B.data, ip, ix, d)
        ok = np.array_equal(
            sp.csr_matrix((d[: ip[-1]], ix[: ip[-1]], ip), shape=(2, 2)).toarray(),
            (A @ B).toarray(),
        )
        cp, ci, cd = np.empty(4, _I), np.empty(A.nnz, _I), np.empty(A.nnz)
        csr_tocsc(2, 3, A.indptr, A.indices, A.data, cp, ci, cd)
        ok = ok and np.array_equal(sp.csc_matrix((cd, ci, cp), shape=(2, 3)).toarray(), A.toarray())
        X = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
        for kernel, C in ((csr_matvecs, A), (csc_matvecs, A.tocsc())):
            out = np.zeros((2, 2))
            kernel(2, 3, 2, C.indptr, C.indices, C.data, X.ravel(), out.ravel())
            ok = ok and np.array_equal(out, A.toarray() @ X)
        return bool(ok)
    except Exception:  # pragma: no cover - a scipy whose kernels changed their signature
        return False


def _probe() -> tuple[bool, int]:
    """Whether :func:`_wrap` builds what scipy's constructor builds (same attributes)."""
    args = (np.ones(2), np.array([0, 1], _I), np.array([0, 1, 2], _I))
    try:
        ref = [cls(args, shape=(2, 2)) for cls in (sp.csr_matrix, sp.csc_matrix)]
        fast = [_wrap(type(r), *args, (2, 2)) for r in ref]
        ok = all(vars(a).keys() == vars(b).keys() for a, b in zip(ref, fast))
        ok = ok and all((a != b).nnz == 0 for a, b in zip(ref, fast))
        return ok, ref[0].maxprint
    except Exception:  # pragma: no cover - a scipy whose matrices are built differently
        return False, 50


_MAXPRINT = 50
FAST_WRAP, _MAXPRINT = _probe()
KERNELS = _kernels_work()


def csr(data, indices, indptr, shape) -> sp.csr_matrix:
    """A CSR matrix of valid arrays (indices int32, ``indptr[-1] == len(data)``), unchecked."""
    if not FAST_WRAP:  # pragma: no cover
        return sp.csr_matrix((data, indices, indptr), shape=shape)
    return _wrap(sp.csr_matrix, data, _ix(indices), _ix(indptr), tuple(shape))


def csc(data, indices, indptr, shape) -> sp.csc_matrix:
    """A CSC matrix of valid arrays (as :func:`csr`), unchecked."""
    if not FAST_WRAP:  # pragma: no cover
        return sp.csc_matrix((data, indices, indptr), shape=shape)
    return _wrap(sp.csc_matrix, data, _ix(indices), _ix(indptr), tuple(shape))


_IMAX = np.iinfo(_I).max


def _direct(*mats) -> bool:
    """Whether the kernels take these matrices as they are: CSR, float64 values, int32-sized.
    Anything else goes through scipy's own operators (same results, scipy's checks)."""
    return KERNELS and all(
        A.format == "csr" and A.data.dtype == np.float64 and A.nnz < _IMAX for A in mats
    )


def matmat(A, B) -> sp.csr_matrix:
    """``A @ B`` as CSR (row indices unsorted, as scipy leaves them); CSR float64 operands go
    straight to the kernel, any other sparse operands through ``(A @ B).tocsr()``.

    Raises:
        ValueError: the shapes do not match.
    """
    if A.shape[1] != B.shape[0]:
        raise ValueError(f"matmat: shapes {A.shape} and {B.shape} do not match")
    if not _direct(A, B):
        return sp.csr_matrix(A @ B)
    m, n = A.shape[0], B.shape[1]
    ap, ai, bp, bi = _ix(A.indptr), _ix(A.indices), _ix(B.indptr), _ix(B.indices)
    nnz = int(csr_matmat_maxnnz(m, n, ap, ai, bp, bi))
    if nnz >= _IMAX:  # pragma: no cover - far beyond a pose's size
        return sp.csr_matrix(A @ B)
    indptr, indices, data = np.empty(m + 1, _I), np.empty(nnz, _I), np.empty(nnz)
    csr_matmat(m, n, ap, ai, A.data, bp, bi, B.data, indptr, indices, data)
    k = int(indptr[-1])
    return csr(data[:k], indices[:k], indptr, (m, n))


def matvecs(A, X: np.ndarray) -> np.ndarray:
    """``A @ X`` of a sparse matrix and a dense (n,) or (n, k) array (CSR or CSC float64
    matrices straight to the kernel)."""
    fmt = A.format
    real = np.asarray(X).dtype.kind in "fiub"  # complex loads go through scipy (complex out)
    if not (KERNELS and real and fmt in ("csr", "csc") and A.data.dtype == np.float64):
        return A @ X
    if A.shape[1] != X.shape[0]:
        raise ValueError(f"matvecs: shapes {A.shape} and {X.shape} do not match")
    X = np.ascontiguousarray(X, dtype=float)
    k = X.shape[1] if X.ndim == 2 else 1
    out = np.zeros((A.shape[0], k))
    kernel = csr_matvecs if fmt == "csr" else csc_matvecs
    kernel(A.shape[0], A.shape[1], k, A.indptr, A.indices, A.data, X.ravel(), out.ravel())
    return out if X.ndim == 2 else out[:, 0]


def to_csc(A) -> sp.csc_matrix:
    """``A.tocsc()`` (sorted row indices); CSR float64 straight to the kernel."""
    if not _direct(A):
        return A.tocsc()
    m, n = A.shape
    indptr, indices, data = np.empty(n + 1, _I), np.empty(A.nnz, _I), np.empty(A.nnz)
    csr_tocsc(m, n, _ix(A.indptr), _ix(A.indices), A.data, indptr, indices, data)
    out = csc(data, indices, indptr, (m, n))
    out.has_sorted_indices = True
    return out


def transpose(A) -> sp.csr_matrix:
    """``A.T.tocsr()``: the transpose as CSR (sorted column indices)."""
    if not _direct(A):
        return A.T.tocsr()
    C = to_csc(A)
    out = csr(C.data, C.indices, C.indptr, A.shape[::-1])
    out.has_sorted_indices = True
    return out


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
