"""The viewer's meshcat server: a child process bound to 127.0.0.1, and the connection to it.

The meshcat 0.3.2 server is started here (:func:`start_server`, not with
``meshcat.Visualizer()``, whose web server listens on every interface) bound to 127.0.0.1 only;
it dies with :func:`stop_server`, at interpreter exit, or within a second of its parent process
disappearing. :func:`new_visualizer` connects a ``meshcat.Visualizer`` to a fresh server, and
:func:`call` turns the connection's failures (no answer within :data:`TIMEOUT`) into
:class:`ViewerError`.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import shutil
import subprocess
import sys

from pkm_pin.errors import ViewerError

#: seconds to wait for the meshcat server to answer one command
TIMEOUT = 60.0

_SERVER = r"""
import os, sys, threading, time
import tornado.web
_listen = tornado.web.Application.listen
def _local(self, port, address=None, **kw):
    return _listen(self, port, address="127.0.0.1", **kw)
tornado.web.Application.listen = _local
parent = int(sys.argv[1])
def _watch():
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(0)
threading.Thread(target=_watch, daemon=True).start()
from meshcat.servers.zmqserver import StaticFileHandlerNoCache, ZMQWebSocketBridge
if len(sys.argv) > 2:  # the package's own pages (the live page with its panel), same origin
    _make_app = ZMQWebSocketBridge.make_app
    def _with_pages(self, folder=sys.argv[2]):
        app = _make_app(self)
        app.add_handlers(r".*", [(r"/pkm-pin/(.*)", StaticFileHandlerNoCache, {"path": folder})])
        return app
    ZMQWebSocketBridge.make_app = _with_pages
bridge = ZMQWebSocketBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url)
print("web_url=" + bridge.web_url, flush=True)
null = os.open(os.devnull, os.O_WRONLY)
os.dup2(null, 1)
bridge.run()
"""


def start_server(timeout: float = 30.0, pages: str | None = None):
    """Start a meshcat 0.3.2 server bound to 127.0.0.1 (web and zmq); with ``pages`` (a
    folder) it also serves that folder's files under ``/pkm-pin/`` (the live page).

    Returns:
        ``(process, zmq_url, web_url)``. The process exits when its parent does.

    Raises:
        ViewerError: the server did not print its addresses.
    """
    proc = subprocess.Popen(
        [sys.executable, "-u", "-c", _SERVER, str(os.getpid()), *([pages] if pages else [])],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    urls = {}
    try:
        for _ in range(2000):
            line = proc.stdout.readline().decode("utf-8", "replace").strip()
            if not line and proc.poll() is not None:
                break
            if "=" in line:
                key, value = line.split("=", 1)
                urls[key] = value
            if "web_url" in urls:
                break
    finally:
        proc.stdout.close()
    if "web_url" not in urls or "zmq_url" not in urls:
        stop_server(proc)
        raise ViewerError(f"the meshcat server did not start (exit status {proc.poll()})")
    atexit.register(stop_server, proc)
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc, socket=None) -> None:
    """Close the zmq ``socket`` (if any) and kill the server process ``proc`` (if running)."""
    if socket is not None:
        with contextlib.suppress(Exception):
            socket.close(linger=0)
    if proc is not None and proc.poll() is None:
        proc.kill()
        with contextlib.suppress(Exception):
            proc.wait(timeout=10)


def new_visualizer():
    """A ``meshcat.Visualizer`` on a fresh 127.0.0.1 server (process: ``.window.server_proc``)."""
    import warnings

    import zmq

    with warnings.catch_warnings():  # meshcat 0.3.2 imports the deprecated zmq.eventloop.ioloop
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        from meshcat.visualizer import ViewerWindow

    import tempfile

    pages = tempfile.mkdtemp(prefix="pkm_pin_live_")
    atexit.register(shutil.rmtree, pages, True)
    proc, zmq_url, web_url = start_server(pages=pages)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # ViewerWindow prints the URL
            window = ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])
    except Exception:
        stop_server(proc)
        raise
    window.server_proc = proc
    window.web_url = web_url
    window.pages = pages  # the folder the server serves under /pkm-pin/
    for opt, val in (
        (zmq.RCVTIMEO, int(TIMEOUT * 1000)),
        (zmq.SNDTIMEO, int(TIMEOUT * 1000)),
        (zmq.LINGER, 0),
    ):
        window.zmq_socket.setsockopt(opt, val)
    return meshcat.Visualizer(window=window)


def call(fn, *args):
    """``fn(*args)``, one meshcat command; a server that does not answer: :class:`ViewerError`."""
    import zmq

    try:
        return fn(*args)
    except zmq.Again as exc:
        raise ViewerError(f"the meshcat server did not answer within {TIMEOUT:g} s") from exc
    except zmq.ZMQError as exc:
        raise ViewerError(f"meshcat server connection failed: {exc}") from exc
