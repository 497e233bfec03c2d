"""The ``urn:pkm_pin`` URDF extension: loop joints, actuated joints, task and named poses.

Syntax in ``urdf/README.md``. The elements are direct children of ``<robot>`` in the namespace
``urn:pkm_pin`` (pinocchio and urdfdom ignore them); they are read here with a safe lxml parse
(no entity expansion, no network) and checked against the pinocchio model built from the same
file. Other ``pkm:`` elements are left to the modules that own them. Lengths in m, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from .errors import KinematicsError, SpecError, UnknownNameError
from .loops import LOOP_TYPES, LoopJoint

__all__ = ["NS", "TASK_DOFS", "PkmDeclarations", "Pose", "Task", "add_loop_frames",
           "closed_poses", "loop_frame_names", "parse_pkm", "parse_pkm_root"]

NS = "urn:pkm_pin"
#: Task coordinates: frame origin in world (m), then roll, pitch, yaw (rad), R = Rz Ry Rx.
TASK_DOFS = ("x", "y", "z", "rx", "ry", "rz")
_FF_NEUTRAL = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Task:
    """The task of a PKM: which coordinates of which frame the inverse problem prescribes.

    Attributes:
        frame: Name of a frame of the model (a link, a joint or an operational frame).
        dofs: Subset of :data:`TASK_DOFS`, in the order of the target vector.
    """

    frame: str
    dofs: tuple[str, ...]

    def __post_init__(self):
        bad = [d for d in self.dofs if d not in TASK_DOFS]
        if bad or not self.dofs or len(set(self.dofs)) != len(self.dofs):
            raise SpecError(f"task dofs must be distinct names among {' '.join(TASK_DOFS)}, "
                            f"got {' '.join(self.dofs) or '(none)'!r}")

    def values(self, target) -> np.ndarray:
        """Target values in dofs order from an array (m, rad), a {dof: value} dict or a
        pin.SE3 (its translation and roll, pitch, yaw)."""
        if isinstance(target, pin.SE3):
            full = np.concatenate([target.translation, pin.rpy.matrixToRpy(target.rotation)])
            return np.array([full[TASK_DOFS.index(d)] for d in self.dofs])
        if isinstance(target, dict):
            if set(target) != set(self.dofs):
                raise SpecError(f"target keys {sorted(target)} must be the task dofs {self.dofs}")
            return np.array([float(target[d]) for d in self.dofs])
        t = np.asarray(target, float).reshape(-1)
        if t.size != len(self.dofs):
            raise SpecError(f"target has {t.size} values, the task has dofs {' '.join(self.dofs)}")
        return t

    def rows(self, M: pin.SE3, J6: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Task residual ``x(M) - t`` (angles wrapped to (-pi, pi]) and its Jacobian.

        Args:
            M: World placement of the task frame (m).
            J6: Its (6, nv) LOCAL_WORLD_ALIGNED frame Jacobian ``[v; w]``.
            t: Target values in dofs order (m, rad).

        Returns:
            (r, J): position rows ``p - p*`` with rows of v; angle rows ``rpy - rpy*`` with
            rows of ``E(rpy)^-1 w``, ``w = E(rpy) d(rpy)/dt`` (``pin.rpy`` WORLD Jacobian).
        """
        rpy = pin.rpy.matrixToRpy(M.rotation)
        k = [TASK_DOFS.index(d) for d in self.dofs]
        r = np.concatenate([M.translation, rpy])[k] - t
        ang = np.array([i >= 3 for i in k], dtype=bool)
        r[ang] = np.pi - np.mod(np.pi - r[ang], 2 * np.pi)
        E_inv = pin.rpy.computeRpyJacobianInverse(rpy, pin.ReferenceFrame.WORLD)
        return r, np.vstack([J6[:3], E_inv @ J6[3:]])[k]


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
        raise SpecError(f"<{etree.QName(el).localname}> ({_where(el)}) needs attribute {attr!r}")
    try:
        vals = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError:
        raise SpecError(f"{attr}={text!r} ({_where(el)}): expected numbers") from None
    if n is not None and vals.size != n:
        raise SpecError(f"{attr}={text!r} ({_where(el)}): expected {n} numbers, got {vals.size}")
    if not np.all(np.isfinite(vals)):
        raise SpecError(f"{attr}={text!r} ({_where(el)}): numbers must be finite")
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
        raise SpecError(f"{what} ({_where(el)}) is a zero vector")
    return tuple(float(x) for x in v / n)


