"""3D Euler-Bernoulli and Timoshenko beam element matrices, vectorised over elements (seed §3.2,
§5).

Local axes: x along the element from node 1 to node 2, y and z principal axes of the section.
Nodal array order ``[ux uy uz rx ry rz]`` per node, node 1 then node 2 (12 entries).
Every function takes arrays of length ``n`` (one entry per element; scalars broadcast) and
returns ``(n, 12, 12)`` arrays in local axes; :func:`to_world` rotates them.

The stiffness is the textbook one (Przemieniecki, *Theory of Matrix Structural Analysis*,
1968, eq. 5.115), which corrects the seed's eq. 6b (its ``4I`` entries of ``K^{1,2}`` are
``2I``). The consistent mass is Przemieniecki's eq. 11.41 (translational inertia) plus, as an
option, eq. 11.42 (rotary inertia of the sections); the seed's eq. 39 is garbled by extraction.

The Timoshenko element (shear deformation and rotary inertia, :func:`timoshenko_stiffness_local`,
:func:`timoshenko_mass_local`) uses the interpolation that solves the static Timoshenko
equations exactly (Przemieniecki eq. 5.116 for the stiffness; Friedman & Kosmatka, "An
improved two-node Timoshenko beam finite element", *Computers & Structures* 47 (1993) 473-481,
for the shape functions and the consistent mass): the stiffness is exact for end loads, the
consistent mass is the kinetic energy of those shape functions (translation and rotary
inertia), and both reduce to the Euler-Bernoulli ones when the shear parameter ``Phi`` is 0.
The Euler-Bernoulli functions do not go through them.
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


def geometric_stiffness_local(N, L):
    """Consistent geometric stiffness of elements under axial forces, in local axes.

    ``N / (30 L) [36, 3L, -36, 3L; 3L, 4L^2, -3L, -L^2; ...]`` in each bending plane
    (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, eq. 15.29); the torsional
    (Wagner) term is left out.

    Args:
        N: (n,) axial forces (N), tension positive (stiffening).
        L: (n,) element lengths (m).

    Returns:
        (n, 12, 12) symmetric matrices (N/m, N, N m).
    """
    N, L = _bcast(N, L)
    K = np.zeros((L.shape[0], 12, 12))
    pattern = _bending(L, 36.0, 3.0, -36.0, 3.0, 4.0, -1.0) * (N / (30.0 * L))[:, None, None]
    _add(K, _XY, pattern)
    _add(K, _XZ, pattern, _FLIP)
    return K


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


def shear_parameters(E, G, A, Iy, Iz, L, ky, kz):
    """Shear parameters of Timoshenko elements, bending over shear stiffness, in each plane.

    ``Phi_xy = 12 E Iz / (ky G A L^2)`` (bending in the x-y plane, shear along y) and
    ``Phi_xz = 12 E Iy / (kz G A L^2)`` (x-z plane, shear along z); 0 is Euler-Bernoulli.

    Args:
        E, G: Young's and shear moduli (Pa).
        A: section area (m^2).
        Iy, Iz: second moments of area about local y, z (m^4).
        L: element length (m).
        ky, kz: shear coefficients along local y, z (dimensionless; shear areas ``k A``).

    Returns:
        (Phi_xy, Phi_xz), each (n,) (dimensionless).
    """
    E, G, A, Iy, Iz, L, ky, kz = _bcast(E, G, A, Iy, Iz, L, ky, kz)
    GAL2 = G * A * L * L
    return 12.0 * E * Iz / (ky * GAL2), 12.0 * E * Iy / (kz * GAL2)


def timoshenko_stiffness_local(E, G, A, Iy, Iz, J, L, ky, kz):
    """Timoshenko element stiffness matrices in local axes (Przemieniecki eq. 5.116).

    Axial and torsion as :func:`stiffness_local`; bending in each plane, with ``Phi`` of
    :func:`shear_parameters` (``Iz, Phi_xy`` in x-y, ``Iy, Phi_xz`` in x-z)::

        E I / ((1 + Phi) L^3) [ 12,  6L,            -12,  6L
                                6L,  (4 + Phi) L^2,  -6L, (2 - Phi) L^2
                               -12, -6L,              12, -6L
                                6L,  (2 - Phi) L^2,  -6L, (4 + Phi) L^2 ]

    on ``(v1, rz1, v2, rz2)`` and, with the signs of ``ry = -dw/dx``, ``(w1, ry1, w2, ry2)``.
    A cantilever of any number of them deflects ``P L^3 / (3 E I) + P L / (k G A)`` exactly.

    Args:
        E, G, A, Iy, Iz, J, L: as :func:`stiffness_local` (Pa, m^2, m^4, m).
        ky, kz: shear coefficients along local y, z (dimensionless).

    Returns:
        (n, 12, 12) symmetric stiffness matrices (N/m, N, N m per unit displacement/rotation).
    """
    E, G, A, Iy, Iz, J, L, ky, kz = _bcast(E, G, A, Iy, Iz, J, L, ky, kz)
    phi_xy, phi_xz = shear_parameters(E, G, A, Iy, Iz, L, ky, kz)
    K = np.zeros((L.shape[0], 12, 12))
    _add(K, (0, 6), (E * A / L)[:, None, None] * _AX)
    _add(K, (3, 9), (G * J / L)[:, None, None] * _AX)
    for dofs, I, phi, sign in ((_XY, Iz, phi_xy, None), (_XZ, Iy, phi_xz, _FLIP)):
        bend = _bending(L, 12.0, 6.0, -12.0, 6.0, 4.0 + phi, 2.0 - phi)
        _add(K, dofs, (E * I / ((1.0 + phi) * L**3))[:, None, None] * bend, sign)
    return K


def timoshenko_mass_local(rho, E, G, A, Iy, Iz, Ip, L, ky, kz):
    """Consistent Timoshenko element mass matrices in local axes, rotary inertia included.

    Kinetic energy ``1/2 int (rho A (dw/dt)^2 + rho I (dpsi/dt)^2) dx`` (``psi`` the section
    rotation) of the exact static shape functions (Friedman & Kosmatka 1993; the matrix of
    OpenSees' ElasticTimoshenkoBeam3d with -cMass), per plane with its
    ``Phi`` (:func:`shear_parameters`), ``m = rho A L``; translational part::

        m / (1 + Phi)^2 [ 13/35 + 7/10 Phi + 1/3 Phi^2,  (11/210 + 11/120 Phi + 1/24 Phi^2) L,
                          9/70 + 3/10 Phi + 1/6 Phi^2,  -(13/420 + 3/40 Phi + 1/24 Phi^2) L;
                          ., (1/105 + 1/60 Phi + 1/120 Phi^2) L^2,
                          (13/420 + ...) L, -(1/140 + 1/60 Phi + 1/120 Phi^2) L^2; ... ]

    rotary part ``rho I / ((1 + Phi)^2 L) [6/5, (1/10 - Phi/2) L, -6/5, (1/10 - Phi/2) L;
    ., (2/15 + Phi/6 + Phi^2/3) L^2, -(1/10 - Phi/2) L, (-1/30 - Phi/6 + Phi^2/6) L^2; ...]``
    (the symmetric pattern of :func:`consistent_mass_local`); axial and torsion as there.
    ``Phi = 0`` gives :func:`consistent_mass_local` with ``rotary_inertia=True``.

    Args:
        rho: density (kg/m^3).
        E, G: Young's and shear moduli (Pa), for ``Phi``.
        A, Iy, Iz, Ip, L: as :func:`consistent_mass_local` (m^2, m^4, m).
        ky, kz: shear coefficients along local y, z (dimensionless).

    Returns:
        (n, 12, 12) symmetric positive definite mass matrices (kg, kg m, kg m^2).
    """
    rho, E, G, A, Iy, Iz, Ip, L, ky, kz = _bcast(rho, E, G, A, Iy, Iz, Ip, L, ky, kz)
    phi_xy, phi_xz = shear_parameters(E, G, A, Iy, Iz, L, ky, kz)
    m = rho * A * L
    M = np.zeros((L.shape[0], 12, 12))
    _add(M, (0, 6), m[:, None, None] * _AXM)
    _add(M, (3, 9), (rho * Ip * L)[:, None, None] * _AXM)
    for dofs, I, f, sign in ((_XY, Iz, phi_xy, None), (_XZ, Iy, phi_xz, _FLIP)):
        f2 = f * f
        trans = _bending(
            L,
            13.0 / 35.0 + 7.0 / 10.0 * f + f2 / 3.0,
            11.0 / 210.0 + 11.0 / 120.0 * f + f2 / 24.0,
            9.0 / 70.0 + 3.0 / 10.0 * f + f2 / 6.0,
            -(13.0 / 420.0 + 3.0 / 40.0 * f + f2 / 24.0),
            1.0 / 105.0 + f / 60.0 + f2 / 120.0,
            -(1.0 / 140.0 + f / 60.0 + f2 / 120.0),
        )
        c = 0.1 - f / 2.0
        rot = _bending(
            L, 1.2, c, -1.2, c, 2.0 / 15.0 + f / 6.0 + f2 / 3.0, f2 / 6.0 - f / 6.0 - 1.0 / 30.0
        )
        s = 1.0 / (1.0 + f) ** 2
        _add(M, dofs, (m * s)[:, None, None] * trans + (rho * I * s / L)[:, None, None] * rot, sign)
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


def stack_local(KM):
    """Local K and M of n elements ((2n, 12, 12): K then M) arranged for :func:`rotate_stacked`:
    (n, 3, 96) with ``X[e, p, (q, s, a, b)] = KM_s[e][3a + p, 3b + q]`` (s = 0 for K, 1 for M)."""
    n = KM.shape[0] // 2
    X = KM.reshape(2, n, 4, 3, 4, 3).transpose(1, 3, 5, 0, 2, 4)
    return np.ascontiguousarray(X).reshape(n, 3, 96)


def rotate_stacked(X, R):
    """``T KM T^T`` of both matrices of every element, ``T = diag(R, R, R, R)``, from
    :func:`stack_local`, in two batched products of 3 x 3 blocks (a quarter of the work of
    :func:`to_world`'s 12 x 12 ones): ``Z = R X`` turns the rows, then ``R Z_i`` the columns
    of each row ``i``.

    Args:
        X: (n, 3, 96) local matrices from :func:`stack_local`.
        R: (n, 3, 3) local axes as columns.

    Returns:
        (n, 3, 3, 2, 4, 4) ``Y[e, i, j, s, a, b] = (T KM_s T^T)[e][3a + i, 3b + j]``.
    """
    n = R.shape[0]
    Z = (R @ X).reshape(n, 3, 3, 32)  # (e, i, q, (s, a, b))
    return (R[:, None] @ Z).reshape(n, 3, 3, 2, 4, 4)
