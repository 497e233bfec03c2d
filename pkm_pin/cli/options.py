"""What every ``pkm-pin`` command shares: argument types, the model options, loading the robot
and spec of a command line, and the output (a table or one JSON document on stdout).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import textwrap
from pathlib import Path

from pkm_pin.elastic.assembly import MASS_MODELS
from pkm_pin.elastic.condensation import CONDENSATIONS
from pkm_pin.elastic.layout import build_layout
from pkm_pin.elastic.model import ElasticModel, build_model
from pkm_pin.errors import OptionError
from pkm_pin.robot.loading import load_robot
from pkm_pin.spec.defaults import default_spec
from pkm_pin.spec.resolve import shipped_spec_path
from pkm_pin.spec.toml_io import load_spec

PROG = "pkm-pin"
DISP = ("ux", "uy", "uz", "rx", "ry", "rz")
WRENCH = ("Fx", "Fy", "Fz", "Cx", "Cy", "Cz")
DISP_UNITS = ("m", "m", "m", "rad", "rad", "rad")
WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")
COMPLIANCE_UNITS = (
    "[ux uy uz rx ry rz] = C [Fx Fy Fz Cx Cy Cz], world axes, at the frame origin; "
    "C[i][j] in (m or rad)/(N or N m): m/N, m/(N m), rad/N, rad/(N m)"
)
DEFAULT_NOTE = (
    "no --spec given: using the embedded default spec (aluminium tubes sized from the "
    "collision geometry, URDF link masses, all joints locked)"
)
_VECTOR_OPTIONS = ("--q", "--wrench")
_NUMBERS = re.compile(r"-\.?[0-9][0-9.eE+\-,\s]*")

UNITS_EPILOG = """\
units: SI throughout. Lengths m, masses kg, frequencies Hz; forces N, couples N m;
translations m, rotations rad. Displacements and wrenches are [x y z] components in the
world axes of the robot's root, taken at the origin of the named frame. Joint coordinates
q are pinocchio's (rad for revolute, m for prismatic joints; a free-flyer root puts its
position (m) and unit quaternion (x y z w) first). Numbers may be separated by spaces or
commas: --q "0 -1.2 1.5 0 0.7 0", --q 0,-1.2,1.5,0,0.7,0 and --q=-1,0,0,0,0,0 all work."""


def numbers(text: str) -> list[float]:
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
            f"expected finite numbers separated by spaces or commas, got {text!r}"
        )
    return values


def wrench(text: str) -> list[float]:
    """Parse a wrench ``"Fx Fy Fz Cx Cy Cz"`` (N, N m): exactly 6 finite numbers."""
    values = numbers(text)
    if len(values) != 6:
        raise argparse.ArgumentTypeError(
            f"a wrench is 6 numbers 'Fx Fy Fz Cx Cy Cz' (N, N m), got {len(values)} in {text!r}"
        )
    return values


def count(text: str) -> int:
    """Parse a mode count: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


def positive(kind=float):
    """Argparse type: a finite number > 0 of ``kind`` (float or int)."""

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            v = None
        if v is None or not math.isfinite(v) or v <= 0:
            raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
        return v

    return parse


def duration(text: str) -> float:
    """Argparse type: a duration >= 0 (s)."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a duration >= 0 s, got {text!r}")
    return v


def model_options() -> argparse.ArgumentParser:
    """The parent parser of every command that builds an elastic model (robot, spec, q, ...)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("robot", help=f"robot name (see '{PROG} robots') or path to a .urdf file")
    common.add_argument(
        "--spec",
        metavar="PATH",
        help="elastic specification, TOML (E, G in Pa; rho in kg/m^3; sections in "
        "m; joint stiffness in N m/rad or N/m; point masses in kg, kg m^2). "
        "Default: embedded defaults, announced on stderr",
    )
    common.add_argument(
        "--q",
        type=numbers,
        metavar='"Q1 Q2 ..."',
        help="configuration, the robot's nq joint coordinates (rad or m) "
        "separated by spaces or commas. Default: reference posture",
    )
    common.add_argument(
        "--mass",
        choices=MASS_MODELS,
        default="consistent",
        help="beam mass matrix (default: %(default)s)",
    )
    common.add_argument(
        "--condensation",
        choices=CONDENSATIONS,
        default="cammarata",
        help="condense joint coordinates and joint nodes (cammarata) or keep "
        "plain finite elements (none) (default: %(default)s)",
    )
    add_base(common)
    common.add_argument(
        "--json", action="store_true", help="print one JSON document on stdout instead of a table"
    )

    return common


