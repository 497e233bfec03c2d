"""The robot's visual meshes as viewer parts, placed at the configuration of the analysis.

Every geometry object of ``robot.visual_model`` is triangulated
(:func:`~pkm_pin.viewer.triangles.geometry_triangles`), placed in world coordinates by its
parent joint and assigned to a body of the layout (by its link name, else by its joint). The
ground's meshes (links fixed to the world) stay put; a moving body's mesh is cut into one rigid
piece per node it follows (:func:`~pkm_pin.viewer.cut.cut_per_node`), and kept whole as well
for the rigid ghost of a motion. Every part is carried by its geometry's parent joint.
"""

from __future__ import annotations

import warnings

import numpy as np

from pkm_pin.errors import UnknownNameError
from pkm_pin.viewer.cut import cut_per_node
from pkm_pin.viewer.part import Part
from pkm_pin.viewer.triangles import geometry_triangles


def _body_index(layout, geom_obj, model) -> int | None:
    """Body of a visual geometry object: by its link name, else by its parent joint."""
    link = model.frames[geom_obj.parentFrame].name
    try:
        b = layout.body(link)
        return next(i for i, x in enumerate(layout.bodies) if x is b)
    except (UnknownNameError, StopIteration):
        pass
    cands = [i for i, b in enumerate(layout.bodies) if b.joint == geom_obj.parentJoint]
    return cands[0] if cands else None


def _rgba_int(rgba) -> tuple[int, float]:
    c = np.clip(np.asarray(rgba, float), 0, 1)
    r, g, b = (int(round(255 * v)) for v in c[:3])
    return (r << 16) | (g << 8) | b, float(c[3]) if c.size > 3 else 1.0


def mesh_parts(
    structure, mesh_opacity: float = 0.5
) -> tuple[list[Part], list[Part], list[Part], list[np.ndarray]]:
    """Parts of the robot's visual meshes (none if it was loaded without geometry).

    Args:
        structure: the placed structure of the model (``structure.layout.robot`` has the meshes).
        mesh_opacity: the meshes' opacity at most (the skeleton shows through).

    Returns:
        ``(static, moving, whole, points)``: the ground's meshes, the moving bodies' pieces (one
        per node), the moving bodies' meshes whole (``motion == "static"``: they follow their
        joint only), and the world vertices of every drawn mesh (for the scene's size).
    """
    lay = structure.layout
    robot = lay.robot
    static, moving, whole, points = [], [], [], []
    vm = robot.visual_model
    if vm is None:
        return static, moving, whole, points
    for g in vm.geometryObjects:
        tri = geometry_triangles(g.geometry)
        if tri is None:
            warnings.warn(
                f"viewer: geometry {g.name!r} ({type(g.geometry).__name__}) is not drawn",
                stacklevel=2,
            )
            continue
        bi = _body_index(lay, g, robot.model)
        if bi is None:
            continue
        V, F = tri
        M = g.placement
        j = g.parentJoint
        Vw = (
            structure.joint_R[j] @ (M.rotation @ V.T + M.translation[:, None])
        ).T + structure.joint_t[j]
        points.append(Vw)
        color, opacity = _rgba_int(g.meshColor)
        opacity = min(opacity, mesh_opacity)
        name = f"visuals/{g.name}"
        kept = Part(
            name,
            "mesh",
            "static",
            np.eye(3),
            np.zeros(3),
            vertices=Vw,
            faces=F,
            color=color,
            opacity=opacity,
            joint=int(j),
        )
        if lay.bodies[bi].kind == "ground":
            static.append(kept)
        else:
            whole.append(kept)
            moving += cut_per_node(
                name, Vw, F, structure, bi, color=color, opacity=opacity, joint=int(j)
            )
    return static, moving, whole, points
