"""Read and write an :class:`~pkm_pin.spec.ElasticSpec` as TOML (stdlib ``tomllib``).

The keys are a contract (they may be extended, never renamed)::

    [materials.steel]          # define or override named materials (presets: see PRESETS)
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
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Mapping
from contextlib import contextmanager
from os import PathLike
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.elastic import LINK_FIELDS, ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import PRESETS, Material, get_material, material_from_dict
from pkm_pin.spec.sections import section_from_dict

TOP_KEYS = ("materials", "defaults", "links", "joints", "masses")
JOINTS_TABLE_KEYS = ("default", "stiffness", "actuated")  # besides the [joints.<name>] tables
JOINT_KEYS = ("state", "stiffness", "mass", "inertia", "side")
JOINT_MASS_KEYS = ("mass", "inertia", "side")  # the joint's own mass (seed §5.3)
MASS_KEYS = ("frame", "mass", "inertia")


def load_spec(path: str | PathLike) -> ElasticSpec:
    """Read an elastic specification from a TOML file.

    Args:
        path: The TOML file.

    Raises:
        SpecError: If the file cannot be read, is not valid TOML (file and line given), has a
            key outside the contract, or a non-physical value.
        UnknownNameError: For an unknown material name or section shape.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise SpecError(f"cannot read elastic spec {str(path)!r}: {err}") from None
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


@contextmanager
def _where(source: str, table: str):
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


def _check_keys(d: Mapping, valid: tuple[str, ...], table: str) -> None:
    bad = [k for k in d if k not in valid]
    if bad:
        raise SpecError(
            f"unknown key(s) {', '.join(map(repr, bad))}; valid keys in {table}: {', '.join(valid)}"
        )


def _link_fields(d: Mapping, named: Mapping[str, Material]) -> dict[str, object]:
    """Convert the TOML values of a [defaults] / [links.X] table to LinkSpec field values."""
    out = dict(d)
    if "material" in out:
        m = out["material"]
        if isinstance(m, str):
            if m in named:
                out["material"] = named[m]
            else:
                try:
                    out["material"] = get_material(m)
                except UnknownNameError:
                    raise UnknownNameError("material", m, [*named, *PRESETS]) from None
        elif isinstance(m, Mapping):
            out["material"] = material_from_dict(m)
        else:
            raise SpecError(
                f"material must be a name or a table {{E=, nu= or G=, rho=}}, got {m!r}"
            )
    if "section" in out:
        out["section"] = section_from_dict(out["section"])
    return out


def spec_from_dict(data: Mapping[str, object], source: str = "<dict>") -> ElasticSpec:
    """Build an ElasticSpec from an already parsed TOML document (nested dicts and lists).

    Raises:
        SpecError, UnknownNameError: As :func:`load_spec`.
    """
    with _where(source, "top level"):
        _check_keys(data, TOP_KEYS, "the top level")
    named: dict[str, Material] = {}
    with _where(source, "[materials]"):
        materials = _table(data.get("materials", {}), "[materials]")
    for name, d in materials.items():
        with _where(source, f"[materials.{name}]"):
            named[name] = material_from_dict(_table(d, f"[materials.{name}]"), name=name)
    with _where(source, "[defaults]"):
        d = _table(data.get("defaults", {}), "[defaults]")
        _check_keys(d, LINK_FIELDS, "[defaults]")
        defaults = LinkSpec(**_link_fields(d, named))
    links = {}
    for name, d in _table(data.get("links", {}), "[links]").items():
        table = f"[links.{name}]"
        with _where(source, table):
            _check_keys(_table(d, table), LINK_FIELDS, table)
            links[name] = _link_fields(d, named)
            dataclasses.replace(defaults, **links[name])  # validate here, for the message
    jt = data.get("joints", {})
    with _where(source, "[joints]"):
        jt = _table(jt, "[joints]")
        default_state = jt.get("default", "locked")
        default_k = jt.get("stiffness")
        try:
            joint_default = (
                JointSpec(default_state, default_k if default_state == "elastic" else None)
                if "default" in jt
                else None
            )
        except SpecError as err:
            raise SpecError(
                f"default = {default_state!r}: {err} (give stiffness = ... in [joints])"
            ) from None
        actuated_default = _actuated(jt.get("actuated", "locked"))
        for name, d in jt.items():
            if name not in JOINTS_TABLE_KEYS and not isinstance(d, Mapping):
                raise SpecError(
                    f"unknown key {name!r} in [joints]; valid keys: "
                    f"{', '.join(JOINTS_TABLE_KEYS)} and [joints.<joint name>] tables"
                )
    joints = {}
    for name, d in jt.items():
        if name in JOINTS_TABLE_KEYS:
            continue
        table = f"[joints.{name}]"
        with _where(source, table):
            _check_keys(d, JOINT_KEYS, table)
            state = d.get("state", "elastic" if "stiffness" in d else default_state)
            k = d.get("stiffness", default_k if state == "elastic" else None)
            joints[name] = JointSpec(state, k, **_mass_fields(d))
    masses = []
    raw = data.get("masses", [])
    with _where(source, "[[masses]]"):
        if not isinstance(raw, list):
            raise SpecError(f"masses must be an array of tables [[masses]], got {raw!r}")
    for i, d in enumerate(raw, 1):
        table = f"[[masses]] number {i}"
        with _where(source, table):
            _check_keys(_table(d, table), MASS_KEYS, table)
            missing = [k for k in ("frame", "mass") if k not in d]
            if missing:
                raise SpecError(f"missing key(s) {', '.join(missing)}")
            masses.append(PointMass(**d))
    with _where(source, "[links]"):
        return ElasticSpec(
            defaults=defaults,
            links=links,
            joint_default=joint_default,
            joints=joints,
            masses=tuple(masses),
            source=source,
            actuated_default=actuated_default,
        )


def _actuated(value) -> JointSpec:
    """``[joints] actuated``: a state, or an inline table ``{state = ..., stiffness = ...}``."""
    if isinstance(value, str):
        return JointSpec(value)
    if isinstance(value, Mapping):
        _check_keys(value, JOINT_KEYS, "[joints] actuated")
        return JointSpec(
            value.get("state", "elastic" if "stiffness" in value else "locked"),
            value.get("stiffness"),
            **_mass_fields(value),
        )
    raise SpecError(f"actuated must be a state or {{state = ..., stiffness = ...}}, got {value!r}")


def _mass_fields(d: Mapping) -> dict:
    """The joint-mass keys (mass, inertia, side) given in a joint table."""
    return {k: d[k] for k in JOINT_MASS_KEYS if k in d}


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
        if m.name and PRESETS.get(m.name) == m:
            return m.name
        if m.name and m.name not in PRESETS and named.setdefault(m.name, m) == m:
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
    Path(path).write_text(spec_to_toml_string(spec), encoding="utf-8")
