"""Plots a person would rather look at than read: frequency maps by layers, spectra.

matplotlib is imported lazily (an optional dependency: ``pip install 'pkm_pin[plot]'``).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError, require


def _plt():
    """matplotlib.pyplot on the Agg backend (unless one is chosen), or MissingDependency."""
    matplotlib = require("matplotlib", "plot", "plots")
    matplotlib.use("Agg", force=False)
    return require("matplotlib.pyplot", "plot", "plots")


def plot_frequency_map(fmap, path=None, title: str | None = None, max_layers: int = 12):
    """First-frequency map drawn layer by layer (one panel per value of the last-but-two axis).

    Cells out of reach are blank (grey hatch), near-singular cells are marked with ``x``.

    Args:
        fmap: a :class:`~pkm_pin.analysis.workspace.FrequencyMap`.
        path: write a PNG there (else only return the figure).
        title: figure title (default: robot coordinates and ``Omega_1``).
        max_layers: at most this many layers are drawn (evenly picked).

    Returns:
        The matplotlib figure.
    """
    plt = _plt()
    names = list(fmap.axes)
    shape = fmap.shape
    f1 = fmap.f1.reshape(shape)
    sing = fmap.singular.reshape(shape)
    if len(names) == 1:
        raise OptionError("a map over one coordinate is a curve: plot fmap.axes and fmap.f1 directly "
                        "(layers need two or three swept coordinates)")
    if not fmap.reachable.any():
        raise OptionError("no cell of the map is reachable: nothing to plot")
    if len(names) == 2:  # planar: one layer
        f1, sing, layers, (a, b) = f1[None], sing[None], [None], names
        lname = None
    else:  # x, y, z: layers along z
        a, b, lname = names[0], names[1], names[2]
        f1, sing = np.moveaxis(f1, 2, 0), np.moveaxis(sing, 2, 0)
        layers = list(fmap.axes[lname])
    pick = np.unique(np.linspace(0, len(layers) - 1, min(len(layers), max_layers)).round().astype(int))
    n = len(pick)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(3.6 * cols + 1.2, 3.4 * rows), squeeze=False,
                            layout="constrained")
    vmin, vmax = np.nanmin(fmap.f1), np.nanmax(fmap.f1)
    xa, ya = fmap.axes[a], fmap.axes[b] if b in fmap.axes else np.zeros(1)
    h = fmap.step / 2
    extent = [xa[0] - h, xa[-1] + h, ya[0] - h, ya[-1] + h]
    im = None
    for k, li in enumerate(pick):
        ax = axs[k // cols][k % cols]
        ax.set_facecolor("#dddddd")
        im = ax.imshow(f1[li].T, origin="lower", extent=extent, vmin=vmin, vmax=vmax, cmap="viridis",
                       interpolation="nearest")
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
    fig.colorbar(im, ax=axs, label="f1 [Hz]", shrink=0.9)
    fixed = ", ".join(f"{k} = {v:.3g}" for k, v in fmap.fixed.items())
    fig.suptitle(title or f"first natural frequency, {fixed};  Omega_1 = {fmap.omega1:.2f} Hz "
                 f"({int(fmap.reachable.sum())}/{fmap.reachable.size} cells reachable)")
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def plot_spectrum(freqs: dict, path=None, title: str = "natural frequencies"):
    """Bar chart comparing spectra: ``{label: (k,) frequencies in Hz}``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    labels = list(freqs)
    k = max(len(v) for v in freqs.values())
    w = 0.8 / len(labels)
    for i, lab in enumerate(labels):
        v = np.asarray(freqs[lab])
        ax.bar(np.arange(1, v.size + 1) + (i - (len(labels) - 1) / 2) * w, v, w, label=lab)
    ax.set_xlabel("mode")
    ax.set_ylabel("f [Hz]")
    ax.set_xticks(np.arange(1, k + 1))
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
