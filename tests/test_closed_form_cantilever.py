"""Closed-form Euler-Bernoulli checks of the whole pipeline on a cantilever (DESIGN §8).

URDFs: ``tests/data/cantilever.urdf`` (L = 1 m along world x, clamped at the origin through the
locked revolute ``j1``) and ``tests/data/cantilever_rotated.urdf`` (L = 0.8 m, clamped at an
offset point, beam link rotated by rpy = (0.3, -0.5, 0.7): along no world axis).

Every reference value is computed here from beam theory: the cantilever roots
``cos(bL) cosh(bL) = -1`` (solved to full precision, checked against the tabulated
3.516015, 22.034492, 61.697214), the rod/shaft frequencies ``(2n-1)/(4L) c``, the exact
frequencies of the *discrete* chain of linear elements, and the cantilever compliance
(``L^3/3EI``, ``L^2/2EI``, ``L/EI``, ``L/EA``, ``L/GJ``). Nothing is copied from the code.

Convergence rates (measured with this file's helpers, steel d = 20 mm, L = 1 m):

* consistent mass, bending: error of f_n ~ h^4 (cubic Hermite, Rayleigh-Ritz: from above).
  f1: 4.8e-4, 3.3e-5, 2.1e-6, 1.3e-7 at 2, 4, 8, 16 elements (orders 3.89, 3.97, 3.99);
  f2, f3 reach the h^4 regime once there are >= 2n elements per mode number n.
* lumped mass, bending: error ~ h^2 (the diagonal mass is only second-order accurate);
  f1 error -3.9e-2, -1.0e-2, -2.5e-3, -6.4e-4 at 4, 8, 16, 32 elements, i.e. e1 N^2 ~ -0.65
  for N >= 4. Tolerance |e1| <= 0.8 / N^2 (N >= 4): the measured constant plus ~25 % margin,
  0.31 % at 16 elements. The h^2 regime starts at ~4n elements for mode n.
* axial / torsion (linear elements): error ~ h^2, from above with consistent mass, from
  below with lumped mass; the discrete frequencies are known exactly and are checked to
  round-off.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import pkm_pin as pp
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle, Rectangle

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
ROD = Circle(0.02)
L_STRAIGHT = 1.0
L_ROTATED = 0.8
RPY_ROTATED = (0.3, -0.5, 0.7)
ORIGIN_ROTATED = np.array([0.1, -0.2, 0.3])


# --------------------------------------------------------------------------- references
def _cantilever_roots(n: int = 3) -> np.ndarray:
    """beta_n L: roots of cos(x) cosh(x) + 1 = 0 (one in each ((k-1) pi, k pi))."""
    f = lambda x: np.cos(x) * np.cosh(x) + 1.0  # noqa: E731
    return np.array(
        [brentq(f, (k - 1) * np.pi, k * np.pi, xtol=1e-15, rtol=1e-15) for k in range(1, n + 1)]
    )


BETA_L = _cantilever_roots()


def bending_hz(section, L, n=3, I=None):
    """Euler-Bernoulli cantilever f_n = (beta_n L)^2 / (2 pi L^2) sqrt(E I / (rho A)) (Hz)."""
    I = section.Iy if I is None else I
    return BETA_L[:n] ** 2 / (2 * np.pi * L**2) * np.sqrt(STEEL.E * I / (STEEL.rho * section.A))


def rod_hz(c, L, n=3):
    """Fixed-free rod/shaft f_n = (2n-1)/(4L) c (Hz), c the wave speed (m/s)."""
    return (2 * np.arange(1, n + 1) - 1) / (4 * L) * c


def chain_hz(c, L, N, mass):
    """Exact frequencies (Hz) of N equal linear 2-node elements, fixed-free (all N modes).

    With nodal shapes sin(j theta), theta_n = (2n-1) pi / (2N), h = L/N:
    consistent mass ``w^2 = 6 c^2/h^2 (1 - cos t)/(2 + cos t)``; lumped (m/2 per element end)
    ``w^2 = 4 c^2/h^2 sin^2(t/2)``.
    """
    h = L / N
    t = (2 * np.arange(1, N + 1) - 1) * np.pi / (2 * N)
    if mass == "consistent":
        w2 = 6 * c**2 / h**2 * (1 - np.cos(t)) / (2 + np.cos(t))
    else:
        w2 = 4 * c**2 / h**2 * np.sin(t / 2) ** 2
    return np.sqrt(w2) / (2 * np.pi)


def rpy_matrix(r, p, y):
    """URDF rpy: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp_, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def cantilever_compliance_local(section, L):
    """6x6 tip compliance [u; r] = C [F; M] of a clamped Euler-Bernoulli beam, local axes.

    x along the beam, y/z principal axes (bending in x-y uses Iz, in x-z uses Iy);
    rotations are right-handed small rotations (r_y = -dw/dx).
    """
    E, G = STEEL.E, STEEL.G
    A, Iy, Iz, J = section.A, section.Iy, section.Iz, section.J
    C = np.zeros((6, 6))
    C[0, 0] = L / (E * A)
    C[3, 3] = L / (G * J)
    C[1, 1] = L**3 / (3 * E * Iz)  # Fy -> uy
    C[5, 5] = L / (E * Iz)  # Mz -> rz
    C[1, 5] = C[5, 1] = L**2 / (2 * E * Iz)  # Mz -> uy, Fy -> rz
    C[2, 2] = L**3 / (3 * E * Iy)  # Fz -> uz
    C[4, 4] = L / (E * Iy)  # My -> ry
    C[2, 4] = C[4, 2] = -(L**2) / (2 * E * Iy)  # My -> uz, Fz -> ry
    return C


