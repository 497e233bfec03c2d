"""Sizes of the skeleton's markers (node spheres, centre-of-mass and clamp boxes, arms).

A marker is sized from the beams around it, capped by the robot's size and by the distance to
the neighbouring nodes, so that a large robot with many nodes (a humanoid's hands) keeps its
meshes visible and a small one keeps visible markers:

* the *local section* ``D`` of a node is the largest outer size of the beams that end at it;
  for a node without beams (a rigid body's centre of mass, the clamp) the largest of the beams
  at the nodes it is joined to, else the median beam section, else 2 % of the robot's size;
* its *spacing* ``s`` is the distance to the nearest node at another place (coincident joint
  nodes do not count), the robot's size when it is alone;
* a flexible node inside a beam (two elements end at it) is a sphere that rings its tube:
  radius ``r`` = ``NODE_BULGE D`` at most, such that the band of the sphere outside the tube
  (``2 sqrt(r^2 - D^2/4)`` long along the beam) spans at most ``BAND`` of the spacing and the
  sphere bulges out of the tube by at most ``BULGE_EXTENT`` of the robot's size; at least
  ``NODE_RING D`` (it always shows as a ring);
* a flexible node at a beam's end (a joint, a tip, a branch point) is a dome on the tube's end:
  radius ``NODE_BULGE D`` at most, and at most ``END_EXTENT`` of the robot's size and ``BAND``
  of the spacing, at least ``BOX_MIN`` of the robot's size;
* a rigid body's centre-of-mass cube has the half side ``COM_SECTION D``, a clamp's
  ``CLAMP_SECTION D``, at most ``BOX_EXTENT`` of the robot's size and ``BOX_SPACING s``, at
  least ``BOX_MIN`` of the robot's size;
* an arm (rigid offset from a node to a joint point) has the radius ``ARM_SECTION D`` of its
  node, at most ``ARM_EXTENT`` of the robot's size and ``ARM_MARKER`` of its node's marker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a node sphere's radius: at most this many times its local section (it bulges out of the tube)
NODE_BULGE = 0.54
#: ... and at least this many times (it always rings its tube)
NODE_RING = 0.51
#: the ring of a node sphere outside its tube spans at most this fraction of the node spacing
BAND = 0.4
#: the sphere bulges out of its tube by at most this fraction of the robot's size
BULGE_EXTENT = 0.004
#: a node sphere at a beam's end: radius at most this fraction of the robot's size
END_EXTENT = 0.015
#: half side of a centre-of-mass cube / of a clamp cube, in local sections
COM_SECTION = 0.6
CLAMP_SECTION = 0.5
#: a cube's half side: at most these fractions of the robot's size and of the node spacing, at
#: least ``BOX_MIN`` of the robot's size
BOX_EXTENT = 0.012
BOX_SPACING = 0.3
BOX_MIN = 0.002
#: an arm's radius: this many local sections, at most ``ARM_EXTENT`` of the robot's size and
#: ``ARM_MARKER`` of its node's marker (sphere radius or cube half side)
ARM_SECTION = 0.15
ARM_EXTENT = 0.004
ARM_MARKER = 0.5


@dataclass(frozen=True)
class MarkerSizes:
    """Marker sizes per node of a placed structure (m).

    Attributes:
        section: (n_nodes,) local section ``D`` (see the module docstring).
        degree: (n_nodes,) number of beam elements that end at the node (2: inside a beam).
        spacing: (n_nodes,) distance to the nearest node at another place.
        marker: (n_nodes,) sphere radius (flexible nodes) or cube half side (rigid, ground).
        arm: (n_nodes,) radius of the arms that start at the node.
        reference: the median beam section (2 % of the robot's size without beams).
    """

    section: np.ndarray
    degree: np.ndarray
    spacing: np.ndarray
    marker: np.ndarray
    arm: np.ndarray
    reference: float


def element_sections(layout) -> np.ndarray:
    """(n_el,) outer size of each beam element's section (m)."""
    bodies, owner = layout.bodies, layout.node_body
    return np.array([float(bodies[owner[a]].spec.section.outer_size) for a, _ in layout.elements])


def local_sections(layout, reference: float) -> np.ndarray:
    """(n_nodes,) largest section of the beams at each node, else at the nodes it is joined
    to, else ``reference`` (m)."""
    D = np.zeros(layout.n_nodes)
    if len(layout.elements):
        sec = element_sections(layout)
        for col in (0, 1):
            np.maximum.at(D, np.asarray(layout.elements)[:, col], sec)
    joined = D.copy()
    for c in layout.connections:
        joined[c.node_a] = max(joined[c.node_a], D[c.node_b])
        joined[c.node_b] = max(joined[c.node_b], D[c.node_a])
    D = np.where(D > 0, D, joined)
    return np.where(D > 0, D, reference)


def node_spacing(nodes, size: float) -> np.ndarray:
    """(n,) distance from each node to the nearest node at another place (``size`` if none)."""
    from scipy.spatial import cKDTree

    nodes = np.asarray(nodes, float)
    n = len(nodes)
    if n < 2:
        return np.full(n, float(size))
    out = np.full(n, float(size))
    tol = 1e-6 * size
    k = min(n, 8)
    while True:
        d, _ = cKDTree(nodes).query(nodes, k=k)
        far = np.where(d > tol, d, np.inf).min(axis=1)
        found = np.isfinite(far)
        if found.all() or k == n:
            out[found] = far[found]
            return np.minimum(out, size)
        k = min(n, 4 * k)


def marker_sizes(structure, size: float) -> MarkerSizes:
    """Sizes of the markers of a placed structure (rules in the module docstring).

    Args:
        structure: the placed structure of the model.
        size: the robot's size (m), the diagonal of its bounding box.

    Returns:
        The :class:`MarkerSizes` per node.
    """
    lay = structure.layout
    sec = element_sections(lay)
    ref = float(np.median(sec)) if sec.size else 0.02 * size
    D = local_sections(lay, ref)
    s = node_spacing(structure.nodes, size)
    kind = np.array([lay.bodies[b].kind for b in lay.node_body])
    degree = np.bincount(np.asarray(lay.elements, int).ravel(), minlength=lay.n_nodes)
    # inside a beam: its ring outside the tube (half length sqrt(r^2 - D^2/4)) within BAND s
    ring = np.sqrt((0.5 * D) ** 2 + (0.5 * BAND * s) ** 2)
    ring = np.minimum.reduce([NODE_BULGE * D, ring, 0.5 * D + BULGE_EXTENT * size])
    ring = np.maximum(ring, NODE_RING * D)
    end = np.minimum.reduce([NODE_BULGE * D, np.full_like(D, END_EXTENT * size), BAND * s])
    sphere = np.where(degree == 2, ring, np.maximum(end, BOX_MIN * size))
    per_section = np.where(kind == "ground", CLAMP_SECTION, COM_SECTION) * D
    box = np.minimum.reduce([per_section, np.full_like(D, BOX_EXTENT * size), BOX_SPACING * s])
    box = np.maximum(box, BOX_MIN * size)
    marker = np.where(kind == "flexible", sphere, box)
    arm = np.minimum.reduce(
        [ARM_SECTION * D, np.full_like(D, ARM_EXTENT * size), ARM_MARKER * marker]
    )
    return MarkerSizes(D, degree, s, marker, arm, ref)
