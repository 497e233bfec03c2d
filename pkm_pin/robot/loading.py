"""Robot loading: example-robot-data arms, the repository's own URDFs, any URDF or xacro path.

Everything is parsed by pinocchio (``pin.buildModelFromUrdf`` / ``pin.buildGeomFromUrdf``);
the ``urn:pkm_pin`` declarations (loops, actuation, task, poses) by
:mod:`pkm_pin.robot.urdf_ext`, and the declared poses are closed by
:func:`pkm_pin.kinematics.poses.closed_poses`. Lengths are in m, masses in kg, rotational
inertias in kg m^2, angles in rad.

:func:`load_robot` composes the steps of :mod:`pkm_pin.robot.load_steps`: what to load, the
pinocchio model, the geometry, the poses. Geometry on demand
(:mod:`pkm_pin.robot.lazy_geometry`): the visual and collision GeometryModels open their meshes
on first access of ``Robot.visual_model`` / ``Robot.collision_model`` (once, thread-safe), not
at load time: the elastic model never reads the visual meshes, and only the embedded defaults
read the collision geometry. A mesh that cannot be found is still refused at load time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import OptionError, UnknownNameError
from pkm_pin.kinematics.plans import RobotPlans
from pkm_pin.kinematics.poses import closed_poses
from pkm_pin.kinematics.residuals import frame_id
from pkm_pin.kinematics.task import Task
from pkm_pin.robot.from_pinocchio import (
    ROBOT_INPUTS,
    floating,
    pinocchio_parts,
    reference_posture,
)
from pkm_pin.robot.lazy_geometry import GeometryField, geometry_models, geometry_state
from pkm_pin.robot.load_steps import (
    pinocchio_model,
    read_only,
    resolve_source,
    srdf_configurations,
)
from pkm_pin.robot.loops import LoopJoint

__all__ = ["Robot", "joint_values", "load_robot", "named_configuration"]


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot (compare by identity: it holds arrays and pinocchio objects).

    Attributes:
        name: Table name, or the URDF file stem when loaded from a path.
        urdf_path: Absolute path of the URDF file pinocchio parsed (None for a robot given as
            pinocchio objects): for a xacro input, the URDF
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
        plans: The robot's kinematic plans (:class:`~pkm_pin.kinematics.plans.RobotPlans`:
            loop frames, frame ids, per-thread scratch Data), built on first use; not an
            argument, not compared, pickled empty.
    """

    name: str
    urdf_path: Path | None
    model: pin.Model
    collision_model: pin.GeometryModel | None = GeometryField()  # no default: see ready
    visual_model: pin.GeometryModel | None = GeometryField()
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
    plans: RobotPlans = field(
        default_factory=RobotPlans, init=False, compare=False, hash=False, repr=False
    )

    def __repr__(self) -> str:  # reads no mesh
        def state(kind: str) -> str:
            return f"{kind} {geometry_state(vars(self)[f'{kind}_model'])}"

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
        return frame_id(self, name)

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


def load_robot(
    robot: str | Path | Robot,
    *,
    geometry: bool = True,
    free_flyer: bool | None = None,
    package_dirs: tuple[str, ...] | None = None,
    base: str | None = None,
    xacro_args: dict[str, str] | None = None,
    trust_xacro: bool = False,
) -> Robot:
    """Load a robot with pinocchio, with its ``urn:pkm_pin`` declarations (loops, actuated
    joints, task, poses; see ``urdf/README.md``).

    Args:
        robot: A name from :func:`available_robots`, a path to a ``.urdf`` or ``.xacro`` file
            (run through xacro into a temporary URDF, see ``Robot.urdf_path``), a Robot
            (returned unchanged), or pinocchio's own objects: a ``pin.Model``, a
            ``pin.RobotWrapper`` or a ``(model, collision_model, visual_model)`` triple (used as
            they are: a serial robot without a file, :mod:`pkm_pin.robot.from_pinocchio`).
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
        trust_xacro: Expand a ``.xacro`` input as xacro does, running any Python its
            expressions hold; by default only arithmetic, reading nothing outside its folder
            and ``package_dirs`` (:mod:`pkm_pin.robot.xacro_sandbox`).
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
        TypeError: An input of none of these kinds (the message lists them).
    """
    if isinstance(robot, Robot):
        return robot
    parts = pinocchio_parts(robot)
    if parts is not None:
        return _from_pinocchio(*parts, geometry=geometry)
    if not isinstance(robot, (str, PathLike)):
        raise TypeError(f"a robot is {ROBOT_INPUTS}; got a {type(robot).__name__}")
    source = resolve_source(
        robot,
        free_flyer=free_flyer,
        package_dirs=package_dirs,
        base=base,
        xacro_args=xacro_args,
        trust_xacro=trust_xacro,
    )
    parsed = pinocchio_model(source)
    visual = collision = None
    if geometry:  # meshes are read on first access; a missing one is refused now
        visual, collision = geometry_models(
            parsed.root, parsed.model, source.path, source.package_dirs
        )
    refs, q0 = srdf_configurations(parsed.model, source.entry)

    def make(q0, poses):  # not dataclasses.replace: that would read the geometry
        return Robot(
            name=source.name,
            urdf_path=source.path,
            model=parsed.model,
            collision_model=collision,
            visual_model=visual,
            package_dirs=source.package_dirs,
            q0=q0,
            reference_configurations=refs,
            free_flyer=source.free_flyer,
            loops=parsed.pkm.loops,
            actuated=parsed.pkm.actuated,
            task=parsed.pkm.task,
            poses=poses,
            xacro_path=source.xacro_path,
            xacro_args=source.xacro_args,
        )

    return _posed(make, q0, parsed.pkm.poses)


def _from_pinocchio(model, collision, visual, *, geometry: bool) -> Robot:
    """A :class:`Robot` of pinocchio objects (:mod:`pkm_pin.robot.from_pinocchio`)."""
    return Robot(
        name=model.name,
        urdf_path=None,
        model=model,
        collision_model=collision if geometry else None,
        visual_model=visual if geometry else None,
        package_dirs=(),
        q0=read_only(reference_posture(model)),
        reference_configurations={},
        free_flyer=floating(model),
        loops=(),
        actuated=(),
        task=None,
        poses={},
        xacro_path=None,
        xacro_args={},
    )


def _posed(make, q0: np.ndarray, declared: dict) -> Robot:
    """Load step 4, the declared poses: the robot ``make(q0, poses)`` at its reference
    posture ``q0``, then with its declared poses closed by the kinematics on it (q0 the
    ``"home"`` pose when there is one)."""
    robot = make(q0, {})
    if not declared:
        return robot
    poses = closed_poses(robot, declared)
    return make(poses.get("home", robot.q0), poses)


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
