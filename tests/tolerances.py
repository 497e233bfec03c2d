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


def shift(K, M) -> float:
    """The eigensolvers' shift ``sigma`` (rad^2/s^2), as :mod:`pkm_pin.analysis.modal` takes
    it: ``SHIFT_RTOL * max(diag K / diag M)`` over the coordinates with mass (1 if none)."""
    from pkm_pin.analysis.modal import SHIFT_RTOL

    dK, dM = np.abs(np.diag(_dense(K))), np.abs(np.diag(_dense(M)))
    massive = dM > 1e-12 * dM.max()
    scale = float(np.max(dK[massive] / dM[massive]))
    return SHIFT_RTOL * scale if scale > 0 else 1.0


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
    return (
        factor
        * EPS
        * (np.linalg.norm(Ks, 2) / lam + np.linalg.norm(Ms, 2))
        * np.sum(phis**2, axis=0)
    )


def ik_floor(robot, q, *, factor: float = FACTOR) -> float:
    """Round-off floor (m, rad) of the IKP residuals (max abs) of a robot at ``q``.

    The IKP polishes once within its ``tol`` (1e-12): from there Newton's step (quadratic)
    leaves only the round-off of evaluating the residual and of the update ``q + dq``. Each of
    the ``nq`` joint transforms rounds the positions by ~``eps R`` (``R`` the farthest frame
    from the origin, m) and the update by ``eps |q|`` (rad, times the lever ``R``), so the
    floor is ``factor * eps * nq * R * (1 + |q|_max)``.
    """
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    R = max(float(np.linalg.norm(f.translation)) for f in data.oMf)
    return factor * EPS * robot.model.nq * R * (1.0 + float(np.abs(q).max()))


def modes_roundoff(K, M, lam, phi, *, factor: float = FACTOR) -> np.ndarray:
    """Relative round-off bound of eigenvalues from pkm_pin's dense eigensolver, per mode.

    The dense solver (``pkm_pin.analysis.modal``) is a shift-invert: it solves
    ``M phi = mu (K + sigma M) phi`` for the largest ``mu = 1 / (lambda + sigma)``. LAPACK's
    tridiagonal eigensolve is normwise backward stable, so every ``mu`` is off by up to
    ``~eps mu_max``, ``mu_max = 1 / (lambda_1 + sigma)`` of the lowest mode: ``lambda_k``
    relatively by ``eps (lambda_k + sigma)^2 / (lambda_k (lambda_1 + sigma))``, which grows
    with the mode. :func:`eig_roundoff` assumes a backward error ``|F| <= eps |M|`` that this
    reduction does not keep (measured: high torsion modes of a beam 300 times above it), so
    the bound is the sum of both.

    Args:
        K, M: stiffness and mass matrices, (n, n).
        lam: eigenvalues ``w^2`` (rad^2/s^2), (k,), all > 0, the lowest mode among them.
        phi: their M-normalised shapes, (n, k).
        factor: the constant of the backward error.

    Returns:
        ``eig_roundoff + factor * eps * (lambda + sigma)^2 / (lambda (lambda_1 + sigma))``,
        (k,); ``sigma`` as the solver takes it (``SHIFT_RTOL * max(diag K / diag M)`` over the
        coordinates with mass).
    """
    sigma = shift(K, M)
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    lam1 = max(float(lam.min()), 0.0)
    lost = factor * EPS * (lam + sigma) ** 2 / (lam * (lam1 + sigma))
    return eig_roundoff(K, M, lam, phi, factor=factor) + lost


def solver_rtol(modes) -> np.ndarray:
    """(k,) relative bound on the computed ``w^2`` from the eigensolver's stopping test.

    The dense LAPACK solve runs to round-off (:func:`eig_roundoff`): 0. The sparse block Krylov
    solver (:mod:`pkm_pin.linalg.krylov`) stops at ``|S phi - mu phi|_M <= max(KRYLOV_TOL mu,
    KRYLOV_FLOOR mu_1)`` with ``mu = 1 / (w^2 + sigma)`` (sigma the package's shift): a Ritz
    value of that residual is within it of an eigenvalue of the self-adjoint ``S``, so ``w^2``
    is within ``(w^2 + sigma) max(KRYLOV_TOL, KRYLOV_FLOOR mu_1 / mu)``. (ARPACK, its fallback,
    runs to machine precision.) The same bound over the relative gap bounds the shape's angle.
    """
    from pkm_pin.linalg.krylov import KRYLOV_FLOOR, KRYLOV_TOL

    w2 = np.asarray(modes.eigenvalues, dtype=float)
    if modes.solver != "sparse":
        return np.zeros_like(w2)
    sigma = shift(modes.model.K, modes.model.M)
    mu = 1.0 / (w2 + sigma)
    rel_mu = np.maximum(KRYLOV_TOL, KRYLOV_FLOOR * mu.max() / mu)
    with np.errstate(divide="ignore"):
        return np.where(w2 > 0, rel_mu * (w2 + sigma) / w2, np.inf)


def w2_roundoff(modes) -> np.ndarray:
    """(k,) relative bound on the computed ``w^2`` of a :class:`pkm_pin.Modes`, per mode: the
    dense or sparse shift-invert's round-off (:func:`modes_roundoff`) plus the sparse solver's
    stopping test (:func:`solver_rtol`); 0 for the zero modes (reported as exactly 0).

    With zero modes the largest ``mu`` is ``1 / sigma`` (not ``1 / (lambda_1 + sigma)``): the
    shift term is added again with ``lambda_1 = 0``. Half of it bounds a frequency.
    """

    m, nz = modes.model, modes.n_zero
    lam, phi = modes.eigenvalues[nz:], modes.shapes[:, nz:]
    b = np.zeros(modes.count)
    if lam.size == 0:
        return b
    b[nz:] = modes_roundoff(m.K, m.M, lam, phi) + solver_rtol(modes)[nz:]
    if nz:
        sigma = shift(m.K, m.M)
        b[nz:] += FACTOR * EPS * (lam + sigma) ** 2 / (lam * sigma)
    return b


def force_roundoff(model, x, *, factor: float = FACTOR) -> float:
    """Bound (N, or N m per m of lever) on the round-off of the section forces ``K_e x_e`` of
    displacements ``x`` that a backward-stable solve returned.

    The solve's residual ``r = f - K x`` is at most ``factor eps |K| |x|`` entry by entry
    (whatever ``cond K``); in equilibrium a cut carries the loads beyond it plus the residuals
    there, and each ``K_e x_e`` is evaluated with ``eps |K_e| |x_e|`` of its own: the sum of
    ``|K_e| |x_e|`` over every element, times ``factor eps``, bounds both. A moment adds the
    lever, at most the structure's span (:func:`span`): multiply by ``1 + span``.
    """
    from pkm_pin.elastic.assembly import element_matrices

    lay = model.layout
    Ke, _ = element_matrices(model.structure, model.mass)
    dofs = (6 * lay.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
    xe = np.abs(np.asarray(x, float)[dofs])
    return factor * EPS * float(np.einsum("nij,nj->", np.abs(Ke), xe))


def span(model) -> float:
    """The largest distance between two nodes of the model (m)."""
    p = model.structure.nodes
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
