"""Files in and out. Every file the package writes goes through one writer:
:func:`atomic_write` writes to a temporary file beside the target, then renames it over the
target, so that a failure or an interrupt never leaves a half-written file at the requested
path (the old file, if any, stays until the new one is complete). Every file a user names is
read through :func:`read_input` (or checked by :func:`input_problem`): a regular file of at
most :data:`MAX_INPUT_BYTES`, never a device, a FIFO or a folder (no unbounded read)."""

from __future__ import annotations

import contextlib
import os
import stat
import uuid
from collections.abc import Callable
from pathlib import Path

__all__ = ["MAX_INPUT_BYTES", "atomic_write", "input_problem", "read_input"]

#: the largest file a user may name as an input (a spec, a CSV, a URDF, a mesh), bytes
MAX_INPUT_BYTES = 256 * 2**20


def input_problem(path, limit: int = MAX_INPUT_BYTES) -> str | None:
    """Why ``path`` cannot be read as an input file (missing, not a regular file, too large),
    or None. Reads nothing."""
    path = Path(path)
    try:
        st = path.stat()
    except OSError as exc:
        return f"does not open ({exc.strerror or exc})"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file (a folder, a device or a FIFO)"
    if st.st_size > limit:
        return f"is {st.st_size / 2**20:.0f} MiB, more than the {limit >> 20} MiB an input may be"
    return None


def read_input(path, error: type[Exception], what: str, limit: int = MAX_INPUT_BYTES) -> str:
    """The text of an input file (UTF-8), checked by :func:`input_problem` before the read.

    Raises:
        error: ``f"cannot read {what} {path}: ..."`` for a file that cannot be read (never
            its content).
    """
    problem = input_problem(path, limit)
    if problem is None:
        try:
            return Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            problem = f"does not read as text ({exc})"
    raise error(f"cannot read {what} {str(path)!r}: it {problem}")


def atomic_write(path, write: Callable[[Path], object]) -> Path:
    """``write(tmp)`` to a temporary file beside ``path`` (same folder, same suffix: writers
    that choose the format by it, matplotlib and numpy, see the same), then rename it to
    ``path``.

    Args:
        path: the file to write.
        write: writes a file at the path it is given.

    Returns:
        ``path``.

    Raises:
        Whatever ``write`` raises (OSError for a full disk, KeyboardInterrupt, ...): the
        temporary file is removed and ``path`` is left as it was.
    """
    return atomic_write_all([(path, write)])[0]


def atomic_write_all(items) -> list[Path]:
    """Write a set of files that belong together (a Matrix Market export) whole or not at all:
    every ``write(tmp)`` to its temporary file beside its path first, then every rename.

    Args:
        items: ``(path, write)`` pairs, as for :func:`atomic_write`.

    Returns:
        The paths, in order.

    Raises:
        Whatever a ``write`` raises: every temporary file is removed and no path is touched.
    """
    items = [(Path(path), write) for path, write in items]
    tag = uuid.uuid4().hex[:8]
    tmps = [p.with_name(f".{p.stem}.{tag}.partial{p.suffix}") for p, _ in items]
    try:
        for (_, write), tmp in zip(items, tmps):
            write(tmp)
        for (path, _), tmp in zip(items, tmps):
            os.replace(tmp, path)
    except BaseException:
        for tmp in tmps:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    return [p for p, _ in items]
