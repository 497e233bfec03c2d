"""A motion (an elastic :class:`~pkm_pin.analysis.response.Response`) as a view of the viewer.

The robot follows its rigid motion ``q(t)`` plus the magnified elastic deviation. At keyframe
``k`` (sample ``samples[k]`` of the response, time ``t_k``) pinocchio's forward kinematics at
``q(t_k)`` places the joints and nodes (:func:`~pkm_pin.elastic.structure.place`); each part's
rest placement is carried by its joint from the viewer's configuration to ``q(t_k)``
(:func:`~pkm_pin.viewer.motion.carried`), and the nodal deviation ``a * nodal[t_k]`` (world
axes) moves it about that placement (:func:`~pkm_pin.viewer.motion.placements`), as a mode moves
at a fixed pose. ``a`` is chosen over every sample and node as for a mode
(:func:`~pkm_pin.viewer.amplitude.choose_factor`).

Also in the motion's folder:

* ``ghost/...``: the rigid ghost, translucent: the moving bodies' meshes whole and the reference
  skeleton (beams, arms), carried to ``q(t_k)`` without deviation;
* ``paths/rigid``, ``paths/elastic``, ``paths/magnified``: the frame's paths as fixed lines
  through every sample (meshcat cannot keyframe line vertices): the rigid path, the elastic one
  (rigid + deviation, as the response has it) and the magnified one (rigid + ``a`` deviation:
  the path of the frame as drawn).

Keyframes are at most :data:`MAX_KEYFRAMES` samples (every ``every``-th, and the last). Their
clip times are the response's times ``t`` (s, ``fps = 1``): the browser plays the motion in
real time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from pkm_pin.elastic.structure import place
from pkm_pin.errors import OptionError
from pkm_pin.options import check_count
from pkm_pin.viewer.amplitude import choose_factor
from pkm_pin.viewer.animation import View
from pkm_pin.viewer.motion import carried, placements
from pkm_pin.viewer.part import Part
from pkm_pin.viewer.skeleton import COLORS

#: a motion has at most this many keyframes by default
MAX_KEYFRAMES = 300
#: opacity of the rigid ghost's meshes
GHOST_OPACITY = 0.2
#: colours of the frame's paths
PATH_COLORS = {"rigid": 0x3A3A3A, "elastic": 0x2F6FD0, "magnified": 0xE8590C}


def motion_folder(frame: str, duration: float) -> str:
    """``"motion/tool0 (0.15 s)"`` (``duration`` in s)."""
    return f"motion/{frame.replace('/', '_')} ({duration:.4g} s)"


def keyframe_samples(n: int, every: int | None = None) -> np.ndarray:
    """Indices of the samples that are keyframes: every ``every``-th, and the last.

    Args:
        n: number of samples.
        every: keyframe spacing in samples; default the smallest one that gives at most
            :data:`MAX_KEYFRAMES` keyframes.
    """
    if every is None:
        every = max(1, math.ceil((n - 1) / (MAX_KEYFRAMES - 1)))
    check_count("every", every)
    keys = np.arange(0, n, int(every))
    return keys if keys[-1] == n - 1 else np.append(keys, n - 1)


def rigid_poses(layout, qs):
    """Joint placements and node positions at the configurations ``qs`` (pinocchio FK).

    Returns:
        ``(joint_R (F, njoints, 3, 3), joint_t (F, njoints, 3), nodes (F, n_nodes, 3))`` (m).
    """
    data = layout.robot.model.createData()
    st = [place(layout, q, data) for q in qs]
    return tuple(np.stack([getattr(s, a) for s in st]) for a in ("joint_R", "joint_t", "nodes"))


def check_response(layout, response) -> None:
    """Raise :class:`OptionError` unless ``response`` can be drawn on a scene of ``layout``."""
    if response.q is None or response.nodal is None or response.layout is None:
        raise OptionError(
            "the response carries no configurations or nodal field (compute it with "
            "pkm_pin.analysis.dynamics.elastic_response)"
        )
    mine, theirs = layout, response.layout
    same = theirs is mine or (
        theirs.robot.name == mine.robot.name
        and np.array_equal(theirs.node_joint, mine.node_joint)
        and np.array_equal(theirs.elements, mine.elements)
        and np.allclose(theirs.node_local, mine.node_local, rtol=0, atol=1e-12)
    )
    if not same:
        raise OptionError(
            "the response belongs to another layout (build the Viewer with "
            "build_model(response.layout, response.q[0]))"
        )


@dataclass
class MotionView(View):
    """A motion (see the module docstring); ``kind == "motion"``.

    Attributes:
        shape: every sample's nodal deviation stacked, (n * n_nodes, 6): what the factor and
            the peaks are taken over.
        response: the :class:`~pkm_pin.analysis.response.Response`.
        samples: (F,) indices of the keyframe samples.
        ghost, paths: draw the rigid ghost, the frame's paths.
        joint_R, joint_t, nodes: rigid placements at the keyframes (see :func:`rigid_poses`).
    """

    response: object = None
    samples: np.ndarray = None
    ghost: bool = True
    paths: bool = True
    joint_R: np.ndarray = field(default=None, repr=False)
    joint_t: np.ndarray = field(default=None, repr=False)
    nodes: np.ndarray = field(default=None, repr=False)

    def ghost_parts(self, scene) -> list[Part]:
        """The rigid ghost: the moving meshes whole (translucent) and the reference skeleton."""
        meshes = [
            replace(p, name=f"ghost/{p.name}", color=COLORS["reference"], opacity=GHOST_OPACITY)
            for p in scene.whole
        ]
        return meshes + [replace(p, name=f"ghost/skeleton/{p.name}") for p in scene.reference]

    def parts(self, scene) -> list[Part]:
        """The moving parts (rigid motion + magnified deviation), then the ghost (if drawn)."""
        return scene.moving + (self.ghost_parts(scene) if self.ghost else [])

    def path_points(self) -> dict[str, np.ndarray]:
        """The frame's rigid, elastic and magnified paths, (n, 3) each (m)."""
        r = self.response
        rigid = np.asarray(r.rigid_position, float)
        return {
            "rigid": rigid,
            "elastic": np.asarray(r.elastic_position, float),
            "magnified": rigid + self.factor * np.asarray(r.deviation, float)[:, :3],
        }

    def decorations(self, scene) -> list[Part]:
        """The frame's paths as lines (``paths/rigid``, ``paths/elastic``, ``paths/magnified``)."""
        if not self.paths:
            return []
        return [
            Part(
                f"paths/{k}",
                "line",
                "static",
                np.eye(3),
                np.zeros(3),
                vertices=P,
                color=PATH_COLORS[k],
            )
            for k, P in self.path_points().items()
        ]

    def tracks(self, scene, frames=None, period=None):
        """Keyframes at the response's times (``fps = 1``: frame numbers are times in s).

        ``frames`` and ``period`` (the loop of modes) are not used. The ghost's parts are
        static (they do not follow the deviation): they are carried by the rigid motion only.
        """
        disp = self.factor * np.asarray(self.response.nodal, float)[self.samples]

        def move(p):
            rest_R, rest_t = carried(p, scene.structure, self.joint_R, self.joint_t)
            return (p, *placements(p, scene.layout, self.nodes, rest_R, rest_t, disp))

        times = np.asarray(self.response.t, float)[self.samples].tolist()
        return 1.0, times, (move(p) for p in self.parts(scene))

    def as_dict(self) -> dict:
        """As :meth:`View.as_dict`, and the frame, duration, keyframes and peak deviation."""
        r = self.response
        return {
            **super().as_dict(),
            "frame": r.frame,
            "duration_s": float(r.t[-1] - r.t[0]),
            "t_stop_s": float(r.t_stop),
            "keyframes": int(self.samples.size),
            "every": int(self.samples[1] - self.samples[0]) if self.samples.size > 1 else 1,
            "peak_deviation_m": float(r.peak_deviation_m),
        }


