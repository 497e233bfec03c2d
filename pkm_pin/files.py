"""Every file the package writes goes through one writer: :func:`atomic_write` writes to a
temporary file beside the target, then renames it over the target, so that a failure or an
interrupt never leaves a half-written file at the requested path (the old file, if any, stays
until the new one is complete)."""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write"]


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
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.partial{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path
