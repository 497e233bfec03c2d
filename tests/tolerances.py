"""Tolerances of the tests from the problem, not from one machine's round-off.

A user's CPU runs other BLAS/LAPACK kernels than the machine a test was written on (OpenBLAS
picks Haswell/Zen kernels with fused multiply-add on one CPU, SandyBridge or Nehalem kernels
without it on another), so the last bits of every factorisation differ. A floating-point
tolerance of this suite is therefore one of:

* a **physics or discretisation bound** (a convergence rate, a closed form's truncation, a
  linearisation's second-order term), stated where it is used; or
* a **round-off bound**: a small multiple of ``eps * cond`` of the matrix whose factorisation
  produced the number, computed in the test with the functions below (or stated in a comment
  with how it was measured).

A backward-stable solve of ``A x = b`` has ``|dx| / |x| <= c(n) eps cond(A)`` with a modest
``c(n)``; :data:`FACTOR` is that constant, and the measured errors sit far below the bound
(they are typically ``eps * sqrt(cond)``), so no kernel family gets near it.

Stiffness matrices mix translations (m) and rotations (rad): their raw condition numbers
are dominated by the units. The round-off of a solve with a Cholesky or LU factorisation is
governed by the condition number of the diagonally scaled matrix ``D^-1/2 A D^-1/2``
(van der Sluis: Jacobi scaling is within a factor ``n`` of the best diagonal scaling), which
:func:`cond` uses by default.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

#: unit round-off of float64
EPS = float(np.finfo(float).eps)

#: the modest constant c(n) of a backward-stable solve's bound ``c(n) eps cond``
FACTOR = 10.0


def _dense(A) -> np.ndarray:
    return np.asarray(A.toarray() if sp.issparse(A) else A, dtype=float)


def jacobi_scaled(A) -> np.ndarray:
    """``D^-1/2 A D^-1/2`` with ``D = |diag(A)|`` (entries with a zero diagonal unscaled)."""
    A = _dense(A)
    d = np.abs(np.diag(A)).copy()
    d[d == 0.0] = 1.0
    s = 1.0 / np.sqrt(d)
    return A * s[:, None] * s[None, :]


def cond(A, *, scaled: bool = True) -> float:
    """2-norm condition number of a square matrix (Jacobi-scaled by default, see module doc)."""
    return float(np.linalg.cond(jacobi_scaled(A) if scaled else _dense(A)))


def roundoff(A, *, factor: float = FACTOR, scaled: bool = True) -> float:
    """Relative round-off bound ``factor * eps * cond(A)`` of a solve with ``A`` (1)."""
    return factor * EPS * cond(A, scaled=scaled)


def eig_roundoff(K, M, lam, phi, *, factor: float = FACTOR) -> np.ndarray:
    """Relative round-off bound of computed eigenvalues of the pencil ``(K, M)`` (1), per mode.

    A backward-stable solver returns exact eigenpairs of ``(K + E, M + F)`` with
    ``|E| <= eps |K|``, ``|F| <= eps |M|``; to first order an M-normalised eigenpair
    ``(lambda, phi)`` then moves by ``|d lambda| / lambda <= eps (|K| / lambda + |M|) |phi|^2``.
    The bound holds in any congruent coordinates ``D^-1/2 (.) D^-1/2`` (the eigenvalues do not
    change): it is evaluated with ``D = diag(M)``, where it is tightest for mixed units.

    Args:
        K, M: stiffness (N/m, N m/rad) and mass matrices, (n, n).
        lam: eigenvalues ``w^2`` (rad^2/s^2), (k,), all > 0.
        phi: their M-normalised shapes, (n, k).
        factor: the constant of the backward error.

    Returns:
        ``factor * eps * (|K_s| / lambda + |M_s|) |phi_s|^2`` per mode, (k,).
    """
    Kd, Md = _dense(K), _dense(M)
    d = np.abs(np.diag(Md)).copy()
    d[d == 0.0] = 1.0
    s = np.sqrt(d)
    Ks = Kd / s[:, None] / s[None, :]
    Ms = Md / s[:, None] / s[None, :]
    phis = np.asarray(phi, dtype=float).reshape(len(d), -1) * s[:, None]
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    return factor * EPS * (np.linalg.norm(Ks, 2) / lam + np.linalg.norm(Ms, 2)) * np.sum(
        phis**2, axis=0
    )
