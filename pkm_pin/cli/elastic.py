"""``pkm-pin modes``, ``static``, ``compliance`` and ``robots``: the elastic model at one pose.

Examples::

    pkm-pin robots
    pkm-pin modes ur5 --spec my_arm.toml --q "0 -1.2 1.5 0 0.7 0" --count 10 --json
    pkm-pin static ur5 --spec my_arm.toml --frame tool0 --wrench "0 0 -100 0 0 0" --json
    pkm-pin compliance ur5 --frame tool0
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from pkm_pin.cli.energy import add_energy_options, energy_report, static_energy_report
from pkm_pin.cli.options import (
    COMPLIANCE_UNITS,
    DISP,
    DISP_UNITS,
    PROG,
    WRENCH,
    WRENCH_UNITS,
    count,
    emit,
    header,
    load_model,
    wrench,
)
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.cli.stress import add_stress_option, static_stress
from pkm_pin.errors import OptionError, PkmPinError
from pkm_pin.robot.loading import load_robot
from pkm_pin.robot.registry import available_robots, shipped_robots, unnamed_erd_urdfs


def add_count_option(p) -> None:
    """``--count N``: the number of modes (default 10)."""
    p.add_argument(
        "--count",
        type=count,
        default=10,
        metavar="N",
        help="number of modes (default: %(default)s; clipped to the number of DOFs)",
    )


def register(sub, add) -> None:
    """Add the ``modes``, ``static``, ``compliance`` and ``robots`` sub-commands.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser.
        add: ``add(name, func, help)``, a sub-command with the model options
            (:func:`pkm_pin.cli.options.adder`).
    """
    p = add("modes", cmd_modes, "lowest natural frequencies (Hz) of the elastic model at q")
    add_count_option(p)
    p.add_argument(
        "--participation",
        action="store_true",
        help="add the modal masses, participation factors and effective masses per base "
        "direction (x y z in kg, rx ry rz about the base origin in kg m^2) and the dominant "
        "body or joint of each mode (kinetic and strain energy)",
    )
    p.add_argument(
        "--npz",
        metavar="PATH",
        help="write frequencies (Hz), M-normalised shapes (coordinates and nodes), labels, "
        "node positions (m) and the modal quantities to a numpy .npz archive",
    )
    p.add_argument(
        "--plot",
        metavar="PATH",
        help="draw the first (up to 4) mode shapes, three views, to a PNG",
    )
    add_energy_options(p)
    p = add(
        "static",
        cmd_static,
        "static deflection of a frame under a wrench applied at it: "
        "[ux uy uz] (m) and [rx ry rz] (rad), world axes",
    )
    p.add_argument("--frame", required=True, help="pinocchio frame name (e.g. tool0)")
    p.add_argument(
        "--wrench",
        type=wrench,
        metavar='"Fx Fy Fz Cx Cy Cz"',
        help="force (N) and couple (N m) at the frame origin, world axes",
    )
    p.add_argument(
        "--gravity",
        action="store_true",
        help="add the self-weight (gravity -9.81 m/s^2 along z; consistent beam loads)",
    )
    add_stress_option(p)
    add_energy_options(p, static=True)
    p = add(
        "compliance",
        cmd_compliance,
        "6x6 Cartesian compliance C at a frame: [u; r] = C [F; C] (m/N, m/(N m), rad/N, rad/(N m))",
    )
    p.add_argument("--frame", required=True, help="pinocchio frame name (e.g. tool0)")
    p = sub.add_parser(
        "robots",
        help="the robots that load by name: movable joints, base, shipped PKM",
        description="the robots that load by name (besides any .urdf path): for each, the "
        "number of movable joints (a free-flyer root not counted), the base (fixed, or free: "
        "a free-flyer root joint) and whether it is a shipped PKM (closed loops)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print a JSON object: name -> {joints, base, pkm, source}",
    )
    p.set_defaults(func=cmd_robots)


def cmd_modes(args: argparse.Namespace) -> int:
    """``pkm-pin modes``: the lowest natural frequencies (Hz)."""
    npz = output_path(args.npz, (".npz",), "modes file")
    png = output_path(args.plot, (".png",), "plot file")
    from pkm_pin.analysis.modal import compute_modes  # each command imports its own stack

    model, info = load_model(args)
    modes = compute_modes(model, args.count)
    f = [float(v) for v in modes.frequencies_hz]
    info.update(count=len(f), frequencies_hz=f, n_zero=int(modes.n_zero), solver=modes.solver)
    _flag_singularity(model, info, f[0])
    mq = None
    if args.participation or npz is not None:
        from pkm_pin.analysis.modal_quantities import modal_quantities

        mq = modal_quantities(modes)
    if npz is not None:
        from pkm_pin.output.export import save_modes

        info["npz"] = str(write_safely(npz, lambda p: save_modes(modes, p, mq), "modes file"))
    if png is not None:
        from pkm_pin.output.mode_plots import plot_mode_shapes

        info["plot"] = str(write_safely(png, lambda p: plot_mode_shapes(modes, p), "plot"))
    if args.participation:
        info["modal"] = mq.to_dict()
    rows = [
        f"{i:>6d}  {v:16.4f}" + ("  (zero mode: mechanism or rigid body)" if v == 0 else "")
        for i, v in enumerate(f, 1)
    ]
    text = "\n".join(
        [
            header(info),
            f"{len(f)} lowest modes ({modes.n_zero} zero):",
            f"{'mode':>6s}  {'frequency (Hz)':>16s}",
            *rows,
        ]
    )
    if args.participation:
        text += "\n" + _participation_table(mq)
    extra = energy_report(args, modes, info)
    text += "\n" + extra if extra else ""
    return emit(args, info, text)


def _participation_table(mq) -> str:
    """Effective masses per mode and their sums against ``r^T M r`` (text output)."""
    from pkm_pin.analysis.modal_quantities import DIRECTIONS

    head = "".join(f"{d:>10s}" for d in DIRECTIONS)
    lines = [
        "effective masses (x y z kg; rx ry rz kg m^2 about the base origin):",
        f"{'mode':>6s}{head}  dominant (kinetic / strain energy)",
    ]
    dk, ds = mq.dominant("kinetic"), mq.dominant("strain")
    for i, row in enumerate(mq.effective_mass):
        vals = "".join(f"{v:10.4g}" for v in row)
        lines.append(f"{i + 1:>6d}{vals}  {dk[i]} / {ds[i]}")
    lines.append(f"{'sum':>6s}" + "".join(f"{v:10.4g}" for v in mq.effective_sum))
    lines.append(f"{'r^TMr':>6s}" + "".join(f"{v:10.4g}" for v in mq.rigid_mass))
    lines.append(f"{'share':>6s}" + "".join(f"{v:10.3%}" for v in mq.effective_ratio))
    return "\n".join(lines)


def _flag_singularity(model, info: dict, f1: float | None = None) -> None:
    """Add ``near_singular`` (and ``f1_home_hz``) to the JSON fields of a closed mechanism,
    with a warning on stderr when the pose is near-singular (the map's criterion)."""
    if not model.layout.robot.loops:
        return
    from pkm_pin.analysis.modal import compute_modes
    from pkm_pin.sweep.workspace import SINGULAR_RATIO, near_singular

    if f1 is None:
        f1 = float(compute_modes(model, 1).frequencies_hz[0])
    flag, f_home = near_singular(model.layout, f1, model_options=model.options)
    info.update(near_singular=flag, f1_hz=f1, f1_home_hz=f_home)
    if flag:
        print(
            f"{PROG}: warning: near-singular pose: f1 = {f1:.4g} Hz is below "
            f"{SINGULAR_RATIO:g} of f1 at home ({f_home:.4g} Hz): results are dominated by "
            "a (nearly) free motion of the mechanism",
            file=sys.stderr,
        )


def cmd_static(args: argparse.Namespace) -> int:
    """``pkm-pin static``: deflection of a frame under a wrench applied at that frame."""
    if args.wrench is None and not args.gravity:
        raise OptionError("static needs --wrench, --gravity or both")
    from pkm_pin.analysis.statics import static_deflection

    model, info = load_model(args)
    w = [0.0] * 6 if args.wrench is None else list(args.wrench)
    loads = [] if args.wrench is None else [(args.frame, args.wrench)]
    d = static_deflection(model, loads, gravity=args.gravity)
    _flag_singularity(model, info)
    u = [float(v) for v in d.displacement(args.frame)]
    info.update(
        frame=args.frame,
        wrench=w,
        gravity=bool(args.gravity),
        displacement=u,
        energy_j=float(d.energy()),
        units={
            "wrench": list(WRENCH_UNITS),
            "displacement": list(DISP_UNITS),
            "axes": "world",
            "energy_j": "J",
        },
    )
    lines = [
        header(info),
        f"wrench at {args.frame} (world axes): F = [{' '.join(f'{v:g}' for v in w[:3])}] N,"
        f" C = [{' '.join(f'{v:g}' for v in w[3:])}] N m"
        + (", plus the self-weight" if args.gravity else ""),
        f"displacement of {args.frame} (world axes):",
    ]
    lines += [f"  {n}  {v:+.6e} {unit}" for n, v, unit in zip(DISP, u, DISP_UNITS)]
    lines += [
        f"  |u| = {np.linalg.norm(u[:3]):.6e} m   |r| = {np.linalg.norm(u[3:]):.6e} rad",
        f"  strain energy {info['energy_j']:.6e} J",
    ]
    extra = [static_stress(d, info)] if args.stress else []
    energy = static_energy_report(args, d, info)
    return emit(args, info, "\n".join(lines + extra + ([energy] if energy else [])))


def cmd_compliance(args: argparse.Namespace) -> int:
    """``pkm-pin compliance``: the 6x6 Cartesian compliance at a frame."""
    from pkm_pin.analysis.statics import cartesian_compliance

    model, info = load_model(args)
    C = cartesian_compliance(model, args.frame)
    info.update(
        frame=args.frame,
        compliance=[[float(v) for v in row] for row in C],
        units=COMPLIANCE_UNITS,
        rows=list(DISP),
        columns=list(WRENCH),
    )
    lines = [
        header(info),
        f"compliance at {args.frame} ({COMPLIANCE_UNITS}):",
        "      " + "".join(f"{c:>13s}" for c in WRENCH),
    ]
    lines += [f"  {r:>3s} " + "".join(f"{v:13.4e}" for v in row) for r, row in zip(DISP, C)]
    return emit(args, info, "\n".join(lines))


def cmd_robots(args: argparse.Namespace) -> int:
    """``pkm-pin robots``: the robots :func:`~pkm_pin.robot.load_robot` accepts by name.

    Each robot is loaded without geometry (no mesh is opened). Fields per name: ``joints``
    (movable joints; a free-flyer root joint is not counted), ``base`` (``"fixed"`` or
    ``"free"``), ``pkm`` (a shipped robot with closed loops), ``source``
    (``"example-robot-data"`` or ``"shipped"``); a robot that does not load gets ``error``.
    """
    shipped = shipped_robots()
    table: dict[str, dict] = {}
    for name in available_robots():
        row: dict = {"source": "shipped" if name in shipped else "example-robot-data"}
        try:
            rob = load_robot(name, geometry=False)
        except PkmPinError as exc:
            table[name] = {"joints": None, "base": None, "pkm": None, **row, "error": str(exc)}
            continue
        joints = len(rob.movable_joint_names()) - int(rob.free_flyer)
        base = "free" if rob.free_flyer else "fixed"
        table[name] = {"joints": joints, "base": base, "pkm": name in shipped and bool(rob.loops)}
        table[name].update(row)
    width = max(len(n) for n in table)
    lines = [f"{'name':<{width}s}  {'joints':>6s}  {'base':<5s}  pkm"]
    for name, r in table.items():
        if "error" in r:
            lines.append(f"{name:<{width}s}  cannot load: {r['error']}")
            continue
        pkm = "yes" if r["pkm"] else "no"
        lines.append(f"{name:<{width}s}  {r['joints']:>6d}  {r['base']:<5s}  {pkm}")
    unnamed = unnamed_erd_urdfs()
    lines.append(
        f"{len(table)} robots; any .urdf path loads too"
        + (f" ({len(unnamed)} URDFs of example-robot-data have no name)" if unnamed else "")
    )
    return emit(args, table, "\n".join(lines))
