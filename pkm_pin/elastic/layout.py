"""Topology of the elastic model, built once per (robot, spec) (docs/architecture.md §1, §4.1).

The :class:`Layout` says which URDF links are bodies (flexible chains of beams, rigid bodies
with one centre-of-mass node, or the clamped ground), where their nodes sit in the frame of the
pinocchio joint that carries them, which elements join which nodes, which joints couple which
nodes, and how every frame of the model is attached to a node. Nothing here depends on ``q``:
:mod:`pkm_pin.elastic.structure` places it in space at a configuration.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.connect import loop_connections, tree_connections
from pkm_pin.elastic.connections import Connection
from pkm_pin.elastic.joint_masses import joint_point_masses
from pkm_pin.elastic.layout_records import ElementProps, NodeMass
from pkm_pin.elastic.paths import branch_ends, loop_points
from pkm_pin.elastic.plans import LayoutPlans
from pkm_pin.errors import SpecError, UnknownNameError, UrdfError
from pkm_pin.geometry import joint_placements, to_world
from pkm_pin.resources import DOF_BYTES, check_memory
from pkm_pin.robot.inertia import inertia_problem, is_massless, link_inertias, nearest_physical
from pkm_pin.robot.loading import Robot
from pkm_pin.robot.loops import check_distinct
from pkm_pin.robot.tree import LinkTree
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec

#: a link lighter than this fraction of the robot's mass is negligible: an unphysical URDF
#: inertia there is corrected with a warning instead of refused
NEGLIGIBLE_MASS = 1e-4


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
            spec's point masses, then the joints' own masses (:mod:`pkm_pin.elastic.joint_masses`).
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
    def __init__(self, robot: Robot, spec: ElasticSpec, loops=()):
        self.robot, self.spec, self.loops = robot, spec, tuple(loops)
        self.tree = LinkTree(robot.model)
        self.inertias = link_inertias(robot.model)
        self.node_joint, self.node_local, self.node_body = [], [], []
        self.elements, self.el_rows = [], []
        self.rigid = []
        self.bodies = []
        self.warned: set = set()  # links already reported with a short segment
        self.planned = 0  # beam nodes planned so far (bounded before they are made)

    def add_node(self, joint, p, body):
        self.node_joint.append(joint)
        self.node_local.append(np.asarray(p, float))
        self.node_body.append(body)
        return len(self.node_joint) - 1

    def is_flexible(self, link) -> bool:
        tree, over = self.tree, self.spec.overrides(link)
        if tree.joint_of(link) == 0:
            if over.get("flexible"):
                raise SpecError(
                    f"link {link!r} is fixed to the world: it is the clamped ground, not a "
                    "flexible link"
                )
            return False
        if "flexible" in over:
            return bool(over["flexible"])
        if not self.spec.defaults.flexible or not tree.on_movable_joint(link):
            return False
        return self.branch_ends(link, explicit=False) != []

    def branch_ends(self, link, explicit):
        """End points of a flexible link's beams (:func:`pkm_pin.elastic.paths.branch_ends`)."""
        return branch_ends(self, link, explicit)

    def loop_points(self):
        """(link, joint point) of both sides of every loop joint (:mod:`pkm_pin.elastic.paths`)."""
        return loop_points(self)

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

    def is_intermediate(self, link) -> bool:
        """A massless rigid link between two movable joints (a universal cross or the inner
        links of a spherical joint written as revolutes): not a body; the joints on both of its
        sides merge into one composite connection (as pinocchio's composite joints)."""
        tree = self.tree
        if tree.joint_of(link) == 0 or not tree.on_movable_joint(link):
            return False
        if "flexible" in self.spec.overrides(link) or not is_massless(self.inertias[link]):
            return False
        if any(l == link for l, _ in self.loop_points()):
            return False
        kids = tree.child_links(link)
        return len(kids) == 1 and tree.on_movable_joint(kids[0])

    def is_body(self, link) -> bool:
        if any(l == link for l, _ in self.loop_points()) and self.tree.joint_of(link) != 0:
            return True
        if self.tree.joint_of(link) == 0:
            return False
        if "flexible" in self.spec.overrides(link) and self.spec.overrides(link)["flexible"]:
            return True
        if self.is_intermediate(link):
            return False
        if self.tree.on_movable_joint(link):
            return True
        return not is_massless(self.inertias[link])

    def build(self) -> Layout:
        tree = self.tree
        ground = self.add_node(0, np.zeros(3), 0)
        ground_links = [l for l in tree.links if tree.joint_of(l) == 0]
        for l in ground_links:
            if self.spec.overrides(l).get("flexible"):
                raise SpecError(
                    f"link {l!r} is fixed to the world: it is the clamped ground, not a "
                    "flexible link"
                )
        owner = {l: 0 for l in ground_links}
        self.bodies.append(Body("ground", "ground", 0, (ground,), tuple(ground_links)))
        for link in tree.links:
            if link in owner:
                continue
            if not self.is_body(link):
                owner[link] = owner[tree.parent_link(link)]
                continue
            owner[link] = len(self.bodies)
            self.bodies.append(self.make_body(link, len(self.bodies)))
        # merged massless links join their owner's link list
        merged = {}
        for l, b in owner.items():
            merged.setdefault(b, []).append(l)
        self.bodies = [
            Body(b.name, b.kind, b.joint, b.nodes, tuple(merged.get(i, [b.name])), b.spec)
            for i, b in enumerate(self.bodies)
        ]
        return self.finish(owner)

    def make_body(self, link, index) -> Body:
        tree, j = self.tree, self.tree.joint_of(link)
        inertia = self.inertias[link]
        M = tree.link_in_joint(link)  # link placement in the joint frame
        if not self.is_flexible(link):
            I_G = self.physical_inertia(link, inertia)
            c = M.act(inertia.lever)
            n = self.add_node(j, c, index)
            Rl = M.rotation
            self.rigid.append((n, inertia.mass, Rl @ I_G @ Rl.T))
            return Body(link, "rigid", j, (n,), (link,))
        ls = self.spec.link(link)
        explicit = "flexible" in self.spec.overrides(link)
        ends = self.branch_ends(link, explicit=explicit)
        origin = tree.link_origin(link)
        root = self.add_node(j, origin, index)
        nodes = [root]
        sec, mat = ls.section, ls.material
        total_len = sum(np.linalg.norm(e - origin) for e in ends)
        rho = mat.rho
        timo = ls.beam == "timoshenko"
        ky, kz = sec.shear_coefficients(mat.nu) if timo else (np.nan, np.nan)
        if ls.mass in ("urdf", "urdf-exact"):  # exact: elastic/urdf_inertia.py
            rho = inertia.mass / (sec.A * total_len)
        values = dict(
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
        return Body(link, "flexible", j, tuple(nodes), (link,), ls)

    def finish(self, owner) -> Layout:
        nodes_local = np.array(self.node_local).reshape(-1, 3)
        node_joint = np.array(self.node_joint, dtype=int)
        bodies = tuple(self.bodies)
        # nearest nodes are chosen at the reference posture, in world coordinates (a frame may
        # sit on a massless intermediate link carried by another joint than its owner's nodes)
        model = self.robot.model
        data = model.createData()
        pin.forwardKinematics(model, data, np.asarray(self.robot.q0, float))
        R0, t0 = joint_placements(data)
        nodes_world = to_world(R0, t0, node_joint, nodes_local)

        def attach(link, p_local):
            """Node of the owner body nearest to a point given in the link's joint frame."""
            b = bodies[owner[link]]
            nodes = np.array(b.nodes)
            j = self.tree.joint_of(link)
            dist = np.linalg.norm(nodes_world[nodes] - (R0[j] @ p_local + t0[j]), axis=1)
            return int(nodes[int(np.argmin(dist))])

        conns, n_raw = tree_connections(self, attach, 6 * len(node_joint))
        loops, n_raw = loop_connections(self, attach, n_raw, {c.slave_node for c in conns})
        conns = conns + loops
        frames = {}
        for name in {f.name for f in self.robot.model.frames}:
            link = self.tree.frame_link(name)
            p = self.tree.frame_position(name)
            frames[name] = (attach(link, p), p)
        pms = []
        for pm in self.spec.masses:
            link = self.tree.frame_link(pm.frame)
            p = self.tree.frame_position(pm.frame)
            R = self.tree.frame_rotation(pm.frame)
            j = self.tree.joint_of(link)
            pms.append(NodeMass(attach(link, p), j, p, pm.mass, R @ np.diag(pm.inertia) @ R.T))
        pms += joint_point_masses(self, conns, frames)  # the joints' own masses (seed §5.3)
        rig = self.rigid
        return Layout(
            robot=self.robot,
            spec=self.spec,
            bodies=bodies,
            node_joint=node_joint,
            node_local=nodes_local,
            node_body=np.array(self.node_body, dtype=int),
            clamped=np.array([self.node_body[k] == 0 for k in range(len(node_joint))]),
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
    return _Builder(robot, spec, loops).build()
