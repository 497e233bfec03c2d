"""The elastic specification: which links are beams (material, section, elements, mass mode),
how each joint behaves (locked, passive, elastic), point masses; its TOML form; the embedded
defaults; and which spec a robot gets when none is given. (``PRESETS`` is a deprecated alias
of :data:`MATERIALS`.)"""

from pkm_pin.deprecation import module_aliases
from pkm_pin.spec.defaults import default_spec
from pkm_pin.spec.elastic import (
    JOINT_STATES,
    LINK_FIELDS,
    MASS_MODES,
    ElasticSpec,
    JointSpec,
    LinkSpec,
    PointMass,
)
from pkm_pin.spec.materials import MATERIALS, Material, get_material, material_from_dict
from pkm_pin.spec.resolve import resolve_spec, shipped_spec_path
from pkm_pin.spec.sections import (
    SHAPES,
    Circle,
    Rectangle,
    RectTube,
    Section,
    Tube,
    section_from_dict,
)
from pkm_pin.spec.toml_io import dump_spec, load_spec, spec_from_toml_string, spec_to_toml_string

__all__ = [
    "JOINT_STATES",
    "LINK_FIELDS",
    "MASS_MODES",
    "MATERIALS",
    "SHAPES",
    "Circle",
    "ElasticSpec",
    "JointSpec",
    "LinkSpec",
    "Material",
    "PointMass",
    "RectTube",
    "Rectangle",
    "Section",
    "Tube",
    "default_spec",
    "dump_spec",
    "get_material",
    "load_spec",
    "material_from_dict",
    "resolve_spec",
    "section_from_dict",
    "shipped_spec_path",
    "spec_from_toml_string",
    "spec_to_toml_string",
]

#: the deprecated names of the package (``PRESETS``: :data:`MATERIALS`)
__getattr__ = module_aliases(__name__, {"PRESETS": "MATERIALS"})