def _loop(el, links: list[str]) -> LoopJoint:
    name = el.get("name")
    if not name:
        raise SpecError(f"<pkm:loop_joint> ({_where(el)}) needs a name")
    kind = el.get("type", "")
    if kind not in LOOP_TYPES:
        raise SpecError(f"loop joint {name!r}: type must be one of {', '.join(LOOP_TYPES)}, "
                        f"got {kind!r}")
    sides = []
    for side in ("link_a", "link_b"):
        s = _child(el, side)
        if s is None or not s.get("link"):
            raise SpecError(f"loop joint {name!r} needs <pkm:{side} link=\"...\">")
        if s.get("link") not in links:
            raise UnknownNameError("link", s.get("link"), links)
        sides.append((s.get("link"), _origin(s)))
    if sides[0][0] == sides[1][0]:
        raise SpecError(f"loop joint {name!r} couples link {sides[0][0]!r} to itself")
    # in document order, whichever spelling (<axis> or <pkm:axis>): the universal's order matters
    axes = [_floats(a, "xyz", 3) for a in el if a.tag in ("axis", _tag("axis"))]
    axis: tuple = (1.0, 0.0, 0.0)  # the URDF default
    if kind == "universal":
        if len(axes) != 2:
            raise SpecError(f"universal loop joint {name!r} needs two <axis>, got {len(axes)}")
        axis = tuple(_unit(a, el, f"axis of loop joint {name!r}") for a in axes)
        if abs(float(np.dot(axis[0], axis[1]))) > 1.0 - 1e-9:
            raise SpecError(f"universal loop joint {name!r}: the two axes are parallel")
    elif len(axes) > 1:
        raise SpecError(f"{kind} loop joint {name!r} takes one <axis>, got {len(axes)}")
    elif axes:
        axis = _unit(axes[0], el, f"axis of loop joint {name!r}")
    return LoopJoint(name, sides[0][0], sides[1][0], sides[0][1], sides[1][1], kind, axis)


def _free_flyer(model: pin.Model, urdf_joints: set[str]) -> bool:
    return (model.njoints > 1 and model.names[1] not in urdf_joints
            and model.joints[1].shortname() == "JointModelFreeFlyer")


def _pose(el, model: pin.Model, task: Task | None, ff: bool) -> Pose:
    name = el.get("name")
    if not name:
        raise SpecError(f"<pkm:pose> ({_where(el)}) needs a name")
    q = t = None
    if el.get("q") is not None:
        q = _floats(el, "q", None)
        if ff and q.size == model.nq - 7:
            q = np.concatenate([_FF_NEUTRAL, q])  # tree-only q under a free-flyer root
        if q.size != model.nq:
            raise SpecError(f"pose {name!r}: q has {q.size} values, the model has nq = "
                            f"{model.nq} (joints {' '.join(model.names[1:])})")
        q.setflags(write=False)
    if el.get("task") is not None:
        if task is None:
            raise SpecError(f"pose {name!r} gives task values but the robot has no <pkm:task>")
        t = _floats(el, "task", len(task.dofs))
        t.setflags(write=False)
    if q is None and t is None:
        raise SpecError(f"pose {name!r} needs q=\"...\" and/or task=\"...\"")
    return Pose(name, q, t)


