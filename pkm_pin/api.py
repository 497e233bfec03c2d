"""One-call functions for the common case: robot (+ spec) (+ q) -> modes, deflection, compliance.

For control over each step use the objects: :func:`~pkm_pin.robot.load_robot`,
:func:`~pkm_pin.layout.build_layout` (once), :func:`~pkm_pin.model.build_model` (per pose),
:func:`~pkm_pin.modes.compute_modes`, :func:`~pkm_pin.statics.static_deflection`.
"""

from __future__ import annotations

from pathlib import Path

from .defaults import default_spec
from .layout import Layout, build_layout
from .model import ElasticModel, build_model
from .modes import Modes, compute_modes
from .robot import Robot, load_robot
from .spec import ElasticSpec
from .spec_toml import load_spec
from .statics import Deflection, compliance as _compliance, static_deflection


def shipped_spec_path(robot: Robot) -> Path | None:
    """The TOML beside a robot's URDF with the same stem (elastic data of shipped robots)."""
    p = Path(robot.urdf_path).with_suffix(".toml")
    return p if p.is_file() else None


def resolve_spec(robot: Robot, spec=None) -> ElasticSpec:
    """A spec object from None (the robot's own TOML beside its URDF if it has one, else the
    embedded defaults), a TOML path, or an ElasticSpec."""
    if spec is None:
        own = shipped_spec_path(robot)
        return load_spec(own) if own else default_spec(robot)
    if isinstance(spec, ElasticSpec):
        return spec
    return load_spec(Path(spec))


def elastic_model(robot, spec=None, q=None, *, mass="consistent", condensation="cammarata") -> ElasticModel:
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
    return _compliance(elastic_model(robot, spec, q, **kw), frame)
