"""How the viewer's parts follow a displacement field of the structure (pure numpy).

A displacement field ``x = s phi`` (``phi``: (n_nodes, 6) nodal ``[ux uy uz rx ry rz]``, world
axes; ``s`` a scalar) moves every object attached to node ``k`` (rest position ``c_k``)
rigidly: a point ``p`` goes to ``c_k + s u_k + exp([s r_k]x) (p - c_k)``, ``exp([r]x)`` being
the rotation by ``|r|`` about ``r`` (small rotations are its first order).

A beam element (a tube of its real section, meshcat's cylinder axis is local +Y) joins its two
displaced nodes: centre at their midpoint, axis along their chord, length scaled
(``scale = [1, L/L0, 1]``), turned about the axis by the mean of the two nodal rotations.
Static parts (the ground) do not move.

Along a motion the configuration changes too: :func:`carried` moves a part's rest placement
rigidly with its joint (``Part.joint``) from the configuration it was drawn at to each of the
motion's, and :func:`placements` applies a displacement field per keyframe about those rest
placements (:func:`part_motion` is its special case of one fixed configuration).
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


def carried(part: Part, reference, joint_R: np.ndarray, joint_t: np.ndarray):
    """Rest placements of a part carried rigidly by its joint to F configurations.

    With ``C_f = R_f R_0^T`` (joint ``part.joint`` at configuration f and at the reference),
    ``rest_R_f = C_f rest_R`` and ``rest_t_f = C_f (rest_t - t_0) + t_f``.

    Args:
        part: the part (placed at ``reference``).
        reference: the structure the part was placed at (``joint_R``, ``joint_t``).
        joint_R, joint_t: (F, njoints, 3, 3) and (F, njoints, 3) world placements of the
            joints at the F configurations (m).

    Returns:
        ``(rest_R (F, 3, 3), rest_t (F, 3))`` (m).
    """
    j = part.joint
    C = joint_R[:, j] @ reference.joint_R[j].T
    return C @ part.rest_R, C @ (part.rest_t - reference.joint_t[j]) + joint_t[:, j]


def placements(part: Part, layout, nodes, rest_R, rest_t, disp):
    """Placements of a part at F keyframes, each with its own rest geometry and displacements.

    Args:
        part: the part.
        layout: the layout (a beam's element nodes).
        nodes: (F, n_nodes, 3) rest node positions at each keyframe (m).
        rest_R, rest_t: (F, 3, 3) and (F, 3) the part's rest placement at each keyframe (m).
        disp: (F, n_nodes, 6) nodal displacements ``[u r]`` at each keyframe (m, rad, world).

    Returns:
        ``(position (F, 3), quaternion (F, 4) [x y z w], scale (F, 3) or None)``: the world
        placement of the part's local frame; scale only for beams (``[1, L/L0, 1]``).
    """
    rest_R = np.array(rest_R, float)  # a copy: scipy wants writable arrays
    rest = Rotation.from_matrix(rest_R)
    if part.motion == "static":
        return np.array(rest_t, float), _quat(rest), None
    if part.motion == "node":
        k = part.node
        rot = Rotation.from_rotvec(disp[:, k, 3:])
        pos = nodes[:, k] + disp[:, k, :3] + rot.apply(rest_t - nodes[:, k])
        return pos, _quat(rot * rest), None
    i, j = layout.elements[part.element]
    Pi = nodes[:, i] + disp[:, i, :3]
    Pj = nodes[:, j] + disp[:, j, :3]
    d = Pj - Pi
    L = np.linalg.norm(d, axis=1)
    mid = Rotation.from_rotvec(0.5 * (disp[:, i, 3:] + disp[:, j, 3:]))
    rot = _align(mid.apply(rest_R[:, :, 1]), d / L[:, None]) * mid
    L0 = np.linalg.norm(nodes[:, j] - nodes[:, i], axis=1)
    scale = np.column_stack([np.ones_like(L), L / L0, np.ones_like(L)])
    return 0.5 * (Pi + Pj), _quat(rot * rest), scale


def part_motion(part: Part, structure, shape: np.ndarray, s: np.ndarray):
    """Placements of a part under the displacement fields ``s_f * shape`` (f = 0..F-1).

    Args:
        part: the part.
        structure: the placed structure (rest node positions ``structure.nodes``).
        shape: (n_nodes, 6) nodal displacements ``[u r]`` (world axes).
        s: (F,) scalars.

    Returns:
        As :func:`placements`, every keyframe at the rest geometry of ``structure``.
    """
    s = np.asarray(s, float).reshape(-1)
    F = s.size
    return placements(
        part,
        structure.layout,
        np.broadcast_to(structure.nodes, (F, *structure.nodes.shape)),
        np.broadcast_to(part.rest_R, (F, 3, 3)),
        np.broadcast_to(part.rest_t, (F, 3)),
        s[:, None, None] * np.asarray(shape, float),
    )
