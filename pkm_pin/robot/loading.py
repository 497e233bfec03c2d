"""Robot loading: example-robot-data arms, the repository's own URDFs, any URDF or xacro path.

Everything is parsed by pinocchio (``pin.buildModelFromUrdf`` / ``pin.buildGeomFromUrdf``);
the ``urn:pkm_pin`` declarations (loops, actuation, task, poses) by
:mod:`pkm_pin.robot.urdf_ext`, and the declared poses are closed by
:func:`pkm_pin.kinematics.poses.closed_poses`. Lengths are in m, masses in kg, rotational
inertias in kg m^2, angles in rad.

Geometry on demand: the visual and collision GeometryModels open their meshes on first access
of ``Robot.visual_model`` / ``Robot.collision_model`` (once, thread-safe), not at load time:
the elastic model never reads the visual meshes, and only the embedded defaults read the
collision geometry. A mesh that cannot be found is still refused at load time.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import OptionError, RobotFileError, UnknownNameError, UrdfError
from pkm_pin.geometry import frame_index, frame_indices
from pkm_pin.kinematics.poses import closed_poses
from pkm_pin.kinematics.task import Task
from pkm_pin.robot.loops import LoopJoint, add_loop_frames
from pkm_pin.robot.registry import expand_xacro, mesh_problem, resolve, robots_dir
from pkm_pin.robot.urdf_check import check_urdf, read_urdf
from pkm_pin.robot.urdf_ext import parse_pkm_root

__all__ = ["Robot", "joint_values", "load_robot", "named_configuration"]


class _LazyGeometry:
    """One GeometryModel of a robot, built from its URDF on first use, once (thread-safe).

    It holds the model the geometry is built on (with its loop frames), the URDF path, the
    geometry type and the package dirs; pickling keeps the recipe, not the lock.
    """

    def __init__(self, model, path: Path, kind, dirs: tuple[str, ...]):
        self.recipe = (model, path, kind, dirs)
        self._lock = threading.Lock()
        self._built = None

    def __reduce__(self):
        return _LazyGeometry, self.recipe

    def get(self):
        """The GeometryModel, built by the first caller (the others wait for it).

        Raises:
            RobotFileError: Pinocchio cannot read a mesh.
        """
        with self._lock:
            if self._built is None:
                model, path, kind, dirs = self.recipe
                try:
                    self._built = pin.buildGeomFromUrdf(
                        model, str(path), kind, package_dirs=list(dirs)
                    )
                except ValueError as exc:  # pinocchio: "Mesh package://... could not be found."
                    raise RobotFileError(f"{exc} (URDF {path}, package_dirs {list(dirs)})") from exc
            return self._built


class _GeometryField:
    """``Robot.visual_model`` / ``Robot.collision_model``: a read-only dataclass field whose
    value may be a :class:`_LazyGeometry`, resolved (and cached on the instance) on access."""

    ready = False  # True once the dataclass is made: until then the field has no default

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            if self.ready:
                return self
            raise AttributeError(self.name)
        value = obj.__dict__[self.name]
        if isinstance(value, _LazyGeometry):
            value = obj.__dict__[self.name] = value.get()
        return value

    def __set__(self, obj, value) -> None:  # only the dataclass __init__ gets here (frozen)
        obj.__dict__[self.name] = value


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot (compare by identity: it holds arrays and pinocchio objects).

    Attributes:
        name: Table name, or the URDF file stem when loaded from a path.
        urdf_path: Absolute path of the URDF file pinocchio parsed: for a xacro input, the URDF
            xacro generated in a temporary folder of the process (it exists until the process
            exits, so a robot reloads from it; :func:`~pkm_pin.robot.registry.expand_xacro`).
        model: Kinematic and inertial pinocchio model (SI units).
        collision_model: Collision geometry, or None when loaded with ``geometry=False``; its
            meshes are read on first access (thread-safe, once).
        visual_model: Visual geometry, or None when loaded with ``geometry=False``; its meshes
            are read on first access (the viewer's), not by the elastic model.
        package_dirs: Folders used to resolve ``package://`` mesh URIs.
        q0: Reference configuration (nq,), read-only: the SRDF posture named by the table
            entry, else ``pin.neutral(model)``.
        reference_configurations: All SRDF postures by name, each (nq,) and read-only.
        free_flyer: True if joint 1 is a free-flyer root joint.
        loops: Loop-closure joints declared in the URDF (``urdf/README.md``); the model has
            two OP_FRAMEs ``<loop>__a`` / ``<loop>__b`` per loop joint (its joint frames).
        actuated: Actuated URDF joint names (the others are passive).
        task: Frame and coordinates the inverse kinematics prescribes, or None.
        poses: Declared poses by name, closed by the kinematics (loops closed to 1e-12),
            each (nq,) and read-only; ``q0`` is ``poses["home"]`` when there is one.
        xacro_path: The ``.xacro`` file the URDF was generated from, or None.
        xacro_args: The xacro arguments it was generated with (``name:=value``).
    """

    name: str
    urdf_path: Path
    model: pin.Model
    collision_model: pin.GeometryModel | None = _GeometryField()  # no default: see ready
    visual_model: pin.GeometryModel | None = _GeometryField()
    package_dirs: tuple[str, ...]
    q0: np.ndarray
    reference_configurations: dict[str, np.ndarray]
    free_flyer: bool
    loops: tuple[LoopJoint, ...] = ()
    actuated: tuple[str, ...] = ()
    task: Task | None = None
    poses: dict[str, np.ndarray] = field(default_factory=dict)
    xacro_path: Path | None = None
    xacro_args: dict[str, str] = field(default_factory=dict)

    def __repr__(self) -> str:  # reads no mesh
        def state(kind: str) -> str:
            value = vars(self)[f"{kind}_model"]
            lazy = isinstance(value, _LazyGeometry)
            return f"{kind} " + ("on demand" if lazy else "none" if value is None else "loaded")

        return (
            f"Robot(name={self.name!r}, urdf_path={str(self.urdf_path)!r}, nq={self.model.nq}, "
            f"nv={self.model.nv}, free_flyer={self.free_flyer}, loops={len(self.loops)}, "
            f"geometry: {state('collision')}, {state('visual')})"
        )

    def frame_id(self, name: str) -> int:
        """Index of the frame called ``name`` in ``model.frames`` (a BODY frame wins when
        several share the name; looked up in a table built on first use: the model is never
        mutated).

        Raises:
            UnknownNameError: No frame has that name (the message lists the frame names).
        """
        return frame_index(self.model, name, self._frame_ids)

    @cached_property
    def _frame_ids(self) -> dict[str, int]:
        return frame_indices(self.model)

    def joint_id(self, name: str) -> int:
        """Index (>= 1) of the joint called ``name``; ``"universe"`` is not a joint here.

        Raises:
            UnknownNameError: No joint has that name (the message lists the joint names).
        """
        valid = list(self.model.names)[1:]
        if name not in valid:
            raise UnknownNameError("joint", name, valid)
        return int(self.model.getJointId(name))

    def link_names(self) -> list[str]:
        """Names of the URDF links (pinocchio ``BODY`` frames), in frame order."""
        return [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]

    def movable_joint_names(self) -> list[str]:
        """Names of the joints with at least one degree of freedom, in joint order."""
        m = self.model
        return [m.names[j] for j in range(1, m.njoints) if m.joints[j].nv > 0]


