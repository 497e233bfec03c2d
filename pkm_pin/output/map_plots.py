"""The workspace map of the first natural frequency on paper: one panel per layer, the
unreachable and near-singular cells in a legend, the colour scale of the regular cells.

matplotlib is imported lazily (``pip install 'pkm_pin[plot]'``).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError
from pkm_pin.output.figures import pyplot, save

__all__ = ["plot_frequency_map"]


def plot_frequency_map(fmap, path=None, title: str | None = None, max_layers: int | None = None):
    """First-frequency map drawn layer by layer (one panel per value of the last-but-two axis).

    Cells out of reach are blank (grey hatch), near-singular cells are marked with ``x``.

    Args:
        fmap: a :class:`~pkm_pin.sweep.workspace.FrequencyMap`.
        path: write a PNG there (else only return the figure).
        title: figure title (default: robot coordinates and ``Omega_1``).
        max_layers: at most this many layers are drawn (evenly picked; the title then says
            which are left out); default all.

    Returns:
        The matplotlib figure.
    """
    plt = pyplot()
    names = list(fmap.axes)
    shape = fmap.shape
    f1 = fmap.f1.reshape(shape)
    sing = fmap.singular.reshape(shape)
    if len(names) == 1:
        raise OptionError(
            "a map over one coordinate is a curve: plot fmap.axes and fmap.f1 "
            "directly (layers need two or three swept coordinates)"
        )
    if not fmap.reachable.any():
        raise OptionError("no cell of the map is reachable: nothing to plot")
    if len(names) == 2:  # planar: one layer
        f1, sing, layers, (a, b) = f1[None], sing[None], [None], names
        lname = None
    else:  # x, y, z: layers along z
        a, b, lname = names[0], names[1], names[2]
        f1, sing = np.moveaxis(f1, 2, 0), np.moveaxis(sing, 2, 0)
        layers = list(fmap.axes[lname])
    shown = len(layers) if max_layers is None else max(1, min(len(layers), int(max_layers)))
    pick = np.unique(np.linspace(0, len(layers) - 1, shown).round().astype(int))
    left_out = [layers[i] for i in range(len(layers)) if i not in set(pick.tolist())]
    n = len(pick)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig, axs = plt.subplots(
        rows, cols, figsize=(3.6 * cols + 1.2, 3.4 * rows), squeeze=False, layout="constrained"
    )
    # the colour scale of the regular cells: a near-singular cell's f1 (near 0) is no stiffness
    regular = fmap.reachable & ~fmap.singular
    scale = fmap.f1[regular] if regular.any() else fmap.f1[fmap.reachable]
    vmin, vmax = float(np.min(scale)), float(np.max(scale))
    xa, ya = fmap.axes[a], fmap.axes[b] if b in fmap.axes else np.zeros(1)
    h = fmap.step / 2
    extent = [xa[0] - h, xa[-1] + h, ya[0] - h, ya[-1] + h]
    im = None
    for k, li in enumerate(pick):
        ax = axs[k // cols][k % cols]
        ax.set_facecolor("#dddddd")
        im = ax.imshow(
            f1[li].T,
            origin="lower",
            extent=extent,
            vmin=vmin,
            vmax=vmax,
            cmap="viridis",
            interpolation="nearest",
        )
        si, sj = np.nonzero(sing[li])
        if si.size:
            ax.plot(xa[si], ya[sj], "rx", ms=6, label="near-singular")
        ax.set_xlabel(f"{a} [m]")
        ax.set_ylabel(f"{b} [m]")
        if lname:
            ax.set_title(f"{lname} = {layers[li]:.3f} m", fontsize=10)
        ax.set_aspect("equal")
    for k in range(n, rows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.colorbar(im, ax=axs, label="f1 [Hz] (regular cells)", shrink=0.9)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig.legend(
        handles=[
            Patch(facecolor="#dddddd", label="unreachable (no IK solution on the branch mapped)"),
            Line2D(
                [], [], color="r", marker="x", ls="", label="near-singular (f1 not on the scale)"
            ),
        ],
        loc="outside lower center",
        fontsize=8,
        ncols=2,
        frameon=False,
    )
    # rounded to 1e-9 first: a held orientation of round-off size (ry = 9.8e-12) prints as 0
    fixed = (
        ", ".join(f"{k} = {round(v, 9) + 0.0:.3g}" for k, v in fmap.fixed.items())
        or "nothing fixed"
    )
    note = ""
    if left_out:
        note = (
            f"\n{len(left_out)} of {len(layers)} {lname} layers not drawn: "
            + ", ".join(f"{v:.3f}" for v in left_out)
            + " m"
        )
    fig.suptitle(
        (
            title
            or f"first natural frequency, {fixed};  Omega_1 = {fmap.omega1:.2f} Hz "
            f"({int(fmap.reachable.sum())}/{fmap.reachable.size} cells reachable)"
        )
        + note
    )
    if path is not None:
        save(fig, path)
    return fig
