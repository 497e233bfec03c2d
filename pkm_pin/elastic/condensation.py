"""Static condensation of the seed's joint coordinates and joint nodes (seed §4.1-4.3).

With ``z = [m; s]``, minimising the strain energy over ``s`` gives ``s = -K_ss^-1 K_sm m`` and
``K_c = K_mm - K_ms K_ss^-1 K_sm``; the same map carries the mass (Guyan reduction,
``M_c = T_s^T M T_s`` with ``T_s = [I; -K_ss^-1 K_sm]``). Cases a), b), c) of the seed are
this condensation applied to one joint: exact in statics, an upper bound on frequencies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from pkm_pin.elastic.projection import identity_plus_rows, project_pair
from pkm_pin.errors import MechanismError
from pkm_pin.linalg.decisions import complement, lu_solve, zero_stiffness
from pkm_pin.linalg.sparse_kernels import csr_columns, matmat, transpose

CONDENSATIONS = ("cammarata", "none")


@dataclass(frozen=True)
class Condensation:
    """Static condensation of the system ``K z = f`` onto the kept coordinates ``m``.

    ``z[keep] = m``, ``z[cond] = X m`` with ``X = -K_ss^-1 K_sm``.

    Attributes:
        n: number of coordinates of ``z``.
        keep: indices of ``z`` kept; cond: indices condensed.
        X: (n_s, n_keep) condensation map.
        lu: LU factors of ``K_ss`` (for load recovery), or None when nothing is condensed.
        Ksm: (n_s, n_keep) coupling block, or None.
    """

    n: int
    keep: np.ndarray
    cond: np.ndarray
    X: np.ndarray | None
    lu: tuple | None
    Ksm: np.ndarray | None

    def apply(self, m):
        """``z = T_s m`` of (n_keep,) or (n_keep, k) kept coordinates."""
        if self.lu is None:
            return np.asarray(m)
        m = np.asarray(m, float)
        z = np.zeros((self.n,) + m.shape[1:])
        z[self.keep] = m
        z[self.cond] = self.X @ m
        return z

    @property
    def Ts(self) -> np.ndarray:
        """The map ``T_s`` as a dense (n, n_keep) matrix."""
        return self.apply(np.eye(self.keep.size))

    def reduce_load(self, f):
        """Condensed load ``f_m - K_ms K_ss^-1 f_s`` of (n, ...) loads."""
        f = np.asarray(f, float)
        if self.lu is None:
            return f
        return f[self.keep] - self.Ksm.T @ lu_solve(self.lu, f[self.cond])

    def recover(self, um, f):
        """Full ``z`` from the kept solution and the load: ``s = K_ss^-1 (f_s - K_sm m)``."""
        if self.lu is None:
            return np.asarray(um)
        z = np.zeros((self.n,) + np.shape(um)[1:])
        z[self.keep] = um
        z[self.cond] = lu_solve(self.lu, np.asarray(f, float)[self.cond] - self.Ksm @ um)
        return z


def condense(K: np.ndarray, M: np.ndarray, cond: np.ndarray, names=None):
    """Condense the coordinates ``cond`` of the dense pair (K, M).

    ``K_c = K_mm + K_ms X``, ``M_c = M_mm + M_ms X + X^T M_sm + X^T M_ss X`` with
    ``X = -K_ss^-1 K_sm`` (block form: O(n^2 n_s) instead of two n^3 products).

    Args:
        K, M: (n, n) symmetric stiffness and mass in the independent coordinates.
        cond: indices to condense (joint coordinates and joint nodes).
        names: optional labels of the coordinates, for error messages.

    Returns:
        (K_c, M_c, Condensation).

    Raises:
        MechanismError: ``K_ss`` is singular (a condensed coordinate has no stiffness).
    """
    n = K.shape[0]
    cond = np.asarray(cond, dtype=int)
    if cond.size == 0:
        return K, M, Condensation(n, np.arange(n), cond, None, None, None)
    cond = np.unique(cond)
    keep = complement(n, cond)
    if sp.issparse(K):
        raise TypeError("sparse matrices are condensed as they are projected: condense_sparse")
    tail = cond[0] == keep.size and cond[-1] == n - 1  # joint coordinates come last in z
    blk = (
        (
            (lambda A: A[keep.size :, keep.size :]),
            (lambda A: A[keep.size :, : keep.size]),
            (lambda A: A[: keep.size, : keep.size]),
        )
        if tail
        else (
            (lambda A: A[np.ix_(cond, cond)]),
            (lambda A: A[np.ix_(cond, keep)]),
            (lambda A: A[np.ix_(keep, keep)]),
        )
    )
    ss, sm, mm = blk
    Kss = ss(K)
    Ksm = sm(K)
    lu = _factor(Kss, cond, names)
    X = -lu_solve(lu, Ksm)
    Kc = Ksm.T @ X
    Kc += mm(K)
    # M_c = M_mm + X^T W + W^T X with W = M_sm + M_ss X / 2: one rank-2s product
    W = sm(M) + 0.5 * (ss(M) @ X)
    Mc = np.hstack([X.T, W.T]) @ np.vstack([W, X])
    Mc += mm(M)
    return Kc, Mc, Condensation(n, keep, cond, X, lu, Ksm)


def _factor(Kss, cond, names):
    """LU factors of ``K_ss``, refused with the mechanism named when it is singular."""
    w, V = np.linalg.eigh(Kss)
    if zero_stiffness(w)[0]:
        bad = cond[np.argmax(np.abs(V[:, 0]))]
        label = names[bad] if names is not None else str(bad)
        raise MechanismError(
            f"cannot condense: the condensed coordinates have a zero-stiffness "
            f"direction (largest in {label}); use condensation='none'",
            V[:, :1],
        )
    return sla.lu_factor(Kss, check_finite=False)


def condense_sparse(T, K_raw, M_raw, cond: np.ndarray, names=None):
    """Project and condense sparse raw matrices in one: ``T_c^T K_raw T_c`` with
    ``T_c = T T_s`` (the elimination's map followed by the condensation's).

    Only the columns ``K_z[:, cond] = T^T K_raw T[:, cond]`` of the projected stiffness are
    formed, for ``X = -K_ss^-1 K_sm`` (``K_ss`` a few joint coordinates and joint nodes,
    factorised densely); ``T_s = [I; X]`` is exactly zero outside the columns that the
    condensed coordinates touch, so the result keeps the sparsity of ``K_mm`` plus the
    couplings through each condensed joint. Same matrices as :func:`condense` of the projected
    pair (``T_s^T K_z T_s = K_mm + K_ms X`` since ``K_sm + K_ss X = 0``), without the
    sub-matrices of ``K_z`` and ``M_z``.

    Args:
        T: (n_raw, n) CSR map of the elimination; K_raw, M_raw: (n_raw, n_raw) CSR.
        cond: indices of ``z`` to condense; names: optional labels of ``z`` (error messages).

    Returns:
        (K_c, M_c, Condensation), the matrices CSC.
    """
    n = T.shape[1]
    cond = np.unique(np.asarray(cond, dtype=int))
    if cond.size == 0:
        c = Condensation(n, np.arange(n), cond, None, None, None)
        return (*project_pair(T, K_raw, M_raw), c)
    keep = complement(n, cond)
    # K_z[:, cond] = T^T (K_raw T[:, cond]), formed as its transpose (T[:, cond]^T K_raw) T
    KTc = transpose(matmat(K_raw, csr_columns(T, cond)))
    Kzc = matmat(KTc, T).toarray().T
    Ksm = Kzc[keep].T
    lu = _factor(Kzc[cond], cond, names)
    # X is exactly zero outside each joint's neighbours (~1 % of it): solved only for the
    # columns of K_sm that are not zero (215 of 342 on the 3T1R), only its non-zeros kept
    X = np.zeros_like(Ksm)
    cols = np.flatnonzero(np.any(Ksm != 0, axis=0))
    X[:, cols] = -lu_solve(lu, Ksm[:, cols])
    Tt = matmat(T, identity_plus_rows(X, keep, cond, n))
    c = Condensation(n, keep, cond, X, lu, Ksm)
    return (*project_pair(Tt, K_raw, M_raw), c)
