"""Geometry of the elastic model at a configuration q (docs/architecture.md §1: per pose).

Pinocchio's forward kinematics places every joint frame; nodes, element axes, joint points
and joint matrices ``H`` (seed eq. 1-3: ``H = [R S_v; R S_w]``, S the motion subspace) follow
from the constant local data of the :class:`~pkm_pin.elastic.layout.Layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.beam import element_frames
from pkm_pin.elastic.joints.twists import joint_twists, twist_plan
from pkm_pin.elastic.layout import Layout
from pkm_pin.elastic.paths import MIN_LENGTH
from pkm_pin.errors import GeometryError
from pkm_pin.geometry import joint_placements, to_world
from pkm_pin.options import check_configuration


@dataclass(frozen=True)
class Structure:
    """The elastic model placed at a configuration.

    Attributes:
        layout: the topology.
        q: configuration (pinocchio ``nq`` vector).
        joint_R, joint_t: (njoints, 3, 3) and (njoints, 3) world placements of the joints.
        nodes: (n_nodes, 3) node positions in the world (m).
        el_R: (n_el, 3, 3) element local axes as columns; el_L: (n_el,) lengths (m).
        conn_P: (n_conn, 3) joint points (m); conn_H: list of (6, ndof) joint matrices.
    """

    layout: Layout
    q: np.ndarray
    joint_R: np.ndarray
    joint_t: np.ndarray
    nodes: np.ndarray
    el_R: np.ndarray
    el_L: np.ndarray
    conn_P: np.ndarray
    conn_H: tuple

    def to_world(self, joint_ids, local):
        """World positions of points given in joint frames: ``R_j p + t_j`` (m)."""
        return to_world(self.joint_R, self.joint_t, joint_ids, local)

    def frame_point(self, name: str) -> np.ndarray:
        """World position of a frame's origin (m)."""
        lay = self.layout
        fid = lay.robot.frame_id(name)
        j = lay.robot.model.frames[fid].parentJoint
        return self.to_world([j], lay.frames[name][1][None])[0]

    def frame_rotation(self, name: str) -> np.ndarray:
        """World orientation of a frame (3x3)."""
        model = self.layout.robot.model
        f = model.frames[self.layout.robot.frame_id(name)]
        return self.joint_R[f.parentJoint] @ f.placement.rotation


@dataclass(frozen=True)
class LocalGeometry:
    """What the layout fixes in the joint frames (once per layout).

    Attributes:
        el_R: (n_el, 3, 3) element axes in the frame of their first node's joint;
        el_L: (n_el,) element lengths (m); el_joint: (n_el,) that joint.
        point_joint, point_local: the nodes then the connection points, each with the joint
            whose frame carries it and its position in that frame (m): placed in one product.
    """

    el_R: np.ndarray
    el_L: np.ndarray
    el_joint: np.ndarray
    point_joint: np.ndarray
    point_local: np.ndarray


def _local_geometry(layout: Layout) -> LocalGeometry:
    """The layout's :class:`LocalGeometry` (built on first use)."""
    return layout.plans.once("local_geometry", lambda: _build_local_geometry(layout))


def _build_local_geometry(layout: Layout) -> LocalGeometry:
    el = layout.elements
    conns = layout.connections
    cj = np.array([c.point_joint for c in conns], dtype=int)
    cl = np.array([c.point_local for c in conns], dtype=float).reshape(-1, 3)
    pj = np.concatenate([layout.node_joint, cj]).astype(int)
    pl = np.concatenate([layout.node_local, cl])
    if not len(el):
        out = LocalGeometry(np.zeros((0, 3, 3)), np.zeros(0), np.zeros(0, int), pj, pl)
    else:
        p1, p2 = layout.node_local[el[:, 0]], layout.node_local[el[:, 1]]
        L = np.linalg.norm(p2 - p1, axis=1)
        if np.any(L <= MIN_LENGTH):
            bad = layout.bodies[layout.node_body[el[int(np.argmin(L)), 0]]].name
            raise GeometryError(f"zero-length beam element in link {bad!r}")
        R, L = element_frames(p1, p2, layout.el_props.ref)
        out = LocalGeometry(R, L, layout.node_joint[el[:, 0]], pj, pl)
    for a in (out.el_R, out.el_L, out.el_joint, out.point_joint, out.point_local):
        a.setflags(write=False)
    return out


def place(layout: Layout, q=None, data: pin.Data | None = None) -> Structure:
    """Place the layout at configuration ``q``.

    Args:
        layout: the topology from :func:`~pkm_pin.elastic.layout.build_layout`.
        q: configuration (``nq``); defaults to the robot's reference posture ``robot.q0``.
        data: optional pinocchio Data to reuse (sweeps).

    Returns:
        The :class:`Structure` at ``q``.

    Raises:
        OptionError: ``q`` has the wrong size or is not finite.
        GeometryError: an element has zero length at ``q``.
    """
    robot = layout.robot
    model = robot.model
    q = check_configuration("q", robot.q0 if q is None else q, model, robot.name)
    data = model.createData() if data is None else data
    pin.forwardKinematics(model, data, q)
    R, t = joint_placements(data)
    g = _local_geometry(layout)
    points = to_world(R, t, g.point_joint, g.point_local)  # the nodes, then the joint points
    nodes, P = points[: layout.n_nodes], points[layout.n_nodes :]
    # element axes are fixed in the frame of their link's joint: rotate them once per pose
    elR = R[g.el_joint] @ g.el_R
    plan = layout.plans.once("twists", lambda: twist_plan(layout, data))
    H = joint_twists(plan, R, t, P, data)
    return Structure(layout, q, R, t, nodes, elR, g.el_L, P, H)
