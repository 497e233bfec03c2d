"""A pose-dependent reduced basis for an elastic response: Ritz vectors and their pose maps.

Along a motion the response ``y`` of the full model (n coordinates) is sought in a basis
``Phi`` (n, r), ``r << n``, rebuilt at a few poses (the window ends of
:mod:`pkm_pin.analysis.reduced.response`):

* :func:`ritz_basis`: Ritz vectors of ``(K, M)`` on a span (columns M-orthonormalised by
  :func:`orthonormal_map`, dependent ones dropped): there, the lowest modes and the static
  corrections ``K^-1 f`` of the motion's principal load directions (:func:`load_directions`);
* :func:`transported`: the last end's basis, carried with the bodies, continued in the fresh
  span (orthogonal Procrustes keeping its Gram matrix), with how far the span turned;
* :func:`pose_maps`: one pose's ``K``, ``M``, load matrix
  (:class:`~pkm_pin.elastic.load_matrix.LoadMatrix`), frame, nodes and actuator torques on a
  basis (:class:`PoseMaps`);
* :func:`path_parameter`: the motion's geometric path, along which those operators are
  interpolated between the ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = [
    "PoseMaps",
    "transported",
    "load_directions",
    "orthonormal_map",
    "path_parameter",
    "pose_maps",
    "ritz_basis",
]


def path_parameter(R, origins, size: float) -> np.ndarray:
    """(n,) the motion's geometric path ``s``: the cumulative largest body rotation (rad) or
    translation over ``size`` between consecutive samples (``R`` (n, njoints, 3, 3),
    ``origins`` (n, njoints, 3)). The operators of a pose are smooth functions of ``s``,
    where in time they follow the motion law (``t^3`` at a quintic's start)."""
    rel = np.einsum("njab,njab->nj", R[:-1], R[1:])  # trace of R_k^T R_k+1
    angle = np.arccos(np.clip(0.5 * (rel - 1.0), -1.0, 1.0))
    move = np.linalg.norm(np.diff(origins, axis=0), axis=2) / size
    return np.concatenate([[0.0], np.cumsum(np.maximum(angle, move).max(axis=1))])


def orthonormal_map(Z, M, rtol: float = 1e-12) -> np.ndarray:
    """``T`` (c, r) with ``(Z T)^T M (Z T) = 1``: ``Z`` (n, c) orthonormalised in ``M``
    through the eigenvectors of its Gram matrix (columns scaled to unit ``M``-norm first); a
    direction whose Gram eigenvalue falls below ``rtol`` times the largest is dropped (a
    dependent column)."""
    Z = np.asarray(Z, float)
    MZ = M @ Z
    norms = np.sqrt(np.maximum(np.einsum("ic,ic->c", Z, MZ), 0.0))
    scale = np.divide(1.0, norms, out=np.zeros_like(norms), where=norms > 0)
    G = scale[:, None] * (0.5 * (Z.T @ MZ + MZ.T @ Z)) * scale
    lam, U = np.linalg.eigh(G)
    ok = lam > rtol * lam[-1]
    return scale[:, None] * (U[:, ok] / np.sqrt(lam[ok]))


def ritz_basis(K, M, columns, rtol: float = 1e-12):
    """Ritz vectors of ``(K, M)`` on the span of ``columns`` (n, c) (dependent ones dropped
    as in :func:`orthonormal_map`).

    Returns:
        (w2 (r,) ascending Ritz values in rad^2/s^2, Phi (n, r) with ``Phi^T M Phi = 1``).
    """
    Q = columns @ orthonormal_map(columns, M, rtol)
    Kq = Q.T @ K @ Q
    w2, W = sla.eigh(0.5 * (Kq + Kq.T), check_finite=False)
    return w2, Q @ W


def transported(Phi, M, carried) -> tuple[np.ndarray, float]:
    """The basis of the span of ``Phi`` (n, d, ``Phi^T M Phi = 1``) that continues
    ``carried`` (n, r, the last basis carried to this pose), and how far the span turned.

    ``C~ = carried Gc^-1/2`` (``Gc = carried^T M carried``) is M-orthonormal; orthogonal
    Procrustes turns ``Phi`` onto it, ``Phi^T M C~ = U S V^T``, and the result keeps the
    carried basis' Gram matrix: ``Phi U V^T Gc^1/2``. It spans r directions of ``Phi``, the
    nearest to ``carried``; when ``Phi`` spans ``carried`` it *is* ``carried`` (the state then
    rides with the bodies exactly as the full model's :func:`~pkm_pin.analysis.newmark.carry`
    moves it); and its Gram matrix never shrinks as a projection's would (a basis projected
    window after window loses the directions that turn out of the span).

    Returns:
        (the basis (n, r), the cosine of the largest principal angle between the span and
        ``carried``: 1 when it holds the carried directions, smaller as it turns).
    """
    lam, W = np.linalg.eigh(0.5 * (carried.T @ (M @ carried) + (M @ carried).T @ carried))
    root = np.sqrt(np.maximum(lam, 0.0))
    inverse = np.divide(1.0, root, out=np.zeros_like(root), where=root > 0)
    U, S, Vt = np.linalg.svd(Phi.T @ (M @ (carried @ ((W * inverse) @ W.T))), full_matrices=False)
    return Phi @ (U @ Vt) @ ((W * root) @ W.T), float(S.min()) if S.size else 1.0


def load_directions(p, rtol: float = 1e-6, most: int = 12) -> np.ndarray:
    """(12 njoints, s) principal directions of the field parameters ``p`` (n, 12 njoints)
    of a whole motion: those whose singular value exceeds ``rtol`` times the largest, at
    most ``most``; their static corrections join every basis."""
    _, S, Vt = np.linalg.svd(np.asarray(p, float), full_matrices=False)
    s = int(np.count_nonzero(S > rtol * S[0])) if S.size and S[0] > 0 else 0
    return Vt[: min(s, most)].T


@dataclass(frozen=True, eq=False)
class PoseMaps:
    """One pose's operators on a basis (r columns).

    A sample inside a window mixes its ends' by Lagrange weights
    (:mod:`pkm_pin.analysis.reduced.windows`).

    Attributes:
        K, M: (r, r) reduced stiffness and mass ``Phi^T K Phi``, ``Phi^T M Phi``.
        P: (r, 12 njoints) reduced load matrix ``X^T B``: the reduced loads are ``P p``.
        D: (6, r) the frame's displacement ``[u; r]`` of each column.
        N: (6 n_nodes, r) the nodal displacements of each column (None: not recorded).
        Td, Ta: (n_a, r) the elastic actuator torques' maps of the displacement and of the
            acceleration (:meth:`~pkm_pin.analysis.recorder.ResponseRecorder.torque_rows`).
        C: (r, r) reduced damping.
    """

    K: np.ndarray
    M: np.ndarray
    P: np.ndarray
    D: np.ndarray
    N: np.ndarray | None
    Td: np.ndarray
    Ta: np.ndarray
    C: np.ndarray


def pose_maps(K, M, Phi, X, loads, frame, torque_rows, nodal_rows: int | None, C):
    """:class:`PoseMaps` of a basis ``Phi`` (n, r), ``X = expand(Phi)`` (n_raw, r), reduced
    damping ``C`` (r, r).

    Args:
        K, M: the pose's dense matrices; loads: its
            :class:`~pkm_pin.elastic.load_matrix.LoadMatrix`.
        frame: ``(node, G)`` of the frame
            (:meth:`~pkm_pin.elastic.model.ElasticModel.frame_offset`): its displacement is
            ``G x[6 node : 6 node + 6]``; torque_rows: ``(Ud, Ua)`` (n_a, n_raw) each.
        nodal_rows: the number of nodal rows (``6 n_nodes``) to keep, None for none.
    """
    KP, MP = K @ Phi, M @ Phi
    Ud, Ua = torque_rows
    return PoseMaps(
        0.5 * (Phi.T @ KP + KP.T @ Phi),
        0.5 * (Phi.T @ MP + MP.T @ Phi),
        loads.project(X),
        frame[1] @ X[6 * frame[0] : 6 * frame[0] + 6],
        None if nodal_rows is None else X[:nodal_rows],
        Ud @ X,
        Ua @ X,
        C,
    )
