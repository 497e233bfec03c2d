"""``pkm-pin ik`` and ``pkm-pin map``: the parallel-kinematic-machine commands.

Examples::

    pkm-pin ik schoenflies_3t1r --pose "0.05 -0.02 -0.55 0.3"
    pkm-pin map schoenflies_3t1r --step 0.05 --out f1_map.png --json
    pkm-pin ik ur5 --frame tool0 --pose "0.4 0.2 0.3 1.5708 0 3.1416"
    pkm-pin map ur5 --frame tool0 --step 0.2 --bounds "0.2 0.8 -0.4 0.4 -0.2 0.4"

``--frame F`` gives any robot (a serial arm) a task: ``x y z`` of F for a 3-value ``--pose``,
``x y z rx ry rz`` for 6; ``map`` sweeps x y z of F with rx ry rz held at the home pose's
values. On a robot that declares a task (a PKM), ``--frame`` overrides the declared task.

Ctrl-C (SIGINT) or SIGTERM stops ``map`` cleanly: it writes its outputs for the rows done (the
map marked ``partial``, with ``n_computed``) and exits 130 / 143.
"""

from __future__ import annotations

import argparse
import signal
import sys
import warnings

import numpy as np

from pkm_pin.cli.options import PROG, add_base, emit, load_layout, numbers, positive, robot_of
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.cli.pose_options import add_orientation
from pkm_pin.errors import OptionError, SweepError
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.kinematics.task import TASK_DOFS, Task, from_task_orientation, task_of

#: ``pkm_pin.sweep.run.EXECUTORS`` (kept equal by tests/test_startup.py), spelled here so
#: that building the parser does not import the sweep machinery (processes, Dask)
EXECUTOR_CHOICES = ("serial", "processes", "dask")


