"""Which URDF links are bodies of the elastic model, and which kind (docs §4.1): decided once
per robot and spec by :func:`classify_bodies`, a pure function of the link tree, the spec, the
loop joints and the links' URDF inertias, into a frozen :class:`BodyPlan`.

The rules, link by link:

* a link fixed to the world (pinocchio joint 0) belongs to the clamped ground;
* a link on either side of a loop joint is a body;
* a link the spec makes flexible is a body;
* a massless link between two movable joints (a universal cross, the inner links of a
  spherical joint written as revolutes) is an *intermediate*: no body, the joints on both of
  its sides merge into one composite connection (as pinocchio's composite joints);
* any other link on a movable joint is a body; a link on a fixed joint is a body when it has
  mass, else it merges into its parent's body (its *owner*).

A body is flexible when the spec says so, or by default (``[defaults] flexible``) when it
hangs from a movable joint and its beams have somewhere to run
(:func:`~pkm_pin.elastic.paths.branch_ends`); otherwise rigid.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from pkm_pin.elastic.paths import branch_ends, loop_points
from pkm_pin.errors import SpecError
from pkm_pin.robot.inertia import is_massless
from pkm_pin.robot.tree import LinkTree
from pkm_pin.spec.elastic import ElasticSpec

__all__ = ["BodyPlan", "classify_bodies"]


@dataclass(frozen=True)
class BodyPlan:
    """The bodies of the elastic model of one (robot, spec, loops): which links, which kind.

    Attributes:
        tree: the robot's link tree; spec: the elastic specification; loops: the loop joints
            (:class:`~pkm_pin.robot.loops.LoopJoint`) the model closes.
        ground_links: the links fixed to the world (the clamped ground), in tree order.
        bodies: the links that are bodies, in tree order (body ``i + 1`` of the layout; the
            ground is body 0).
        ends: flexible body link -> end points of its beams in the link's joint frame (m);
            the other bodies are rigid.
        intermediates: the massless links between two movable joints (no bodies).
        owner: link -> index of the body carrying it (0: the ground); a merged massless link
            has its parent's.
        body_links: per body index, the links merged into that body (its own first).
        loop_points: (link, joint point in the link's joint frame, m) of both sides of every
            loop joint.
    """

    tree: LinkTree
    spec: ElasticSpec
    loops: tuple
    ground_links: tuple[str, ...]
    bodies: tuple[str, ...]
    ends: Mapping[str, tuple[np.ndarray, ...]]
    intermediates: frozenset[str]
    owner: Mapping[str, int]
    body_links: tuple[tuple[str, ...], ...]
    loop_points: tuple[tuple[str, np.ndarray], ...]

    def kind(self, link: str) -> str:
        """Kind of the body carrying ``link``: ``"ground"``, ``"flexible"`` or ``"rigid"``."""
        i = self.owner[link]
        if i == 0:
            return "ground"
        return "flexible" if self.bodies[i - 1] in self.ends else "rigid"

    def joint_chain(self, link: str) -> tuple[tuple[int, ...], str | None]:
        """The pinocchio joints from ``link``'s parent body down to ``link`` (several through
        massless intermediate links) and that parent body's link (None at the root)."""
        tree = self.tree
        ks, parent = [tree.joint_of(link)], tree.parent_link(link)
        while parent is not None and parent in self.intermediates:
            ks.append(tree.joint_of(parent))
            parent = tree.parent_link(parent)
        ks.reverse()  # from the parent side down
        return tuple(ks), parent


def classify_bodies(tree: LinkTree, spec: ElasticSpec, loops, inertias: Mapping) -> BodyPlan:
    """The :class:`BodyPlan` of a robot (the module's rules).

    Args:
        tree: the robot's link tree.
        spec: the elastic specification (names checked against the robot).
        loops: the loop joints the model closes.
        inertias: link name -> its own URDF inertia (:func:`~pkm_pin.robot.inertia.link_inertias`).

    Raises:
        SpecError: A link fixed to the world is made flexible, or a flexible link's beams
            cannot run (:func:`~pkm_pin.elastic.paths.branch_ends`).
        GeometryError: A link made flexible explicitly has a zero-length or too short beam.
    """
    loops = tuple(loops)
    points = tuple(loop_points(tree, loops))
    on_loop = frozenset(l for l, _ in points)
    ground = tuple(l for l in tree.links if tree.joint_of(l) == 0)
    for l in ground:
        if spec.overrides(l).get("flexible"):
            raise SpecError(
                f"link {l!r} is fixed to the world: it is the clamped ground, not a flexible link"
            )
    mid = frozenset(l for l in tree.links if _is_intermediate(tree, spec, inertias, on_loop, l))
    is_body = {l: _is_body(tree, spec, inertias, on_loop, mid, l) for l in tree.links}
    attached = frozenset(l for l in tree.links if is_body[l] or l in mid)
    owner = {l: 0 for l in ground}
    bodies, ends = [], {}
    for link in tree.links:
        if link in owner:
            continue
        if not is_body[link]:
            owner[link] = owner[tree.parent_link(link)]
            continue
        bodies.append(link)
        owner[link] = len(bodies)
        e = _beam_ends(tree, spec, link, attached, points)
        if e is not None:
            ends[link] = e
    merged = {}  # merged massless links join their owner's link list
    for l, b in owner.items():
        merged.setdefault(b, []).append(l)
    names = ("ground", *bodies)
    return BodyPlan(
        tree=tree,
        spec=spec,
        loops=loops,
        ground_links=ground,
        bodies=tuple(bodies),
        ends=MappingProxyType(ends),
        intermediates=mid,
        owner=MappingProxyType(owner),
        body_links=tuple(tuple(merged.get(i, [n])) for i, n in enumerate(names)),
        loop_points=points,
    )


def _is_intermediate(tree, spec, inertias, on_loop, link) -> bool:
    """A massless rigid link between two movable joints, not made flexible, on no loop."""
    if tree.joint_of(link) == 0 or not tree.on_movable_joint(link):
        return False
    if "flexible" in spec.overrides(link) or not is_massless(inertias[link]):
        return False
    if link in on_loop:
        return False
    kids = tree.child_links(link)
    return len(kids) == 1 and tree.on_movable_joint(kids[0])


def _is_body(tree, spec, inertias, on_loop, intermediates, link) -> bool:
    if link in on_loop and tree.joint_of(link) != 0:
        return True
    if tree.joint_of(link) == 0:
        return False
    if "flexible" in spec.overrides(link) and spec.overrides(link)["flexible"]:
        return True
    if link in intermediates:
        return False
    if tree.on_movable_joint(link):
        return True
    return not is_massless(inertias[link])


def _beam_ends(tree, spec, link, attached, points) -> tuple[np.ndarray, ...] | None:
    """The beam ends of a body link when it is flexible, else None (a rigid body)."""
    over = spec.overrides(link)
    if "flexible" in over:
        if not over["flexible"]:
            return None
        return tuple(branch_ends(tree, spec.link(link), link, True, attached, points))
    if not spec.defaults.flexible or not tree.on_movable_joint(link):
        return None
    ends = branch_ends(tree, spec.link(link), link, False, attached, points)
    return tuple(ends) if ends else None
