"""Mode shapes and static deflections in a meshcat viewer (browser), animated or exported.

::

    import pkm_pin as pp
    from pkm_pin.viewer import Viewer

    robot = pp.load_robot("ur5")                 # geometry=True: the visual meshes are drawn
    model = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
    modes = pp.compute_modes(model, 6)
    with Viewer(model) as v:                     # a meshcat server on 127.0.0.1
        v.add_modes(modes, [1, 2, 3])            # folders "modes/mode 1 (56.23 Hz)", ...
        v.show(2)                                # only mode 2 visible
        v.set_amplitude(0.05, view=2)            # largest nodal translation of mode 2: 5 cm
        v.add_deflection(pp.static_deflection(model, [("tool0", [0, 0, -100, 0, 0, 0])]))
        print(v.url)                             # open it in a browser (nothing here waits)
        v.save_html("modes.html")                # one self-contained page that plays from disk
    # leaving the block (or v.close()) kills the server process

Scene (meshcat paths under ``/meshcat``): ``ground`` (base meshes and the clamp, fixed),
``undeformed`` (the skeleton at rest, faint), ``modes/mode <k> (<f> Hz)`` per mode and
``static/deflection at <frames>`` per deflection, each with ``skeleton/{beams,nodes,com,arms}``
and ``visuals/<geometry>/<node>``. Only the first view is visible at first; the checkboxes of
meshcat's "Open Controls" panel toggle them. The animation is keyframed
(:mod:`meshcat.animation`, looping) so the browser plays it without Python streaming frames:
a mode moves as ``x(t) = a sin(2 pi t / T) phi``, a deflection as ``x(t) = a (1 - cos) / 2 d``
(0 -> a d -> 0), with ``T`` = ``period`` seconds of animation time; see
:mod:`pkm_pin.viewer_scene` for how each object follows the nodes.

Amplitude: ``a`` is chosen so the largest nodal translation is 8 % of the robot's size (the
diagonal of the bounding box of its nodes and meshes), lowered if needed to keep the largest
nodal rotation below 0.35 rad; ``amplitude=`` sets that largest translation in metres instead,
``factor=`` sets ``a`` itself.

The meshcat 0.3.2 server is started here (not with ``meshcat.Visualizer()``, whose web server
listens on every interface) bound to 127.0.0.1 only; it dies with :meth:`Viewer.close`, at
interpreter exit, or within a second of its parent process disappearing.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import subprocess
import sys
import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import PkmPinError, SpecError
from .viewer_scene import (FRAMES, PERIOD, Part, auto_factor, build_scene, factor_for_amplitude,
                           part_motion, shape_extent, time_function)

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
from meshcat.servers.zmqserver import ZMQWebSocketBridge
bridge = ZMQWebSocketBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url)
print("web_url=" + bridge.web_url, flush=True)
null = os.open(os.devnull, os.O_WRONLY)
os.dup2(null, 1)
bridge.run()
"""


class ViewerError(PkmPinError):
    """The meshcat server could not be started or stopped answering."""


def start_server(timeout: float = 30.0):
    """Start a meshcat 0.3.2 server bound to 127.0.0.1 (web and zmq).

    Returns:
        ``(process, zmq_url, web_url)``. The process exits when its parent does.
    """
    import os

    proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER, str(os.getpid())],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                            start_new_session=True)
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
        _stop(proc)
        raise ViewerError(f"the meshcat server did not start (exit status {proc.poll()})")
    atexit.register(_stop, proc)
    return proc, urls["zmq_url"], urls["web_url"]


def _stop(proc, socket=None) -> None:
    if socket is not None:
        with contextlib.suppress(Exception):
            socket.close(linger=0)
    if proc is not None and proc.poll() is None:
        proc.kill()
        with contextlib.suppress(Exception):
            proc.wait(timeout=10)