vars(Robot)["collision_model"].ready = vars(Robot)["visual_model"].ready = True


def _read_only(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=float)
    q.setflags(write=False)
    return q


def load_robot(
    robot: str | Path | Robot,
    *,
    geometry: bool = True,
    free_flyer: bool | None = None,
    package_dirs: tuple[str, ...] | None = None,
    base: str | None = None,
    xacro_args: dict[str, str] | None = None,
) -> Robot:
    """Load a robot with pinocchio, with its ``urn:pkm_pin`` declarations (loops, actuated
    joints, task, poses; see ``urdf/README.md``).

    Args:
        robot: A name from :func:`available_robots`, a path to a ``.urdf`` or ``.xacro`` file
            (run through xacro into a temporary URDF, see ``Robot.urdf_path``), or a Robot
            (returned unchanged).
        geometry: Give the robot its visual and collision GeometryModels, each built (its
            meshes opened) on first access; every mesh must be found now. False: no geometry
            (kinematics and inertia only).
        free_flyer: Put a ``JointModelFreeFlyer`` root joint (nq += 7, nv += 6); None takes
            the table entry's default (False for paths and shipped URDFs).
        package_dirs: Folders that resolve ``package://`` URIs; None picks them from the source.
        base: ``"free"`` (a free-flyer root joint: the robot floats, 6 rigid-body zero modes) or
            ``"fixed"`` (the root link clamped to the world); None: the robot's own default,
            the same by name and by path (free for the floating robots of the registry: talos,
            ...; fixed otherwise). Same as ``free_flyer``, which it replaces.
        xacro_args: Arguments of a ``.xacro`` input, ``{"name": "ur5e"}`` for ``name:=ur5e``
            (needs ``pip install "pkm_pin[xacro]"``).

    Returns:
        The loaded :class:`Robot`.

    Raises:
        UnknownNameError: ``robot`` is neither a known name nor a path.
        RobotFileError: The URDF path, its SRDF or (``geometry=True``) a mesh does not exist
            (a mesh that exists but does not parse raises it on first access of the geometry).
        UrdfError: Pinocchio cannot parse the URDF, a ``pkm:`` declaration is wrong or a
            declared pose cannot be closed.
        UnknownNameError: A ``pkm:`` declaration names an unknown link, joint or frame.
        OptionError: ``xacro_args`` for an input that is not a ``.xacro`` file.
        MissingDependency: A ``.xacro`` input without xacro installed.
    """
    if isinstance(robot, Robot):
        return robot
    name, path, entry, dirs = resolve(robot)
    dirs = tuple(str(d) for d in package_dirs) if package_dirs is not None else dirs
    source, xargs = None, {str(k): str(v) for k, v in (xacro_args or {}).items()}
    if path.suffix == ".xacro":
        source, path = path, expand_xacro(path, xargs)
    elif xargs:
        raise OptionError(f"xacro arguments {xargs} given for {path}, which is not a .xacro file")
    if base is not None:
        if base not in ("fixed", "free"):
            raise OptionError(f"base must be 'fixed' or 'free', got {base!r}")
        if free_flyer is not None and free_flyer != (base == "free"):
            raise OptionError(f"base={base!r} contradicts free_flyer={free_flyer!r}")
        free_flyer = base == "free"
    ff = (entry.free_flyer if entry else False) if free_flyer is None else bool(free_flyer)
    root = read_urdf(path)
    check_urdf(root, path)
    try:
        args = (pin.JointModelFreeFlyer(),) if ff else ()
        model = pin.buildModelFromUrdf(str(path), *args)
    except (ValueError, RuntimeError, IndexError) as exc:
        single = len(root.findall("link")) == 1 and not root.findall("joint")
        hint = " (a single-link URDF needs free_flyer=True)" if single and not ff else ""
        raise UrdfError(f"pinocchio cannot parse URDF {path}: {exc}{hint}") from exc
    pkm = parse_pkm_root(root, model)
    model = add_loop_frames(model, pkm.loops) if pkm.loops else model
    visual = collision = None
    if geometry:  # meshes are read on first access; a missing one is refused now
        bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        problem = mesh_problem(root, dirs, bodies)
        if problem is not None:
            raise RobotFileError(f"{problem} (URDF {path}, package_dirs {list(dirs)})")
        visual = _LazyGeometry(model, path, pin.GeometryType.VISUAL, dirs)
        collision = _LazyGeometry(model, path, pin.GeometryType.COLLISION, dirs)
    refs: dict[str, np.ndarray] = {}
    q0 = pin.neutral(model)
    if entry is not None and entry.srdf is not None:
        srdf = robots_dir() / entry.srdf
        if not srdf.is_file():
            raise RobotFileError(f"SRDF file not found: {srdf}")
        pin.loadReferenceConfigurations(model, str(srdf), False)
        refs = {
            e.key(): _read_only(pin.normalize(model, e.data()))
            for e in model.referenceConfigurations
        }
        if entry.ref_posture is not None:
            if entry.ref_posture not in refs:
                raise UnknownNameError("reference configuration", entry.ref_posture, refs)
            q0 = refs[entry.ref_posture]

    def make(q0, poses):  # not dataclasses.replace: that would read the geometry
        return Robot(
            name,
            path,
            model,
            collision,
            visual,
            dirs,
            q0,
            refs,
            ff,
            pkm.loops,
            pkm.actuated,
            pkm.task,
            poses,
            xacro_path=source,
            xacro_args=xargs,
        )

    rob = make(_read_only(q0), {})
    if not pkm.poses:
        return rob
    poses = closed_poses(rob, pkm.poses)
    return make(poses.get("home", rob.q0), poses)


