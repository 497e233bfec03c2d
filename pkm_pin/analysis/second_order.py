"""The deviation of a frame to second order in the elastic displacements (foreshortening).

A linear model moves every point by ``u``; a bent beam also pulls its far end back along
itself. Along the path of the structure from a clamped node to the frame, each straight piece
``d`` (a beam element's chord, the rigid arm from a node to a joint point or to the frame)
turned by a small rotation ``phi`` ends at ``(I + [phi]x + [phi]x^2 / 2) d`` to second order;
the first two terms are the linear displacement, the third, ``phi x (phi x d) / 2``, is added:

* an element turns as its chord, ``phi_perp = e x (u_2 - u_1) / L``: it adds
  ``-|du_perp|^2 / (2 L^2) d`` (a cantilever of tip slope ``w'`` shortens by
  ``1/2 int w'^2 dx``);
* a rigid arm from node ``n`` turns with that node's rotation ``r_n``.

The path is the shortest one (in pieces) from a clamped node; in a closed loop another path
gives the same to first order and differs at second order by the loop's own closure error,
which is left out.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["second_order_translation"]


def _path(layout, target: int) -> tuple:
    """The steps ``(kind, index, from_node, to_node)`` from a clamped node to ``target``
    (``kind`` "element" or "joint"); built once per layout and node."""
    adjacent: dict[int, list] = {}
    for e, (a, b) in enumerate(layout.elements):
        adjacent.setdefault(int(a), []).append(("element", e, int(b)))
        adjacent.setdefault(int(b), []).append(("element", e, int(a)))
    for i, c in enumerate(layout.connections):
        adjacent.setdefault(c.node_a, []).append(("joint", i, c.node_b))
        adjacent.setdefault(c.node_b, []).append(("joint", i, c.node_a))
    starts = [int(n) for n in np.flatnonzero(layout.clamped)]
    came = {n: None for n in starts}
    todo = deque(starts)
    while todo:
        n = todo.popleft()
        if n == target:
            break
        for kind, idx, m in adjacent.get(n, ()):
            if m not in came:
                came[m] = (kind, idx, n)
                todo.append(m)
    steps, n = [], target
    while came.get(n) is not None:
        kind, idx, prev = came[n]
        steps.append((kind, idx, prev, n))
        n = prev
    return tuple(reversed(steps))


def _half_turn(phi, d):
    """``phi x (phi x d) / 2`` of rotations ``phi`` (..., 3) on arms ``d`` (..., 3)."""
    return 0.5 * np.cross(phi, np.cross(phi, d))


def second_order_translation(model, x, frame: str) -> np.ndarray:
    """The second-order part (3,) of a frame origin's translation (m, world axes).

    Args:
        model: the elastic model.
        x: (n_raw,) raw displacements (m, rad).
        frame: a pinocchio frame name.

    Returns:
        What to add to the linear translation ``frame_displacement(frame, x)[:3]``.
    """
    lay, st = model.layout, model.structure
    node, _ = model.frame_offset(frame)
    steps = lay.plans.once_keyed("paths", node, lambda: _path(lay, node))
    nodal = np.asarray(x)[: 6 * lay.n_nodes].reshape(-1, 6)
    u, r = nodal[:, :3], nodal[:, 3:]
    out = np.zeros(3)
    for kind, idx, a, b in steps:
        if kind == "element":
            d = st.nodes[b] - st.nodes[a]
            L2 = float(d @ d)
            du = u[b] - u[a]
            perp = du - (du @ d) / L2 * d
            out -= (perp @ perp) / (2.0 * L2) * d
        else:
            P = st.conn_P[idx]
            out += _half_turn(r[a], P - st.nodes[a]) + _half_turn(r[b], st.nodes[b] - P)
    return out + _half_turn(r[node], st.frame_point(frame) - st.nodes[node])