def _visualizer():
    """A ``meshcat.Visualizer`` on a fresh 127.0.0.1 server (its process at ``.window.server_proc``)."""
    import warnings

    import zmq

    with warnings.catch_warnings():  # meshcat 0.3.2 imports the deprecated zmq.eventloop.ioloop
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        from meshcat.visualizer import ViewerWindow

    proc, zmq_url, web_url = start_server()
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # ViewerWindow prints the URL
            window = ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])
    except Exception:
        _stop(proc)
        raise
    window.server_proc = proc
    window.web_url = web_url
    for opt, val in ((zmq.RCVTIMEO, int(TIMEOUT * 1000)), (zmq.SNDTIMEO, int(TIMEOUT * 1000)), (zmq.LINGER, 0)):
        window.zmq_socket.setsockopt(opt, val)
    return meshcat.Visualizer(window=window)


@dataclass
class View:
    """One animated view: a mode or a static deflection.

    Attributes:
        folder: meshcat folder, e.g. ``"modes/mode 1 (56.23 Hz)"``.
        kind: ``"mode"`` or ``"static"``.
        shape: (n_nodes, 6) nodal shape ``[u r]`` (a mode's ``phi`` or a deflection ``d``).
        factor: ``a``: the view moves as ``x = a f(t) shape``.
        number: mode number (1 = lowest), or None.
        frequency_hz: the mode's frequency (Hz), or None.
        loads: the deflection's ``(frame, wrench)`` loads, or None.
    """

    folder: str
    kind: str
    shape: np.ndarray
    factor: float
    number: int | None = None
    frequency_hz: float | None = None
    loads: tuple | None = None

    @property
    def peak_translation(self) -> float:
        """Largest nodal translation shown, ``a max_k |u_k|`` (m)."""
        return self.factor * shape_extent(self.shape)[0]

    @property
    def peak_rotation(self) -> float:
        """Largest nodal rotation shown, ``a max_k |r_k|`` (rad)."""
        return self.factor * shape_extent(self.shape)[1]

    def as_dict(self) -> dict:
        d = {"folder": self.folder, "kind": self.kind, "factor": float(self.factor),
             "peak_translation_m": float(self.peak_translation), "peak_rotation_rad": float(self.peak_rotation)}
        if self.number is not None:
            d.update(mode=self.number, frequency_hz=float(self.frequency_hz))
        if self.loads is not None:
            d["loads"] = [{"frame": f, "wrench": [float(v) for v in w]} for f, w in self.loads]
        return d


def mode_folder(number: int, frequency_hz: float) -> str:
    """``"modes/mode 3 (123.46 Hz)"``."""
    return f"modes/mode {number} ({frequency_hz:.2f} Hz)"


def _geometry(part: Part):
    import meshcat.geometry as mg

    if part.shape == "mesh":
        return mg.TriangularMeshGeometry(part.vertices, part.faces)
    if part.shape == "cylinder":
        return mg.Cylinder(part.size[0], part.size[1])
    if part.shape == "sphere":
        return mg.Sphere(part.size[0])
    return mg.Box(list(part.size))


