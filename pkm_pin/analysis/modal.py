"""Natural frequencies and mode shapes: ``(K - w^2 M) phi = 0`` (seed eq. 50, homogeneous part).

The eigensolver is chosen by size: dense LAPACK (``dsygvx`` on ``M phi = mu (K + sigma M) phi``,
only the wanted eigenpairs) below :data:`DENSE_LIMIT` coordinates, sparse shift-invert around a
small negative shift (so mechanisms with ``K`` singular still factorise) above: the block
Krylov solver of :mod:`~pkm_pin.linalg.krylov`, ARPACK's Lanczos (``eigsh``) when that one
cannot be used or does not converge. ``K`` and ``M`` may be dense arrays or scipy sparse
matrices (large models). Shapes
are M-orthonormal (``phi^T M phi = I``) with a deterministic sign (the largest nodal component
positive). Zero-frequency (mechanism or free-body) modes are reported as such.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from pkm_pin._blas import limited_blas
from pkm_pin.elastic.model import ElasticModel
from pkm_pin.errors import PkmPinError, SpecError, require
from pkm_pin.linalg.decisions import ZERO_MODE_RTOL, dense, m_normalise, shape_signs, zero_modes
from pkm_pin.linalg.krylov import NotConverged, basis_shape, block_krylov_pairs
from pkm_pin.options import check_choice, check_count

#: dense eigensolver up to this many coordinates (measured crossover, see benchmarks/)
DENSE_LIMIT = 250
#: zero (mechanism / rigid-body) modes: :func:`pkm_pin.linalg.decisions.zero_modes`
ZERO_RTOL = ZERO_MODE_RTOL
SOLVERS = ("auto", "dense", "sparse")

#: shift of the shift-invert solves, relative to max(diag K / diag M)
SHIFT_RTOL = 1e-9
#: a shift-invert eigenvalue mu below this fraction of the largest is a massless direction
MASSLESS_RTOL = 1e-14
#: the sparse solver falls back on the dense one up to this many coordinates
DENSE_FALLBACK = 4000


@dataclass(frozen=True)
class Modes:
    """Lowest natural modes of an elastic model.

    The shapes are worked out on first access (a sweep that reads only frequencies does not
    pay for them): :attr:`shapes` and :attr:`nodal`.

    Attributes:
        frequencies_hz: (k,) natural frequencies (Hz), ascending; zero modes are 0.
        eigenvalues: (k,) ``w^2`` (rad^2/s^2).
        n_zero: number of zero-frequency (mechanism / rigid-body) modes among the k.
        solver: ``dense`` or ``sparse``.
        model: the model they were computed on.
        vectors: (n, k) the eigensolver's M-orthonormal vectors, before the sign convention
            of :attr:`shapes`.
    """

    frequencies_hz: np.ndarray
    eigenvalues: np.ndarray
    n_zero: int
    solver: str
    model: ElasticModel
    vectors: np.ndarray = field(repr=False)

    @cached_property
    def _signed(self) -> tuple[np.ndarray, np.ndarray]:
        V, model = self.vectors, self.model
        k = V.shape[1]
        nodal = np.asarray(model.expand(V)[: 6 * model.layout.n_nodes]).T.reshape(k, -1, 6)
        sgn = shape_signs(nodal.reshape(k, -1))  # deterministic: largest component positive
        V, nodal = V * sgn, nodal * sgn[:, None, None]
        for a in (V, nodal):
            a.setflags(write=False)
        return V, nodal

    @property
    def shapes(self) -> np.ndarray:
        """(n, k) M-orthonormal shapes in the model's independent coordinates, each with its
        largest nodal component positive (:func:`~pkm_pin.linalg.decisions.shape_signs`)."""
        return self._signed[0]

    @property
    def nodal(self) -> np.ndarray:
        """(k, n_nodes, 6) shapes on every node ``[ux uy uz rx ry rz]`` (world axes)."""
        return self._signed[1]

    @cached_property
    def residuals(self) -> np.ndarray:
        """(k,) relative residuals ``|K phi - w^2 M phi| / (|K phi| + |w^2 M phi|)``; for zero
        modes ``|K phi| / (|K|_max |phi|)`` (computed on first access)."""
        K, M, V, w = self.model.K, self.model.M, self.shapes, self.eigenvalues
        KV, MV = K @ V, (M @ V) * w
        nk, nm = np.linalg.norm(KV, axis=0), np.linalg.norm(MV, axis=0)
        res = np.linalg.norm(KV - MV, axis=0) / np.maximum(nk + nm, 1e-300)
        kmax = max(float(K.diagonal().max()), 1e-300)
        zero = np.arange(w.size) < self.n_zero
        res = np.where(zero, nk / (kmax * np.linalg.norm(V, axis=0)), res)
        res.setflags(write=False)
        return res

    def to_frame(self):
        """The modes as a pandas DataFrame: mode (1-based), frequency_hz, eigenvalue, zero
        (pandas is optional: ``pip install "pkm_pin[pandas]"``)."""
        pd = require("pandas", "pandas", "Modes.to_frame")
        k = np.arange(1, self.count + 1)
        return pd.DataFrame(
            {
                "mode": k,
                "frequency_hz": self.frequencies_hz,
                "eigenvalue": self.eigenvalues,
                "zero": k <= self.n_zero,
            }
        )

    @property
    def count(self) -> int:
        return self.frequencies_hz.size

    def frame_shape(self, frame: str) -> np.ndarray:
        """(k, 6) displacement ``[u; r]`` of a frame's origin in each mode (its node's nodal
        shape carried by the rigid offset, ``G(P - x_node)``)."""
        node, Gf = self.model.frame_offset(frame)
        return self.nodal[:, node] @ Gf.T

    def mechanism_shapes(self) -> np.ndarray:
        """(n_zero, n_nodes, 6) nodal shapes of the zero modes."""
        return self.nodal[: self.n_zero]

    def check(self, atol: float = 1e-8) -> float:
        """Largest of the eigen residuals and the M-orthonormality error; raises if > atol."""
        S = self.shapes
        orth = np.abs(S.T @ self.model.M @ S - np.eye(S.shape[1])).max(initial=0.0)
        worst = max(float(self.residuals.max(initial=0.0)), float(orth))
        if worst > atol:
            raise PkmPinError(f"mode check failed: residual {worst:.2e} > {atol:.1e}")
        return worst


def lowest_eigenpairs(K, M, k: int, solver: str = "auto", start=None):
    """The ``k`` lowest eigenpairs of ``K phi = w^2 M phi`` by shift-invert (module doc).

    Args:
        K, M: (n, n) symmetric stiffness (PSD) and mass (PD), dense arrays or scipy sparse.
        k: number of eigenpairs, 1 <= k <= n.
        solver: ``"auto"``, ``"dense"`` or ``"sparse"``.
        start: optional (n, j) vectors near the wanted shapes, for the sparse solver's start
            block (:func:`~pkm_pin.linalg.krylov.block_krylov_pairs`); the dense one ignores it.

    Returns:
        (w2 (k,) ascending in rad^2/s^2, M-normalised V (n, k), solver used, shift sigma).
    """
    n = K.shape[0]
    if solver == "auto":
        solver = "dense" if n <= DENSE_LIMIT else "sparse"
    dM = np.abs(M.diagonal())
    dmax = float(dM.max(initial=0.0))
    if not dmax > 0:
        raise SpecError(
            "the model has no mass (every beam has rho = 0 and no rigid body or "
            "point mass carries inertia): it has no natural frequencies"
        )
    massive = dM > 1e-12 * dmax  # the shift scales with the coordinates that carry mass
    scale = float(np.max(np.abs(K.diagonal())[massive] / dM[massive]))
    sigma = SHIFT_RTOL * scale if scale > 0 else 1.0  # K = 0: a pure mechanism
    if solver == "sparse" and k < n - 1:
        try:
            return _sparse_pairs(K, M, k, sigma, start) + (sigma,)
        except spla.ArpackNoConvergence as exc:
            if n > DENSE_FALLBACK:
                raise PkmPinError(
                    f"the sparse eigensolver did not converge on {n} coordinates ({exc}); the "
                    f"stiffness spans {_span(K)}: look for very short or very stiff elements"
                ) from None
            warnings.warn(
                f"sparse eigensolver did not converge on {n} coordinates; solved densely instead",
                stacklevel=3,
            )
    return _dense_pairs(dense(K), dense(M), k, sigma) + (sigma,)


def _span(K) -> str:
    d = np.abs(K.diagonal())
    d = d[d > 0]
    return f"diag(K) {d.min():.1e} .. {d.max():.1e}" if d.size else "no stiffness"


def _dense_pairs(K, M, k, sigma):
    """Dense shift-invert: the largest mu of ``M phi = mu (K + sigma M) phi`` are the lowest
    ``lambda = 1/mu - sigma``, computed to relative (not absolute) accuracy; directions
    without mass (mu = 0, infinite frequency) are left out with a warning."""
    n = K.shape[0]
    # LAPACK's dsygvx straight (what eigh(subset_by_index) calls, without its wrapper: 0.15 ms
    # of a 1.4 ms solve at 144 coordinates); B = K + sigma M is a temporary (one array),
    # overwritten in place. Both go in transposed: symmetric, and so already in LAPACK's
    # column order (B is not copied; M is, as LAPACK overwrites A: ~20 us at 144
    # coordinates); LAPACK reads their upper triangles
    B = M * sigma
    B += K
    mu, V, found, _, info = sla.lapack.dsygvx(
        M.T, B.T, itype=1, jobz="V", range="I", il=n - k + 1, iu=n, overwrite_b=1
    )
    if info > n or info < 0 or found != k:
        raise PkmPinError(
            "K + sigma M is not positive definite (negative stiffness or a coordinate "
            f"without mass or stiffness): LAPACK dsygvx info {info}"
        )
    if info > 0:
        raise PkmPinError(f"the dense eigensolver did not converge on {info} eigenvector(s)")
    # descending mu (ascending frequencies); the vectors copied in that order, so that the
    # products with them run in BLAS (a reversed view goes through numpy's own loop)
    mu, V = mu[k - 1 :: -1], np.ascontiguousarray(V[:, k - 1 :: -1])
    floor = MASSLESS_RTOL * max(float(mu[0]), 1e-300)
    if not mu[-1] > floor:  # the smallest mu: a direction without mass
        finite = mu > floor
        warnings.warn(
            f"only {int(finite.sum())} of the {k} requested modes have a finite "
            "frequency: the other directions carry no mass (beams with rho = 0?)",
            stacklevel=4,
        )
        mu, V = mu[finite], V[:, finite]
        if mu.size == 0:
            raise SpecError("no mode has a finite frequency: the model carries no mass")
    # normalised against M, not by 1 / sqrt(mu) from dsygvx's phi^T (K + sigma M) phi = 1,
    # which loses M-orthonormality as the modes spread (tests/test_elastic_model_invariants.py)
    return 1.0 / mu - sigma, m_normalise(V, M), "dense"


def _sparse_pairs(K, M, k, sigma, start=None):
    """Sparse shift-invert around ``-sigma`` (K singular still factorises): the block Krylov
    solver (:mod:`~pkm_pin.linalg.krylov`), ARPACK's Lanczos when it cannot be used
    (``K + sigma M`` indefinite, a basis as large as the model) or does not converge."""
    Ks, Ms = (A if sp.issparse(A) and A.format == "csc" else sp.csc_matrix(A) for A in (K, M))
    keep, block, depth = basis_shape(k)
    if start is not None:
        start = np.asarray(start, dtype=float)
        start = start[:, None] if start.ndim == 1 else start
        if start.shape[0] != K.shape[0]:
            start = None  # another pose's coordinates: no start from them
    if keep + block * depth < K.shape[0]:
        try:
            w, V = block_krylov_pairs(Ks, Ms, k, sigma, start=start)
            return w, V, "sparse"
        except (np.linalg.LinAlgError, NotConverged):
            pass
    return _arpack_pairs(Ks, Ms, k, sigma)


def _arpack_pairs(Ks, Ms, k, sigma):
    """ARPACK's shift-invert Lanczos (``eigsh``)."""
    # a fixed (generic) start vector: the same matrices always give the same modes, so sweeps
    # are reproducible bit for bit whichever process computes a pose
    v0 = np.random.default_rng(0).standard_normal(Ks.shape[0])
    w, V = spla.eigsh(Ks, k=k, M=Ms, sigma=-sigma, which="LM", v0=v0)
    order = np.argsort(w)
    # M-orthonormalise (eigsh returns M-orthogonal vectors, normalised loosely)
    return w[order], m_normalise(V[:, order], Ms), "sparse"


