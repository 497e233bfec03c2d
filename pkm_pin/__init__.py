"""pkm_pin: elastodynamics of robots (serial arms and parallel kinematic machines) on Pinocchio.

Two levels of API:

* one call: :func:`modes`, :func:`deflection`, :func:`compliance` take a robot name or URDF,
  an optional spec (TOML path or :class:`ElasticSpec`) and ``q``;
* objects: :func:`load_robot` -> :func:`build_layout` (once per robot and spec) ->
  :func:`build_model` (per pose) -> :func:`compute_modes`, :func:`static_deflection`,
  :func:`cartesian_compliance`; for PKMs :func:`solve_ik` / :func:`solve_dk` and
  :func:`frequency_map`; the meshcat viewer is :class:`pkm_pin.viewer.Viewer`.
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
from .statics import Deflection, compliance as cartesian_compliance, static_deflection
from .kinematics import solve_dk, solve_ik
from .sweep import frequency_map
from .workspace import FrequencyMap, MapOptions

__version__ = "0.1.0"
