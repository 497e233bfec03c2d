"""Independent FE reference: OpenSeesPy vs pkm_pin on UR5 (all links flexible tubes, joints locked).

OpenSees builds its own geometry from yourdfpy forward kinematics (validation/opensees_ur5.py);
it shares nothing with pkm_pin but the URDF file. Same discretisation (4 Euler-Bernoulli
elements per link, consistent mass incl. torsional inertia), so the frequencies agree to
round-off (seen: max 8e-11 relative with the default solver, 9e-10 with fullGenLapack).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

pytest.importorskip("openseespy.opensees")

# validation/ is a top-level folder of the repository, not part of the installed package
_ROOT = str(Path(__file__).resolve().parents[1])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from validation.opensees_ur5 import (  # noqa: E402
    STEEL,
    cantilever_frequencies,
    opensees_frequencies,
    pkm_pin_frequencies,
    pkm_pin_layout,
    tube_section,
    ur5_link_paths,
)

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
D, T = 0.06, 0.004


@pytest.fixture(scope="module")
def layout():
    return pkm_pin_layout(elements=4, D=D, t=T)


@pytest.fixture(scope="module")
def freqs(layout):
    return pkm_pin_frequencies(Q, 10, layout=layout), opensees_frequencies(Q, 10)


def test_ur5_frequencies_agree_1e4(freqs):
    f_pp, f_os = freqs
    assert f_pp.shape == f_os.shape == (10,)
    assert np.all(f_pp > 0)
    rel = np.abs(f_os - f_pp) / f_pp
    assert rel.max() < 1e-4, rel


def test_ur5_frequencies_agree_to_roundoff(freqs):
    # same discretisation on both sides: anything above round-off is a modelling difference
    f_pp, f_os = freqs
    assert np.max(np.abs(f_os - f_pp) / f_pp) < 1e-8


def test_ur5_fullgenlapack_agrees(freqs):
    f_pp, _ = freqs
    f_lp = opensees_frequencies(Q, 10, solver="-fullGenLapack")
    assert np.max(np.abs(f_lp - f_pp) / f_pp) < 1e-7


def test_independent_geometry_matches_pkm_pin_nodes(layout):
    import pkm_pin as pp

    st = pp.build_model(layout, Q, condensation="none", mass="consistent").structure
    ends = [p for _, p0, p1 in ur5_link_paths(Q) for p in (p0, p1)]
    firsts = [b.nodes[0] for b in layout.bodies if b.kind == "flexible"]
    lasts = [b.nodes[-1] for b in layout.bodies if b.kind == "flexible"]
    pk = [st.nodes[i] for pair in zip(firsts, lasts) for i in pair]
    np.testing.assert_allclose(np.array(ends), np.array(pk), atol=1e-12)


def test_cantilever_first_bending_closed_form():
    # one straight skew link of 8 elements; Euler-Bernoulli (beta L)^2 = 3.516015...
    L = 0.8
    f = cantilever_frequencies(L, elements=8, n_modes=6, D=D, t=T, direction=(1.0, 2.0, -0.5))
    sec = tube_section(D, T)
    f1 = 1.8751040687119611**2 / (2 * math.pi * L**2) * math.sqrt(
        STEEL["E"] * sec["Iy"] / (STEEL["rho"] * sec["A"]))
    # circular section: the two bending planes are a degenerate pair
    assert f[0] == pytest.approx(f1, rel=1e-5)
    assert f[1] == pytest.approx(f1, rel=1e-5)
    assert f[0] >= f1 * (1 - 1e-12)  # consistent mass FE bounds from above


def test_cantilever_torsion_mass_is_rho_J_L_over_3():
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
        K[i:i + 2, i:i + 2] += G * sec["J"] / le * np.array([[1.0, -1.0], [-1.0, 1.0]])
        M[i:i + 2, i:i + 2] += STEEL["rho"] * sec["J"] * le / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    f_t = math.sqrt(sla.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True)[0]) / (2 * math.pi)
    assert np.min(np.abs(f - f_t)) / f_t < 1e-9
    # and the continuum quarter-wave torsion frequency
    assert f_t == pytest.approx(math.sqrt(G / STEEL["rho"]) / (4 * L), rel=2e-3)
