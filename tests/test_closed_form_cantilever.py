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
  Its leading term is the bulk dispersion of cubic Hermite elements, ``w_h^2 / w^2 = 1 +
  (k h)^4 / 720``: ``e_n = (beta_n h)^4 / 1440`` (2.10e-6 for f1 at 8 elements), to within its
  next term, ``O((beta_n h)^2)`` relative (measured <= 0.12 (beta_n h)^2).
* lumped mass, bending: error ~ h^2 (the diagonal mass is only second-order accurate);
  f1 error -3.9e-2, -1.0e-2, -2.5e-3, -6.4e-4 at 4, 8, 16, 32 elements. First-order
  perturbation gives ``e_n = -C_n / N^2`` (L = 1): the lumped translational masses integrate
  the kinetic energy ``int w^2`` by the trapezoid rule, off by ``(h^2 / 12) [d(w^2)/dx]_0^L =
  (h^2 / 6) w(L) w'(L)`` (w = 0 at the clamp), and the rotational masses ``m h^2 / 24`` per
  element end add a rotary inertia ``(h^2 / 12) int w'^2``; f moves by half the relative
  change of the kinetic energy: ``C_n = (2 w(L) w'(L) + int w'^2) / (24 int w^2)`` on the
  cantilever mode shape (0.6525, 2.944, 5.837), checked to within the next term,
  ``O((beta_n h)^2)`` relative. The h^2 regime starts at ~4n elements for mode n.
* axial / torsion (linear elements): error ~ h^2, from above with consistent mass, from
  below with lumped mass (``(k h)^2 / 24`` to leading order, ``k = (2n - 1) pi / (2 L)``);
  the discrete frequencies are known exactly and are checked to round-off.

Round-off bounds come from ``tests/tolerances.py``: per mode ``w2_roundoff`` for the
frequencies (half of it: ``f ~ sqrt(lambda)``; the dense shift-invert solver's high modes are
bounded by its ``eps mu_max`` term: 1.8e-10 measured on the 8th axial mode at 8 elements, where
``eig_roundoff`` alone gives 1e-14), and for statics the Cholesky solve with ``K``:
the computed ``x = K^-1 b`` solves ``(K + E) x = b``, ``|E| <= FACTOR eps |K|`` (Jacobi-scaled),
so a response ``e^T K^-1 f`` moves by at most ``roundoff(K) sqrt(e^T C e f^T C f)``
(Cauchy-Schwarz in the K inner product; ``C`` the compliance): :func:`static_atol`.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from tolerances import EPS, FACTOR, roundoff, w2_roundoff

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
    # to full precision: brentq's rtol at 4.5 eps (its floor is 4 eps)
    return np.array(
        [brentq(f, (k - 1) * np.pi, k * np.pi, xtol=1e-15, rtol=1e-15) for k in range(1, n + 1)]
    )


BETA_L = _cantilever_roots()


def hermite_lead(N, n=3):
    """Leading relative error of f_n with N consistent-mass cubic Hermite elements (module doc):
    ``(beta_n h)^4 / 1440``, h = L / N."""
    return (BETA_L[:n] / N) ** 4 / 1440


def lumped_constants(n=3):
    """C_n of the lumped-mass error ``e_n ~ -C_n / N^2`` (module doc), from the cantilever mode
    shape on x in [0, 1]."""

    def shape(x, b):  # the mode shape w and its slope w' (x in [0, 1])
        sig = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
        w = np.cosh(b * x) - np.cos(b * x) - sig * (np.sinh(b * x) - np.sin(b * x))
        return w, b * (np.sinh(b * x) + np.sin(b * x) - sig * (np.cosh(b * x) - np.cos(b * x)))

    out = []
    for b in BETA_L[:n]:
        w2 = quad(lambda x, b=b: shape(x, b)[0] ** 2, 0, 1)[0]
        dw2 = quad(lambda x, b=b: shape(x, b)[1] ** 2, 0, 1)[0]
        w, dw = shape(1.0, b)
        out.append((2 * w * dw + dw2) / (24 * w2))
    return np.array(out)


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


def assert_within(actual, desired, atol):
    """``|actual - desired| <= atol`` elementwise, ``atol`` an array (numpy's assert_allclose
    takes scalar tolerances only)."""
    err = np.abs(np.asarray(actual, float) - np.asarray(desired, float))
    atol = np.broadcast_to(np.asarray(atol, float), err.shape)
    ratio = np.divide(err, atol, out=np.where(err > 0, np.inf, 0.0), where=atol > 0)
    assert np.all(err <= atol), f"max |actual - desired| / atol = {ratio.max():.3g}"