def _matrix(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


class Viewer:
    """A meshcat scene of an elastic model: modes and deflections, animated in the browser.

    Args:
        model: the :class:`~pkm_pin.model.ElasticModel` (its configuration is drawn).
        meshes: draw the robot's visual meshes (needs ``load_robot(..., geometry=True)``).
        mesh_opacity: opacity of the meshes, so the beam skeleton shows through.
        period: animation period (s of animation time).
        frames: keyframes per period (a multiple of 4).
        grid: show meshcat's floor grid (at the robot's z = 0) and the world axes.
        background: ``(top_rgb, bottom_rgb)`` of the background gradient (0..1), or None.
        visualizer: an existing ``meshcat.Visualizer`` to draw into (then :meth:`close` leaves
            its server alone); default: start a server on 127.0.0.1.
    """

    def __init__(self, model, *, meshes: bool = True, mesh_opacity: float = 0.5, period: float = PERIOD,
                 frames: int = FRAMES, grid: bool = True, background=None, visualizer=None):
        if frames < 4 or frames % 4:
            raise SpecError(f"frames must be a positive multiple of 4, got {frames}")
        if not period > 0:
            raise SpecError(f"period must be > 0 s, got {period}")
        self.model = model
        self.period, self.frames = float(period), int(frames)
        self.scene = build_scene(model, meshes=meshes, mesh_opacity=mesh_opacity)
        self.views: dict[str, View] = {}
        self._own = visualizer is None
        self.vis = _visualizer() if visualizer is None else visualizer
        proc = getattr(self.vis.window, "server_proc", None) if self._own else None
        self._finalizer = weakref.finalize(self, _stop, proc, self.vis.window.zmq_socket if self._own else None)
        try:
            self._send_static()
            self.set_camera()
            if not grid:
                for name in ("/Grid", "/Axes"):
                    self._call(self.vis[name].set_property, "visible", False)
            if background is not None:
                top, bottom = (np.asarray(c, float).clip(0, 1).tolist() for c in background)
                self._call(self.vis["/Background"].set_property, "top_color", top)
                self._call(self.vis["/Background"].set_property, "bottom_color", bottom)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------------- server
    @property
    def url(self) -> str:
        """The viewer's web address (``http://127.0.0.1:<port>/static/``)."""
        return self.vis.url()

    @property
    def server_process(self) -> subprocess.Popen | None:
        """The meshcat server process (None when drawing into someone else's visualizer)."""
        return getattr(self.vis.window, "server_proc", None) if self._own else None

    @property
    def alive(self) -> bool:
        p = self.server_process
        return p is None or p.poll() is None

    def close(self) -> None:
        """Stop the meshcat server (``Visualizer.close()`` is broken in meshcat 0.3.2)."""
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, fn, *args):
        import zmq

        if self._own and not self._finalizer.alive:
            raise ViewerError("this viewer is closed (its meshcat server was stopped)")
        try:
            return fn(*args)
        except zmq.Again as exc:
            raise ViewerError(f"the meshcat server did not answer within {TIMEOUT:g} s") from exc
        except zmq.ZMQError as exc:
            raise ViewerError(f"meshcat server connection failed: {exc}") from exc

    # -------------------------------------------------------------------------- drawing
    def _draw(self, node, part: Part) -> None:
        import meshcat.geometry as mg

        kw = dict(color=part.color, opacity=part.opacity)
        if part.opacity < 1:  # see-through meshes and reference: behind coincident opaque tubes
            kw.update(transparent=True, depthWrite=False, polygonOffset=True,
                      polygonOffsetFactor=2.0, polygonOffsetUnits=40.0)
        sub = node[part.name]
        self._call(sub.set_object, _geometry(part), mg.MeshLambertMaterial(**kw))
        self._call(sub.set_transform, _matrix(part.rest_R, part.rest_t))

    def _send_static(self) -> None:
        sc = self.scene
        for p in sc.static:
            self._draw(self.vis["ground"], p)
        for p in sc.reference:
            self._draw(self.vis["undeformed"], p)

    def set_camera(self, direction=None, distance: float | None = None) -> None:
        """Aim the default camera at the robot from ``direction`` (world axes), ``distance`` m away.

        The default looks broadside at the robot's longest extent, from slightly above.
        """
        sc = self.scene
        if direction is None:
            P = sc.points - sc.center
            _, _, Vt = np.linalg.svd(P[:, :2] if len(P) > 1 else np.eye(2), full_matrices=False)
            main = Vt[0] if np.linalg.norm(P[:, :2]) > 1e-9 else np.array([1.0, 0.0])
            side = np.array([main[1], -main[0]])
            side = side if side @ np.array([1.0, -1.0]) >= 0 else -side  # from +x / -y
            direction = np.array([side[0] + 0.35 * main[0], side[1] + 0.35 * main[1], 0.4])
        d = np.asarray(direction, float)
        d = d / np.linalg.norm(d)
        dist = 0.7 * sc.size if distance is None else float(distance)
        off = d * dist
        # meshcat 0.3.2's orbit controls look at the world origin: move the scene's centre there
        # instead (the /meshcat root is shifted; the grid stays under the robot's z = 0)
        c = sc.center
        self._call(self.vis.set_transform, _matrix(np.eye(3), -c))
        self._call(self.vis["/Grid"].set_transform, _matrix(np.eye(3), [0.0, 0.0, -c[2]]))
        self._call(self.vis["/Axes"].set_transform, _matrix(np.eye(3), -c))
        # the camera lives in meshcat's y-up "rotated" frame: world (x, y, z) -> (x, z, -y)
        self._call(self.vis["/Cameras/default/rotated/<object>"].set_property, "position",
                   [float(off[0]), float(off[2]), float(-off[1])])

    def _add_view(self, view: View) -> str:
        """Draw a view's parts in its folder (visible if it is the first view); no animation sent."""
        if view.folder in self.views:
            raise SpecError(f"view {view.folder!r} is already shown")
        node = self.vis[view.folder]
        for p in self.scene.moving:
            self._draw(node, p)
        first = not self.views
        self.views[view.folder] = view
        self._call(node.set_property, "visible", first)
        return view.folder

    def _check(self, result) -> None:
        mine, theirs = self.model.structure.nodes, result.model.structure.nodes
        if mine.shape != theirs.shape or not np.allclose(mine, theirs, rtol=0, atol=1e-12):
            raise SpecError("the result belongs to another model or pose (build the Viewer with its model)")

    def _factor(self, shape, amplitude, factor) -> float:
        if factor is not None:
            return float(factor)
        if amplitude is not None:
            if not amplitude > 0:
                raise SpecError(f"amplitude must be > 0 m, got {amplitude}")
            return factor_for_amplitude(shape, amplitude)
        return auto_factor(shape, self.scene.size)

    def add_modes(self, modes, which=None, *, amplitude: float | None = None, factor: float | None = None) -> list[str]:
        """Add modes of a :class:`~pkm_pin.modes.Modes` result, one folder each.

        Args:
            modes: the result of :func:`~pkm_pin.modes.compute_modes` on this viewer's model.
            which: mode numbers (1 = lowest); default all of them.
            amplitude: largest nodal translation shown (m); default automatic.
            factor: the factor ``a`` itself (overrides ``amplitude``).

        Returns:
            The folder names, e.g. ``["modes/mode 1 (56.23 Hz)"]``.
        """
        self._check(modes)
        which = list(range(1, modes.count + 1)) if which is None else [int(k) for k in np.atleast_1d(which)]
        bad = [k for k in which if not 1 <= k <= modes.count]
        if bad:
            raise SpecError(f"mode number(s) {bad} out of range: {modes.count} modes were computed (1..{modes.count})")
        out = []
        for k in which:
            shape = np.asarray(modes.nodal[k - 1], float)
            f = float(modes.frequencies_hz[k - 1])
            out.append(self._add_view(View(mode_folder(k, f), "mode", shape, self._factor(shape, amplitude, factor),
                                           number=k, frequency_hz=f)))
        self._send_animation()
        return out

    def add_deflection(self, deflection, *, amplitude: float | None = None, factor: float | None = None,
                       name: str | None = None) -> str:
        """Add a static deflection (:func:`~pkm_pin.statics.static_deflection`), magnified.

        It animates from the undeformed shape to ``factor * d`` and back; ``amplitude`` (m) sets
        the largest nodal translation shown, default automatic (see the module docstring).

        Returns:
            The folder name, ``"static/deflection at tool0"`` (or ``static/<name>``).
        """
        self._check(deflection)
        shape = np.asarray(deflection.nodal, float)
        frames = ", ".join(dict.fromkeys(f for f, _ in deflection.loads)) or "no load"
        folder = "static/" + (name or f"deflection at {frames}").replace("/", "_")
        out = self._add_view(View(folder, "static", shape, self._factor(shape, amplitude, factor),
                                  loads=tuple(deflection.loads)))
        self._send_animation()
        return out

    def _find(self, view) -> View:
        if isinstance(view, View):
            return view
        if isinstance(view, (int, np.integer)):
            hits = [v for v in self.views.values() if v.number == int(view)]
        else:
            hits = [v for f, v in self.views.items() if f == view or f.split("/", 1)[-1] == view]
            if not hits and view == "static":
                hits = [v for v in self.views.values() if v.kind == "static"]
        if not hits:
            raise SpecError(f"no view {view!r}; shown: {list(self.views)}")
        return hits[0]

    def show(self, view) -> None:
        """Make one view visible and hide the others (a mode number, a folder name or "static")."""
        target = self._find(view)
        for f, v in self.views.items():
            self._call(self.vis[f].set_property, "visible", v is target)

    def set_amplitude(self, amplitude: float | None = None, *, view=None, factor: float | None = None) -> None:
        """Change the amplitude of one view (default: all) and re-send the animation.

        Args:
            amplitude: largest nodal translation (m); None (and no ``factor``): automatic.
            view: a mode number, a folder name, ``"static"``, or None for every view.
            factor: the factor ``a`` itself.
        """
        targets = list(self.views.values()) if view is None else [self._find(view)]
        for v in targets:
            v.factor = self._factor(v.shape, amplitude, factor)
        self._send_animation()

    # ------------------------------------------------------------------------ animation
    def animation(self):
        """The keyframed ``meshcat.animation.Animation`` of every view (what the browser plays).

        Clip of each moving part ``<folder>/<part>``: keyframe ``f`` (time ``f T / frames``)
        holds the part's placement under ``x = factor * time_function(kind)[f] * shape``
        (tracks ``position``, ``quaternion`` [x y z w], and ``scale`` for beams).
        """
        from meshcat.animation import AnimationClip, AnimationTrack, Animation

        fps = self.frames / self.period
        anim = Animation(default_framerate=fps)
        frames = list(range(self.frames + 1))
        st = self.model.structure
        for v in self.views.values():
            s = v.factor * time_function(v.kind, self.frames)
            base = self.vis[v.folder]
            for p in self.scene.moving:
                pos, quat, scale = part_motion(p, st, v.shape, s)
                clip = AnimationClip(fps=fps)
                clip.tracks["position"] = AnimationTrack("position", "vector3", list(frames), pos.tolist())
                clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(frames), quat.tolist())
                if scale is not None:
                    clip.tracks["scale"] = AnimationTrack("scale", "vector3", list(frames), scale.tolist())
                anim.clips[base[p.name].path] = clip
        return anim

    def _send_animation(self) -> None:
        if self.views:
            self._call(self.vis.set_animation, self.animation(), True, float("inf"))

    # --------------------------------------------------------------------------- export
    def html(self) -> str:
        """One self-contained HTML page of the scene (``vis.static_html()``): it plays the
        animation when opened from disk, no server needed."""
        return self._call(self.vis.static_html)

    def save_html(self, path) -> Path:
        """Write :meth:`html` to ``path`` (UTF-8); returns the path."""
        path = Path(path)
        path.write_text(self.html(), encoding="utf-8")
        return path

    def info(self) -> list[dict]:
        """One dict per view (folder, mode, frequency, factor, peak translation/rotation)."""
        return [v.as_dict() for v in self.views.values()]


