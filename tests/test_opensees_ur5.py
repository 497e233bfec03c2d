"""Independent FE reference: OpenSeesPy vs pkm_pin on UR5 (all links flexible tubes, joints locked).

OpenSees builds its own geometry from yourdfpy forward kinematics (validation/opensees_ur5.py);
it shares nothing with pkm_pin but the URDF file. Same discretisation (4 Euler-Bernoulli
elements per link, consistent mass incl. torsional inertia), so the frequencies agree to
round-off. README and validation/opensees_ur5.md: 7.9e-11 relative with the default solver,
9.0e-10 with fullGenLapack, at the two poses of the report. Measured here (pinocchio 4.1.0,
OpenSees 3.7.1.2): 5.2e-11 at Q, 9.1e-11 at Q2 (default); 9.1e-10 at Q, 2.1e-10 at Q2
(fullGenLapack).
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
    pkm_pin_frequencies,
    pkm_pin_layout,
    tube_section,
    ur5_link_paths,
)

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
Q2 = np.array([-0.8, -0.5, -1.9, 1.1, -1.3, 2.4])  # the report's second pose
D, T = 0.06, 0.004
ROUNDOFF = 2e-10  # default solver: the claimed 7.9e-11 with a modest margin
ROUNDOFF_LAPACK = 3e-9  # fullGenLapack: the claimed 9.0e-10 with a modest margin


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


def test_ur5_frequencies_agree_to_roundoff(freqs, layout):
    # same discretisation on both sides: anything above round-off is a modelling difference
    f_pp, f_os = freqs
    rel = np.abs(f_os - f_pp) / f_pp
    assert rel.max() < ROUNDOFF, rel
    f_pp2, f_os2 = pkm_pin_frequencies(Q2, 10, layout=layout), opensees_frequencies(Q2, 10)
    rel2 = np.abs(f_os2 - f_pp2) / f_pp2
    assert rel2.max() < ROUNDOFF, rel2


def test_ur5_fullgenlapack_agrees(freqs):
    f_pp, _ = freqs
    f_lp = opensees_frequencies(Q, 10, solver="-fullGenLapack")
    rel = np.abs(f_lp - f_pp) / f_pp
    assert rel.max() < ROUNDOFF_LAPACK, rel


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
    f1 = (
        1.8751040687119611**2
        / (2 * math.pi * L**2)
        * math.sqrt(STEEL["E"] * sec["Iy"] / (STEEL["rho"] * sec["A"]))
    )
    # circular section: the two bending planes are a degenerate pair; 8 elements: the
    # discretisation error of the README's cantilever (2.1e-6 on f1; measured 2.08e-6), from
    # above (consistent mass)
    assert f[1] == pytest.approx(f[0], rel=1e-9)
    for fk in f[:2]:
        assert 0 < fk / f1 - 1 < 2.1e-6, fk / f1 - 1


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
        K[i : i + 2, i : i + 2] += G * sec["J"] / le * np.array([[1.0, -1.0], [-1.0, 1.0]])
        M[i : i + 2, i : i + 2] += (
            STEEL["rho"] * sec["J"] * le / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
        )
    f_t = math.sqrt(sla.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True)[0]) / (2 * math.pi)
    assert np.min(np.abs(f - f_t)) / f_t < 1e-12  # measured 1.9e-14
    # and the continuum quarter-wave torsion frequency
    assert f_t == pytest.approx(math.sqrt(G / STEEL["rho"]) / (4 * L), rel=2e-3)