def rotate6(C, R):
    B = np.zeros((6, 6))
    B[:3, :3] = B[3:, 3:] = R
    return B @ C @ B.T


# --------------------------------------------------------------------------- pipeline
@functools.cache
def _robot(name):
    return pp.load_robot(DATA / f"{name}.urdf", geometry=False)


@functools.cache
def model(elements, mass="consistent", section=ROD, name="cantilever"):
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=STEEL,
            section=section,
            elements=elements,
            mass="material",
            tip=None,
            rotary_inertia=False,
        ),
        links={"beam": {"tip": "tip_frame"}},
    )
    return pp.build_model(
        pp.build_layout(_robot(name), spec), q=None, condensation="none", mass=mass
    )


@functools.cache
def spectrum(elements, mass="consistent"):
    """Frequencies (Hz) of the straight circular cantilever split by family.

    The beam lies on world x, so the families decouple exactly: axial {ux}, torsion {rx},
    bending {uy, uz, ry, rz}. A mode belongs to a family when more than 1 - 1e-9 of its
    kinetic energy ``phi^T M phi`` sits on that family's coordinates (round-off mixes
    nearly-degenerate modes of different families at the 1e-8 amplitude level).
    """
    m = model(elements, mass)
    # every mode up to 8 elements (the exact discrete checks need all N axial modes);
    # beyond, the lowest 60 hold the first 3 of each family (up to 32 elements)
    md = pp.compute_modes(m, m.n_dofs if elements <= 8 else 60)
    md.check(1e-8)
    # axis of each model coordinate: with condensation="none" on a clamped chain every
    # coordinate is one nodal DOF (one unit entry in its column of T Ts)
    Tf = np.asarray(m.elimination.T @ m.condensation.Ts)[: 6 * m.layout.n_nodes]
    assert np.all(np.sum(Tf != 0, axis=0) == 1)
    axis = np.argmax(np.abs(Tf), axis=0) % 6
    groups = {"axial": [0], "torsion": [3], "bending": [1, 2, 4, 5]}
    out = {k: [] for k in groups}
    for k in range(md.count):
        phi = md.shapes[:, k]
        share = {
            g: (phi * np.isin(axis, idx)) @ m.M @ (phi * np.isin(axis, idx))
            for g, idx in groups.items()
        }
        hits = [g for g, s in share.items() if s > 1 - 1e-9]
        assert len(hits) == 1, f"mode {k} ({md.frequencies_hz[k]:.3f} Hz) mixes families: {share}"
        out[hits[0]].append(md.frequencies_hz[k])
    assert md.n_zero == 0
    assert (
        len(out["axial"]) >= 3
        and len(out["torsion"]) >= 3
        and len(out["bending"]) >= 6
        or elements < 3
    )
    return {k: np.array(v) for k, v in out.items()}


