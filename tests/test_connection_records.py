"""The elastic layer's records: one connection type per kind, composite joints named by a tuple,
the body classification plan of the shipped robots, and one JointSpec rule everywhere."""

import dataclasses

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.elastic.bodies import BodyPlan, classify_bodies
from pkm_pin.elastic.connections import FixedConnection, JointConnection, LoopConnection
from pkm_pin.elastic.derivatives import resolved_joint
from pkm_pin.elastic.joints.rules import is_free_root, joint_state, resolved_joint_spec
from pkm_pin.elastic.layout_records import ElementProps, NodeMass
from pkm_pin.robot.inertia import link_inertias
from pkm_pin.robot.tree import LinkTree
from pkm_pin.spec.elastic import ElasticSpec, JointSpec

SHIPPED = ("ur5", "panda", "kinova", "talos", "schoenflies_3t1r", "five_bar", "delta")


@pytest.fixture(scope="module")
def layouts():
    out = {}
    for name in SHIPPED:
        robot = pp.load_robot(name, geometry=False)
        out[name] = pp.build_layout(robot, pp.resolve_spec(robot))
    return out


def test_each_kind_has_its_fields_only(layouts):
    kinds = {}
    for lay in layouts.values():
        for c in lay.connections:
            kinds.setdefault(type(c), c)
            assert c.kind == {JointConnection: "joint", FixedConnection: "fixed"}.get(
                type(c), "loop"
            )
            assert c.name == "+".join(c.joints) and isinstance(c.joints, tuple)
            assert c.coordinates == slice(c.dof0, c.dof0 + c.ndof)
            np.testing.assert_array_equal(c.theta, np.arange(c.dof0, c.dof0 + c.ndof))
    assert set(kinds) == {JointConnection, FixedConnection, LoopConnection}
    joint, fixed, loop = kinds[JointConnection], kinds[FixedConnection], kinds[LoopConnection]
    assert joint.chain and len(joint.chain_cols) == len(joint.chain)
    assert joint.point_joint == joint.chain[-1]
    assert fixed.ndof == 0 and fixed.state == "locked" and fixed.stiffness is None
    assert loop.H_local.shape[0] == 6 and loop.joint_b > 0
    for c in (fixed, loop):
        assert not hasattr(c, "chain") and not hasattr(c, "chain_cols")
    for c in (joint, fixed):
        assert not hasattr(c, "H_local") and not hasattr(c, "joint_b")
    with pytest.raises(dataclasses.FrozenInstanceError):
        joint.ndof = 0


def test_composite_joints_are_named_by_a_tuple(layouts):
    lay = layouts["delta"]
    model = lay.robot.model
    composite = [c for c in lay.connections if c.kind == "joint" and len(c.chain) > 1]
    assert composite
    for c in composite:
        assert c.joints == tuple(model.names[j] for j in c.chain)
        assert "+" in c.name and c.name.split("+") == list(c.joints)  # the printed name
        slices = c.joint_coordinates
        assert slices[0].start == c.dof0 and slices[-1].stop == c.dof0 + c.ndof
        for name, s, cols in zip(c.joints, slices, c.chain_cols):
            assert s.stop - s.start == sum(cols)
            np.testing.assert_array_equal(c.joint_dofs(name), np.arange(s.start, s.stop))
        assert c.joint_dofs("no such joint") is None


def test_point_masses_and_element_properties_are_records(layouts):
    lay = layouts["ur5"]
    props = lay.el_props
    assert isinstance(props, ElementProps) and len(props.E) == len(lay.elements)
    for key in props.keys():
        assert props[key] is getattr(props, key)
    assert props.ref.shape == (len(lay.elements), 3) and props.rotary.dtype == bool
    with pytest.raises(KeyError):
        props["nu"]
    spec = lay.spec.replace_joint("elbow_joint", JointSpec(mass=2.0, side="parent"))
    masses = pp.build_layout(lay.robot, spec).point_masses
    assert masses and all(isinstance(pm, NodeMass) for pm in masses)
    node, joint, position, mass, inertia = masses[0]
    assert (node, mass) == (masses[0].node, 2.0) and inertia.shape == (3, 3)


