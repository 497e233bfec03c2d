"""``pkm-pin dynamics``: rigid vs elastic motion along a trajectory.

Examples::

    pkm-pin dynamics ur5 --from "0 -1.2 1.5 0 0.7 0" --to "1.2 -0.8 1.1 0 0.7 0" \\
        --duration 0.6 --settle 0.4 --dt 0.001 --frame tool0 --plot motion.png --csv motion.csv
    pkm-pin dynamics schoenflies_3t1r --from-pose "0 0 -0.55 0" --to-pose "0.15 0.1 -0.5 0.4" \\
        --duration 0.3 --frame platform
    pkm-pin dynamics ur5 --trajectory my_motion.csv --frame tool0

The JSON of ``dynamics`` holds the request (robot, spec, motion, options) besides the results, so
that ``pkm-pin animate ROBOT --motion motion.json`` can replay it in the viewer.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from pkm_pin.cli.options import PROG, emit, load_layout, numbers, positive
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.cli.pose_options import add_orientation
from pkm_pin.cli.stress import add_stress_option, link_table
from pkm_pin.errors import OptionError
from pkm_pin.kinematics.task import from_task_orientation, task_of, task_values

__all__ = ["motion_request", "register", "run_motion"]

PLOT = (".png",)


def register(sub, add) -> None:
    """Add the ``dynamics`` sub-command (``add``: the model-options helper)."""
    p = add(
        "dynamics",
        cmd_dynamics,
        "rigid vs elastic dynamics along a motion: the frame's deviation from its rigid "
        "motion, actuator torques rigid vs elastic, residual vibration and settling time",
    )
    src = p.add_argument_group("motion (one of)")
    src.add_argument(
        "--from",
        dest="q_from",
        type=numbers,
        metavar='"Q1 ..."',
        help="start configuration (rad, m) of a joint-space quintic",
    )
    src.add_argument(
        "--to",
        dest="q_to",
        type=numbers,
        metavar='"Q1 ..."',
        help="end configuration of the joint-space quintic",
    )
    src.add_argument(
        "--from-pose",
        type=numbers,
        metavar='"X1 ..."',
        help="start task pose (m, rad) of a task-space quintic (PKMs, IKP)",
    )
    src.add_argument("--to-pose", type=numbers, metavar='"X1 ..."', help="end task pose")
    src.add_argument(
        "--trajectory",
        metavar="CSV",
        help="samples: t, then the nq joint values (PKMs: t, then the task values)",
    )
    add_orientation(p, "--from-pose, --to-pose and task --trajectory samples")
    p.add_argument(
        "--duration",
        type=positive(),
        default=0.6,
        help="motion time of a quintic (s, default %(default)s)",
    )
    p.add_argument(
        "--settle",
        type=float,
        default=0.4,
        help="rest time after the motion or the last --trajectory sample (s, default %(default)s)",
    )
    p.add_argument("--dt", type=positive(), default=1e-3, help="time step (s, default %(default)s)")
    p.add_argument(
        "--frame", required=True, help="frame whose deviation is reported, e.g. tool0 (required)"
    )
    p.add_argument("--damping", type=float, default=0.02, help="modal damping ratio (default 0.02)")
    p.add_argument(
        "--rayleigh",
        type=numbers,
        metavar='"ALPHA BETA"',
        help="Rayleigh damping C = alpha M + beta K instead of modal",
    )
    p.add_argument(
        "--model",
        choices=("ked", "ked-geometric"),
        default="ked",
        help="ked: linear kineto-elastodynamics (default); ked-geometric: plus the motion's own "
        "terms (geometric stiffness of the rigid loads' axial forces: centrifugal stiffening; "
        "spin softening; Coriolis coupling of the elastic velocities) and the deviation to "
        "second order (foreshortening); about 5x the time per sample; the JSON says which ran",
    )
    p.add_argument(
        "--reduction",
        choices=("auto", "modal", "none"),
        default="auto",
        help="modal: on a pose-dependent reduced basis (lowest modes and static corrections "
        "of the motion's loads, rebuilt as the bodies turn; it states its error estimate, and "
        "gives way to the full model when that exceeds --reduction-tol); none: the full model "
        "at every sample; auto (default): modal for a serial arm with --model ked and no "
        "--stress, none otherwise (closed loops, stresses, ked-geometric); the JSON says which "
        "ran",
    )
    p.add_argument(
        "--basis-rotation",
        type=positive(),
        default=0.03,
        help="largest rotation of a body between two rebuilds of the reduced basis "
        "(rad, default %(default)s)",
    )
    p.add_argument(
        "--reduction-tol",
        type=float,
        default=0.01,
        help="error estimate of the reduced run, relative to the peak deviation, in [0, 1), "
        "above which the full model runs instead (default %(default)s)",
    )
    p.add_argument("--no-gravity", action="store_true", help="leave gravity out")
    p.add_argument("--quasi-static", action="store_true", help="no elastic inertia (K u = f)")
    p.add_argument(
        "--band",
        type=float,
        default=0.05,
        help="settling band, relative to the peak deviation (default 0.05)",
    )
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="deviation vs time there; torques, tool path and f1 along the motion beside it "
        "(_torques, _path, _f1; with --stress also _stress)",
    )
    p.add_argument("--csv", metavar="CSV", help="write the time series there")
    add_stress_option(p, motion=True)


def motion_request(args) -> dict:
    """The JSON-ready description of a dynamics run (what ``animate --motion`` replays)."""
    keys = (
        "robot",
        "spec",
        "q_from",
        "q_to",
        "from_pose",
        "to_pose",
        "orientation",
        "trajectory",
        "duration",
        "settle",
        "dt",
        "frame",
        "damping",
        "rayleigh",
        "no_gravity",
        "quasi_static",
        "band",
        "model",
        "reduction",
        "basis_rotation",
        "reduction_tol",
        "mass",
        "condensation",
        "base",
    )
    return {k: getattr(args, k, None) for k in keys}


def _trajectory(robot, a):
    from pkm_pin.kinematics.trajectory import load_csv, quintic, quintic_task

    joint = a.q_from is not None or a.q_to is not None
    task = a.from_pose is not None or a.to_pose is not None
    given = sum([joint, task, a.trajectory is not None])
    if given != 1:
        raise OptionError(
            "give one motion: --from/--to (joint space), --from-pose/--to-pose "
            "(task space, PKMs) or --trajectory CSV"
        )
    if a.trajectory is not None:
        return load_csv(robot, a.trajectory, dt=a.dt, settle=a.settle, orientation=a.orientation)
    if joint:
        if a.q_from is None or a.q_to is None:
            raise OptionError("--from and --to go together")
        return quintic(robot, a.q_from, a.q_to, a.duration, dt=a.dt, settle=a.settle)
    task_of(robot)
    x0 = task_values(robot, robot.q0) if a.from_pose is None else a.from_pose
    if a.to_pose is None:
        raise OptionError("--to-pose is needed (--from-pose defaults to the home pose)")
    if a.from_pose is None:  # the home pose's own values: roll, pitch, yaw
        x0 = from_task_orientation(task_of(robot), x0, a.orientation)
    return quintic_task(
        robot, x0, a.to_pose, a.duration, dt=a.dt, settle=a.settle, orientation=a.orientation
    )


def run_motion(args, geometry: bool = False):
    """(layout, trajectory, response) of a dynamics request (``args`` or a replayed request)."""
    from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response  # imported when run

    robot, spec, layout = load_layout(args, geometry)
    if getattr(args, "rayleigh", None) is not None and len(args.rayleigh) != 2:
        raise OptionError("--rayleigh takes two numbers: alpha (1/s) and beta (s)")
    options = DynamicsOptions(
        damping=args.damping,
        rayleigh=args.rayleigh,
        gravity=not args.no_gravity,
        quasi_static=args.quasi_static,
        mass=args.mass,
        condensation=args.condensation,
        band=args.band,
        model=getattr(args, "model", "ked"),
        # a request replayed from an older JSON may lack them: the defaults
        reduction=_given(args, "reduction", "auto"),
        basis_rotation=_given(args, "basis_rotation", 0.03),
        reduction_tol=_given(args, "reduction_tol", 0.01),
    )
    traj = _trajectory(robot, args)
    show, bar = _progress(traj.t.size)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            resp = elastic_response(
                layout,
                traj,
                frame=args.frame,
                options=options,
                progress=show,
                stress=getattr(args, "stress", False),
            )
        finally:
            if bar is not None:
                bar.close()
    for w in caught:
        print(f"{PROG}: warning: {w.message}", file=sys.stderr)
    return layout, traj, resp


def _given(args, name, default):
    """``args.name``, or ``default`` when a request replayed from an older JSON lacks it."""
    value = getattr(args, name, None)
    return default if value is None else value


def _progress(n):
    """(the ``progress(k, n)`` callback, the bar to close) of a motion of ``n`` samples; both
    None without a bar."""
    from pkm_pin.progress import progress_bar

    bar = progress_bar(n, "dynamics", "step", terminal_only=True)
    if bar is None:
        return None, None

    def show(k, total):  # k samples done (a reduced run reports window by window; a full
        bar.n = k  # run after a rejected reduced one starts again from 1)
        bar.refresh()

    return show, bar


def cmd_dynamics(args) -> int:
    """``pkm-pin dynamics``: the elastic response along a motion, and its summary."""
    plot = output_path(args.plot, PLOT, "--plot")
    csv_path = output_path(args.csv, (".csv",), "--csv")
    layout, traj, r = run_motion(args)
    written = []
    if csv_path is not None:
        written.append(str(write_safely(csv_path, r.save_csv, "--csv")))
    if plot is not None:
        from pkm_pin.output.motion_panels import plot_f1, plot_stress
        from pkm_pin.output.plots import plot_deviation, plot_tool_path, plot_torques

        panels = [
            (plot_deviation, ""),
            (plot_torques, "_torques"),
            (plot_tool_path, "_path"),
            (plot_f1, "_f1"),
        ]
        for fn, suffix in panels + ([(plot_stress, "_stress")] if r.stress else []):
            path = plot.with_name(plot.stem + suffix + plot.suffix)
            written.append(str(write_safely(path, lambda p, fn=fn: fn(r, p), "--plot")))
    data = {
        "request": motion_request(args),
        "robot": layout.robot.name,
        "spec": layout.spec.source,
        "n_samples": int(traj.t.size),
        **r.to_dict(),
        "files": written,
    }
    d = r.to_dict(series=False)
    fmt = lambda v, unit: "-" if v is None else f"{v:.4g} {unit}"  # noqa: E731
    lines = [
        f"robot {layout.robot.name}: {traj.t.size} samples, dt {traj.dt:g} s, motion "
        f"{r.t_stop:g} s + settle {r.t[-1] - r.t_stop:g} s; deviation of {args.frame}",
        f"  peak deviation {fmt(d['peak_deviation_m'], 'm')} "
        f"(RMS {fmt(d['rms_deviation_m'], 'm')}),"
        f" peak rotation {fmt(d['peak_rotation_rad'], 'rad')}",
        f"  static sag at the end {np.linalg.norm(r.static_deviation[:3]):.4g} m; residual "
        f"vibration {fmt(d['residual_amplitude_m'], 'm')}; settling time "
        f"{fmt(d['settling_time_s'], 's')} (band {args.band:g} of the peak)",
        f"  dominant mode {'-' if d['dominant_mode'] is None else d['dominant_mode']} "
        f"({fmt(d['dominant_frequency_hz'], 'Hz')})",
        "  largest |elastic - rigid| torque: "
        + ", ".join(f"{j} {v:.4g}" for j, v in zip(r.joints, d["peak_torque_difference"])),
    ]
    lines.append("  " + _reduction_line(d["reduction"]))
    if d.get("f1_range_hz"):
        lo, hi = d["f1_range_hz"]
        lines.append(f"  lowest elastic frequency f1 along the motion: {lo:.4g} to {hi:.4g} Hz")
    if r.stress is not None:
        lines += [
            "  stresses (peak over the motion, per link):",
            *link_table(r.stress.links, motion=True),
        ]
    lines += [f"  wrote {w}" for w in written]
    return emit(args, data, "\n".join(lines))


def _reduction_line(info: dict) -> str:
    """How the response was computed, for the text output."""
    if info["method"] == "modal":
        again = " (retried on shorter windows)" if "retried" in info else ""
        return (
            f"reduced basis: {info['basis_size']} vectors, built at {info['basis_poses']} "
            f"poses{again}; error estimate {info['error_estimate_relative']:.2g} of the peak "
            "deviation"
        )
    rejected = info.get("rejected")
    if rejected:
        return (
            f"full model at every sample (the reduced basis estimated "
            f"{rejected['error_estimate_relative']:.2g} of the peak: above --reduction-tol)"
        )
    return f"full model at every sample ({info['reason']})"