def static_atol(m, C, f=None):
    """Round-off bound of the static responses of model m (module doc), C its exact compliance:
    of each entry of C when ``f`` is None (``roundoff(K) sqrt(C_ii C_jj)``), else of each
    component of the deflection ``C f`` (``roundoff(K) sqrt(C_ii f^T C f)``)."""
    d = np.sqrt(np.diag(C))
    if f is None:
        return roundoff(m.K) * np.outer(d, d)
    f = np.asarray(f, float)
    return roundoff(m.K) * d * np.sqrt(f @ C @ f)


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
def _spectrum(elements, mass="consistent"):
    """Frequencies (Hz) of the straight circular cantilever split by family, and their
    relative round-off bounds (half of ``eig_roundoff``: ``f ~ sqrt(lambda)``).

    The beam lies on world x, so the families decouple exactly: axial {ux}, torsion {rx},
    bending {uy, uz, ry, rz}. A mode belongs to a family when more than 1 - 1e-9 of its
    kinetic energy ``phi^T M phi`` sits on that family's coordinates: round-off mixes the
    families' coordinates by ~ eps (measured: 1 - share <= 9e-16, the other families' shares
    <= 1e-17), far from the threshold on both sides.
    """
    m = model(elements, mass)
    # every mode up to 8 elements (the exact discrete checks need all N axial modes);
    # beyond, the lowest 60 hold the first 3 of each family (up to 32 elements)
    md = pp.compute_modes(m, m.n_dofs if elements <= 8 else 60)
    bound = w2_roundoff(md)
    # the relative eigen residuals and M-orthonormality error are at most ~ the eigenvalues'
    # round-off (the largest bound here; measured <= 0.24 of it)
    md.check(float(bound.max()))
    # axis of each model coordinate: with condensation="none" on a clamped chain every
    # coordinate is one nodal DOF (one unit entry in its column of T Ts)
    Tf = np.asarray(m.elimination.T @ m.condensation.Ts)[: 6 * m.layout.n_nodes]
    assert np.all(np.sum(Tf != 0, axis=0) == 1)
    axis = np.argmax(np.abs(Tf), axis=0) % 6
    groups = {"axial": [0], "torsion": [3], "bending": [1, 2, 4, 5]}
    out = {k: [] for k in groups}
    tol = {k: [] for k in groups}
    for k in range(md.count):
        phi = md.shapes[:, k]
        share = {
            g: (phi * np.isin(axis, idx)) @ m.M @ (phi * np.isin(axis, idx))
            for g, idx in groups.items()
        }
        hits = [g for g, s in share.items() if s > 1 - 1e-9]
        assert len(hits) == 1, f"mode {k} ({md.frequencies_hz[k]:.3f} Hz) mixes families: {share}"
        out[hits[0]].append(md.frequencies_hz[k])
        tol[hits[0]].append(0.5 * bound[k])
    assert md.n_zero == 0
    assert (
        len(out["axial"]) >= 3
        and len(out["torsion"]) >= 3
        and len(out["bending"]) >= 6
        or elements < 3
    )
    return {k: np.array(v) for k, v in out.items()}, {k: np.array(v) for k, v in tol.items()}


def spectrum(elements, mass="consistent"):
    """Frequencies (Hz) of the straight circular cantilever by family (:func:`_spectrum`)."""
    return _spectrum(elements, mass)[0]


def spectrum_tol(elements, mass="consistent"):
    """Relative round-off bounds of :func:`spectrum`'s frequencies, by family."""
    return _spectrum(elements, mass)[1]


def bending_errors(elements, mass="consistent", n=3):
    f = spectrum(elements, mass)["bending"][::2][:n]
    return f / bending_hz(ROD, L_STRAIGHT, len(f)) - 1.0


def orders(errors):
    e = np.abs(np.asarray(errors))
    return np.log2(e[:-1] / e[1:])


# --------------------------------------------------------------------------- frequencies
def test_reference_roots_match_table():
    # the table's 6 decimals: half a unit of the last one
    np.testing.assert_allclose(BETA_L**2, [3.516015, 22.034492, 61.697214], rtol=0, atol=5e-7)


def test_bending_frequencies_8_elements():
    f, tol = spectrum(8)["bending"], spectrum_tol(8)["bending"]
    ref = bending_hz(ROD, L_STRAIGHT)
    # each bending frequency twice (two planes, Iy = Iz), to the round-off of both
    assert f.size % 2 == 0
    assert_within(f[1::2], f[0::2], (tol[0::2] + tol[1::2]) * f[0::2])
    err = f[0::2][:3] / ref - 1.0
    # README: within 2.1e-6, 8.0e-5, 6.1e-4 of the exact roots (measured 2.08e-6, 8.00e-5,
    # 6.08e-4), from above (consistent mass, conforming elements): the leading term
    # (beta_n h)^4 / 1440 to within its next one, O((beta_n h)^2) relative (module doc)
    assert np.all(err > 0), err
    lead = hermite_lead(8)
    assert_within(err, lead, (BETA_L / 8) ** 2 * lead)


