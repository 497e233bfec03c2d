"""Which spec a robot gets: its shipped TOML, a given TOML path or object, or the defaults."""

from __future__ import annotations

import warnings
from pathlib import Path

from pkm_pin.errors import OptionError, RobotFileError
from pkm_pin.options import check_choice
from pkm_pin.robot.loading import Robot
from pkm_pin.robot.registry import shipped_dir
from pkm_pin.spec.defaults import default_spec
from pkm_pin.spec.elastic import ElasticSpec
from pkm_pin.spec.joint_stiffness import JOINT_MODELS
from pkm_pin.spec.toml_io import load_spec

__all__ = [
    "EMBEDDED",
    "MissingMeshWarning",
    "resolve_spec",
    "robot_and_spec",
    "same_named_spec",
    "shipped_spec_path",
]

#: the ``spec`` that selects the embedded defaults for any robot (``--spec embedded``)
EMBEDDED = "embedded"


def shipped_spec_path(robot: Robot) -> Path | None:
    """The TOML of a robot this package ships (``<stem>.toml`` beside ``<stem>.urdf`` in the
    shipped robots' folder), or None: a user's URDF never takes a spec it was not given, even
    with a TOML of the same name beside it (:func:`same_named_spec`)."""
    if robot.urdf_path is None:  # pinocchio objects: no file, no spec of their own
        return None
    path = Path(robot.urdf_path)
    if path.resolve().parent != shipped_dir().resolve():
        return None
    own = path.with_suffix(".toml")
    return own if own.is_file() else None


def same_named_spec(robot: Robot) -> Path | None:
    """A TOML of the URDF's name beside a robot file that is not shipped (not used unless
    given as the spec: a note may point at it), or None."""
    if robot.urdf_path is None or shipped_spec_path(robot) is not None:
        return None
    other = Path(robot.urdf_path).with_suffix(".toml")
    return other if other.is_file() else None


def resolve_spec(
    robot: Robot, spec=None, *, joints: str = "locked", from_inertia: bool = False
) -> ElasticSpec:
    """The spec a robot gets: for ``spec`` None, its shipped TOML (the robots this package
    ships) or else the embedded defaults; :data:`EMBEDDED` for the embedded defaults of any
    robot; a TOML path; or an ElasticSpec as it is. The one rule of the API and the CLI.

    Args:
        robot: The loaded robot.
        spec: None, :data:`EMBEDDED`, a TOML path or an :class:`ElasticSpec`.
        joints: The joint model of the embedded defaults (:data:`JOINT_MODELS`): "locked"
            (every joint locked: upper bounds on the frequencies) or "elastic-from-limits"
            (revolute joints elastic with a stiffness in N m/rad from their URDF effort limit
            in N m, :mod:`pkm_pin.spec.joint_stiffness`).
        from_inertia: The embedded defaults size the tubes of links without collision
            geometry from their URDF inertia (meshes missing).

    Raises:
        OptionError: For an unknown ``joints``, or "elastic-from-limits" with a spec of its
            own (a given one or the robot's shipped TOML): joint stiffnesses belong in its
            ``[joints.X]`` tables.
    """
    check_choice("joints", joints, JOINT_MODELS)
    embedded = isinstance(spec, str) and spec == EMBEDDED
    own = shipped_spec_path(robot) if spec is None else None
    if joints != "locked" and not embedded and (spec is not None or own is not None):
        given = "the given spec" if spec is not None else f"the robot's shipped spec {own}"
        raise OptionError(
            f"{joints!r} applies to the embedded defaults only, not to {given}: give its joints "
            "a stiffness in [joints.X] tables (state = 'elastic', stiffness in N m/rad)",
            argument="joints",
        )
    if embedded or (spec is None and own is None):
        return default_spec(robot, joints=joints, from_inertia=from_inertia)
    if spec is None:
        return load_spec(own)
    if isinstance(spec, ElasticSpec):
        return spec
    return load_spec(Path(spec))


class MissingMeshWarning(UserWarning):
    """A robot's meshes were not found: the embedded defaults sized its tubes otherwise."""


def robot_and_spec(load, spec=None, *, joints: str = "locked", geometry: bool = False):
    """A robot and the spec it gets (:func:`resolve_spec`), loading its geometry where the
    embedded defaults size tubes from it.

    The embedded defaults size each link's tube from its collision geometry: the robot is
    loaded with its meshes. When they cannot be found, the tubes of the links without them are
    sized from their URDF inertias instead, said by a :class:`MissingMeshWarning` of its own
    (the model changes: other frequencies, another number of coordinates).

    Args:
        load: ``load(geometry: bool) -> Robot``: how to load the robot (name or path, base,
            package folders, xacro arguments).
        spec, joints: As in :func:`resolve_spec`.
        geometry: Load the geometry also for a spec of the robot's own (a viewer draws it).

    Returns:
        ``(robot, spec)``.
    """
    defaults = spec is None or (isinstance(spec, str) and spec == EMBEDDED)
    meshless = None
    if defaults:
        try:
            robot = load(True)
        except RobotFileError as exc:  # a missing mesh (the URDF itself raises again below)
            robot, meshless = load(False), exc
            if shipped_spec_path(robot) is not None and spec is None:
                meshless = None  # its own spec sizes nothing from meshes
    else:
        robot = load(geometry)
    if meshless is not None:
        warnings.warn(
            f"the meshes of {robot.name} were not found ({meshless}): the embedded default "
            "spec sizes the tubes of links without them from their URDF inertias instead of "
            "their collision geometry, which changes the model; point at the folder holding "
            "the package:// meshes (package_dirs=, on the command line --package-dir DIR)",
            MissingMeshWarning,
            stacklevel=2,
        )
    from_inertia = meshless is not None
    return robot, resolve_spec(robot, spec, joints=joints, from_inertia=from_inertia)
