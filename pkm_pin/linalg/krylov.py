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
multi-vector solves and dense BLAS-3 products, and 3-4 cycles converge (1-2 from a
neighbouring pose's shapes, ``start``). The factorisation is a
LAPACK Cholesky: dense ``dpotrf`` for arrays, banded ``dpbtrf`` after a reverse Cuthill-McKee
ordering for sparse matrices with a narrow band, SuperLU otherwise. The start block is fixed
(seeded): the same matrices give the same modes bit for bit in any process.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from pkm_pin.linalg.sparse_kernels import csr, matvecs, transpose

#: converged when ``|S phi_i - mu_i phi_i|_M <= KRYLOV_TOL * mu_i`` for every wanted pair
KRYLOV_TOL = 1e-10
#: ... or ``<= KRYLOV_FLOOR * mu_1``: the round-off floor of the solves scales with the largest
#: ``mu`` (a zero mode's ``1 / sigma``), below which the softer pairs' residuals cannot go
KRYLOV_FLOOR = 1e-13
#: a Krylov column that keeps less than this fraction of its norm when made M-orthogonal to
#: the basis lies in it already (what is left is round-off): it is dropped
DEPENDENT_RTOL = 1e-10
#: cycles before giving up (the caller then uses its fallback solver)
KRYLOV_MAXIT = 12
#: a banded Cholesky is used for sparse ``A`` when its (reverse Cuthill-McKee) half-bandwidth
#: is at most this
BANDED_LIMIT = 96


class NotConverged(RuntimeError):
    """The block Krylov cycles did not converge (the caller falls back)."""


def factorise(K, M, sigma: float):
    """A solver ``x = A^-1 b`` (``b`` (n,) or (n, m)) of ``A = K + sigma M``, symmetric
    positive definite.

    Sparse ``K``, ``M``: the band of ``A`` in the reverse Cuthill-McKee order of ``K``'s pattern
    is summed straight from the entries of ``K`` and ``M``, without forming ``A`` (where each
    entry goes is planned once per pair of patterns: a sweep's poses share it).

    Raises:
        numpy.linalg.LinAlgError: ``A`` is not positive definite (dense or banded Cholesky).
    """
    if not sp.issparse(K):
        c, info = sla.lapack.dpotrf(K + sigma * M, lower=0, clean=0, overwrite_a=1)
        if info:
            raise np.linalg.LinAlgError("A is not positive definite")
        return lambda b: sla.lapack.dpotrs(c, b, lower=0)[0]
    n = K.shape[0]
    p, up, (r, c), slot, bw = _band_plan(K, M)
    v = np.concatenate([K.data, sigma * M.data])[up]
    if bw > BANDED_LIMIT:
        A = sp.csc_matrix((v, (c, r)), shape=(n, n))  # the lower triangle, permuted
        A = (A + sp.triu(A.T, 1)).tocsc()
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0)
        return lambda b: _permuted(lu.solve, b, p)
    ab = np.bincount(slot, weights=v, minlength=(bw + 1) * n)
    cb, info = sla.lapack.dpbtrf(ab.reshape(bw + 1, n), lower=0, overwrite_ab=1)  # upper band
    if info:
        raise np.linalg.LinAlgError("A is not positive definite")
    return lambda b: _permuted(lambda x: sla.lapack.dpbtrs(cb, x, lower=0)[0], b, p)


def _permuted_entries(A, inv):
    """(rows, columns) of a CSC or CSR matrix's stored entries (in the order of ``A.data``),
    renumbered by ``inv`` (``new = inv[old]``)."""
    major = np.repeat(inv, np.diff(A.indptr))
    minor = inv[A.indices]
    return (minor, major) if A.format == "csc" else (major, minor)


def _as_csr(A):
    """The pattern of a square CSC or CSR matrix as CSR (a CSC one through the transpose
    kernel: the arrays of ``A.tocsr()``, without scipy's constructors)."""
    if A.format == "csr":
        return A
    if A.format != "csc":
        return sp.csr_matrix(A)
    return transpose(csr(A.data, A.indices, A.indptr, A.shape[::-1]))


def _permuted(solve, b, p):
    x = np.empty_like(b, dtype=float)
    x[p] = solve(np.asarray(b, float)[p])
    return x


_PLANS: list = []  # [(patterns, plan)], the latest first


