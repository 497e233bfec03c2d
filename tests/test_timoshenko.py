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
from test_closed_form_cantilever import _cantilever_roots, assert_within, static_atol
from tolerances import EPS, FACTOR, cond, roundoff, w2_roundoff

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


def huang_scale(w, L, A, I, k):
    """The size of huang's terms at w: its round-off is ~ eps times this."""
    b = math.sqrt(RHO * A * L**4 * w * w / (E * I))
    r2, s2 = I / (A * L * L), E * I / (k * A * G * L * L)
    root = math.sqrt((r2 - s2) ** 2 + 4.0 / b**2)
    a = math.sqrt((root - r2 - s2) / 2.0)
    g = b * (r2 + s2) / math.sqrt(1.0 - b * b * r2 * s2)
    return 2 + (b * b * (r2 - s2) ** 2 + 2 + g) * math.cosh(b * a)


def transfer(w, L, A, I, k):
    """The same condition from the transfer matrix of the ODEs, state ``[w, w', psi, psi']``."""
    kga, ei = k * G * A, E * I
    S = np.array(
        [[0, 1, 0, 0], [-RHO * A * w * w / kga, 0, 0, 1], [0, 0, 0, 1]]
        + [[0, -kga / ei, kga / ei - RHO * w * w / E, 0]]
    )
    P = sla.expm(S * L)  # root (w', psi') free; tip psi' = 0 and w' - psi = 0
    return P[3, 1] * (P[1, 3] - P[2, 3]) - P[3, 3] * (P[1, 1] - P[2, 1])


def transfer_scale(w, L, A, I, k):
    """The size of transfer's terms at w (products of two entries of P): its round-off is ~
    eps times this (expm itself is accurate to ~ eps |P|)."""
    kga, ei = k * G * A, E * I
    S = np.array(
        [[0, 1, 0, 0], [-RHO * A * w * w / kga, 0, 0, 1], [0, 0, 0, 1]]
        + [[0, -kga / ei, kga / ei - RHO * w * w / E, 0]]
    )
    return 4 * float(np.abs(sla.expm(S * L)).max()) ** 2


def root_rtol(fn, scale, w, sec, L=1.0):
    """Relative round-off bound of a root w of fn: FACTOR eps scale / |w fn'(w)| (the noise of
    fn over its slope; fn' by a central difference, relative step 1e-6), plus brentq's
    4 eps."""
    k = 6 * (1 + NU) / (7 + 6 * NU)
    args = (L, sec.A, sec.Iy, k)
    slope = (fn(w * (1 + 1e-6), *args) - fn(w * (1 - 1e-6), *args)) / 2e-6
    return FACTOR * EPS * scale(w, *args) / abs(slope) + 4 * EPS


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
    # xtol: 1e-13 rad/s, below brentq's own 4 eps relative at these w (>= 1e2 rad/s)
    w = [brentq(fn, ws[i], ws[i + 1], args=args, xtol=1e-13) for i in cross]
    return np.array(w) / (2 * math.pi)


def static_shapes(x, L, EI, kGA):
    """Exact static shape functions on (w1, t1, w2, t2) at x (``t`` the section rotation psi):
    rows w, w', psi, psi'. Static solutions: ``psi = b0 + b1 x + b2 x^2``, constant shear
    ``Q = kGA (w' - psi) = -EI psi'' = -2 EI b2``, so ``w = c0 + b0 x + b1 x^2/2 + b2 (x^3/3 -
    2 EI x / kGA)``; the coefficients ``(c0, b0, b1, b2)`` follow from the end values."""

    e = 2 * EI / kGA
    b0, bL = static_basis(0.0, e), static_basis(L, e)
    C = np.array([b0[0], b0[2], bL[0], bL[2]])
    return static_basis(x, e) @ np.linalg.inv(C)


