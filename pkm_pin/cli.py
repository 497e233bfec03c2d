"""Command-line interface ``pkm-pin``: modes, static deflection and compliance of a robot.

Examples::

    pkm-pin robots
    pkm-pin modes ur5
    pkm-pin modes ur5 --spec my_arm.toml --q "0 -1.2 1.5 0 0.7 0" --count 10 --json
    pkm-pin static ur5 --spec my_arm.toml --frame tool0 --wrench "0 0 -100 0 0 0" --json
    pkm-pin compliance ur5 --frame tool0
    pkm-pin animate ur5 --mode 1                     # meshcat URL; serves until Ctrl-C
    pkm-pin animate ur5 --modes 1-6 --html modes.html
    pkm-pin animate ur5 --static tool0 --wrench "0 0 -100 0 0 0"

Results go to stdout (a table, or one JSON document with ``--json``); notes and errors go to
stderr. Every :class:`~pkm_pin.errors.PkmPinError` and every usage error exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap

import numpy as np

from . import __version__
from .api import shipped_spec_path
from .defaults import default_spec
from .errors import PkmPinError
from .layout import build_layout
from .model import ElasticModel, build_model
from .modes import compute_modes
from .robot import available_robots, load_robot
from .spec_toml import load_spec
from .statics import compliance, static_deflection

PROG = "pkm-pin"
DISP = ("ux", "uy", "uz", "rx", "ry", "rz")
WRENCH = ("Fx", "Fy", "Fz", "Cx", "Cy", "Cz")
DISP_UNITS = ("m", "m", "m", "rad", "rad", "rad")
WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")
COMPLIANCE_UNITS = ("[ux uy uz rx ry rz] = C [Fx Fy Fz Cx Cy Cz], world axes, at the frame origin; "
                    "C[i][j] in (m or rad)/(N or N m): m/N, m/(N m), rad/N, rad/(N m)")
DEFAULT_NOTE = ("no --spec given: using the embedded default spec (aluminium tubes sized from the "
                "collision geometry, URDF link masses, all joints locked)")
_VECTOR_OPTIONS = ("--q", "--wrench")
_NUMBERS = re.compile(r"-\.?[0-9][0-9.eE+\-,\s]*")

UNITS_EPILOG = """\
units: SI throughout. Lengths m, masses kg, frequencies Hz; forces N, couples N m;
translations m, rotations rad. Displacements and wrenches are [x y z] components in the
world axes of the robot's root, taken at the origin of the named frame. Joint coordinates
q are pinocchio's (rad for revolute, m for prismatic joints; a free-flyer root puts its
position (m) and unit quaternion (x y z w) first). Numbers may be separated by spaces or
commas: --q "0 -1.2 1.5 0 0.7 0", --q 0,-1.2,1.5,0,0.7,0 and --q=-1,0,0,0,0,0 all work."""


def _numbers(text: str) -> list[float]:
    """Parse a space- or comma-separated list of finite numbers (argparse ``type``).

    Args:
        text: e.g. ``"0 -1.2 1.5"`` or ``"0,-1.2,1.5"``.

    Returns:
        The numbers as floats.

    Raises:
        argparse.ArgumentTypeError: For an empty list, a non-number or a non-finite number.
    """
    items = [s for s in re.split(r"[\s,]+", text.strip()) if s]
    try:
        values = [float(s) for s in items]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected finite numbers separated by spaces or commas, got {text!r}")
    return values


def _wrench(text: str) -> list[float]:
    """Parse a wrench ``"Fx Fy Fz Cx Cy Cz"`` (N, N m): exactly 6 finite numbers."""
    values = _numbers(text)
    if len(values) != 6:
        raise argparse.ArgumentTypeError(
            f"a wrench is 6 numbers 'Fx Fy Fz Cx Cy Cz' (N, N m), got {len(values)} in {text!r}")
    return values


def _count(text: str) -> int:
    """Parse a mode count: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pkm-pin`` (one sub-command per action)."""
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog=PROG, formatter_class=raw, epilog=UNITS_EPILOG,
        description="Elastic beam models of robots on Pinocchio: natural frequencies, static "
                    "deflection and 6x6 Cartesian compliance.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("robot", help=f"robot name (see '{PROG} robots') or path to a .urdf file")
    common.add_argument("--spec", metavar="PATH",
                        help="elastic specification, TOML (E, G in Pa; rho in kg/m^3; sections in "
                             "m; joint stiffness in N m/rad or N/m; point masses in kg, kg m^2). "
                             "Default: embedded defaults, announced on stderr")
    common.add_argument("--q", type=_numbers, metavar='"Q1 Q2 ..."',
                        help="configuration, the robot's nq joint coordinates (rad or m) "
                             "separated by spaces or commas. Default: reference posture")
    common.add_argument("--mass", choices=("consistent", "lumped"), default="consistent",
                        help="beam mass matrix (default: %(default)s)")
    common.add_argument("--condensation", choices=("cammarata", "none"), default="cammarata",
                        help="condense joint coordinates and joint nodes (cammarata) or keep "
                             "plain finite elements (none) (default: %(default)s)")
    common.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout instead of a table")

    def add(name, func, helptext):
        p = sub.add_parser(name, parents=[common], help=helptext, description=textwrap.fill(helptext, 78),
                           formatter_class=raw, epilog=UNITS_EPILOG)
        p.set_defaults(func=func)
        return p

    p = add("modes", cmd_modes, "lowest natural frequencies (Hz) of the elastic model at q")
    p.add_argument("--count", type=_count, default=10, metavar="N",
                   help="number of modes (default: %(default)s; clipped to the number of DOFs)")
    p = add("static", cmd_static, "static deflection of a frame under a wrench applied at it: "
                                  "[ux uy uz] (m) and [rx ry rz] (rad), world axes")
    p.add_argument("--frame", required=True, help="pinocchio frame name (e.g. tool0)")
    p.add_argument("--wrench", required=True, type=_wrench, metavar='"Fx Fy Fz Cx Cy Cz"',
                   help="force (N) and couple (N m) at the frame origin, world axes")
    p = add("compliance", cmd_compliance, "6x6 Cartesian compliance C at a frame: "
                                          "[u; r] = C [F; C] (m/N, m/(N m), rad/N, rad/(N m))")
    p.add_argument("--frame", required=True, help="pinocchio frame name (e.g. tool0)")
    from . import cli_pkm, cli_view  # the PKM and viewer commands (imported lazily: no cycle)

    cli_view.register(add)
    cli_pkm.register(sub, add, _numbers, _emit)
    p = sub.add_parser("robots", help="names of the robots that can be loaded",
                       description="names of the robots that can be loaded (besides any .urdf "
                                   "path)")
    p.add_argument("--json", action="store_true", help="print a JSON list")
    p.set_defaults(func=cmd_robots)
    return parser


def _model(args: argparse.Namespace, geometry: bool = False) -> tuple[ElasticModel, dict]:
    """Load the robot and spec of ``args`` and build the model; also the common JSON fields.

    ``geometry=True`` loads the visual meshes even with a spec (the viewer draws them).
    """
    if args.spec is None:
        robot = load_robot(args.robot, geometry=True)  # the defaults size tubes from geometry
        own = shipped_spec_path(robot)  # a shipped robot's TOML beside its URDF, as the API does
        if own is not None:
            spec = load_spec(own)
            print(f"{PROG}: note: no --spec given: using the robot's shipped spec {own}", file=sys.stderr)
        else:
            spec = default_spec(robot)
            print(f"{PROG}: note: {DEFAULT_NOTE}", file=sys.stderr)
    else:
        spec = load_spec(args.spec)
        robot = load_robot(args.robot, geometry=geometry)
    model = build_model(build_layout(robot, spec), args.q, mass=args.mass,
                        condensation=args.condensation)
    info = {"robot": robot.name, "q": [float(v) for v in model.q], "n_dofs": int(model.n_dofs),
            "mass": args.mass, "condensation": args.condensation, "spec": spec.source}
    return model, info


def _header(info: dict) -> str:
    q = " ".join(f"{v:.6g}" for v in info["q"])
    return (f"robot {info['robot']}  (spec: {info['spec']}; mass {info['mass']}; "
            f"condensation {info['condensation']})\nq = [{q}]\n{info['n_dofs']} degrees of freedom")


def _emit(args: argparse.Namespace, data, text: str) -> int:
    print(json.dumps(data, indent=2) if args.json else text)
    return 0


def cmd_modes(args: argparse.Namespace) -> int:
    """``pkm-pin modes``: the lowest natural frequencies (Hz)."""
    model, info = _model(args)
    modes = compute_modes(model, args.count)
    f = [float(v) for v in modes.frequencies_hz]
    info.update(count=len(f), frequencies_hz=f, n_zero=int(modes.n_zero), solver=modes.solver)
    rows = [f"{i:>6d}  {v:16.4f}" + ("  (zero mode: mechanism or rigid body)" if v == 0 else "")
            for i, v in enumerate(f, 1)]
    text = "\n".join([_header(info), f"{len(f)} lowest modes ({modes.n_zero} zero):",
                      f"{'mode':>6s}  {'frequency (Hz)':>16s}", *rows])
    return _emit(args, info, text)


def cmd_static(args: argparse.Namespace) -> int:
    """``pkm-pin static``: deflection of a frame under a wrench applied at that frame."""
    model, info = _model(args)
    d = static_deflection(model, [(args.frame, args.wrench)])
    u = [float(v) for v in d.displacement(args.frame)]
    info.update(frame=args.frame, wrench=list(args.wrench), displacement=u,
                energy_j=float(d.energy()),
                units={"wrench": list(WRENCH_UNITS), "displacement": list(DISP_UNITS),
                       "axes": "world", "energy_j": "J"})
    w = args.wrench
    lines = [_header(info),
             f"wrench at {args.frame} (world axes): F = [{' '.join(f'{v:g}' for v in w[:3])}] N,"
             f" C = [{' '.join(f'{v:g}' for v in w[3:])}] N m",
             f"displacement of {args.frame} (world axes):"]
    lines += [f"  {n}  {v:+.6e} {unit}" for n, v, unit in zip(DISP, u, DISP_UNITS)]
    lines += [f"  |u| = {np.linalg.norm(u[:3]):.6e} m   |r| = {np.linalg.norm(u[3:]):.6e} rad",
              f"  strain energy {info['energy_j']:.6e} J"]
    return _emit(args, info, "\n".join(lines))


def cmd_compliance(args: argparse.Namespace) -> int:
    """``pkm-pin compliance``: the 6x6 Cartesian compliance at a frame."""
    model, info = _model(args)
    C = compliance(model, args.frame)
    info.update(frame=args.frame, compliance=[[float(v) for v in row] for row in C],
                units=COMPLIANCE_UNITS, rows=list(DISP), columns=list(WRENCH))
    lines = [_header(info), f"compliance at {args.frame} ({COMPLIANCE_UNITS}):",
             "      " + "".join(f"{c:>13s}" for c in WRENCH)]
    lines += [f"  {r:>3s} " + "".join(f"{v:13.4e}" for v in row) for r, row in zip(DISP, C)]
    return _emit(args, info, "\n".join(lines))


def cmd_robots(args: argparse.Namespace) -> int:
    """``pkm-pin robots``: the robot names :func:`~pkm_pin.robot.load_robot` accepts."""
    names = available_robots()
    return _emit(args, names, "\n".join(names))


def _join_negative_vectors(argv: list[str]) -> list[str]:
    """Turn ``--q -1,0`` into ``--q=-1,0`` (argparse would read ``-1,0`` as an option)."""
    out: list[str] = []
    it = iter(argv)
    for a in it:
        if a in _VECTOR_OPTIONS:
            nxt = next(it, None)
            if nxt is not None and _NUMBERS.fullmatch(nxt):
                out.append(f"{a}={nxt}")
                continue
            out.extend([a] if nxt is None else [a, nxt])
        else:
            out.append(a)
    return out


def main(argv: list[str] | None = None) -> int:
    """Run ``pkm-pin`` with ``argv`` (default ``sys.argv[1:]``).

    Args:
        argv: Command-line arguments, without the program name.

    Returns:
        The exit status: 0 on success, 2 for a usage error or any
        :class:`~pkm_pin.errors.PkmPinError` (reported as ``pkm-pin: error: ...`` on stderr).
    """
    argv = _join_negative_vectors(sys.argv[1:] if argv is None else list(argv))
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help / --version (0) or a usage error (2)
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 2
    try:
        return args.func(args)
    except PkmPinError as exc:
        notes = "; ".join(getattr(exc, "__notes__", ()))
        print(f"{PROG}: error: {exc}" + (f" ({notes})" if notes else ""), file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into head
        sys.stderr.close()
        return 0
