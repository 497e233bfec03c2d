"""What every ``pkm-pin`` command shares: argument types, the model options, loading the robot
and spec of a command line, and the output (a table or one JSON document on stdout).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap
import warnings
from pathlib import Path

from pkm_pin.cli.joint_options import add_joints_option, defaults_note
from pkm_pin.robot.loading import joint_values, load_robot, named_configuration
from pkm_pin.robot.registry import resolve
from pkm_pin.spec.resolve import (
    EMBEDDED,
    MissingMeshWarning,
    robot_and_spec,
    same_named_spec,
    shipped_spec_path,
)

PROG = "pkm-pin"
#: elastic.assembly.MASS_MODELS, elastic.condensation.CONDENSATIONS (equal: tests/test_startup.py)
MASS_CHOICES, CONDENSATION_CHOICES = ("consistent", "lumped"), ("cammarata", "none")
DISP = ("ux", "uy", "uz", "rx", "ry", "rz")
WRENCH = ("Fx", "Fy", "Fz", "Cx", "Cy", "Cz")
DISP_UNITS = ("m", "m", "m", "rad", "rad", "rad")
WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")
COMPLIANCE_UNITS = (
    "[ux uy uz rx ry rz] = C [Fx Fy Fz Cx Cy Cz], world axes, at the frame origin; "
    "C[i][j] in (m or rad)/(N or N m): m/N, m/(N m), rad/N, rad/(N m)"
)
_NAME = re.compile(r"[A-Za-z_][\w.\-]*")

UNITS_EPILOG = """\
units: SI throughout. Lengths m, masses kg, frequencies Hz; forces N, couples N m;
translations m, rotations rad. Displacements and wrenches are [x y z] components in the
world axes of the robot's root, taken at the origin of the named frame. Joint coordinates
q are pinocchio's (rad for revolute, m for prismatic joints; a free-flyer root puts its
position (m) and unit quaternion (x y z w) first). Numbers may be separated by spaces or
commas: --q "0 -1.2 1.5 0 0.7 0", --q 0,-1.2,1.5,0,0.7,0 and --q=-1,0,0,0,0,0 all work.
--q also takes a configuration name (--q home: an SRDF group_state or a pkm:pose) or joint
values by name, the others at the reference posture: --q "elbow_joint=1.5 wrist_1_joint=0"."""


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


def configuration(text: str) -> list[float] | str:
    """Parse ``--q``: numbers (:func:`numbers`), a configuration name (``home``) or
    ``NAME=VALUE`` joint values; names are resolved once the robot is loaded
    (:func:`~pkm_pin.robot.loading.named_configuration`).

    Raises:
        argparse.ArgumentTypeError: Text that is none of the three forms.
    """
    try:
        return numbers(text)
    except argparse.ArgumentTypeError:
        pass
    items = [s for s in re.split(r"[\s,]+", text.strip()) if s]
    single = len(items) == 1 and _NAME.fullmatch(items[0])
    pairs = items and all(
        "=" in s and _NAME.fullmatch(s.partition("=")[0]) and s.partition("=")[2] for s in items
    )
    if not (single or pairs):
        raise argparse.ArgumentTypeError(
            "expected nq numbers, a configuration name (home) or joint values "
            f"'NAME=VALUE NAME=VALUE', got {text!r}"
        )
    return text


def xacro_arg(text: str) -> tuple[str, str]:
    """Parse ``--xacro-arg KEY:=VALUE`` into ``(KEY, VALUE)``."""
    key, sep, value = text.partition(":=")
    if not sep or not _NAME.fullmatch(key.strip()):
        raise argparse.ArgumentTypeError(f"expected KEY:=VALUE, got {text!r}")
    return key.strip(), value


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
    common.add_argument(
        "robot", help=f"robot name (see '{PROG} robots') or path to a .urdf or .xacro file"
    )
    common.add_argument(
        "--spec",
        metavar="PATH",
        help="elastic specification, TOML (E, G in Pa; rho in kg/m^3; sections in "
        "m; joint stiffness in N m/rad or N/m; point masses in kg, kg m^2). "
        "Default: a shipped robot's own TOML, else the embedded defaults (announced on "
        "stderr); 'embedded' selects the embedded defaults for any robot",
    )
    common.add_argument(
        "--q",
        type=configuration,
        metavar="Q",
        help="configuration: the robot's nq joint coordinates (rad or m) separated by spaces "
        "or commas, a configuration name (SRDF group_state or pkm:pose, e.g. home), or joint "
        "values by name (the others at the reference posture). Default: reference posture",
    )
    common.add_argument(
        "--mass",
        choices=MASS_CHOICES,
        default="consistent",
        help="beam mass matrix (default: %(default)s)",
    )
    common.add_argument(
        "--condensation",
        choices=CONDENSATION_CHOICES,
        default="cammarata",
        help="condense joint coordinates and joint nodes (cammarata) or keep "
        "plain finite elements (none) (default: %(default)s)",
    )
    add_base(common)
    add_joints_option(common)
    add_robot_inputs(common)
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


def add_robot_inputs(parser) -> None:
    """The ``--xacro-arg KEY:=VALUE`` and ``--package-dir DIR`` options (both repeatable)."""
    parser.add_argument(
        "--xacro-arg",
        dest="xacro_args",
        action="append",
        type=xacro_arg,
        metavar="KEY:=VALUE",
        help="argument of a .xacro robot file (repeatable); needs pip install 'pkm_pin[xacro]'",
    )
    parser.add_argument(
        "--trust-xacro",
        action="store_true",
        help="expand a .xacro file as xacro does: its ${...} expressions may run any Python and "
        "read any file; without it only arithmetic, reading in its folder and --package-dir",
    )
    parser.add_argument(
        "--package-dir",
        dest="package_dirs",
        action="append",
        metavar="DIR",
        help="folder that resolves package://NAME/... mesh URIs (it holds NAME/; repeatable; "
        "searched before the robot's own folders)",
    )


def robot_of(args, geometry: bool):
    """Load the robot of ``args`` (``robot``, ``base``, ``xacro_args``, ``package_dirs``); a
    floating base is said on stderr. A named ``args.q`` (``home``, ``JOINT=VALUE ...``) is
    replaced by its numbers."""
    dirs = [str(Path(d).expanduser().resolve()) for d in getattr(args, "package_dirs", ()) or ()]
    dirs = tuple(dict.fromkeys(dirs + list(resolve(args.robot)[3]))) if dirs else None
    xargs = dict(getattr(args, "xacro_args", None) or ())
    base = getattr(args, "base", None)
    robot = load_robot(
        args.robot,
        geometry=geometry,
        base=base,
        package_dirs=dirs,
        xacro_args=xargs,
        trust_xacro=getattr(args, "trust_xacro", False),
    )
    if isinstance(getattr(args, "q", None), str):
        args.q = [float(v) for v in named_configuration(robot, args.q)]
    if robot.free_flyer and getattr(args, "base", None) is None:
        print(
            f"{PROG}: note: {robot.name} has a floating base (free flyer: 6 rigid-body zero "
            "modes); --base fixed clamps its root link",
            file=sys.stderr,
        )
    return robot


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

    The spec is :func:`~pkm_pin.spec.resolve.resolve_spec`'s, the API's one rule: ``--spec``
    PATH, ``--spec embedded``, or (none given) a shipped robot's own TOML, else the embedded
    defaults. ``geometry=True`` loads the visual meshes even with a spec (the viewer draws
    them).
    """
    joints = getattr(args, "joints", "locked")
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always", MissingMeshWarning)
        robot, spec = robot_and_spec(
            lambda g: robot_of(args, geometry=g), args.spec, joints=joints, geometry=geometry
        )
    meshless = any(issubclass(w.category, MissingMeshWarning) for w in said)
    for w in said:  # shown as the command's warnings (stderr, and --json's "warnings")
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    own = shipped_spec_path(robot) if args.spec is None else None
    if own is not None:
        print(
            f"{PROG}: note: no --spec given: using the robot's shipped spec {own}", file=sys.stderr
        )
    elif args.spec is None or args.spec == EMBEDDED:
        note = defaults_note(args, robot, meshless, same_named_spec(robot))
        print(f"{PROG}: note: {note}", file=sys.stderr)
    from pkm_pin.elastic.layout import build_layout  # a command's stack loads when it runs

    return robot, spec, build_layout(robot, spec)


