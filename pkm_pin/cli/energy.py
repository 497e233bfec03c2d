"""``pkm-pin modes --energy`` and ``pkm-pin static --energy``: where the compliance lives
(strain and kinetic energy shares per link, joint and loop joint), a bar plot, and the
side-by-side of the compliance sources.

Examples::

    pkm-pin modes ur5 --energy --json
    pkm-pin modes schoenflies_3t1r --energy --energy-plot energy.png --sources
    pkm-pin static ur5 --frame tool0 --wrench "0 0 -100 0 0 0" --energy --energy-plot load.png
"""

from __future__ import annotations

import argparse

from pkm_pin.cli.outputs import output_path, write_safely

#: groups listed per mode in the text output
TEXT_GROUPS = 3


def add_energy_options(p, static: bool = False) -> None:
    """The ``--energy``, ``--energy-plot`` (and for ``modes``, ``--sources``) options."""
    what = "the load case's strain" if static else "each mode's strain and kinetic"
    p.add_argument(
        "--energy",
        action="store_true",
        help=f"add {what} energy shares per link, joint and loop joint "
        "(JSON: all above 1e-9; text: the largest three)",
    )
    p.add_argument(
        "--energy-plot",
        metavar="PATH",
        help=f"draw the energy shares of the {'load case' if static else 'modes'} as stacked "
        "bars to a PNG",
    )
    if static:
        return
    p.add_argument(
        "--sources",
        action="store_true",
        help="also the frequencies with the elastic joints locked and with the flexible links "
        "rigid, side by side with the spec's (two more models at this pose)",
    )


def energy_report(args: argparse.Namespace, modes, info: dict) -> str:
    """Add the energy fields asked for to ``info``; the text to append (may be "")."""
    png = output_path(getattr(args, "energy_plot", None), (".png",), "energy plot file")
    if not (args.energy or png is not None or args.sources):
        return ""
    from pkm_pin.analysis.energy import compliance_sources, mode_energy, plot_energy_shares

    lines = []
    shares = mode_energy(modes)
    if args.energy:
        info["energy"] = shares.to_dict()
        lines.append("energy shares (largest first): strain | kinetic")
        for i, row in enumerate(info["energy"]["cases"]):
            s = ", ".join(f"{k} {v:.1%}" for k, v in list(row["strain"].items())[:TEXT_GROUPS])
            t = ", ".join(f"{k} {v:.1%}" for k, v in list(row["kinetic"].items())[:TEXT_GROUPS])
            lines.append(f"{i + 1:>6d}  {s or '-'} | {t}")
    if png is not None:
        info["energy_plot"] = str(
            write_safely(png, lambda p: plot_energy_shares(shares, p), "energy plot")
        )
    if args.sources:
        model = modes.model
        cs = compliance_sources(model.layout, model.q, modes.count, model_options=model.options)
        info["sources"] = cs.to_dict()
        lines.append("frequencies (Hz) by source of compliance:")
        for src, f, note in zip(cs.sources, cs.frequencies_hz, cs.notes):
            vals = " ".join(f"{v:.4f}" for v in f if v == v)
            lines.append(f"  {src:30s} {vals or '(' + note + ')'}")
    return "\n".join(lines)


def static_energy_report(args: argparse.Namespace, deflection, info: dict) -> str:
    """``pkm-pin static --energy``: the load case's strain energy shares in ``info`` (and a
    plot); the text to append (may be "")."""
    png = output_path(getattr(args, "energy_plot", None), (".png",), "energy plot file")
    if not (args.energy or png is not None):
        return ""
    from pkm_pin.analysis.energy import deflection_energy, plot_energy_shares

    shares = deflection_energy(deflection)
    info["energy"] = shares.to_dict()
    if png is not None:
        info["energy_plot"] = str(
            write_safely(png, lambda p: plot_energy_shares(shares, p), "energy plot")
        )
    row = info["energy"]["cases"][0]["strain"]
    s = ", ".join(f"{k} {v:.1%}" for k, v in list(row.items())[:TEXT_GROUPS])
    return f"strain energy shares (largest first): {s or '-'}"