def test_bending_convergence_consistent_h4():
    ns = (2, 4, 8, 16)
    E = np.array([bending_errors(n) for n in ns])  # (refinement, mode)
    R = np.array([spectrum_tol(n)["bending"][::2][:3] for n in ns])  # their round-off
    assert np.all(E > 0), "consistent mass + conforming elements must converge from above"
    assert np.all(np.diff(E, axis=0) < 0), E
    for mode in range(3):
        p = orders(E[:, mode])
        # asymptotic once there are >= 2 (mode + 1) elements (p - 4 = O((beta h)^2), the next
        # term), and errors >= 100 x their round-off (p then moves by <= 0.03)
        ok = [
            i
            for i in range(len(p))
            if ns[i] >= 2 * (mode + 1) and E[i + 1, mode] > 100 * R[i + 1, mode]
        ]
        assert ok, mode
        assert np.all((p[ok] > 3.5) & (p[ok] < 4.5)), (mode, p)
        assert 3.8 < p[-1] < 4.2, (mode, p)


def test_bending_convergence_lumped_h2():
    ns = (4, 8, 16, 32)
    E = np.array([bending_errors(n, "lumped") for n in ns])
    assert np.all(np.diff(np.abs(E), axis=0) < 0), E
    # second-order method: e_n = -C_n / N^2 to within the next term, O((beta_n h)^2) relative
    # (module doc; measured <= 0.25 (beta_n h)^2), where beta_n h <= 1
    C = lumped_constants()
    for n, e in zip(ns, E):
        k = BETA_L / n <= 1.0
        assert_within(e[k] * n**2, -C[k], (BETA_L[k] / n) ** 2 * C[k])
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
    f, tol = spectrum(N, mass)[family], spectrum_tol(N, mass)[family]
    assert f.size == N
    # the eigensolver's round-off per mode (chain_hz's own few roundings: FACTOR eps)
    ref = chain_hz(c, L_STRAIGHT, N, mass)
    assert_within(f, ref, (tol + FACTOR * EPS) * ref)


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
            ok = [i for i in range(len(p)) if ns[i] >= 2 * (mode + 1)]  # p - 2 = O((k h)^2)
            assert np.all((p[ok] > 1.9) & (p[ok] < 2.1)), (mass, mode, p)
    # consistent mass: the leading term (k h)^2 / 24 (module doc), to within O((k h)^2) relative
    kh = np.pi / 2 / 32
    np.testing.assert_allclose(spectrum(32)[family][0] / ref[0] - 1, kh**2 / 24, rtol=kh**2, atol=0)


# --------------------------------------------------------------------------- statics
@pytest.mark.parametrize("elements", [1, 8])
def test_tip_loads_exact(elements):
    """Cubic Hermite elements are exact for tip loads: every deflection is the closed form
    ``C f`` to the round-off of the solve (:func:`static_atol`), the zeros included."""
    m = model(elements)
    E, G, A, I, J, L = STEEL.E, STEEL.G, ROD.A, ROD.Iy, ROD.J, L_STRAIGHT
    C = cantilever_compliance_local(ROD, L)  # local axes = world axes here
    P, T = 100.0, 7.0
    for f in ([0, 0, -P, 0, 0, 0], [0, P, 0, 0, 0, 0], [P, 0, 0, 0, 0, 0], [0, 0, 0, T, 0, 0]):
        u = pp.static_deflection(m, [("tip_frame", f)]).displacement("tip_frame")
        assert_within(u, C @ f, static_atol(m, C, f))
    # those are the closed forms (r_y = -dw/dx > 0 under a downward load), evaluated in
    # another order: a few roundings
    same = lambda x: pytest.approx(x, rel=FACTOR * EPS, abs=0)  # noqa: E731
    assert C[2, 2] * -P == same(-P * L**3 / (3 * E * I)) and C[4, 2] * -P == same(
        P * L**2 / (2 * E * I)
    )
    assert C[0, 0] == same(L / (E * A)) and C[3, 3] == same(L / (G * J))


@pytest.mark.parametrize("elements", [1, 8])
def test_compliance_straight_circle(elements):
    m = model(elements)
    C = pp.cartesian_compliance(m, "tip_frame")
    ref = cantilever_compliance_local(ROD, L_STRAIGHT)  # local axes = world axes here
    # README: the 6x6 tip compliance equals the closed form to round-off, entry by entry
    # (measured 2.2e-13 of max |C| with 8 elements; the zeros exactly 0)
    assert_within(C, ref, static_atol(m, ref))


RECT = Rectangle(0.03, 0.012)  # width along section y, height along section z: Iz = 6.25 Iy


