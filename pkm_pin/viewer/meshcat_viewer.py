"""Modes, static deflections and motions in a meshcat viewer (browser), animated or exported.

::

    import pkm_pin as pp
    from pkm_pin.viewer.meshcat_viewer import Viewer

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
``static/deflection at <frames>`` per deflection, ``motion/<frame> (<duration> s)`` per motion
(also ``ghost/`` and ``paths/``, :mod:`pkm_pin.viewer.motion_view`), each with
``skeleton/{beams,nodes,com,arms}`` and ``visuals/<geometry>/<node>``. Only the first view is
visible at first; an exported page's own panel (:mod:`pkm_pin.viewer.panel`) switches them.

How it works: the scene is built by :mod:`pkm_pin.viewer.scene`, its parts follow the nodes as
:mod:`pkm_pin.viewer.motion` says, the browser plays a keyframed loop
(:mod:`pkm_pin.viewer.animation`: a mode moves as ``x(t) = a sin(2 pi t / T) phi``, a deflection
as ``x(t) = a (1 - cos) / 2 d``, ``T`` = ``period``; a motion in real time), ``a`` is chosen by
:mod:`pkm_pin.viewer.amplitude` (8 % of the robot's size by default; ``amplitude=`` in metres,
``factor=`` itself), and the server runs on 127.0.0.1 only (:mod:`pkm_pin.viewer.server`).
"""

from __future__ import annotations

import subprocess
import weakref
from pathlib import Path

import numpy as np

from pkm_pin.errors import OptionError, ViewerError
from pkm_pin.files import atomic_write
from pkm_pin.viewer.amplitude import choose_factor
from pkm_pin.viewer.animation import FRAMES, PERIOD, View, keyframes, mode_folder
from pkm_pin.viewer.draw import aim_camera, draw_part, set_backdrop
from pkm_pin.viewer.motion_view import motion_view
from pkm_pin.viewer.page import compact_page
from pkm_pin.viewer.panel import page_panel
from pkm_pin.viewer.scene import build_scene
from pkm_pin.viewer.server import call, new_visualizer, stop_server


