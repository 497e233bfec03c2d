"""Timoshenko beams (``LinkSpec.beam = "timoshenko"``): closed forms, FE cross-checks, spec.

URDFs: ``tests/data/cantilever.urdf`` (L = 1 m on world x, clamped by the locked ``j1``) and
``cantilever_rotated.urdf`` (L = 0.8 m on no world axis). Steel E = 210 GPa, nu = 0.3,
rho = 7850 kg/m^3. Every reference is computed here, nothing is taken from pkm_pin:

* statics: the clamped Timoshenko beam ``P L^3 / (3 E I) + P L / (k G A)``, any element count;
* frequencies: roots of Huang's (1961) clamped-free frequency equation, checked against the
  4x4 transfer matrix ``expm(S L)`` of ``k G A (w'' - psi') + rho A om^2 w = 0``,
  ``E I psi'' + k G A (w' - psi) + rho I om^2 psi = 0`` (``w = psi = 0`` at the root,
  ``E I psi' = k G A (w' - psi) = 0`` at the tip);
* element matrices: the energies of the exact static solutions (shape functions of Friedman &
  Kosmatka 1993) built here from the static equations, Gauss-integrated.

Measured f_n errors of the consistent mass (solid circle, k = 0.8864; 8 / 16 elements), from
above, O(h^2): the shear strain is constant in each element (Euler's h^4 is the slender limit)::

    L/d = 3: f1 1.44e-4 / 3.59e-5, f2 3.17e-3 / 7.94e-4, f3 1.55e-2 / 3.90e-3
    L/d = 4: f1 8.67e-5 / 2.14e-5, f2 2.31e-3 / 5.76e-4, f3 1.24e-2 / 3.11e-3
    L/d = 5: f1 5.77e-5 / 1.41e-5, f2 1.72e-3 / 4.25e-4, f3 9.95e-3 / 2.48e-3
    L/d = 6: f1 4.13e-5 / 1.00e-5, f2 1.32e-3 / 3.23e-4, f3 8.08e-3 / 2.00e-3

Lumped mass at L/d = 4: f1 -2.35e-3 (16 el.), -5.88e-4 (32), from below, O(h^2). Shear and
rotary inertia lower the closed-form f1 by 5.71, 3.36, 2.20, 1.54 % at L/d = 3, 4, 5, 6, and
by 5.7e-5 at L/d = 100 (f2: 4.0e-4, f3: 9.4e-4), falling as (d/L)^2.
"""

from __future__ import annotations

import atexit
import dataclasses
import functools
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

import pkm_pin as pp
from pkm_pin.elastic import beam as bm
from pkm_pin.elastic.assembly import element_matrices
from pkm_pin.errors import SpecError
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle, Rectangle, RectTube, Section, Tube
from pkm_pin.spec.toml_io import spec_from_toml_string, spec_to_toml_string

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
E, G, RHO, NU = STEEL.E, STEEL.G, STEEL.rho, STEEL.nu
BOX = RectTube(0.3, 0.2, 0.02)  # ky != kz, Iy != Iz: the two planes are told apart


# --------------------------------------------------------------------------- references
def huang(w, L, A, I, k):
    """Huang's clamped-free function of w (rad/s), zero at the modes, below ``b r s = 1``:
    ``2 + (b^2 (r^2 - s^2)^2 + 2) ch(b a) cos(b c) - b (r^2 + s^2) sh(b a) sin(b c) / sqrt(1 -
    b^2 r^2 s^2)``, ``b^2 = rho A L^4 w^2 / (E I)``, ``r^2 = I / (A L^2)``, ``s^2 = E I / (k A G
    L^2)``, ``a, c = sqrt((sqrt((r^2 - s^2)^2 + 4 / b^2) -/+ (r^2 + s^2)) / 2)``."""
    b = math.sqrt(RHO * A * L**4 * w * w / (E * I))
    r2, s2 = I / (A * L * L), E * I / (k * A * G * L * L)
    root = math.sqrt((r2 - s2) ** 2 + 4.0 / b**2)
    a, c = math.sqrt((root - r2 - s2) / 2.0), math.sqrt((root + r2 + s2) / 2.0)
    g = b * (r2 + s2) / math.sqrt(1.0 - b * b * r2 * s2)
    ca, sa = math.cosh(b * a) * math.cos(b * c), math.sinh(b * a) * math.sin(b * c)
    return 2 + (b * b * (r2 - s2) ** 2 + 2) * ca - g * sa


