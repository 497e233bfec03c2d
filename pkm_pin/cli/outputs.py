"""Files the command line writes: each output path checked before the work
(:func:`output_path`), no two options naming one file (:func:`check_distinct_outputs`), and a
late failure kept from losing the results (:func:`write_safely`).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from pkm_pin.cli.options import PROG
from pkm_pin.errors import OptionError

__all__ = ["OUTPUT_OPTIONS", "check_distinct_outputs", "output_path", "write_safely"]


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
    if path.is_dir():
        raise OptionError(f"{what} {text!r}: a folder of that name exists there")
    if path.exists() and not path.is_file():
        raise OptionError(
            f"{what} {text!r}: it exists and is not a regular file (a FIFO or a device)"
        )
    if path.exists() and not os.access(path, os.W_OK):
        raise OptionError(f"{what} {text!r}: the file exists and is not writable")
    try:  # what os.access cannot tell (root, /proc, /sys, a read-only mount): try it
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pkm_pin_probe_")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OptionError(
            f"{what} {text!r}: cannot write in folder {str(folder)!r} ({exc.strerror or exc})"
        ) from None
    return path


#: the options that name a file a command writes
OUTPUT_OPTIONS = ("plot", "energy_plot", "npz", "out", "csv", "html", "history")


def check_distinct_outputs(args: argparse.Namespace) -> None:
    """Refuse two output options naming the same file (one would overwrite the other).

    Raises:
        OptionError: Naming both options and the file.
    """
    seen: dict[Path, str] = {}
    for name in OUTPUT_OPTIONS:
        value = getattr(args, name, None)
        if not isinstance(value, str):
            continue
        path = Path(value).expanduser().resolve()
        if path in seen:
            a, b = (f"--{n.replace('_', '-')}" for n in (seen[path], name))
            raise OptionError(f"{a} and {b} both write {value!r}: give them different files")
        seen[path] = name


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
        fallback = Path(tempfile.mkdtemp(prefix="pkm_pin_")) / path.name
        write(fallback)
        print(
            f"{PROG}: warning: could not write {what} {str(path)!r} ({exc.strerror or exc}); "
            f"written to {fallback} instead",
            file=sys.stderr,
        )
        return fallback
