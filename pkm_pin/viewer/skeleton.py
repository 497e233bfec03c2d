"""The beam skeleton of the structure as viewer parts: beams, nodes, centres of mass, arms.

* a beam element is a tube of its real section (a box for rectangular sections) whose local +Y
  runs along the element; it moves with its two nodes (``motion == "beam"``);
* a flexible link's node is a sphere ringing its tube, a rigid body's centre-of-mass node a
  box, a clamped (ground) node a dark box that does not move;
* an arm is a thin cylinder from a node to the joint point of one of its connections when they
  are apart (a rigid offset); it moves with the node, or stays put on the ground.

Markers (nodes, boxes, arms) are sized from the beams around them, capped by the robot's size
and the node spacing (:mod:`pkm_pin.viewer.markers`).

The undeformed skeleton (beams and arms) is drawn once more, faint, as the reference. Every part
is carried by the joint of its node (:attr:`~pkm_pin.viewer.part.Part.joint`).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.geometry import orthonormal_frame
from pkm_pin.viewer.markers import MarkerSizes, marker_sizes
from pkm_pin.viewer.part import Part

COLORS = {
    "beam": 0x2F6FD0,
    "node": 0xF5C518,
    "com": 0xE8590C,
    "ground": 0x3A3A3A,
    "arm": 0x7A7A7A,
    "reference": 0xB8B8B8,
}
#: opacity of the undeformed reference skeleton
REFERENCE_OPACITY = 0.35


def rest_frame_of_axis(axis, ref=None) -> np.ndarray:
    """A rotation whose local +Y is ``axis`` (meshcat's cylinder axis); local Z near ``ref``
    (world z by default, world x when ``axis`` is along it)."""
    a = np.asarray(axis, float)[None]
    ref = np.array([0.0, 0.0, 1.0]) if ref is None else np.asarray(ref, float)
    if np.linalg.norm(np.cross(a[0], ref)) < 1e-9 * np.linalg.norm(a) * np.linalg.norm(ref):
        ref = np.array([1.0, 0.0, 0.0])
    y, z, x = orthonormal_frame(a, ref[None])
    return np.column_stack([x[0], y[0], z[0]])


def _section_part_size(section, length):
    """(shape, size) of a beam drawn with its real section (box for rectangles)."""
    if hasattr(section, "width") and hasattr(section, "height"):
        return "box", (float(section.width), float(length), float(section.height))
    return "cylinder", (float(length), 0.5 * float(section.outer_size))


def _reference(name: str, shape: str, rest_R, rest_t, size, joint: int) -> Part:
    """The faint undeformed copy of a skeleton part (carried by ``joint``)."""
    return Part(
        name,
        shape,
        "static",
        rest_R,
        rest_t,
        size,
        color=COLORS["reference"],
        opacity=REFERENCE_OPACITY,
        joint=joint,
    )


def _beams(structure, sk) -> None:
    lay, nodes = structure.layout, structure.nodes
    for e, (a, b) in enumerate(lay.elements):
        L0 = float(np.linalg.norm(nodes[b] - nodes[a]))
        shape, size = _section_part_size(lay.bodies[lay.node_body[a]].spec.section, L0)
        R0 = structure.el_R[e]
        rest_R = np.column_stack([-R0[:, 1], R0[:, 0], R0[:, 2]])  # local +Y along the beam
        c = 0.5 * (nodes[a] + nodes[b])
        j = int(lay.node_joint[a])
        sk["moving"].append(
            Part(
                f"skeleton/beams/{e}",
                shape,
                "beam",
                rest_R,
                c,
                size,
                element=e,
                color=COLORS["beam"],
                joint=j,
            )
        )
        sk["reference"].append(_reference(f"beams/{e}", shape, rest_R, c, size, j))


def _nodes(structure, sk, ms: MarkerSizes) -> None:
    lay, nodes = structure.layout, structure.nodes
    for k in range(lay.n_nodes):
        body = lay.bodies[lay.node_body[k]]
        m = float(ms.marker[k])
        if body.kind == "flexible":  # a sphere ringing the tube
            sub, shape, size, color = "nodes", "sphere", (m,), "node"
        elif body.kind == "rigid":
            sub, shape, size, color = "com", "box", (2 * m,) * 3, "com"
        else:
            sub, shape, size, color = "clamp", "box", (2 * m,) * 3, "ground"
        moving = body.kind != "ground"
        sk["moving" if moving else "static"].append(
            Part(
                f"skeleton/{sub}/{k}",
                shape,
                "node" if moving else "static",
                np.eye(3),
                nodes[k].copy(),
                size,
                node=k if moving else -1,
                joint=int(lay.node_joint[k]),
                color=COLORS[color],
            )
        )


def _arms(structure, sk, ms: MarkerSizes) -> None:
    """A node to the joint points of its connections when they are apart (rigid offsets).

    An arm is carried by its node's joint: exact unless the joint point slides on the node's
    body (the far side of a prismatic joint) as the configuration changes.
    """
    lay, nodes = structure.layout, structure.nodes
    seen = set()
    for c, P in zip(lay.connections, structure.conn_P):
        for n in (c.node_a, c.node_b):
            d = P - nodes[n]
            L = float(np.linalg.norm(d))
            key = (n, tuple(np.round(P, 9)))
            if L <= max(1e-6, 1e-3 * ms.reference) or key in seen:
                continue
            seen.add(key)
            R = rest_frame_of_axis(d)
            mid = nodes[n] + 0.5 * d
            size = (L, float(ms.arm[n]))
            name = f"skeleton/arms/{len(seen) - 1}"
            j = int(lay.node_joint[n])
            if lay.bodies[lay.node_body[n]].kind == "ground":
                sk["static"].append(
                    Part(name, "cylinder", "static", R, mid, size, joint=j, color=COLORS["ground"])
                )
            else:
                sk["moving"].append(
                    Part(
                        name, "cylinder", "node", R, mid, size, node=n, joint=j, color=COLORS["arm"]
                    )
                )
            sk["reference"].append(_reference(f"arms/{len(seen) - 1}", "cylinder", R, mid, size, j))


def skeleton_parts(structure, size: float) -> dict[str, list[Part]]:
    """Parts of the skeleton of a placed structure.

    Args:
        structure: the placed structure of the model.
        size: the robot's size (m): it caps the markers
            (:func:`~pkm_pin.viewer.markers.marker_sizes`).

    Returns:
        ``{"moving": [...], "static": [...], "reference": [...]}`` (beams, then nodes, then arms).
    """
    ms = marker_sizes(structure, size)
    sk = {"moving": [], "static": [], "reference": []}
    _beams(structure, sk)
    _nodes(structure, sk, ms)
    _arms(structure, sk, ms)
    return sk