def load_model(args: argparse.Namespace, geometry: bool = False) -> tuple[object, dict]:
    """Load the robot and spec of ``args``, build the ElasticModel; also the common JSON fields."""
    robot, spec, layout = load_layout(args, geometry)
    from pkm_pin.elastic.model import build_model

    model = build_model(layout, args.q, mass=args.mass, condensation=args.condensation)
    info = {
        "robot": robot.name,
        "q": [float(v) for v in model.q],
        "joints": joint_values(robot, model.q),
        "n_dofs": int(model.n_dofs),
        "mass": args.mass,
        "condensation": args.condensation,
        "spec": spec.source,
    }
    return model, info


def header(info: dict) -> str:
    q = " ".join(f"{v:.6g}" for v in info["q"])
    return (
        f"robot {info['robot']}  (spec: {info['spec']}; mass {info['mass']}; "
        f"condensation {info['condensation']})\nq = [{q}]\n{info['n_dofs']} degrees of freedom"
    )


def emit(args: argparse.Namespace, data, text: str) -> int:
    """Print ``text``, or with ``--json`` the ``data`` with the command's warnings (``"warnings"``:
    their texts, as on stderr) when it warned."""
    said = getattr(args, "warnings_said", None)
    if args.json and said and isinstance(data, dict):
        data = {**data, "warnings": list(said)}
    print(json.dumps(data, indent=2) if args.json else text)
    return 0
