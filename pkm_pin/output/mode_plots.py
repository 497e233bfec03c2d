"""Mode shapes on paper: the undeformed and deformed skeleton of the first modes, three views.

Drawn from the same node data as the viewer: node positions ``model.structure.nodes``, beam
elements ``model.layout.elements``, joint points ``model.structure.conn_P`` (a rigid arm from a
node to each of its joint points, carried by ``G(P - x_node)``) and the nodal shapes
``Modes.nodal``. matplotlib is imported lazily (``pip install 'pkm_pin[plot]'``).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError
from pkm_pin.geometry import G_batch
from pkm_pin.output.figures import pyplot, save

#: views: (name, horizontal world axis, vertical world axis)
VIEWS = (("front (x-z)", 0, 2), ("side (y-z)", 1, 2), ("top (x-y)", 0, 1))
#: default magnification: the largest drawn translation is this share of the robot's extent
SHAPE_SHARE = 0.15


def skeleton_segments(model) -> tuple[np.ndarray, np.ndarray]:
    """The skeleton as segments of points carried by nodes.

    Returns:
        (node (s, 2) int, offset (s, 2, 3) m): each segment end is the point
        ``nodes[node] + offset`` moving rigidly with that node (offset 0 for beam ends).
    """
    lay, st = model.layout, model.structure
    node, off = [], []
    for a, b in np.asarray(lay.elements, int).reshape(-1, 2):
        node.append((a, b))
        off.append(np.zeros((2, 3)))
    for c, P in zip(lay.connections, st.conn_P):
        for n in (c.node_a, c.node_b):
            d = P - st.nodes[n]
            if np.linalg.norm(d) > 1e-9:
                node.append((n, n))
                off.append(np.stack([np.zeros(3), d]))
    return np.asarray(node, int).reshape(-1, 2), np.asarray(off, float).reshape(-1, 2, 3)


def _points(model, node, off, shape=None, scale=1.0) -> np.ndarray:
    """(s, 2, 3) segment ends, undeformed (``shape`` None) or moved by a nodal shape."""
    P = model.structure.nodes[node] + off
    if shape is None:
        return P
    u = np.einsum("sij,sj->si", G_batch(off.reshape(-1, 3))[:, :3], shape[node.ravel()])
    return P + scale * u.reshape(P.shape)


def plot_mode_shapes(modes, path=None, count: int = 4, scale: float | None = None, title=None):
    """Undeformed (grey) and deformed (coloured) skeleton of the first modes, three views.

    Zero (mechanism) modes are drawn like the others. One row per mode, one column per view of
    :data:`VIEWS`: ``3 * min(count, modes.count)`` axes.

    Args:
        modes: from :func:`~pkm_pin.analysis.modal.compute_modes`.
        path: write a PNG there (else only return the figure).
        count: number of modes drawn (the first ones), >= 1.
        scale: magnification of the M-normalised shapes (m per unit shape); default each mode
            scaled so its largest nodal translation is :data:`SHAPE_SHARE` of the robot's extent.
        title: figure title (default: robot and pose).

    Returns:
        The matplotlib figure.
    """
    if int(count) < 1:
        raise OptionError(f"count must be >= 1, got {count!r}")
    plt = pyplot("mode plots")
    model = modes.model
    node, off = skeleton_segments(model)
    rest = _points(model, node, off)
    pts = rest.reshape(-1, 3)
    extent = float(np.max(np.ptp(pts, axis=0))) if pts.size else 1.0
    extent = extent if extent > 0 else 1.0
    k = min(int(count), modes.count)
    fig, axes = plt.subplots(k, 3, figsize=(11, 3.2 * k + 0.6), squeeze=False)
    for i in range(k):
        shape = modes.nodal[i]
        umax = float(np.max(np.linalg.norm(shape[:, :3], axis=1), initial=0.0))
        s = scale if scale is not None else (SHAPE_SHARE * extent / umax if umax > 0 else 0.0)
        moved = _points(model, node, off, shape, s)
        f = float(modes.frequencies_hz[i])
        for j, (vname, h, v) in enumerate(VIEWS):
            ax = axes[i, j]
            for seg in rest:
                ax.plot(seg[:, h], seg[:, v], color="0.75", lw=1.2)
            for seg in moved:
                ax.plot(seg[:, h], seg[:, v], color="tab:blue", lw=1.6)
            ax.plot(model.structure.nodes[:, h], model.structure.nodes[:, v], ".", color="0.6")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(f"{'xyz'[h]} (m)")
            ax.set_ylabel(f"{'xyz'[v]} (m)")
            label = "zero mode" if f == 0 else f"{f:.4g} Hz"
            shown = f"largest translation drawn {s * umax:.3g} m (x {s:.3g})"
            ax.set_title(f"mode {i + 1}: {label}, {vname}\n{shown}", fontsize=8)
    robot = model.layout.robot.name
    how = (
        f"each scaled to a largest translation of {SHAPE_SHARE:g} x the robot's extent"
        if scale is None
        else f"magnified x {scale:g} on the mass-normalised shapes"
    )
    fig.suptitle(
        title or f"{robot}: mode shapes (grey undeformed, blue deformed; {how})", fontsize=10
    )
    fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig
