"""What the mode viewer draws (pure numpy: no meshcat server involved).

Everything is placed in world coordinates at the configuration of the analysis
(``model.structure``) as :class:`~pkm_pin.viewer.part.Part` objects that follow a displacement
field of the nodes (:mod:`pkm_pin.viewer.motion`):

* the beam skeleton (:mod:`pkm_pin.viewer.skeleton`): beams joining their displaced nodes,
  nodes, centres of mass, arms; and its undeformed copy, faint;
* the robot's visual meshes (:mod:`pkm_pin.viewer.meshes`): rigid bodies' meshes follow their
  centre-of-mass node, a flexible link's meshes are cut per node (:mod:`pkm_pin.viewer.cut`)
  so they bend with the beam;
* the ground's meshes and clamped nodes (links fixed to the world), which do not move;
* the moving bodies' meshes whole, for the rigid ghost of a motion
  (:mod:`pkm_pin.viewer.motion_view`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pkm_pin.viewer.meshes import mesh_parts
from pkm_pin.viewer.skeleton import skeleton_parts

#: at most this many sample points of the robot are kept for the camera framing
FRAMING_POINTS = 5000


@dataclass
class Scene:
    """The drawable robot at the configuration of the analysis.

    Attributes:
        layout, structure: of the model.
        moving: parts drawn once per view (they follow the displacement field).
        static: parts drawn once (ground: base meshes, clamped node, fixed arms).
        reference: the undeformed skeleton (beams and arms), drawn once, faint.
        whole: the moving bodies' meshes, not cut (a motion's rigid ghost).
        size: the robot's size (m), diagonal of the bounding box of nodes and meshes.
        center: centre of that box (m).
        points: (n, 3) sample of the robot's points (camera framing).
    """

    layout: object
    structure: object
    moving: list = field(default_factory=list)
    static: list = field(default_factory=list)
    reference: list = field(default_factory=list)
    whole: list = field(default_factory=list)
    size: float = 1.0
    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))


def build_scene(model, *, meshes: bool = True, mesh_opacity: float = 0.5) -> Scene:
    """Parts of the robot at the configuration of ``model`` (see the module docstring).

    Args:
        model: an :class:`~pkm_pin.elastic.model.ElasticModel`.
        meshes: draw the robot's visual meshes (``robot.visual_model``) when it has them.
        mesh_opacity: opacity of the meshes (the skeleton shows through).

    Returns:
        The :class:`Scene`: skeleton parts first, then the meshes, in each list.
    """
    st = model.structure
    sc = Scene(st.layout, st)
    mesh_static, mesh_moving, whole, mesh_points = (
        mesh_parts(st, mesh_opacity) if meshes else ([], [], [], [])
    )
    allp = np.vstack([st.nodes, *mesh_points])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    sc.size = float(np.linalg.norm(hi - lo)) or 1.0
    sc.center = 0.5 * (lo + hi)
    sc.points = allp[:: max(1, len(allp) // FRAMING_POINTS)]
    sk = skeleton_parts(st, sc.size)
    sc.moving = sk["moving"] + mesh_moving
    sc.static = sk["static"] + mesh_static
    sc.reference = sk["reference"]
    sc.whole = whole
    return sc
