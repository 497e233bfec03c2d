"""pkm_pin: elastodynamics of robots (serial arms and parallel kinematic machines) on Pinocchio.

Two levels of API:

* one call: :func:`modes`, :func:`deflection`, :func:`compliance` take a robot name or URDF,
  an optional spec (TOML path or :class:`ElasticSpec`) and ``q``;
* objects: :func:`load_robot` -> :func:`build_layout` (once per robot and spec) ->
  :func:`build_model` (per pose) -> :func:`compute_modes`, :func:`static_deflection`.
"""

from .api import compliance, deflection, elastic_model, modes
from .defaults import default_spec
from .errors import GeometryError, KinematicsError, MechanismError, PkmPinError, SpecError, UnknownNameError
from .layout import Layout, build_layout
from .materials import PRESETS as MATERIALS, Material
from .model import ElasticModel, build_model
from .modes import Modes, compute_modes
from .robot import Robot, available_robots, load_robot
from .sections import Circle, Rectangle, RectTube, Tube
from .spec import ElasticSpec, JointSpec, LinkSpec, PointMass
from .spec_toml import load_spec
from .statics import Deflection, static_deflection

__version__ = "0.1.0"
