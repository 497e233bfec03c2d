"""Joint masses (seed §5.3): a joint's own mass and inertia lumped at its nodes.

References computed here, not copied from the code:

* a cantilever (``tests/data/cantilever.urdf``, steel rod d = 20 mm, L = 1 m) with a mass on
  its tip joint: the Euler-Bernoulli frequency equation of a clamped beam with a tip point
  mass ``1 + cos x cosh x + mu x (cos x sinh x - sin x cosh x) = 0``, ``x = beta L``,
  ``mu = m_tip / (rho A L)``, solved by bisection; ``f = x^2 / (2 pi L^2) sqrt(EI / rho A)``.
* the rigid-motion kinetic energy of the raw mass matrix: a joint mass adds exactly the dyad
  of a rigid body of mass m at the joint point with the joint frame's inertia, whatever its
  split between the two sides.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq
from tolerances import EPS, modes_roundoff, roundoff

import pkm_pin as pp
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.errors import SpecError
from pkm_pin.geometry import G_batch
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Circle, Tube
from pkm_pin.spec.toml_io import spec_from_toml_string, spec_to_toml_string

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
ROD = Circle(0.02)
L = 1.0
Q_UR5 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])


def tip_mass_root(mu: float) -> float:
    """First root x = beta L of the clamped beam with a tip point mass ratio mu."""

    def f(x):
        return (
            1 + np.cos(x) * np.cosh(x) + mu * x * (np.cos(x) * np.sinh(x) - np.sin(x) * np.cosh(x))
        )

    return brentq(f, 1e-3, 3.0, xtol=1e-15, rtol=1e-15)  # the first root: x < pi


def tip_mass_hz(mu: float) -> float:
    x = tip_mass_root(mu)
    return x**2 / (2 * np.pi * L**2) * np.sqrt(STEEL.E * ROD.Iy / (STEEL.rho * ROD.A))


@functools.cache
def cantilever():
    return pp.load_robot(DATA / "cantilever.urdf", geometry=False)


def cantilever_model(elements, joints=(), condensation="none"):
    spec = ElasticSpec(
        defaults=LinkSpec(material=STEEL, section=ROD, elements=elements, mass="material"),
        links={"beam": {"tip": "tip_frame"}},
        joints=dict(joints),
    )
    lay = pp.build_layout(cantilever(), spec)
    return pp.build_model(lay, q=None, condensation=condensation)


def rigid_motions(st):
    """(n_raw, 6) raw DOFs of the rigid motions [t; r] about the world origin."""
    X = np.zeros((st.layout.n_raw, 6))
    Gs = G_batch(st.nodes)
    for k in range(st.layout.n_nodes):
        X[6 * k : 6 * k + 6] = Gs[k]
    return X


def f_roundoff(model, modes):
    """Relative round-off bound of each computed frequency: half its eigenvalue's."""
    return 0.5 * modes_roundoff(model.K, model.M, modes.eigenvalues, modes.vectors)


def mass_tol(*models):
    """Round-off of differences of rigid_mass: X^T M X sums n_raw terms (masses, m c, m c c^T
    + I), each within n_raw eps of the largest entry."""
    return max(m.layout.n_raw * EPS * np.abs(rigid_mass(m)).max() for m in models)


def rigid_mass(model):
    """6x6 kinetic-energy matrix of the rigid motions from the raw mass matrix."""
    _, Mr = raw_matrices(model.structure)
    X = rigid_motions(model.structure)
    return X.T @ np.asarray(Mr.todense() if hasattr(Mr, "todense") else Mr) @ X


def dyad_about_origin(m, c, I):
    """6x6 rigid-motion mass of a body of mass m (kg) at c (m), inertia I (kg m^2) at c."""
    S = pin.skew(np.asarray(c, float))
    D = np.zeros((6, 6))
    D[:3, :3] = m * np.eye(3)
    D[:3, 3:] = -m * S
    D[3:, :3] = m * S
    D[3:, 3:] = I - m * S @ S
    return D


# ------------------------------------------------------------------- (a) closed form
@pytest.mark.parametrize("mu", [0.25, 1.0])
def test_cantilever_with_tip_joint_mass_matches_the_frequency_equation(mu):
    m_tip = mu * STEEL.rho * ROD.A * L
    ref = tip_mass_hz(mu)
    assert tip_mass_root(mu) < 1.8751040687  # a tip mass lowers the bare cantilever's root
    errors, floor = [], []
    for n in (2, 4, 8):
        model = cantilever_model(n, {"tip_joint": JointSpec(mass=m_tip)})
        modes = pp.compute_modes(model, 1)
        errors.append(modes.frequencies_hz[0] / ref - 1.0)
        floor.append(f_roundoff(model, modes)[0])
    errors, floor = np.array(errors), np.array(floor)
    # consistent mass, cubic Hermite: from above (Rayleigh-Ritz), to f1's round-off (which
    # at 16 elements, 2.6e-8, would exceed the error there, 4.9e-9: stopped at 8)
    assert np.all(errors > -floor)
    # h^4: measured orders 3.87, 3.97 (pre-asymptotic at 2 elements); the round-off moves
    # them by log2(1 + 2 floor / error) < 0.01
    assert np.all(np.log2(errors[:-1] / errors[1:]) > 3.8), np.log2(errors[:-1] / errors[1:])


