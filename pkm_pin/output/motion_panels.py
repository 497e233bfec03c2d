"""Panels of a motion beyond the deviation and the torques: the stresses along the motion
(``dynamics --stress``) and the lowest elastic frequency along it.

matplotlib is imported lazily (``pip install 'pkm_pin[plot]'``).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.errors import OptionError
from pkm_pin.output.figures import pyplot, save, shade_motion

__all__ = ["plot_f1", "plot_stress"]

_MPA = 1e-6


def plot_stress(response, path=None, title: str | None = None):
    """Stresses along a motion: above, the von Mises stress (MPa) of the most loaded section
    against time with the material's yield strength when it is in reach; below, each link's
    peak von Mises stress (MPa) and its safety factor.

    Args:
        response: a :class:`~pkm_pin.analysis.response.Response` computed with ``stress=True``.
        path: write a PNG there (else only return the figure).
        title: figure title (default: the most loaded section and its peak).

    Raises:
        OptionError: The response has no stresses.
    """
    s = response.stress
    if s is None:
        raise OptionError("this response has no stresses: compute it with stress=True (--stress)")
    plt = pyplot("stress plots")
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.0), layout="constrained")
    shade_motion(a1, response)
    h = s.history * _MPA
    side = "start" if s.side == 0 else "end"
    a1.plot(s.t, h, color="C3", label=f"{s.link}, element {s.element} {side}")
    link = next((x for x in s.links if x.link == s.link), None)
    if link is not None and link.yield_pa is not None and link.yield_pa * _MPA < 3 * h.max():
        a1.axhline(link.yield_pa * _MPA, color="k", ls="--", lw=0.8, label="yield strength")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("von Mises [MPa]")
    a1.legend(loc="best", fontsize=8)
    names = [x.link for x in s.links]
    peaks = np.array([x.max_von_mises_pa for x in s.links]) * _MPA
    y = np.arange(len(names))
    a2.barh(y, peaks, color="C0")
    a2.set_yticks(y, names, fontsize=8)
    a2.invert_yaxis()
    a2.set_xlabel("peak von Mises over the motion [MPa]")
    for k, x in enumerate(s.links):
        sf = "" if x.safety_factor is None else f"  SF {x.safety_factor:.3g}"
        a2.annotate(
            f"t = {x.t_s:.3g} s{sf}",
            (peaks[k], k),
            xytext=(3, 0),
            textcoords="offset points",
            va="center",
            fontsize=7,
        )
    a2.set_xlim(0, 1.35 * max(peaks.max(initial=0.0), 1e-12))
    peak = float(h.max(initial=0.0))
    fig.suptitle(title or f"stresses along the motion: peak {peak:.4g} MPa in {s.link}")
    return save(fig, path)


def plot_f1(response, path=None, title: str | None = None):
    """The lowest elastic frequency (Hz) of the robot at every sample of a motion.

    Args:
        response: a :class:`~pkm_pin.analysis.response.Response` with ``f1_hz``.
        path: write a PNG there (else only return the figure).
        title: figure title (default: the range of f1).
    """
    f1 = np.asarray(response.f1_hz, float)
    plt = pyplot("frequency plots")
    fig, ax = plt.subplots(figsize=(7.5, 3.2), layout="constrained")
    shade_motion(ax, response)
    ax.plot(response.t, f1, color="C0", label="f1")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("lowest elastic frequency f1 [Hz]")
    ax.legend(loc="best", fontsize=8)
    lo, hi = float(f1.min()), float(f1.max())
    fig.suptitle(title or f"f1 along the motion: {lo:.4g} to {hi:.4g} Hz")
    return save(fig, path)