@pytest.mark.parametrize("name", SHIPPED)
def test_the_body_plan_of_the_shipped_robots(layouts, name):
    lay = layouts[name]
    robot, spec = lay.robot, lay.spec
    tree = LinkTree(robot.model)
    plan = classify_bodies(tree, spec, robot.loops, link_inertias(robot.model))
    assert isinstance(plan, BodyPlan)
    assert ("ground", *plan.bodies) == tuple(b.name for b in lay.bodies)
    assert [plan.kind(b.name) for b in lay.bodies[1:]] == [b.kind for b in lay.bodies[1:]]
    assert all(plan.kind(l) == "ground" for l in plan.ground_links)
    assert plan.body_links == tuple(b.links for b in lay.bodies)
    assert set(plan.owner) == set(tree.links)
    for i, links in enumerate(plan.body_links):
        assert all(plan.owner[l] == i for l in links if l != "ground")  # a floating base
    assert set(plan.ground_links) == {l for l in tree.links if tree.joint_of(l) == 0}
    assert not plan.intermediates & set(plan.bodies)
    for l in plan.intermediates:  # massless links between two movable joints
        (kid,) = tree.child_links(l)
        assert tree.on_movable_joint(l) and tree.on_movable_joint(kid)
    assert {l for l, _ in plan.loop_points} == {
        l for lj in robot.loops for l in (lj.link_a, lj.link_b)
    }
    assert (name == "delta") == bool(plan.intermediates)
    # pure: the same inputs give the same plan
    again = classify_bodies(tree, spec, robot.loops, link_inertias(robot.model))
    assert again.bodies == plan.bodies and set(again.ends) == set(plan.ends)
    for link, ends in plan.ends.items():
        np.testing.assert_array_equal(np.array(again.ends[link]), np.array(ends))


@pytest.mark.parametrize("name", SHIPPED)
def test_every_connection_follows_the_one_joint_rule(layouts, name):
    lay = layouts[name]
    model, actuated = lay.robot.model, lay.robot.actuated
    for c in lay.connections:
        if c.kind == "fixed":
            continue
        loop = c.kind == "loop"
        if loop:
            nvs = [sum(H.shape[1] for H in (c.H_local, c.H_local_b) if H is not None)]
        else:
            nvs = [model.joints[j].nv for j in c.chain]
        for joint, nv in zip(c.joints, nvs):
            js = resolved_joint_spec(lay.spec, model, joint, actuated=actuated, loop=loop)
            assert js == resolved_joint(lay, joint)
            if len(c.joints) == 1:
                state, k = joint_state(js, joint, nv)
                assert state == c.state
                assert (k is None) == (c.stiffness is None)


def test_the_joint_rule_and_its_context():
    spec = ElasticSpec(actuated_default=JointSpec("elastic", 1e4))
    assert spec.joint("j") == JointSpec("locked")  # no context: a fixed serial arm's joint
    assert spec.joint("j", free_root=True) == JointSpec("passive")
    assert spec.joint("j", actuated=("j",)) == JointSpec("elastic", (1e4,))
    assert spec.joint("k", actuated=("j",)) == JointSpec("passive")
    assert spec.joint("k", loop=True) == JointSpec("passive")
    named = spec.replace_joint("j", "passive")
    assert named.joint("j", free_root=True, actuated=("j",)) == JointSpec("passive")
    assert spec.replace_joint("j", state="elastic", stiffness=2.0).joint("j").stiffness == (2.0,)
    talos = pp.load_robot("talos", geometry=False)
    root = talos.model.names[1]
    assert is_free_root(talos.model, 1) and not is_free_root(talos.model, 2)
    unset = ElasticSpec()
    assert resolved_joint_spec(unset, talos.model, root).state == "passive"
    assert resolved_joint_spec(unset, talos.model, talos.model.names[2]).state == "locked"
    assert resolved_joint_spec(unset, talos.model, root, loop=True).state == "passive"
