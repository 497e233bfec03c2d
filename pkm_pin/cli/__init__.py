"""Command-line interface ``pkm-pin``: one module per command group.

Examples::

    pkm-pin robots
    pkm-pin modes ur5
    pkm-pin modes ur5 --spec my_arm.toml --q "0 -1.2 1.5 0 0.7 0" --count 10 --json
    pkm-pin static ur5 --spec my_arm.toml --frame tool0 --wrench "0 0 -100 0 0 0" --json
    pkm-pin compliance ur5 --frame tool0
    pkm-pin ik schoenflies_3t1r --pose "0.05 -0.02 -0.55 0.3"
    pkm-pin map schoenflies_3t1r --step 0.05 --out f1_map.png --json
    pkm-pin animate ur5 --modes 1-6 --html modes.html
    pkm-pin dynamics ur5 --from "0 -1.2 1.5 0 0.7 0" --to "1.2 -0.8 1.1 0 0.7 0" --frame tool0
    pkm-pin animate ur5 --motion motion.json --html motion.html

Results go to stdout (a table, or one JSON document with ``--json``); notes and errors go to
stderr. Every :class:`~pkm_pin.errors.PkmPinError` and every usage error exits with status 2.
Building the parser imports no numerical stack (no scipy, no analysis, viewer or elastic
modules: ``tests/test_startup.py``); each command imports what it runs when it runs.
Command groups: :mod:`~pkm_pin.cli.elastic` (modes, static, compliance, robots),
:mod:`~pkm_pin.cli.pkm` (ik, map), :mod:`~pkm_pin.cli.dynamics` (dynamics, frf),
:mod:`~pkm_pin.cli.export` (export),
:mod:`~pkm_pin.cli.sensitivity` (sensitivity), :mod:`~pkm_pin.cli.optimize` (optimize),
:mod:`~pkm_pin.cli.update` (update), :mod:`~pkm_pin.cli.animate` (animate); shared options and
output: :mod:`~pkm_pin.cli.options`, with the ``--energy`` options of modes and static
(:mod:`~pkm_pin.cli.energy`) and the ``--joints`` option (:mod:`~pkm_pin.cli.joint_options`).
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
import warnings

from pkm_pin._version import __version__
from pkm_pin.cli import animate, dynamics, elastic, export, frf, optimize, pkm, sensitivity, update
from pkm_pin.cli.options import PROG, UNITS_EPILOG, adder, model_options
from pkm_pin.cli.outputs import check_distinct_outputs
from pkm_pin.errors import PkmPinError
from pkm_pin.interrupts import signal_name, sigterm_raises

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pkm-pin`` (one sub-command per action)."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=UNITS_EPILOG,
        description="Elastic beam models of robots on Pinocchio: natural frequencies, static "
        "deflection and compliance, workspace maps, rigid vs elastic dynamics along a motion, "
        "frequency responses, exports, and mode shapes in the browser. Ctrl-C (SIGINT) or "
        "SIGTERM stops any command with exit status 130 or 143 and one line on stderr: every "
        "file is written whole or not at all (a map writes its partial map, marked partial).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add = adder(sub, model_options())
    elastic.register(sub, add)
    pkm.register(sub, add)
    dynamics.register(sub, add)
    frf.register(sub, add)
    animate.register(sub, add)
    export.register(sub, add)
    sensitivity.register(sub, add)
    optimize.register(sub, add)
    update.register(sub, add)
    return parser


#: options whose value may start with a minus sign (a vector of numbers)
_VECTOR_OPTIONS = ("--q", "--wrench")
_NUMBERS = re.compile(r"-\.?[0-9][0-9.eE+\-,\s]*")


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


def _warnings_to(said: list):
    """A ``warnings.showwarning`` for the command line: ``pkm-pin: warning: ...`` on stderr (no
    source line), each text also kept in ``said`` (``--json`` outputs list them)."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        said.append(str(message))
        print(f"{PROG}: warning: {message}", file=sys.stderr)

    return show


#: library arguments whose command-line option is not their name with dashes
_OPTIONS = {"xacro_args": "--xacro-arg", "package_dirs": "--package-dir"}


def _cli_message(exc: PkmPinError) -> str:
    """The error as the command line says it: a library argument (``subject_to``) becomes the
    option that gave it (``--subject-to``)."""
    argument = getattr(exc, "argument", None)
    if argument is None:
        return str(exc)
    option = _OPTIONS.get(argument, f"--{argument.replace('_', '-')}")
    return f"{option} {exc.detail}"


def main(argv: list[str] | None = None) -> int:
    """Run ``pkm-pin`` with ``argv`` (default ``sys.argv[1:]``).

    Args:
        argv: Command-line arguments, without the program name.

    Returns:
        The exit status: 0 on success, 2 for a usage error or any
        :class:`~pkm_pin.errors.PkmPinError` (reported as ``pkm-pin: error: ...`` on stderr).
    """
    argv = join_negative_vectors(sys.argv[1:] if argv is None else list(argv))
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help / --version (0) or a usage error (2)
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 2
    args.warnings_said = []  # what the command warned, for its JSON output (options.emit)
    try:
        with warnings.catch_warnings(), sigterm_raises():
            warnings.showwarning = _warnings_to(args.warnings_said)  # restored on leaving
            check_distinct_outputs(args)
            return args.func(args)
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM (interrupts.Terminated)
        name = signal_name(exc)
        print(
            f"{PROG}: {args.command} interrupted by {name}: stopped; files it had finished are "
            "complete, none is half-written",
            file=sys.stderr,
        )
        return 128 + int(getattr(signal, name))
    except PkmPinError as exc:
        notes = "; ".join(getattr(exc, "__notes__", ()))
        print(
            f"{PROG}: error: {_cli_message(exc)}" + (f" ({notes})" if notes else ""),
            file=sys.stderr,
        )
        return 2
    except OSError as exc:  # a late write or read failure (disk full, folder gone): no traceback
        if isinstance(exc, BrokenPipeError):  # e.g. piped into head
            sys.stderr.close()
            return 0
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"{PROG}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
