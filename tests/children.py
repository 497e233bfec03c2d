"""Child processes of the tests see Ctrl-C however the suite was started.

A suite started in the background (``trap "" INT``, ``nohup``, a CI runner's job control) passes
SIGINT as *ignored* to every child it starts, and a Python started with SIGINT ignored installs
no KeyboardInterrupt handler: a test that sends SIGINT to such a child would see it ignored.
"""

from __future__ import annotations

import signal


def default_sigint() -> None:
    """``preexec_fn`` of a child that is sent SIGINT: the signal's default action again."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