class Viewer:
    """A meshcat scene of an elastic model: modes and deflections, animated in the browser.

    Args:
        model: the :class:`~pkm_pin.elastic.model.ElasticModel` (its configuration is drawn).
        meshes: draw the robot's visual meshes (needs ``load_robot(..., geometry=True)``).
        mesh_opacity: opacity of the meshes, so the beam skeleton shows through.
        period: animation period (s of animation time).
        frames: keyframes per period (a multiple of 4).
        grid: show meshcat's floor grid (at the robot's z = 0) and the world axes.
        background: ``(top_rgb, bottom_rgb)`` of the background gradient (0..1), or None.
        visualizer: an existing ``meshcat.Visualizer`` to draw into (then :meth:`close` leaves
            its server alone); default: start a server on 127.0.0.1.
    """

    def __init__(
        self,
        model,
        *,
        meshes: bool = True,
        mesh_opacity: float = 0.5,
        period: float = PERIOD,
        frames: int = FRAMES,
        grid: bool = True,
        background=None,
        visualizer=None,
    ):
        if frames < 4 or frames % 4:
            raise OptionError(f"frames must be a positive multiple of 4, got {frames}")
        if not period > 0:
            raise OptionError(f"period must be > 0 s, got {period}")
        self.model = model
        self.period, self.frames = float(period), int(frames)
        self.scene = build_scene(model, meshes=meshes, mesh_opacity=mesh_opacity)
        self.views: dict[str, View] = {}
        self._own = visualizer is None
        self.vis = new_visualizer() if visualizer is None else visualizer
        proc = getattr(self.vis.window, "server_proc", None) if self._own else None
        self._finalizer = weakref.finalize(
            self, stop_server, proc, self.vis.window.zmq_socket if self._own else None
        )
        try:  # camera first: a browser that connects gets it before the meshes (aim_camera)
            self.set_camera()
            set_backdrop(self._call, self.vis, grid, background)
            for p in self.scene.static:
                draw_part(self._call, self.vis["ground"], p)
            for p in self.scene.reference:
                draw_part(self._call, self.vis["undeformed"], p)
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
        """Whether the meshcat server still runs (always True for someone else's visualizer)."""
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
        if self._own and not self._finalizer.alive:
            raise ViewerError("this viewer is closed (its meshcat server was stopped)")
        return call(fn, *args)

    # ------------------------------------------------------------------------- views
    def set_camera(self, direction=None, distance: float | None = None) -> None:
        """Aim the default camera at the robot from ``direction`` (world axes), ``distance`` m away.

        The default looks broadside at the robot's longest extent, from slightly above, from
        0.7 times the robot's size.
        """
        aim_camera(self._call, self.vis, self.scene, direction, distance)

    def _add_view(self, view: View) -> str:
        """Draw a view's parts in its folder (visible if it is the first view); no animation."""
        if view.folder in self.views:
            raise OptionError(f"view {view.folder!r} is already shown")
        node = self.vis[view.folder]
        for p in view.parts(self.scene) + view.decorations(self.scene):
            draw_part(self._call, node, p)
        self.views[view.folder] = view
        if len(self.views) == 1:  # the first view is the visible one
            self.show(view)
        else:
            self._call(node.set_property, "visible", False)
        return view.folder

    def _check(self, result) -> None:
        mine, theirs = self.model.structure.nodes, result.model.structure.nodes
        if mine.shape != theirs.shape or not np.allclose(mine, theirs, rtol=0, atol=1e-12):
            raise OptionError(
                "the result belongs to another model or pose (build the Viewer with its model)"
            )

    def _factor(self, shape, amplitude, factor) -> float:
        return choose_factor(shape, self.scene.size, amplitude, factor)

    def add_modes(
        self, modes, which=None, *, amplitude: float | None = None, factor: float | None = None
    ) -> list[str]:
        """Add modes of a :class:`~pkm_pin.analysis.modal.Modes` result, one folder each.

        Args:
            modes: the result of :func:`~pkm_pin.analysis.modal.compute_modes` on this viewer's
                model.
            which: mode numbers (1 = lowest); default all of them.
            amplitude: largest nodal translation shown (m); default automatic.
            factor: the factor ``a`` itself (overrides ``amplitude``).

        Returns:
            The folder names, e.g. ``["modes/mode 1 (56.23 Hz)"]``.
        """
        self._check(modes)
        which = (
            list(range(1, modes.count + 1))
            if which is None
            else [int(k) for k in np.atleast_1d(which)]
        )
        bad = [k for k in which if not 1 <= k <= modes.count]
        if bad:
            raise OptionError(
                f"mode number(s) {bad} out of range: {modes.count} modes were computed "
                f"(1..{modes.count})"
            )
        out = []
        for k in which:
            shape = np.asarray(modes.nodal[k - 1], float)
            f = float(modes.frequencies_hz[k - 1])
            out.append(
                self._add_view(
                    View(
                        mode_folder(k, f),
                        "mode",
                        shape,
                        self._factor(shape, amplitude, factor),
                        number=k,
                        frequency_hz=f,
                    )
                )
            )
        self._send_animation()
        return out

    def add_deflection(
        self,
        deflection,
        *,
        amplitude: float | None = None,
        factor: float | None = None,
        name: str | None = None,
    ) -> str:
        """Add a static deflection (:func:`~pkm_pin.analysis.statics.static_deflection`), magnified.

        It animates from the undeformed shape to ``factor * d`` and back; ``amplitude`` (m) sets
        the largest nodal translation shown, default automatic (see the module docstring).

        Returns:
            The folder name, ``"static/deflection at tool0"`` (or ``static/<name>``).
        """
        self._check(deflection)
        shape = np.asarray(deflection.nodal, float)
        frames = ", ".join(dict.fromkeys(f for f, _ in deflection.loads)) or "no load"
        folder = "static/" + (name or f"deflection at {frames}").replace("/", "_")
        out = self._add_view(
            View(
                folder,
                "static",
                shape,
                self._factor(shape, amplitude, factor),
                loads=tuple(deflection.loads),
            )
        )
        self._send_animation()
        return out

    def add_motion(
        self,
        response,
        *,
        amplitude: float | None = None,
        factor: float | None = None,
        every: int | None = None,
        ghost: bool = True,
        paths: bool = True,
    ) -> str:
        """Add a motion (an elastic :class:`~pkm_pin.analysis.response.Response`), in real time:
        ``q(t)`` plus the magnified deviation, a rigid ghost, the frame's paths as lines. The
        model must be of the response's layout (any configuration will do), e.g.
        ``Viewer(build_model(response.layout, response.q[0]))``.

        Args:
            response: the response (with its ``q`` and ``nodal``).
            amplitude, factor, every, ghost, paths: see
                :func:`~pkm_pin.viewer.motion_view.motion_view` (``amplitude`` in m).

        Returns:
            The folder name, e.g. ``"motion/tool0 (1 s)"``.
        """
        options = dict(amplitude=amplitude, factor=factor, every=every, ghost=ghost, paths=paths)
        out = self._add_view(motion_view(response, self.scene, **options))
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
            raise OptionError(f"no view {view!r}; shown: {list(self.views)}")
        return hits[0]

    def show(self, view) -> None:
        """Make one view visible and hide the others (a mode number, a folder name or "static")."""
        target = self._find(view)
        for f, v in self.views.items():
            self._call(self.vis[f].set_property, "visible", v is target)
        if any(v.kind == "motion" for v in self.views.values()):  # undeformed: hidden for a motion
            self._call(self.vis["undeformed"].set_property, "visible", target.kind != "motion")

    def set_amplitude(
        self, amplitude: float | None = None, *, view=None, factor: float | None = None
    ) -> None:
        """Change the amplitude of one view (default: all) and re-send the animation.

        Args:
            amplitude: largest nodal translation (m); None (and no ``factor``): automatic.
            view: a mode number, a folder name, ``"static"``, or None for every view.
            factor: the factor ``a`` itself.
        """
        targets = list(self.views.values()) if view is None else [self._find(view)]
        for v in targets:
            v.factor = self._factor(v.shape, amplitude, factor)
            for p in v.decorations(self.scene):  # a motion's magnified path
                draw_part(self._call, self.vis[v.folder], p)
        self._send_animation()

    # ------------------------------------------------------------------------ animation
    def animation(self):
        """The keyframed ``meshcat.animation.Animation`` of every view (what the browser plays).

        See :func:`pkm_pin.viewer.animation.keyframes` (one clip per moving part of each view).
        """
        return keyframes(self.views.values(), self.scene, self.vis, self.frames, self.period)

    def _send_animation(self) -> None:
        if self.views:
            self._call(self.vis.set_animation, self.animation(), True, float("inf"))

    # --------------------------------------------------------------------------- export
    def html(self) -> str:
        """The scene as one self-contained page that plays from disk (:mod:`.page`, its panel
        :mod:`.panel`)."""
        return compact_page(self._call(self.vis.static_html), page_panel(self))

    def save_html(self, path) -> Path:
        """Write :meth:`html` to ``path`` (UTF-8); returns the path."""
        text = self.html()
        return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))

    def info(self) -> list[dict]:
        """One dict per view (folder, mode, frequency, factor, peak translation/rotation)."""
        return [v.as_dict() for v in self.views.values()]


