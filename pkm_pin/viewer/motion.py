"""How the viewer's parts follow a displacement field of the structure (pure numpy).

A displacement field ``x = s phi`` (``phi``: (n_nodes, 6) nodal ``[ux uy uz rx ry rz]``, world
axes; ``s`` a scalar) moves every object attached to node ``k`` (rest position ``c_k``)
rigidly: a point ``p`` goes to ``c_k + s u_k + exp([s r_k]x) (p - c_k)``, ``exp([r]x)`` being
the rotation by ``|r|`` about ``r`` (small rotations are its first order).

A beam element (a tube of its real section, meshcat's cylinder axis is local +Y) joins its two
displaced nodes: centre at their midpoint, axis along their chord, length scaled
(``scale = [1, L/L0, 1]``), turned about the axis by the mean of the two nodal rotations.
Static parts (the ground) do not move.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from pkm_pin.viewer.part import Part


def _align(a, b) -> Rotation:
    """(F,) minimal rotations taking unit vectors a (F, 3) onto b (F, 3)."""
    c = np.cross(a, b)
    s = np.linalg.norm(c, axis=1)
    ang = np.arctan2(s, np.einsum("ij,ij->i", a, b))
    axis = np.where(s[:, None] > 1e-300, c / np.maximum(s, 1e-300)[:, None], 0.0)
    return Rotation.from_rotvec(axis * ang[:, None])


def _quat(rot: Rotation) -> np.ndarray:
    """(F, 4) quaternions ``[x y z w]`` (three.js order) with w >= 0."""
    q = rot.as_quat()
    return np.where(q[:, 3:4] < 0, -q, q)


def part_motion(part: Part, structure, shape: np.ndarray, s: np.ndarray):
    """Placements of a part under the displacement fields ``s_f * shape`` (f = 0..F-1).

    Args:
        part: the part.
        structure: the placed structure (rest node positions ``structure.nodes``).
        shape: (n_nodes, 6) nodal displacements ``[u r]`` (world axes).
        s: (F,) scalars.

    Returns:
        ``(position (F, 3), quaternion (F, 4) [x y z w], scale (F, 3) or None)``: the world
        placement of the part's local frame; scale only for beams (``[1, L/L0, 1]``).
    """
    s = np.asarray(s, float).reshape(-1)
    if part.motion == "static":
        F = s.size
        return (
            np.tile(part.rest_t, (F, 1)),
            np.tile(_quat(Rotation.from_matrix(part.rest_R[None])), (F, 1)),
            None,
        )
    nodes = structure.nodes
    if part.motion == "node":
        k = part.node
        rot = Rotation.from_rotvec(s[:, None] * shape[k, 3:])
        pos = nodes[k] + s[:, None] * shape[k, :3] + rot.apply(part.rest_t - nodes[k])
        return pos, _quat(rot * Rotation.from_matrix(part.rest_R)), None
    i, j = structure.layout.elements[part.element]
    Pi = nodes[i] + s[:, None] * shape[i, :3]
    Pj = nodes[j] + s[:, None] * shape[j, :3]
    d = Pj - Pi
    L = np.linalg.norm(d, axis=1)
    mid = Rotation.from_rotvec(s[:, None] * 0.5 * (shape[i, 3:] + shape[j, 3:]))
    axis0 = part.rest_R[:, 1]
    rot = _align(mid.apply(axis0), d / L[:, None]) * mid
    L0 = np.linalg.norm(nodes[j] - nodes[i])
    scale = np.column_stack([np.ones_like(L), L / L0, np.ones_like(L)])
    return 0.5 * (Pi + Pj), _quat(rot * Rotation.from_matrix(part.rest_R)), scale
