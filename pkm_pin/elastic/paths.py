"""Where the beams of a flexible link run (docs §4.1): from the link's joint origin to each
child body's joint origin (a star), to its tip frame and to every loop-joint point on it;
segments shorter than the section is wide are rigid offsets, not beams.

Pure functions of the link tree, a link's spec and the links beams run to, used by the body
classification (:func:`pkm_pin.elastic.bodies.classify_bodies`).
"""

from __future__ import annotations

import warnings

import numpy as np

from pkm_pin.errors import GeometryError, SpecError

__all__ = ["MIN_LENGTH", "beam_like", "branch_ends", "loop_points"]

#: beam segments shorter than this (m) are treated as zero-length
MIN_LENGTH = 1e-6


def branch_ends(tree, ls, link, explicit, attached, points):
    """End points (in the link's joint frame, m) of the beams of a flexible link.

    Args:
        tree: the robot's :class:`~pkm_pin.robot.tree.LinkTree`.
        ls: the link's resolved :class:`~pkm_pin.spec.elastic.LinkSpec`.
        link: the link's name.
        explicit: the spec makes the link flexible explicitly (errors instead of warnings).
        attached: the links a beam runs to: the bodies and the massless intermediates (the
            first joint of a chain through them).
        points: (link, point) of the loop joints (:func:`loop_points`).

    Raises:
        SpecError: A tip frame that does not move with the link, or an explicit flexible link
            with nowhere to run.
        GeometryError: An explicit flexible link with a zero-length or too short segment.
    """
    origin = tree.link_origin(link)
    ends = [tree.origin_in_parent_joint(c) for c in tree.child_bodies(link, attached.__contains__)]
    if ls.tip is not None:
        if tree.joint_of(tree.frame_link(ls.tip)) != tree.joint_of(link):
            raise SpecError(f"tip frame {ls.tip!r} of link {link!r} does not move with that link")
        ends.append(tree.frame_position(ls.tip))
    ends.extend(p for l, p in points if l == link)
    unique = []  # a tip and a child reached through a massless link may coincide
    for e in ends:
        if all(np.linalg.norm(e - u) > MIN_LENGTH for u in unique):
            unique.append(e)
    ends = unique
    good = [e for e in ends if np.linalg.norm(e - origin) > MIN_LENGTH]
    if len(good) == len(ends):
        good = beam_like(link, ls, origin, good, explicit)
    if explicit and not ends:
        raise SpecError(
            f"flexible link {link!r} is terminal: give it a tip frame "
            f'(tip = "tool0" in [links.{link}])'
        )
    if explicit and len(good) < len(ends):
        raise GeometryError(
            f"flexible link {link!r} has a zero-length beam: a child joint or its tip "
            f"coincides with the link origin; make the link rigid or choose another tip"
        )
    return good


def beam_like(link, ls, origin, ends, explicit):
    """The ends whose segment is at least as long as the section is wide (an
    Euler-Bernoulli beam); shorter ones become rigid offsets (a warning), or an error when
    the spec makes the link flexible explicitly."""
    size = ls.section.outer_size
    short = [e for e in ends if np.linalg.norm(e - origin) < size]
    if not short:
        return ends
    L = min(float(np.linalg.norm(e - origin)) for e in short)
    what = (
        f"link {link!r} has a {L * 1e3:.3g} mm segment under a {size * 1e3:.3g} mm "
        "section: not an Euler-Bernoulli beam"
    )
    if explicit:
        raise GeometryError(f"{what}; make the link rigid, or use a smaller section")
    warnings.warn(f"{what}: that segment is a rigid offset", stacklevel=2)
    return [e for e in ends if np.linalg.norm(e - origin) >= size]


def loop_points(tree, loops):
    """(link, joint point in the link's joint frame, m) of both sides of every loop joint."""
    out = []
    for lj in loops:
        for link, M in ((lj.link_a, lj.placement_a), (lj.link_b, lj.placement_b)):
            out.append((link, np.array((tree.link_in_joint(link) * M).translation)))
    return out
