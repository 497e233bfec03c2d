"""Meshcat commands that draw the scene: parts, camera, grid and background.

Each function sends its commands through ``call(fn, *args)`` (the viewer's guarded call, which
turns a server that stops answering into a :class:`~pkm_pin.errors.ViewerError`).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.viewer.part import Part


def matrix(R, t) -> np.ndarray:
    """The 4x4 homogeneous transform of rotation ``R`` and translation ``t``."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def _geometry(part: Part):
    import meshcat.geometry as mg

    if part.shape == "mesh":
        return mg.TriangularMeshGeometry(part.vertices, part.faces)
    if part.shape == "cylinder":
        return mg.Cylinder(part.size[0], part.size[1])
    if part.shape == "sphere":
        return mg.Sphere(part.size[0])
    return mg.Box(list(part.size))


def draw_part(call, node, part: Part) -> None:
    """Draw ``part`` at ``node[part.name]`` (its geometry, material and rest placement).

    A line is a polyline through its vertices (WebGL draws it 1 px wide).
    """
    import meshcat.geometry as mg

    sub = node[part.name]
    if part.shape == "line":
        points = mg.PointsGeometry(np.asarray(part.vertices, float).T)
        material = mg.LineBasicMaterial(color=part.color, opacity=part.opacity)
        call(sub.set_object, mg.Line(points, material))
        call(sub.set_transform, matrix(part.rest_R, part.rest_t))
        return
    kw = dict(color=part.color, opacity=part.opacity)
    if part.opacity < 1:  # see-through meshes and reference: behind coincident opaque tubes
        kw.update(
            transparent=True,
            depthWrite=False,
            polygonOffset=True,
            polygonOffsetFactor=2.0,
            polygonOffsetUnits=40.0,
        )
    call(sub.set_object, _geometry(part), mg.MeshLambertMaterial(**kw))
    call(sub.set_transform, matrix(part.rest_R, part.rest_t))


def default_direction(scene) -> np.ndarray:
    """Broadside at the robot's longest horizontal extent, from slightly above (from +x / -y)."""
    P = scene.points - scene.center
    _, _, Vt = np.linalg.svd(P[:, :2] if len(P) > 1 else np.eye(2), full_matrices=False)
    main = Vt[0] if np.linalg.norm(P[:, :2]) > 1e-9 else np.array([1.0, 0.0])
    side = np.array([main[1], -main[0]])
    side = side if side @ np.array([1.0, -1.0]) >= 0 else -side
    return np.array([side[0] + 0.35 * main[0], side[1] + 0.35 * main[1], 0.4])


def aim_camera(call, vis, scene, direction=None, distance: float | None = None) -> None:
    """Aim the default camera at the scene's centre from ``direction``, ``distance`` m away.

    Call it before anything is drawn in ``vis``: a meshcat 0.3.2 server replays its scene tree
    to every browser that connects (the live page; the exported page holds the same replay)
    folder by folder, in the order the folders were first written. Written first, the camera
    comes before the robot's meshes, which take seconds to decode; written after them, a
    browser shows the robot from meshcat's default camera (3 m away: a speck) until every mesh
    has arrived.

    Args:
        call: the guarded call.
        vis: the ``meshcat.Visualizer``.
        scene: the :class:`~pkm_pin.viewer.scene.Scene`.
        direction: world direction from the centre to the camera; default
            :func:`default_direction`.
        distance: default 0.7 times the robot's size.
    """
    d = np.asarray(default_direction(scene) if direction is None else direction, float)
    d = d / np.linalg.norm(d)
    off = d * (0.7 * scene.size if distance is None else float(distance))
    # the camera lives in meshcat's y-up "rotated" frame: world (x, y, z) -> (x, z, -y); sent
    # first, so that the server, which replays its scene tree to each browser that connects in
    # the order the tree's folders were created, sends it before the meshes (see the docstring)
    call(
        vis["/Cameras/default/rotated/<object>"].set_property,
        "position",
        [float(off[0]), float(off[2]), float(-off[1])],
    )
    # meshcat 0.3.2's orbit controls look at the world origin: move the scene's centre there
    # instead (the /meshcat root is shifted; the grid stays under the robot's z = 0)
    c = scene.center
    call(vis["/Grid"].set_transform, matrix(np.eye(3), [0.0, 0.0, -c[2]]))
    call(vis["/Axes"].set_transform, matrix(np.eye(3), -c))
    call(vis.set_transform, matrix(np.eye(3), -c))


def set_backdrop(call, vis, grid: bool = True, background=None) -> None:
    """Hide meshcat's grid and axes (``grid=False``); set the background gradient.

    Args:
        call: the guarded call.
        vis: the ``meshcat.Visualizer``.
        grid: keep the floor grid and the world axes.
        background: ``(top_rgb, bottom_rgb)`` (0..1, clipped), or None for meshcat's default.
    """
    if not grid:
        for name in ("/Grid", "/Axes"):
            call(vis[name].set_property, "visible", False)
    if background is not None:
        top, bottom = (np.asarray(c, float).clip(0, 1).tolist() for c in background)
        call(vis["/Background"].set_property, "top_color", top)
        call(vis["/Background"].set_property, "bottom_color", bottom)
