"""Exported viewer pages: read their meshcat commands back, and render them in headless Chromium.

A page from :meth:`pkm_pin.viewer.Viewer.save_html` holds meshcat's viewer script and the
scene's meshcat commands, compact (:mod:`pkm_pin.viewer.page`); :func:`page_commands` decodes
them (exactly as meshcat wrote them), :func:`page_animation` returns the ``set_animation``
command (clip per path).

:class:`HeadlessPage` opens a page from disk (``file://``) in Debian's headless Chromium and
drives it over the Chrome DevTools protocol (a websocket on 127.0.0.1, tornado's client): wait
until the scene and animation are loaded, read the animation clock, pause and seek the
animation (``viewer.animator``), take PNG screenshots. Chromium runs with
:data:`CHROMIUM_FLAGS` (no sandbox, no GPU, no network services, a fresh profile, WebGL on
SwiftShader through ANGLE); ``offline=True`` also cuts it off the network (DevTools network
emulation offline, every host name unresolvable), to show that a page needs nothing but itself.
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from pkm_pin.viewer.page import page_commands

#: Chromium flags of :class:`HeadlessPage` (``--user-data-dir`` and the port are added)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-extensions",
    "--disable-default-apps",
    "--mute-audio",
    "--hide-scrollbars",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--remote-debugging-address=127.0.0.1",
    "--remote-debugging-port=0",
)
CANDIDATES = (
    "/usr/bin/chromium",
    "chromium",
    "chromium-browser",
    "google-chrome",
    "chrome-headless-shell",
)


def page_animation(html: str) -> dict | None:
    """The last ``set_animation`` command of a page:
    ``{"animations": [{"path", "clip"}], "options"}``."""
    anims = [c for c in page_commands(html) if c.get("type") == "set_animation"]
    return anims[-1] if anims else None


def find_chromium() -> str | None:
    """Path of a Chromium binary: ``$PKM_PIN_CHROMIUM``, else the first of :data:`CANDIDATES`."""
    env = os.environ.get("PKM_PIN_CHROMIUM")
    for c in ((env,) if env else ()) + CANDIDATES:
        p = shutil.which(c) if not os.path.isabs(c) else (c if os.access(c, os.X_OK) else None)
        if p:
            return p
    return None


class BrowserError(RuntimeError):
    """Headless Chromium failed (did not start, page did not load, protocol error)."""


class HeadlessPage:
    """One exported page in headless Chromium, driven over the DevTools protocol.

    Args:
        path: the ``.html`` file (opened as ``file://``).
        size: viewport (width, height) in px.
        chromium: binary (default :func:`find_chromium`).
        timeout: seconds for start-up, loading and each command.
        offline: no network at all (see the module docstring).
        ready: a JavaScript condition the page meets once loaded (default: meshcat's
            ``viewer`` exists; the workspace explorer sets ``explorer_ready``).

    Use as a context manager; :meth:`close` kills Chromium and removes its profile.
    """

    def __init__(
        self,
        path,
        size=(800, 600),
        chromium: str | None = None,
        timeout: float = 60.0,
        offline: bool = False,
        ready: str = "typeof viewer !== 'undefined'",
    ):
        exe = chromium or find_chromium()
        if exe is None:
            raise BrowserError(
                "no Chromium found (apt-get install chromium, or set PKM_PIN_CHROMIUM)"
            )
        self.timeout = float(timeout)
        self.size = (int(size[0]), int(size[1]))
        self.profile = tempfile.mkdtemp(prefix="pkm_pin_chromium_")
        self.log = open(Path(self.profile) / "chromium.log", "wb")
        url = Path(path).resolve().as_uri()
        self.proc = subprocess.Popen(
            [
                exe,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={self.profile}",
                f"--window-size={self.size[0]},{self.size[1]}",
                *(("--host-resolver-rules=MAP * ~NOTFOUND",) if offline else ()),
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=self.log,
            stderr=self.log,
            start_new_session=True,
        )
        self.loop = asyncio.new_event_loop()
        self._id = 0
        try:
            port_file = Path(self.profile) / "DevToolsActivePort"
            deadline = time.monotonic() + self.timeout
            while not (port_file.is_file() and len(port_file.read_text().split()) >= 2):
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    raise BrowserError(
                        f"Chromium did not start (status {self.proc.poll()}); log {self.log.name}"
                    )
                time.sleep(0.05)
            port = int(port_file.read_text().split()[0])
            page = self._page_target(port, deadline)
            self.ws = self._run(self._connect(page))
            self.send(
                "Emulation.setDeviceMetricsOverride",
                width=self.size[0],
                height=self.size[1],
                deviceScaleFactor=1,
                mobile=False,
            )
            if offline:
                self.send("Network.enable")
                self.send(
                    "Network.emulateNetworkConditions",
                    offline=True,
                    latency=0,
                    downloadThroughput=-1,
                    uploadThroughput=-1,
                )
            self.send("Page.navigate", url=url)
            self.wait_for(f"({ready}) && document.readyState === 'complete'")
        except BaseException:
            self.close()
            raise

    def _page_target(self, port, deadline) -> str:
        import urllib.request

        while time.monotonic() < deadline:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if pages:
                return pages[0]["webSocketDebuggerUrl"]
            time.sleep(0.05)
        raise BrowserError("Chromium has no page target")

    @staticmethod
    async def _connect(url):
        from tornado.websocket import websocket_connect

        return await websocket_connect(url, max_message_size=1 << 30)

    def _run(self, coro, timeout=None):
        return self.loop.run_until_complete(asyncio.wait_for(coro, timeout or self.timeout))

    async def _call(self, mid, text):
        await self.ws.write_message(text)
        while True:
            msg = await self.ws.read_message()
            if msg is None:
                return None
            data = json.loads(msg)
            if data.get("id") == mid:
                return data

    def send(self, method: str, **params) -> dict:
        """One DevTools command; returns its ``result`` (events in between are dropped)."""
        self._id += 1
        data = self._run(
            self._call(self._id, json.dumps({"id": self._id, "method": method, "params": params}))
        )
        if data is None:
            raise BrowserError(f"Chromium closed the connection during {method}")
        if "error" in data:
            raise BrowserError(f"{method}: {data['error']}")
        return data.get("result", {})

    def eval(self, expression: str):
        """Evaluate JavaScript in the page (promises awaited); returns its JSON value."""
        r = self.send(
            "Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True
        )
        if "exceptionDetails" in r:
            raise BrowserError(
                f"JavaScript error in {expression!r}: {r['exceptionDetails'].get('text')} "
                f"{r['exceptionDetails'].get('exception', {}).get('description', '')}"
            )
        return r.get("result", {}).get("value")

    def wait_for(self, condition: str, timeout: float | None = None) -> None:
        """Poll a JavaScript condition until it is true."""
        deadline = time.monotonic() + (timeout or self.timeout)
        last = None
        while True:
            try:
                if self.eval(f"!!({condition})"):
                    return
            except BrowserError as exc:  # e.g. the page is still navigating
                last = exc
            if time.monotonic() > deadline:
                try:  # the page's loader keeps its error (pkm_pin.viewer.page)
                    last = self.eval("window.pkm_pin_error || null") or last
                except BrowserError:
                    pass
                raise BrowserError(f"timed out waiting for {condition!r} ({last})")
            time.sleep(0.05)

    def wait_for_animation(self, timeout: float | None = None) -> int:
        """Wait until the page's animation is loaded (every command ran); its clip count."""
        self.wait_for("viewer.animator.actions.length > 0", timeout)
        return int(self.eval("viewer.animator.actions.length"))

    def animation_state(self) -> dict:
        """``{"playing", "time", "duration"}`` of the page's animation (s)."""
        return self.eval(
            "({playing: viewer.animator.playing, duration: viewer.animator.duration,"
            " time: viewer.animator.actions.reduce((a, x) => Math.max(a, x.time), 0)})"
        )

    def seek(self, t: float) -> None:
        """Pause the animation at time ``t`` (s) and wait until that frame is drawn."""
        self.eval(
            f"viewer.animator.pause(); viewer.animator.seek({float(t)!r}); viewer.set_dirty();"
            " new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))"
        )

    def screenshot(self) -> bytes:
        """PNG of the viewport."""
        self.eval(
            "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))"
        )
        return base64.b64decode(self.send("Page.captureScreenshot", format="png")["data"])

    def close(self) -> None:
        ws = getattr(self, "ws", None)
        if ws is not None:
            ws.close()
            self.ws = None
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, 9)
            except (ProcessLookupError, PermissionError):
                self.proc.kill()
            self.proc.wait(timeout=10)
        if not self.loop.is_closed():
            self.loop.close()
        self.log.close()
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def screenshots(
    path, times, size=(800, 600), chromium: str | None = None, timeout: float = 60.0
) -> list[bytes]:
    """PNG screenshots of an exported page with its animation paused at each of ``times`` (s)."""
    with HeadlessPage(path, size=size, chromium=chromium, timeout=timeout) as page:
        page.wait_for_animation()
        out = []
        for t in times:
            page.seek(t)
            out.append(page.screenshot())
        return out
