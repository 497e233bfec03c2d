"""Independent FE reference: OpenSeesPy vs pkm_pin on UR5 (all links flexible tubes, joints locked).

OpenSees builds its own geometry from yourdfpy forward kinematics (validation/opensees_ur5.py);
it shares nothing with pkm_pin but the URDF file. Same discretisation (4 Euler-Bernoulli
elements per link, consistent mass incl. torsional inertia), so the frequencies agree to
round-off. README and validation/opensees_ur5.md: 7.9e-11 relative with the default solver,
9.0e-10 with fullGenLapack, at the two poses of the report. Measured here (pinocchio 4.1.0,
OpenSees 3.7.1.2): 5.2e-11 at Q, 9.1e-11 at Q2 (default); 9.1e-10 at Q, 2.1e-10 at Q2
(fullGenLapack).

Round-off bound (tests/tolerances.py): both codes solve the same pencil (K, M) up to the
rounding of its assembly and of the node coordinates (<= 1e-16 m apart, which moves f by
~1e-15), each with a backward-stable shift-invert solver: the frequencies agree to the sum of
the halves of w2_roundoff of pkm_pin's matrices, i.e. to w2_roundoff. fullGenLapack's QZ
works on (K, M) in the raw units (no scaling): its bound is eig_roundoff's with the unscaled
norms, added to pkm_pin's half.
"""

from __future__ import annotations

import atexit
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from tolerances import EPS, FACTOR, eig_roundoff, ik_floor, w2_roundoff

pytest.importorskip("openseespy.opensees")


def _silence_opensees_exit_banner() -> None:
    """OpenSees prints "Process 0 Terminating" on stderr from a C++ destructor when the
    process exits, after pytest's summary: point stderr at /dev/null once Python finalises."""
    sys.stderr.flush()
    os.dup2(os.open(os.devnull, os.O_WRONLY), 2)


atexit.register(_silence_opensees_exit_banner)

# validation/ is a top-level folder of the repository, not part of the installed package
_ROOT = str(Path(__file__).resolve().parents[1])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from validation.opensees_ur5 import (  # noqa: E402
    STEEL,
    cantilever_frequencies,
    opensees_frequencies,
    opensees_tip_forces,
    pkm_pin_frequencies,
    pkm_pin_layout,
    tube_section,
    ur5_link_paths,
)

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
Q2 = np.array([-0.8, -0.5, -1.9, 1.1, -1.3, 2.4])  # the report's second pose
D, T = 0.06, 0.004


@pytest.fixture(scope="module")
def layout():
    return pkm_pin_layout(elements=4, D=D, t=T)


@pytest.fixture(scope="module")
def freqs(layout):
    return pkm_pin_frequencies(Q, 10, layout=layout), opensees_frequencies(Q, 10)


def roundoff_bounds(layout, q, raw=False) -> np.ndarray:
    """(10,) relative bound on |f_OpenSees - f_pkm_pin| / f at q: two backward-stable solves of
    the same pencil, half w2_roundoff each (module doc); ``raw``: OpenSees' QZ instead, raw
    norms."""
    import pkm_pin as pp

    m = pp.build_model(layout, q, condensation="none", mass="consistent")
    md = pp.compute_modes(m, 10)
    if not raw:
        return w2_roundoff(md)
    K, M = (np.asarray(A.toarray() if hasattr(A, "toarray") else A) for A in (m.K, m.M))
    norms = np.linalg.norm(K, 2) / md.eigenvalues + np.linalg.norm(M, 2)
    return 0.5 * w2_roundoff(md) + FACTOR * EPS * norms * np.sum(md.shapes**2, axis=0)


