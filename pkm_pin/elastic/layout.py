"""Topology of the elastic model, built once per (robot, spec) (docs/architecture.md §1, §4.1).

The :class:`Layout` says which URDF links are bodies (flexible chains of beams, rigid bodies
with one centre-of-mass node, or the clamped ground), where their nodes sit in the frame of the
pinocchio joint that carries them, which elements join which nodes, which joints couple which
nodes, and how every frame of the model is attached to a node. Nothing here depends on ``q``:
:mod:`pkm_pin.elastic.structure` places it in space at a configuration.

Which links are bodies, and of which kind, is decided first (:mod:`pkm_pin.elastic.bodies`);
the builder here makes their nodes and elements, then the connections
(:mod:`pkm_pin.elastic.connect`) and the point masses (:mod:`pkm_pin.elastic.joints.masses`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.bodies import BodyPlan, classify_bodies
from pkm_pin.elastic.connect import loop_connections, tree_connections
from pkm_pin.elastic.connections import Connection
from pkm_pin.elastic.joints.masses import joint_point_masses
from pkm_pin.elastic.layout_records import ElementProps, NodeMass
from pkm_pin.elastic.plans import LayoutPlans
from pkm_pin.errors import UnknownNameError, UrdfError
from pkm_pin.geometry import joint_placements, to_world
from pkm_pin.resources import DOF_BYTES, check_memory
from pkm_pin.robot.inertia import (
    NEGLIGIBLE_MASS,
    inertia_problem,
    link_inertias,
    nearest_physical,
)
from pkm_pin.robot.loading import Robot
from pkm_pin.robot.loops import check_distinct
from pkm_pin.robot.tree import LinkTree
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec


@dataclass(frozen=True)
class Body:
    """One body of the elastic model.

    Attributes:
        name: URDF link name (the ground is ``"ground"``).
        kind: ``"flexible"``, ``"rigid"`` or ``"ground"``.
        joint: pinocchio joint carrying the body (0 for the ground).
        nodes: indices of its nodes (rigid: the one CoM node; ground: one clamped node).
        links: URDF links merged into it (massless frames fixed to it).
        spec: resolved link specification (``None`` for rigid and ground).
    """

    name: str
    kind: str
    joint: int
    nodes: tuple[int, ...]
    links: tuple[str, ...]
    spec: LinkSpec | None = None


@dataclass(frozen=True)
class Layout:
    """Topology and numbering of the elastic model (per robot and spec, independent of q).

    Node ``k`` has raw DOFs ``6k .. 6k+5`` ``[ux uy uz rx ry rz]``; the coordinates of the
    non-locked joints follow, ``conn.dof0 .. conn.dof0 + conn.ndof - 1``.

    Attributes:
        robot: the loaded robot.
        spec: the elastic specification.
        bodies: all bodies, ground first.
        node_joint: (n_nodes,) pinocchio joint whose frame carries each node.
        node_local: (n_nodes, 3) node positions in that joint frame (m).
        node_body: (n_nodes,) index of the owning body.
        clamped: (n_nodes,) True for nodes fixed to the world.
        elements: (n_el, 2) node pairs of the beam elements.
        el_props: the :class:`~pkm_pin.elastic.layout_records.ElementProps` of the elements
            (E, G, rho, A, Iy, Iz, J, Ip, the section reference axis, flags, shear coefficients).
        rigid_nodes: (n_rigid,) CoM nodes of rigid bodies.
        rigid_mass: (n_rigid,) masses (kg).
        rigid_inertia: (n_rigid, 3, 3) rotational inertia about the CoM in the joint frame.
        connections: the joints of the elastic model (tree first, then loop closures).
        frames: pinocchio frame name -> (node, position in the node's joint frame).
        point_masses: the :class:`~pkm_pin.elastic.layout_records.NodeMass` records: the
            spec's point masses, then the joints' own masses (:mod:`pkm_pin.elastic.joints.masses`).
        n_raw: number of raw DOFs (6 per node + joint coordinates).
    """

    robot: Robot
    spec: ElasticSpec
    bodies: tuple[Body, ...]
    node_joint: np.ndarray
    node_local: np.ndarray
    node_body: np.ndarray
    clamped: np.ndarray
    elements: np.ndarray
    el_props: ElementProps
    rigid_nodes: np.ndarray
    rigid_mass: np.ndarray
    rigid_inertia: np.ndarray
    connections: tuple[Connection, ...]
    frames: dict
    point_masses: tuple[NodeMass, ...]
    n_raw: int
    #: per-layout numerical plans, each built once on first use (thread-safe)
    plans: LayoutPlans = field(default_factory=LayoutPlans, compare=False, repr=False)

    @property
    def n_nodes(self) -> int:
        return len(self.node_joint)

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name or name in b.links:
                return b
        raise UnknownNameError("body", name, [b.name for b in self.bodies])


def _ref_axis(direction, link_rot):
    """The link-frame axis least aligned with a beam direction (section orientation)."""
    axes = link_rot.T  # rows: link x, y, z axes in the joint frame
    return axes[int(np.argmin(np.abs(axes @ direction)))]


class _Builder:
    """Nodes, elements and connections of the bodies of a :class:`~.bodies.BodyPlan`."""

    def __init__(self, robot: Robot, plan: BodyPlan, inertias):
        self.robot, self.plan, self.inertias = robot, plan, inertias
        self.tree, self.spec = plan.tree, plan.spec
        self.node_joint, self.node_local, self.node_body = [], [], []
        self.elements, self.el_rows = [], []
        self.rigid = []
        self.planned = 0  # beam nodes planned so far (bounded before they are made)

    def add_node(self, joint, p, body):
        self.node_joint.append(joint)
        self.node_local.append(np.asarray(p, float))
        self.node_body.append(body)
        return len(self.node_joint) - 1

    def physical_inertia(self, link, inertia) -> np.ndarray:
        """The URDF inertia of a rigid body, checked: unphysical is an error, except on a
        negligible link (under :data:`NEGLIGIBLE_MASS` of the robot: dummy base links), whose
        inertia is replaced by the nearest physical one with a warning."""
        problem = inertia_problem(inertia.inertia, inertia.mass) if inertia.mass > 0 else None
        if not problem:
            return inertia.inertia
        what = f"link {link!r}: its URDF inertia is not physical: {problem}"
        total = sum(i.mass for i in self.inertias.values())
        if inertia.mass >= NEGLIGIBLE_MASS * total:
            raise UrdfError(f"{what}; correct the URDF")
        warnings.warn(
            f"{what}; a negligible link ({inertia.mass:.3g} kg of {total:.4g} kg): "
            "its nearest physical inertia is used",
            stacklevel=2,
        )
        return nearest_physical(inertia.inertia)

    def build(self) -> Layout:
        plan = self.plan
        ground = self.add_node(0, np.zeros(3), 0)
        bodies = [Body("ground", "ground", 0, (ground,), plan.body_links[0])]
        for i, link in enumerate(plan.bodies, start=1):
            make = self.flexible_body if link in plan.ends else self.rigid_body
            nodes, spec = make(link, i)
            kind, j = ("rigid" if spec is None else "flexible"), self.tree.joint_of(link)
            bodies.append(Body(link, kind, j, nodes, plan.body_links[i], spec))
        return self.finish(tuple(bodies))

    def rigid_body(self, link, index):
        """(nodes, None) of a rigid body: one node at its centre of mass."""
        tree, j = self.tree, self.tree.joint_of(link)
        inertia = self.inertias[link]
        M = tree.link_in_joint(link)  # link placement in the joint frame
        I_G = self.physical_inertia(link, inertia)
        n = self.add_node(j, M.act(inertia.lever), index)
        Rl = M.rotation
        self.rigid.append((n, inertia.mass, Rl @ I_G @ Rl.T))
        return (n,), None

    def flexible_body(self, link, index):
        """(nodes, LinkSpec) of a flexible body: its beams from its origin to each end."""
        tree, j = self.tree, self.tree.joint_of(link)
        M = tree.link_in_joint(link)  # link placement in the joint frame
        ls, ends = self.spec.link(link), self.plan.ends[link]
        origin = tree.link_origin(link)
        root = self.add_node(j, origin, index)
        nodes = [root]
        values = self.element_values(link, ls, origin, ends)
        self.planned += ls.elements * len(ends)
        n = 6 * self.planned
        check_memory(
            f"{self.planned} beam nodes (link {link!r}: {ls.elements} elements x "
            f"{len(ends)} segment(s))",
            DOF_BYTES * n * n,
            "use fewer elements per link",
        )
        for end in ends:
            d = (end - origin) / np.linalg.norm(end - origin)
            ref = _ref_axis(d, M.rotation)
            prev = root
            for k in range(1, ls.elements + 1):
                n = self.add_node(j, origin + (end - origin) * k / ls.elements, index)
                nodes.append(n)
                self.elements.append((prev, n))
                self.el_rows.append({**values, "ref": ref})
                prev = n
        return tuple(nodes), ls

    def element_values(self, link, ls, origin, ends) -> dict:
        """The :class:`~.layout_records.ElementProps` values the elements of a flexible link
        share (all but ``ref``)."""
        sec, mat = ls.section, ls.material
        total_len = sum(np.linalg.norm(e - origin) for e in ends)
        rho = mat.rho
        timo = ls.beam == "timoshenko"
        ky, kz = sec.shear_coefficients(mat.nu) if timo else (np.nan, np.nan)
        if ls.mass in ("urdf", "urdf-exact"):  # exact: elastic/urdf_inertia.py
            rho = self.inertias[link].mass / (sec.A * total_len)
        return dict(
            E=mat.E,
            G=mat.G,
            rho=rho,
            A=sec.A,
            Iy=sec.Iy,
            Iz=sec.Iz,
            J=sec.J,
            Ip=sec.Ip,
            rotary=ls.rotary_inertia,
            timoshenko=timo,
            ky=ky,
            kz=kz,
        )

    def attach_to(self, bodies, node_joint, nodes_local):
        """``attach(link, p)``: the node of the body owning ``link`` nearest to the point ``p``
        given in the link's joint frame (m). Nearest at the reference posture, in world
        coordinates (a frame may sit on a massless intermediate link carried by another joint
        than its owner's nodes)."""
        model, owner = self.robot.model, self.plan.owner
        data = model.createData()
        pin.forwardKinematics(model, data, np.asarray(self.robot.q0, float))
        R0, t0 = joint_placements(data)
        nodes_world = to_world(R0, t0, node_joint, nodes_local)

        def attach(link, p_local):
            nodes = np.array(bodies[owner[link]].nodes)
            j = self.tree.joint_of(link)
            dist = np.linalg.norm(nodes_world[nodes] - (R0[j] @ p_local + t0[j]), axis=1)
            return int(nodes[int(np.argmin(dist))])

        return attach

    def spec_masses(self, attach) -> list[NodeMass]:
        """The spec's ``[[masses]]`` on their nodes."""
        tree, out = self.tree, []
        for pm in self.spec.masses:
            link = tree.frame_link(pm.frame)
            p = tree.frame_position(pm.frame)
            R = tree.frame_rotation(pm.frame)
            j = tree.joint_of(link)
            out.append(NodeMass(attach(link, p), j, p, pm.mass, R @ np.diag(pm.inertia) @ R.T))
        return out

    def finish(self, bodies) -> Layout:
        nodes_local = np.array(self.node_local).reshape(-1, 3)
        node_joint = np.array(self.node_joint, dtype=int)
        attach = self.attach_to(bodies, node_joint, nodes_local)
        actuated = getattr(self.robot, "actuated", ())
        plan, node_body, n_raw = self.plan, self.node_body, 6 * len(node_joint)
        conns, n_raw = tree_connections(plan, bodies, node_body, attach, n_raw, actuated)
        slaved = {c.slave_node for c in conns}
        loops, n_raw = loop_connections(plan, bodies, node_body, attach, n_raw, slaved, actuated)
        conns = conns + loops
        frames = {}
        for name in {f.name for f in self.robot.model.frames}:
            link = self.tree.frame_link(name)
            p = self.tree.frame_position(name)
            frames[name] = (attach(link, p), p)
        pms = self.spec_masses(attach)
        pms += joint_point_masses(plan, conns, frames, actuated)  # the joints' own (seed §5.3)
        rig = self.rigid
        return Layout(
            robot=self.robot,
            spec=self.spec,
            bodies=bodies,
            node_joint=node_joint,
            node_local=nodes_local,
            node_body=np.array(node_body, dtype=int),
            clamped=np.array([node_body[k] == 0 for k in range(len(node_joint))]),
            elements=np.array(self.elements, dtype=int).reshape(-1, 2),
            el_props=ElementProps.stack(self.el_rows),
            rigid_nodes=np.array([r[0] for r in rig], dtype=int),
            rigid_mass=np.array([r[1] for r in rig], float),
            rigid_inertia=np.array([r[2] for r in rig], float).reshape(-1, 3, 3),
            connections=tuple(conns),
            frames=frames,
            point_masses=tuple(pms),
            n_raw=n_raw,
        )


def build_layout(robot: Robot, spec: ElasticSpec, loops=None) -> Layout:
    """Build the topology of the elastic model of ``robot`` described by ``spec``.

    Args:
        robot: a loaded :class:`~pkm_pin.robot.Robot`.
        spec: the elastic specification (names are checked against the robot).
        loops: loop-closure joints (:class:`~pkm_pin.robot.loops.LoopJoint`) closing the tree;
            default the robot's own (declared in its URDF, see ``urdf/README.md``).

    Returns:
        The :class:`Layout`, reusable at every configuration.
    """
    tree = LinkTree(robot.model)
    loops = tuple(getattr(robot, "loops", ()) if loops is None else loops)
    for lj in loops:
        for l in (lj.link_a, lj.link_b):
            tree.joint_of(l)  # unknown link names raise, listing the links
    check_distinct(loops)
    spec.check_names(
        links=tree.links,
        joints=tree.joint_names + [lj.name for lj in loops],
        frames=[f.name for f in robot.model.frames],
    )
    inertias = link_inertias(robot.model)
    plan = classify_bodies(tree, spec, loops, inertias)
    return _Builder(robot, plan, inertias).build()
