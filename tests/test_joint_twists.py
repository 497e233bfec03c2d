"""Joint matrices H of the placed structure (pkm_pin.elastic.joints.twists) against pinocchio's
own joint Jacobians: each column of a tree connection's H is the world twist of one kept joint
coordinate (``getJointJacobian`` in LOCAL_WORLD_ALIGNED, at the joint origin) carried to the
connection point, ``v_P = v + w x (P - t_k)``; and P is the joint point in the world."""

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, FACTOR

import pkm_pin as pp
from pkm_pin.elastic.structure import place
from pkm_pin.spec.resolve import resolve_spec

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def check_H(robot, lay, poses) -> int:
    """Compare every tree connection's H and every P with pinocchio; the number checked."""
    model = robot.model
    checked = 0
    for q in poses:
        data = model.createData()
        st = place(lay, q, data)
        pin.computeJointJacobians(model, data, q)
        # the same placements and lever arms computed in another order: a few roundings of
        # unit rotations and lever arms up to the robot's size R (m), columns per unit rate
        R = max(1.0, max(float(np.linalg.norm(M.translation)) for M in data.oMi))
        tol = FACTOR * EPS * R
        for i, c in enumerate(lay.connections):
            Rj, tj = data.oMi[c.point_joint].rotation, data.oMi[c.point_joint].translation
            np.testing.assert_allclose(st.conn_P[i], Rj @ c.point_local + tj, rtol=0, atol=tol)
            if c.kind != "joint" or not c.ndof:
                continue
            cols = []
            for k, keep in zip(c.chain, c.chain_cols):
                J = pin.getJointJacobian(model, data, k, LWA)
                idx = model.joints[k].idx_v + np.flatnonzero(keep)
                d = st.conn_P[i] - data.oMi[k].translation
                for a in idx:
                    v, w = J[:3, a], J[3:, a]
                    cols.append(np.concatenate([v + np.cross(w, d), w]))
            np.testing.assert_allclose(st.conn_H[i], np.array(cols).T, rtol=0, atol=tol)
            checked += 1
    return checked


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta", "five_bar", "talos"])
def test_H_columns_are_pinocchio_twists_at_the_joint_point(name):
    robot = pp.load_robot(name, geometry=name == "talos")
    lay = pp.build_layout(robot, resolve_spec(robot) if robot.loops else pp.default_spec(robot))
    rng = np.random.default_rng(4)
    random_q = pin.integrate(robot.model, robot.q0, 0.3 * rng.standard_normal(robot.model.nv))
    poses = list(robot.poses.values()) if robot.loops else [random_q]
    assert check_H(robot, lay, poses)


def test_composite_joint_columns_are_carried_to_the_joint_point(tmp_path):
    """Three revolutes at three different origins through two massless links make one
    connection: the first two joints' columns are carried from their origins to the point."""
    from test_modelling_rules import _joint, _link, _steel, _urdf

    from pkm_pin import ElasticSpec, JointSpec

    robot = _urdf(
        tmp_path,
        "offset_chain",
        [
            _link("base"),
            _link("m1"),
            _link("m2"),
            _link("body", 3.0, "0.05 0 0", (0.04, 0.05, 0.07)),
            _joint("a", "base", "m1", "0.1 0.2 0.3", axis="1 0 0"),
            _joint("b", "m1", "m2", "0.2 0 0", axis="0 1 0"),
            _joint("c", "m2", "body", "0 0.15 0", axis="0 0 1"),
        ],
    )
    spring = JointSpec("elastic", 300.0)
    spec = ElasticSpec(defaults=_steel(), joints={"a": spring, "b": spring, "c": spring})
    lay = pp.build_layout(robot, spec)
    (conn,) = lay.connections
    assert len(conn.chain) == 3 and conn.ndof == 3
    rng = np.random.default_rng(2)
    assert check_H(robot, lay, [rng.uniform(-1, 1, 3) for _ in range(3)]) == 3