def test_tip_mass_root_reduces_to_the_bare_cantilever():
    # the tabulated root to its 10 decimals (brentq: 1e-15)
    assert tip_mass_root(0.0) == pytest.approx(1.8751040687, rel=0, abs=5e-11)
    # a heavy tip: the spring-mass limit x^4 = 3 / (mu + 33/140), Rayleigh's quotient with the
    # static shape (the beam's effective mass 33/140 rho A L; 2.4e-5 here), next order mu^-2
    mu = 1e4
    assert tip_mass_root(mu) ** 4 == pytest.approx(3 / (mu + 33 / 140), rel=mu**-2, abs=0)


@pytest.mark.parametrize("side", ["both", "parent", "child", 0.3])
def test_split_of_a_joint_inside_a_body_does_not_matter(side):
    m_tip = 0.5 * STEEL.rho * ROD.A * L
    model = cantilever_model(4, {"tip_joint": JointSpec(mass=m_tip, side=side)})
    f = pp.compute_modes(model, 3)
    ref = pp.compute_modes(cantilever_model(4, {"tip_joint": JointSpec(mass=m_tip)}), 3)
    # the same node's mass split in parts (a rounding of m at most): two solves' round-off
    rtol = 2 * f_roundoff(model, f).max()
    np.testing.assert_allclose(f.frequencies_hz, ref.frequencies_hz, rtol=rtol, atol=0)


# ------------------------------------------------------------------- (b) mass and inertia
def test_tip_joint_mass_adds_its_mass_and_inertia():
    m, inertia = 0.7, (1e-3, 2e-3, 2.5e-3)
    models = (
        cantilever_model(4),
        cantilever_model(4, {"tip_joint": JointSpec(mass=m, inertia=inertia)}),
    )
    bare, loaded = (rigid_mass(md) for md in models)
    dM = loaded - bare
    tol = dict(rtol=0, atol=mass_tol(*models))
    np.testing.assert_allclose(dM[:3, :3], m * np.eye(3), **tol)
    # about the world z axis through the root: I_zz + m L^2
    assert dM[5, 5] == pytest.approx(inertia[2] + m * L**2, rel=0, abs=tol["atol"])
    np.testing.assert_allclose(dM, dyad_about_origin(m, [L, 0, 0], np.diag(inertia)), **tol)


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def ur5_model(ur5, joints=()):
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=2, mass="material"
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
        joints=dict(joints),
    )
    return pp.build_model(pp.build_layout(ur5, spec), Q_UR5, condensation="none")


@pytest.mark.parametrize("side", ["both", "parent", "child", 0.3])
def test_ur5_joint_mass_is_a_rigid_body_at_the_joint_frame(ur5, side):
    m, inertia = 1.3, (2e-3, 3e-3, 4e-3)
    js = JointSpec(mass=m, inertia=inertia, side=side)
    model, bare = ur5_model(ur5, {"elbow_joint": js}), ur5_model(ur5)
    dM = rigid_mass(model) - rigid_mass(bare)
    data = ur5.model.createData()
    pin.forwardKinematics(ur5.model, data, Q_UR5)
    oM = data.oMi[ur5.model.getJointId("elbow_joint")]
    R = np.array(oM.rotation)
    ref = dyad_about_origin(m, oM.translation, R @ np.diag(inertia) @ R.T)
    np.testing.assert_allclose(dM, ref, rtol=0, atol=mass_tol(model, bare))
    # the parts sit on the joint's two nodes, in the chapter's split (f m, (1 - f) m: an ulp)
    conn = next(c for c in model.layout.connections if c.name == "elbow_joint")
    parts = {n: pm for n, _, _, pm, _ in model.layout.point_masses}
    f = {"both": 0.5, "parent": 1.0, "child": 0.0}.get(side, side)
    expected = {conn.node_a: f * m, conn.node_b: (1 - f) * m}
    assert parts == pytest.approx({k: v for k, v in expected.items() if v > 0}, rel=2 * EPS, abs=0)


