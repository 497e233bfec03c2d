"""Invariants of the elastic model on real robots (example-robot-data)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import pkm_pin as pp
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.geometry import G_batch
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.sections import Tube

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])


def steel(**kw):
    d = dict(material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=4, mass="material")
    d.update(kw)
    return ElasticSpec(defaults=LinkSpec(**d), links={"wrist_3_link": {"tip": "tool0"}})


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def rigid_motions(st):
    """(n_raw, 6) raw DOFs of the rigid motions [t; r] about the world origin."""
    lay = st.layout
    X = np.zeros((lay.n_raw, 6))
    G = G_batch(st.nodes)
    for k in range(lay.n_nodes):
        X[6 * k : 6 * k + 6] = G[k]
    return X


@pytest.mark.parametrize("cond", ["none", "cammarata"])
@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_symmetry_definiteness(ur5, cond, mass):
    m = pp.build_model(pp.build_layout(ur5, steel()), Q, condensation=cond, mass=mass)
    K, M = m.K, m.M
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
    assert np.linalg.eigvalsh(K)[0] > 0  # all joints locked: a structure, K PD
    assert np.linalg.eigvalsh(M)[0] > 0
    modes = pp.compute_modes(m, 10)
    assert modes.n_zero == 0
    modes.check(1e-8)


def test_rotating_the_whole_robot_leaves_frequencies_unchanged(ur5):
    f0 = pp.compute_modes(pp.build_model(pp.build_layout(ur5, steel()), Q), 10).frequencies_hz
    model = pin.Model(ur5.model)
    R = pin.rpy.rpyToMatrix(0.4, -1.1, 2.0)
    model.jointPlacements[1] = pin.SE3(R, np.array([0.3, -0.2, 1.0])) * model.jointPlacements[1]
    rotated = dataclasses.replace(ur5, model=model)
    f1 = pp.compute_modes(pp.build_model(pp.build_layout(rotated, steel()), Q), 10).frequencies_hz
    np.testing.assert_allclose(f1, f0, rtol=1e-9)


def test_urdf_mass_mode_gives_the_urdf_total_mass(ur5):
    m = pp.build_model(pp.build_layout(ur5, steel(mass="urdf")), Q, condensation="none")
    _, Mr = raw_matrices(m.structure)
    X = rigid_motions(m.structure)
    Mrig = X.T @ Mr @ X
    total = pin.computeTotalMass(ur5.model)  # moving links (the clamped base is left out)
    np.testing.assert_allclose(np.diag(Mrig)[:3], total, rtol=1e-12)


def test_rigid_robot_mass_and_com_equal_pinocchio():
    robot = pp.load_robot("ur5", geometry=False, free_flyer=True)
    q = pin.neutral(robot.model)
    q[7:] = Q
    spec = ElasticSpec(defaults=LinkSpec(flexible=False))
    m = pp.build_model(pp.build_layout(robot, spec), q, condensation="none")
    _, Mr = raw_matrices(m.structure)
    X = rigid_motions(m.structure)
    Mrig = X.T @ Mr @ X
    data = robot.model.createData()
    total = pin.computeTotalMass(robot.model)
    com = pin.centerOfMass(robot.model, data, q)
    # translation block m I (off-diagonal zeros included)
    np.testing.assert_allclose(Mrig[:3, :3], total * np.eye(3), rtol=0, atol=1e-12 * total)
    # coupling block -m [c]x  (u = t + r x x = t - [x]x r)
    c = -np.array([Mrig[2, 4], Mrig[0, 5], Mrig[1, 3]]) / total
    np.testing.assert_allclose(c, com, atol=1e-12)
    # the whole block, not three of its entries: skew, zero diagonal (measured 4e-16)
    np.testing.assert_allclose(Mrig[:3, 3:], -total * pin.skew(com), rtol=0, atol=1e-12 * total)
    # rotational inertia about the CoM equals pinocchio's centroidal composite inertia
    pin.ccrba(robot.model, data, q, np.zeros(robot.model.nv))
    Dc = pin.skew(com)
    IG = Mrig[3:, 3:] - total * Dc @ Dc.T
    np.testing.assert_allclose(IG, data.Ig.inertia, atol=1e-10)


def test_free_flying_robot_has_six_zero_modes():
    robot = pp.load_robot("ur5", geometry=False, free_flyer=True)
    q = pin.neutral(robot.model)
    q[7:] = Q
    m = pp.build_model(pp.build_layout(robot, steel()), q, condensation="none")
    modes = pp.compute_modes(m, 9)
    assert modes.n_zero == 6
    assert modes.frequencies_hz[6] > 1.0
    # the zero modes are rigid motions: no strain energy
    S = modes.shapes[:, :6]
    assert np.abs(S.T @ m.K @ S).max() < 1e-13 * np.abs(m.K).max()  # measured 4.4e-17
    # mass-normalised and independent: the six span all rigid motions
    np.testing.assert_allclose(S.T @ m.M @ S, np.eye(6), rtol=0, atol=1e-12)


def test_passive_joint_without_elasticity_is_reported_as_mechanism(ur5):
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joints={"elbow_joint": JointSpec("passive")}
    )
    m = pp.build_model(pp.build_layout(ur5, spec), Q, condensation="none")
    modes = pp.compute_modes(m, 1)
    assert modes.n_zero == 1 and modes.frequencies_hz[0] == 0.0
    assert np.all(np.isfinite(modes.nodal))
    # the zero mode comes with its (non-zero) shape on the nodes
    shape = modes.mechanism_shapes()
    assert shape.shape[0] == 1 and np.abs(shape[0]).max() > 0
    with pytest.raises(pp.MechanismError) as e:
        pp.static_deflection(m, [("tool0", [0, 0, -10, 0, 0, 0])])
    assert e.value.shapes is not None


def test_elastic_joint_adds_the_spring_in_series(ur5):
    """A stiff elastic elbow tends to the locked result; a soft one lowers f1.

    condensation="none": cammarata would also condense the elbow's joint node (Guyan), which
    the locked model keeps, and raise the frequencies by ~4e-5.
    """
    lay_l = pp.build_layout(ur5, steel())
    f_locked = pp.compute_modes(pp.build_model(lay_l, Q, condensation="none"), 3).frequencies_hz
    soft = steel().replace_joint("elbow_joint", JointSpec("elastic", (1e3,)))
    stiff = steel().replace_joint("elbow_joint", JointSpec("elastic", (1e12,)))
    f_soft = pp.compute_modes(pp.build_model(pp.build_layout(ur5, soft), Q), 3).frequencies_hz
    f_stiff = pp.compute_modes(
        pp.build_model(pp.build_layout(ur5, stiff), Q, condensation="none"), 3
    ).frequencies_hz
    assert f_soft[0] < 0.5 * f_locked[0]
    # a spring in series only adds flexibility: never above the locked joint, and with
    # k = 1e12 N m/rad (~1e7 times the links' bending stiffness) within 5.1e-8 of it
    assert np.all(f_stiff < f_locked), f_stiff / f_locked - 1
    np.testing.assert_allclose(f_stiff, f_locked, rtol=2e-7)


def test_refinement_converges(ur5):
    f = [
        pp.compute_modes(
            pp.build_model(pp.build_layout(ur5, steel(elements=n)), Q, condensation="none"), 4
        ).frequencies_hz
        for n in (2, 4, 8, 16)
    ]
    err = [np.abs(fi / f[-1] - 1).max() for fi in f[:-1]]
    assert err[0] > err[1] > err[2]
    assert err[2] < 3e-6, err  # measured 6.7e-5, 5.4e-6, 7.3e-7 at 2, 4, 8 elements vs 16


def test_every_arm_builds_with_embedded_defaults():
    for name in ("ur3", "ur5", "ur10", "panda", "talos_arm", "kinova", "z1", "xarm7", "so100"):
        robot = pp.load_robot(name, geometry=True)
        m = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
        modes = pp.compute_modes(m, 6)
        assert modes.n_zero == 0 and modes.frequencies_hz[0] > 0.1, name
        modes.check(1e-7)


def test_fixed_attachments_keep_their_inertia_under_a_flexible_parent():
    """panda_hand hangs from panda_link7 by fixed joints (via the massless panda_link8):
    it stays a rigid body with its own URDF inertia while link7 is a beam."""
    panda = pp.load_robot("panda", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["aluminium"],
            section=Tube(0.08, 0.006),
            mass="urdf",
            flexible=False,
        ),
        links={"panda_link7": {"flexible": True, "tip": "panda_link8"}},
    )
    lay = pp.build_layout(panda, spec)
    hand = lay.body("panda_hand")
    assert hand.kind == "rigid" and lay.body("panda_link7").kind == "flexible"
    assert "panda_link8" in lay.body("panda_link7").links  # massless: a frame, not a body
    m = pp.build_model(lay, panda.q0, condensation="none")
    _, Mr = raw_matrices(m.structure)
    X = rigid_motions(m.structure)
    Mrig = X.T @ Mr @ X
    np.testing.assert_allclose(np.diag(Mrig)[:3], pin.computeTotalMass(panda.model), rtol=1e-12)
    from pkm_pin.robot.inertia import link_inertias

    i = list(lay.rigid_nodes).index(hand.nodes[0])
    assert lay.rigid_mass[i] == pytest.approx(
        link_inertias(panda.model)["panda_hand"].mass, rel=1e-12
    )


def test_dense_modes_are_m_orthonormal_across_a_wide_spectrum(ur5):
    """40 UR5 frame modes (a spread of ~10^3 in frequency): phi^T M phi = I to 2e-12 (2e-13
    measured) and each pair's residual below the modes check. (Scaling LAPACK's B-normalised
    vectors by 1/sqrt(mu) instead of normalising against M gives 6.3e-12 here, 3.6e-11 at
    other poses: the last digits of the stiff modes.)"""
    m = pp.build_model(pp.build_layout(ur5, steel()), Q, condensation="none")
    modes = pp.compute_modes(m, 40)
    assert modes.solver == "dense" and modes.count == 40
    V = modes.shapes
    assert np.abs(V.T @ m.M @ V - np.eye(40)).max() < 2e-12
    assert modes.check() < 1e-8
