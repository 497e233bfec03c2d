"""3D Euler-Bernoulli beam element matrices, vectorised over elements (seed §3.2, §5).

Local axes: x along the element from node 1 to node 2, y and z principal axes of the section.
Nodal array order ``[ux uy uz rx ry rz]`` per node, node 1 then node 2 (12 entries).
Every function takes arrays of length ``n`` (one entry per element; scalars broadcast) and
returns ``(n, 12, 12)`` arrays in local axes; :func:`to_world` rotates them.

The stiffness is the textbook one (Przemieniecki, *Theory of Matrix Structural Analysis*,
1968, eq. 5.115), which corrects the seed's eq. 6b (its ``4I`` entries of ``K^{1,2}`` are
``2I``). The consistent mass is Przemieniecki's eq. 11.41 (translational inertia) plus, as an
option, eq. 11.42 (rotary inertia of the sections); the seed's eq. 39 is garbled by extraction.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.geometry import orthonormal_frame

# bending in the local x-y plane: (v1, rz1, v2, rz2), about z, uses Iz
_XY = (1, 5, 7, 11)
# bending in the local x-z plane: (w1, ry1, w2, ry2), about y, uses Iy; w' = -ry flips signs
_XZ = (2, 4, 8, 10)
_FLIP = np.array([1.0, -1.0, 1.0, -1.0])


def _bcast(*values):
    arrs = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float)) for v in values))
    return [a.ravel() for a in arrs]


def _add(out, dofs, block, sign=None):
    """Add a batch of 4x4 (or 2x2) blocks ``block`` (n, k, k) on the local ``dofs``."""
    if sign is not None:
        block = block * sign[None, :, None] * sign[None, None, :]
    d = np.asarray(dofs)
    out[:, d[:, None], d[None, :]] += block


def _bending(L, c0, c1, c2, c3, c4, c5):
    """Batch of the symmetric 4x4 pattern
    ``[[c0, c1 L, c2, c3 L], [., c4 L^2, -c3 L, c5 L^2], [., ., c0, -c1 L], [., ., ., c4 L^2]]``."""
    n = L.shape[0]
    b = np.empty((n, 4, 4))
    L2 = L * L
    b[:, 0, 0] = c0
    b[:, 0, 1] = b[:, 1, 0] = c1 * L
    b[:, 0, 2] = b[:, 2, 0] = c2
    b[:, 0, 3] = b[:, 3, 0] = c3 * L
    b[:, 1, 1] = c4 * L2
    b[:, 1, 2] = b[:, 2, 1] = -c3 * L
    b[:, 1, 3] = b[:, 3, 1] = c5 * L2
    b[:, 2, 2] = c0
    b[:, 2, 3] = b[:, 3, 2] = -c1 * L
    b[:, 3, 3] = c4 * L2
    return b


_AX = np.array([[1.0, -1.0], [-1.0, 1.0]])
_AXM = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0


def stiffness_local(E, G, A, Iy, Iz, J, L):
    """Element stiffness matrices in local axes.

    Axial ``E A / L [1 -1; -1 1]``, torsion ``G J / L [1 -1; -1 1]``, bending
    ``E I / L^3 [12, 6L, -12, 6L; 6L, 4L^2, -6L, 2L^2; ...]`` in each principal plane.

    Args:
        E: Young's modulus (Pa), shape (n,) or scalar.
        G: shear modulus (Pa).
        A: section area (m^2).
        Iy: second moment of area about local y (m^4), bending in the x-z plane.
        Iz: second moment of area about local z (m^4), bending in the x-y plane.
        J: torsion constant (m^4).
        L: element length (m), > 0.

    Returns:
        (n, 12, 12) symmetric stiffness matrices (N/m, N, N m per unit displacement/rotation).
    """
    E, G, A, Iy, Iz, J, L = _bcast(E, G, A, Iy, Iz, J, L)
    K = np.zeros((L.shape[0], 12, 12))
    _add(K, (0, 6), (E * A / L)[:, None, None] * _AX)
    _add(K, (3, 9), (G * J / L)[:, None, None] * _AX)
    bend = _bending(L, 12.0, 6.0, -12.0, 6.0, 4.0, 2.0)
    _add(K, _XY, (E * Iz / L**3)[:, None, None] * bend)
    _add(K, _XZ, (E * Iy / L**3)[:, None, None] * bend, _FLIP)
    return K


def consistent_mass_local(rho, A, Iy, Iz, Ip, L, rotary_inertia=False):
    """Consistent element mass matrices in local axes.

    Axial ``m/6 [2 1; 1 2]`` with ``m = rho A L``; torsion ``rho Ip L/6 [2 1; 1 2]``; bending
    ``m/420 [156, 22L, 54, -13L; 22L, 4L^2, 13L, -3L^2; ...]`` in each plane; with
    ``rotary_inertia`` also ``rho I/(30 L) [36, 3L, -36, 3L; 3L, 4L^2, -3L, -L^2; ...]``.

    Args:
        rho: density (kg/m^3).
        A: section area (m^2).
        Iy, Iz: second moments of area about local y, z (m^4).
        Ip: polar moment of area (m^4), for the torsional inertia.
        L: element length (m).
        rotary_inertia: include the rotary inertia of the sections (Rayleigh beam).

    Returns:
        (n, 12, 12) symmetric positive definite mass matrices (kg, kg m, kg m^2).
    """
    rho, A, Iy, Iz, Ip, L = _bcast(rho, A, Iy, Iz, Ip, L)
    m = rho * A * L
    M = np.zeros((L.shape[0], 12, 12))
    _add(M, (0, 6), m[:, None, None] * _AXM)
    _add(M, (3, 9), (rho * Ip * L)[:, None, None] * _AXM)
    bend = _bending(L, 156.0, 22.0, 54.0, -13.0, 4.0, -3.0) / 420.0
    _add(M, _XY, m[:, None, None] * bend)
    _add(M, _XZ, m[:, None, None] * bend, _FLIP)
    if rotary_inertia:
        rot = _bending(L, 36.0, 3.0, -36.0, 3.0, 4.0, -1.0) / 30.0
        _add(M, _XY, (rho * Iz / L)[:, None, None] * rot)
        _add(M, _XZ, (rho * Iy / L)[:, None, None] * rot, _FLIP)
    return M


def lumped_mass_local(rho, A, Iy, Iz, Ip, L, rotary_inertia=False):
    """Lumped (diagonal) element mass matrices in local axes (seed §5.1).

    Each node gets half the element: translations ``m/2``; torsion ``rho Ip L/2``; bending
    rotations the inertia of the half element about the node, ``m L^2/24`` (plus
    ``rho I L/2`` with ``rotary_inertia``). Keeping the rotational terms keeps M positive
    definite; they vanish as ``L^2`` under refinement, so the lumped model converges to the
    same limit as the consistent one.

    Args: as :func:`consistent_mass_local`.

    Returns:
        (n, 12, 12) diagonal mass matrices (kg, kg m^2).
    """
    rho, A, Iy, Iz, Ip, L = _bcast(rho, A, Iy, Iz, Ip, L)
    m = rho * A * L
    d = np.zeros((L.shape[0], 6))
    d[:, 0:3] = m[:, None] / 2.0
    d[:, 3] = rho * Ip * L / 2.0
    d[:, 4] = m * L * L / 24.0 + (rho * Iy * L / 2.0 if rotary_inertia else 0.0)
    d[:, 5] = m * L * L / 24.0 + (rho * Iz * L / 2.0 if rotary_inertia else 0.0)
    M = np.zeros((L.shape[0], 12, 12))
    idx = np.arange(12)
    M[:, idx, idx] = np.concatenate([d, d], axis=1)
    return M


def element_frames(p1, p2, ref):
    """Local axes of elements from their end points and a reference vector.

    ``x = (p2 - p1)/L``; ``y`` is ``ref`` made orthogonal to ``x``; ``z = x × y``.

    Args:
        p1, p2: (n, 3) end points (m).
        ref: (n, 3) reference vectors, not parallel to the elements (any length).

    Returns:
        (R, L): R (n, 3, 3) with the local axes as columns (``v_world = R v_local``), L (n,)
        lengths (m).
    """
    d = np.asarray(p2, float) - np.asarray(p1, float)
    x, y, z = orthonormal_frame(d, ref)
    return np.stack([x, y, z], axis=2), np.linalg.norm(d, axis=1)


def to_world(Kl, R):
    """Rotate (n, 12, 12) local element matrices to world axes: ``T Kl T^T``, ``T = diag(R,R,R,R)``.

    Args:
        Kl: (n, 12, 12) matrices in local axes.
        R: (n, 3, 3) local axes as columns.

    Returns:
        (n, 12, 12) matrices in world axes.
    """
    n = R.shape[0]
    T = np.zeros((n, 12, 12))
    for k in range(4):
        T[:, 3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = R
    return T @ Kl @ T.transpose(0, 2, 1)
