"""The joints' own masses and inertias (motor, gearbox, bearing) as point masses (seed §5.3).

Seed §5.3 splits a joint into two parts, one belonging to each body it joins, with mass dyads
``diag(m_L 1, J_L)`` and ``diag(m_R 1, J_R)`` on the nodal arrays of the joint's two nodes
(eq. 43-44), then writes their kinetic energy through the independent nodal arrays (eq. 45-46)
as for any other mass. The rule implemented here:

* ``JointSpec.side`` gives the parent share ``f`` (``"both"``: 1/2, ``"parent"``: 1,
  ``"child"``: 0, or a fraction): ``m_L = f m``, ``J_L = f J`` lumped on the parent-side node
  of the joint (``Connection.node_a``) and ``m_R = (1 - f) m``, ``J_R = (1 - f) J`` on the
  child-side node (``node_b``). A part on the clamped ground node carries no kinetic energy.
* Each part is centred at the joint point, with its principal moments about the joint frame
  axes (the pinocchio frame of the joint, or of side a of a loop joint), and becomes a point
  mass of the :class:`~pkm_pin.elastic.layout.Layout` (``point_masses``): the assembly moves
  it to its node by ``G(d)^T M_P G(d)`` (the seed's ``G^T M G`` of eq. 46) and the loads see
  its weight and inertia forces, exactly as a ``[[masses]]`` entry. Eq. 46's ``X`` maps of
  the eliminated nodes are then applied by the elimination, as for every nodal mass.
* A joint inside a body (a fixed joint to a massless link merged into its parent body) has a
  single node, the body node nearest its frame: both parts are lumped there.

Movable tree joints and loop joints follow the resolved JointSpec
(:func:`~pkm_pin.elastic.joints.rules.resolved_joint_spec`: their table, else the defaults);
fixed joints carry a mass only when named in ``[joints.<name>]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.connections import FixedConnection, LoopConnection
from pkm_pin.elastic.joints.rules import resolved_joint_spec
from pkm_pin.elastic.layout_records import NodeMass

_JOINT_FRAMES = (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT)


def parent_share(js) -> float:
    """Fraction (0 to 1) of a JointSpec's mass and inertia lumped on its parent side."""
    return {"both": 0.5, "parent": 1.0, "child": 0.0}.get(js.side, js.side)


def _joint_frame(model, name):
    """(pinocchio joint, origin, axes) of the frame of URDF joint ``name`` in that joint."""
    for f in model.frames:
        if f.name == name and f.type in _JOINT_FRAMES:
            return f.parentJoint, np.array(f.placement.translation), np.array(f.placement.rotation)
    return None


def joint_point_masses(plan, connections, frames, actuated=()) -> list[NodeMass]:
    """Point masses of the joints' own masses (module docstring for the rule).

    Args:
        plan: the :class:`~pkm_pin.elastic.bodies.BodyPlan` (tree, spec, loops).
        connections: the connections of the layout (tree and loop joints).
        frames: pinocchio frame name -> (node, position in the frame's joint frame, m).
        actuated: the robot's declared actuated joints (names).

    Returns:
        The :class:`~pkm_pin.elastic.layout_records.NodeMass` records, as
        ``Layout.point_masses``.
    """
    tree, spec = plan.tree, plan.spec
    model = tree.model
    loops = {lj.name: lj for lj in plan.loops}
    out, done = [], set()

    def add(js, nodes, j, p, R):
        if js.mass == 0.0:
            return
        f = parent_share(js)
        inertia = R @ np.diag(js.inertia) @ R.T
        for node, share in zip(nodes, (f, 1.0 - f)):
            if share > 0.0:
                out.append(NodeMass(int(node), int(j), p, share * js.mass, share * inertia))

    for c in connections:
        if isinstance(c, LoopConnection):
            lj = loops[c.name]
            Ma = tree.link_in_joint(lj.link_a) * lj.placement_a
            js = resolved_joint_spec(spec, model, c.name, actuated=actuated, loop=True)
            add(js, (c.node_a, c.node_b), c.point_joint, c.point_local, np.array(Ma.rotation))
            done.add(c.name)
            continue
        if isinstance(c, FixedConnection):  # a mass only when named in [joints.<name>]
            parts = [(c.name, spec.joints.get(c.name))]
        else:
            parts = [(n, resolved_joint_spec(spec, model, n, actuated=actuated)) for n in c.joints]
        for name, js in parts:
            placed = _joint_frame(model, name)
            if js is not None and placed is not None:
                add(js, (c.node_a, c.node_b), *placed)
            done.add(name)
    for name, js in spec.joints.items():
        placed = _joint_frame(model, name)
        if name not in done and placed is not None and name in frames:
            node = frames[name][0]
            add(js, (node, node), *placed)
    return out
