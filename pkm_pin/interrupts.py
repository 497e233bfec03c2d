"""How a long run is stopped: SIGINT raises ``KeyboardInterrupt`` (Python's own), SIGTERM a
:class:`Terminated` (a ``KeyboardInterrupt`` too) while :func:`sigterm_raises` is active, so
that one ``except KeyboardInterrupt`` stops cleanly on both and tells them apart. The command
line holds it for every command (exit 130 / 143); a map holds it while its rows run (it keeps
the rows done: a partial map)."""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Terminated", "signal_name", "sigterm_raises"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread while :func:`sigterm_raises` is active."""


def _raise_terminated(signum, frame):
    raise Terminated


def signal_name(exc: KeyboardInterrupt) -> str:
    """``"SIGTERM"`` for a :class:`Terminated`, else ``"SIGINT"``."""
    return "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"


@contextlib.contextmanager
def sigterm_raises():
    """While active, SIGTERM raises :class:`Terminated`; the previous handler comes back after.

    Only in the main thread, and only over SIGTERM's default action or this module's own
    handler (nested uses are one): a program's own handler, or an ignored SIGTERM, is left
    alone.
    """
    current = signal.getsignal(signal.SIGTERM)
    install = threading.current_thread() is threading.main_thread() and current in (
        signal.SIG_DFL,
        _raise_terminated,
    )
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if install else None
    try:
        yield
    finally:
        if install:
            signal.signal(signal.SIGTERM, previous)
