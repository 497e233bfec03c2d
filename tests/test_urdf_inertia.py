"""URDF inertia kept exactly with flexible links: ``mass = "urdf-exact"`` (issue 12 item 2).

Outside truth: pinocchio's CRBA ``M(q)``, ``computeTotalMass`` and ``centerOfMass``. The
rigid joint motions are mapped onto the nodal arrays here, independently of the package's
rigid offsets: each node moves with its joint's LOCAL_WORLD_ALIGNED Jacobian,
``v_P = v_O + w x (P - O)``, joint coordinates at rest; the kinetic energy ``x^T M_raw x`` of
the raw, uncondensed mass matrix must equal ``v^T M_crba v`` (closed chains: ``q' = N v``,
``N`` a basis of the null space of the loop-closure Jacobian).
"""

import warnings

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sl
from tolerances import EPS, FACTOR, w2_roundoff

import pkm_pin as pp
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.loads import gravity_loads
from pkm_pin.elastic.structure import place
from pkm_pin.elastic.urdf_inertia import with_urdf_inertia
from pkm_pin.errors import SpecError
from pkm_pin.kinematics.residuals import closure_jacobian
from pkm_pin.kinematics.solver import actuated_values, solve_dk
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Tube

SERIAL = ("ur5", "panda")
PKMS = ("five_bar", "delta", "schoenflies_3t1r")
POSES = 3  # random poses per robot (seeded)


def load(name):
    with warnings.catch_warnings():  # short segments of the default spec are rigid offsets
        warnings.simplefilter("ignore", UserWarning)
        robot = pp.load_robot(name, geometry=False)
        return robot, resolve_spec(robot)


def layout(robot, spec, mode="urdf-exact"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        lay = pp.build_layout(robot, spec.replace_defaults(mass=mode))
    flexible = [b for b in lay.bodies if b.kind == "flexible"]
    assert len(flexible) >= 3 and all(b.spec.mass == mode for b in flexible)
    return lay


def random_poses(robot, seed):
    rng = np.random.default_rng(seed)
    model = robot.model
    if not getattr(robot, "loops", ()):
        lo = np.maximum(model.lowerPositionLimit, -np.pi)
        hi = np.minimum(model.upperPositionLimit, np.pi)
        return [lo + rng.uniform(size=model.nq) * (hi - lo) for _ in range(POSES)]
    a0 = actuated_values(robot, robot.q0)
    return [np.array(solve_dk(robot, a0 + rng.uniform(-0.1, 0.1, a0.size)).q) for _ in range(POSES)]


def nodal_map(lay, q):
    """(n_raw, nv): nodal arrays [u; r] of unit joint velocities (pinocchio Jacobians)."""
    model = lay.robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    X = np.zeros((lay.n_raw, model.nv))
    for k, j in enumerate(lay.node_joint.tolist()):
        if j == 0:
            continue
        J = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)
        r = data.oMi[j].rotation @ lay.node_local[k]  # P - O, world axes
        X[6 * k : 6 * k + 3] = J[:3] - pin.skew(r) @ J[3:]
        X[6 * k + 3 : 6 * k + 6] = J[3:]
    return X


def world_rigid_map(lay, q):
    """(n_raw, 6): nodal arrays of the rigid motions [t; w] about the world origin."""
    model = lay.robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    Phi = np.zeros((lay.n_raw, 6))
    for k, j in enumerate(lay.node_joint.tolist()):
        p = data.oMi[j].act(lay.node_local[k])
        Phi[6 * k : 6 * k + 6] = np.block(
            [[np.eye(3), -pin.skew(p)], [np.zeros((3, 3)), np.eye(3)]]
        )
    return Phi


def crba(model, q):
    Mc = pin.crba(model, model.createData(), q)
    return np.triu(Mc) + np.triu(Mc, 1).T


def kinetic_error(lay, q, mass="consistent"):
    """max |E_elastic - E_crba| / max |E_crba| over the rigid motions (closed: q' = N v), and
    its round-off bound: the correction of with_urdf_inertia is exact up to round-off, so both
    sides are sums of the same terms, off by FACTOR eps max(|X|^T |M| |X|) / max |E_crba| (the
    size of the products' terms; measured <= 2.6 eps of it)."""
    robot = lay.robot
    st = place(lay, q)
    Mr = raw_matrices(st, mass)[1]
    Mr = Mr.toarray() if hasattr(Mr, "toarray") else Mr
    X = nodal_map(lay, q)
    E, Ec = X.T @ Mr @ X, crba(robot.model, q)
    S = np.abs(X).T @ np.abs(Mr) @ np.abs(X)
    if getattr(robot, "loops", ()):
        N = sl.null_space(closure_jacobian(robot, q))
        assert N.shape[1] >= 1
        E, Ec, S = N.T @ E @ N, N.T @ Ec @ N, np.abs(N).T @ S @ np.abs(N)
    scale = np.abs(Ec).max()
    return np.abs(E - Ec).max() / scale, FACTOR * EPS * S.max() / scale


