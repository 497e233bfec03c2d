"""pkm_pin: elastodynamics of robots (serial arms and parallel kinematic machines) on Pinocchio.

Two levels of API:

* one call: :func:`modes`, :func:`deflection`, :func:`compliance` take a robot name or URDF,
  an optional spec (TOML path or :class:`ElasticSpec`) and ``q``;
* objects: :func:`load_robot` -> :func:`build_layout` (once per robot and spec) ->
  :func:`build_model` (per pose) -> :func:`compute_modes`, :func:`static_deflection`,
  :func:`cartesian_compliance`; for PKMs :func:`solve_ik` / :func:`solve_dk` and
  :func:`frequency_map`; motions: :func:`quintic` / :func:`quintic_task` / :func:`load_csv`
  (a :class:`Trajectory`) -> :func:`inverse_dynamics` (rigid) and :func:`elastic_response`
  (a :class:`Response`: deviation, torques rigid vs elastic); the meshcat viewer is
  :class:`pkm_pin.viewer.Viewer`.

The subpackages follow the data flow (``docs/architecture.md``): :mod:`~pkm_pin.robot` ->
:mod:`~pkm_pin.kinematics` / :mod:`~pkm_pin.spec` -> :mod:`~pkm_pin.elastic` ->
:mod:`~pkm_pin.analysis` -> :mod:`~pkm_pin.viewer`, :mod:`~pkm_pin.cli`.

>>> import pkm_pin as pp
>>> m = pp.modes("ur5", count=3)
>>> m.frequencies_hz.shape, m.frequencies_hz.dtype.name
((3,), 'float64')
"""

from __future__ import annotations

from pkm_pin._version import __version__
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.response import Response
from pkm_pin.analysis.statics import Deflection, static_deflection
from pkm_pin.analysis.statics import compliance as cartesian_compliance
from pkm_pin.analysis.sweep import frequency_map
from pkm_pin.analysis.workspace import FrequencyMap, MapOptions
from pkm_pin.elastic.layout import Layout, build_layout
from pkm_pin.elastic.model import ElasticModel, build_model
from pkm_pin.errors import (
    GeometryError,
    KinematicsError,
    MechanismError,
    MissingDependency,
    OptionError,
    PkmPinError,
    RobotFileError,
    SpecError,
    SweepError,
    UnknownNameError,
    UrdfError,
    ViewerError,
)
from pkm_pin.kinematics.rigid_dynamics import RigidDynamics, inverse_dynamics
from pkm_pin.kinematics.solver import solve_dk, solve_ik
from pkm_pin.kinematics.trajectory import Trajectory, load_csv, quintic, quintic_task
from pkm_pin.robot.loading import Robot, load_robot
from pkm_pin.robot.registry import available_robots
from pkm_pin.spec.defaults import default_spec
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import PRESETS as MATERIALS
from pkm_pin.spec.materials import Material
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Circle, Rectangle, RectTube, Tube
from pkm_pin.spec.toml_io import load_spec

__all__ = [
    "__version__",
    "MATERIALS",
    "Circle",
    "Deflection",
    "DynamicsOptions",
    "ElasticModel",
    "ElasticSpec",
    "FrequencyMap",
    "GeometryError",
    "JointSpec",
    "KinematicsError",
    "Layout",
    "LinkSpec",
    "MapOptions",
    "Material",
    "MechanismError",
    "MissingDependency",
    "Modes",
    "OptionError",
    "PkmPinError",
    "PointMass",
    "RectTube",
    "Rectangle",
    "Response",
    "RigidDynamics",
    "Robot",
    "RobotFileError",
    "SpecError",
    "SweepError",
    "Trajectory",
    "Tube",
    "UnknownNameError",
    "UrdfError",
    "ViewerError",
    "available_robots",
    "build_layout",
    "build_model",
    "cartesian_compliance",
    "compliance",
    "compute_modes",
    "default_spec",
    "deflection",
    "elastic_model",
    "elastic_response",
    "frequency_map",
    "inverse_dynamics",
    "load_csv",
    "load_robot",
    "load_spec",
    "modes",
    "quintic",
    "quintic_task",
    "resolve_spec",
    "solve_dk",
    "solve_ik",
    "static_deflection",
]


def elastic_model(
    robot, spec=None, q=None, *, mass="consistent", condensation="cammarata"
) -> ElasticModel:
    """Load (if needed), describe and build the elastic model of a robot at ``q``.

    Args:
        robot: a name (``"ur5"``), a URDF path, or a :class:`~pkm_pin.robot.Robot`.
        spec: None (embedded defaults), a TOML path, or an :class:`~pkm_pin.spec.ElasticSpec`.
        q: configuration (``nq``), default the robot's reference posture.
        mass: ``"consistent"`` or ``"lumped"``.
        condensation: ``"cammarata"`` or ``"none"``.
    """
    if not isinstance(robot, Layout):
        robot = load_robot(robot, geometry=spec is None)
        robot = build_layout(robot, resolve_spec(robot, spec))
    return build_model(robot, q, mass=mass, condensation=condensation)


def modes(robot, spec=None, q=None, count: int = 10, **kw) -> Modes:
    """Lowest ``count`` natural modes (frequencies in Hz) of a robot at ``q``."""
    return compute_modes(elastic_model(robot, spec, q, **kw), count)


def deflection(robot, frame: str, wrench, spec=None, q=None, **kw) -> Deflection:
    """Static deflection under a wrench ``[Fx Fy Fz Cx Cy Cz]`` (N, N m, world) at ``frame``."""
    return static_deflection(elastic_model(robot, spec, q, **kw), [(frame, wrench)])


def compliance(robot, frame: str, spec=None, q=None, **kw):
    """6x6 Cartesian compliance ``[u; r] = C [F; C]`` at ``frame`` (world axes, SI)."""
    return cartesian_compliance(elastic_model(robot, spec, q, **kw), frame)
