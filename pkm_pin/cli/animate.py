"""``pkm-pin animate``: mode shapes, static deflections and motions in a meshcat viewer.

Examples::

    pkm-pin animate ur5 --mode 1                                   # prints the URL; mode 1 loops
    pkm-pin animate schoenflies_3t1r --modes 1-6 --html modes.html  # one self-contained page
    pkm-pin animate ur5 --static tool0 --wrench "0 0 -100 0 0 0"    # magnified static deflection
    pkm-pin dynamics ur5 --from "0 -1.2 1.5 0 0.7 0" --to "1.2 -0.8 1.1 0 0.7 0" \\
        --frame tool0 --json > motion.json
    pkm-pin animate ur5 --motion motion.json --html motion.html   # the motion, in real time

``--motion`` recomputes the response from the JSON's ``"request"`` (robot, spec, motion and
options of the ``dynamics`` run, :func:`pkm_pin.cli.dynamics.run_motion`): the JSON holds the
frame's series only, the viewer needs every node's.
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import sys
import threading
import time
from pathlib import Path

from pkm_pin.cli.dynamics import motion_request, run_motion
from pkm_pin.cli.options import PROG, count, duration, emit, header, load_model, positive, wrench
from pkm_pin.cli.outputs import output_path, write_safely
from pkm_pin.errors import PkmPinError
from pkm_pin.files import read_input

#: the most modes (and the highest mode number) one page or viewer shows
MAX_MODE_NUMBER = 10_000


def _mode_list(text: str) -> list[int]:
    """Parse mode numbers: ``"3"``, ``"1-6"``, ``"1,3,5-7"`` (1 = lowest mode)."""
    out: list[int] = []
    for item in (s for s in re.split(r"[\s,]+", text.strip()) if s):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", item)
        if not m or int(m.group(1)) < 1 or (m.group(2) and int(m.group(2)) < int(m.group(1))):
            raise argparse.ArgumentTypeError(
                f"expected mode numbers >= 1 such as '2', '1-6' or '1,3,5-7', got {text!r}"
            )
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi > MAX_MODE_NUMBER or len(out) + hi - lo >= MAX_MODE_NUMBER:
            raise argparse.ArgumentTypeError(
                f"at most {MAX_MODE_NUMBER} modes, numbered up to {MAX_MODE_NUMBER}, on one "
                f"page, got {text!r}"
            )
        out.extend(range(lo, hi + 1))
    if not out:
        raise argparse.ArgumentTypeError(f"expected mode numbers such as '1-6', got {text!r}")
    return list(dict.fromkeys(out))


def register(sub, add) -> None:
    """Add the ``animate`` sub-command (``add``: :func:`pkm_pin.cli.options.adder`)."""
    p = add(
        "animate",
        cmd_animate,
        "show modes and/or a magnified static deflection in a meshcat viewer (browser): the "
        "robot's meshes and its beam skeleton, animated in a loop; or a motion of 'pkm-pin "
        "dynamics' in real time; prints the viewer's URL (127.0.0.1 only) and serves until "
        "Ctrl-C, or writes one self-contained HTML page",
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--mode",
        type=count,
        metavar="N",
        help="mode number to animate (1 = lowest; default 1 unless --static)",
    )
    which.add_argument(
        "--modes",
        type=_mode_list,
        metavar="LIST",
        help="several modes, e.g. 1-6 or 1,3,5: one scene folder each "
        "('modes/mode 1 (12.34 Hz)'), the first visible, toggled in the "
        "viewer's controls",
    )
    _motion_arguments(p, which)
    p.add_argument(
        "--static",
        metavar="FRAME",
        help="also show the static deflection under --wrench applied at this frame",
    )
    p.add_argument(
        "--wrench",
        type=wrench,
        metavar='"Fx Fy Fz Cx Cy Cz"',
        help="with --static: force (N) and couple (N m) at the frame origin, world axes",
    )
    p.add_argument(
        "--amplitude",
        type=positive(),
        metavar="METRES",
        help="largest nodal translation shown (m; of a motion: its largest nodal deviation); "
        "default 8%% of the robot's size (rotations kept below 0.35 rad)",
    )
    p.add_argument(
        "--period",
        type=positive(),
        default=2.0,
        metavar="SECONDS",
        help="animation period of modes and deflections in the viewer (s; default "
        "%(default)s); a motion plays in real time",
    )
    p.add_argument(
        "--html",
        metavar="PATH",
        help="write one self-contained HTML page (plays when opened from disk) and "
        "exit instead of serving",
    )
    p.add_argument(
        "--duration",
        type=duration,
        metavar="SECONDS",
        help="serve for this long, then exit (default: until Ctrl-C)",
    )
    p.add_argument(
        "--no-meshes",
        action="store_true",
        help="draw the beam skeleton only, not the robot's visual meshes",
    )


def _motion_arguments(p, which) -> None:
    """``--motion JSON`` (in the group ``which`` of --mode / --modes) and ``--every N``."""
    which.add_argument(
        "--motion",
        metavar="JSON",
        help="the motion of 'pkm-pin dynamics ROBOT ... --json > motion.json', recomputed from "
        "its request: the robot follows q(t) plus the magnified elastic deviation, in real "
        "time, with a translucent rigid ghost and the frame's rigid, elastic and magnified paths",
    )
    p.add_argument(
        "--every",
        type=count,
        metavar="N",
        help="with --motion: one keyframe every N samples (default: at most 300 keyframes)",
    )


def cmd_animate(args: argparse.Namespace) -> int:
    """``pkm-pin animate``: modes / static deflection / a motion in meshcat (served, or a page)."""
    if args.motion is not None:
        return _animate_motion(args)
    if args.every is not None:
        raise PkmPinError("--every goes with --motion JSON (the keyframes of a motion)")
    if args.static is not None and args.wrench is None:
        raise PkmPinError('--static FRAME needs --wrench "Fx Fy Fz Cx Cy Cz" (N, N m)')
    if args.wrench is not None and args.static is None:
        raise PkmPinError("--wrench goes with --static FRAME (the frame it is applied at)")
    from pkm_pin.analysis.modal import compute_modes
    from pkm_pin.analysis.statics import static_deflection
    from pkm_pin.viewer.meshcat_viewer import Viewer  # meshcat loads only for this command

    output_path(args.html, (".html", ".htm"), "--html")  # checked before the work
    numbers = args.modes or ([args.mode] if args.mode else [] if args.static else [1])
    model, info = load_model(args, geometry=not args.no_meshes)
    if numbers and max(numbers) > model.n_dofs:  # before the modes are solved
        raise PkmPinError(
            f"mode {max(numbers)} requested, but the model has only {model.n_dofs} "
            f"degrees of freedom (modes 1..{model.n_dofs})"
        )
    modes = compute_modes(model, max(numbers)) if numbers else None
    defl = static_deflection(model, [(args.static, args.wrench)]) if args.static else None
    with Viewer(model, meshes=not args.no_meshes, period=args.period) as v:
        if modes is not None:
            v.add_modes(modes, numbers, amplitude=args.amplitude)
        if defl is not None:
            v.add_deflection(defl, amplitude=args.amplitude)
        views = v.info()
        info.update(views=views, period_s=args.period)
        lines = [header(info)]
        for d in views:
            w = args.wrench or ()
            what = (
                f"mode {d['mode']:>3d} {d['frequency_hz']:12.4f} Hz"
                if d["kind"] == "mode"
                else f"static deflection at {args.static} under "
                f"F = [{' '.join(f'{x:g}' for x in w[:3])}] N,"
                f" C = [{' '.join(f'{x:g}' for x in w[3:])}] N m"
            )
            scale = (
                f"a = {d['factor']:.4g} on the mass-normalised shape"
                if d["kind"] == "mode"
                else f"magnified x {d['factor']:.4g}; true largest translation "
                f"{d['peak_translation_m'] / d['factor'] if d['factor'] else 0.0:.4g} m"
            )
            lines.append(
                f"  {what}  folder '{d['folder']}'  largest translation shown "
                f"{d['peak_translation_m']:.4g} m ({scale})"
            )
        return _publish(args, v, info, lines)


def read_request(path, robot: str) -> dict:
    """The ``"request"`` of a ``pkm-pin dynamics ... --json`` document, checked.

    Args:
        path: the JSON file.
        robot: the robot named on the command line (must be the request's).

    Raises:
        PkmPinError: the file cannot be read or is not JSON, it has no ``"request"``, the
            request lacks keys (named), or it was computed for another robot.
    """
    text = read_input(path, PkmPinError, "--motion")  # bounded, a regular file
    try:
        data = json.loads(text)
    except RecursionError:
        raise PkmPinError(f"--motion {path}: nested too deep for a dynamics JSON") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise PkmPinError(f"--motion {path}: not a JSON document ({exc})") from None
    req = data.get("request") if isinstance(data, dict) else None
    if not isinstance(req, dict):
        raise PkmPinError(
            f'--motion {path}: no "request" in it (the robot, spec, motion and options of '
            f"the run): write it with '{PROG} dynamics ROBOT ... --json > {path}'"
        )
    req.setdefault("model", "ked")  # a request written before --model existed
    missing = [k for k in motion_request(argparse.Namespace()) if k not in req]
    if missing:
        raise PkmPinError(f'--motion {path}: its "request" lacks {", ".join(missing)}')
    if req["robot"] != robot:
        raise PkmPinError(
            f"--motion {path} was computed for robot {req['robot']!r}, not {robot!r} "
            f"(run '{PROG} animate {req['robot']} --motion {path}')"
        )
    return req


def _animate_motion(args: argparse.Namespace) -> int:
    """``animate --motion``: recompute the response of a dynamics JSON and show it."""
    req = read_request(args.motion, args.robot)
    output_path(args.html, (".html", ".htm"), "--html")  # checked before the work
    if args.static is not None or args.wrench is not None or args.q is not None:
        raise PkmPinError("--motion replays a motion: --static, --wrench and --q do not go with it")
    if args.spec is not None and args.spec != req["spec"]:
        raise PkmPinError(
            f"--motion {args.motion} was computed with --spec {req['spec']}, not {args.spec} "
            "(leave --spec out: the request's is used)"
        )
    from pkm_pin.elastic.model import build_model
    from pkm_pin.viewer.meshcat_viewer import Viewer  # meshcat loads only for this command

    _, _, r = run_motion(argparse.Namespace(**req), geometry=not args.no_meshes)
    model = build_model(r.layout, r.q[0], mass=req["mass"], condensation=req["condensation"])
    info = {
        "robot": r.layout.robot.name,
        "q": [float(v) for v in model.q],
        "n_dofs": int(model.n_dofs),
        "mass": req["mass"],
        "condensation": req["condensation"],
        "spec": r.layout.spec.source,
        "request": req,
    }
    with Viewer(model, meshes=not args.no_meshes) as v:
        v.add_motion(r, amplitude=args.amplitude, every=args.every)
        (d,) = v.info()
        info.update(views=[d])
        lines = [
            header(info),
            f"  motion of {d['frame']}: {d['duration_s']:.4g} s (stop at {d['t_stop_s']:.4g} s), "
            f"{d['keyframes']} keyframes of {r.t.size} samples, in real time",
            f"  folder '{d['folder']}': deviation magnified x {d['factor']:.4g}",
            f"  largest nodal translation shown {d['peak_translation_m']:.4g} m (true peak "
            f"deviation of {d['frame']} {d['peak_deviation_m']:.4g} m)",
        ]
        return _publish(args, v, info, lines)


def _publish(args: argparse.Namespace, v, info: dict, lines: list[str]) -> int:
    """Write the page (``--html``) or serve the viewer until Ctrl-C / ``--duration``."""
    if args.html:
        path = write_safely(Path(args.html), v.save_html, "--html")
        info.update(html=str(path))
        lines.append(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser")
        return emit(args, info, "\n".join(lines))
    from pkm_pin.viewer.panel import live_url

    panel = live_url(v)  # the same scene with the page's panel (robot, modes, amplitude, ...)
    info.update(url=v.url, panel_url=panel, server_pid=v.server_process.pid)
    lines.append(f"meshcat viewer: {panel} (with its panel; meshcat's own page: {v.url})")
    emit(args, info, "\n".join(lines))
    sys.stdout.flush()
    until = "Ctrl-C" if args.duration is None else f"{args.duration:g} s have passed"
    print(f"{PROG}: serving on 127.0.0.1 until {until}", file=sys.stderr, flush=True)
    end = None if args.duration is None else time.monotonic() + args.duration
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main_thread else None
    try:
        while end is None or time.monotonic() < end:
            if not v.alive:
                raise PkmPinError("the meshcat server stopped")
            time.sleep(0.1 if end is None else max(0.0, min(0.1, end - time.monotonic())))
    except KeyboardInterrupt:
        print(f"{PROG}: stopped", file=sys.stderr)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    return 0


def _interrupt(signum, frame):
    """SIGTERM while serving: stop like Ctrl-C (the viewer's server is killed on the way out)."""
    raise KeyboardInterrupt
