"""``pkm-pin sensitivity``: analytic derivatives of the natural frequencies (and of the
Cartesian compliance at a frame) w.r.t. spec parameters named by their TOML key paths.

Examples::

    pkm-pin sensitivity ur5 --spec arm.toml --param links.upper_arm_link.section.outer_diameter \\
        --param joints.elbow_joint.stiffness --count 10 --json
    pkm-pin sensitivity schoenflies_3t1r --param defaults.material.E --frame platform
"""

from __future__ import annotations

import argparse

from pkm_pin.cli.elastic import add_count_option
from pkm_pin.cli.options import emit, header, load_model


def register(sub, add) -> None:
    """Add the ``sensitivity`` sub-command.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser (unused).
        add: ``add(name, func, help)`` (:func:`pkm_pin.cli.options.adder`).
    """
    p = add(
        "sensitivity",
        cmd_sensitivity,
        "analytic derivatives of the lowest natural frequencies (Hz per unit of each "
        "parameter: per m, Pa, kg/m^3, N m/rad, kg) w.r.t. spec parameters, element count "
        "held fixed; optionally of the 6x6 compliance at a frame",
    )
    p.add_argument(
        "--param",
        dest="params",
        action="append",
        required=True,
        metavar="PATH",
        help="a TOML key path of the spec (repeatable): links.<link>.section.<key>, "
        "links.<link>.material.<E|G|nu|rho>, defaults.section.<key>, "
        "defaults.material.<E|G|nu|rho>, materials.<name>.<E|G|nu|rho> (every link of that "
        "material), joints.<joint>.stiffness, joints.<joint>.mass, masses.<i>.mass; E holds "
        "nu for a material given by nu (the presets), G for one given by G",
    )
    add_count_option(p)
    p.add_argument(
        "--frame",
        help="also the derivatives of the 6x6 compliance at this frame (units of C per unit "
        "of each parameter)",
    )


def held_quantities(spec, paths) -> dict:
    """Per material ``E`` path, the quantity its change holds (``"nu"`` or ``"G"``)."""
    from pkm_pin.spec.params import held_by, named_material, parse_path

    out = {}
    for path in paths:
        p = parse_path(path)
        if p.group != "material" or p.key != "E":
            continue
        if p.table == "materials":
            m = named_material(spec, p)
        else:
            m = (spec.defaults if p.table == "defaults" else spec.link(p.name)).material
        out[path] = held_by(m)
    return out


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """``pkm-pin sensitivity``: df/dp per mode and parameter."""
    from pkm_pin.design.sensitivity import compliance_sensitivity, frequency_sensitivity

    model, info = load_model(args)
    s = frequency_sensitivity(model, args.params, args.count)
    info.update(count=int(s.frequencies_hz.size), **s.to_dict())
    info["held"] = held_quantities(model.layout.spec, args.params)  # what each change holds
    if args.frame is not None:
        cs = compliance_sensitivity(model, args.frame, args.params)
        info.update(
            frame=args.frame,
            compliance=cs.compliance.tolist(),
            d_compliance=cs.d_compliance.tolist(),
        )
    lines = [header(info), "parameters:"]
    lines += [f"  p{j + 1} = {p} = {v:.6g}" for j, (p, v) in enumerate(zip(s.parameters, s.values))]
    cols = "".join(f"{'df/dp' + str(j + 1):>14s}{'(p/f)df/dp':>12s}" for j in range(len(s.values)))
    lines.append(f"{'mode':>6s}{'f (Hz)':>14s}{cols}")
    rel = s.relative()
    for i, f in enumerate(s.frequencies_hz):
        vals = "".join(f"{d:14.6g}{r:12.4g}" for d, r in zip(s.d_frequencies_hz[i], rel[i]))
        lines.append(f"{i + 1:>6d}{f:14.6f}{vals}")
    if s.clusters:
        groups = "; ".join(",".join(str(i + 1) for i in c) for c in s.clusters)
        lines.append(
            f"repeated frequencies (modes {groups}): their derivatives are the cluster's, "
            "ascending, for an increase of the parameter"
        )
    if args.frame is not None:
        lines.append(f"compliance derivatives at {args.frame}: see --json (d_compliance)")
    return emit(args, info, "\n".join(lines))
