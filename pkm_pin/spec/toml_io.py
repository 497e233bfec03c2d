"""Read and write an :class:`~pkm_pin.spec.ElasticSpec` as TOML (stdlib ``tomllib``).

The keys are a contract (they may be extended, never renamed)::

    [materials.steel]          # define or override named materials (presets: see MATERIALS)
    E = 2.1e11                 # Pa
    nu = 0.3                   # or G (Pa), exactly one
    rho = 7850.0               # kg/m^3
    [defaults]                 # every link without a [links.X] override
    flexible = true
    material = "steel"         # a name ([materials.X] first, then presets) or {E=, nu=|G=, rho=}
    section = { shape = "tube", outer_diameter = 0.06, thickness = 0.004 }   # m
    elements = 4
    mass = "material"          # or "urdf" (URDF mass), "urdf-exact" (URDF mass and inertia)
    rotary_inertia = false
    beam = "euler"             # or "timoshenko" (shear, Cowper's coefficients, rotary inertia)
    [links.wrist_3_link]       # partial override: only the keys given, same keys as [defaults]
    tip = "tool0"
    [joints]
    default = "locked"         # locked | passive | elastic: every joint without a table, loop
                               # joints included, but a PKM's actuated joints; not given:
                               # passive for loop joints and a PKM's other joints, else locked
    actuated = "locked"        # a PKM's actuated joints without a table (or {state, stiffness})
    stiffness = 1.0e5          # default stiffness, N m/rad or N/m (scalar or list)
    [joints.elbow_joint]
    state = "elastic"          # if omitted: "elastic" when a stiffness is given, else the default
    stiffness = 2.0e5
    mass = 1.2                 # the joint's own mass (motor, gearbox; kg), lumped at its nodes
    inertia = [1e-3, 1e-3, 2e-3]   # kg m^2, principal moments about the joint frame axes
    side = "both"              # both (half on each side) | parent | child | parent fraction
    [[masses]]
    frame = "tool0"
    mass = 0.5                 # kg
    inertia = [1e-3, 1e-3, 1e-3]   # kg m^2, principal moments about the frame axes

The ``[joints]`` stiffness is used by ``default = "elastic"`` and by every elastic joint that
gives no stiffness of its own. Any key outside the contract is a SpecError that names the key,
its table and the valid keys; a TOML syntax error is a SpecError with the file and line.
Each table has its parser in :mod:`pkm_pin.spec.toml_tables`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from os import PathLike

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

from pkm_pin.errors import SpecError
from pkm_pin.files import atomic_write, read_input
from pkm_pin.spec.elastic import LINK_FIELDS, ElasticSpec, JointSpec
from pkm_pin.spec.materials import MATERIALS, Material
from pkm_pin.spec.toml_tables import (
    JOINT_KEYS,
    JOINT_MASS_KEYS,
    JOINTS_TABLE_KEYS,
    MASS_KEYS,
    TOP_KEYS,
    check_keys,
    parse_defaults,
    parse_joints,
    parse_links,
    parse_masses,
    parse_materials,
    where,
)

__all__ = [
    "JOINTS_TABLE_KEYS",
    "JOINT_KEYS",
    "JOINT_MASS_KEYS",
    "MASS_KEYS",
    "TOP_KEYS",
    "dump_spec",
    "load_spec",
    "spec_from_dict",
    "spec_from_toml_string",
    "spec_to_toml_string",
]


def load_spec(path: str | PathLike) -> ElasticSpec:
    """Read an elastic specification from a TOML file.

    Args:
        path: The TOML file.

    Raises:
        SpecError: If the file cannot be read, is not valid TOML (file and line given), has a
            key outside the contract, or a non-physical value.
        UnknownNameError: For an unknown material name or section shape.
    """
    text = read_input(path, SpecError, "elastic spec")
    return spec_from_toml_string(text, source=str(path))


def spec_from_toml_string(text: str, source: str = "<string>") -> ElasticSpec:
    """Parse an elastic specification from TOML text (see the module docstring for the keys).

    Args:
        text: The TOML document.
        source: Name used in error messages and stored in ``ElasticSpec.source``.

    Raises:
        SpecError, UnknownNameError: As :func:`load_spec`.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SpecError(f"{source}: TOML syntax error: {err}") from None
    return spec_from_dict(data, source=source)