def show_modes(modes, which=None, **kw) -> Viewer:
    """A :class:`Viewer` of ``modes.model`` showing the modes ``which`` (default all).

    Keyword arguments go to :class:`Viewer` (meshes, mesh_opacity, period, frames) and to
    :meth:`Viewer.add_modes` (amplitude, factor).
    """
    add = {k: kw.pop(k) for k in ("amplitude", "factor") if k in kw}
    v = Viewer(modes.model, **kw)
    try:
        v.add_modes(modes, which, **add)
    except BaseException:
        v.close()
        raise
    return v


def show_deflection(deflection, **kw) -> Viewer:
    """A :class:`Viewer` of ``deflection.model`` showing the magnified static deflection."""
    add = {k: kw.pop(k) for k in ("amplitude", "factor", "name") if k in kw}
    v = Viewer(deflection.model, **kw)
    try:
        v.add_deflection(deflection, **add)
    except BaseException:
        v.close()
        raise
    return v


def export_html(path, modes=None, which=None, deflection=None, **kw) -> Path:
    """Write one self-contained page of modes and/or a deflection; the server is stopped after.

    Args:
        path: output ``.html`` file.
        modes, which: a :class:`~pkm_pin.modes.Modes` and the mode numbers to show.
        deflection: a :class:`~pkm_pin.statics.Deflection`.
        **kw: :class:`Viewer` options and ``amplitude``.
    """
    if modes is None and deflection is None:
        raise SpecError("export_html needs modes or a deflection")
    amplitude = kw.pop("amplitude", None)
    with Viewer((modes or deflection).model, **kw) as v:
        if modes is not None:
            v.add_modes(modes, which, amplitude=amplitude)
        if deflection is not None:
            v.add_deflection(deflection, amplitude=amplitude)
        return v.save_html(path)