def transfer(w, L, A, I, k):
    """The same condition from the transfer matrix of the ODEs, state ``[w, w', psi, psi']``."""
    kga, ei = k * G * A, E * I
    S = np.array(
        [[0, 1, 0, 0], [-RHO * A * w * w / kga, 0, 0, 1], [0, 0, 0, 1]]
        + [[0, -kga / ei, kga / ei - RHO * w * w / E, 0]]
    )
    P = sla.expm(S * L)  # root (w', psi') free; tip psi' = 0 and w' - psi = 0
    return P[3, 1] * (P[1, 3] - P[2, 3]) - P[3, 3] * (P[1, 1] - P[2, 1])


def euler_f1(sec, L=1.0):
    return 1.8751040687119611**2 / (2 * math.pi * L * L) * math.sqrt(E * sec.Iy / (RHO * sec.A))


def closed_form_hz(fn, sec, n=3, L=1.0):
    """Lowest n roots (Hz) of ``fn`` for a circular section: scanned, refined by brentq."""
    k = 6 * (1 + NU) / (7 + 6 * NU)  # Cowper's solid circle, not taken from the code
    cutoff = math.sqrt(k * G * sec.A / (RHO * sec.Iy))  # b r s = 1: the second spectrum
    ws = np.linspace(1.0, min(2 * math.pi * euler_f1(sec, L) * 40.0, 0.999 * cutoff), 4000)
    args = (L, sec.A, sec.Iy, k)
    v = np.sign([fn(w, *args) for w in ws])
    cross = np.flatnonzero(v[:-1] != v[1:])[:n]
    w = [brentq(fn, ws[i], ws[i + 1], args=args, xtol=1e-13) for i in cross]
    return np.array(w) / (2 * math.pi)


def static_shapes(x, L, EI, kGA):
    """Exact static shape functions on (w1, t1, w2, t2) at x (``t`` the section rotation psi):
    rows w, w', psi, psi'. Static solutions: ``psi = b0 + b1 x + b2 x^2``, constant shear
    ``Q = kGA (w' - psi) = -EI psi'' = -2 EI b2``, so ``w = c0 + b0 x + b1 x^2/2 + b2 (x^3/3 -
    2 EI x / kGA)``; the coefficients ``(c0, b0, b1, b2)`` follow from the end values."""

    def basis(x):
        e = 2 * EI / kGA
        return np.array(
            [[1, x, x * x / 2, x**3 / 3 - e * x], [0, 1, x, x * x - e]]
            + [[0, 1, x, x * x], [0, 0, 1, 2 * x]]
        )

    C = np.array([basis(0.0)[0], basis(0.0)[2], basis(L)[0], basis(L)[2]])
    return basis(x) @ np.linalg.inv(C)


# --------------------------------------------------------------------------- pipeline
@functools.cache
def model(sec, elements, beam="timoshenko", mass="consistent", name="cantilever"):
    ls = LinkSpec(material=STEEL, section=sec, elements=elements, beam=beam)
    spec = ElasticSpec(defaults=ls, links={"beam": {"tip": "tip_frame"}})
    robot = pp.load_robot(DATA / f"{name}.urdf", geometry=False)
    return pp.build_model(pp.build_layout(robot, spec), q=None, condensation="none", mass=mass)


