"""Robot loading: example-robot-data arms, the repository's own URDFs, or any URDF path.

Everything is parsed by pinocchio (``pin.buildModelFromUrdf`` / ``pin.buildGeomFromUrdf``).
Lengths are in m, masses in kg, rotational inertias in kg m^2, angles in rad.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import PkmPinError, SpecError, UnknownNameError
from pkm_pin.loops import LoopJoint
from pkm_pin.urdf_ext import Task, add_loop_frames, closed_poses, parse_pkm

__all__ = ["ERD_ROBOTS", "Robot", "RobotEntry", "RobotFileError", "available_robots",
           "link_inertias", "load_robot", "package_dirs", "robots_dir", "shipped_dir"]


class RobotFileError(PkmPinError, FileNotFoundError):
    """A robot description file (URDF, SRDF or mesh) that does not exist."""


@dataclass(frozen=True)
class RobotEntry:
    """One robot of example-robot-data.

    Attributes:
        urdf: URDF path relative to :func:`robots_dir`.
        srdf: SRDF path relative to :func:`robots_dir` (reference postures), or None.
        ref_posture: Name of the SRDF ``group_state`` used as ``Robot.q0``, or None (neutral).
        free_flyer: True if the root link floats (a ``JointModelFreeFlyer`` root joint).
    """

    urdf: str
    srdf: str | None = None
    ref_posture: str | None = None
    free_flyer: bool = False


def _d(folder: str, urdf: str, srdf: str | None = None, ref: str | None = None,
       free_flyer: bool = False) -> RobotEntry:
    return RobotEntry(f"{folder}/{urdf}", srdf and f"{folder}/{srdf}", ref, free_flyer)


_UR, _TALOS, _TS, _TIAGO = "ur_description", "talos_data", "srdf/talos.srdf", "tiago_description"
_PANDA, _PS, _DP = "panda_description", "srdf/panda.srdf", "double_pendulum_description"

#: Names as in example-robot-data's python loader (except ``ur3``, which loads the UR3 here).
ERD_ROBOTS: dict[str, RobotEntry] = {
    "ur3": _d(_UR, "urdf/ur3_robot.urdf"),
    "ur3_gripper": _d(_UR, "urdf/ur3_gripper.urdf", "srdf/ur3_gripper.srdf"),
    "ur3_limited": _d(_UR, "urdf/ur3_joint_limited_robot.urdf"),
    "ur5": _d(_UR, "urdf/ur5_robot.urdf", "srdf/ur5.srdf"),
    "ur5_gripper": _d(_UR, "urdf/ur5_gripper.urdf", "srdf/ur5_gripper.srdf"),
    "ur5_limited": _d(
        _UR, "urdf/ur5_joint_limited_robot.urdf", "srdf/ur5_joint_limited_robot.srdf"
    ),
    "ur10": _d(_UR, "urdf/ur10_robot.urdf"),
    "ur10_limited": _d(_UR, "urdf/ur10_joint_limited_robot.urdf"),
    "panda": _d(_PANDA, "urdf/panda.urdf", _PS, "default"),
    "panda_collision": _d(_PANDA, "urdf/panda_collision.urdf", _PS, "default"),
    "kinova": _d("kinova_description", "robots/kinova.urdf", "srdf/kinova.srdf", "arm_up"),
    "z1": _d("z1_description", "urdf/z1.urdf", "srdf/z1.srdf", "arm_up"),
    "xarm7": _d("xarm_description", "urdf/xarm7.urdf", "srdf/xarm7.srdf", "home"),
    "so100": _d("so_arm_description", "urdf/so100.urdf"),
    "so101": _d("so_arm_description", "urdf/so101.urdf"),
    "baxter": _d(
        "baxter_description", "urdf/baxter.urdf", "srdf/baxter_manipulation.srdf", "neutral"
    ),
    "talos_arm": _d(_TALOS, "robots/talos_left_arm.urdf", _TS, "half_sitting"),
    "talos": _d(_TALOS, "robots/talos_reduced.urdf", _TS, "half_sitting", True),
    "talos_box": _d(_TALOS, "robots/talos_reduced_box.urdf", _TS, "half_sitting", True),
    "talos_full": _d(_TALOS, "robots/talos_full_v2.urdf", _TS, "half_sitting", True),
    "talos_full_box": _d(_TALOS, "robots/talos_full_v2_box.urdf", _TS, "half_sitting", True),
    "tiago": _d(_TIAGO, "robots/tiago.urdf"),
    "tiago_no_hand": _d(_TIAGO, "robots/tiago_no_hand.urdf"),
    "tiago_dual": _d(_TIAGO, "robots/tiago_dual.urdf"),
    "tiago_pro": _d("tiago_pro_description", "robots/tiago_pro.urdf"),
    "finger_edu": _d(
        "finger_edu_description", "robots/finger_edu.urdf", "srdf/finger_edu.srdf", "hanging"
    ),
    "asr_twodof": _d("asr_twodof_description", "urdf/TwoDofs.urdf"),
    "double_pendulum": _d(_DP, "urdf/double_pendulum.urdf"),
    "double_pendulum_continuous": _d(_DP, "urdf/double_pendulum_continuous.urdf"),
    "double_pendulum_simple": _d(_DP, "urdf/double_pendulum_simple.urdf"),
}


@lru_cache(maxsize=1)
def package_dirs() -> tuple[str, ...]:
    """Folders that resolve ``package://example-robot-data/robots/...`` mesh URIs.

    Returns:
        One folder, ``.../cmeel.prefix/share`` (it contains ``example-robot-data/``).
    """
    dist = importlib.metadata.distribution("example-robot-data")
    return (str(Path(dist.locate_file("cmeel.prefix/share"))),)


def robots_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (one sub-folder per robot)."""
    return Path(package_dirs()[0]) / "example-robot-data" / "robots"


