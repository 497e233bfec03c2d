"""``pkm-pin update``: fit spec parameters to measured natural frequencies (model updating).

Examples::

    pkm-pin update ur5 --spec arm.toml --param links.upper_arm_link.section.outer_diameter \\
        --param joints.elbow_joint.stiffness --measured "46.8 51.4 96.8 116.5" --out fitted.toml
    pkm-pin update schoenflies_3t1r --param defaults.material.E,defaults.material.G \\
        --measured "2.92 7.06 11.28" --bound defaults.material.E,defaults.material.G=1e9..1e11
"""

from __future__ import annotations

import argparse

from pkm_pin.cli.options import emit, header, load_layout, numbers
from pkm_pin.cli.outputs import output_path, write_safely


def bound(text: str) -> tuple[str, float, float]:
    """Parse ``--bound PARAM=LO..HI`` (SI units of the parameter)."""
    name, _, rng = text.rpartition("=")
    lo, sep, hi = rng.partition("..")
    try:
        values = float(lo), float(hi)
    except ValueError:
        values = ()
    if not name or not sep or len(values) != 2 or not values[0] < values[1]:
        raise argparse.ArgumentTypeError(f"expected PARAM=LO..HI with LO < HI, got {text!r}")
    return name, *values


def register(sub, add) -> None:
    """Add the ``update`` sub-command.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser (unused).
        add: ``add(name, func, help)`` (:func:`pkm_pin.cli.options.adder`).
    """
    p = add(
        "update",
        cmd_update,
        "model updating: fit spec parameters to measured natural frequencies (least squares "
        "on relative residuals with the analytic Jacobian; measurements paired with the "
        "elastic modes by frequency order); reports residuals, standard deviations and "
        "correlations, and refuses parameters the measurements cannot tell apart",
    )
    p.add_argument(
        "--param",
        dest="params",
        action="append",
        required=True,
        metavar="PATH[,PATH...]",
        help="a TOML key path of the spec to fit (repeatable; see 'pkm-pin sensitivity'); "
        "paths joined by commas are scaled by one factor (e.g. four equal legs, or E,G of "
        "one material: Poisson's ratio held)",
    )
    p.add_argument(
        "--measured",
        type=numbers,
        required=True,
        metavar="F",
        help="measured natural frequencies (Hz), lowest first: the i-th is paired with the "
        "i-th elastic mode (or the --modes given)",
    )
    p.add_argument("--modes", type=numbers, metavar="N", help="elastic mode numbers (1-based)")
    p.add_argument("--weights", type=numbers, metavar="W", help="weights of the relative residuals")
    p.add_argument(
        "--sigma",
        type=float,
        help="standard deviation of the relative frequency errors (e.g. 0.01); default: "
        "estimated from the residuals",
    )
    p.add_argument(
        "--bound",
        dest="bounds",
        action="append",
        type=bound,
        metavar="PARAM=LO..HI",
        help="bounds of one parameter (SI units; repeatable); default a factor 10 around the start",
    )
    p.add_argument("--out", metavar="PATH", help="write the fitted spec to this TOML file")


def cmd_update(args: argparse.Namespace) -> int:
    """``pkm-pin update``: the fit, a table or JSON, optionally the fitted spec."""
    out = output_path(args.out, (".toml",), "--out")
    robot, spec, layout = load_layout(args)
    from pkm_pin.design.updating import fit_parameters
    from pkm_pin.errors import OptionError
    from pkm_pin.spec.toml_io import dump_spec

    if args.modes is not None and any(m != int(m) for m in args.modes):
        raise OptionError(f"--modes takes whole mode numbers (1-based), got {args.modes}")
    modes = None if args.modes is None else [int(m) for m in args.modes]
    bounds = None if not args.bounds else {n: (lo, hi) for n, lo, hi in args.bounds}
    r = fit_parameters(
        layout,
        spec,
        args.params,
        args.measured,
        q=args.q,
        weights=args.weights,
        bounds=bounds,
        modes=modes,
        sigma=args.sigma,
        mass=args.mass,
        condensation=args.condensation,
    )
    q = [float(v) for v in (robot.q0 if args.q is None else args.q)]
    info = {"robot": robot.name, "q": q, "mass": args.mass}
    info.update(condensation=args.condensation, spec=spec.source, **r.to_dict())
    if out is not None:
        info["out"] = str(write_safely(out, lambda p: dump_spec(r.spec, p), "fitted spec"))
    lines = [
        header({**info, "n_dofs": 0}).rsplit("\n", 1)[0],
        "parameters (start -> fitted +- 1 std):",
    ]
    for j, name in enumerate(r.parameters):
        rel = 100 * r.std[j] / r.values[j]
        flag = "  (at a bound)" if r.at_bound[j] else ""
        lines.append(
            f"  p{j + 1} = {name}: {r.initial[j]:.6g} -> {r.values[j]:.6g} "
            f"+- {r.std[j]:.3g} ({rel:.3g} %){flag}"
        )
    lines.append(
        f"{'mode':>6s}{'measured':>12s}{'start':>12s}{'fitted':>12s}{'res Hz':>10s}{'res %':>10s}"
    )
    for i, m in enumerate(r.modes):
        lines.append(
            f"{m:>6d}{r.measured_hz[i]:12.4f}{r.initial_hz[i]:12.4f}{r.model_hz[i]:12.4f}"
            f"{r.residuals_hz[i]:10.3g}{r.residuals_percent[i]:10.3g}"
        )
    status = "converged" if r.converged else "NOT converged"
    lines.append(
        f"rms {r.rms_percent:.4g} %; {status} after {r.iterations} iterations "
        f"({r.evaluations} model evaluations); condition number {r.condition:.3g}"
    )
    if len(r.parameters) > 1:
        lines.append(
            "correlations: "
            + "; ".join(" ".join(f"{c:+.3f}" for c in row) for row in r.correlation)
        )
    if out is not None:
        lines.append(f"fitted spec written to {info['out']}")
    return emit(args, info, "\n".join(lines))
