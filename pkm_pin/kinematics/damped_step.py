"""The damped least-squares step of the IKP's Levenberg-Marquardt
(:mod:`pkm_pin.kinematics.solver`): ``dq = -(J^T J + lam I)^+ J^T r``, by Cholesky while
``J^T J`` is well conditioned, else by the truncated SVD (minimum norm). Units: those of the
residual ``r`` (m, rad) and of ``J`` (per rad or m of the configuration).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CHOLESKY_RCOND", "POWER_STEPS", "SVD_CUTOFF", "DampedStep"]

#: the damped step is solved by Cholesky of ``J^T J + lam I`` while the reciprocal condition
#: number (LAPACK 1-norm estimate) of ``J^T J`` exceeds this, else by the truncated SVD
CHOLESKY_RCOND = 1e-10
#: singular values below this times s_max are dropped from the step (SVD path)
SVD_CUTOFF = 1e-12
#: power steps from the previous iterate's top eigenvector of J^T J that give s_max^2
POWER_STEPS = 2


class DampedStep:
    """The LM step ``dq = -(J^T J + lam I)^+ J^T r``, ``lam = mu s_max^2``, for one (J, r) and
    any number of ``mu`` (the trial steps of one iterate share it).

    Cholesky (LAPACK ``potrf``/``potrs``) while ``J^T J`` is well conditioned
    (:data:`CHOLESKY_RCOND`): then every singular value is far above the SVD's cut-off and
    both give the same step to round-off (relative error <= eps cond(J)^2); ``s_max^2`` is
    then the top eigenvalue of ``J^T J`` (LAPACK ``syevr``, or, given the top eigenvector
    ``v`` of the previous iterate of the same solve, :data:`POWER_STEPS` power steps from it:
    a Rayleigh quotient, below s_max^2 by ~ (s_2 / s_1)^(4 POWER_STEPS) |dv|^2). Near a
    singular pose, the SVD ``J = U S V^T``: ``dq = -V diag(s / (s^2 + lam)) U^T r``, singular
    values below :data:`SVD_CUTOFF` s_max dropped (minimum norm).
    """

    __slots__ = ("J", "r", "A", "g", "smax2", "svd", "v", "U")

    def __init__(self, J: np.ndarray, r: np.ndarray, v: np.ndarray | None = None):
        self.J, self.r, self.svd, self.v = J, r, None, None
        self.A = A = J.T @ J
        lapack = _lapack()
        n = A.shape[0]
        chol, info = lapack.dpotrf(A) if n else (A, 1)
        if info == 0 and lapack.dpocon(chol, lapack.dlange("1", A))[0] > CHOLESKY_RCOND:
            self.g = J.T @ r
            if v is None:
                w, z = lapack.dsyevr(A, range="I", il=n, iu=n)[:2]
                self.smax2, self.v = float(w[0]), z[:, 0]
            else:
                for _ in range(POWER_STEPS):
                    w = A @ v
                    v = w / np.sqrt(w @ w)
                self.smax2, self.v = float(v @ (A @ v)), v
        else:
            self._use_svd()

    def _use_svd(self) -> None:
        self.U, s, Vt = np.linalg.svd(self.J, full_matrices=False)
        self.svd = (s, Vt, self.U.T @ self.r)
        self.smax2 = float(s[0] ** 2) if s.size else 1.0
        self.v = Vt[0] if s.size else None

    def with_residual(self, r: np.ndarray) -> DampedStep:
        """The same Jacobian (its factorisation and s_max^2) for another residual: the chord
        step ``-(J^T J + lam I)^+ J^T r``."""
        new = object.__new__(DampedStep)
        new.J, new.r, new.A, new.smax2, new.v, new.svd = self.J, r, self.A, self.smax2, self.v, None
        if self.svd is None:
            new.g = self.J.T @ r
        else:
            new.U, (s, Vt, _) = self.U, self.svd
            new.svd = (s, Vt, self.U.T @ r)
        return new

    def __call__(self, mu: float) -> np.ndarray:
        lam = mu * self.smax2
        if self.svd is None:
            lapack = _lapack()
            A = self.A.copy()
            A.flat[:: A.shape[0] + 1] += lam
            chol, info = lapack.dpotrf(A, overwrite_a=1)
            if info == 0:
                return -lapack.dpotrs(chol, self.g)[0]
            self._use_svd()  # not positive definite in floating point: the SVD decides
        s, Vt, Ur = self.svd
        keep = s > SVD_CUTOFF * (s[0] if s.size else 1.0)
        return -Vt.T @ (np.where(keep, s / (s**2 + lam), 0.0) * Ur)


def _lapack():
    """scipy's LAPACK wrappers (imported on first use: not at package import)."""
    global _LAPACK
    if _LAPACK is None:
        from scipy.linalg import lapack

        _LAPACK = lapack
    return _LAPACK


_LAPACK = None