@pytest.mark.parametrize("elements", [1, 8])
def test_rotated_rectangle(elements):
    """Beam along no world axis, rectangle section: Iy vs Iz, loads in both transverse
    directions, the compliance 6x6 vs the rotated closed form."""
    m = model(elements, section=RECT, name="cantilever_rotated")
    R = rpy_matrix(*RPY_ROTATED)  # beam link axes in world (columns)
    L = L_ROTATED
    # the geometry is what the URDF says, to the round-off of the placements (lever arms of
    # ~1 m, unit rotations)
    tip = ORIGIN_ROTATED + R[:, 0] * L
    np.testing.assert_allclose(
        m.structure.nodes[m.layout.body("beam").nodes[-1]], tip, rtol=0, atol=FACTOR * EPS
    )
    # section axes follow the link axes: width along link y (Rectangle docstring)
    np.testing.assert_allclose(
        m.structure.el_R, np.broadcast_to(R, m.structure.el_R.shape), rtol=0, atol=FACTOR * EPS
    )
    E, P = STEEL.E, 50.0
    ex, ey, ez = R.T
    Cw = rotate6(cantilever_compliance_local(RECT, L), R)  # the closed form, world axes
    r = roundoff(m.K)

    def atol(f, e):  # round-off of the response e^T u under the load f (module doc)
        return r * np.sqrt((e @ Cw @ e) * (f @ Cw @ f))

    e6 = lambda v: np.r_[v, 0, 0, 0]  # noqa: E731  a translation direction
    for direction, I, other in ((ey, RECT.Iz, ez), (ez, RECT.Iy, ey)):
        f = np.r_[P * direction, 0, 0, 0]
        u = pp.static_deflection(m, [("tip_frame", f)]).displacement("tip_frame")
        d = P * L**3 / (3 * E * I)
        np.testing.assert_allclose(u[:3] @ direction, d, rtol=0, atol=atol(f, e6(direction)))
        assert abs(u[:3] @ other) <= atol(f, e6(other)) and abs(u[:3] @ ex) <= atol(f, e6(ex))
        # tip rotation P L^2 / 2EI about the axis ex x direction
        rot = np.cross(ex, direction) * P * L**2 / (2 * E * I)
        assert_within(u[3:], rot, static_atol(m, Cw, f)[3:])
    assert RECT.Iz / RECT.Iy > 6  # the two directions really differ
    f = np.r_[P * ex, 0, 0, 0]
    u = pp.static_deflection(m, [("tip_frame", f)]).displacement("tip_frame")
    assert_within(u[:3], ex * P * L / (E * RECT.A), static_atol(m, Cw, f)[:3])
    f = np.r_[0, 0, 0, P * ex]
    u = pp.static_deflection(m, [("tip_frame", f)]).displacement("tip_frame")
    assert_within(u[3:], ex * P * L / (STEEL.G * RECT.J), static_atol(m, Cw, f)[3:])
    C = pp.cartesian_compliance(m, "tip_frame")
    # compliance() symmetrises its result: check Maxwell-Betti on raw deflections instead
    D = np.column_stack(
        [
            pp.static_deflection(m, [("tip_frame", np.eye(6)[k])]).displacement("tip_frame")
            for k in range(6)
        ]
    )
    tol = static_atol(m, Cw)  # of each entry (D_ij and D_ji: twice; C their mean: once)
    assert_within(D, D.T, 2 * tol)
    assert_within(C, D, tol)
    w = np.linalg.eigvalsh(C)
    assert w.min() > 0, w
    # README: the tip compliance equals the closed form to round-off, entry by entry (measured
    # 3.3e-12 of max |C| with 8 elements, where eps cond(K scaled) = 1.9e-10; 4.7e-13 with 1)
    big = np.abs(Cw) > 1e-6 * np.abs(Cw).max()
    assert big.all()  # the rotation fills the matrix: every entry is checked
    assert_within(C, Cw, tol)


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
        # the families are 2.5x apart in frequency: round-off mixes them by ~ eps, far below
        # the 1e-6 amplitude ratio that classifies them
        if az > 1e6 * max(ay, ax):
            soft.append(md.frequencies_hz[k])
        elif ay > 1e6 * max(az, ax):
            stiff.append(md.frequencies_hz[k])
    # 16 elements: from above, the leading term (beta_n h)^4 / 1440 of the straight beam
    # (1.3e-7, 5.1e-6, 4.0e-5 on f1..f3) to within O((beta_n h)^2) relative (module doc)
    for got, I, n in ((soft, RECT.Iy, 3), (stiff, RECT.Iz, 2)):
        err = np.array(got[:n]) / bending_hz(RECT, L_ROTATED, n, I=I) - 1
        assert np.all(err > 0), err
        lead = hermite_lead(16, n)
        assert_within(err, lead, (BETA_L[:n] / 16) ** 2 * lead)
