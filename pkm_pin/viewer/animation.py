"""The viewer's views and their keyframed animation (:mod:`meshcat.animation`, looping).

A *view* (:class:`View`: one mode, or a static deflection) moves as ``x(t) = a f(t) shape``,
``f`` sampled at ``frames + 1`` keyframes over one period ``T`` (:func:`time_function`):
``f = sin(2 pi t/T)`` for a mode, ``f = (1 - cos(2 pi t/T)) / 2`` (0 -> 1 -> 0) for a static
deflection. :func:`keyframes` turns every view into one clip per moving part, so the browser
plays the animation without Python streaming frames. A view says what it draws
(:meth:`View.parts`, :meth:`View.decorations`) and how it moves (:meth:`View.tracks`); a
motion (:class:`~pkm_pin.viewer.motion_view.MotionView`) is a view with its own clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.viewer.amplitude import shape_extent
from pkm_pin.viewer.motion import part_motion

#: keyframes per period (a multiple of 4: t = T/4 is a keyframe)
FRAMES = 32
#: animation period (s of animation time, not the physical period)
PERIOD = 2.0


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
        """Folder, kind, factor, peak translation/rotation, and the mode or the loads."""
        d = {
            "folder": self.folder,
            "kind": self.kind,
            "factor": float(self.factor),
            "peak_translation_m": float(self.peak_translation),
            "peak_rotation_rad": float(self.peak_rotation),
        }
        if self.number is not None:
            d.update(mode=self.number, frequency_hz=float(self.frequency_hz))
        if self.loads is not None:
            d["loads"] = [{"frame": f, "wrench": [float(v) for v in w]} for f, w in self.loads]
        return d

    def parts(self, scene) -> list:
        """The keyframed parts drawn in the view's folder: the scene's moving parts."""
        return scene.moving

    def decorations(self, scene) -> list:
        """Fixed parts of the folder that depend on the factor (redrawn when it changes)."""
        return []

    def tracks(self, scene, frames: int = FRAMES, period: float = PERIOD):
        """The view's keyframes: ``(fps, frame numbers, moves)``.

        ``moves`` yields ``(part, position, quaternion, scale)`` per part of :meth:`parts`
        (see :func:`~pkm_pin.viewer.motion.part_motion`); keyframe ``f`` is at time
        ``f / fps`` = ``f T / frames`` (s of animation time).
        """
        s = self.factor * time_function(self.kind, frames)
        moves = ((p, *part_motion(p, scene.structure, self.shape, s)) for p in self.parts(scene))
        return frames / period, list(range(frames + 1)), moves


def mode_folder(number: int, frequency_hz: float) -> str:
    """``"modes/mode 3 (123.46 Hz)"``."""
    return f"modes/mode {number} ({frequency_hz:.2f} Hz)"


def time_function(kind: str, frames: int = FRAMES) -> np.ndarray:
    """(frames + 1,) unit time function at keyframes f = 0..frames (t = f T / frames).

    ``"mode"``: ``sin(2 pi f / frames)``; ``"static"``: ``(1 - cos(2 pi f / frames)) / 2``.
    """
    if kind not in ("mode", "static"):
        raise ValueError(f"kind must be 'mode' or 'static', got {kind!r}")
    th = 2 * np.pi * np.arange(frames + 1) / frames
    out = np.sin(th) if kind == "mode" else 0.5 * (1.0 - np.cos(th))
    if frames % 4 == 0:  # exact at the quarter points (float sin(pi) is 1.2e-16, not 0)
        out[:: frames // 4] = (
            (0.0, 1.0, 0.0, -1.0, 0.0) if kind == "mode" else (0.0, 0.5, 1.0, 0.5, 0.0)
        )
    return out


def clip(fps: float, times, position, quaternion, scale=None):
    """One ``meshcat.animation.AnimationClip`` of a part: position, quaternion [x y z w] and
    (beams) scale tracks at the frame numbers ``times`` (time ``frame / fps``, s)."""
    from meshcat.animation import AnimationClip, AnimationTrack

    out = AnimationClip(fps=fps)
    tracks = [("position", "vector3", position), ("quaternion", "quaternion", quaternion)]
    if scale is not None:
        tracks.append(("scale", "vector3", scale))
    for name, kind, values in tracks:
        out.tracks[name] = AnimationTrack(name, kind, list(times), np.asarray(values).tolist())
    return out


def keyframes(views, scene, vis, frames: int = FRAMES, period: float = PERIOD):
    """The keyframed ``meshcat.animation.Animation`` of ``views`` (what the browser plays).

    Args:
        views: the :class:`View` objects (and motions).
        scene: the :class:`~pkm_pin.viewer.scene.Scene` (its moving parts are animated).
        vis: the ``meshcat.Visualizer`` (a view's parts are at ``vis[folder][part.name]``).
        frames, period: keyframes per period and the period (s of animation time).

    Returns:
        One clip per keyframed part of every view (:meth:`View.tracks`): for a mode or a
        deflection, keyframe ``f`` (time ``f T / frames``) holds the part's placement under
        ``x = factor * time_function(kind)[f] * shape`` (tracks ``position``, ``quaternion``
        [x y z w], and ``scale`` for beams).
    """
    from meshcat.animation import Animation

    anim = Animation(default_framerate=frames / period)
    for v in views:
        fps, times, moves = v.tracks(scene, frames, period)
        base = vis[v.folder]
        for p, pos, quat, scale in moves:
            anim.clips[base[p.name].path] = clip(fps, times, pos, quat, scale)
    return anim