@pytest.fixture(scope="module", params=SERIAL + PKMS)
def robot_spec(request):
    return load(request.param)


def test_rigid_motions_carry_the_crba_inertia(robot_spec):
    robot, spec = robot_spec
    lay = layout(robot, spec)
    for i, q in enumerate(random_poses(robot, 12)):
        for mass in ("consistent", "lumped"):
            err, bound = kinetic_error(lay, q, mass)
            assert err <= bound, (robot.name, i, mass, err / bound)


@pytest.mark.parametrize("name", SERIAL)
def test_uniform_urdf_beams_miss_the_crba_inertia(name):
    """The check can fail: uniform beams with the URDF mass (mass = "urdf") are far off."""
    robot, spec = load(name)
    lay = layout(robot, spec, mode="urdf")
    assert kinetic_error(lay, random_poses(robot, 12)[0])[0] > 1e-2  # 1e13 x the round-off


def test_total_mass_com_and_weight_equal_pinocchio(robot_spec):
    robot, spec = robot_spec
    lay = layout(robot, spec)
    model = robot.model
    q = random_poses(robot, 7)[0]
    m = pp.build_model(lay, q, condensation="none")
    Mr = raw_matrices(m.structure)[1]
    Mr = Mr.toarray() if hasattr(Mr, "toarray") else Mr
    Phi = world_rigid_map(lay, q)
    Mrig = Phi.T @ Mr @ Phi
    total = pin.computeTotalMass(model)  # moving links (the clamped base is left out)
    com = pin.centerOfMass(model, model.createData(), q)
    # sums of the same masses and first moments (the correction is exact to round-off): off
    # by FACTOR eps times the size of the terms, |Phi|^T |M| |Phi| (kg, kg m)
    S = np.abs(Phi).T @ np.abs(Mr) @ np.abs(Phi)
    np.testing.assert_allclose(
        Mrig[:3, :3], total * np.eye(3), rtol=0, atol=FACTOR * EPS * S[:3, :3].max()
    )
    np.testing.assert_allclose(
        Mrig[3:, :3], total * pin.skew(com), rtol=0, atol=FACTOR * EPS * S[3:, :3].max()
    )
    # the self-weight sees the URDF centre of mass: resultant m g, moment c x m g (N, N m),
    # the same sums times g
    g = np.array(model.gravity.linear)
    f = gravity_loads(m)
    w = Phi.T @ f
    S = np.abs(Phi).T @ np.abs(f)
    np.testing.assert_allclose(w[:3], total * g, rtol=0, atol=FACTOR * EPS * S[:3].max())
    np.testing.assert_allclose(
        w[3:], np.cross(com, total * g), rtol=0, atol=FACTOR * EPS * S[3:].max()
    )


def test_mass_matrix_stays_positive_definite(robot_spec):
    robot, spec = robot_spec
    lay = layout(robot, spec)
    for mass in ("consistent", "lumped"):
        for cond in ("none", "cammarata"):
            m = pp.build_model(lay, condensation=cond, mass=mass)
            ev = np.linalg.eigvalsh(m.M.toarray() if hasattr(m.M, "toarray") else m.M)
            # positive definite beyond doubt: eigvalsh is off by ~ n eps ev[-1] (< 1e-12 of
            # it here), and ev[0] / ev[-1] >= 9.9e-7 (measured, the delta): far from 1e-9
            assert ev[0] > 1e-9 * ev[-1], (mass, cond, ev[0] / ev[-1])
        md = pp.compute_modes(m, 6)
        md.check(float(w2_roundoff(md).max()))  # residuals within the eigenvalues' round-off


def test_indefinite_link_is_refused_naming_it():
    """A section whose own torsional inertia is many times the link's URDF one cannot carry
    the URDF inertia with a positive mass matrix: refused, naming the link and the remedies."""
    robot, spec = load("ur5")
    spec = spec.replace_link("upper_arm_link", section=Tube(0.2, 0.02), rotary_inertia=True)
    with pytest.raises(SpecError, match=r"upper_arm_link.*mass = \"urdf\""):
        pp.build_model(layout(robot, spec))


def test_urdf_mode_is_unchanged():
    """mass = "urdf" keeps the uniform beams: the local element matrices are not touched."""
    robot, spec = load("ur5")
    lay = layout(robot, spec, mode="urdf")
    KM = np.zeros((2 * len(lay.elements), 12, 12))
    assert with_urdf_inertia(lay, KM) is KM