def bending_errors(elements, mass="consistent", n=3):
    f = spectrum(elements, mass)["bending"][::2][:n]
    return f / bending_hz(ROD, L_STRAIGHT, len(f)) - 1.0


def orders(errors):
    e = np.abs(np.asarray(errors))
    return np.log2(e[:-1] / e[1:])


# --------------------------------------------------------------------------- frequencies
def test_reference_roots_match_table():
    assert np.allclose(BETA_L**2, [3.516015, 22.034492, 61.697214], rtol=0, atol=1e-6)


def test_bending_frequencies_8_elements():
    f = spectrum(8)["bending"]
    ref = bending_hz(ROD, L_STRAIGHT)
    # each bending frequency twice (two planes, Iy = Iz), to round-off
    assert f.size % 2 == 0
    np.testing.assert_allclose(f[1::2], f[0::2], rtol=1e-9)
    err = f[0::2][:3] / ref - 1.0
    # README: within 2.1e-6, 8.0e-5, 6.1e-4 of the exact roots (measured 2.08e-6, 8.00e-5,
    # 6.08e-4), from above (consistent mass, conforming elements)
    assert np.all((err > 0) & (err < [2.1e-6, 8.0e-5, 6.1e-4])), err


def test_bending_convergence_consistent_h4():
    ns = (2, 4, 8, 16)
    E = np.array([bending_errors(n) for n in ns])  # (refinement, mode)
    assert np.all(E > 0), "consistent mass + conforming elements must converge from above"
    assert np.all(np.diff(E, axis=0) < 0), E
    for mode in range(3):
        p = orders(E[:, mode])
        # asymptotic once there are >= 2 (mode + 1) elements, and errors >> round-off (1e-12)
        ok = [i for i in range(len(p)) if ns[i] >= 2 * (mode + 1) and E[i + 1, mode] > 1e-11]
        assert ok, mode
        assert np.all((p[ok] > 3.5) & (p[ok] < 4.5)), (mode, p)
        assert 3.8 < p[-1] < 4.2, (mode, p)


def test_bending_convergence_lumped_h2():
    ns = (4, 8, 16, 32)
    E = np.array([bending_errors(n, "lumped") for n in ns])
    assert np.all(np.diff(np.abs(E), axis=0) < 0), E
    # second-order method: |e1| <= 0.8 / N^2 (measured constant 0.65, see module doc)
    for n, e in zip(ns, E[:, 0]):
        assert abs(e) <= 0.8 / n**2, (n, e)
    assert abs(E[ns.index(16), 0]) < 5e-3
    for mode in range(3):
        p = orders(E[:, mode])
        ok = [i for i in range(len(p)) if ns[i] >= 4 * (mode + 1)]
        assert np.all((p[ok] > 1.8) & (p[ok] < 2.2)), (mode, p)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
@pytest.mark.parametrize("family", ["axial", "torsion"])
def test_axial_torsion_exact_discrete(mass, family):
    """Linear elements: the discrete chain's frequencies are known exactly (all N of them)."""
    N = 8
    c = (
        np.sqrt(STEEL.E / STEEL.rho)
        if family == "axial"
        else np.sqrt(STEEL.G * ROD.J / (STEEL.rho * ROD.Ip))
    )
    f = spectrum(N, mass)[family]
    assert f.size == N
    np.testing.assert_allclose(f, chain_hz(c, L_STRAIGHT, N, mass), rtol=1e-9)