def parse_pkm_root(root, model: pin.Model) -> PkmDeclarations:
    """Read the extension from a parsed ``<robot>`` element (see :func:`parse_pkm`)."""
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    urdf_joints = {j.get("name") for j in root.findall("joint")}
    movable = [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"
               and model.existJointName(j.get("name") or "")]
    loops = tuple(_loop(el, links) for el in root.findall(_tag("loop_joint")))
    names = [lj.name for lj in loops]
    clash = sorted({n for n in names if names.count(n) > 1 or n in urdf_joints})
    if clash:
        raise SpecError(f"loop joint names must be unique among all joints: {', '.join(clash)}")
    actuated: list[str] = []
    for el in root.findall(_tag("actuated")):
        for j in (el.get("joints") or "").split():
            if j not in movable:
                raise UnknownNameError("actuated joint", j, movable)
            if j in actuated:
                raise SpecError(f"joint {j!r} is declared actuated twice")
            actuated.append(j)
    tasks = root.findall(_tag("task"))
    if len(tasks) > 1:
        raise SpecError(f"a robot has at most one <pkm:task>, got {len(tasks)}")
    task = None
    if tasks:
        frame = tasks[0].get("frame") or ""
        valid = [f.name for f in model.frames] + [n for lj in loops for n in loop_frame_names(lj)]
        if frame not in valid:
            raise UnknownNameError("task frame", frame, valid)
        task = Task(frame, tuple((tasks[0].get("dofs") or "").split()))
    ff = _free_flyer(model, urdf_joints)
    poses: dict[str, Pose] = {}
    for el in root.findall(_tag("pose")):
        p = _pose(el, model, task, ff)
        if p.name in poses:
            raise SpecError(f"pose {p.name!r} is declared twice")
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
        SpecError: Malformed XML or a bad declaration (type, axes, dofs, pose length, ...).
    """
    parser = etree.XMLParser(resolve_entities=False, no_network=True, remove_comments=True)
    try:
        root = etree.parse(str(urdf), parser).getroot()
    except (etree.XMLSyntaxError, OSError) as exc:
        raise SpecError(f"cannot read URDF {urdf}: {exc}") from exc
    return parse_pkm_root(root, model)


def loop_frame_names(lj: LoopJoint) -> tuple[str, str]:
    """Names ``<loop>__a`` and ``<loop>__b`` of the two joint frames of a loop joint."""
    return f"{lj.name}__a", f"{lj.name}__b"


def add_loop_frames(model: pin.Model, loops) -> pin.Model:
    """A copy of ``model`` with two ``OP_FRAME`` per loop joint (``model`` is not modified).

    Frame ``<loop>__a`` hangs from the BODY frame of ``link_a`` with placement (in the parent
    joint frame) ``M_link * placement_a``; ``<loop>__b`` likewise on ``link_b``.

    Raises:
        UnknownNameError: A loop link is not a link of the model.
        SpecError: A frame of that name already exists.
    """
    out = pin.Model(model)
    links = {f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY}
    for lj in loops:
        for name, link, M in zip(loop_frame_names(lj), (lj.link_a, lj.link_b),
                                 (lj.placement_a, lj.placement_b)):
            if link not in links:
                raise UnknownNameError("link", link, links)
            if out.existFrame(name):
                raise SpecError(f"loop joint {lj.name!r}: a frame {name!r} already exists")
            body = model.frames[links[link]]
            out.addFrame(pin.Frame(name, body.parentJoint, links[link], body.placement * M,
                                   pin.FrameType.OP_FRAME))
    return out


def closed_poses(robot, poses: dict[str, Pose]) -> dict[str, np.ndarray]:
    """Declared poses closed: q alone -> DK at its actuated values (closure only if none
    actuated), q + task -> IKP from q, task alone -> IKP from the home pose or neutral.

    Args:
        robot: The Robot the poses belong to (loops, actuated joints, task, loop frames).
        poses: Declared poses (:attr:`PkmDeclarations.poses`).

    Returns:
        Name -> closed q (nq,), read-only, in declaration order.

    Raises:
        SpecError: A pose cannot be closed (the message gives the residual).
    """
    from .kinematics import actuated_values, solve_dk, solve_ik  # kinematics imports us

    out: dict[str, np.ndarray] = {}
    start = pin.neutral(robot.model)
    order = sorted(poses.values(), key=lambda p: (p.q is None, p.name != "home"))
    for p in order:
        try:
            if p.task is not None:
                q = solve_ik(robot, p.task, q0=p.q if p.q is not None else start).q
            elif not robot.loops:
                q = pin.normalize(robot.model, np.array(p.q, float))
            elif robot.actuated:
                q = solve_dk(robot, actuated_values(robot, p.q), q0=p.q).q
            else:
                q = solve_ik(robot, None, q0=p.q).q
        except KinematicsError as exc:
            raise SpecError(f"pose {p.name!r} of {robot.name!r} cannot be closed: {exc}") from exc
        q = np.array(q)
        q.setflags(write=False)
        out[p.name] = q
        if p.name == "home":
            start = q
    return {name: out[name] for name in poses}
