"""One parser per table of the elastic spec's TOML form (:mod:`pkm_pin.spec.toml_io`).

Each ``parse_*`` function reads its table(s) out of the parsed document and refuses a bad one
with a :class:`~pkm_pin.errors.SpecError` prefixed ``"<source>: <table>: "`` that names the
key (an :class:`~pkm_pin.errors.UnknownNameError` gets a note ``"in <table> of <source>"``).
:func:`~pkm_pin.spec.toml_io.spec_from_dict` composes them in the order of the contract:
``[materials]``, ``[defaults]``, ``[links.X]``, ``[joints]`` and ``[joints.X]``,
``[[masses]]``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.elastic import LINK_FIELDS, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import MATERIALS, Material, get_material, material_from_dict
from pkm_pin.spec.sections import section_from_dict

__all__ = [
    "JOINTS_TABLE_KEYS",
    "JOINT_KEYS",
    "JOINT_MASS_KEYS",
    "MASS_KEYS",
    "TOP_KEYS",
    "JointDefaults",
    "check_keys",
    "parse_defaults",
    "parse_joint",
    "parse_joints",
    "parse_joints_table",
    "parse_links",
    "parse_masses",
    "parse_materials",
    "where",
]

TOP_KEYS = ("materials", "defaults", "links", "joints", "masses")
JOINTS_TABLE_KEYS = ("default", "stiffness", "actuated")  # besides the [joints.<name>] tables
JOINT_KEYS = ("state", "stiffness", "mass", "inertia", "side")
JOINT_MASS_KEYS = ("mass", "inertia", "side")  # the joint's own mass (seed §5.3)
MASS_KEYS = ("frame", "mass", "inertia")


@contextmanager
def where(source: str, table: str) -> Iterator[None]:
    """Prefix SpecErrors with the file and table; add a note to UnknownNameErrors."""
    try:
        yield
    except UnknownNameError as err:
        if hasattr(err, "add_note"):  # Python >= 3.11
            err.add_note(f"in {table} of {source}")
        raise
    except SpecError as err:
        raise SpecError(f"{source}: {table}: {err}") from None


def _table(value: object, table: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise SpecError(f"{table} must be a table, got {value!r}")
    return value


def check_keys(d: Mapping, valid: tuple[str, ...], table: str) -> None:
    """Refuse the keys of ``d`` outside ``valid``, naming them, the table and the valid keys."""
    bad = [k for k in d if k not in valid]
    if bad:
        raise SpecError(
            f"unknown key(s) {', '.join(map(repr, bad))}; valid keys in {table}: {', '.join(valid)}"
        )


# ----------------------------------------------------------------------- materials and links
def parse_materials(data: Mapping, source: str) -> dict[str, Material]:
    """The ``[materials.X]`` tables: named materials (E, nu or G in Pa, rho in kg/m^3)."""
    named: dict[str, Material] = {}
    with where(source, "[materials]"):
        materials = _table(data.get("materials", {}), "[materials]")
    for name, d in materials.items():
        with where(source, f"[materials.{name}]"):
            named[name] = material_from_dict(_table(d, f"[materials.{name}]"), name=name)
    return named


def _material(m: object, named: Mapping[str, Material]) -> Material:
    """A link's ``material``: a name ([materials.X] first, then presets) or an inline table."""
    if isinstance(m, str):
        if m in named:
            return named[m]
        try:
            return get_material(m)
        except UnknownNameError:
            raise UnknownNameError("material", m, [*named, *MATERIALS]) from None
    if isinstance(m, Mapping):
        return material_from_dict(m)
    raise SpecError(f"material must be a name or a table {{E=, nu= or G=, rho=}}, got {m!r}")


def _link_fields(d: object, named: Mapping[str, Material], table: str) -> dict[str, object]:
    """The LinkSpec field values of a [defaults] / [links.X] table (its keys checked)."""
    check_keys(_table(d, table), LINK_FIELDS, table)
    out = dict(d)
    if "material" in out:
        out["material"] = _material(out["material"], named)
    if "section" in out:
        out["section"] = section_from_dict(out["section"])
    return out


def parse_defaults(data: Mapping, named: Mapping[str, Material], source: str) -> LinkSpec:
    """The ``[defaults]`` table: the LinkSpec of every link without a ``[links.X]`` table."""
    with where(source, "[defaults]"):
        return LinkSpec(**_link_fields(data.get("defaults", {}), named, "[defaults]"))


