"""``pkm-pin optimize``: design optimisation of spec parameters with the analytic gradients
(:func:`pkm_pin.design.optimize.optimize`).

Examples::

    pkm-pin optimize ur5 --spec arm.toml \\
        --vary "links.upper_arm_link.section.outer_diameter=0.04..0.12" \\
        --vary "links.forearm_link.section.outer_diameter=0.04..0.12" \\
        --minimize mass --subject-to "f1>=30" --subject-to "compliance(tool0).z<=1e-6" \\
        --poses poses.json --out optimised.toml --history h.json
    pkm-pin optimize ur5 --spec arm.toml --vary "joints.elbow_joint.stiffness=1e5..1e6" \\
        --maximize f1 --subject-to "mass<=12"

Exit status 0 for a feasible optimum, 1 when no design in the ranges meets the constraints
(they are named on stderr; no ``--out`` file is written), 2 for an error.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from pkm_pin.cli.options import PROG, emit, load_layout
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.errors import OptionError
from pkm_pin.files import read_input

METHODS = ("SLSQP", "trust-constr")  # pkm_pin.design.optimize.METHODS (no scipy at start-up)


def register(sub, add) -> None:
    """Add the ``optimize`` sub-command.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser (unused).
        add: ``add(name, func, help)`` (:func:`pkm_pin.cli.options.adder`).
    """
    p = add(
        "optimize",
        cmd_optimize,
        "optimise spec parameters within ranges (scipy SLSQP or trust-constr with the "
        "analytic gradients): minimise the mass (kg) or a compliance, or maximise a "
        "frequency, subject to bounds on frequencies (Hz), compliance entries at a frame "
        "(m/N, rad/(N m)) and the mass at one or several poses; writes the optimised spec "
        "as TOML and the iterations as JSON",
    )
    p.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="PATH=LOW..HIGH",
        help="a parameter path and its range in SI units (repeatable), e.g. "
        "links.upper_arm_link.section.outer_diameter=0.04..0.12 (paths as for sensitivity)",
    )
    goal = p.add_mutually_exclusive_group()
    goal.add_argument(
        "--minimize",
        default="mass",
        metavar="WHAT",
        help="mass (default), -fK (maximise the K-th frequency: write --minimize=-f1) or "
        "compliance(FRAME).x|y|z|rx|ry|rz",
    )
    goal.add_argument(
        "--maximize", metavar="fK", help="maximise a frequency: the same as --minimize=-fK"
    )
    p.add_argument(
        "--subject-to",
        dest="subject_to",
        action="append",
        default=[],
        metavar="CONSTRAINT",
        help="fK>=V or fK<=V (Hz), compliance(FRAME).z<=V (x y z: m/N; rx ry rz: rad/(N m); "
        "or compliance(FRAME)[i,j], 0-based), mass<=V (kg); imposed at every pose (repeatable)",
    )
    p.add_argument(
        "--poses",
        metavar="FILE",
        help="configurations to impose the constraints at: JSON (a list of nq-vectors, or "
        '{"poses": [...]}) or text (one configuration per line, # comments); instead of --q',
    )
    p.add_argument("--method", choices=METHODS, default="SLSQP", help="(default: %(default)s)")
    p.add_argument("--maxiter", type=int, default=200, help="(default: %(default)s)")
    p.add_argument(
        "--tol", type=float, default=1e-10, help="optimiser tolerance, scaled problem (%(default)s)"
    )
    p.add_argument("--out", metavar="PATH.toml", help="write the optimised spec (TOML)")
    p.add_argument("--history", metavar="PATH.json", help="write the iterations (JSON)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def read_poses(path: str) -> list:
    """Configurations from a ``--poses`` file (JSON or text, see ``--help``).

    Raises:
        OptionError: A missing file or one that holds no configuration.
    """
    text = read_input(Path(path).expanduser(), OptionError, "--poses")
    try:
        data = json.loads(text)
    except RecursionError:
        raise OptionError(f"--poses {path!r}: nested too deep for a list of poses") from None
    except json.JSONDecodeError:
        lines = [ln.split("#")[0].strip() for ln in text.splitlines()]
        try:
            data = [[float(v) for v in re.split(r"[\s,]+", ln)] for ln in lines if ln]
        except ValueError as exc:
            raise OptionError(f"--poses {path!r}: not JSON, nor lines of numbers ({exc})") from exc
    if isinstance(data, dict):
        data = data.get("poses")
    ok = isinstance(data, list) and data and all(isinstance(q, list) and q for q in data)
    if not ok or not all(isinstance(v, (int, float)) for q in data for v in q):
        raise OptionError(f"--poses {path!r}: expected a non-empty list of configurations")
    return data


def cmd_optimize(args: argparse.Namespace) -> int:
    """``pkm-pin optimize``: the optimised design, its responses and files."""
    from pkm_pin.design.optimize import optimize
    from pkm_pin.spec.toml_io import dump_spec

    out = output_path(args.out, (".toml",), "--out")
    hist = output_path(args.history, (".json",), "--history")
    if args.poses is not None and args.q is not None:
        raise OptionError("give --q or --poses, not both")
    poses = read_poses(args.poses) if args.poses is not None else None
    robot, spec, layout = load_layout(args)
    if poses is None:
        poses = [args.q]
    r = optimize(
        layout,
        args.vary,
        minimize=args.minimize if args.maximize is None else "-" + args.maximize.strip(),
        subject_to=args.subject_to,
        poses=poses,
        method=args.method,
        mass=args.mass,
        condensation=args.condensation,
        maxiter=args.maxiter,
        tol=args.tol,
        progress=not args.no_progress,
    )
    info = {"robot": robot.name, "spec": spec.source, "mass_model": args.mass}
    info["condensation"] = args.condensation
    info.update({k: v for k, v in r.to_dict().items() if k != "history"})
    if hist is not None:
        text = json.dumps(list(r.history), indent=2)
        info["history_file"] = str(write_safely(hist, lambda p: p.write_text(text), "--history"))
    if out is not None and r.feasible:
        info["out"] = str(write_safely(out, lambda p: dump_spec(r.spec, p), "--out"))
    status = emit(args, info, _table(r, info))
    if not r.feasible:
        print(f"{PROG}: {r.message}", file=sys.stderr)
        return 1
    if not r.success:
        print(f"{PROG}: warning: the written design is {r.verdict}", file=sys.stderr)
    return status


def _table(r, info: dict) -> str:
    lines = [
        f"robot {info['robot']}  (spec: {info['spec']}; mass {info['mass_model']}; "
        f"condensation {info['condensation']})",
        f"verdict: {r.verdict}",
        f"method {r.method} says: {r.message}",
    ]
    lines.append(f"{'parameter':<48s}{'lower':>11s}{'start':>11s}{'optimum':>11s}{'upper':>11s}")
    for p, lo, x0, x, hi in zip(r.parameters, r.lower, r.initial, r.values, r.upper):
        lines.append(f"{p:<48s}{lo:11.5g}{x0:11.5g}{x:11.6g}{hi:11.5g}")
    lines.append(
        f"objective {r.objective}: {r.initial_objective:.6g} -> {r.objective_value:.6g} "
        f"(mass {r.mass:.6g} kg)"
    )
    for c, vals, m in zip(r.constraints, r.constraint_values, r.margins):
        v = ", ".join(f"{x:.6g}" for x in vals)
        lines.append(f"  {c:<40s} value {v}  (scaled margin {min(m):.3g})")
    f = " ".join(f"{x:.4f}" for x in r.frequencies_hz[0]) if r.frequencies_hz.size else "-"
    lines.append(f"frequencies at pose 1 (Hz): {f}")
    lines.append(
        f"{r.iterations} iterations, {r.evaluations} designs built, KKT residual "
        f"{r.kkt_residual:.2e} (scaled)"
    )
    for key in ("out", "history_file"):
        if key in info:
            lines.append(f"written: {info[key]}")
    return "\n".join(lines)