def _same_pattern(a, b) -> bool:
    # the sizes first: poses whose round-off leaves a different number of entries (the usual
    # way patterns differ) are told apart without reading the arrays
    return (
        a[0] == b[0]
        and all(x.size == y.size for x, y in zip(a[1:], b[1:]))
        and all(np.array_equal(x, y) for x, y in zip(a[1:], b[1:]))
    )


def _band_plan(K, M):
    """Where the entries of ``K`` and ``M`` go in the band of ``A`` (cached per pair of
    patterns: a sweep's poses share it): ``(p, up, (r, c), slot, bw)`` with ``p`` the reverse
    Cuthill-McKee order of ``K``'s pattern, ``up`` the stored entries of ``[K, M]`` on or above
    the permuted diagonal, ``(r, c)`` their permuted row and column, ``slot`` their place in
    LAPACK's upper band storage and ``bw`` the half-bandwidth. (Patterns are compared, not
    hashed: a comparison is a memcmp, hashing the bytes cost ~60 us a pose.)"""
    key = ((K.format, M.format, K.shape), K.indptr, K.indices, M.indptr, M.indices)
    hit = next((plan for k, plan in _PLANS if _same_pattern(k, key)), None)
    if hit is None:
        from scipy.sparse.csgraph import reverse_cuthill_mckee  # on first use (start-up)

        n = K.shape[0]
        p = reverse_cuthill_mckee(_as_csr(K), symmetric_mode=True)
        inv = np.empty_like(p)
        inv[p] = np.arange(p.size)
        (rK, cK), (rM, cM) = _permuted_entries(K, inv), _permuted_entries(M, inv)
        r, c = np.concatenate([rK, rM]), np.concatenate([cK, cM])
        up = r <= c
        r, c = r[up], c[up]
        bw = int(np.max(c - r, initial=0))
        hit = (p, up, (r, c), (bw - (c - r)) * n + c, bw)
        key = (key[0], *(a.copy() for a in key[1:]))
        _PLANS[:] = [(key, hit)] + _PLANS[:7]
    return hit


def _orthonormal(W, MW, drop: float = 1e-10):
    """M-orthonormal basis of the columns of ``W`` (and ``M`` times it): Cholesky QR of the
    column-scaled Gram matrix (a second pass unless the columns were well conditioned), or
    Stathopoulos & Wu's SVQB when they are (nearly) dependent, which drops those that add less
    than ``drop`` (relative)."""
    for _ in range(2):
        G = W.T @ MW
        d = np.sqrt(np.abs(np.diag(G)))
        if d.min(initial=1.0) > 0:
            c, info = sla.lapack.dpotrf(G / np.outer(d, d), lower=0)
            cmin = np.diag(c).min() if info == 0 else 0.0
            if cmin > 1e-4:  # condition number of the scaled columns below ~1e4
                T = sla.lapack.dtrtri(c, lower=0)[0] / d[:, None]
                W, MW = W @ T, MW @ T
                if cmin > 0.1:  # below ~10: one pass leaves ~eps 1e2 of orthogonality
                    break
                continue
        d[d == 0] = 1.0
        s, U = np.linalg.eigh(G / np.outer(d, d))
        keep = s > drop * max(float(s[-1]), 1e-300)
        T = (U[:, keep] / np.sqrt(s[keep])) / d[:, None]
        W, MW = W @ T, MW @ T
    return W, MW


_STARTS: dict = {}


def _start_block(n: int, b: int) -> np.ndarray:
    """The fixed start block (n, b): seeded normal numbers, drawn once per shape (a copy)."""
    block = _STARTS.get((n, b))
    if block is None:
        if len(_STARTS) >= 8:
            _STARTS.clear()
        block = _STARTS[(n, b)] = np.random.default_rng(0).standard_normal((n, b))
        block.setflags(write=False)
    return block.copy()


