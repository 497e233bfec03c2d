"""Invariants of the elastic model on real robots (example-robot-data)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, FACTOR, cond, modes_roundoff

import pkm_pin as pp
from pkm_pin.analysis.modal import SHIFT_RTOL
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


def modes_atol(model, modes):
    """Bound of :meth:`Modes.check`: a computed pair's relative residual and M-orthonormality
    error stay below its eigenvalue's relative round-off bound (tests/tolerances.py)."""
    k = modes.n_zero
    return float(
        modes_roundoff(model.K, model.M, modes.eigenvalues[k:], modes.vectors[:, k:]).max()
    )


def orthonormality_bounds(model, V):
    """Bounds of ``V^T M V - I`` for M-normalised eigenvectors V: (diagonal, off-diagonal).

    The diagonal is 1 by :func:`~pkm_pin.linalg.m_normalise` up to the rounding of two
    evaluations of ``v^T M v``, ``n eps |v|^T |M| |v|``. Off the diagonal LAPACK's vectors
    ``R^-1 Z`` (``K + sigma M = R^T R``, Z orthonormal) are orthonormal to
    ``n eps cond(R) = n eps sqrt(cond(K + sigma M))`` (Jacobi-scaled), times FACTOR.
    """
    n = model.K.shape[0]
    diag = n * EPS * np.einsum("ik,ij,jk->k", np.abs(V), np.abs(model.M), np.abs(V))
    dK, dM = np.abs(np.diag(model.K)), np.abs(np.diag(model.M))
    sigma = SHIFT_RTOL * float(np.max(dK / dM))
    off = FACTOR * n * EPS * np.sqrt(cond(model.K + sigma * model.M))
    return diag, off


def assert_m_orthonormal(model, V):
    E = V.T @ model.M @ V - np.eye(V.shape[1])
    diag, off = orthonormality_bounds(model, V)
    assert np.all(np.abs(np.diag(E)) <= diag), np.abs(np.diag(E)) / diag
    assert np.abs(E - np.diag(np.diag(E))).max() <= off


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
    # the two roundings of each entry of T^T K_raw T (sums of n terms): n eps |K| at most
    n = K.shape[0]
    assert np.abs(K - K.T).max() <= n * EPS * np.abs(K).max()
    assert np.abs(M - M.T).max() <= n * EPS * np.abs(M).max()
    # all joints locked: a structure, K PD (smallest eigenvalue 3e5 times eigvalsh's error
    # n eps |K|_2; M's 3e6 times)
    assert np.linalg.eigvalsh(K)[0] > 0
    assert np.linalg.eigvalsh(M)[0] > 0
    modes = pp.compute_modes(m, 10)
    assert modes.n_zero == 0
    modes.check(modes_atol(m, modes))


def test_rotating_the_whole_robot_leaves_frequencies_unchanged(ur5):
    m0 = pp.build_model(pp.build_layout(ur5, steel()), Q)
    modes0 = pp.compute_modes(m0, 10)
    model = pin.Model(ur5.model)
    R = pin.rpy.rpyToMatrix(0.4, -1.1, 2.0)
    model.jointPlacements[1] = pin.SE3(R, np.array([0.3, -0.2, 1.0])) * model.jointPlacements[1]
    rotated = dataclasses.replace(ur5, model=model)
    m1 = pp.build_model(pp.build_layout(rotated, steel()), Q)
    modes1 = pp.compute_modes(m1, 10)
    # the same structure in other coordinates: each frequency off by half its eigenvalue's
    # round-off in each model
    er = [
        modes_roundoff(m.K, m.M, md.eigenvalues, md.vectors)
        for m, md in ((m0, modes0), (m1, modes1))
    ]
    f0, f1 = modes0.frequencies_hz, modes1.frequencies_hz
    assert np.all(np.abs(f1 - f0) <= 0.5 * (er[0] + er[1]) * f0), f1 / f0 - 1


def test_urdf_mass_mode_gives_the_urdf_total_mass(ur5):
    m = pp.build_model(pp.build_layout(ur5, steel(mass="urdf")), Q, condensation="none")
    _, Mr = raw_matrices(m.structure)
    X = rigid_motions(m.structure)
    Mrig = X.T @ Mr @ X
    total = pin.computeTotalMass(ur5.model)  # moving links (the clamped base is left out)
    # sums of the positive translational entries of M: n eps relative at most
    np.testing.assert_allclose(np.diag(Mrig)[:3], total, rtol=Mr.shape[0] * EPS, atol=0)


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
    # X^T M X sums n terms of the bodies' dyads (masses, m c, m c c^T + I) two ways: n eps
    # of each block's scale (total, total R, total R^2; R the farthest node from the origin)
    tol = Mr.shape[0] * EPS * total
    R = np.linalg.norm(m.structure.nodes, axis=1).max()
    # translation block m I (off-diagonal zeros included)
    np.testing.assert_allclose(Mrig[:3, :3], total * np.eye(3), rtol=0, atol=tol)
    # coupling block -m [c]x  (u = t + r x x = t - [x]x r)
    c = -np.array([Mrig[2, 4], Mrig[0, 5], Mrig[1, 3]]) / total
    np.testing.assert_allclose(c, com, rtol=0, atol=tol * R / total)
    # the whole block, not three of its entries: skew, zero diagonal
    np.testing.assert_allclose(Mrig[:3, 3:], -total * pin.skew(com), rtol=0, atol=tol * R)
    # rotational inertia about the CoM equals pinocchio's centroidal composite inertia
    pin.ccrba(robot.model, data, q, np.zeros(robot.model.nv))
    Dc = pin.skew(com)
    IG = Mrig[3:, 3:] - total * Dc @ Dc.T
    np.testing.assert_allclose(IG, data.Ig.inertia, rtol=0, atol=tol * R**2)


