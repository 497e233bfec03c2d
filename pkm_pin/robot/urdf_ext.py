"""The ``urn:pkm_pin`` URDF extension: loop joints, actuated joints, task and named poses.

Syntax in ``urdf/README.md``. The elements are direct children of ``<robot>`` in the namespace
``urn:pkm_pin`` (pinocchio and urdfdom ignore them); they are read here with a safe lxml parse
(no entity expansion, no network) and checked against the pinocchio model built from the same
file. Other ``pkm:`` elements are left to the modules that own them. Lengths in m, angles in rad.
This module only reads declarations: the declared poses are closed by
:func:`pkm_pin.kinematics.poses.closed_poses`, the loop frames added by
:func:`pkm_pin.robot.loops.add_loop_frames`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from pkm_pin.errors import OptionError, UnknownNameError, UrdfError
from pkm_pin.geometry import is_free_root
from pkm_pin.kinematics.closure import LOOP_TYPES
from pkm_pin.kinematics.task import Task
from pkm_pin.robot.loops import LoopJoint, check_distinct
from pkm_pin.robot.urdf_check import read_urdf

__all__ = ["NS", "PkmDeclarations", "Pose", "parse_pkm", "parse_pkm_root"]

NS = "urn:pkm_pin"
_FF_NEUTRAL = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class Pose:
    """A named configuration as declared (not yet closed).

    Attributes:
        name: Pose name.
        q: Full configuration (nq,) read-only, or None (then found from ``task`` by the IKP).
        task: Task values (len(task.dofs),) in m and rad, read-only, or None.
    """

    name: str
    q: np.ndarray | None = None
    task: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class PkmDeclarations:
    """Everything a URDF declares in the ``urn:pkm_pin`` namespace (empty when none).

    Attributes:
        loops: Loop-closure joints, in file order.
        actuated: Actuated URDF joint names, in file order.
        task: The task, or None.
        poses: Declared poses by name, in file order.
    """

    loops: tuple[LoopJoint, ...] = ()
    actuated: tuple[str, ...] = ()
    task: Task | None = None
    poses: dict[str, Pose] = field(default_factory=dict)


def _tag(name: str) -> str:
    return f"{{{NS}}}{name}"


def _where(el) -> str:
    return f"line {el.sourceline}"


def _floats(el, attr: str, n: int | None, default: str | None = None) -> np.ndarray:
    text = el.get(attr, default)
    if text is None:
        raise UrdfError(f"<{etree.QName(el).localname}> ({_where(el)}) needs attribute {attr!r}")
    try:
        vals = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError:
        raise UrdfError(f"{attr}={text!r} ({_where(el)}): expected numbers") from None
    if n is not None and vals.size != n:
        raise UrdfError(f"{attr}={text!r} ({_where(el)}): expected {n} numbers, got {vals.size}")
    if not np.all(np.isfinite(vals)):
        raise UrdfError(f"{attr}={text!r} ({_where(el)}): numbers must be finite")
    return vals


def _child(el, name: str):
    """Child ``name`` in the pkm namespace or in none (``<origin>`` and ``<axis>`` as in URDF)."""
    hit = el.find(_tag(name))
    return hit if hit is not None else el.find(name)


def _origin(el) -> pin.SE3:
    o = _child(el, "origin")
    if o is None:
        return pin.SE3.Identity()
    xyz, rpy = _floats(o, "xyz", 3, "0 0 0"), _floats(o, "rpy", 3, "0 0 0")
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _unit(v: np.ndarray, el, what: str) -> tuple[float, ...]:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise UrdfError(f"{what} ({_where(el)}) is a zero vector")
    return tuple(float(x) for x in v / n)


def _loop(el, links: list[str]) -> LoopJoint:
    name = el.get("name")
    if not name:
        raise UrdfError(f"<pkm:loop_joint> ({_where(el)}) needs a name")
    kind = el.get("type", "")
    if kind not in LOOP_TYPES:
        raise UrdfError(
            f"loop joint {name!r}: type must be one of {', '.join(LOOP_TYPES)}, got {kind!r}"
        )
    sides = []
    for side in ("link_a", "link_b"):
        s = _child(el, side)
        if s is None or not s.get("link"):
            raise UrdfError(f'loop joint {name!r} needs <pkm:{side} link="...">')
        if s.get("link") not in links:
            raise UnknownNameError("link", s.get("link"), links)
        sides.append((s.get("link"), _origin(s)))
    if sides[0][0] == sides[1][0]:
        raise UrdfError(f"loop joint {name!r} couples link {sides[0][0]!r} to itself")
    # in document order, whichever spelling (<axis> or <pkm:axis>): the universal's order matters
    axes = [_floats(a, "xyz", 3) for a in el if a.tag in ("axis", _tag("axis"))]
    axis: tuple = (1.0, 0.0, 0.0)  # the URDF default
    if kind == "universal":
        if len(axes) != 2:
            raise UrdfError(f"universal loop joint {name!r} needs two <axis>, got {len(axes)}")
        axis = tuple(_unit(a, el, f"axis of loop joint {name!r}") for a in axes)
        if abs(float(np.dot(axis[0], axis[1]))) > 1.0 - 1e-9:
            raise UrdfError(f"universal loop joint {name!r}: the two axes are parallel")
    elif len(axes) > 1:
        raise UrdfError(f"{kind} loop joint {name!r} takes one <axis>, got {len(axes)}")
    elif axes:
        axis = _unit(axes[0], el, f"axis of loop joint {name!r}")
    return LoopJoint(name, sides[0][0], sides[1][0], sides[0][1], sides[1][1], kind, axis)


def _free_flyer(model: pin.Model, urdf_joints: set[str]) -> bool:
    return model.njoints > 1 and model.names[1] not in urdf_joints and is_free_root(model, 1)


def _pose(el, model: pin.Model, task: Task | None, ff: bool) -> Pose:
    name = el.get("name")
    if not name:
        raise UrdfError(f"<pkm:pose> ({_where(el)}) needs a name")
    q = t = None
    if el.get("q") is not None:
        q = _floats(el, "q", None)
        if ff and q.size == model.nq - 7:
            q = np.concatenate([_FF_NEUTRAL, q])  # tree-only q under a free-flyer root
        if q.size != model.nq:
            raise UrdfError(
                f"pose {name!r}: q has {q.size} values, the model has nq = "
                f"{model.nq} (joints {' '.join(model.names[1:])})"
            )
        q.setflags(write=False)
    if el.get("task") is not None:
        if task is None:
            raise UrdfError(f"pose {name!r} gives task values but the robot has no <pkm:task>")
        t = _floats(el, "task", len(task.dofs))
        t.setflags(write=False)
    if q is None and t is None:
        raise UrdfError(f'pose {name!r} needs q="..." and/or task="..."')
    return Pose(name, q, t)


def parse_pkm_root(root, model: pin.Model) -> PkmDeclarations:
    """Read the extension from a parsed ``<robot>`` element (see :func:`parse_pkm`)."""
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    urdf_joints = {j.get("name") for j in root.findall("joint")}
    movable = [
        j.get("name")
        for j in root.findall("joint")
        if j.get("type") != "fixed" and model.existJointName(j.get("name") or "")
    ]
    loops = tuple(_loop(el, links) for el in root.findall(_tag("loop_joint")))
    names = [lj.name for lj in loops]
    clash = sorted({n for n in names if names.count(n) > 1 or n in urdf_joints})
    if clash:
        raise UrdfError(f"loop joint names must be unique among all joints: {', '.join(clash)}")
    check_distinct(loops)
    actuated: list[str] = []
    for el in root.findall(_tag("actuated")):
        for j in (el.get("joints") or "").split():
            if j not in movable:
                raise UnknownNameError("actuated joint", j, movable)
            if j in actuated:
                raise UrdfError(f"joint {j!r} is declared actuated twice")
            actuated.append(j)
    tasks = root.findall(_tag("task"))
    if len(tasks) > 1:
        raise UrdfError(f"a robot has at most one <pkm:task>, got {len(tasks)}")
    task = None
    if tasks:
        frame = tasks[0].get("frame") or ""
        valid = [f.name for f in model.frames] + [n for lj in loops for n in lj.frame_names]
        if frame not in valid:
            raise UnknownNameError("task frame", frame, valid)
        try:
            task = Task(frame, tuple((tasks[0].get("dofs") or "").split()))
        except OptionError as exc:
            raise UrdfError(f"<pkm:task> ({_where(tasks[0])}): {exc}") from None
    ff = _free_flyer(model, urdf_joints)
    poses: dict[str, Pose] = {}
    for el in root.findall(_tag("pose")):
        p = _pose(el, model, task, ff)
        if p.name in poses:
            raise UrdfError(f"pose {p.name!r} is declared twice")
        poses[p.name] = p
    return PkmDeclarations(loops, tuple(actuated), task, poses)


def parse_pkm(urdf: str | Path, model: pin.Model) -> PkmDeclarations:
    """Parse and check the ``urn:pkm_pin`` declarations of a URDF file.

    Args:
        urdf: Path of the URDF file.
        model: The pinocchio model built from that file (read only; it gives the link, joint
            and frame names and nq).

    Returns:
        The declarations; all fields empty when the file has none.

    Raises:
        UnknownNameError: A loop link, an actuated joint (must be a movable URDF joint) or the
            task frame does not exist (the message lists the valid names).
        UrdfError: Malformed XML or a bad declaration (type, axes, dofs, pose length, ...).
    """
    return parse_pkm_root(read_urdf(urdf), model)
