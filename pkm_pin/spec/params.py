"""Design parameters of an elastic specification, named by their TOML key paths.

A parameter path names one number of the spec's TOML form (:mod:`pkm_pin.spec.toml_io`)::

    links.<link>.section.<key>     a section dimension of one link (m): outer_diameter,
                                   thickness, diameter, width, height (the section's own keys)
    links.<link>.material.<key>    E (Pa), G (Pa), nu or rho (kg/m^3) of one link's material
    defaults.section.<key>         the same on [defaults]: every link that inherits it
    defaults.material.<key>
    materials.<name>.<key>         E, G, nu or rho of the named material ([materials.<name>] or a
                                   preset), every link (and [defaults]) that uses it
    joints.<joint>.stiffness       the spring rate of an elastic joint, every dof (N m/rad, N/m)
    joints.<joint>.mass            the joint's own mass (kg), its inertia held
    masses.<i>.mass                the mass (kg) of the i-th ``[[masses]]`` entry (from 0),
                                   its inertia held

A material keeps the semantics of its TOML table: varying ``E`` of a material given by Poisson's
ratio (``nu``: the presets, a table with ``nu``) holds ``nu`` (``G = E / (2 (1 + nu))`` moves
with it), as editing ``E`` in that table does; of a material given by ``G`` it holds ``G``
(:func:`held_by`). Varying ``G`` holds ``E``; varying ``nu`` holds ``E`` (G moves).

Setting a ``links.<link>`` value of a link that only inherits ``[defaults]`` creates its
``[links.<link>]`` override; setting a ``joints.<joint>`` value of a joint without a table
creates ``[joints.<joint>]`` from the JointSpec it resolves to (given by the caller: the
resolution rule needs the robot).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from pkm_pin.errors import SpecError
from pkm_pin.spec.elastic import ElasticSpec, JointSpec
from pkm_pin.spec.materials import Material

#: material keys that are parameters
MATERIAL_PARAMS = ("E", "G", "nu", "rho")
#: joint keys that are parameters
JOINT_PARAMS = ("stiffness", "mass")
#: what each kind of path looks like (for error messages)
FORMS = (
    "links.<link>.section.<key>",
    "links.<link>.material.<E|G|nu|rho>",
    "defaults.section.<key>",
    "defaults.material.<E|G|nu|rho>",
    "materials.<name>.<E|G|nu|rho>",
    "joints.<joint>.stiffness",
    "joints.<joint>.mass",
    "masses.<i>.mass",
)


@dataclass(frozen=True)
class ParamPath:
    """A parsed parameter path.

    Attributes:
        path: the path as given.
        table: ``"links"``, ``"defaults"``, ``"joints"`` or ``"masses"``.
        name: link or joint name, the ``[[masses]]`` index as text, "" for defaults.
        group: ``"section"`` or ``"material"`` (links, defaults), "" otherwise.
        key: the TOML key (``outer_diameter``, ``E``, ``stiffness``, ``mass``, ...).
    """

    path: str
    table: str
    name: str
    group: str
    key: str


def parse_path(path: str) -> ParamPath:
    """Split a parameter path into its table, name and key (no check against a robot).

    Raises:
        SpecError: For a path of none of the forms of the module docstring (they are listed).
    """
    parts = path.split(".") if isinstance(path, str) else []
    bad = SpecError(f"parameter path {path!r} has none of the forms {', '.join(FORMS)}")
    if len(parts) < 3 or any(not p for p in parts):
        raise bad
    table = parts[0]
    if table == "defaults" and len(parts) == 3 and parts[1] in ("section", "material"):
        return ParamPath(path, table, "", parts[1], parts[2])
    if table == "links" and len(parts) >= 4 and parts[-2] in ("section", "material"):
        return ParamPath(path, table, ".".join(parts[1:-2]), parts[-2], parts[-1])
    if table == "joints" and parts[-1] in JOINT_PARAMS:
        return ParamPath(path, table, ".".join(parts[1:-1]), "", parts[-1])
    if table == "materials" and len(parts) == 3:
        return ParamPath(path, table, parts[1], "material", parts[2])
    if table == "masses" and len(parts) == 3 and parts[2] == "mass" and parts[1].isdigit():
        return ParamPath(path, table, parts[1], "", "mass")
    raise bad


def _section_key(section, p: ParamPath) -> None:
    keys = [f.name for f in dataclasses.fields(section)]
    if p.key not in keys:
        raise SpecError(
            f"parameter {p.path!r}: a {section.shape} section has no key {p.key!r}; "
            f"its keys: {', '.join(keys)}"
        )


def _material_key(p: ParamPath) -> None:
    if p.key not in MATERIAL_PARAMS:
        raise SpecError(
            f"parameter {p.path!r}: material key {p.key!r} is not one of "
            f"{', '.join(MATERIAL_PARAMS)}"
        )


def held_by(material: Material) -> str:
    """What a change of ``E`` holds for this material: ``"nu"`` (given by Poisson's ratio) or
    ``"G"`` (given by the shear modulus)."""
    return "nu" if material.nu_held else "G"


def varied_material(m: Material, key: str, value: float, keep_name: bool = False) -> Material:
    """``m`` with one key set, with the semantics of its TOML table (module docstring); the
    name is kept for a named material's own path, dropped otherwise (a link's own value)."""
    name = m.name if keep_name else ""
    sy = m.yield_strength
    if key == "E":
        if m.nu_held:
            return Material.from_nu(value, m.nu, m.rho, name=name, yield_strength=sy)
        return Material(E=value, G=m.G, rho=m.rho, name=name, yield_strength=sy)
    if key == "G":
        return Material(E=m.E, G=value, rho=m.rho, name=name, yield_strength=sy)
    if key == "nu":
        return Material.from_nu(m.E, value, m.rho, name=name, yield_strength=sy)
    return dataclasses.replace(m, rho=value, name=name)


def named_material(spec: ElasticSpec, p: ParamPath) -> Material:
    """The material called ``p.name`` that [defaults] or a link of ``spec`` uses.

    Raises:
        SpecError: No link uses a material of that name (the names in use listed).
    """
    used = [spec.defaults.material] + [
        o["material"] for o in spec.links.values() if "material" in o
    ]
    for m in used:
        if m.name == p.name:
            return m
    names = sorted({m.name for m in used if m.name})
    raise SpecError(
        f"parameter {p.path!r}: no link uses a material named {p.name!r}; materials in use: "
        f"{', '.join(names) or 'none with a name'}"
    )


def _link_spec(spec: ElasticSpec, p: ParamPath):
    return spec.defaults if p.table == "defaults" else spec.link(p.name)


def _joint_of(spec: ElasticSpec, p: ParamPath, joint: JointSpec | None) -> JointSpec:
    js = spec.joints.get(p.name, joint)
    if js is None:
        raise SpecError(f"parameter {p.path!r}: joint {p.name!r} has no JointSpec to start from")
    return js


def _mass_index(spec: ElasticSpec, p: ParamPath) -> int:
    i = int(p.name)
    if i >= len(spec.masses):
        raise SpecError(
            f"parameter {p.path!r}: the spec has {len(spec.masses)} [[masses]] entries "
            f"(indices 0 to {len(spec.masses) - 1})"
        )
    return i


def parameter_value(spec: ElasticSpec, path: str, joint: JointSpec | None = None) -> float:
    """The current value of a parameter (SI units).

    Args:
        spec: the elastic specification.
        path: a parameter path (module docstring).
        joint: the JointSpec a joint without a ``[joints.<name>]`` table resolves to.

    Raises:
        SpecError: For a malformed path, a key the section or material does not have, a
            stiffness of a joint that is not elastic or has different values per dof.
    """
    p = parse_path(path)
    if p.table == "materials":
        _material_key(p)
        return float(getattr(named_material(spec, p), p.key))
    if p.table in ("links", "defaults"):
        ls = _link_spec(spec, p)
        if p.group == "section":
            _section_key(ls.section, p)
            return float(getattr(ls.section, p.key))
        _material_key(p)
        return float(getattr(ls.material, p.key))
    if p.table == "masses":
        return float(spec.masses[_mass_index(spec, p)].mass)
    js = _joint_of(spec, p, joint)
    if p.key == "mass":
        return float(js.mass)
    if js.state != "elastic" or len(set(js.stiffness)) != 1:
        raise SpecError(
            f"parameter {p.path!r}: joint {p.name!r} is {js.state}"
            + ("" if js.state != "elastic" else f" with stiffness {js.stiffness} per dof")
            + "; a stiffness parameter needs an elastic joint with one spring rate"
        )
    return float(js.stiffness[0])


def with_parameter(
    spec: ElasticSpec, path: str, value: float, joint: JointSpec | None = None
) -> ElasticSpec:
    """A new spec with one parameter set to ``value`` (SI units), the rest unchanged.

    Args:
        spec: the elastic specification.
        path: a parameter path (module docstring).
        value: the new value (m, Pa, kg/m^3, N m/rad or N/m, kg).
        joint: the JointSpec a joint without a ``[joints.<name>]`` table resolves to.

    Raises:
        SpecError: As :func:`parameter_value`, or for a value the spec refuses (a tube
            thickness beyond half its diameter, a negative mass, ...).
    """
    parameter_value(spec, path, joint)  # checks the path
    p = parse_path(path)
    value = float(value)
    if p.table == "materials":
        new = varied_material(named_material(spec, p), p.key, value, keep_name=True)
        if spec.defaults.material.name == p.name:
            spec = spec.replace_defaults(material=new)
        for link, over in spec.links.items():
            if getattr(over.get("material"), "name", None) == p.name:
                spec = spec.replace_link(link, material=new)
        return spec
    if p.table in ("links", "defaults"):
        ls = _link_spec(spec, p)
        if p.group == "section":
            new = {"section": dataclasses.replace(ls.section, **{p.key: value})}
        else:
            new = {"material": varied_material(ls.material, p.key, value)}
        if p.table == "defaults":
            return spec.replace_defaults(**new)
        return spec.replace_link(p.name, **new)
    if p.table == "masses":
        i = _mass_index(spec, p)
        masses = list(spec.masses)
        masses[i] = dataclasses.replace(masses[i], mass=value)
        return dataclasses.replace(spec, masses=tuple(masses))
    js = _joint_of(spec, p, joint)
    if p.key == "mass":
        return spec.replace_joint(p.name, dataclasses.replace(js, mass=value))
    return spec.replace_joint(p.name, dataclasses.replace(js, stiffness=(value,)))


def section_derivative(section, key: str) -> tuple[float, float, float, float]:
    """Derivatives ``(dA, dIy, dIz, dJ)`` of a section's properties w.r.t. one of its keys
    (m, m^3, m^3, m^3 per m): each shape's own :meth:`~pkm_pin.spec.sections.Section.derivative`,
    the exact derivatives of its formulas.

    Raises:
        SpecError: For a key the section does not have.
    """
    _section_key(section, ParamPath(f"{section.shape}.{key}", "", "", "section", key))
    return section.derivative(key)
