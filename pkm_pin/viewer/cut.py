"""Cutting a body's visual mesh into rigid pieces, one per node it follows.

A rigid body's mesh follows its centre-of-mass node as one piece. A flexible link's mesh is cut
per node: triangles longer than the link's element length are bisected first (:func:`refine`),
then each triangle follows the node nearest to it along the link's beam chain (projection on
the chain's elements, :func:`assign_to_chain`), so the mesh bends with the beam (as rigid
pieces, one per node).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.viewer.part import Part


def refine(V, F, max_edge: float, max_rounds: int = 12, max_faces: int = 2_000_000):
    """Bisect the longest edge of every triangle longer than ``max_edge`` (m), repeatedly.

    A flexible link's mesh is cut per node; a long sliver (e.g. the side of a URDF cylinder,
    one triangle from end to end) would otherwise follow a single node. Midpoints are shared
    between the triangles that split the same edge.
    """
    V, F = np.asarray(V, float), np.asarray(F, int)
    for _ in range(max_rounds):
        if len(F) > max_faces:
            break
        a, b, c = F[:, 0], F[:, 1], F[:, 2]
        lengths = np.stack(
            [
                np.linalg.norm(V[b] - V[a], axis=1),
                np.linalg.norm(V[c] - V[b], axis=1),
                np.linalg.norm(V[a] - V[c], axis=1),
            ],
            axis=1,
        )
        k = np.argmax(lengths, axis=1)
        long = lengths[np.arange(len(F)), k] > max_edge
        if not long.any():
            break
        T, kk = F[long], k[long]
        rows = np.arange(len(T))
        p, q, r = T[rows, kk], T[rows, (kk + 1) % 3], T[rows, (kk + 2) % 3]
        edges, inv = np.unique(
            np.sort(np.column_stack([p, q]), axis=1), axis=0, return_inverse=True
        )
        mid = len(V) + inv.ravel()
        V = np.vstack([V, 0.5 * (V[edges[:, 0]] + V[edges[:, 1]])])
        F = np.vstack([F[~long], np.column_stack([p, mid, r]), np.column_stack([mid, q, r])])
    return V, F


def assign_to_chain(points, layout, structure, body_index) -> np.ndarray:
    """Node of a flexible body nearest to each point along its beam chain (projection)."""
    el = layout.elements[layout.node_body[layout.elements[:, 0]] == body_index]
    nodes = structure.nodes
    A, B = nodes[el[:, 0]], nodes[el[:, 1]]
    d = B - A
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    rel = points[:, None, :] - A[None]
    tau = np.clip(np.einsum("pej,ej->pe", rel, d) / L2, 0.0, 1.0)
    dist = np.linalg.norm(rel - tau[..., None] * d[None], axis=2)
    best = np.argmin(dist, axis=1)
    t_best = tau[np.arange(len(points)), best]
    return np.where(t_best < 0.5, el[best, 0], el[best, 1])


def cut_per_node(
    name: str, V, F, structure, body_index: int, *, color: int, opacity: float, joint: int = 0
) -> list[Part]:
    """The pieces of a moving body's mesh, one :class:`Part` per node (``<name>/<node>``).

    Args:
        name: the mesh's path, e.g. ``"visuals/link3_0"``.
        V, F: the mesh in world coordinates at rest (vertices (n, 3), triangles (m, 3)).
        structure: the placed structure (its layout gives the body's nodes and elements).
        body_index: the rigid or flexible body the mesh belongs to.
        color, opacity: material of every piece.
        joint: the pinocchio joint that carries the mesh (its geometry's parent joint).

    Returns:
        Parts with ``motion == "node"``, vertices relative to their node's rest position.
    """
    lay, nodes = structure.layout, structure.nodes
    body = lay.bodies[body_index]
    if body.kind == "rigid":
        owner = np.full(len(F), body.nodes[0])
    else:
        el = lay.elements
        mine = lay.node_body[el[:, 0]] == body_index
        L_el = np.linalg.norm(nodes[el[mine, 1]] - nodes[el[mine, 0]], axis=1)
        V, F = refine(V, F, float(np.median(L_el)))
        owner = assign_to_chain(V[F].mean(axis=1), lay, structure, body_index)
    parts = []
    for k in np.unique(owner):
        Fk = F[owner == k]
        used, inv = np.unique(Fk, return_inverse=True)
        parts.append(
            Part(
                f"{name}/{int(k)}",
                "mesh",
                "node",
                np.eye(3),
                nodes[k].copy(),
                node=int(k),
                vertices=V[used] - nodes[k],
                faces=inv.reshape(-1, 3),
                color=color,
                opacity=opacity,
                joint=joint,
            )
        )
    return parts
