"""Checks of a URDF's structure and numbers before pinocchio sees it.

urdfdom accepts, or reports only on stderr, what would make a silent wrong model: a joint axis of
zero length (an elastic joint would be silently rigid), a NaN or negative mass, a NaN inertial
origin (the link then loads massless), a parent/child cycle or a link with two parents, and
chains so deep that pinocchio's recursive algorithms overflow the stack. Each is a
:class:`~pkm_pin.errors.UrdfError` naming the link or joint. The XML is read with the same safe
parser as the ``pkm:`` extension (no entity expansion, no network).
"""

from __future__ import annotations

import math
from pathlib import Path

from lxml import etree

from pkm_pin.errors import UrdfError

__all__ = ["MAX_DEPTH", "MAX_LINKS", "check_urdf", "read_urdf"]

#: deepest joint chain accepted (pinocchio's recursions are not made for longer ones)
MAX_DEPTH = 1000
#: most links accepted in one URDF
MAX_LINKS = 5000
_AXIS_JOINTS = ("revolute", "continuous", "prismatic")


def read_urdf(path) -> etree._Element:
    """The ``<robot>`` element of a URDF file, parsed safely.

    Raises:
        UrdfError: Unreadable file or malformed XML (the message gives the line).
    """
    parser = etree.XMLParser(resolve_entities=False, no_network=True, remove_comments=True)
    try:
        root = etree.parse(str(path), parser).getroot()
    except (etree.XMLSyntaxError, OSError) as exc:
        raise UrdfError(f"cannot read URDF {path}: {exc}") from exc
    if root.tag != "robot":
        raise UrdfError(f"URDF {path}: the root element is <{root.tag}>, not <robot>")
    return root


def _numbers(text: str | None, n: int, what: str) -> list[float]:
    try:
        vals = [float(v) for v in (text or "").split()]
    except ValueError:
        raise UrdfError(f"{what}: expected {n} numbers, got {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise UrdfError(f"{what}: expected {n} finite numbers, got {text!r}")
    return vals


def _check_inertial(link) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return
    origin = inertial.find("origin")
    if origin is not None:
        for attr in ("xyz", "rpy"):
            if origin.get(attr) is not None:
                _numbers(origin.get(attr), 3, f"link {name!r}: inertial origin {attr}")
    mass = inertial.find("mass")
    if mass is not None:
        (m,) = _numbers(mass.get("value"), 1, f"link {name!r}: mass")
        if m < 0:
            raise UrdfError(f"link {name!r}: negative mass {m} kg")
    inertia = inertial.find("inertia")
    if inertia is not None:  # urdfdom drops an incomplete <inertia> with only a printed error
        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            if inertia.get(k) is None:
                raise UrdfError(
                    f"link {name!r}: <inertia> misses {k} (URDF needs ixx ixy ixz iyy iyz izz)"
                )
            _numbers(inertia.get(k), 1, f"link {name!r}: inertia {k}")


def _check_axis(joint) -> None:
    if joint.get("type") not in _AXIS_JOINTS:
        return
    axis = joint.find("axis")
    if axis is None:
        return  # URDF's default 1 0 0
    v = _numbers(axis.get("xyz"), 3, f"joint {joint.get('name')!r}: axis")
    if math.sqrt(sum(x * x for x in v)) < 1e-12:
        raise UrdfError(
            f"joint {joint.get('name')!r}: the axis {axis.get('xyz')!r} has zero "
            "length (a joint needs a direction)"
        )


def _tree(root, path) -> tuple[list[str], dict[str, str]]:
    """Link names and child -> parent links, checked: unique names, known links, one parent
    per link, one root, no cycle."""
    links = [el.get("name") for el in root.findall("link")]
    dup = sorted({n for n in links if links.count(n) > 1})
    if dup:
        raise UrdfError(f"URDF {path}: link name(s) {', '.join(map(repr, dup))} used twice")
    known = set(links)
    parent: dict[str, str] = {}
    for j in root.findall("joint"):
        name = j.get("name")
        p, c = (
            j.find(t).get("link") if j.find(t) is not None else None for t in ("parent", "child")
        )
        for side, link in (("parent", p), ("child", c)):
            if link not in known:
                shown = ", ".join(links[:20]) + (" ..." if len(links) > 20 else "")
                raise UrdfError(
                    f"joint {name!r}: {side} link {link!r} is not a link of the "
                    f"URDF (links: {shown})"
                )
        if c in parent:
            raise UrdfError(
                f"link {c!r} has two parent joints (a URDF is a tree): "
                f"close the loop with a pkm:loop_joint instead (urdf/README.md)"
            )
        parent[c] = p
    for link in links:  # walk up: a cycle never reaches a root
        seen, cur = [link], link
        while cur in parent:
            cur = parent[cur]
            if cur in seen:
                cycle = " -> ".join(seen[seen.index(cur) :] + [cur])
                raise UrdfError(
                    f"URDF {path}: the joints form a cycle {cycle}: a URDF is a "
                    "tree; close loops with pkm:loop_joint (urdf/README.md)"
                )
            seen.append(cur)
            if len(seen) > MAX_DEPTH:
                raise UrdfError(
                    f"URDF {path}: a chain deeper than {MAX_DEPTH} joints "
                    f"(at link {link!r}): too deep to model"
                )
    roots = [n for n in links if n not in parent]
    if len(roots) != 1:
        raise UrdfError(
            f"URDF {path}: {len(roots)} root links ({', '.join(roots[:10])}); a "
            "URDF has exactly one"
        )
    return links, parent


def check_urdf(root, path: str | Path = "<urdf>") -> None:
    """Check a parsed URDF (see the module doc).

    Raises:
        UrdfError: The first problem found, naming the link or joint.
    """
    links = root.findall("link")
    if len(links) > MAX_LINKS:
        raise UrdfError(f"URDF {path}: {len(links)} links, more than {MAX_LINKS}")
    if not links:
        raise UrdfError(f"URDF {path} has no <link>")
    _tree(root, path)
    for link in links:
        _check_inertial(link)
    for joint in root.findall("joint"):
        _check_axis(joint)