def cantilever_modes(tmp_path, L, n_modes, direction=(1.0, 0.0, 0.0)):
    """pkm_pin's modes of the steel tube cantilever of ``cantilever_frequencies`` (8 elements,
    the same discretisation, agreeing to ~1e-13): its matrices bound the round-off of
    OpenSees' solve of that pencil."""
    import pkm_pin as pp
    from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
    from pkm_pin.spec.materials import Material
    from pkm_pin.spec.sections import Tube

    u = L * np.asarray(direction, float) / np.linalg.norm(direction)
    urdf = (Path(__file__).parent / "data" / "cantilever.urdf").read_text()
    tip = " ".join(repr(float(v)) for v in u)
    path = tmp_path / "cantilever.urdf"
    path.write_text(urdf.replace('<origin xyz="1 0 0" rpy="0 0 0"/>', f'<origin xyz="{tip}"/>'))
    steel = Material.from_nu(STEEL["E"], STEEL["nu"], STEEL["rho"])
    spec = ElasticSpec(
        defaults=LinkSpec(material=steel, section=Tube(D, T), elements=8, mass="material"),
        links={"beam": {"tip": "tip_frame"}},
    )
    robot = pp.load_robot(path, geometry=False)
    model = pp.build_model(pp.build_layout(robot, spec), condensation="none")
    return pp.compute_modes(model, n_modes)


def test_ur5_frequencies_agree_1e4(freqs):
    f_pp, f_os = freqs
    assert f_pp.shape == f_os.shape == (10,)
    assert np.all(f_pp > 0)
    rel = np.abs(f_os - f_pp) / f_pp
    # the README's headline claim (an engineering agreement, whatever the solver); the
    # round-off agreement is the test below
    assert rel.max() < 1e-4, rel


def test_ur5_frequencies_agree_to_roundoff(freqs, layout):
    # same discretisation on both sides: anything above round-off is a modelling difference
    f_pp, f_os = freqs
    rel = np.abs(f_os - f_pp) / f_pp
    assert np.all(rel <= roundoff_bounds(layout, Q)), rel
    f_pp2, f_os2 = pkm_pin_frequencies(Q2, 10, layout=layout), opensees_frequencies(Q2, 10)
    rel2 = np.abs(f_os2 - f_pp2) / f_pp2
    assert np.all(rel2 <= roundoff_bounds(layout, Q2)), rel2


def test_ur5_fullgenlapack_agrees(freqs, layout):
    f_pp, _ = freqs
    f_lp = opensees_frequencies(Q, 10, solver="-fullGenLapack")
    rel = np.abs(f_lp - f_pp) / f_pp
    assert np.all(rel <= roundoff_bounds(layout, Q, raw=True)), rel


def test_independent_geometry_matches_pkm_pin_nodes(layout):
    import pkm_pin as pp

    st = pp.build_model(layout, Q, condensation="none", mass="consistent").structure
    ends = [p for _, p0, p1 in ur5_link_paths(Q) for p in (p0, p1)]
    firsts = [b.nodes[0] for b in layout.bodies if b.kind == "flexible"]
    lasts = [b.nodes[-1] for b in layout.bodies if b.kind == "flexible"]
    pk = [st.nodes[i] for pair in zip(firsts, lasts) for i in pair]
    # two forward kinematics of the same chain: their round-off, tolerances.ik_floor (2e-14;
    # measured 1.1e-16)
    np.testing.assert_allclose(np.array(ends), np.array(pk), rtol=0, atol=ik_floor(layout.robot, Q))


def test_cantilever_first_bending_closed_form(tmp_path):
    # one straight skew link of 8 elements; Euler-Bernoulli (beta L)^2 = 3.516015...
    L, n, direction = 0.8, 8, (1.0, 2.0, -0.5)
    f = cantilever_frequencies(L, elements=n, n_modes=6, D=D, t=T, direction=direction)
    sec = tube_section(D, T)
    f1 = (
        1.8751040687119611**2
        / (2 * math.pi * L**2)
        * math.sqrt(STEEL["E"] * sec["Iy"] / (STEEL["rho"] * sec["A"]))
    )
    # circular section: the two bending planes are a degenerate pair, equal to the solve's
    # round-off (half w2_roundoff each, 1.6e-10; measured 1.7e-13)
    md = cantilever_modes(tmp_path, L, 2, direction)
    b = 0.5 * w2_roundoff(md)
    assert f[1] == pytest.approx(f[0], rel=b.sum(), abs=0)
    # discretisation error, from above (consistent mass: Rayleigh-Ritz): cubic Hermite
    # elements err on w^2 by (beta h)^4 / 720 to leading order, approached from below (0.975,
    # 0.994, 0.9986 of it at 4, 8, 16 elements: the planar element matrices); half on f
    # (2.096e-6 here; measured 2.083e-6, the physics attains it)
    leading = 0.5 * (1.8751040687119611 / n) ** 4 / 720
    for k, fk in enumerate(f[:2]):
        assert 0 < fk / f1 - 1 <= leading + b[k], fk / f1 - 1