#: stiffness spread (stiffest element / softest joint spring at the robot's reach) beyond which
#: double precision cannot resolve the soft modes: they come out as spurious zeros
RESOLVABLE_SPREAD = 1e10


def stiffness_spread(model: ElasticModel) -> tuple[float, float, float]:
    """(spread, stiffest element E A / L in N/m, softest joint spring k / r^2 in N/m, r the
    robot's reach from its base), or (0, ...) when the model has no joint spring."""
    lay, st = model.layout, model.structure
    springs = [k for c in lay.connections if c.stiffness is not None for k in c.stiffness]
    if not springs or not len(lay.elements):
        return 0.0, 0.0, 0.0
    p = lay.el_props
    stiff = float(np.max(p["E"] * p["A"] / st.el_L))
    reach = max(float(np.max(np.linalg.norm(st.nodes - st.nodes[0], axis=1))), 1e-3)
    soft = float(min(springs)) / reach**2
    return stiff / soft, stiff, soft


def _check_resolvable(model: ElasticModel, n_zero: int) -> None:
    """Zero modes next to a stiffness spread beyond double precision are not mechanisms."""
    spread, stiff, soft = stiffness_spread(model)
    if spread > RESOLVABLE_SPREAD:
        raise SpecError(
            f"{n_zero} mode(s) come out as zero because the stiffnesses span a ratio of "
            f"{spread:.1e} (stiffest element E A / L = {stiff:.2e} N/m, softest joint spring "
            f"k / r^2 = {soft:.2e} N/m at the robot's reach): double precision cannot resolve "
            f"the soft modes (> {RESOLVABLE_SPREAD:.0e}); make near-rigid links rigid "
            "(flexible = false) instead of giving them a huge E"
        )