def _bounds(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        vals = []
    if len(vals) % 2 or not vals or not np.all(np.isfinite(vals)):
        raise argparse.ArgumentTypeError(
            f"bounds are finite pairs 'low high' per swept coordinate, got {text!r}"
        )
    return vals


def _frame_option(p, what: str) -> None:
    p.add_argument(
        "--frame",
        metavar="FRAME",
        help=f"task frame (any robot, e.g. a serial arm's tool0): {what}; "
        "overrides the declared task of a PKM",
    )


def _task(robot, frame, n_pose=None) -> Task:
    """The task of ``ik`` / ``map``: the robot's declared one, or ``--frame`` with the dofs
    ``x y z`` (3 pose values) or ``x y z rx ry rz`` (6 values; ``map``: n_pose None)."""
    if frame is None:
        if robot.task is None:
            raise OptionError(
                f"robot {robot.name!r} declares no task (<pkm:task frame=... dofs=...> in its "
                "URDF): give the task frame with --frame (e.g. --frame tool0 for a serial arm), "
                "or a robot with a task for its closed-loop IKP, such as the shipped PKMs "
                "(urdf/README.md)"
            )
        return task_of(robot)
    if n_pose not in (None, 3, 6):
        raise OptionError(
            f"--pose needs 3 values (x y z) or 6 (x y z rx ry rz) with --frame, got {n_pose}"
        )
    return Task(frame, TASK_DOFS[: 3 if n_pose == 3 else 6])


def register(sub, add) -> None:
    """Add the ``ik`` and ``map`` sub-commands to the ``pkm-pin`` parser.

    Args:
        sub: the sub-parsers object of the ``pkm-pin`` parser.
        add: ``add(name, func, help)``, a sub-command with the model options
            (:func:`pkm_pin.cli.options.adder`).
    """
    p = sub.add_parser(
        "ik",
        help="closed-loop inverse kinematics: task pose -> all joint values",
        description="inverse kinematics of a robot with a declared task frame "
        "(a PKM from urdf/): loops closed, task frame at the target",
    )
    p.add_argument("robot", help="robot name or .urdf path (declaring <pkm:task>, or give --frame)")
    p.add_argument(
        "--pose",
        type=numbers,
        required=True,
        metavar='"V1 V2 ..."',
        help="task values in the order of the robot's task dofs (x y z in m, rx ry rz in rad); "
        "with --frame: x y z, or x y z rx ry rz",
    )
    _frame_option(p, "--pose is x y z or x y z rx ry rz of its origin")
    add_orientation(p, "--pose")
    p.add_argument(
        "--q0", type=numbers, metavar='"Q1 ..."', help="initial guess (default: home pose)"
    )
    add_base(p)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=cmd_ik)
    p = add(
        "map",
        cmd_map,
        "first natural frequency over the constant-orientation workspace "
        "(seed eq. 51: Omega_1), by layers",
    )
    p.add_argument(
        "--step", type=positive(float), default=0.05, help="grid cube side (m, default %(default)s)"
    )
    _frame_option(p, "x y z of its origin swept, rx ry rz held at the home pose's")
    add_orientation(p, "the map's targets in the JSON output")
    p.add_argument(
        "--bounds",
        type=_bounds,
        metavar='"X0 X1 Y0 Y1 Z0 Z1"',
        help="box of the swept position coordinates (m), in task order; default: a serial "
        "arm's reach (the sphere of its chain's length), a PKM's as far as the IKP converges "
        "from home along each axis",
    )
    p.add_argument(
        "--count", type=positive(int), default=3, help="modes per pose (default %(default)s)"
    )
    p.add_argument("--out", metavar="PNG", help="write the map plot (layers) there")
    p.add_argument("--npz", metavar="NPZ", help="write every array of the map there")
    p.add_argument(
        "--html",
        metavar="HTML",
        help="write a workspace explorer there: the map's layers, where clicking a cell "
        "animates that pose's first modes (computed for up to 60 regular cells, else an even "
        "subsample: the page says which)",
    )
    p.add_argument(
        "--executor",
        choices=EXECUTOR_CHOICES,
        default="serial",
        help="serial, local processes, or a Dask cluster (default %(default)s)",
    )
    p.add_argument(
        "--workers", type=positive(int), help="processes or local Dask workers (default: CPU count)"
    )
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786) or 'local'")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def cmd_ik(args) -> int:
    """``pkm-pin ik``: all joint values for a task pose, loops closed."""
    robot = robot_of(args, geometry=False)
    task = _task(robot, args.frame, len(args.pose))
    if len(args.pose) != len(task.dofs):
        raise OptionError(
            f"--pose needs {len(task.dofs)} values ({' '.join(task.dofs)}), got {len(args.pose)}"
        )
    q0 = None if args.q0 is None else np.array(args.q0)
    res = solve_ik(robot, np.array(args.pose), q0=q0, task=task, orientation=args.orientation)
    model = robot.model
    joints = {}
    for j in range(1, model.njoints):
        i, n = model.idx_qs[j], model.nqs[j]
        joints[model.names[j]] = [float(v) for v in res.q[i : i + n]] if n > 1 else float(res.q[i])
    data = {
        "robot": robot.name,
        "task": {"frame": task.frame, "dofs": list(task.dofs)},
        "pose": list(args.pose),
        "orientation": args.orientation,
        "q": [float(v) for v in res.q],
        "joints": joints,
        "closure_residual": float(res.closure_residual),
        "task_residual": float(res.task_residual),
        "iterations": int(res.iterations),
    }
    lines = [
        f"robot {robot.name}: {task.frame} at [{' '.join(f'{v:g}' for v in args.pose)}] "
        f"({' '.join(task.dofs)})",
        (f"loops closed to {res.closure_residual:.1e}, " if robot.loops else "no loops, ")
        + f"task to {res.task_residual:.1e} in {res.iterations} iterations",
        f"{'joint':>28s}  value (rad or m)",
    ]
    lines += [f"{k:>28s}  {v if isinstance(v, list) else f'{v:+.9f}'}" for k, v in joints.items()]
    return emit(args, data, "\n".join(lines))


