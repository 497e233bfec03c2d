"""The steps of :func:`~pkm_pin.robot.loading.load_robot`, each on its own.

1. :func:`resolve_source`: a name, path or xacro file -> what to load (:class:`RobotSource`).
2. :func:`pinocchio_model`: the URDF -> the pinocchio model with its free flyer and loop
   frames, and the ``pkm:`` declarations (:class:`ParsedRobot`).
3. :func:`~pkm_pin.robot.lazy_geometry.geometry_models`: the visual and collision geometry,
   built on first access.
4. :func:`srdf_configurations`: the SRDF reference configurations and the reference posture;
   the declared poses are then closed by the kinematics on the loaded robot
   (:func:`pkm_pin.kinematics.poses.closed_poses`).

Lengths in m, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import OptionError, RobotFileError, UnknownNameError, UrdfError
from pkm_pin.robot.erd_table import RobotEntry
from pkm_pin.robot.loops import add_loop_frames
from pkm_pin.robot.registry import expand_xacro, resolve, robots_dir, urdf_robot_name
from pkm_pin.robot.urdf_check import check_urdf, read_urdf
from pkm_pin.robot.urdf_ext import PkmDeclarations, parse_pkm_root

__all__ = [
    "ParsedRobot",
    "RobotSource",
    "pinocchio_model",
    "read_only",
    "resolve_source",
    "srdf_configurations",
]


@dataclass(frozen=True, eq=False)
class RobotSource:
    """What to load (step 1).

    Attributes:
        name: Table name, or the URDF file stem.
        path: The URDF file pinocchio parses (for a xacro input, the URDF xacro generated).
        entry: The registry entry (SRDF, reference posture, base), or None off the table.
        package_dirs: Folders that resolve ``package://`` URIs.
        free_flyer: Whether a free-flyer root joint is added.
        xacro_path: The ``.xacro`` input, or None.
        xacro_args: Its arguments (``name:=value``), as strings.
    """

    name: str
    path: Path
    entry: RobotEntry | None
    package_dirs: tuple[str, ...]
    free_flyer: bool
    xacro_path: Path | None
    xacro_args: dict[str, str]


@dataclass(frozen=True, eq=False)
class ParsedRobot:
    """The URDF read and modelled (step 2).

    Attributes:
        root: The parsed URDF (lxml root element).
        model: The pinocchio model (SI units), with the two loop frames of each loop joint.
        pkm: The ``urn:pkm_pin`` declarations (loops, actuated joints, task, declared poses).
    """

    root: object
    model: pin.Model
    pkm: PkmDeclarations


def read_only(q) -> np.ndarray:
    """A read-only float copy of configuration ``q``."""
    q = np.array(q, dtype=float)
    q.setflags(write=False)
    return q


def _free_flyer(entry: RobotEntry | None, free_flyer: bool | None, base: str | None) -> bool:
    """Whether to add a free-flyer root joint: ``base`` (checked against ``free_flyer``),
    else ``free_flyer``, else the table entry's default (False off the table)."""
    if base is not None:
        if base not in ("fixed", "free"):
            raise OptionError(f"base must be 'fixed' or 'free', got {base!r}")
        if free_flyer is not None and free_flyer != (base == "free"):
            raise OptionError(f"base={base!r} contradicts free_flyer={free_flyer!r}")
        free_flyer = base == "free"
    return (entry.free_flyer if entry else False) if free_flyer is None else bool(free_flyer)


def resolve_source(
    robot: str | Path,
    *,
    free_flyer: bool | None = None,
    package_dirs=None,
    base: str | None = None,
    xacro_args: dict | None = None,
    trust_xacro: bool = False,
) -> RobotSource:
    """Load step 1: what a name or path loads (the arguments as in ``load_robot``); a
    ``.xacro`` file is run through xacro into a temporary URDF.

    Raises:
        UnknownNameError: Neither a known name nor a path.
        RobotFileError: A path or a ``package_dirs`` folder that does not exist.
        OptionError: ``xacro_args`` for a file that is not ``.xacro``; a bad or contradicted
            ``base``.
        MissingDependency: A ``.xacro`` input without xacro installed.
    """
    name, path, entry, dirs = resolve(robot)
    if package_dirs is not None:
        missing = [str(d) for d in package_dirs if not Path(d).expanduser().is_dir()]
        if missing:
            raise RobotFileError(f"package folder(s) not found: {', '.join(missing)}")
        dirs = tuple(str(d) for d in package_dirs)
    source, xargs = None, {str(k): str(v) for k, v in (xacro_args or {}).items()}
    if path.suffix == ".xacro":
        given = tuple(str(d) for d in package_dirs) if package_dirs is not None else ()
        source, path = path, expand_xacro(path, xargs, trust=trust_xacro, folders=given)
        if entry is None:  # named after its <robot name>, as a URDF of its own would be
            name = urdf_robot_name(path) or name
    elif xargs:
        raise OptionError(f"xacro arguments {xargs} given for {path}, which is not a .xacro file")
    ff = _free_flyer(entry, free_flyer, base)
    return RobotSource(
        name=name,
        path=path,
        entry=entry,
        package_dirs=dirs,
        free_flyer=ff,
        xacro_path=source,
        xacro_args=xargs,
    )


def pinocchio_model(source: RobotSource) -> ParsedRobot:
    """Load step 2: the URDF checked, modelled by pinocchio (with the free flyer of
    ``source``), its ``pkm:`` declarations read and the loop frames added.

    Raises:
        UrdfError: The URDF does not parse (pinocchio's message; a hint for a single link
            without free flyer) or a ``pkm:`` declaration is wrong.
        UnknownNameError: A ``pkm:`` declaration names an unknown link, joint or frame.
    """
    path, ff = source.path, source.free_flyer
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
    return ParsedRobot(root=root, model=model, pkm=pkm)


def srdf_configurations(
    model: pin.Model, entry: RobotEntry | None
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Load step 4: the SRDF reference configurations of a table entry (read into
    ``model.referenceConfigurations``), and the reference posture.

    Returns:
        ``(references, q0)``: every SRDF posture by name, normalised, (nq,) and read-only
        (empty without an SRDF); q0 (nq,) read-only, the entry's ``ref_posture``, else
        ``pin.neutral(model)``.

    Raises:
        RobotFileError: The entry's SRDF file does not exist.
        UnknownNameError: The entry's reference posture is not in its SRDF.
    """
    refs: dict[str, np.ndarray] = {}
    q0 = pin.neutral(model)
    if entry is not None and entry.srdf is not None:
        srdf = robots_dir() / entry.srdf
        if not srdf.is_file():
            raise RobotFileError(f"SRDF file not found: {srdf}")
        pin.loadReferenceConfigurations(model, str(srdf), False)
        refs = {
            e.key(): read_only(pin.normalize(model, e.data()))
            for e in model.referenceConfigurations
        }
        if entry.ref_posture is not None:
            if entry.ref_posture not in refs:
                raise UnknownNameError("reference configuration", entry.ref_posture, refs)
            q0 = refs[entry.ref_posture]
    return refs, read_only(q0)