def motion_view(
    response,
    scene,
    *,
    amplitude: float | None = None,
    factor: float | None = None,
    every: int | None = None,
    ghost: bool = True,
    paths: bool = True,
) -> MotionView:
    """The :class:`MotionView` of ``response`` on ``scene`` (see :meth:`Viewer.add_motion`).

    Args:
        response: the :class:`~pkm_pin.analysis.response.Response` (with ``q`` and ``nodal``).
        scene: the viewer's :class:`~pkm_pin.viewer.scene.Scene` (of the response's layout).
        amplitude: largest nodal deviation shown (m); default automatic.
        factor: the factor ``a`` itself (overrides ``amplitude``).
        every: keyframe every this many samples (default: at most :data:`MAX_KEYFRAMES`).
        ghost, paths: draw the rigid ghost, the frame's paths.

    Raises:
        OptionError: the response has no configurations or nodal field, or belongs to
            another layout.
    """
    check_response(scene.layout, response)
    t = np.asarray(response.t, float)
    samples = keyframe_samples(t.size, every)
    joint_R, joint_t, nodes = rigid_poses(scene.layout, np.asarray(response.q)[samples])
    shape = np.asarray(response.nodal, float).reshape(-1, 6)
    return MotionView(
        motion_folder(response.frame, t[-1] - t[0]),
        "motion",
        shape,
        choose_factor(shape, scene.size, amplitude, factor),
        response=response,
        samples=samples,
        ghost=ghost,
        paths=paths,
        joint_R=joint_R,
        joint_t=joint_t,
        nodes=nodes,
    )