def basis_shape(k: int) -> tuple[int, int, int]:
    """Default (keep, block, depth) for ``k`` pairs: a few modes (a map's) converge fastest from
    a block of ``k + 1`` with two Krylov steps and ``2 k + 2`` kept; more modes from half blocks,
    three steps and ``k + 4`` kept (the projected eigenproblem's ``n^3`` then stays small)."""
    return (2 * k + 2, k + 1, 2) if k <= 4 else (k + 4, k // 2 + 1, 3)


def block_krylov_pairs(
    K,
    M,
    k: int,
    sigma: float,
    *,
    keep: int | None = None,
    block: int | None = None,
    depth=None,
    start=None,
):
    """The ``k`` lowest eigenpairs of ``K phi = lambda M phi`` (module doc).

    Args:
        K, M: (n, n) symmetric, ``K + sigma M`` positive definite; arrays or scipy sparse.
        k: number of pairs, ``1 <= k`` and ``keep + block * depth < n``.
        sigma: the shift (1/s^2 units of ``lambda``), > 0.
        keep: Ritz vectors kept from one cycle to the next; block: vectors per Krylov block;
            depth: Krylov blocks added per cycle. Defaults (:func:`basis_shape`): measured on
            the shipped robots and UR5 frames of 144 to 1152 coordinates.
        start: optional (n, j) vectors close to the wanted shapes (a neighbouring pose's): the
            first ``min(j, block - 1)`` columns of the start block, the others the fixed
            seeded ones. Fewer cycles when they are close; the same convergence test either way.

    Returns:
        (lambda (k,) ascending, M-orthonormal shapes (n, k)).

    Raises:
        numpy.linalg.LinAlgError: ``K + sigma M`` is not positive definite.
        NotConverged: no convergence within :data:`KRYLOV_MAXIT` cycles.
    """
    n = K.shape[0]
    p0, b0, d0 = basis_shape(k)
    p, b, depth = keep or p0, block or b0, depth or d0
    if p + b * depth >= n or b > p:
        raise ValueError(f"a basis of {p + b * depth} vectors needs more than {n} coordinates")
    solve = factorise(K, M, sigma)
    Mx = (lambda X: matvecs(M, X)) if sp.issparse(M) else (lambda X: M @ X)
    P = _start_block(n, b)
    if start is not None:  # at least one seeded column stays: a start that spans an invariant
        j = min(start.shape[1], b - 1)  # subspace exactly still grows a Krylov space
        P[:, :j] = start[:, :j]
    P, MP = _orthonormal(P, Mx(P))
    SP = solve(MP)
    W = SP
    width = p + b * depth
    Qa, MQa, SQa = np.empty((n, width)), np.empty((n, width)), np.empty((n, width))
    for _ in range(KRYLOV_MAXIT):
        c = P.shape[1]  # the basis Qa[:, :c], M times it and S times it (the images)
        Qa[:, :c], MQa[:, :c], SQa[:, :c] = P, MP, SP
        for _ in range(depth):
            Q, MQ = Qa[:, :c], MQa[:, :c]
            before = np.linalg.norm(W, axis=0)
            for _ in range(2):
                W = W - Q @ (MQ.T @ W)
            left = np.linalg.norm(W, axis=0) > DEPENDENT_RTOL * before
            if not left.all():  # directions the basis holds already: round-off, not new ones
                W = W[:, left]
            W, MW = _orthonormal(W, Mx(W))
            w = W.shape[1]
            if w == 0:  # the space is invariant: its Ritz pairs are exact
                break
            Qa[:, c : c + w], MQa[:, c : c + w] = W, MW
            W = SQa[:, c : c + w] = solve(MW)
            c += w
        Q, MQ, SQ = Qa[:, :c], MQa[:, :c], SQa[:, :c]
        H = MQ.T @ SQ  # Rayleigh-Ritz on S in the M inner product
        mu, Y, info = sla.lapack.dsyevd(0.5 * (H + H.T), overwrite_a=1)
        if info:
            break  # LAPACK did not converge on the projected problem: the caller falls back
        mu, Y = mu[::-1][:p], Y[:, ::-1][:, :p]
        P, MP, SP = Q @ Y, MQ @ Y, SQ @ Y  # thick restart: images of Ritz vectors for free
        m = max(k, b)
        R = SP[:, :m] - P[:, :m] * mu[:m]
        res = np.sqrt(np.abs(np.einsum("ij,ij->j", R, Mx(R))))
        done = res <= np.maximum(KRYLOV_TOL * mu[:m], KRYLOV_FLOOR * mu[0])
        if done[:k].all():
            # one more inverse iteration (free: the images) takes out the error along stiff
            # modes, which K would amplify: |K phi - lambda M phi| ~ |M r| / mu, not |A r| / mu
            # (Cholesky QR: M-orthonormal to round-off again, each shape moved by ~ the residual)
            V = SP[:, :k] / mu[:k]
            V = _orthonormal(V, Mx(V))[0]
            if V.shape[1] == k:
                return 1.0 / mu[:k] - sigma, V
        # the residuals span the next Krylov block: those of the lowest unconverged pairs
        W = R[:, np.argsort(done, kind="stable")[:b]]
    raise NotConverged(f"no convergence in {KRYLOV_MAXIT} cycles")