def _scalar_joints(robot: Robot) -> dict[str, tuple[int, int]]:
    """Joint name -> (idx_q, nq) of the joints with one degree of freedom (nq 1, or 2 for a
    continuous joint stored as cos, sin)."""
    m = robot.model
    out = {}
    for j in range(1, m.njoints):
        jm = m.joints[j]
        if jm.nv == 1 and jm.nq in (1, 2):
            out[m.names[j]] = (jm.idx_q, jm.nq)
    return out


def joint_values(robot: Robot, q) -> dict[str, float | list[float]]:
    """The joint coordinates of ``q`` by joint name (rad or m; a continuous joint as its angle,
    a free-flyer as its 7 coordinates x y z qx qy qz qw)."""
    q = np.asarray(q, dtype=float)
    scalar = _scalar_joints(robot)
    m = robot.model
    out: dict[str, float | list[float]] = {}
    for j in range(1, m.njoints):
        name, jm = m.names[j], m.joints[j]
        if jm.nq == 0:
            continue
        if name in scalar and jm.nq == 2:
            out[name] = float(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
        elif name in scalar:
            out[name] = float(q[jm.idx_q])
        else:
            out[name] = [float(v) for v in q[jm.idx_q : jm.idx_q + jm.nq]]
    return out


def named_configuration(robot: Robot, text: str) -> np.ndarray:
    """A configuration (nq,) from a name or from joint values.

    Args:
        robot: The robot.
        text: A declared pose (``robot.poses``, ``pkm:pose``) or SRDF ``group_state``
            (``robot.reference_configurations``) name, e.g. ``"home"``; or ``NAME=VALUE``
            pairs separated by spaces or commas, ``"shoulder_lift_joint=-1.2 elbow_joint=1.5"``
            (rad or m), the other joints at the reference posture ``robot.q0``.

    Returns:
        The configuration, a new writable array.

    Raises:
        UnknownNameError: An unknown configuration or joint name (lists the valid ones).
        OptionError: A value that is not a finite number.
    """
    items = [s for s in text.replace(",", " ").split() if s]
    if len(items) == 1 and "=" not in items[0]:
        named = {**robot.reference_configurations, **robot.poses}
        if not named:
            raise OptionError(
                f"{robot.name} declares no named configuration (SRDF group_state or pkm:pose): "
                f"{items[0]!r}; give the nq numbers or JOINT=VALUE pairs"
            )
        if items[0] not in named:
            raise UnknownNameError("configuration", items[0], named)
        return np.array(named[items[0]], dtype=float)
    scalar = _scalar_joints(robot)
    q = np.array(robot.q0, dtype=float)
    for item in items:
        name, _, value = item.partition("=")
        if name not in scalar:
            raise UnknownNameError("joint", name, scalar)
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if not np.isfinite(v):
            raise OptionError(f"joint {name}: expected a finite number, got {value!r}")
        i, nq = scalar[name]
        q[i : i + nq] = (np.cos(v), np.sin(v)) if nq == 2 else v
    return q