def cmd_map(args) -> int:
    """``pkm-pin map``: the first-frequency map and Omega_1."""
    from pkm_pin.sweep.run import frequency_map  # each command imports its own stack
    from pkm_pin.sweep.workspace import MapOptions

    out = output_path(args.out, (".png",), "--out")
    npz = output_path(args.npz, (".npz",), "--npz")
    page = output_path(args.html, (".html", ".htm"), "--html")
    # the same model as `modes` (the embedded defaults size tubes from the collision geometry)
    robot, spec, layout = load_layout(args)
    task = _task(robot, args.frame)
    bounds = None
    if args.bounds:
        swept = [d for d in task.dofs if d in ("x", "y", "z")]
        if len(args.bounds) != 2 * len(swept):
            raise OptionError(f"--bounds needs a pair per swept coordinate ({' '.join(swept)})")
        bounds = {d: (args.bounds[2 * i], args.bounds[2 * i + 1]) for i, d in enumerate(swept)}
    opts = MapOptions(count=args.count, mass=args.mass, condensation=args.condensation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fmap = frequency_map(
                layout,
                step=args.step,
                bounds=bounds,
                options=opts,
                executor=args.executor,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=not args.no_progress,
                q0=args.q,
                task=task,
            )
        except SweepError as exc:  # rows lost for good: write the rows computed, then fail
            _warn(caught)
            _write(exc.partial_map, out, npz)
            raise
    _warn(caught)
    plot = args.out if _write(fmap, out, npz) else None
    if page is not None and fmap.reachable.any():
        from pkm_pin.output.explorer import save_explorer

        page = write_safely(page, lambda p: save_explorer(layout, fmap, p, q_home=args.q), "--html")
    data = {"robot": robot.name, "spec": spec.source, **fmap.to_dict(), "plot": plot}
    data["html"] = None if page is None else str(page)
    data["task"] = {"frame": task.frame, "dofs": list(task.dofs)}
    data["orientation"] = args.orientation  # of the targets' rotation values
    if args.orientation != "rpy":
        data["targets"] = from_task_orientation(task, fmap.targets, args.orientation).tolist()
    data["npz"] = args.npz
    if not robot.loops:
        data["branch"] = SERIAL_BRANCH
    code = emit(args, data, _map_text(robot.name, args, fmap, not robot.loops))
    if fmap.interrupted:  # exit as a shell reports a program ended by the signal: 128 + signum
        written = [str(p) for p, done in ((npz, npz), (out, plot)) if done]
        print(
            f"{PROG}: map interrupted by {fmap.interrupted}: the map is partial, "
            f"{int(fmap.computed.sum())} of {fmap.computed.size} cells computed"
            + (f" (written, marked partial: {', '.join(written)})" if written else "")
            + (" (no plot: no reachable cell computed yet)" if out and not plot else ""),
            file=sys.stderr,
        )
        return 128 + int(getattr(signal, fmap.interrupted))
    return code


def _warn(caught) -> None:
    """Print the warnings of a map on stderr (an interruption is said once, by cmd_map)."""
    for w in caught:
        if "returning the partial map" not in str(w.message):
            print(f"{PROG}: warning: {w.message}", file=sys.stderr)


def _write(fmap, out, npz) -> bool:
    """Write the map's arrays (``--npz``) and plot (``--out``), when asked for.

    Returns:
        Whether a plot was written (a partial map with no reachable cell yet has none).
    """
    if npz:
        write_safely(npz, fmap.save_npz, "--npz")
    if out and fmap.partial and not fmap.reachable.any():
        print(f"{PROG}: warning: no reachable cell computed yet: no plot written", file=sys.stderr)
        return False
    if out:
        from pkm_pin.output.map_plots import plot_frequency_map

        write_safely(out, lambda p: plot_frequency_map(fmap, p), "--out")
    return bool(out)


#: which inverse-kinematics branch a serial arm's map follows (said in its text and JSON)
SERIAL_BRANCH = (
    "IK branch: the home posture's (each cell by continuation from home along the straight "
    "task path, or from its neighbour in the row); a cell reachable only on another branch "
    "(elbow, shoulder or wrist flipped) is marked unreachable; the default box is the "
    "chain's reach sphere"
)


def _map_text(name, args, fmap, serial: bool) -> str:
    """The ``pkm-pin map`` report as text."""
    f = fmap.f1[fmap.reachable & ~fmap.singular]  # a near-singular cell's f1 is no stiffness
    frame = fmap.options.task.frame if fmap.options.task else "the task frame"
    partial = (
        f"partial map: {int(fmap.computed.sum())} of {fmap.computed.size} cells computed "
        f"(interrupted by {fmap.interrupted or 'a failure'})"
    )
    return "\n".join(
        [
            f"robot {name}: first-frequency map of {frame}, step {args.step} m, fixed "
            + (", ".join(f"{k}={v:.4g}" for k, v in fmap.fixed.items()) or "none"),
            *([partial] if fmap.partial else []),
            f"{int(fmap.reachable.sum())} of {fmap.reachable.size} cells reachable, "
            f"{int(fmap.singular.sum())} near-singular",
            (
                f"f1 from {f.min():.3f} to {f.max():.3f} Hz on the regular cells; "
                f"Omega_1 = {fmap.omega1:.3f} Hz"
                if f.size
                else "no regular reachable cell"
            ),
            *([SERIAL_BRANCH] if serial else []),
            *([f"plot: {args.out}"] if args.out else []),
            *([f"explorer: {args.html}"] if getattr(args, "html", None) else []),
            *([f"arrays: {args.npz}"] if args.npz else []),
        ]
    )
