"""Linear-algebra decisions shared by the elastic layer and the analyses, written once.

* :func:`zero_stiffness` / :func:`stiffness_null_space`: which directions of a symmetric
  positive semi-definite stiffness carry no strain energy (a mechanism, a free body): the
  eigenvalues ``lambda <= ZERO_STIFFNESS_RTOL * lambda_max`` of ``K`` itself;
* :func:`zero_modes`: which eigenpairs of ``K phi = w^2 M phi`` are zero modes: ``w^2`` at
  the round-off level of ``phi^T K phi``, ``w^2 < ZERO_MODE_RTOL (|K|_max |phi|^2 + sigma)``
  (``sigma`` the eigensolver's shift);
* :func:`m_normalise`: mass-normalised shapes, ``phi^T M phi = 1``;
* :func:`dense`: a stiffness or mass as an array (large models keep them sparse);
* :func:`complement`: the indices of ``0..n-1`` not in a set (``setdiff1d`` without its sort);
* :func:`shape_signs`: the deterministic sign of mode shapes (largest component positive, ties
  broken by position);
* :func:`lu_solve`: a solve with LU factors, LAPACK straight.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = [
    "SIGN_TIE_RTOL",
    "ZERO_GAP",
    "ZERO_MODE_RTOL",
    "ZERO_STIFFNESS_RTOL",
    "complement",
    "dense",
    "lu_solve",
    "m_normalise",
    "shape_signs",
    "stiffness_null_space",
    "zero_modes",
    "zero_stiffness",
]

#: an eigenvalue of K below this fraction of its largest one is a zero-stiffness direction
ZERO_STIFFNESS_RTOL = 1e-12
#: components of a shape within this fraction of its largest one tie for deciding its sign
SIGN_TIE_RTOL = 1e-6
#: a mode is a zero mode when its strain energy is at the round-off level of K (1e3 epsilons)
ZERO_MODE_RTOL = 1e3 * np.finfo(float).eps


#: a zero mode's w2 is below this share of the lowest elastic mode's (1e-4 in frequency)
ZERO_GAP = 1e-8


def zero_stiffness(w: np.ndarray) -> np.ndarray:
    """Mask of the zero-stiffness eigenvalues among the ascending eigenvalues ``w`` of ``K``."""
    return w <= ZERO_STIFFNESS_RTOL * max(abs(float(w[-1])), 1e-300)


def stiffness_null_space(K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and the (n, k) zero-stiffness directions of a dense symmetric K."""
    w, V = np.linalg.eigh(K)
    return w, V[:, zero_stiffness(w)]


def zero_modes(w2: np.ndarray, V: np.ndarray, kmax: float, sigma: float) -> np.ndarray:
    """Mask of the zero modes among eigenpairs ``(w2, V)`` of ``(K, M)`` found with shift
    ``sigma``: ``w2 < rtol (K_max |v|^2 + sigma)``, ``kmax`` the largest diagonal entry of
    ``K`` (its largest entry: ``K`` is positive semi-definite), and ``|w2|`` below
    :data:`ZERO_GAP` times the lowest mode that is not (when every one is under the bound,
    all are: the caller solves more modes to find an elastic one).

    The first test alone is a norm bound: with stiffnesses spread over ~1e13 (a UR5 link of
    100 elements: ``E A / h`` against its bending) it exceeds the lowest real modes, 55 Hz
    ones came out as zero. Computed zero modes sit far lower than the bound (1e-6 rad^2/s^2
    and below on the free-flying robots, 1e-11 of their first elastic mode), so a zero mode
    must also be separated from the elastic ones by the gap.
    """
    bound = w2 < ZERO_MODE_RTOL * (max(kmax, 1e-300) * np.einsum("ik,ik->k", V, V) + sigma)
    rest = w2[~bound]
    if not rest.size:
        return bound
    return bound & (np.abs(w2) < ZERO_GAP * float(rest.min()))


def m_normalise(V: np.ndarray, M) -> np.ndarray:
    """Columns of ``V`` scaled so that ``v^T M v = 1`` (M dense or sparse)."""
    return V * (1.0 / np.sqrt(np.einsum("ik,ik->k", V, M @ V)))


def dense(A) -> np.ndarray:
    """``A`` as a dense array (a scipy sparse matrix is expanded, an array passed through)."""
    return A.toarray() if hasattr(A, "toarray") else np.asarray(A)


def complement(n: int, idx) -> np.ndarray:
    """Sorted indices of ``range(n)`` not in ``idx`` (what ``np.setdiff1d(np.arange(n), idx)``
    gives, by a mask: a few microseconds instead of two sorts)."""
    mask = np.ones(n, bool)
    mask[np.asarray(idx, dtype=int)] = False
    return np.flatnonzero(mask)


def shape_signs(flat: np.ndarray) -> np.ndarray:
    """(k,) signs that make each row of ``flat`` (k, n) start positive at its largest component.

    Components within :data:`SIGN_TIE_RTOL` of the largest magnitude tie, and the first of them
    decides: a symmetric machine has mirror-equal components, among which round-off alone would
    otherwise pick (and flip the shape between two builds that differ at 1e-16).
    """
    a = np.abs(flat)
    top = a.max(axis=1, initial=0.0)
    first = np.argmax(a >= (1.0 - SIGN_TIE_RTOL) * top[:, None], axis=1)
    sgn = np.sign(flat[np.arange(flat.shape[0]), first])
    sgn[sgn == 0] = 1.0
    return sgn


def lu_solve(lu, b) -> np.ndarray:
    """``A^-1 b`` from :func:`scipy.linalg.lu_factor`'s factors of ``A``: LAPACK's ``dgetrs``,
    which ``scipy.linalg.lu_solve`` calls, without its wrapper (~80 us around a 20 us solve of
    a pose's condensation)."""
    x, info = sla.lapack.dgetrs(lu[0], lu[1], b)
    if info:
        raise ValueError(f"dgetrs: illegal value in argument {-info}")
    return x