def parse_links(
    data: Mapping, named: Mapping[str, Material], defaults: LinkSpec, source: str
) -> dict[str, dict[str, object]]:
    """The ``[links.X]`` tables: per link, the LinkSpec fields it overrides (each override
    validated on ``defaults`` here, for the message)."""
    links = {}
    for name, d in _table(data.get("links", {}), "[links]").items():
        table = f"[links.{name}]"
        with where(source, table):
            links[name] = _link_fields(d, named, table)
            dataclasses.replace(defaults, **links[name])
    return links


# ------------------------------------------------------------------------------------ joints
@dataclass(frozen=True)
class JointDefaults:
    """What the ``[joints]`` keys set.

    Attributes:
        state: The state of a ``[joints.X]`` table without ``state`` or ``stiffness``.
        stiffness: The stiffness of an elastic joint without its own (N m/rad or N/m, scalar
            or list), None if not given.
        joint_default: The ``ElasticSpec.joint_default`` (None: ``default`` not given).
        actuated: The ``ElasticSpec.actuated_default``.
    """

    state: str
    stiffness: object
    joint_default: JointSpec | None
    actuated: JointSpec


def _mass_fields(d: Mapping) -> dict:
    """The joint-mass keys (mass, inertia, side) given in a joint table."""
    return {k: d[k] for k in JOINT_MASS_KEYS if k in d}


def _actuated(value) -> JointSpec:
    """``[joints] actuated``: a state, or an inline table ``{state = ..., stiffness = ...}``."""
    if isinstance(value, str):
        return JointSpec(value)
    if isinstance(value, Mapping):
        check_keys(value, JOINT_KEYS, "[joints] actuated")
        return JointSpec(
            value.get("state", "elastic" if "stiffness" in value else "locked"),
            value.get("stiffness"),
            **_mass_fields(value),
        )
    raise SpecError(f"actuated must be a state or {{state = ..., stiffness = ...}}, got {value!r}")


def parse_joints_table(jt: object) -> JointDefaults:
    """The keys of the ``[joints]`` table itself (``default``, ``stiffness``, ``actuated``);
    any other key must be a ``[joints.X]`` table."""
    jt = _table(jt, "[joints]")
    state, stiffness = jt.get("default", "locked"), jt.get("stiffness")
    try:
        joint_default = (
            JointSpec(state, stiffness if state == "elastic" else None) if "default" in jt else None
        )
    except SpecError as err:
        raise SpecError(f"default = {state!r}: {err} (give stiffness = ... in [joints])") from None
    actuated = _actuated(jt.get("actuated", "locked"))
    for name, d in jt.items():
        if name not in JOINTS_TABLE_KEYS and not isinstance(d, Mapping):
            raise SpecError(
                f"unknown key {name!r} in [joints]; valid keys: "
                f"{', '.join(JOINTS_TABLE_KEYS)} and [joints.<joint name>] tables"
            )
    return JointDefaults(state, stiffness, joint_default, actuated)


def parse_joint(d: Mapping, defaults: JointDefaults, table: str) -> JointSpec:
    """One ``[joints.X]`` table: ``state`` "elastic" when a stiffness is given, else the
    ``[joints]`` default; an elastic joint without a stiffness takes the ``[joints]`` one."""
    check_keys(d, JOINT_KEYS, table)
    state = d.get("state", "elastic" if "stiffness" in d else defaults.state)
    k = d.get("stiffness", defaults.stiffness if state == "elastic" else None)
    return JointSpec(state, k, **_mass_fields(d))


def parse_joints(data: Mapping, source: str) -> tuple[JointDefaults, dict[str, JointSpec]]:
    """The ``[joints]`` table and its ``[joints.X]`` tables."""
    jt = data.get("joints", {})
    with where(source, "[joints]"):
        defaults = parse_joints_table(jt)
    joints = {}
    for name, d in jt.items():
        if name not in JOINTS_TABLE_KEYS:
            table = f"[joints.{name}]"
            with where(source, table):
                joints[name] = parse_joint(d, defaults, table)
    return defaults, joints


# ------------------------------------------------------------------------------------ masses
def parse_masses(data: Mapping, source: str) -> tuple[PointMass, ...]:
    """The ``[[masses]]`` array of tables: point masses (kg; inertia kg m^2) at frames."""
    raw = data.get("masses", [])
    with where(source, "[[masses]]"):
        if not isinstance(raw, list):
            raise SpecError(f"masses must be an array of tables [[masses]], got {raw!r}")
    masses = []
    for i, d in enumerate(raw, 1):
        table = f"[[masses]] number {i}"
        with where(source, table):
            check_keys(_table(d, table), MASS_KEYS, table)
            missing = [k for k in ("frame", "mass") if k not in d]
            if missing:
                raise SpecError(f"missing key(s) {', '.join(missing)}")
            masses.append(PointMass(**d))
    return tuple(masses)