def shipped_dir() -> Path:
    """The repository's ``urdf/`` folder: each ``<stem>.urdf`` there loads by its stem."""
    return Path(__file__).resolve().parent.parent / "urdf"


def _shipped() -> dict[str, Path]:
    folder = shipped_dir()
    return {p.stem: p for p in sorted(folder.glob("*.urdf"))} if folder.is_dir() else {}


def available_robots() -> list[str]:
    """Sorted names accepted by :func:`load_robot`: ERD entries whose files exist + shipped."""
    root = robots_dir()
    erd = {name for name, entry in ERD_ROBOTS.items() if (root / entry.urdf).is_file()}
    return sorted(erd | set(_shipped()))


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot (compare by identity: it holds arrays and pinocchio objects).

    Attributes:
        name: Table name, or the URDF file stem when loaded from a path.
        urdf_path: Absolute path of the URDF file.
        model: Kinematic and inertial pinocchio model (SI units).
        collision_model: Collision geometry, or None when loaded with ``geometry=False``.
        visual_model: Visual geometry, or None when loaded with ``geometry=False``.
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
    """

    name: str
    urdf_path: Path
    model: pin.Model
    collision_model: pin.GeometryModel | None
    visual_model: pin.GeometryModel | None
    package_dirs: tuple[str, ...]
    q0: np.ndarray
    reference_configurations: dict[str, np.ndarray]
    free_flyer: bool
    loops: tuple[LoopJoint, ...] = ()
    actuated: tuple[str, ...] = ()
    task: Task | None = None
    poses: dict[str, np.ndarray] = field(default_factory=dict)

    def frame_id(self, name: str) -> int:
        """Index of the frame called ``name`` in ``model.frames``.

        Raises:
            UnknownNameError: No frame has that name (the message lists the frame names).
        """
        return frame_index(self.model, name)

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


def frame_index(model: pin.Model, name: str) -> int:
    """Index of the frame ``name``; a BODY frame wins when several frames share the name.

    Raises:
        UnknownNameError: No frame has that name (the message lists the frame names).
    """
    hits = [i for i, f in enumerate(model.frames) if f.name == name]
    if not hits:
        raise UnknownNameError("frame", name, {f.name for f in model.frames})
    body = [i for i in hits if model.frames[i].type == pin.FrameType.BODY]
    return (body or hits)[0]


def _read_only(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=float)
    q.setflags(write=False)
    return q


def _resolve(robot: str | Path) -> tuple[str, Path, RobotEntry | None, tuple[str, ...]]:
    """Name, URDF path, table entry (None off-table) and package dirs of ``robot``."""
    shipped = _shipped()
    if isinstance(robot, str) and robot in shipped:
        return robot, shipped[robot], None, (str(shipped_dir()),)
    if isinstance(robot, str) and robot in ERD_ROBOTS:
        entry = ERD_ROBOTS[robot]
        path = robots_dir() / entry.urdf
        if not path.is_file():
            raise UnknownNameError("robot", robot, available_robots())
        return robot, path, entry, package_dirs()
    text = str(robot)
    if isinstance(robot, Path) or text.endswith(".urdf") or "/" in text or "\\" in text:
        path = Path(robot).expanduser().resolve()
        if not path.is_file():
            raise RobotFileError(f"URDF file not found: {path}")
        dirs = dict.fromkeys([str(path.parent), str(path.parent.parent), *package_dirs()])
        return path.stem, path, None, tuple(dirs)
    raise UnknownNameError("robot", text, available_robots())


def load_robot(
    robot: str | Path | Robot,
    *,
    geometry: bool = True,
    free_flyer: bool | None = None,
    package_dirs: tuple[str, ...] | None = None,
) -> Robot:
    """Load a robot with pinocchio, with its ``urn:pkm_pin`` declarations (loops, actuated
    joints, task, poses; see ``urdf/README.md``).

    Args:
        robot: A name from :func:`available_robots`, a path to a ``.urdf`` file, or a Robot
            (returned unchanged).
        geometry: Build the visual and collision GeometryModels (meshes are opened); False
            skips them (fast, kinematics and inertia only).
        free_flyer: Put a ``JointModelFreeFlyer`` root joint (nq += 7, nv += 6); None takes
            the table entry's default (False for paths and shipped URDFs).
        package_dirs: Folders that resolve ``package://`` URIs; None picks them from the source.

    Returns:
        The loaded :class:`Robot`.

    Raises:
        UnknownNameError: ``robot`` is neither a known name nor a path.
        RobotFileError: The URDF path, its SRDF or (``geometry=True``) a mesh does not exist.
        SpecError: Pinocchio cannot parse the URDF, a ``pkm:`` declaration is wrong or a
            declared pose cannot be closed.
        UnknownNameError: A ``pkm:`` declaration names an unknown link, joint or frame.
    """
    if isinstance(robot, Robot):
        return robot
    name, path, entry, dirs = _resolve(robot)
    dirs = tuple(str(d) for d in package_dirs) if package_dirs is not None else dirs
    ff = (entry.free_flyer if entry else False) if free_flyer is None else bool(free_flyer)
    try:
        args = (pin.JointModelFreeFlyer(),) if ff else ()
        model = pin.buildModelFromUrdf(str(path), *args)
    except (ValueError, RuntimeError, IndexError) as exc:
        hint = "" if ff else " (a single-link URDF needs free_flyer=True)"
        raise SpecError(f"pinocchio cannot parse URDF {path}: {exc}{hint}") from exc
    pkm = parse_pkm(path, model)
    model = add_loop_frames(model, pkm.loops) if pkm.loops else model
    visual = collision = None
    if geometry:
        kinds = (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
        try:
            visual, collision = (
                pin.buildGeomFromUrdf(model, str(path), k, package_dirs=list(dirs)) for k in kinds
            )
        except ValueError as exc:  # pinocchio: "Mesh package://... could not be found."
            raise RobotFileError(f"{exc} (URDF {path}, package_dirs {list(dirs)})") from exc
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
    rob = Robot(name, path, model, collision, visual, dirs, _read_only(q0), refs, ff,
                pkm.loops, pkm.actuated, pkm.task)
    if not pkm.poses:
        return rob
    poses = closed_poses(rob, pkm.poses)
    return replace(rob, poses=poses, q0=poses.get("home", rob.q0))


def _from_parameters(params: np.ndarray, tol: float) -> pin.Inertia:
    """Inertia from pinocchio's 10 dynamic parameters; zero if the mass is below ``tol``."""
    return pin.Inertia.FromDynamicParameters(params) if params[0] > tol else pin.Inertia.Zero()