def test_ur5_joint_mass_lowers_the_frequencies(ur5):
    m0, m1 = ur5_model(ur5), ur5_model(ur5, {"elbow_joint": JointSpec(mass=3.0)})
    modes0, modes1 = pp.compute_modes(m0, 4), pp.compute_modes(m1, 4)
    f0, f1 = modes0.frequencies_hz, modes1.frequencies_hz
    # more mass, never higher (Rayleigh), to both frequencies' round-off (they drop 8-33 %)
    assert np.all(f1 <= f0 * (1 + f_roundoff(m0, modes0) + f_roundoff(m1, modes1)))
    assert f1[0] < f0[0] * (1 - 1e-3)


# ------------------------------------------------------------------- (c) spec and TOML
def test_joint_spec_mass_fields():
    js = JointSpec("elastic", 1e4, mass=2, inertia=[1e-3, 1e-3, 1.5e-3], side=0.25)
    assert js.mass == 2.0 and js.inertia == (1e-3, 1e-3, 1.5e-3) and js.side == 0.25
    assert JointSpec() == JointSpec("locked", None, 0.0, (0, 0, 0), "both")


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(mass=-1.0), ">= 0"),
        (dict(mass=float("nan")), "finite"),
        (dict(mass=True), "finite"),
        (dict(inertia=(1e-3, 1e-3, 1e-3)), "needs a joint mass"),
        (dict(mass=1.0, inertia=(1e-3, 1e-3)), "3 principal moments"),
        (dict(mass=1.0, inertia=(1e-3, 1e-3, 3e-3)), "triangle"),
        (dict(mass=1.0, inertia=(-1e-3, 1e-3, 1e-3)), ">= 0"),
        (dict(mass=1.0, side="left"), "both, parent, child"),
        (dict(mass=1.0, side=1.5), "both, parent, child"),
        (dict(mass=1.0, side=-0.1), ">= 0"),
    ],
)
def test_joint_mass_bad_values_are_refused(kw, word):
    with pytest.raises(SpecError, match=word):
        JointSpec(**kw)


def test_toml_round_trip_of_joint_masses():
    spec = ElasticSpec(
        joints={
            "j1": JointSpec("elastic", 1e4, mass=1.5, inertia=(1e-3, 1e-3, 2e-3), side=0.25),
            "j2": JointSpec(mass=2.0, side="child"),
            "j3": JointSpec("passive"),
        },
        actuated_default=JointSpec(mass=0.5),
    )
    text = spec_to_toml_string(spec)
    assert spec_from_toml_string(text) == spec
    parsed = spec_from_toml_string(
        '[joints.elbow]\nmass = 1.2\ninertia = [1e-3, 1e-3, 2e-3]\nside = "parent"\n'
    )
    assert parsed.joint("elbow") == JointSpec(mass=1.2, inertia=(1e-3, 1e-3, 2e-3), side="parent")


@pytest.mark.parametrize(
    "text, word",
    [
        ("[joints.j]\nmass = -2\n", ">= 0"),
        ('[joints.j]\nmass = "heavy"\n', "finite numbers"),
        ("[joints.j]\nmass = 1\ninertia = [1, 1, 3]\n", "triangle"),
        ("[joints.j]\ninertia = [1e-3, 1e-3, 1e-3]\n", "needs a joint mass"),
        ('[joints.j]\nmass = 1\nside = "middle"\n', "both, parent, child"),
        ("[joints.j]\nmas = 1\n", "'mas'"),
    ],
)
def test_toml_bad_joint_masses_are_refused(text, word):
    with pytest.raises(SpecError, match=word) as err:
        spec_from_toml_string(text)
    assert "[joints.j]" in str(err.value)


def test_loop_joint_mass_is_a_rigid_body_at_the_loop_point(tmp_path):
    from fourbar import fourbar_urdf

    path, q, loop = fourbar_urdf(tmp_path / "fb.urdf")
    robot = pp.load_robot(path, geometry=False)
    m, inertia = 0.4, (1e-3, 1e-3, 1.5e-3)  # axisymmetric about the loop axis z

    def build(j4):
        spec = ElasticSpec(
            defaults=LinkSpec(material=STEEL, section=Tube(0.03, 0.003), elements=2),
            joints={"j2": "passive", "j3": "passive", "j4": j4},
        )
        lay = pp.build_layout(robot, spec, loops=[loop])
        return pp.build_model(lay, q, condensation="none")

    loaded, bare = (
        build(JointSpec("passive", mass=m, inertia=inertia, side=0.4)),
        build(JointSpec("passive")),
    )
    dM = rigid_mass(loaded) - rigid_mass(bare)
    ref = dyad_about_origin(m, [0.7, 0.0, 0.0], np.diag(inertia))
    np.testing.assert_allclose(dM, ref, rtol=0, atol=mass_tol(loaded, bare))
    conn = next(c for c in loaded.layout.connections if c.kind == "loop")
    parts = {n: pm for n, _, _, pm, _ in loaded.layout.point_masses}
    # 0.4 m and (1 - 0.4) m: an ulp
    assert parts == pytest.approx({conn.node_a: 0.4 * m, conn.node_b: 0.6 * m}, rel=2 * EPS, abs=0)


