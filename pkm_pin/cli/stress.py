"""``--stress`` of ``pkm-pin static`` and ``pkm-pin dynamics``: section forces and stresses.

JSON (``static``): ``"stress": {"elements": [{"link", "start", "end", "forces_start",
"forces_end"}], "links": [{"link", "max_von_mises_pa", "at", "yield_pa", "safety_factor"}]}``;
(``dynamics``): ``"stress": {"links": [... plus "t_s"], "section": {...}}``. Positions in m
(world), forces ``[N Vy Vz T My Mz]`` in N and N m in the element's own axes (x along the beam,
from start to end), stresses in Pa. The text gives one row per link.
"""

from __future__ import annotations

#: the section resultants, in the order of :class:`pkm_pin.analysis.stress.SectionForces`
RESULTANTS = ("N", "Vy", "Vz", "T", "My", "Mz")
#: what the stresses leave out (said in the help and in the text)
LEFT_OUT = (
    "von Mises from the extreme-fibre normal stress and the largest torsional shear (exact "
    "for round sections, an upper bound for rectangles and boxes); left out: transverse "
    "shear, stress concentrations at joints, extremes between nodes"
)


def add_stress_option(p, *, motion: bool = False) -> None:
    """Add ``--stress`` to a sub-command's parser."""
    what = (
        "per link, the peak von Mises stress over the motion and its time, the stress "
        "history of the most loaded section in --csv and a --plot panel"
        if motion
        else "the section forces [N Vy Vz T My Mz] (N, N m, element axes) at both ends of "
        "every beam element and, per link, the largest von Mises stress, where, the "
        "material's yield strength and the safety factor"
    )
    p.add_argument("--stress", action="store_true", help=f"{what} ({LEFT_OUT})")


def _factor(s) -> str:
    if s.safety_factor is None:
        return "-"
    return "inf" if s.safety_factor == float("inf") else f"{s.safety_factor:.3g}"


def link_table(links, *, motion: bool = False) -> list[str]:
    """Text rows: link, max von Mises (MPa), where (m), yield (MPa), safety factor."""
    head = f"  {'link':<24s} {'max von Mises':>14s} {'yield':>9s} {'factor':>7s}  at (m)"
    rows = [head + ("   t (s)" if motion else "")]
    for s in links:
        y = "-" if s.yield_pa is None else f"{s.yield_pa / 1e6:.0f} MPa"
        at = " ".join(f"{v:+.3f}" for v in s.at)
        row = (
            f"  {s.link:<24s} {s.max_von_mises_pa / 1e6:10.4g} MPa {y:>9s} {_factor(s):>7s}  [{at}]"
        )
        rows.append(row + (f"  {s.t_s:.4g}" if motion else ""))
    return rows


def static_stress(deflection, info: dict) -> str:
    """Add the ``"stress"`` of a static deflection to ``info``; return its text."""
    from pkm_pin.analysis.stress import link_stresses

    sf = deflection.section_forces()
    points = sf.points
    links = link_stresses(sf.model.layout, sf.von_mises(), points)
    info["stress"] = {
        "elements": [
            {
                "link": link,
                "start": points[e, 0].tolist(),
                "end": points[e, 1].tolist(),
                "forces_start": sf.start[e].tolist(),
                "forces_end": sf.end[e].tolist(),
            }
            for e, link in enumerate(sf.links)
        ],
        "links": [s.to_dict() for s in links],
        "units": {
            "forces": dict(zip(RESULTANTS, ("N", "N", "N", "N m", "N m", "N m"))),
            "axes": "element (x along the beam, start to end)",
            "positions": "m, world",
            "stress": "Pa",
        },
        "method": LEFT_OUT,
    }
    return "\n".join(["stresses (largest per link):", *link_table(links), f"  ({LEFT_OUT})"])
