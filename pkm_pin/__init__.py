"""pkm_pin: elastodynamics of robots (serial arms and parallel kinematic machines) on Pinocchio.

Two levels of API, each idea named once per level:

* one call: :func:`modes`, :func:`deflection`, :func:`compliance` take a robot name or URDF,
  an optional spec (TOML path or :class:`ElasticSpec`) and ``q``;
* objects: :func:`load_robot` -> :func:`build_layout` (once per robot and spec) ->
  :func:`build_model` (per pose) -> :func:`compute_modes`, :func:`static_deflection`,
  :func:`cartesian_compliance` on the :class:`ElasticModel`.

==================  ==============================  ============================================
idea                one call (robot name or URDF)   objects (a layout, then a model)
==================  ==============================  ============================================
elastic model       :func:`elastic_model`           :func:`build_model` -> :class:`ElasticModel`
natural modes       :func:`modes`                   :func:`compute_modes` -> :class:`Modes`
static deflection   :func:`deflection`              :func:`static_deflection` ->
                                                    :class:`Deflection`
6x6 compliance      :func:`compliance`              :func:`cartesian_compliance`
model choices       keywords ``mass=``,             :class:`ModelOptions` (``options=`` of
                    ``condensation=``               :func:`build_model`, ``model.options``)
==================  ==============================  ============================================

The object-level functions accept ``mass=``/``condensation=`` too, as a shorthand for their
:class:`ModelOptions` (:mod:`pkm_pin.elastic.model_options`). Deprecated names (a
DeprecationWarning, the same object): ``pkm_pin.analysis.compliance`` and
``pkm_pin.analysis.statics.compliance`` (:func:`cartesian_compliance`),
``pkm_pin.spec.PRESETS`` and ``pkm_pin.spec.materials.PRESETS`` (:data:`MATERIALS`),
``ElasticModel.method`` (``model.options.condensation``).

Further objects: for PKMs :func:`solve_ik` / :func:`solve_dk` and :func:`frequency_map`;
motions: :func:`quintic` / :func:`quintic_task` / :func:`load_csv` (a :class:`Trajectory`) ->
:func:`inverse_dynamics` (rigid) and :func:`elastic_response` (a :class:`Response`: deviation,
torques rigid vs elastic); the meshcat viewer is :class:`pkm_pin.viewer.Viewer`.

The subpackages follow the data flow (``docs/architecture.md``): :mod:`~pkm_pin.robot` ->
:mod:`~pkm_pin.kinematics` / :mod:`~pkm_pin.spec` -> :mod:`~pkm_pin.elastic` ->
:mod:`~pkm_pin.analysis` (one model) -> :mod:`~pkm_pin.sweep` (workspace maps),
:mod:`~pkm_pin.design` (sensitivities, optimisation, updating) -> :mod:`~pkm_pin.output`,
:mod:`~pkm_pin.viewer`, :mod:`~pkm_pin.cli`; :mod:`~pkm_pin.linalg` below them all. Every
public name here is imported on first use (PEP 562 ``__getattr__``; ``__all__`` and ``dir()``
list them all): ``import pkm_pin`` loads no numerical stack.

>>> import pkm_pin as pp
>>> m = pp.modes("ur5", count=3)
>>> m.frequencies_hz.shape, m.frequencies_hz.dtype.name
((3,), 'float64')
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from pkm_pin._version import __version__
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

if TYPE_CHECKING:
    from pkm_pin.analysis.modal import Modes
    from pkm_pin.analysis.statics import Deflection
    from pkm_pin.elastic.model import ElasticModel

#: public name -> (module, name there), imported on first access (PEP 562): ``import pkm_pin``
#: (and the ``pkm-pin`` command line) loads no numerical stack it does not use
_LAZY = {
    "DynamicsOptions": ("pkm_pin.analysis.dynamics", "DynamicsOptions"),
    "elastic_response": ("pkm_pin.analysis.dynamics", "elastic_response"),
    "Modes": ("pkm_pin.analysis.modal", "Modes"),
    "compute_modes": ("pkm_pin.analysis.modal", "compute_modes"),
    "Response": ("pkm_pin.analysis.response", "Response"),
    "Deflection": ("pkm_pin.analysis.statics", "Deflection"),
    "static_deflection": ("pkm_pin.analysis.statics", "static_deflection"),
    "cartesian_compliance": ("pkm_pin.analysis.statics", "cartesian_compliance"),
    "frequency_map": ("pkm_pin.sweep.run", "frequency_map"),
    "FrequencyMap": ("pkm_pin.sweep.workspace", "FrequencyMap"),
    "MapOptions": ("pkm_pin.sweep.workspace", "MapOptions"),
    "Layout": ("pkm_pin.elastic.layout", "Layout"),
    "build_layout": ("pkm_pin.elastic.layout", "build_layout"),
    "ElasticModel": ("pkm_pin.elastic.model", "ElasticModel"),
    "build_model": ("pkm_pin.elastic.model", "build_model"),
    "ModelOptions": ("pkm_pin.elastic.model_options", "ModelOptions"),
    "RigidDynamics": ("pkm_pin.kinematics.rigid_dynamics", "RigidDynamics"),
    "inverse_dynamics": ("pkm_pin.kinematics.rigid_dynamics", "inverse_dynamics"),
    "solve_dk": ("pkm_pin.kinematics.solver", "solve_dk"),
    "solve_ik": ("pkm_pin.kinematics.solver", "solve_ik"),
    "Trajectory": ("pkm_pin.kinematics.trajectory", "Trajectory"),
    "load_csv": ("pkm_pin.kinematics.trajectory", "load_csv"),
    "quintic": ("pkm_pin.kinematics.trajectory", "quintic"),
    "quintic_task": ("pkm_pin.kinematics.trajectory", "quintic_task"),
    "Robot": ("pkm_pin.robot.loading", "Robot"),
    "load_robot": ("pkm_pin.robot.loading", "load_robot"),
    "available_robots": ("pkm_pin.robot.registry", "available_robots"),
    "default_spec": ("pkm_pin.spec.defaults", "default_spec"),
    "ElasticSpec": ("pkm_pin.spec.elastic", "ElasticSpec"),
    "JointSpec": ("pkm_pin.spec.elastic", "JointSpec"),
    "LinkSpec": ("pkm_pin.spec.elastic", "LinkSpec"),
    "PointMass": ("pkm_pin.spec.elastic", "PointMass"),
    "MATERIALS": ("pkm_pin.spec.materials", "MATERIALS"),
    "Material": ("pkm_pin.spec.materials", "Material"),
    "resolve_spec": ("pkm_pin.spec.resolve", "resolve_spec"),
    "Circle": ("pkm_pin.spec.sections", "Circle"),
    "Rectangle": ("pkm_pin.spec.sections", "Rectangle"),
    "RectTube": ("pkm_pin.spec.sections", "RectTube"),
    "Tube": ("pkm_pin.spec.sections", "Tube"),
    "load_spec": ("pkm_pin.spec.toml_io", "load_spec"),
}


#: the subpackages, reachable as attributes after ``import pkm_pin`` as when it imported them
_SUBPACKAGES = (
    "analysis",
    "cli",
    "design",
    "elastic",
    "kinematics",
    "linalg",
    "output",
    "robot",
    "spec",
    "sweep",
    "viewer",
)


def __getattr__(name: str):
    """A public name of :data:`_LAZY` or a subpackage (imported once, then a plain attribute)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names and the subpackages (not the module's own imports)."""
    return sorted({*__all__, *_SUBPACKAGES})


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
    "ModelOptions",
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
    robot, spec=None, q=None, *, mass="consistent", condensation="cammarata", joints="locked"
) -> ElasticModel:
    """Load (if needed), describe and build the elastic model of a robot at ``q``.

    Args:
        robot: a name (``"ur5"``), a URDF path, or a :class:`~pkm_pin.robot.Robot`.
        spec: None (embedded defaults), a TOML path, or an :class:`~pkm_pin.spec.ElasticSpec`.
        q: configuration (``nq``), default the robot's reference posture.
        mass: ``"consistent"`` or ``"lumped"``; condensation: ``"cammarata"`` or ``"none"``
            (the model's :class:`~pkm_pin.elastic.model_options.ModelOptions`,
            ``model.options``; also the keywords of :func:`modes`, :func:`deflection`,
            :func:`compliance`).
        joints: joint model of the embedded defaults: ``"locked"`` (upper bounds on the
            frequencies) or ``"elastic-from-limits"`` (``docs/modelling.md``).

    Returns:
        The :class:`~pkm_pin.elastic.model.ElasticModel`: ``K`` (N/m, N m/rad) and ``M`` (kg,
        kg m^2) in its ``n_dofs`` independent coordinates.

    Example:
        >>> import pkm_pin as pp
        >>> ur5 = pp.load_robot("ur5", geometry=False)  # no meshes: loads faster
        >>> model = pp.elastic_model(ur5)  # embedded defaults, reference posture
        >>> model.n_dofs  # 6 links x 4 beams: 24 free nodes of 6 DOFs (the joints locked)
        144
        >>> model.K.shape == model.M.shape == (144, 144)
        True
    """
    from pkm_pin.elastic.layout import Layout, build_layout
    from pkm_pin.elastic.model import build_model
    from pkm_pin.elastic.model_options import ModelOptions
    from pkm_pin.robot.loading import load_robot
    from pkm_pin.spec.resolve import robot_and_spec

    if not isinstance(robot, Layout):
        given = robot
        robot, spec = robot_and_spec(
            lambda geometry: load_robot(given, geometry=geometry), spec, joints=joints
        )
        robot = build_layout(robot, spec)
    elif joints != "locked":
        from pkm_pin.errors import OptionError

        raise OptionError(f"joints={joints!r} chooses a spec: give a robot, not a built layout")
    return build_model(robot, q, options=ModelOptions(mass, condensation))


