"""Building the connections of a layout (seed §3.1): one per body to its parent body, one
per loop-closure joint (the records: :mod:`pkm_pin.elastic.connections`).

The *slave* of each connection is the side eliminated by the constraint (one policy for tree
and loop joints, :func:`choose_slave`): the flexible side when a beam meets a rigid body or
the ground (so rigid bodies keep their centre-of-mass node, as in the seed's cases a and c),
side b (the child side in the tree) otherwise. ``condense_node`` is what the seed's cases a),
b), c) minimise away with the joint coordinates: for beam-beam joints the remaining joint node.
"""

from __future__ import annotations

import numpy as np

from pkm_pin.elastic.connections import (
    ELASTIC,
    LOCKED,
    PASSIVE,
    FixedConnection,
    JointConnection,
    LoopConnection,
)
from pkm_pin.elastic.joints.rules import joint_state, resolved_joint_spec
from pkm_pin.geometry import rotate_twists

__all__ = ["choose_slave", "loop_connections", "tree_connections"]


def choose_slave(kind_a: str, kind_b: str, slaved: set, node_a: int, state: str):
    """Slave side and cammarata-condensed node of a connection, tree or loop (module doc).

    The flexible side is the slave where a beam meets a rigid body or the ground (so rigid
    bodies keep their centre-of-mass node, as in the seed's cases a and c), unless its node is
    already some joint's slave; otherwise side b. A non-locked beam-beam joint condenses its
    side-a node (the seed's case b).

    Args:
        kind_a, kind_b: body kinds (``flexible``, ``rigid``, ``ground``) of the two sides.
        slaved: nodes already eliminated by earlier connections.
        node_a: the side-a node.
        state: joint state.

    Returns:
        (``"a"`` or ``"b"``, condensed node or -1).
    """
    if kind_a == "flexible" and kind_b != "flexible" and node_a not in slaved:
        return "a", -1
    cond = node_a if (kind_a == "flexible" and kind_b == "flexible" and state != LOCKED) else -1
    return "b", cond


def _chain_state(model, spec, ks, actuated):
    """(state, ndof, stiffness or None, kept columns per joint) of a chain of joints."""
    cols, kvals = [], []
    for j in ks:
        nv_j, name = model.joints[j].nv, model.names[j]
        js = resolved_joint_spec(spec, model, name, actuated=actuated)
        st_j, k_j = joint_state(js, name, nv_j)
        cols.append(tuple([st_j != LOCKED] * nv_j))
        if st_j != LOCKED:
            kvals.extend(k_j if k_j is not None else [0.0] * nv_j)
    nv = int(sum(sum(c) for c in cols))
    state = LOCKED if nv == 0 else (ELASTIC if any(v > 0 for v in kvals) else PASSIVE)
    return state, nv, (np.array(kvals) if state == ELASTIC else None), tuple(cols)


def tree_connections(plan, bodies, node_body, attach, dof0: int, actuated=()):
    """Connections of the URDF tree (one per body, to its parent body).

    Args:
        plan: the :class:`~pkm_pin.elastic.bodies.BodyPlan` (tree, spec, intermediate links).
        bodies: the layout's bodies (ground first), made from the plan.
        node_body: body index of each node.
        attach: ``attach(link, p)`` -> node of the body owning ``link`` nearest to ``p``
            (``p`` in the link's joint frame).
        dof0: first raw DOF index for joint coordinates (6 x number of nodes).
        actuated: the robot's declared actuated joints (names).

    Returns:
        (connections, n_raw).
    """
    tree, model = plan.tree, plan.tree.model
    conns, slaved = [], set()
    for body in bodies:
        if body.kind == "ground":
            continue
        link = body.name
        parent = tree.parent_link(link)
        if tree.on_movable_joint(link):
            chain, parent = plan.joint_chain(link)
            state, nv, stiff, cols = _chain_state(model, plan.spec, chain, actuated)
            k = chain[-1]
            p_parent = np.array(model.jointPlacements[chain[0]].translation)
            make = JointConnection
            fields = dict(
                joints=tuple(model.names[j] for j in chain),
                point_joint=k,
                point_local=np.zeros(3),
                chain=chain,
                chain_cols=cols,
            )
        else:
            af = tree.attach_frame(link)
            p_parent = np.array(af.placement.translation)
            state, nv, stiff = LOCKED, 0, None
            make = FixedConnection
            fields = dict(joints=(af.name,), point_joint=af.parentJoint, point_local=p_parent)
        node_a = attach(parent, p_parent) if parent is not None else bodies[0].nodes[0]
        node_b = body.nodes[0]
        ndof = 0 if state == LOCKED else nv
        slave, cond = choose_slave(bodies[node_body[node_a]].kind, body.kind, slaved, node_a, state)
        c = make(
            **fields,
            node_a=node_a,
            node_b=node_b,
            state=state,
            ndof=ndof,
            dof0=dof0,
            stiffness=stiff,
            slave=slave,
            condense_node=cond,
        )
        slaved.add(c.slave_node)
        conns.append(c)
        dof0 += ndof
    return conns, dof0


def loop_connections(plan, bodies, node_body, attach, dof0: int, slaved: set, actuated=()):
    """Connections of the loop-closure joints (passive unless the spec names them).

    The slave follows :func:`choose_slave`, as in the tree; the loop rows are eliminated
    after the tree's (:mod:`pkm_pin.elastic.elimination`). Arguments as
    :func:`tree_connections`'s, and ``slaved``: the nodes the tree's connections eliminate.
    """
    tree, spec = plan.tree, plan.spec
    kinds = [b.kind for b in bodies]
    out = []
    for lj in plan.loops:
        Ma = tree.link_in_joint(lj.link_a) * lj.placement_a
        Mb = tree.link_in_joint(lj.link_b) * lj.placement_b
        node_a = attach(lj.link_a, np.array(Ma.translation))
        node_b = attach(lj.link_b, np.array(Mb.translation))
        S = lj.motion_subspace()
        # columns in the joint frame of side a; a universal's second axis moves with side b
        nb = lj.side_b_columns
        H = rotate_twists(np.asarray(Ma.rotation), S[:, : S.shape[1] - nb])
        Hb = rotate_twists(np.asarray(Mb.rotation), S[:, S.shape[1] - nb :]) if nb else None
        js = resolved_joint_spec(spec, tree.model, lj.name, actuated=actuated, loop=True)
        state, stiff = joint_state(js, lj.name, S.shape[1])
        ndof = 0 if state == LOCKED else S.shape[1]
        slave, cond = choose_slave(
            kinds[node_body[node_a]],
            kinds[node_body[node_b]],
            slaved,
            node_a,
            state,
        )
        c = LoopConnection(
            joints=(lj.name,),
            point_joint=tree.joint_of(lj.link_a),
            point_local=np.array(Ma.translation),
            H_local=H,
            node_a=node_a,
            node_b=node_b,
            state=state,
            ndof=ndof,
            dof0=dof0,
            stiffness=stiff,
            slave=slave,
            condense_node=cond,
            H_local_b=Hb,
            joint_b=tree.joint_of(lj.link_b),
        )
        slaved.add(c.slave_node)
        out.append(c)
        dof0 += ndof
    return out, dof0
