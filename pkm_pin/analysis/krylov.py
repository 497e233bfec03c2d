"""Block shift-invert Krylov eigensolver for the lowest modes of ``K phi = lambda M phi``.

With ``A = K + sigma M`` (``sigma > 0`` small, so a singular ``K`` still factorises) the wanted
modes are the largest eigenvalues ``mu = 1 / (lambda + sigma)`` of ``S = A^-1 M``, which is
self-adjoint in the M inner product. A cycle extends the kept M-orthonormal block ``P`` by
``depth`` Krylov blocks of ``S`` (each M-orthogonalised twice against the basis ``Q``, then
made M-orthonormal by Cholesky QR, or SVQB when dependent), and takes the Ritz pairs of
``Q^T M S Q`` (Rayleigh-Ritz on ``S``: ``mu`` to relative accuracy, like the dense
``dsygvx`` solve, where a Rayleigh quotient of ``K`` would lose digits to the stiff modes).
The next cycle keeps the ``keep`` best Ritz vectors and their images (``S Q Y``: no solve) and
continues from the residuals of the lowest unconverged pairs (thick restart). A pair is
converged when ``|S phi - mu phi|_M <= max(KRYLOV_TOL mu, KRYLOV_FLOOR mu_1)``; the returned
shapes are the images ``S phi / mu`` (one more inverse iteration, free), whose residual in
``K`` is ``~ |M r| / mu`` instead of ``|A r| / mu``.

Against ARPACK (``scipy.sparse.linalg.eigsh``), which applies ``S`` to one vector per
Python-level reverse-communication step (about 80 for 3 modes of the 3T1R), a cycle is a few
multi-vector solves and dense BLAS-3 products, and 3-4 cycles converge. The factorisation is a
LAPACK Cholesky: dense ``dpotrf`` for arrays, banded ``dpbtrf`` after a reverse Cuthill-McKee
ordering for sparse matrices with a narrow band, SuperLU otherwise. The start block is fixed
(seeded): the same matrices give the same modes bit for bit in any process.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.csgraph  # noqa: F401  (sp.csgraph)
import scipy.sparse.linalg as spla

#: converged when ``|S phi_i - mu_i phi_i|_M <= KRYLOV_TOL * mu_i`` for every wanted pair
KRYLOV_TOL = 1e-10
#: ... or ``<= KRYLOV_FLOOR * mu_1``: the round-off floor of the solves scales with the largest
#: ``mu`` (a zero mode's ``1 / sigma``), below which the softer pairs' residuals cannot go
KRYLOV_FLOOR = 1e-13
#: cycles before giving up (the caller then uses its fallback solver)
KRYLOV_MAXIT = 12
#: a banded Cholesky is used for sparse ``A`` when its (reverse Cuthill-McKee) half-bandwidth
#: is at most this
BANDED_LIMIT = 96


class NotConverged(RuntimeError):
    """The block Krylov cycles did not converge (the caller falls back)."""


def factorise(A):
    """A solver ``x = A^-1 b`` (``b`` (n,) or (n, m)) of a symmetric positive definite ``A``.

    Raises:
        numpy.linalg.LinAlgError: ``A`` is not positive definite (dense or banded Cholesky).
    """
    if not sp.issparse(A):
        c, info = sla.lapack.dpotrf(A, lower=0, clean=0)
        if info:
            raise np.linalg.LinAlgError("A is not positive definite")
        return lambda b: sla.lapack.dpotrs(c, b, lower=0)[0]
    A = sp.csr_matrix(A)
    p = sp.csgraph.reverse_cuthill_mckee(A, symmetric_mode=True)
    inv = np.empty_like(p)
    inv[p] = np.arange(p.size)
    coo = A.tocoo()
    r, c = inv[coo.row], inv[coo.col]
    upper = r <= c
    bw = int(np.max(c[upper] - r[upper], initial=0))
    if bw > BANDED_LIMIT:
        lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0)
        return lu.solve
    ab = np.zeros((bw + 1, A.shape[0]))
    ab[bw - (c[upper] - r[upper]), c[upper]] = coo.data[upper]  # LAPACK upper band storage
    cb, info = sla.lapack.dpbtrf(ab, lower=0, overwrite_ab=1)
    if info:
        raise np.linalg.LinAlgError("A is not positive definite")

    def solve(b):
        x = np.empty_like(b, dtype=float)
        x[p] = sla.lapack.dpbtrs(cb, np.asarray(b, float)[p], lower=0)[0]
        return x

    return solve


def _orthonormal(W, MW, drop: float = 1e-10):
    """M-orthonormal basis of the columns of ``W`` (and ``M`` times it): Cholesky QR twice, or
    Stathopoulos & Wu's SVQB when the columns are (nearly) dependent, which drops those that
    add less than ``drop`` (relative)."""
    for _ in range(2):
        G = W.T @ MW
        c, info = sla.lapack.dpotrf(G, lower=0)
        if info == 0 and np.diag(c).min() > 1e-4 * np.sqrt(np.abs(G).max()):
            T = sla.lapack.dtrtri(c, lower=0)[0]
        else:
            d = np.sqrt(np.abs(np.diag(G)))
            d[d == 0] = 1.0
            s, U = np.linalg.eigh(G / np.outer(d, d))
            keep = s > drop * max(float(s[-1]), 1e-300)
            T = (U[:, keep] / np.sqrt(s[keep])) / d[:, None]
        W, MW = W @ T, MW @ T
    return W, MW


def block_krylov_pairs(
    K,
    M,
    k: int,
    sigma: float,
    *,
    keep: int | None = None,
    block: int | None = None,
    depth: int = 2,
):
    """The ``k`` lowest eigenpairs of ``K phi = lambda M phi`` (module doc).

    Args:
        K, M: (n, n) symmetric, ``K + sigma M`` positive definite; arrays or scipy sparse.
        k: number of pairs, ``1 <= k`` and ``keep + block * depth < n``.
        sigma: the shift (1/s^2 units of ``lambda``), > 0.
        keep: Ritz vectors kept from one cycle to the next (default ``2 k + 2``).
        block: vectors per Krylov block (default ``k + 1``).
        depth: Krylov blocks added per cycle.

    Returns:
        (lambda (k,) ascending, M-orthonormal shapes (n, k)).

    Raises:
        numpy.linalg.LinAlgError: ``K + sigma M`` is not positive definite.
        NotConverged: no convergence within :data:`KRYLOV_MAXIT` cycles.
    """
    n = K.shape[0]
    p, b = keep or 2 * k + 2, block or k + 1
    if p + b * depth >= n or b > p:
        raise ValueError(f"a basis of {p + b * depth} vectors needs more than {n} coordinates")
    solve = factorise(K + sigma * M)
    P = np.random.default_rng(0).standard_normal((n, b))
    P, MP = _orthonormal(P, M @ P)
    SP = solve(MP)
    W = SP
    for _ in range(KRYLOV_MAXIT):
        blocks, mblocks, images = [P], [MP], [SP]  # images[j] = S blocks[j]
        for _ in range(depth):
            Q, MQ = np.hstack(blocks), np.hstack(mblocks)
            for _ in range(2):
                W = W - Q @ (MQ.T @ W)
            W, MW = _orthonormal(W, M @ W)
            if W.shape[1] == 0:  # the space is invariant: its Ritz pairs are exact
                break
            blocks.append(W)
            mblocks.append(MW)
            W = solve(MW)
            images.append(W)
        Q, MQ, SQ = np.hstack(blocks), np.hstack(mblocks), np.hstack(images)
        H = MQ.T @ SQ  # Rayleigh-Ritz on S in the M inner product
        mu, Y = np.linalg.eigh(0.5 * (H + H.T))
        mu, Y = mu[::-1][:p], Y[:, ::-1][:, :p]
        P, MP, SP = Q @ Y, MQ @ Y, SQ @ Y  # thick restart: images of Ritz vectors for free
        m = max(k, b)
        R = SP[:, :m] - P[:, :m] * mu[:m]
        res = np.sqrt(np.abs(np.einsum("ij,ij->j", R, M @ R)))
        done = res <= np.maximum(KRYLOV_TOL * mu[:m], KRYLOV_FLOOR * mu[0])
        if done[:k].all():
            # one more inverse iteration (free: the images) takes out the error along stiff
            # modes, which K would amplify: |K phi - lambda M phi| ~ |M r| / mu, not |A r| / mu
            # (Cholesky QR: M-orthonormal to round-off again, each shape moved by ~ the residual)
            V = SP[:, :k] / mu[:k]
            V = _orthonormal(V, M @ V)[0]
            if V.shape[1] == k:
                return 1.0 / mu[:k] - sigma, V
        # the residuals span the next Krylov block: those of the lowest unconverged pairs
        W = R[:, np.argsort(done, kind="stable")[:b]]
    raise NotConverged(f"no convergence in {KRYLOV_MAXIT} cycles")
