"""Which spec a robot gets: its shipped TOML, a given TOML path or object, or the defaults."""

from __future__ import annotations

from pathlib import Path

from pkm_pin.robot.loading import Robot
from pkm_pin.spec.defaults import default_spec
from pkm_pin.spec.elastic import ElasticSpec
from pkm_pin.spec.toml_io import load_spec

__all__ = ["resolve_spec", "shipped_spec_path"]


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
