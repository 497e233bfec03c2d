"""Joints of the elastic model: which nodes a joint couples, its state and coordinates (seed §3.1).

A :class:`Connection` couples a point ``P`` of body A (the parent side) to the same point of
body B: ``u_B(P) = u_A(P) + H theta`` with ``u_X(P) = G(P - x_X) u_X`` (seed eq. 1, 7, 9).
Locked joints (and fixed URDF joints) have no coordinates, ``theta`` is empty.

The *slave* of each tree connection is the side eliminated by the constraint: the flexible
side when a rigid body meets a beam (so rigid bodies keep their centre-of-mass node, as in the
seed's cases a and c), the child side otherwise. ``condense`` lists what the seed's cases a), b),
c) minimise away: the joint coordinates, and for beam-beam joints the remaining joint node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from .errors import SpecError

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


def joint_state(spec, name: str, nv: int, free_root: bool, actuated=()):
    """Resolved (state, stiffness array) of a joint from the spec.

    Joints the spec does not name: a free-flyer root is passive (a free body); on a robot that
    declares its actuated joints (a PKM), actuated joints are locked and every other joint is
    passive (seed §2, §7.1); otherwise the spec's default state applies.
    """
    if name not in spec.joints:
        if free_root:
            return PASSIVE, None
        if actuated:
            return (LOCKED if name in actuated else PASSIVE), None
    js = spec.joint(name)
    if js.state != ELASTIC:
        return js.state, None
    k = np.atleast_1d(np.asarray(js.stiffness, float))
    if k.size == 1:
        k = np.repeat(k, nv)
    if k.size != nv:
        raise SpecError(f"joint {name!r} has {nv} degrees of freedom but {k.size} stiffness values")
    return ELASTIC, k


def choose_slave(kind_a: str, kind_b: str, slaved: set, node_a: int, node_b: int, state: str):
    """Slave side and cammarata-condensed node of a tree connection (see module doc)."""
    if kind_a == "flexible" and kind_b == "rigid" and node_a not in slaved:
        return "a", -1
    cond = node_a if (kind_a == "flexible" and kind_b == "flexible" and state != LOCKED) else -1
    return "b", cond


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
    tree, model, spec = builder.tree, builder.robot.model, builder.spec
    bodies = builder.bodies
    node_body = builder.node_body
    conns, slaved = [], set()
    for bi, body in enumerate(bodies):
        if body.kind == "ground":
            continue
        link = body.name
        parent = tree.parent_link(link)
        af = tree.attach_frame(link)
        chain, chain_cols, stiff = (), (), None
        if tree.on_movable_joint(link):
            k = tree.joint_of(link)
            ks = [k]
            while parent is not None and builder.is_intermediate(parent):
                ks.append(tree.joint_of(parent))
                parent = tree.parent_link(parent)
            ks.reverse()  # from the parent side down
            name, kind, jid = "+".join(model.names[j] for j in ks), "joint", k
            p_parent = np.array(model.jointPlacements[ks[0]].translation)
            point_joint, point_local = k, np.zeros(3)
            cols, kvals = [], []
            for j in ks:
                nv_j = model.joints[j].nv
                free_root = model.joints[j].shortname() == "JointModelFreeFlyer"
                st_j, k_j = joint_state(spec, model.names[j], nv_j, free_root, getattr(builder.robot, "actuated", ()))
                cols.append(tuple([st_j != LOCKED] * nv_j))
                if st_j != LOCKED:
                    kvals.extend(k_j if k_j is not None else [0.0] * nv_j)
            chain, chain_cols = tuple(ks), tuple(cols)
            nv = int(sum(sum(c) for c in cols))
            state = LOCKED if nv == 0 else (ELASTIC if any(v > 0 for v in kvals) else PASSIVE)
            stiff = np.array(kvals) if state == ELASTIC else None
        else:
            name, kind, jid = af.name, "fixed", 0
            p_parent = np.array(af.placement.translation)
            point_joint, point_local = af.parentJoint, p_parent
            state, nv = LOCKED, 0
        node_a = attach(parent, p_parent) if parent is not None else bodies[0].nodes[0]
        node_b = body.nodes[0]
        ndof = 0 if state == LOCKED else nv
        slave, cond = choose_slave(bodies[node_body[node_a]].kind, body.kind, slaved, node_a, node_b, state)
        c = Connection(name, kind, jid, point_joint, point_local, None, node_a, node_b, state, ndof, dof0,
                       stiff, slave, cond, chain=chain, chain_cols=chain_cols)
        slaved.add(c.slave_node)
        conns.append(c)
        dof0 += ndof
    return conns, dof0


def G_matrix(d):
    """Rigid offset map ``G(d) = [[I, -[d]x], [0, I]]`` (seed eq. 7), batched over (n, 3) d."""
    d = np.atleast_2d(d)
    n = d.shape[0]
    G = np.zeros((n, 6, 6))
    idx = np.arange(6)
    G[:, idx, idx] = 1.0
    G[:, 0, 4], G[:, 0, 5] = d[:, 2], -d[:, 1]
    G[:, 1, 3], G[:, 1, 5] = -d[:, 2], d[:, 0]
    G[:, 2, 3], G[:, 2, 4] = d[:, 1], -d[:, 0]
    return G


def loop_connections(builder, owner: dict, attach, dof0: int, slaved: set):
    """Connections of the loop-closure joints (passive unless the spec names them).

    The slave is the flexible side's joint node (as in the tree), else side b; the loop rows
    are eliminated after the tree (:mod:`pkm_pin.elimination`).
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
        Ra, Rb = np.asarray(Ma.rotation), np.asarray(Mb.rotation)
        # columns in the joint frame of side a; a universal's second axis moves with side b
        nb = 1 if lj.type == "universal" else 0
        Sa, Sb = S[:, :S.shape[1] - nb], S[:, S.shape[1] - nb:]
        H = np.vstack([Ra @ Sa[:3], Ra @ Sa[3:]])
        Hb = np.vstack([Rb @ Sb[:3], Rb @ Sb[3:]]) if nb else None
        state, stiff = joint_state(spec, lj.name, S.shape[1], False) if lj.name in spec.joints else (PASSIVE, None)
        ndof = 0 if state == LOCKED else S.shape[1]
        ka, kb = kinds[builder.node_body[node_a]], kinds[builder.node_body[node_b]]
        slave = "a" if (ka == "flexible" and kb != "flexible" and node_a not in slaved) else "b"
        cond = -1
        if ka == kb == "flexible" and state != LOCKED:
            cond = node_a if slave == "b" else node_b
        c = Connection(lj.name, "loop", 0, tree.joint_of(lj.link_a), np.array(Ma.translation), H,
                       node_a, node_b, state, ndof, dof0, stiff, slave, cond, Hb, tree.joint_of(lj.link_b))
        slaved.add(c.slave_node)
        out.append(c)
        dof0 += ndof
    return out, dof0


def G_one(d) -> np.ndarray:
    """``G(d)`` of a single offset (3,), without batching overhead (hot path)."""
    x, y, z = d
    return np.array([[1.0, 0, 0, 0, z, -y], [0, 1.0, 0, -z, 0, x], [0, 0, 1.0, y, -x, 0],
                     [0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 1.0, 0], [0, 0, 0, 0, 0, 1.0]])