# ------------------------------------------------------------------- seed eq. 46b
def seed_joint_mass_b(ref, M_L, M_R):
    """Seed eq. 46b: M_b = X^T M_L X + G^T M_R G on (u_1^1, u_2^2), with u_1^2 = X u (eq. 26)
    and u_2^1 = G u (eq. 21), through eqs. 18-26 (eq. 22 re-derived, as in
    tests/test_chapter_joint_cases.py).

    Returns:
        M_b, the magnitude ``|X|^T |M_L| |X| + |G|^T |M_R| |G|`` of its products, and the
        round-off of its two inverses (10 eps cond each, tests/tolerances.py).
    """
    from test_chapter_joint_cases import blocks

    K11a, K12a, K21a, K22a = blocks(ref["K1"])
    K11b, K12b, K21b, K22b = blocks(ref["K2"])
    H = ref["H"]
    S_inv = H.T @ K22a @ H
    S = np.linalg.inv(S_inv)
    F1, F2 = -S @ H.T @ K21a, -S @ H.T @ K22a  # eq. 19
    Z_inv = K22a + K11b + K22a @ H @ F2 + F2.T @ H.T @ K22a + F2.T @ H.T @ K22a @ H @ F2
    Z = np.linalg.inv(Z_inv)
    G1 = -Z @ (K21a + K22a @ H @ F1 + F2.T @ H.T @ K21a + F2.T @ H.T @ K22a @ H @ F1)
    G2 = -Z @ K12b
    Y1, Y2 = F1 + F2 @ G1, F2 @ G2  # eq. 24
    X = np.hstack([G1 + H @ Y1, G2 + H @ Y2])  # eq. 26
    G = np.hstack([G1, G2])  # eq. 21
    mag = np.abs(X).T @ np.abs(M_L) @ np.abs(X) + np.abs(G).T @ np.abs(M_R) @ np.abs(G)
    return X.T @ M_L @ X + G.T @ M_R @ G, mag, roundoff(S_inv) + roundoff(Z_inv)


@pytest.mark.parametrize("side", ["both", 0.3])
@pytest.mark.parametrize("generic", [False, True], ids=["neutral", "generic"])
def test_case_b_joint_mass_is_the_seed_eq_46b(generic, side):
    import test_chapter_joint_cases as ch

    m, inertia = 0.8, (1e-3, 1.5e-3, 2e-3)
    name, section, links = ch.CASES["b"]
    robot = pp.load_robot(DATA / f"{name}.urdf", free_flyer=True, geometry=False)

    def build(jp):
        spec = ElasticSpec(
            defaults=LinkSpec(material=STEEL, section=section, elements=1, mass="material"),
            links=links,
            joints={"jp": jp},
        )
        q, _, _ = ch.configuration("b", generic)
        return pp.build_model(pp.build_layout(robot, spec), q=q, condensation="cammarata")

    loaded = build(JointSpec("passive", mass=m, inertia=inertia, side=side))
    bare = build(JointSpec("passive"))
    ref = ch.seed_case_b(generic)
    _, root, angles = ch.configuration("b", generic)
    pose, _, _ = ch.forward(name, root, angles)
    R = pose["beam2"][0]  # the joint frame of jp at the pose (child link frame)
    J = R @ np.diag(inertia) @ R.T
    f = {"both": 0.5}.get(side, side)
    M_J, mag, solve = seed_joint_mass_b(
        ref, ch.dyad(f * m, f * J), ch.dyad((1 - f) * m, (1 - f) * J)
    )
    lay = loaded.layout
    Tm = ch.seed_map(loaded, lay.body("beam1").nodes[0], lay.body("beam2").nodes[-1])
    ref_J = Tm.T @ M_J @ Tm
    # round-off: each side sums products of its factors in its own grouping (gamma_m of their
    # magnitude, m the inner dimensions), and the condensations' solves (the pipeline's: 10
    # eps cond of the condensed 7x7 block, ref["solve"]; the seed route's two inverses). The
    # pipeline's is the difference of two mass matrices: the beams' magnitude counts twice
    W, Mw, At = ref["W"], ref["Mw"], np.abs(Tm)
    pipe = At.T @ np.abs(W).T @ np.abs(Mw) @ np.abs(W) @ At
    inner = 2 * Tm.shape[0] + 2 * W.shape[0] + 24
    tol = 2 * (inner * EPS + ref["solve"] + solve) * (2 * pipe.max() + (At.T @ mag @ At).max())
    assert ch.rel_err(loaded.M - bare.M, ref_J) <= tol / np.abs(ref_J).max()
    np.testing.assert_array_equal(loaded.K, bare.K)
