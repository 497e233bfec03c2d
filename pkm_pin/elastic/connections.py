"""Joints of the elastic model: which nodes a joint couples, its state and coordinates (seed §3.1).

A :class:`Connection` couples a point ``P`` of body A (the parent side) to the same point of
body B: ``u_B(P) = u_A(P) + H theta`` with ``u_X(P) = G(P - x_X) u_X`` (seed eq. 1, 7, 9).
Locked joints (and fixed URDF joints) have no coordinates, ``theta`` is empty.

The *slave* of each connection is the side eliminated by the constraint (one policy for tree
and loop joints, :func:`choose_slave`): the flexible side when a beam meets a rigid body or
the ground (so rigid bodies keep their centre-of-mass node, as in the seed's cases a and c),
side b (the child side in the tree) otherwise. ``condense`` lists what the seed's cases a), b),
c) minimise away: the joint coordinates, and for beam-beam joints the remaining joint node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.errors import SpecError
from pkm_pin.geometry import rotate_twists
from pkm_pin.spec.elastic import JointSpec

#: joint states of the elastic model
LOCKED, PASSIVE, ELASTIC = "locked", "passive", "elastic"


@dataclass(frozen=True)
class Connection:
    """One joint of the elastic model.

    Attributes:
        name: URDF joint name (or loop-joint name).
        kind: ``"joint"`` (pinocchio joint), ``"fixed"`` (fixed URDF joint) or ``"loop"``.
        joint_id: pinocchio joint whose motion subspace gives H (kind ``"joint"``), else 0.
        point_joint: pinocchio joint whose frame carries the joint point.
        point_local: joint point in that frame (m).
        H_local: (6, ndof) joint matrix in that frame (loop joints), or None.
        node_a, node_b: parent-side and child-side nodes.
        state: ``locked``, ``passive`` or ``elastic``.
        ndof: number of joint coordinates kept (0 when locked).
        dof0: index of the first joint coordinate in the raw DOF vector.
        stiffness: (ndof,) joint stiffness (N m/rad or N/m) for elastic joints, else None.
        slave: ``"a"`` or ``"b"``, the node the constraint eliminates.
        condense_node: node condensed by ``condensation="cammarata"`` (-1 if none).
        H_local_b: (6, m_b) columns of H that move with side b (the second axis of a universal
            loop joint), in the frame of pinocchio joint ``joint_b``; None otherwise.
        joint_b: pinocchio joint carrying side b's joint frame.
        chain: pinocchio joints whose motion subspaces make H (kind ``"joint"``), from the
            parent side down: one joint, or several through massless intermediate links.
        chain_cols: per chain joint, the kept (non-locked) columns of its motion subspace.
    """

    name: str
    kind: str
    joint_id: int
    point_joint: int
    point_local: np.ndarray
    H_local: np.ndarray | None
    node_a: int
    node_b: int
    state: str
    ndof: int
    dof0: int
    stiffness: np.ndarray | None
    slave: str
    condense_node: int = -1
    H_local_b: np.ndarray | None = None
    joint_b: int = 0
    chain: tuple = ()
    chain_cols: tuple = ()

    @property
    def theta(self) -> np.ndarray:
        """Raw DOF indices of the joint coordinates."""
        return np.arange(self.dof0, self.dof0 + self.ndof)

    @property
    def slave_node(self) -> int:
        return self.node_b if self.slave == "b" else self.node_a

    @property
    def master_node(self) -> int:
        return self.node_a if self.slave == "b" else self.node_b


def joint_spec(spec, name: str, *, free_root: bool = False, actuated=(), loop: bool = False):
    """The JointSpec a joint gets (one documented rule, tree and loop joints alike).

    1. a joint named in ``[joints.<name>]`` follows its table;
    2. a free-flyer root is passive (a free body);
    3. a declared actuated joint of a PKM follows ``[joints] actuated`` (default locked, seed
       §2, §7.1: the actuators are locked for the analysis at a frozen pose);
    4. every other joint follows ``[joints] default`` when the spec gives one;
    5. otherwise loop joints and the non-actuated joints of a PKM are passive (the mechanism's
       passive joints), every other joint locked.
    """
    if name in spec.joints:
        return spec.joints[name]
    if free_root:
        return JointSpec(PASSIVE)
    if name in actuated:
        return spec.actuated_default
    if spec.joint_default is not None:
        return spec.joint_default
    return JointSpec(PASSIVE if (loop or actuated) else LOCKED)


def joint_state(spec, name: str, nv: int, free_root: bool, actuated=(), loop: bool = False):
    """Resolved (state, stiffness array) of a joint from the spec (:func:`joint_spec`)."""
    js = joint_spec(spec, name, free_root=free_root, actuated=actuated, loop=loop)
    if js.state != ELASTIC:
        return js.state, None
    k = np.atleast_1d(np.asarray(js.stiffness, float))
    if k.size == 1:
        k = np.repeat(k, nv)
    if k.size != nv:
        raise SpecError(f"joint {name!r} has {nv} degrees of freedom but {k.size} stiffness values")
    return ELASTIC, k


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


def _chain(builder, link: str, parent: str | None):
    """Pinocchio joints from the parent body down to ``link`` (through massless intermediate
    links), the first joint's placement and the link's parent body link."""
    tree = builder.tree
    ks = [tree.joint_of(link)]
    while parent is not None and builder.is_intermediate(parent):
        ks.append(tree.joint_of(parent))
        parent = tree.parent_link(parent)
    ks.reverse()  # from the parent side down
    return tuple(ks), parent


def _chain_state(builder, ks):
    """(state, ndof, stiffness or None, kept columns per joint) of a chain of joints."""
    model, spec = builder.robot.model, builder.spec
    actuated = getattr(builder.robot, "actuated", ())
    cols, kvals = [], []
    for j in ks:
        nv_j = model.joints[j].nv
        free_root = model.joints[j].shortname() == "JointModelFreeFlyer"
        st_j, k_j = joint_state(spec, model.names[j], nv_j, free_root, actuated)
        cols.append(tuple([st_j != LOCKED] * nv_j))
        if st_j != LOCKED:
            kvals.extend(k_j if k_j is not None else [0.0] * nv_j)
    nv = int(sum(sum(c) for c in cols))
    state = LOCKED if nv == 0 else (ELASTIC if any(v > 0 for v in kvals) else PASSIVE)
    return state, nv, (np.array(kvals) if state == ELASTIC else None), tuple(cols)


def tree_connections(builder, owner: dict, attach, dof0: int):
    """Connections of the URDF tree (one per body, to its parent body).

    Args:
        builder: the layout builder (tree, spec, bodies, node ownership).
        owner: link name -> body index.
        attach: ``attach(link, p)`` -> node of the body owning ``link`` nearest to ``p``
            (``p`` in the link's joint frame).
        dof0: first raw DOF index for joint coordinates (6 x number of nodes).

    Returns:
        (connections, n_raw).
    """
    tree, model = builder.tree, builder.robot.model
    bodies = builder.bodies
    conns, slaved = [], set()
    for body in bodies:
        if body.kind == "ground":
            continue
        link = body.name
        parent = tree.parent_link(link)
        if tree.on_movable_joint(link):
            chain, parent = _chain(builder, link, parent)
            state, nv, stiff, cols = _chain_state(builder, chain)
            k = chain[-1]
            fields = dict(
                name="+".join(model.names[j] for j in chain),
                kind="joint",
                joint_id=k,
                point_joint=k,
                point_local=np.zeros(3),
                chain=chain,
                chain_cols=cols,
            )
            p_parent = np.array(model.jointPlacements[chain[0]].translation)
        else:
            af = tree.attach_frame(link)
            p_parent = np.array(af.placement.translation)
            state, nv, stiff = LOCKED, 0, None
            fields = dict(
                name=af.name,
                kind="fixed",
                joint_id=0,
                point_joint=af.parentJoint,
                point_local=p_parent,
            )
        node_a = attach(parent, p_parent) if parent is not None else bodies[0].nodes[0]
        node_b = body.nodes[0]
        ndof = 0 if state == LOCKED else nv
        slave, cond = choose_slave(
            bodies[builder.node_body[node_a]].kind, body.kind, slaved, node_a, state
        )
        c = Connection(
            **fields,
            H_local=None,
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


def loop_connections(builder, owner: dict, attach, dof0: int, slaved: set):
    """Connections of the loop-closure joints (passive unless the spec names them).

    The slave follows :func:`choose_slave`, as in the tree; the loop rows are eliminated
    after the tree's (:mod:`pkm_pin.elastic.elimination`).
    """
    tree, spec = builder.tree, builder.spec
    kinds = [b.kind for b in builder.bodies]
    out = []
    for lj in builder.loops:
        Ma = tree.link_in_joint(lj.link_a) * lj.placement_a
        Mb = tree.link_in_joint(lj.link_b) * lj.placement_b
        node_a = attach(lj.link_a, np.array(Ma.translation))
        node_b = attach(lj.link_b, np.array(Mb.translation))
        S = lj.motion_subspace()
        # columns in the joint frame of side a; a universal's second axis moves with side b
        nb = lj.side_b_columns
        H = rotate_twists(np.asarray(Ma.rotation), S[:, : S.shape[1] - nb])
        Hb = rotate_twists(np.asarray(Mb.rotation), S[:, S.shape[1] - nb :]) if nb else None
        state, stiff = joint_state(
            spec, lj.name, S.shape[1], False, getattr(builder.robot, "actuated", ()), loop=True
        )
        ndof = 0 if state == LOCKED else S.shape[1]
        slave, cond = choose_slave(
            kinds[builder.node_body[node_a]],
            kinds[builder.node_body[node_b]],
            slaved,
            node_a,
            state,
        )
        c = Connection(
            name=lj.name,
            kind="loop",
            joint_id=0,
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