def add_base(parser) -> None:
    """The ``--base fixed|free`` option (the robot's own default when not given)."""
    parser.add_argument(
        "--base",
        choices=("fixed", "free"),
        help="root link clamped to the world (fixed) or floating (free: a free-flyer root, 6 "
        "rigid-body zero modes); default: the robot's own (free for floating robots such as "
        "talos, by name or by path), said on stderr",
    )


def robot_of(args, geometry: bool):
    """Load the robot of ``args`` (``robot``, ``base``); a floating base is said on stderr."""
    robot = load_robot(args.robot, geometry=geometry, base=getattr(args, "base", None))
    if robot.free_flyer and getattr(args, "base", None) is None:
        print(
            f"{PROG}: note: {robot.name} has a floating base (free flyer: 6 rigid-body zero "
            "modes); --base fixed clamps its root link",
            file=sys.stderr,
        )
    return robot


def write_safely(path: Path, write, what: str) -> Path:
    """``write(path)``; if that fails late (disk full, folder removed), the results are not lost:
    they are written to the temporary folder instead, and stderr says where.

    Returns:
        The path actually written.
    """
    try:
        write(path)
        return path
    except OSError as exc:
        import tempfile

        fallback = Path(tempfile.mkdtemp(prefix="pkm_pin_")) / path.name
        write(fallback)
        print(
            f"{PROG}: warning: could not write {what} {str(path)!r} ({exc.strerror or exc}); "
            f"written to {fallback} instead",
            file=sys.stderr,
        )
        return fallback


def adder(sub, common):
    """``add(name, func, help)``: a sub-command with the model options and the units epilog."""
    raw = argparse.RawDescriptionHelpFormatter

    def add(name, func, helptext):
        p = sub.add_parser(
            name,
            parents=[common],
            help=helptext,
            description=textwrap.fill(helptext, 78),
            formatter_class=raw,
            epilog=UNITS_EPILOG,
        )
        p.set_defaults(func=func)
        return p

    return add


def load_layout(args: argparse.Namespace, geometry: bool = False):
    """The robot, spec and layout of ``args`` (``robot``, ``spec``); notes on stderr.

    ``geometry=True`` loads the visual meshes even with a spec (the viewer draws them).
    """
    if args.spec is None:
        robot = robot_of(args, geometry=True)  # the defaults size tubes from geometry
        own = shipped_spec_path(robot)  # a shipped robot's TOML beside its URDF, as the API does
        if own is not None:
            spec = load_spec(own)
            print(
                f"{PROG}: note: no --spec given: using the robot's shipped spec {own}",
                file=sys.stderr,
            )
        else:
            spec = default_spec(robot)
            print(f"{PROG}: note: {DEFAULT_NOTE}", file=sys.stderr)
    else:
        spec = load_spec(args.spec)
        robot = robot_of(args, geometry=geometry)
    return robot, spec, build_layout(robot, spec)


def load_model(args: argparse.Namespace, geometry: bool = False) -> tuple[ElasticModel, dict]:
    """Load the robot and spec of ``args`` and build the model; also the common JSON fields."""
    robot, spec, layout = load_layout(args, geometry)
    model = build_model(layout, args.q, mass=args.mass, condensation=args.condensation)
    info = {
        "robot": robot.name,
        "q": [float(v) for v in model.q],
        "n_dofs": int(model.n_dofs),
        "mass": args.mass,
        "condensation": args.condensation,
        "spec": spec.source,
    }
    return model, info


def output_path(text: str | None, suffixes: tuple[str, ...], what: str):
    """An output path checked before the work starts: its folder exists and is writable and
    its extension is one of ``suffixes``; None passes through.

    Raises:
        OptionError: Naming the path and what is wrong.
    """
    if text is None:
        return None
    path = Path(text).expanduser()
    folder = path.parent if str(path.parent) else Path(".")
    if path.suffix.lower() not in suffixes:
        raise OptionError(f"{what} {text!r}: the file must end in {' or '.join(suffixes)}")
    if not folder.is_dir():
        raise OptionError(f"{what} {text!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise OptionError(f"{what} {text!r}: folder {str(folder)!r} is not writable")
    return path


def header(info: dict) -> str:
    q = " ".join(f"{v:.6g}" for v in info["q"])
    return (
        f"robot {info['robot']}  (spec: {info['spec']}; mass {info['mass']}; "
        f"condensation {info['condensation']})\nq = [{q}]\n{info['n_dofs']} degrees of freedom"
    )


def emit(args: argparse.Namespace, data, text: str) -> int:
    print(json.dumps(data, indent=2) if args.json else text)
    return 0


def join_negative_vectors(argv: list[str]) -> list[str]:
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
