"""Embedded default elasticity for a robot that comes without a spec.

Every link on a movable joint that has a URDF mass and a non-degenerate beam path becomes a
flexible aluminium tube with the URDF mass (``mass = "urdf"``), 4 elements per segment;
terminal links run to their farthest massless child frame (``tool0``, ``ee_link``); the outer
diameter is 80% of the smaller cross extent of the link's collision geometry when the robot was
loaded with geometry (else ``L/8`` within [20, 200] mm; with ``from_inertia=True``, for a robot
whose meshes are missing, the tube whose polar radius of gyration is the link's URDF one about
the beam axis, see :func:`inertia_diameter`), wall thickness 10% of the diameter; all joints
locked (upper bounds on the frequencies), or with ``joints="elastic-from-limits"`` each revolute
joint elastic with the stiffness of its URDF effort limit (:mod:`pkm_pin.spec.joint_stiffness`).
Fixed-joint attachments (flanges, grippers) stay rigid with their inertia,
and so does a stubby link whose every segment is shorter than its tube is wide (not a beam).
Every value is a named constant below; docs/modelling.md tabulates them (a test keeps the
table equal to these constants).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.geometry import perpendicular
from pkm_pin.options import check_choice
from pkm_pin.robot.inertia import is_massless, link_inertias
from pkm_pin.robot.loading import Robot
from pkm_pin.robot.tree import LinkTree
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.joint_stiffness import JOINT_MODELS, limit_stiffness
from pkm_pin.spec.materials import MATERIALS
from pkm_pin.spec.sections import Tube

#: defaults as documented above
DEFAULT_MATERIAL = "aluminium"
DEFAULT_ELEMENTS = 4
#: bounds (m) of the tube's outer diameter
DIAMETER_RANGE = (0.02, 0.2)
#: outer diameter / smaller cross extent of the collision geometry
COLLISION_SHARE = 0.8
#: beam length / outer diameter when there is no collision geometry
LENGTH_PER_DIAMETER = 8.0
#: outer diameter / wall thickness (a wall of 10% of the diameter)
DIAMETER_PER_WALL = 10.0
#: a massless child frame nearer than this (m) to the link origin is no tip
MIN_TIP = 0.01


def _collision_extent(robot: Robot, tree: LinkTree, link: str, axis: np.ndarray):
    """Smaller extent (m) of the link's collision geometry across ``axis`` (joint frame)."""
    if robot.collision_model is None:
        return None
    fid = robot.frame_id(link)
    pts = []
    for g in robot.collision_model.geometryObjects:
        if g.parentFrame != fid:
            continue
        geo = g.geometry
        geo.computeLocalAABB()
        lo, hi = np.array(geo.aabb_local.min_), np.array(geo.aabb_local.max_)
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        pts.append(corners @ np.array(g.placement.rotation).T + np.array(g.placement.translation))
    if not pts:
        return None
    P = np.vstack(pts)
    b, c = perpendicular(axis / np.linalg.norm(axis))
    ext = [np.ptp(P @ b), np.ptp(P @ c)]
    return float(min(ext))


def inertia_diameter(tree: LinkTree, link: str, inertia, axis: np.ndarray):
    """Outer diameter (m) of the uniform tube (wall 10% of the diameter) of the link's mass
    whose rotational inertia about the beam axis is the link's URDF one, or None.

    A tube of outer radius R and inner radius 0.8 R has a polar radius of gyration
    r^2 = (R^2 + (0.8 R)^2) / 2 = 0.82 R^2; its length does not enter. ``axis`` is in the
    frame of the link's joint, the inertia in the link frame.
    """
    if is_massless(inertia):
        return None
    R = np.array(tree.link_in_joint(link).rotation)
    a = R.T @ (axis / np.linalg.norm(axis))
    moment = float(a @ np.array(inertia.inertia) @ a)
    if not moment > 0:
        return None
    return 2 * np.sqrt(moment / inertia.mass / 0.82)


def default_spec(
    robot: Robot, *, from_inertia: bool = False, joints: str = "locked"
) -> ElasticSpec:
    """The embedded default :class:`~pkm_pin.spec.ElasticSpec` for ``robot`` (see module doc).

    Args:
        robot: The robot; tubes are sized from its collision geometry when it has one.
        from_inertia: Size the tubes of links without collision geometry from their URDF
            inertia (:func:`inertia_diameter`) instead of ``L/8`` (for missing meshes).
        joints: "locked" (every joint locked: upper bounds on the frequencies) or
            "elastic-from-limits" (revolute joints elastic, ``k = a T^b`` N m/rad from the
            URDF effort limit T in N m, :func:`~pkm_pin.spec.joint_stiffness.limit_stiffness`;
            the other joints locked).

    Raises:
        OptionError: For an unknown ``joints`` model.
    """
    check_choice("joints", joints, JOINT_MODELS)
    tree = LinkTree(robot.model)
    inertias = link_inertias(robot.model)
    links = {}
    for link in tree.links:
        if tree.joint_of(link) == 0 or not tree.on_movable_joint(link):
            continue
        if is_massless(inertias[link]):
            links[link] = {"flexible": False}
            continue
        origin = tree.link_origin(link)
        over = {}
        kids = [
            c
            for c in tree.child_links(link)
            if tree.on_movable_joint(c) or not is_massless(inertias[c])
        ]
        ends = [tree.origin_in_parent_joint(c) for c in kids]
        if not kids:
            tips = [
                (np.linalg.norm(tree.link_origin(c) - origin), c)
                for c in _massless_descendants(tree, link, inertias)
            ]
            tips = [t for t in tips if t[0] > MIN_TIP]
            if tips:
                d, tip = max(tips)
                over["tip"] = tip
                ends = [tree.link_origin(tip)]
        lengths = [np.linalg.norm(e - origin) for e in ends]
        if not ends or min(lengths) <= 1e-6:
            links[link] = {"flexible": False}
            continue
        axis = ends[int(np.argmax(lengths))] - origin
        ext = _collision_extent(robot, tree, link, axis)
        D = COLLISION_SHARE * ext if ext else None
        if D is None and from_inertia:
            D = inertia_diameter(tree, link, inertias[link], axis)
        D = max(lengths) / LENGTH_PER_DIAMETER if D is None else D
        D = float(np.clip(D, *DIAMETER_RANGE))
        if max(lengths) < D:  # stubby: a rigid body with its URDF inertia, not a beam
            links[link] = {"flexible": False}
            continue
        over["section"] = Tube(D, D / DIAMETER_PER_WALL)
        links[link] = over
    defaults = LinkSpec(
        flexible=True,
        material=MATERIALS[DEFAULT_MATERIAL],
        section=Tube(0.05, 0.005),
        elements=DEFAULT_ELEMENTS,
        mass="urdf",
    )
    if joints == "locked":
        return ElasticSpec(defaults=defaults, links=links, source="embedded defaults")
    return ElasticSpec(
        defaults=defaults,
        links=links,
        joints=limit_stiffness(robot).joints,
        source="embedded defaults, joints elastic from effort limits",
    )


def _massless_descendants(tree: LinkTree, link: str, inertias):
    out = []
    for c in tree.child_links(link):
        if not tree.on_movable_joint(c) and is_massless(inertias[c]):
            out.append(c)
            out.extend(_massless_descendants(tree, c, inertias))
    return out