@pytest.mark.parametrize("family", ["axial", "torsion"])
def test_axial_torsion_convergence_h2(family):
    c = (
        np.sqrt(STEEL.E / STEEL.rho)
        if family == "axial"
        else np.sqrt(STEEL.G * ROD.J / (STEEL.rho * ROD.Ip))
    )
    ref = rod_hz(c, L_STRAIGHT)
    ns = (4, 8, 16, 32)
    for mass, sign in (("consistent", 1.0), ("lumped", -1.0)):
        E = np.array([spectrum(n, mass)[family][:3] / ref - 1.0 for n in ns])
        assert np.all(sign * E > 0), (mass, E)  # consistent from above, lumped from below
        assert np.all(np.diff(np.abs(E), axis=0) < 0), (mass, E)
        for mode in range(3):
            p = orders(E[:, mode])
            ok = [i for i in range(len(p)) if ns[i] >= 2 * (mode + 1)]
            assert np.all((p[ok] > 1.9) & (p[ok] < 2.1)), (mass, mode, p)
    assert abs(spectrum(32)[family][0] / ref[0] - 1) < 1e-3


# --------------------------------------------------------------------------- statics
@pytest.mark.parametrize("elements", [1, 8])
def test_tip_loads_exact(elements):
    m = model(elements)
    E, G, A, I, J, L = STEEL.E, STEEL.G, ROD.A, ROD.Iy, ROD.J, L_STRAIGHT
    P, T = 100.0, 7.0
    u = pp.static_deflection(m, [("tip_frame", [0, 0, -P, 0, 0, 0])]).displacement("tip_frame")
    np.testing.assert_allclose(u[2], -P * L**3 / (3 * E * I), rtol=1e-9)
    np.testing.assert_allclose(u[4], P * L**2 / (2 * E * I), rtol=1e-9)  # r_y = -dw/dx > 0
    assert np.all(np.abs(u[[0, 1, 3, 5]]) < 1e-9 * abs(u[2]))
    u = pp.static_deflection(m, [("tip_frame", [0, P, 0, 0, 0, 0])]).displacement("tip_frame")
    np.testing.assert_allclose(u[1], P * L**3 / (3 * E * I), rtol=1e-9)
    np.testing.assert_allclose(u[5], P * L**2 / (2 * E * I), rtol=1e-9)
    u = pp.static_deflection(m, [("tip_frame", [P, 0, 0, 0, 0, 0])]).displacement("tip_frame")
    np.testing.assert_allclose(u[0], P * L / (E * A), rtol=1e-9)
    u = pp.static_deflection(m, [("tip_frame", [0, 0, 0, T, 0, 0])]).displacement("tip_frame")
    np.testing.assert_allclose(u[3], T * L / (G * J), rtol=1e-9)
    assert np.all(np.abs(u[[0, 1, 2, 4, 5]]) < 1e-9 * abs(u[3]))


@pytest.mark.parametrize("elements", [1, 8])
def test_compliance_straight_circle(elements):
    C = pp.cartesian_compliance(model(elements), "tip_frame")
    ref = cantilever_compliance_local(ROD, L_STRAIGHT)  # local axes = world axes here
    # README: the 6x6 tip compliance equals the closed form to 3e-12 (max |C - ref| / max |ref|;
    # measured 2.8e-16 with 1 element, 2.2e-13 with 8)
    np.testing.assert_allclose(C, ref, rtol=0, atol=3e-12 * np.abs(ref).max())
    # entry by entry too (measured 4.5e-13 with 8 elements), and the zeros stay zero
    nz = ref != 0
    np.testing.assert_allclose(C[nz], ref[nz], rtol=2e-12)
    assert np.abs(C[~nz]).max() <= 1e-14 * np.abs(ref).max()  # measured: exactly 0


RECT = Rectangle(0.03, 0.012)  # width along section y, height along section z: Iz = 6.25 Iy