def spec_from_dict(data: Mapping[str, object], source: str = "<dict>") -> ElasticSpec:
    """Build an ElasticSpec from an already parsed TOML document (nested dicts and lists),
    one table at a time (:mod:`pkm_pin.spec.toml_tables`).

    Raises:
        SpecError, UnknownNameError: As :func:`load_spec`.
    """
    with where(source, "top level"):
        check_keys(data, TOP_KEYS, "the top level")
    named = parse_materials(data, source)
    defaults = parse_defaults(data, named, source)
    links = parse_links(data, named, defaults, source)
    joint_defaults, joints = parse_joints(data, source)
    masses = parse_masses(data, source)
    with where(source, "[links]"):
        return ElasticSpec(
            defaults=defaults,
            links=links,
            joint_default=joint_defaults.joint_default,
            joints=joints,
            masses=masses,
            source=source,
            actuated_default=joint_defaults.actuated,
        )


def _mass_lines(js: JointSpec) -> list[str]:
    """``key = value`` lines of the joint-mass fields that differ from the defaults."""
    return [
        f"{k} = {_value(getattr(js, k))}"
        for k in JOINT_MASS_KEYS
        if getattr(js, k) != getattr(JointSpec(), k)
    ]


# ----------------------------------------------------------------------------------- writing
def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise SpecError(f"cannot write {v!r} to TOML")


def spec_to_toml_string(spec: ElasticSpec) -> str:
    """Write ``spec`` as TOML that :func:`spec_from_toml_string` reads back to an equal spec.

    Named materials are written as ``[materials.<name>]`` tables with E, G (Pa) and rho
    (kg/m^3), or referenced by name when equal to the preset; anonymous ones inline.

    Raises:
        SpecError: For what TOML cannot express (a ``tip = None`` override of a default tip,
            a joint named "default" or "stiffness").
    """
    named: dict[str, Material] = {}

    def material(m: Material) -> object:
        if m.name and MATERIALS.get(m.name) == m:
            return m.name
        if m.name and named.setdefault(m.name, m) == m:  # its own [materials.<name>] table
            return m.name
        return m.as_dict()

    def fields(d: Mapping[str, object]) -> list[str]:
        out = []
        for k, v in d.items():
            if k == "tip" and v is None:
                if spec.defaults.tip is not None:
                    raise SpecError("TOML cannot express a tip = None override of a default tip")
                continue
            v = material(v) if k == "material" else v.as_dict() if k == "section" else v
            out.append(f"{k} = {_value(v)}")
        return out

    d = spec.defaults
    body = ["[defaults]", *fields({k: getattr(d, k) for k in LINK_FIELDS}), ""]
    for name, ov in spec.links.items():
        body += [f"[links.{_key(name)}]", *fields(ov), ""]
    jd, ja = spec.joint_default, spec.actuated_default
    body += ["[joints]"]
    if jd is not None:
        body.append(f"default = {_value(jd.state)}")
        if jd.stiffness is not None:
            body.append(f"stiffness = {_value(jd.stiffness)}")
    if ja != JointSpec():
        stiff = "" if ja.stiffness is None else f", stiffness = {_value(ja.stiffness)}"
        extra = "".join(f", {line}" for line in _mass_lines(ja))
        body.append(f"actuated = {{ state = {_value(ja.state)}{stiff}{extra} }}")
    body.append("")
    for name, js in spec.joints.items():
        if name in JOINTS_TABLE_KEYS:
            raise SpecError(f"TOML cannot express a joint named {name!r} (a [joints] key)")
        body += [f"[joints.{_key(name)}]", f"state = {_value(js.state)}"]
        if js.stiffness is not None:
            body.append(f"stiffness = {_value(js.stiffness)}")
        body += [*_mass_lines(js), ""]
    for m in spec.masses:
        body += [
            "[[masses]]",
            f"frame = {_value(m.frame)}",
            f"mass = {_value(m.mass)}",
            f"inertia = {_value(m.inertia)}",
            "",
        ]
    head = [f"# elastic specification (written from {' '.join(spec.source.split())})", ""]
    for name, m in named.items():
        head += [
            f"[materials.{_key(name)}]",
            *(f"{k} = {_value(v)}" for k, v in m.as_dict().items()),
            "",
        ]
    return "\n".join(head + body)


def dump_spec(spec: ElasticSpec, path: str | PathLike) -> None:
    """Write ``spec`` as a TOML file (see :func:`spec_to_toml_string`)."""
    text = spec_to_toml_string(spec)
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))
