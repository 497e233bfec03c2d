"""Per-layout plans (computed at the first pose) must hold at every later pose.

Each case builds a model at pose A, then at pose B, and compares with a fresh layout built
directly at pose B: the answers must agree to round-off.
"""

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, ik_floor, roundoff, w2_roundoff

import pkm_pin as pp
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.geometry import G_batch
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Tube
from pkm_pin.sweep.workspace import home_target


def freq_and_compliance(layout, q, frame):
    m = pp.build_model(layout, q, condensation="none")
    md = pp.compute_modes(m, 8)
    return md, pp.cartesian_compliance(m, frame)


PLANS = ("local_geometry", "columns", "split")


def check_two_poses(robot, spec, qa, qb, frame):
    lay = pp.build_layout(robot, spec)
    pp.build_model(lay, qa)  # plans decided here
    decided = {name: getattr(lay.plans, name) for name in PLANS}
    assert all(p is not None for p in decided.values()), decided
    md, C = freq_and_compliance(lay, qb, frame)
    # pose B really ran on the plans of pose A (not rebuilt)
    assert all(getattr(lay.plans, name) is p for name, p in decided.items())
    md0, C0 = freq_and_compliance(pp.build_layout(robot, spec), qb, frame)
    # to round-off (measured: bitwise equal in every case here): other plans may sum the same
    # terms in another order, so K and M may differ by their assembly's rounding, a backward
    # error like a solve's: both frequencies within half w2_roundoff, both compliances
    # within 10 eps cond(K_s)
    m0, f, f0 = md0.model, md.frequencies_hz, md0.frequencies_hz
    b = w2_roundoff(md0)  # 0 on zero modes, exactly 0 on both sides
    assert md.n_zero == md0.n_zero and np.all(np.abs(f - f0) <= b * f0), (f - f0) / f0
    np.testing.assert_allclose(C, C0, rtol=0, atol=2 * roundoff(m0.K) * np.abs(C0).max())


@pytest.mark.parametrize("order", ["zero_first", "random_first"])
def test_rigid_links_elastic_joints(order):
    """Slave rows that vanish only at special poses (q = 0) are not dropped for good."""
    ur5 = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joint_default=JointSpec("elastic", (1e5,))
    )
    q0, q1 = np.zeros(6), np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    qa, qb = (q0, q1) if order == "zero_first" else (q1, q0)
    check_two_poses(ur5, spec, qa, qb, "tool0")


PRISMATIC = """<?xml version="1.0"?>
<robot name="telescope">
  <link name="base"/>
  <link name="outer"><inertial><mass value="1"/>
    <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="inner"><inertial><mass value="1"/>
    <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="outer"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="outer"/><child link="inner"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="inner"/><child link="tip"/><origin xyz="0.5 0 0"/>
    </joint>
</robot>
"""


@pytest.mark.parametrize("first", [0.0, 0.2])
def test_locked_prismatic_between_flexible_links(tmp_path, first):
    """A locked prismatic joint keeps its two nodes together only at slide = 0."""
    path = tmp_path / "telescope.urdf"
    path.write_text(PRISMATIC)
    robot = pp.load_robot(path, geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(material=pp.MATERIALS["steel"], section=Tube(0.03, 0.003), elements=3),
        links={"inner": {"tip": "tip"}},
    )
    qa, qb = np.array([0.3, first]), np.array([0.3, 0.2 - first])
    check_two_poses(robot, spec, qa, qb, "tip")


def test_shipped_pkms_at_two_poses():
    for name in ("delta", "schoenflies_3t1r"):
        robot = pp.load_robot(name, geometry=False)
        home = home_target(robot)
        t = home.copy()
        t[0] += 0.04
        qb = pp.solve_ik(robot, t).q
        check_two_poses(robot, resolve_spec(robot), robot.q0, qb, "tcp")


def test_point_mass_on_a_massless_intermediate_link():
    """The point mass sits at its frame, even when the frame's link is merged away."""
    robot = pp.load_robot("delta", geometry=False)
    spec = resolve_spec(robot)
    frame = "leg1_rod1_ball2"
    with_pm = spec.add_masses(PointMass(frame, 0.5))
    st0 = pp.build_model(pp.build_layout(robot, spec), condensation="none").structure
    st1 = pp.build_model(pp.build_layout(robot, with_pm), condensation="none").structure
    dM, tol = [], 0.0
    for st in (st0, st1):
        _, M = raw_matrices(st)
        X = np.zeros((st.layout.n_raw, 6))
        G = G_batch(st.nodes)
        for k in range(st.layout.n_nodes):
            X[6 * k : 6 * k + 6] = G[k]
        dM.append(X.T @ M @ X)
        # round-off of X^T M X: gamma_n |X|^T |M| |X| (the difference of the two cancels)
        err = st.layout.n_raw * EPS * (np.abs(X).T @ np.asarray(abs(M) @ np.abs(X)))
        tol = tol + err
    d = dM[1] - dM[0]
    np.testing.assert_allclose(np.diag(d)[:3], 0.5, rtol=0, atol=np.diag(tol)[:3].max())
    c = -np.array([d[2, 4], d[0, 5], d[1, 3]]) / 0.5
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    # the products' round-off over the mass, and that of the two forward kinematics
    c_tol = max(tol[2, 4], tol[0, 5], tol[1, 3]) / 0.5 + ik_floor(robot, robot.q0)
    np.testing.assert_allclose(c, data.oMf[robot.frame_id(frame)].translation, rtol=0, atol=c_tol)


def test_no_duplicate_beam_chain():
    """panda_link7 reaches panda_hand through the massless panda_link8: one chain, not two."""
    panda = pp.load_robot("panda")
    lay = pp.build_layout(panda, pp.default_spec(panda))
    body = lay.body("panda_link7")
    assert body.kind == "flexible" and len(body.nodes) == body.spec.elements + 1