@pytest.mark.parametrize("elements", [1, 8])
def test_rotated_rectangle(elements):
    """Beam along no world axis, rectangle section: Iy vs Iz, loads in both transverse
    directions, the compliance 6x6 vs the rotated closed form."""
    m = model(elements, section=RECT, name="cantilever_rotated")
    R = rpy_matrix(*RPY_ROTATED)  # beam link axes in world (columns)
    L = L_ROTATED
    # the geometry is what the URDF says
    np.testing.assert_allclose(
        m.structure.nodes[m.layout.body("beam").nodes[-1]], ORIGIN_ROTATED + R[:, 0] * L, atol=1e-12
    )
    # section axes follow the link axes: width along link y (Rectangle docstring)
    np.testing.assert_allclose(
        m.structure.el_R, np.broadcast_to(R, m.structure.el_R.shape), atol=1e-12
    )
    E, P = STEEL.E, 50.0
    ex, ey, ez = R.T
    for direction, I, other in ((ey, RECT.Iz, ez), (ez, RECT.Iy, ey)):
        u = pp.static_deflection(m, [("tip_frame", np.r_[P * direction, 0, 0, 0])]).displacement(
            "tip_frame"
        )
        d = P * L**3 / (3 * E * I)
        np.testing.assert_allclose(u[:3] @ direction, d, rtol=1e-9)
        assert abs(u[:3] @ other) < 1e-9 * d and abs(u[:3] @ ex) < 1e-9 * d
        # tip rotation P L^2 / 2EI about the axis ex x direction
        np.testing.assert_allclose(
            u[3:],
            np.cross(ex, direction) * P * L**2 / (2 * E * I),
            rtol=0,
            atol=1e-9 * P * L**2 / (2 * E * I),
        )
    assert RECT.Iz / RECT.Iy > 6  # the two directions really differ
    u = pp.static_deflection(m, [("tip_frame", np.r_[P * ex, 0, 0, 0])]).displacement("tip_frame")
    np.testing.assert_allclose(
        u[:3], ex * P * L / (E * RECT.A), rtol=0, atol=1e-9 * P * L / (E * RECT.A)
    )
    u = pp.static_deflection(m, [("tip_frame", np.r_[0, 0, 0, P * ex])]).displacement("tip_frame")
    np.testing.assert_allclose(
        u[3:], ex * P * L / (STEEL.G * RECT.J), rtol=0, atol=1e-9 * P * L / (STEEL.G * RECT.J)
    )
    C = pp.cartesian_compliance(m, "tip_frame")
    # compliance() symmetrises its result: check Maxwell-Betti on raw deflections instead
    D = np.column_stack(
        [
            pp.static_deflection(m, [("tip_frame", np.eye(6)[k])]).displacement("tip_frame")
            for k in range(6)
        ]
    )
    np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-12 * np.abs(D).max())
    np.testing.assert_allclose(C, D, rtol=0, atol=1e-12 * np.abs(D).max())
    w = np.linalg.eigvalsh(C)
    assert w.min() > 0, w
    ref = rotate6(cantilever_compliance_local(RECT, L), R)
    # README: the tip compliance equals the closed form to 3e-12 (measured 4.7e-13 with 1
    # element, 2.0e-12 with 8)
    np.testing.assert_allclose(C, ref, rtol=0, atol=3e-12 * np.abs(ref).max())
    # entry-wise too (the small entries are not hidden by the large ones; measured 5.4e-11)
    big = np.abs(ref) > 1e-6 * np.abs(ref).max()
    assert big.all()  # the rotation fills the matrix: every entry is checked
    np.testing.assert_allclose(C[big], ref[big], rtol=2e-10)


def test_rotated_rectangle_bending_frequencies():
    """Two distinct bending families (Iz along link y, Iy along link z) in the rotated beam."""
    m = model(16, section=RECT, name="cantilever_rotated")
    md = pp.compute_modes(m, 12)
    R = rpy_matrix(*RPY_ROTATED)
    ex, ey, ez = R.T
    soft, stiff = [], []  # bending about link z (deflection along ey, Iz) is the stiff one
    for k in range(md.count):
        t = md.nodal[k][:, :3]
        ay, az, ax = np.linalg.norm(t @ ey), np.linalg.norm(t @ ez), np.linalg.norm(t @ ex)
        if az > 1e6 * max(ay, ax):
            soft.append(md.frequencies_hz[k])
        elif ay > 1e6 * max(az, ax):
            stiff.append(md.frequencies_hz[k])
    # 16 elements: h^4 errors 1.3e-7, 5.1e-6, 4.0e-5 on f1..f3 (same as the straight beam)
    for got, I, n in ((soft, RECT.Iy, 3), (stiff, RECT.Iz, 2)):
        err = np.array(got[:n]) / bending_hz(RECT, L_ROTATED, n, I=I) - 1
        assert np.all((err > 0) & (err < [2e-7, 1e-5, 1e-4][:n])), err