@functools.cache
def bending_hz(sec, elements, beam="timoshenko", mass="consistent"):
    """Bending frequencies (Hz, one per degenerate pair) of the straight circular cantilever:
    modes with more than 1 - 1e-9 of their kinetic energy on uy, uz, ry, rz."""
    m = model(sec, elements, beam, mass)
    md = pp.compute_modes(m, min(24, m.n_dofs))
    Tf = np.asarray(m.elimination.T @ m.condensation.Ts)[: 6 * m.layout.n_nodes]
    on = np.isin(np.argmax(np.abs(Tf), axis=0) % 6, [1, 2, 4, 5])
    share = [(md.shapes[:, k] * on) @ m.M @ (md.shapes[:, k] * on) for k in range(md.count)]
    f = md.frequencies_hz[np.array(share) > 1 - 1e-9]
    f = f[: len(f) // 2 * 2]
    np.testing.assert_allclose(f[1::2], f[0::2], rtol=1e-9)  # two planes, Iy = Iz
    return f[0::2]


def tip(m, load):
    return pp.static_deflection(m, [("tip_frame", load)]).displacement("tip_frame")


# --------------------------------------------------------------------------- sections
def test_cowper_shear_coefficients():
    circle, rect = 6 * (1 + NU) / (7 + 6 * NU), 10 * (1 + NU) / (12 + 11 * NU)
    assert Circle(0.1).shear_coefficients(NU) == pytest.approx((circle, circle), rel=1e-15)
    assert (circle, rect) == pytest.approx((0.886364, 0.849673), abs=1e-6)
    assert Circle(0.1).shear_coefficients(0.0)[0] == pytest.approx(6 / 7, rel=1e-15)
    assert Rectangle(0.1, 0.03).shear_coefficients(NU) == pytest.approx((rect, rect), rel=1e-15)
    m2 = (0.052 / 0.06) ** 2  # hollow circle, m = d / D
    hollow = 6 * (1 + NU) * (1 + m2) ** 2 / ((7 + 6 * NU) * (1 + m2) ** 2 + (20 + 12 * NU) * m2)
    assert Tube(0.06, 0.004).shear_coefficients(NU)[0] == pytest.approx(hollow, rel=1e-14)
    assert Tube(0.1, 0.05 * (1 - 1e-9)).shear_coefficients(NU)[0] == pytest.approx(circle, 1e-9)
    thin = 2 * (1 + NU) / (4 + 3 * NU)  # thin tube
    assert Tube(0.1, 1e-7).shear_coefficients(NU)[0] == pytest.approx(thin, rel=1e-5)
    sq = 20 * (1 + NU) / (48 + 39 * NU)  # thin square box
    assert RectTube(0.1, 0.1, 1e-6).shear_coefficients(NU) == pytest.approx((sq, sq), rel=1e-12)
    ky, kz = RectTube(0.1, 0.05, 0.002).shear_coefficients(NU)
    assert 0 < kz < ky < 1  # a wide box shears more easily along its short (z) webs
    flat = RectTube(0.1, 1e3, 1e-3).shear_coefficients(NU)[1]  # flanges -> 0: two webs
    assert flat == pytest.approx(rect, rel=1e-3)


def test_element_matrices_are_the_energies_of_the_exact_static_solutions():
    Iy, Iz, J, Ip, A, L, ky, kz = 2e-6, 5e-6, 4e-6, 7e-6, 3e-3, 0.3, 0.7, 0.5
    K = bm.timoshenko_stiffness_local(E, G, A, Iy, Iz, J, L, ky, kz)[0]
    M = bm.timoshenko_mass_local(RHO, E, G, A, Iy, Iz, Ip, L, ky, kz)[0]
    phi = bm.shear_parameters(E, G, A, Iy, Iz, L, ky, kz)
    assert phi[0][0] == pytest.approx(12 * E * Iz / (ky * G * A * L * L), rel=1e-15)
    assert phi[1][0] == pytest.approx(12 * E * Iy / (kz * G * A * L * L), rel=1e-15)
    g, wq = np.polynomial.legendre.leggauss(8)
    for dofs, I, k, sign in (([1, 5, 7, 11], Iz, ky, 1), ([2, 4, 8, 10], Iy, kz, -1)):
        Kq, Mq = np.zeros((4, 4)), np.zeros((4, 4))
        for x, w in zip(L * (g + 1) / 2, wq * L / 2):
            Nw, dNw, Np, dNp = static_shapes(x, L, E * I, k * G * A)
            gam = dNw - Np
            Kq += w * (E * I * np.outer(dNp, dNp) + k * G * A * np.outer(gam, gam))
            Mq += w * (RHO * A * np.outer(Nw, Nw) + RHO * I * np.outer(Np, Np))
        s = np.array([1, sign, 1, sign])  # x-z plane: ry = -dw/dx
        blk = np.ix_(dofs, dofs)
        np.testing.assert_allclose(K[blk], np.outer(s, s) * Kq, rtol=0, atol=1e-13 * Kq.max())
        np.testing.assert_allclose(M[blk], np.outer(s, s) * Mq, rtol=0, atol=1e-13 * Mq.max())
    # no shear flexibility (k -> inf): the Euler-Bernoulli stiffness and the consistent mass
    # with rotary inertia
    args = (E, G, A, Iy, Iz, J, L)
    assert np.array_equal(
        bm.timoshenko_stiffness_local(*args, np.inf, np.inf), bm.stiffness_local(*args)
    )
    M0 = bm.timoshenko_mass_local(RHO, E, G, A, Iy, Iz, Ip, L, np.inf, np.inf)
    Mr = bm.consistent_mass_local(RHO, A, Iy, Iz, Ip, L, rotary_inertia=True)
    np.testing.assert_allclose(M0, Mr, rtol=0, atol=1e-16 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0


# --------------------------------------------------------------------------- Euler untouched
@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_euler_path_is_bitwise_the_euler_functions(mass):
    """beam = "euler" (the default) goes through the Euler-Bernoulli functions only;
    in a mixed robot the Euler links' matrices are bitwise those of the all-Euler robot."""
    robot = pp.load_robot("ur5", geometry=False)
    base = ElasticSpec(defaults=LinkSpec(section=Tube(0.06, 0.004)))
    base = base.replace_link("wrist_3_link", tip="tool0").replace_link("forearm_link", mass="urdf")
    assert base.replace_defaults(beam="euler") == base  # "euler" is the default
    runs = []
    for spec in (base, base.replace_link("upper_arm_link", beam="timoshenko")):
        lay = pp.build_layout(robot, spec)
        st = pp.build_model(lay, [0.3, -1.2, 1.5, -0.4, 0.7, 0.2], condensation="none").structure
        runs.append((lay.el_props, st, element_matrices(st, mass)))
    (p, st, (Ke, Me)), (pm, _, (Km, Mm)) = runs
    fn = bm.consistent_mass_local if mass == "consistent" else bm.lumped_mass_local
    Kl = bm.stiffness_local(p["E"], p["G"], p["A"], p["Iy"], p["Iz"], p["J"], st.el_L)
    Ml = fn(p["rho"], p["A"], p["Iy"], p["Iz"], p["Ip"], st.el_L)
    assert not p["timoshenko"].any() and np.isnan(p["ky"]).all()
    assert np.array_equal(Ke, bm.to_world(Kl, st.el_R))
    assert np.array_equal(Me, bm.to_world(Ml, st.el_R))
    t = pm["timoshenko"]
    assert t.sum() == 4 and np.isfinite(pm["ky"][t]).all()
    assert Km[~t].tobytes() == Ke[~t].tobytes() and Mm[~t].tobytes() == Me[~t].tobytes()
    assert np.abs(Km[t] - Ke[t]).max() > 1e-3 * np.abs(Ke[t]).max()
    assert np.abs(Mm[t] - Me[t]).max() > 1e-4 * np.abs(Me[t]).max()


# --------------------------------------------------------------------------- statics
@pytest.mark.parametrize("elements", [1, 2, 5, 8])
def test_tip_compliance_exact(elements):
    """Beam along no world axis, box section: the 6x6 tip compliance is the closed form, tip
    deflection ``P L^3 / (3 E I) + P L / (k G A)`` in each plane, with any number of elements."""
    m = model(BOX, elements, name="cantilever_rotated")
    L, (ky, kz), R = 0.8, BOX.shear_coefficients(NU), m.structure.el_R[0]
    C = np.diag([L / (E * BOX.A), 0, 0, L / (G * BOX.J), L / (E * BOX.Iy), L / (E * BOX.Iz)])
    C[1, 1] = L**3 / (3 * E * BOX.Iz) + L / (ky * G * BOX.A)  # local axes, [u; r] = C [F; M]
    C[2, 2] = L**3 / (3 * E * BOX.Iy) + L / (kz * G * BOX.A)
    assert L / (kz * G * BOX.A) > 0.15 * C[2, 2]  # a thick box: shear is 19 % of it (z)
    C[1, 5] = C[5, 1] = L**2 / (2 * E * BOX.Iz)  # the section rotation has no shear part
    C[2, 4] = C[4, 2] = -(L**2) / (2 * E * BOX.Iy)  # r_y = -dw/dx
    B = sla.block_diag(R, R)
    got = pp.cartesian_compliance(m, "tip_frame")
    np.testing.assert_allclose(got, B @ C @ B.T, rtol=0, atol=1e-12 * C.max())
    np.testing.assert_allclose(np.diag(B.T @ got @ B)[1:3], np.diag(C)[1:3], rtol=1e-10)


# --------------------------------------------------------------------------- frequencies
# f1..f3 errors at 8 and 16 elements (the module table), checked to 3 %
MEASURED = {
    3: ([1.444e-4, 3.167e-3, 1.546e-2], [3.588e-5, 7.936e-4, 3.897e-3]),
    4: ([8.671e-5, 2.309e-3, 1.239e-2], [2.140e-5, 5.756e-4, 3.112e-3]),
    5: ([5.775e-5, 1.719e-3, 9.947e-3], [1.412e-5, 4.252e-4, 2.483e-3]),
    6: ([4.133e-5, 1.319e-3, 8.075e-3], [9.996e-6, 3.228e-4, 1.998e-3]),
}


@pytest.mark.parametrize("ratio", [3, 4, 5, 6])
def test_thick_cantilever_frequencies_converge(ratio):
    sec = Circle(1.0 / ratio)
    ref = closed_form_hz(huang, sec)
    assert np.allclose(closed_form_hz(transfer, sec), ref, rtol=1e-12, atol=0)  # 9e-14
    e8, e16, e32 = (bending_hz(sec, n)[:3] / ref - 1 for n in (8, 16, 32))
    assert np.all((e8 > 0) & (e16 > 0) & (e32 > 0)), (e8, e16, e32)  # from above
    np.testing.assert_allclose(e8, MEASURED[ratio][0], rtol=0.03)
    np.testing.assert_allclose(e16, MEASURED[ratio][1], rtol=0.03)
    orders = np.log2(np.array([e8 / e16, e16 / e32]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders  # h^2


def test_lumped_mass_converges_from_below():
    sec = Circle(0.25)
    ref = closed_form_hz(huang, sec)
    e16, e32 = (bending_hz(sec, n, mass="lumped")[:3] / ref - 1 for n in (16, 32))
    assert np.all(e16 < 0) and np.all(e32 < 0), (e16, e32)
    np.testing.assert_allclose(e16[0], -2.347e-3, rtol=0.03)
    assert np.all((np.log2(e16 / e32) > 1.9) & (np.log2(e16 / e32) < 2.1)), (e16, e32)


def test_shear_correction_at_L_over_d_4():
    sec = Circle(0.25)
    corr = closed_form_hz(huang, sec, 1)[0] / euler_f1(sec) - 1
    assert -0.0340 < corr < -0.0330, corr  # measured -3.358 %
    fe = bending_hz(sec, 16)[0] / bending_hz(sec, 16, "euler")[0] - 1
    assert abs(fe - corr) < 1e-4, (fe, corr)


def test_slender_beam_tends_to_euler():
    d = {r: bending_hz(Circle(1 / r), 16)[:4] / bending_hz(Circle(1 / r), 16, "euler")[:4] - 1
         for r in (100, 200)}  # fmt: skip
    assert np.all(d[100] < 0) and abs(d[100][0]) < 1e-4, d  # measured -5.7e-5 (f2: -4.0e-4)
    np.testing.assert_allclose(d[100] / d[200], 4.0, rtol=0.01)  # the gap falls as (d/L)^2
    corr = closed_form_hz(huang, Circle(0.01), 1)[0] / euler_f1(Circle(0.01)) - 1
    assert abs(d[100][0] - corr) < 1e-7, (d[100][0], corr)


# --------------------------------------------------------------------------- spec and TOML
def test_spec_field_and_toml():
    assert LinkSpec().beam == "euler"
    for bad in ("timo", None):
        with pytest.raises(SpecError, match="euler, timoshenko"):
            LinkSpec(beam=bad)

    @dataclasses.dataclass(frozen=True)
    class Odd(Section):
        side: float
        shape = "odd"

    with pytest.raises(SpecError, match="shear coefficients"):
        LinkSpec(section=Odd(0.1), beam="timoshenko")
    LinkSpec(section=Odd(0.1))  # Euler-Bernoulli needs none
    text = '[defaults]\nbeam = "timoshenko"\n[links.a]\nbeam = "euler"\n[links.b]\nelements = 2\n'
    spec = spec_from_toml_string(text)
    assert [spec.link(x).beam for x in "zab"] == ["timoshenko", "euler", "timoshenko"]
    assert spec_from_toml_string(spec_to_toml_string(spec)) == spec
    assert 'beam = "euler"' in spec_to_toml_string(ElasticSpec())
    for bad in ('[defaults]\nbeam = "shear"\n', "[links.x]\nbeam = 1\n"):
        with pytest.raises(SpecError, match=r"\[(defaults|links\.x)\].*euler, timoshenko"):
            spec_from_toml_string(bad)


# --------------------------------------------------------------------------- OpenSees
@pytest.fixture(scope="module")
def ops():
    """OpenSeesPy (skipped without it); its exit banner is silenced as in test_opensees_ur5."""
    mod = pytest.importorskip("openseespy.opensees")
    atexit.register(lambda: (sys.stderr.flush(), os.dup2(os.open(os.devnull, os.O_WRONLY), 2)))
    root = str(Path(__file__).resolve().parents[1])  # validation/ is not in the package
    if root not in sys.path:
        sys.path.insert(0, root)
    return mod


def os_chain(ops, segments, elements, sec, load=None, n_modes=10):
    """OpenSees chain of ``ElasticTimoshenkoBeam`` elements, consistent mass (-cMass), shear
    areas ``k A`` (Cowper), first point clamped: the tip displacement under ``load`` (linear
    static), else the lowest ``n_modes`` frequencies (Hz)."""
    ky, kz = sec.shear_coefficients(NU)
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(tag := 1, *map(float, segments[0][0]))
    ops.fix(1, *[1] * 6)
    for s, (p0, p1) in enumerate(segments, start=1):
        p0, d = np.asarray(p0, float), np.asarray(p1, float) - np.asarray(p0, float)
        # local x-z plane through the world axis least aligned with the segment (z on ties):
        # on the cantilever, pkm_pin's section axes (local y = world y)
        ops.geomTransf("Linear", s, *np.eye(3)[2 - int(np.argmin(np.abs(d[::-1])))])
        for k in range(1, elements + 1):
            ops.node(tag + 1, *map(float, p0 + d * k / elements))
            ops.element(
                "ElasticTimoshenkoBeam", tag, tag, tag + 1, E, G, sec.A, sec.J, sec.Iy, sec.Iz,
                ky * sec.A, kz * sec.A, s, "-mass", RHO * sec.A, "-cMass",
            )  # fmt: skip
            tag += 1
    if load is None:
        return np.sqrt(np.asarray(ops.eigen("-fullGenLapack", n_modes))) / (2 * math.pi)
    for cmd, *a in (
        ("timeSeries", "Linear", 1), ("pattern", "Plain", 1, 1), ("load", tag, *map(float, load)),
        ("system", "FullGeneral"), ("numberer", "Plain"), ("constraints", "Plain"),
        ("integrator", "LoadControl", 1.0), ("algorithm", "Linear"), ("analysis", "Static"),
        ("analyze", 1),
    ):  # fmt: skip
        getattr(ops, cmd)(*a)
    return np.array(ops.nodeDisp(tag))


@pytest.mark.parametrize("sec", [Circle(0.25), BOX], ids=["circle", "box"])
def test_opensees_statics_exact(ops, sec):
    load = [0.0, 1e4, -2e4, 0.0, 300.0, 500.0]
    for n in (1, 4):
        u_os = os_chain(ops, [(np.zeros(3), [1.0, 0, 0])], n, sec, load=load)
        u = tip(model(sec, n), load)
        np.testing.assert_allclose(u_os, u, rtol=0, atol=1e-12 * np.abs(u).max())  # 2e-14


def test_opensees_cantilever_frequencies(ops):
    """OpenSees' -cMass is this mass term by term (its torsion ``rho J`` is ``rho Ip`` for a
    circle, not for a box): the frequencies agree to round-off (measured 2.7e-13)."""
    sec = Circle(0.25)
    f_os = os_chain(ops, [(np.zeros(3), [1.0, 0, 0])], 8, sec, n_modes=12)
    f = pp.compute_modes(model(sec, 8), 12).frequencies_hz
    np.testing.assert_allclose(f_os, f, rtol=1e-10)


def test_opensees_ur5_timoshenko(ops):
    """UR5 of validation/opensees_ur5.py (steel tubes, 4 elements per link, joints locked) with
    Timoshenko elements on both sides: equal to round-off (measured 2.1e-11); shear and rotary
    inertia lower them by 0.49 % (f2) to 14.9 % (f7): the wrist links are 1.5-2 diameters long."""
    from validation.opensees_ur5 import pkm_pin_layout, ur5_link_paths

    q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    euler = pkm_pin_layout(elements=4, D=0.06, t=0.004)
    timo = pp.build_layout(euler.robot, euler.spec.replace_defaults(beam="timoshenko"))
    f_e, f_t = (
        pp.compute_modes(pp.build_model(lay, q, condensation="none"), 10).frequencies_hz
        for lay in (euler, timo)
    )
    f_os = os_chain(ops, [(a, b) for _, a, b in ur5_link_paths(q)], 4, Tube(0.06, 0.004))
    rel = np.abs(f_os / f_t - 1)
    assert rel.max() < 2e-10, rel  # the round-off bound of the Euler comparison
    shift = 1 - f_t / f_e
    assert shift.min() > 4e-3 and shift.max() > 0.1, shift
