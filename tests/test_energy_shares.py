"""Where the compliance lives (issue 13 item 2): energy shares against closed forms.

* A cantilever (L = 1 m, steel tube) on an elastic root revolute ``j1`` (rate k about z) with a
  tip force F along y: the joint stores ``(F L)^2 / (2 k)``, the beam ``F^2 L^3 / (6 E Iz)``
  (Euler-Bernoulli cubic elements are exact under end loads); with ``k = 3 E Iz / L`` half each.
* Modes: the strain energy of an M-normalised mode is ``w^2 / 2``, its kinetic energy ``1/2``;
  the spring's part is ``k theta^2 / 2`` with ``theta`` the joint coordinate read off the shape.
* Locking a joint is a constraint: no frequency can drop (Courant-Fischer), so every frequency
  with the joints locked is >= the one with them elastic (same mass, condensation none).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, roundoff, w2_roundoff

import pkm_pin as pp
from pkm_pin.analysis.energy import (
    SHARE_FLOOR,
    SOURCES,
    compliance_sources,
    deflection_energy,
    mode_energy,
    source_specs,
)
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.analysis.statics import static_deflection
from pkm_pin.cli import main
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.model import build_model
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Tube

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
TUBE = Tube(0.05, 0.004)
K_J1 = 3 * STEEL.E * TUBE.Iz / 1.0  # half the tip-load energy in the joint


def cantilever(condensation="cammarata"):
    spec = ElasticSpec(
        defaults=LinkSpec(material=STEEL, section=TUBE, elements=6, mass="material"),
        links={"beam": {"tip": "tip_frame"}},
        joints={"j1": JointSpec("elastic", K_J1)},
    )
    robot = pp.load_robot(DATA / "cantilever.urdf", geometry=False)
    return build_model(pp.build_layout(robot, spec), condensation=condensation)


def quad_roundoff(A, X) -> np.ndarray:
    """Relative round-off of the quadratic forms ``x^T A x`` of the columns of X (n, k):
    ``gamma_n |x|^T |A| |x| / |x^T A x|`` (large where the form cancels, e.g. a mode whose
    rigid-like motion hardly strains the stiff beams)."""
    X = np.asarray(X).reshape(A.shape[0], -1)
    num = np.einsum("ik,ik->k", np.abs(X), np.asarray(abs(A) @ np.abs(X)))
    return A.shape[0] * EPS * num / np.abs(np.einsum("ik,ik->k", X, np.asarray(A @ X)))


@pytest.mark.parametrize("condensation", ["cammarata", "none"])
def test_tip_load_energy_split_closed_form(condensation):
    m = cantilever(condensation)
    F = 100.0
    d = static_deflection(m, [("tip_frame", [0, F, 0, 0, 0, 0])])
    e = deflection_energy(d)
    g = list(e.groups)
    U_joint, U_beam = F**2 / (2 * K_J1), F**2 / (6 * STEEL.E * TUBE.Iz)
    # the closed form is exact for the cubic elements: round-off only, that of the solve
    # (twice: the energy is quadratic in x) and of the quadratic forms of the parts
    Kr = raw_matrices(m.structure, m.mass)[0]
    tol = 2 * roundoff(m.K) + quad_roundoff(Kr, d.x)[0]  # ~2e-10 (cond(K_s) ~ 1.7e4)
    np.testing.assert_allclose(e.strain_energy, [U_joint + U_beam], rtol=tol, atol=0)
    np.testing.assert_allclose(e.strain[0, g.index("joint j1")], 0.5, rtol=2 * tol, atol=0)
    np.testing.assert_allclose(e.strain[0, g.index("beam")], 0.5, rtol=2 * tol, atol=0)
    assert dict(zip(e.groups, e.kinds))["joint j1"] == "joint"
    assert e.kinetic is None


def test_mode_energies_and_spring_part():
    m = cantilever()
    md = compute_modes(m, 8)
    e = mode_energy(md)
    lam, X = md.eigenvalues, m.expand(md.shapes)
    # round-off: phi^T K phi of a computed M-normalised eigenvector against its computed w^2,
    # each within w2_roundoff of the exact w^2 (the Rayleigh quotient to second order), and
    # the quadratic form's own round-off on the raw matrices (<= 4e-10 on mode 1)
    tol = w2_roundoff(md) + quad_roundoff(raw_matrices(m.structure)[0], X)
    assert np.all(np.abs(e.strain_energy / (lam / 2) - 1) <= tol), (e.strain_energy / lam * 2, tol)
    # shares are parts / their sum: 1 to the round-off of a sum of n_groups terms >= 0
    share_tol = 4 * len(e.groups) * EPS
    np.testing.assert_allclose(e.strain.sum(axis=1), 1.0, rtol=0, atol=share_tol)
    np.testing.assert_allclose(e.kinetic.sum(axis=1), 1.0, rtol=0, atol=share_tol)
    (c,) = [c for c in m.layout.connections if c.name == "j1"]
    theta = X[c.theta[0]]
    spring = K_J1 * theta**2 / lam  # (k theta^2 / 2) / (w^2 / 2): off by the total's tol
    got = e.strain[:, list(e.groups).index("joint j1")]
    assert np.all(np.abs(got - spring) <= spring * (tol + 4 * EPS)), (got - spring, spring * tol)
    assert e.kinetic[:, list(e.groups).index("joint j1")].max() == 0  # a spring has no mass


def test_sources_side_by_side():
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=4),
        links={"wrist_3_link": {"tip": "tool0"}},
        joint_default=JointSpec("elastic", 5e4),
    )
    lay = pp.build_layout(robot, spec)
    q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    cs = compliance_sources(lay, q, 6, condensation="none")
    both, locked, rigid = cs.frequencies_hz
    # Courant-Fischer up to the round-off of both spectra: a frequency's relative round-off
    # is half that of w^2 (w2_roundoff); the margins are >= 1.5 % here, far from the edge
    slack = []
    for sp in (lay, pp.build_layout(robot, source_specs(lay)[SOURCES[1]])):
        md = compute_modes(build_model(sp, q, condensation="none"), 6)
        slack.append(0.5 * w2_roundoff(md))
    assert np.all(locked * (1 + slack[1]) >= both * (1 - slack[0]))
    assert np.all(np.isfinite(rigid)) and cs.notes == ("", "", "")
    # exact: the "both" source is this same build_model and compute_modes call
    direct = compute_modes(build_model(lay, q, condensation="none"), 6).frequencies_hz
    np.testing.assert_array_equal(both, direct)
    # rigid links: all the strain in the joints (the rigid bodies have no stiffness: their
    # parts are exactly 0), so 1 to the round-off of the shares' sum
    joints = [i for i, k in enumerate(cs.energy[2].kinds) if k == "joint"]
    share_tol = 4 * len(cs.energy[2].groups) * EPS
    np.testing.assert_allclose(
        cs.energy[2].strain[:, joints].sum(axis=1), 1.0, rtol=0, atol=share_tol
    )
    assert not any(k == "joint" for k in cs.energy[1].kinds)


def test_cli_modes_energy(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "e.png"
    argv = ["modes", "schoenflies_3t1r", "--count", "3", "--energy", "--json"]
    assert main(argv + ["--energy-plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    cases = out["energy"]["cases"]
    assert len(cases) == 3 and png.stat().st_size > 1000
    # the JSON leaves out the shares <= SHARE_FLOOR: at most one floor per group is missing
    groups = len(out["energy"]["kinds"])
    assert abs(sum(cases[0]["strain"].values()) - 1) <= groups * (SHARE_FLOOR + 4 * EPS)
    assert out["energy"]["kinds"]["leg1_proximal"] == "flexible link"


def test_cli_static_energy_is_the_work_of_the_load(tmp_path, capsys):
    """``static --energy``: the shares sum to 1 and the strain energy they split equals half the
    work of the wrench on the displacement (Clapeyron), computed from the printed numbers."""
    png = tmp_path / "load.png"
    w = [10.0, -20.0, -100.0, 1.0, 0.0, 2.0]
    argv = ["static", "ur5", "--frame", "tool0", "--wrench", " ".join(map(str, w))]
    assert main([*argv, "--energy", "--energy-plot", str(png), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    case = d["energy"]["cases"][0]
    # the JSON leaves out the shares <= SHARE_FLOOR: at most one floor per group is missing
    groups = len(d["energy"]["kinds"])
    share_tol = groups * (SHARE_FLOOR + 4 * EPS)
    assert sum(case["strain"].values()) == pytest.approx(1.0, rel=0, abs=share_tol)
    # x^T K x / 2 (the parts) against f^T x / 2: the solve's round-off twice (the energy is
    # quadratic in x) and the quadratic form's; the CLI's model is the default spec at q0
    robot = pp.load_robot("ur5", geometry=True)  # the default spec sizes tubes from it
    m = build_model(pp.build_layout(robot, pp.default_spec(robot)))
    x = static_deflection(m, [("tool0", w)]).x
    tol = 2 * roundoff(m.K) + quad_roundoff(raw_matrices(m.structure)[0], x)[0]
    work = 0.5 * np.dot(w, d["displacement"])
    assert case["strain_energy_j"] == pytest.approx(work, rel=tol, abs=0)
    assert max(case["strain"], key=case["strain"].get) == "upper_arm_link"
    assert png.stat().st_size > 1000


def test_energy_plot_keeps_one_colour_per_link_and_legible_ticks():
    """Both panels colour a link alike, and ten mode labels are tilted (they ran together)."""
    pytest.importorskip("matplotlib")
    from pkm_pin.analysis.energy import plot_energy_shares

    shares = mode_energy(compute_modes(pp.elastic_model("ur5"), 10))
    fig = plot_energy_shares(shares)
    colours = []
    for ax in fig.axes:
        handles, names = ax.get_legend_handles_labels()
        colours.append({n: tuple(h.patches[0].get_facecolor()) for h, n in zip(handles, names)})
        ticks = ax.get_xticklabels()
        assert len(ticks) == 10 and all(t.get_rotation() > 0 for t in ticks)
    assert len(colours) == 2
    shared = set(colours[0]) & set(colours[1]) - {"other"}
    assert len(shared) >= 3
    assert all(colours[0][n] == colours[1][n] for n in shared)
    assert len(set(colours[0].values())) == len(colours[0])  # one colour per group
