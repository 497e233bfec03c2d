"""One drawable object of the viewer and how it is attached to the structure.

A :class:`Part` is a primitive (mesh, cylinder, sphere, box, polyline) placed in world
coordinates at the configuration of the analysis; its ``motion`` says what it follows when the
structure deforms (see :func:`pkm_pin.viewer.motion.part_motion`), its ``joint`` what carries it
when the configuration changes (see :func:`pkm_pin.viewer.motion.carried`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Part:
    """One drawable object.

    Attributes:
        name: path inside its folder, e.g. ``"skeleton/nodes/12"`` (``/`` separates folders).
        shape: ``"mesh"``, ``"cylinder"`` (axis local +Y), ``"sphere"``, ``"box"``, or
            ``"line"`` (a polyline through ``vertices``).
        size: cylinder ``(length, radius)``, sphere ``(radius,)``, box ``(lx, ly, lz)``.
        motion: ``"node"`` (rigid with ``node``), ``"beam"`` (between the nodes of ``element``)
            or ``"static"``.
        node: the node it follows (``motion == "node"``), else -1.
        element: the beam element it draws (``motion == "beam"``), else -1.
        rest_R, rest_t: placement at rest (world): ``p_world = rest_R p_local + rest_t``.
        vertices, faces: mesh data in the part's local frame (meshes; a line's points).
        color, opacity: material (0xRRGGBB, 0..1).
        joint: the pinocchio joint that carries the part rigidly when the configuration
            changes (0: the world, it stays put).
    """

    name: str
    shape: str
    motion: str
    rest_R: np.ndarray
    rest_t: np.ndarray
    size: tuple = ()
    node: int = -1
    element: int = -1
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    color: int = 0xCCCCCC
    opacity: float = 1.0
    joint: int = 0