@limited_blas
def compute_modes(
    model: ElasticModel, count: int = 10, *, solver: str = "auto", start=None
) -> Modes:
    """Lowest ``count`` natural modes of an elastic model.

    Args:
        model: the model from :func:`~pkm_pin.elastic.model.build_model`.
        count: number of modes (clipped to the number of coordinates).
        solver: ``"auto"`` (by size), ``"dense"`` or ``"sparse"``.
        start: optional (n, j) vectors near the wanted shapes, e.g. a neighbouring pose's
            :attr:`Modes.vectors` (a map's row passes them from cell to cell): the sparse
            solver starts from them and converges in fewer cycles, to the same tolerance.

    Returns:
        The :class:`Modes`.
    """
    check_choice("solver", solver, SOLVERS)
    n = model.require_dofs("it has no natural modes")
    k = min(check_count("count", count), n)
    K, M = model.K, model.M
    kmax = float(K.diagonal().max())  # read while K is in cache, before the solve
    w, V, used, sigma = lowest_eigenpairs(K, M, k, solver, start)  # fewer than k: massless
    zero = zero_modes(w, V, kmax, sigma)
    more = k
    while zero.all() and more < n:  # no elastic mode among them to tell the gap: solve more
        more = min(2 * more, n)
        w_more, V_more, _, s_more = lowest_eigenpairs(K, M, more, solver, start)
        zero = zero_modes(w_more, V_more, kmax, s_more)[:k]
    n_zero = int(zero.sum())
    if n_zero:
        _check_resolvable(model, n_zero)
        w = np.where(zero, 0.0, w)
    # w >= 0 here: a negative w2 is below the zero-mode bound (which is > 0), so set to 0
    f = np.sqrt(w) / (2 * np.pi)
    for a in (f, w, V):
        a.setflags(write=False)
    return Modes(f, w, n_zero, used, model, V)