def link_inertias(model: pin.Model) -> dict[str, pin.Inertia]:
    """Each URDF link's own inertia, expressed in that link's frame (its BODY frame).

    Pinocchio merges a link and the links fixed to it (URDF ``fixed`` joints) into
    ``model.inertias[j]`` of their common joint j (joint 0 for links fixed to the world); the
    ``FIXED_JOINT`` frame above each fixed child keeps the child's own inertia, in the child's
    frame. The link on joint j itself is what remains of ``model.inertias[j]`` once its fixed
    descendants are removed (subtraction done on the dynamic parameters, which are linear).

    Args:
        model: A pinocchio model built from a URDF.

    Returns:
        Link (BODY frame) name -> inertia in the link frame: mass (kg), CoM ``lever`` (m) and
        rotational inertia about the CoM (kg m^2), in link axes; a massless link gives
        ``Inertia.Zero()``. Summed over links the masses equal
        ``pin.computeTotalMass(model) + model.inertias[0].mass``.
    """
    frames = model.frames
    fixed_type, body_type = pin.FrameType.FIXED_JOINT, pin.FrameType.BODY
    rest = [model.inertias[j].toDynamicParameters() for j in range(model.njoints)]
    for f in list(frames)[1:]:  # frame 0 is "universe"
        if f.type == fixed_type:
            rest[f.parentJoint] -= f.placement.act(f.inertia).toDynamicParameters()
    out: dict[str, pin.Inertia] = {}
    for f in frames:
        if f.type != body_type:
            continue
        parent = frames[f.parentFrame]
        if f.parentFrame != 0 and parent.type == fixed_type:
            in_joint = parent.placement.act(parent.inertia)
        else:
            tol = 1e-12 * max(1.0, model.inertias[f.parentJoint].mass)
            in_joint = _from_parameters(rest[f.parentJoint], tol)
        out[f.name] = f.placement.actInv(in_joint)
    return out