def static_basis(x, e):
    """Rows w, w', psi, psi' of the static solutions' coefficients (c0, b0, b1, b2) at x,
    ``e = 2 EI / kGA`` (:func:`static_shapes`)."""
    return np.array(
        [[1, x, x * x / 2, x**3 / 3 - e * x], [0, 1, x, x * x - e]]
        + [[0, 1, x, x * x], [0, 0, 1, 2 * x]]
    )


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
    # the families are decoupled (beam on world x): round-off leaves 1 - share ~ eps, far
    # from the 1e-9 threshold (test_closed_form_cantilever.spectrum)
    keep = np.array(share) > 1 - 1e-9
    f, tol = md.frequencies_hz[keep], 0.5 * w2_roundoff(md)[keep]
    f, tol = f[: len(f) // 2 * 2], tol[: len(f) // 2 * 2]
    # two planes, Iy = Iz: equal to the round-off of both (half w2_roundoff each)
    assert_within(f[1::2], f[0::2], (tol[0::2] + tol[1::2]) * f[0::2])
    return f[0::2]


def tip(m, load):
    return pp.static_deflection(m, [("tip_frame", load)]).displacement("tip_frame")


def tip_compliance(sec, L):
    """6x6 tip compliance ``[u; r] = C [F; M]`` of the clamped Timoshenko beam, local axes:
    Euler-Bernoulli's plus ``L / (k G A)`` in each transverse direction (the section rotation
    has no shear part)."""
    ky, kz = sec.shear_coefficients(NU)
    C = np.diag([L / (E * sec.A), 0, 0, L / (G * sec.J), L / (E * sec.Iy), L / (E * sec.Iz)])
    C[1, 1] = L**3 / (3 * E * sec.Iz) + L / (ky * G * sec.A)
    C[2, 2] = L**3 / (3 * E * sec.Iy) + L / (kz * G * sec.A)
    C[1, 5] = C[5, 1] = L**2 / (2 * E * sec.Iz)
    C[2, 4] = C[4, 2] = -(L**2) / (2 * E * sec.Iy)  # r_y = -dw/dx
    return C


def raw_eig_roundoff(m, md):
    """Relative round-off of eigenvalues from a solver on (K, M) in raw units (OpenSees'
    fullGenLapack QZ, no scaling): eig_roundoff's bound with the unscaled norms."""
    K, M = (np.asarray(A.toarray() if hasattr(A, "toarray") else A) for A in (m.K, m.M))
    norms = np.linalg.norm(K, 2) / md.eigenvalues + np.linalg.norm(M, 2)
    return FACTOR * EPS * norms * np.sum(md.shapes**2, axis=0)


# --------------------------------------------------------------------------- sections
def test_cowper_shear_coefficients():
    same = lambda x: pytest.approx(x, rel=FACTOR * EPS, abs=0)  # noqa: E731  a few roundings
    circle, rect = 6 * (1 + NU) / (7 + 6 * NU), 10 * (1 + NU) / (12 + 11 * NU)
    assert Circle(0.1).shear_coefficients(NU) == same((circle, circle))
    # Cowper's table to its 6 decimals: half a unit of the last one
    assert (circle, rect) == pytest.approx((0.886364, 0.849673), rel=0, abs=5e-7)
    assert Circle(0.1).shear_coefficients(0.0)[0] == same(6 / 7)
    assert Rectangle(0.1, 0.03).shear_coefficients(NU) == same((rect, rect))
    m2 = (0.052 / 0.06) ** 2  # hollow circle, m = d / D
    hollow = 6 * (1 + NU) * (1 + m2) ** 2 / ((7 + 6 * NU) * (1 + m2) ** 2 + (20 + 12 * NU) * m2)
    assert Tube(0.06, 0.004).shear_coefficients(NU)[0] == same(hollow)
    # nearly solid, m = 1e-9: the circle to O(m^2) = 1e-18, below the round-off
    assert Tube(0.1, 0.05 * (1 - 1e-9)).shear_coefficients(NU)[0] == same(circle)
    # the thin tube, m^2 = 1 - 4e-6: k is stationary in m^2 at the thin limit, so it is off by
    # (1/2) |d^2 ln k / d(m^2)^2| (1 - m^2)^2 = 0.10 (1 - m^2)^2 < (1 - m^2)^2
    thin = 2 * (1 + NU) / (4 + 3 * NU)
    m2 = ((0.1 - 2e-7) / 0.1) ** 2
    assert Tube(0.1, 1e-7).shear_coefficients(NU)[0] == pytest.approx(
        thin, rel=(1 - m2) ** 2 + FACTOR * EPS, abs=0
    )
    sq = 20 * (1 + NU) / (48 + 39 * NU)  # thin square box: the formula at m = n = 1, exactly
    assert RectTube(0.1, 0.1, 1e-6).shear_coefficients(NU) == same((sq, sq))
    ky, kz = RectTube(0.1, 0.05, 0.002).shear_coefficients(NU)
    assert 0 < kz < ky < 1  # a wide box shears more easily along its short (z) webs
    flat = RectTube(0.1, 1e3, 1e-3).shear_coefficients(NU)[1]  # flanges -> 0: two webs
    # the rectangle's k to O(m^2), m = bf / hw = 9.9e-5 (the O(m) terms cancel): the flanges
    # enter as (9 - (150 + 135 nu) / (12 + 11 nu)) m^2 (the next terms O(m) relative to it)
    m = (0.1 - 1e-3) / (1e3 - 1e-3)
    lead = (9 - (150 + 135 * NU) / (12 + 11 * NU)) * m**2
    assert flat / rect - 1 == pytest.approx(lead, rel=0.01, abs=0)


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
        # 8-point Gauss is exact for these polynomials (degree <= 6): round-off only, of the
        # shape functions through inv(C) (Jacobi-scaled cond ~ 300), entry by entry in units
        # of sqrt(K_ii K_jj) (mixed N/m and N m/rad)
        e = 2 * E * I / (k * G * A)
        b0, bL = static_basis(0.0, e), static_basis(L, e)
        r = FACTOR * EPS * cond(np.array([b0[0], b0[2], bL[0], bL[2]]))
        for X, Xq in ((K, Kq), (M, Mq)):
            d = np.sqrt(np.diag(Xq))
            assert_within(X[blk], np.outer(s, s) * Xq, r * np.outer(d, d))
    # no shear flexibility (k -> inf): the Euler-Bernoulli stiffness and the consistent mass
    # with rotary inertia
    args = (E, G, A, Iy, Iz, J, L)
    assert np.array_equal(
        bm.timoshenko_stiffness_local(*args, np.inf, np.inf), bm.stiffness_local(*args)
    )
    M0 = bm.timoshenko_mass_local(RHO, E, G, A, Iy, Iz, Ip, L, np.inf, np.inf)
    Mr = bm.consistent_mass_local(RHO, A, Iy, Iz, Ip, L, rotary_inertia=True)
    # the same entries through the phi = 0 forms: a few roundings each (units of sqrt(M_ii M_jj))
    d = np.sqrt(np.abs(np.diag(Mr[0])))
    assert_within(M0, Mr, FACTOR * EPS * np.outer(d, d))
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
    # phi = 12 E I / (k G A L^2) = 1.9 on these short elements: the bending terms change by
    # O(phi / (1 + phi)) (measured 28 % of max |K|, 5.7 % of max |M|), far above the thresholds
    assert np.abs(Km[t] - Ke[t]).max() > 1e-3 * np.abs(Ke[t]).max()
    assert np.abs(Mm[t] - Me[t]).max() > 1e-4 * np.abs(Me[t]).max()


# --------------------------------------------------------------------------- statics
@pytest.mark.parametrize("elements", [1, 2, 5, 8])
def test_tip_compliance_exact(elements):
    """Beam along no world axis, box section: the 6x6 tip compliance is the closed form, tip
    deflection ``P L^3 / (3 E I) + P L / (k G A)`` in each plane, with any number of elements."""
    m = model(BOX, elements, name="cantilever_rotated")
    L, (_, kz), R = 0.8, BOX.shear_coefficients(NU), m.structure.el_R[0]
    C = tip_compliance(BOX, L)  # local axes, [u; r] = C [F; M]
    assert L / (kz * G * BOX.A) > 0.15 * C[2, 2]  # a thick box: shear is 19 % of it (z)
    B = sla.block_diag(R, R)
    got = pp.cartesian_compliance(m, "tip_frame")
    # exact for any element count: round-off of the solve with K, entry by entry
    # (test_closed_form_cantilever.static_atol: roundoff(K) sqrt(C_ii C_jj))
    assert_within(got, B @ C @ B.T, static_atol(m, B @ C @ B.T))
    # the transverse compliances in local axes (B^T got B), to roundoff(K) C_ii
    local = np.diag(B.T @ got @ B)[1:3]
    assert_within(local, np.diag(C)[1:3], roundoff(m.K) * np.diag(C)[1:3])


# --------------------------------------------------------------------------- frequencies
# f1..f3 errors at 8 and 16 elements (the module table): deterministic discretisation errors,
# checked to the table's 4 digits (half a unit of the last; their round-off is ~1e-12 / 1e-5)
MEASURED = {
    3: ([1.444e-4, 3.167e-3, 1.546e-2], [3.588e-5, 7.936e-4, 3.897e-3]),
    4: ([8.671e-5, 2.309e-3, 1.239e-2], [2.140e-5, 5.756e-4, 3.112e-3]),
    5: ([5.775e-5, 1.719e-3, 9.947e-3], [1.412e-5, 4.252e-4, 2.483e-3]),
    6: ([4.133e-5, 1.319e-3, 8.075e-3], [9.996e-6, 3.228e-4, 1.998e-3]),
}


def half_unit(table, digits=4):
    """Half a unit of the last of ``digits`` significant digits of printed values."""
    table = np.abs(np.asarray(table, float))
    return 0.5 * 10.0 ** (np.floor(np.log10(table)) - (digits - 1))


@pytest.mark.parametrize("ratio", [3, 4, 5, 6])
def test_thick_cantilever_frequencies_converge(ratio):
    sec = Circle(1.0 / ratio)
    ref = closed_form_hz(huang, sec)
    # the two frequency equations agree to the round-off of their roots (measured <= 4.4e-14)
    w = 2 * math.pi * ref
    tol = [
        root_rtol(huang, huang_scale, x, sec) + root_rtol(transfer, transfer_scale, x, sec)
        for x in w
    ]
    assert_within(closed_form_hz(transfer, sec), ref, np.array(tol) * ref)
    e8, e16, e32 = (bending_hz(sec, n)[:3] / ref - 1 for n in (8, 16, 32))
    assert np.all((e8 > 0) & (e16 > 0) & (e32 > 0)), (e8, e16, e32)  # from above
    for e, table in zip((e8, e16), MEASURED[ratio]):
        assert_within(e, table, half_unit(table))
    orders = np.log2(np.array([e8 / e16, e16 / e32]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders  # h^2: p - 2 = O(h^2)


def test_lumped_mass_converges_from_below():
    sec = Circle(0.25)
    ref = closed_form_hz(huang, sec)
    e16, e32 = (bending_hz(sec, n, mass="lumped")[:3] / ref - 1 for n in (16, 32))
    assert np.all(e16 < 0) and np.all(e32 < 0), (e16, e32)
    assert_within(e16[0], -2.347e-3, half_unit(2.347e-3))  # the module doc's 4 digits
    assert np.all((np.log2(e16 / e32) > 1.9) & (np.log2(e16 / e32) < 2.1)), (e16, e32)


def test_shear_correction_at_L_over_d_4():
    sec = Circle(0.25)
    corr = closed_form_hz(huang, sec, 1)[0] / euler_f1(sec) - 1
    assert_within(corr, -0.0336, half_unit(0.0336, 3))  # the module doc's 3.36 %
    fe = bending_hz(sec, 16)[0] / bending_hz(sec, 16, "euler")[0] - 1
    # fe - corr = the FE errors e_T - e_E at 16 elements (both from above, e_E ~ 1e-7), and
    # e_T(16) < e_T(8) (monotone from above: the module table's 8.671e-5)
    assert abs(fe - corr) < MEASURED[4][0][0], (fe, corr)


def test_slender_beam_tends_to_euler():
    d = {r: bending_hz(Circle(1 / r), 16)[:4] / bending_hz(Circle(1 / r), 16, "euler")[:4] - 1
         for r in (100, 200)}  # fmt: skip
    assert np.all(d[100] < 0), d  # measured -5.7e-5 (f2: -4.0e-4)
    # the gap falls as (d/L)^2, to within its next term: O((beta_n d / L)^2) relative
    beta = _cantilever_roots(4)
    assert_within(d[100] / d[200], 4.0, 4.0 * (beta / 100) ** 2)
    corr = closed_form_hz(huang, Circle(0.01), 1)[0] / euler_f1(Circle(0.01)) - 1
    assert_within(corr, -5.7e-5, half_unit(5.7e-5, 2))  # the module doc's 5.7e-5
    # the FE ratio is off by the Timoshenko element's shear error, O(h^2 (d/L)^2): 3.6e-4
    # (d/L)^2 at 16 elements (the module table's e16 (L/d)^2 at L/d = 6: 3.6e-8 here)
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
    C = tip_compliance(sec, 1.0)  # the beam lies on world x: local axes = world axes
    for n in (1, 4):
        u_os = os_chain(ops, [(np.zeros(3), [1.0, 0, 0])], n, sec, load=load)
        m = model(sec, n)
        u = tip(m, load)
        # two solves of the same K (OpenSees' LU, pkm_pin's Cholesky): the round-off of each
        # (test_closed_form_cantilever.static_atol; measured 2e-14 of max |u|)
        assert_within(u_os, u, 2 * static_atol(m, C, load))


def test_opensees_cantilever_frequencies(ops):
    """OpenSees' -cMass is this mass term by term (its torsion ``rho J`` is ``rho Ip`` for a
    circle, not for a box): the frequencies agree to round-off (measured 2.7e-13)."""
    sec = Circle(0.25)
    f_os = os_chain(ops, [(np.zeros(3), [1.0, 0, 0])], 8, sec, n_modes=12)
    md = pp.compute_modes(model(sec, 8), 12)
    f = md.frequencies_hz
    # pkm_pin's half w2_roundoff, and OpenSees' QZ in raw units (half its eig_roundoff)
    b = 0.5 * w2_roundoff(md) + 0.5 * raw_eig_roundoff(md.model, md)
    assert_within(f_os, f, b * f)


def test_opensees_ur5_timoshenko(ops):
    """UR5 of validation/opensees_ur5.py (steel tubes, 4 elements per link, joints locked) with
    Timoshenko elements on both sides: equal to round-off (measured 2.1e-11); shear and rotary
    inertia lower them by 0.49 % (f2) to 14.9 % (f7): the wrist links are 1.5-2 diameters long."""
    from validation.opensees_ur5 import pkm_pin_layout, ur5_link_paths

    q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    euler = pkm_pin_layout(elements=4, D=0.06, t=0.004)
    timo = pp.build_layout(euler.robot, euler.spec.replace_defaults(beam="timoshenko"))
    md_e, md_t = (
        pp.compute_modes(pp.build_model(lay, q, condensation="none"), 10) for lay in (euler, timo)
    )
    f_e, f_t = md_e.frequencies_hz, md_t.frequencies_hz
    f_os = os_chain(ops, [(a, b) for _, a, b in ur5_link_paths(q)], 4, Tube(0.06, 0.004))
    # the round-off of both solves (as in test_opensees_ur5: pkm_pin's half w2_roundoff,
    # OpenSees' QZ in raw units)
    b = 0.5 * w2_roundoff(md_t) + 0.5 * raw_eig_roundoff(md_t.model, md_t)
    assert_within(f_os, f_t, b * f_t)
    shift = 1 - f_t / f_e  # the docstring's 0.49 % and 14.9 %, to their digits
    assert_within([shift.min(), shift.max()], [0.0049, 0.149], half_unit([0.0049, 0.149], 2))