def modes(robot, spec=None, q=None, count: int = 10, **kw) -> Modes:
    """Lowest ``count`` natural modes (frequencies in Hz) of a robot at ``q``.

    Arguments as :func:`elastic_model` (``**kw``: ``mass``, ``condensation``, ``joints``).

    Example:
        >>> import pkm_pin as pp
        >>> ur5 = pp.load_robot("ur5", geometry=False)
        >>> m = pp.modes(ur5, count=3)
        >>> m.frequencies_hz.shape  # Hz, ascending
        (3,)
        >>> m.shapes.shape  # (n_dofs, count), M-orthonormal
        (144, 3)
        >>> m.nodal.shape  # (count, n_nodes, 6): [ux uy uz rx ry rz] of every node
        (3, 31, 6)
        >>> m.frame_shape("tool0").shape  # (count, 6): the tool frame's [u; r] per mode
        (3, 6)
    """
    from pkm_pin.analysis.modal import compute_modes

    return compute_modes(elastic_model(robot, spec, q, **kw), count)


def deflection(robot, frame: str, wrench, spec=None, q=None, **kw) -> Deflection:
    """Static deflection under a wrench ``[Fx Fy Fz Cx Cy Cz]`` (N, N m, world) at ``frame``.

    Arguments as :func:`elastic_model` (``**kw``: ``mass``, ``condensation``, ``joints``);
    no self-weight (:func:`~pkm_pin.analysis.statics.static_deflection` with ``gravity``).

    Example:
        >>> import pkm_pin as pp
        >>> ur5 = pp.load_robot("ur5", geometry=False)
        >>> d = pp.deflection(ur5, "tool0", [0, 0, -100, 0, 0, 0])  # 100 N down at the tool
        >>> u = d.displacement("tool0")  # [ux uy uz rx ry rz] (m, rad), world axes
        >>> u.shape, bool(u[2] < 0)
        ((6,), True)
        >>> d.nodal.shape  # (n_nodes, 6), every node
        (31, 6)
    """
    from pkm_pin.analysis.statics import static_deflection

    return static_deflection(elastic_model(robot, spec, q, **kw), [(frame, wrench)])


def compliance(robot, frame: str, spec=None, q=None, **kw):
    """6x6 Cartesian compliance ``[u; r] = C [F; C]`` at ``frame`` (world axes, SI).

    Units: m/N, m/(N m) = rad/N, rad/(N m). Arguments as :func:`elastic_model`.

    Example:
        >>> import pkm_pin as pp
        >>> ur5 = pp.load_robot("ur5", geometry=False)
        >>> C = pp.compliance(ur5, "tool0")
        >>> C.shape, bool((C == C.T).all()), bool(C[2, 2] > 0)  # symmetric; uz/Fz in m/N
        ((6, 6), True, True)
    """
    from pkm_pin.analysis.statics import cartesian_compliance

    return cartesian_compliance(elastic_model(robot, spec, q, **kw), frame)
