"""Where robots come from: example-robot-data's files by name, the shipped robots, any path.

``pip install example-robot-data`` ships the data only; the names here are those of its
upstream Python loader (``ur3`` loads the UR3 here, not the UR5 as upstream does). The shipped
robots (the PKMs of the repository's ``urdf/`` folder) load by their file stem: from the
source tree, or from ``pkm_pin/data/robots`` in an installed wheel.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pkm_pin.errors import RobotFileError, UnknownNameError

__all__ = [
    "ERD_ROBOTS",
    "RobotEntry",
    "available_robots",
    "package_dirs",
    "resolve",
    "robots_dir",
    "shipped_dir",
    "shipped_robots",
]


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


def _d(
    folder: str,
    urdf: str,
    srdf: str | None = None,
    ref: str | None = None,
    free_flyer: bool = False,
) -> RobotEntry:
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
    """The folder of the shipped robots: each ``<stem>.urdf`` there loads by its stem.

    An installed wheel carries them in ``pkm_pin/data/robots``; a source checkout (or an
    editable install) reads the repository's ``urdf/`` folder.
    """
    package = Path(__file__).resolve().parents[1]
    installed = package / "data" / "robots"
    return installed if installed.is_dir() else package.parent / "urdf"


def shipped_robots() -> dict[str, Path]:
    """Shipped robot name (file stem) -> URDF path."""
    folder = shipped_dir()
    return {p.stem: p for p in sorted(folder.glob("*.urdf"))} if folder.is_dir() else {}


def available_robots() -> list[str]:
    """Sorted names accepted by :func:`~pkm_pin.robot.load_robot`: ERD entries whose files
    exist, and the shipped robots."""
    root = robots_dir()
    erd = {name for name, entry in ERD_ROBOTS.items() if (root / entry.urdf).is_file()}
    return sorted(erd | set(shipped_robots()))


def resolve(robot: str | Path) -> tuple[str, Path, RobotEntry | None, tuple[str, ...]]:
    """Name, URDF path, table entry (None off-table) and package dirs of a name or path.

    Raises:
        UnknownNameError: Neither a known name nor a path (lists the names).
        RobotFileError: A path that does not exist.
    """
    shipped = shipped_robots()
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
        for name, p in shipped.items():  # a known file by path is the same robot as by name
            if p.resolve() == path:
                return name, path, None, (str(shipped_dir()),)
        root = robots_dir()
        for name, entry in ERD_ROBOTS.items():
            if (root / entry.urdf).resolve() == path:
                return name, path, entry, package_dirs()
        dirs = dict.fromkeys([str(path.parent), str(path.parent.parent), *package_dirs()])
        return path.stem, path, None, tuple(dirs)
    raise UnknownNameError("robot", text, available_robots())