def _viewer_showing(result, kw: dict, add_keys, add) -> Viewer:
    """A :class:`Viewer` of ``result.model`` after ``add(viewer, **options)`` (closed on failure).

    ``kw`` holds the :class:`Viewer` options and, under ``add_keys``, the options of ``add``.
    """
    options = {k: kw.pop(k) for k in add_keys if k in kw}
    v = Viewer(result.model, **kw)
    try:
        add(v, **options)
    except BaseException:
        v.close()
        raise
    return v


def show_modes(modes, which=None, **kw) -> Viewer:
    """A :class:`Viewer` of ``modes.model`` showing the modes ``which`` (default all).

    Keyword arguments go to :class:`Viewer` (meshes, mesh_opacity, period, frames) and to
    :meth:`Viewer.add_modes` (amplitude, factor).
    """
    return _viewer_showing(
        modes, kw, ("amplitude", "factor"), lambda v, **o: v.add_modes(modes, which, **o)
    )


def show_deflection(deflection, **kw) -> Viewer:
    """A :class:`Viewer` of ``deflection.model`` showing the magnified static deflection.

    Keyword arguments go to :class:`Viewer` and to :meth:`Viewer.add_deflection` (amplitude,
    factor, name).
    """
    return _viewer_showing(
        deflection,
        kw,
        ("amplitude", "factor", "name"),
        lambda v, **o: v.add_deflection(deflection, **o),
    )


def export_html(path, modes=None, which=None, deflection=None, **kw) -> Path:
    """Write one self-contained page of modes and/or a deflection; the server is stopped after.

    Args:
        path: output ``.html`` file.
        modes, which: a :class:`~pkm_pin.analysis.modal.Modes` and the mode numbers to show.
        deflection: a :class:`~pkm_pin.analysis.statics.Deflection`.
        **kw: :class:`Viewer` options and ``amplitude``.
    """
    if modes is None and deflection is None:
        raise OptionError("export_html needs modes or a deflection")
    amplitude = kw.pop("amplitude", None)
    with Viewer((modes or deflection).model, **kw) as v:
        if modes is not None:
            v.add_modes(modes, which, amplitude=amplitude)
        if deflection is not None:
            v.add_deflection(deflection, amplitude=amplitude)
        return v.save_html(path)