def test_cantilever_torsion_mass_is_rho_J_L_over_3(tmp_path):
    # OpenSees' -cMass torsional inertia is rho*J*L/3 (J/A times the line density); for a
    # circular tube J = Iy + Iz = Ip, so it equals pkm_pin's rho*Ip*L/3 term by term.
    L, n = 1.0, 8
    f = cantilever_frequencies(L, elements=n, n_modes=12, D=D, t=T)
    sec = tube_section(D, T)
    G = STEEL["E"] / (2 * (1 + STEEL["nu"]))
    le = L / n
    K = np.zeros((n + 1, n + 1))
    M = np.zeros((n + 1, n + 1))
    for i in range(n):
        K[i : i + 2, i : i + 2] += G * sec["J"] / le * np.array([[1.0, -1.0], [-1.0, 1.0]])
        M[i : i + 2, i : i + 2] += (
            STEEL["rho"] * sec["J"] * le / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
        )
    w, V = sla.eigh(K[1:, 1:], M[1:, 1:])
    f_t = math.sqrt(w[0]) / (2 * math.pi)
    # round-off: OpenSees' solve of the whole 3-D pencil (its torsion block is this one,
    # decoupled), half w2_roundoff of pkm_pin's same cantilever, plus this small (direct)
    # solve's, half eig_roundoff
    md = cantilever_modes(tmp_path, L, 12)
    k = int(np.argmin(np.abs(md.frequencies_hz - f_t)))
    b = 0.5 * w2_roundoff(md)[k] + 0.5 * eig_roundoff(K[1:, 1:], M[1:, 1:], w[0], V[:, 0])[0]
    assert np.min(np.abs(f - f_t)) / f_t <= b  # measured 1.8e-15
    # and the continuum quarter-wave torsion frequency: linear elements with consistent mass
    # have the discrete dispersion w_h^2 = (6 c^2 / h^2) (1 - cos kh) / (2 + cos kh), exact for
    # the nodal sine modes of the uniform clamped-free bar: (kh)^2 / 24 = 1.6e-3 above
    kh = math.pi / (2 * n)
    ratio = math.sqrt(6 * (1 - math.cos(kh)) / ((2 + math.cos(kh)) * kh**2))
    assert f_t == pytest.approx(ratio * math.sqrt(G / STEEL["rho"]) / (4 * L), rel=b, abs=0)


def test_ur5_element_end_forces_agree_with_opensees_localforce(layout):
    """The same frame under a tool wrench: every element's end forces, OpenSees'
    ``localForce`` turned to world axes by its own local axes, against pkm_pin's section
    forces (``-start``, ``+end``: what the nodes apply to the element). Both are backward
    stable solves of the same K: each within tolerances.force_roundoff (the residual bound,
    whatever cond K; measured 1.3e-8 N of a 7.7e-7 bound each side)."""
    import warnings

    from tolerances import force_roundoff, span

    import pkm_pin as pp
    from pkm_pin.analysis.statics import static_deflection

    w = np.array([40.0, -25.0, 60.0, 3.0, -2.0, 1.0])
    model = pp.build_model(layout, Q, condensation="none", mass="consistent")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = static_deflection(model, [("tool0", w)])
    sf = d.section_forces()
    world = sf.world()
    mid = sf.points.mean(axis=1)
    tol = 2 * force_roundoff(model, d.x) * (1 + span(model))
    reference = opensees_tip_forces(Q, w, elements=4, D=D, t=T)
    assert len(reference) == len(world) == 24
    for pi, pj, R, f in reference:
        e = int(np.argmin(np.linalg.norm(mid - (pi + pj) / 2, axis=1)))
        np.testing.assert_allclose(sf.points[e], [pi, pj], rtol=0, atol=ik_floor(layout.robot, Q))
        f_world = np.concatenate([R @ f[k : k + 3] for k in range(0, 12, 3)])
        np.testing.assert_allclose(f_world, np.r_[-world[e, 0], world[e, 1]], rtol=0, atol=tol)
        # the axial force and torque need no axes: local x is the element's on both sides
        np.testing.assert_allclose(f[[6, 9]], sf.end[e, [0, 3]], rtol=0, atol=tol)
