"""One drawable object of the mode viewer and how it is attached to the structure.

A :class:`Part` is a primitive (mesh, cylinder, sphere, box) placed in world coordinates at the
configuration of the analysis; its ``motion`` says what it follows when the structure moves
(see :func:`pkm_pin.viewer.motion.part_motion`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Part:
    """One drawable object.

    Attributes:
        name: path inside its folder, e.g. ``"skeleton/nodes/12"`` (``/`` separates folders).
        shape: ``"mesh"``, ``"cylinder"`` (axis local +Y), ``"sphere"`` or ``"box"``.
        size: cylinder ``(length, radius)``, sphere ``(radius,)``, box ``(lx, ly, lz)``.
        motion: ``"node"`` (rigid with ``node``), ``"beam"`` (between the nodes of ``element``)
            or ``"static"``.
        node: the node it follows (``motion == "node"``), else -1.
        element: the beam element it draws (``motion == "beam"``), else -1.
        rest_R, rest_t: placement at rest (world): ``p_world = rest_R p_local + rest_t``.
        vertices, faces: mesh data in the part's local frame (meshes only).
        color, opacity: material (0xRRGGBB, 0..1).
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