def test_free_flying_robot_has_six_zero_modes():
    robot = pp.load_robot("ur5", geometry=False, free_flyer=True)
    q = pin.neutral(robot.model)
    q[7:] = Q
    m = pp.build_model(pp.build_layout(robot, steel()), q, condensation="none")
    modes = pp.compute_modes(m, 9)
    assert modes.n_zero == 6
    assert modes.frequencies_hz[6] > 1.0
    # the zero modes are rigid motions: no strain energy, S^T K S is the rounding of the
    # product, n eps |S|^T |K| |S|
    S = modes.shapes[:, :6]
    n = m.K.shape[0]
    assert np.all(np.abs(S.T @ m.K @ S) <= n * EPS * (np.abs(S).T @ np.abs(m.K) @ np.abs(S)))
    # mass-normalised and independent: the six span all rigid motions
    assert_m_orthonormal(m, S)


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
    f_soft = pp.compute_modes(pp.build_model(pp.build_layout(ur5, soft), Q), 3).frequencies_hz
    f_stiff = []
    for k in (1e8, 1e9):
        stiff = steel().replace_joint("elbow_joint", JointSpec("elastic", (k,)))
        model = pp.build_model(pp.build_layout(ur5, stiff), Q, condensation="none")
        f_stiff.append(pp.compute_modes(model, 3).frequencies_hz)
    assert f_soft[0] < 0.5 * f_locked[0]
    # a spring in series only adds flexibility: never above the locked joint, and the locked
    # joint is its stiff limit, the gap falling as 1/k (the next order k_links / k ~ 1e-4).
    # k = 1e8, 1e9 N m/rad: gaps 5e-5, 5e-6, 12 times the frequencies' round-off bound
    # (half modes_roundoff, 4e-7 at mode 1) at 1e9, which bounds the ratio's error by 9 %
    assert np.all(f_stiff[1] < f_locked), f_stiff[1] / f_locked - 1
    ratio = (f_locked - f_stiff[0]) / (f_locked - f_stiff[1])
    assert np.all((8.5 < ratio) & (ratio < 11.5)), ratio


def test_refinement_converges(ur5):
    f = [
        pp.compute_modes(
            pp.build_model(pp.build_layout(ur5, steel(elements=n)), Q, condensation="none"), 4
        ).frequencies_hz
        for n in (2, 4, 8, 16)
    ]
    err = np.array([np.abs(fi / f[-1] - 1) for fi in f[:-1]])  # per mode, vs 16 elements
    # at least second order, as the linear torsion elements (cubic bending: h^4): against
    # the 16-element result an h^2 error falls by 4.2 from 2 to 4 and by 5.0 from 4 to 8
    # elements (measured 9.2 and 7.4 at the slowest mode). The frequencies' round-off (the
    # sparse solver's floor 1e-13 at 8 and 16 elements, dense 4e-7 at most) is far below
    assert np.all(err[0] > 4 * err[1]) and np.all(err[1] > 4 * err[2]), err


def test_every_arm_builds_with_embedded_defaults():
    for name in ("ur3", "ur5", "ur10", "panda", "talos_arm", "kinova", "z1", "xarm7", "so100"):
        robot = pp.load_robot(name, geometry=True)
        m = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
        modes = pp.compute_modes(m, 6)
        assert modes.n_zero == 0 and modes.frequencies_hz[0] > 0.1, name
        modes.check(modes_atol(m, modes))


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
    # sums of the positive translational entries of M: n eps relative at most
    total = pin.computeTotalMass(panda.model)
    np.testing.assert_allclose(np.diag(Mrig)[:3], total, rtol=Mr.shape[0] * EPS, atol=0)
    from pkm_pin.robot.inertia import link_inertias

    # the hand's URDF mass, merged with the massless link8 (a sum of a few masses)
    i = list(lay.rigid_nodes).index(hand.nodes[0])
    hand_mass = link_inertias(panda.model)["panda_hand"].mass
    assert lay.rigid_mass[i] == pytest.approx(hand_mass, rel=4 * EPS, abs=0)


def test_dense_modes_are_m_orthonormal_across_a_wide_spectrum(ur5):
    """40 UR5 frame modes (a spread of ~10^3 in frequency): phi^T M phi = I, its diagonal to
    the rounding of ``phi^T M phi`` (6.7e-14 here), its off-diagonal to LAPACK's bound, and
    each pair's residual below the modes check. (Scaling LAPACK's B-normalised vectors by
    1/sqrt(mu) instead of normalising against M misses the diagonal by 6.2e-12 here, 3.6e-11
    at other poses: the last digits of the stiff modes.)"""
    m = pp.build_model(pp.build_layout(ur5, steel()), Q, condensation="none")
    modes = pp.compute_modes(m, 40)
    assert modes.solver == "dense" and modes.count == 40
    assert_m_orthonormal(m, modes.shapes)
    modes.check(modes_atol(m, modes))
