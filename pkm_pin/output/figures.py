"""What every figure of the package shares: matplotlib on demand, the atomic save, the
shading of a motion's moving phase.

matplotlib is optional (``pip install 'pkm_pin[plot]'``): :func:`pyplot` raises
:class:`~pkm_pin.errors.MissingDependency` naming the extra when it is missing.
"""

from __future__ import annotations

from pkm_pin.errors import require
from pkm_pin.files import atomic_write

__all__ = ["pyplot", "save", "shade_motion"]


def pyplot(what: str = "plots"):
    """matplotlib.pyplot on the Agg backend (unless one is chosen), or MissingDependency
    naming ``what`` needs it."""
    matplotlib = require("matplotlib", "plot", what)
    matplotlib.use("Agg", force=False)
    return require("matplotlib.pyplot", "plot", what)


def save(fig, path, dpi: int = 110):
    """Write ``fig`` as a PNG at ``path`` whole or not at all (None: do not write); return it."""
    if path is not None:
        atomic_write(path, lambda p: fig.savefig(p, dpi=dpi))
    return fig


def shade_motion(ax, response):
    """Shade the moving phase ``[t0, t_stop]`` of a response on ``ax`` (label "motion")."""
    ax.axvspan(response.t[0], response.t_stop, color="0.9", zorder=0, label="motion")
