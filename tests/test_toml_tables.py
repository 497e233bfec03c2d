"""The per-table parsers of the spec's TOML form (pkm_pin.spec.toml_tables): each refuses a
bad table with a message that names the file, the table and the key; composed, they give what
spec_from_dict gives."""

from __future__ import annotations

import sys

import pytest

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec import toml_io, toml_tables
from pkm_pin.spec.elastic import JointSpec, LinkSpec, PointMass
from pkm_pin.spec.toml_io import spec_from_dict
from pkm_pin.spec.toml_tables import (
    parse_defaults,
    parse_joint,
    parse_joints,
    parse_joints_table,
    parse_links,
    parse_masses,
    parse_materials,
)

SRC = "arm.toml"
STEEL = {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}


@pytest.mark.parametrize(
    "parse, data, message",
    [
        (parse_materials, {"materials": 3}, "arm.toml: [materials]: [materials] must be a table"),
        (parse_materials, {"materials": {"m": 3}}, "arm.toml: [materials.m]: [materials.m] must"),
        (parse_materials, {"materials": {"m": {"E": 1.0}}}, "arm.toml: [materials.m]: material"),
        (
            lambda d, s: parse_defaults(d, {}, s),
            {"defaults": {"foo": 1}},
            "arm.toml: [defaults]: unknown key(s) 'foo'; valid keys in [defaults]: flexible,",
        ),
        (
            lambda d, s: parse_defaults(d, {}, s),
            {"defaults": {"material": 3}},
            "arm.toml: [defaults]: material must be a name or a table",
        ),
        (
            lambda d, s: parse_links(d, {}, LinkSpec(), s),
            {"links": {"a": {"elements": 0}}},
            "arm.toml: [links.a]: link elements must be an integer >= 1",
        ),
        (
            lambda d, s: parse_links(d, {}, LinkSpec(), s),
            {"links": {"a": {"bar": 0}}},
            "arm.toml: [links.a]: unknown key(s) 'bar'; valid keys in [links.a]",
        ),
        (parse_joints, {"joints": 3}, "arm.toml: [joints]: [joints] must be a table"),
        (parse_joints, {"joints": {"x": 3}}, "arm.toml: [joints]: unknown key 'x' in [joints]"),
        (
            parse_joints,
            {"joints": {"default": "elastic"}},
            "arm.toml: [joints]: default = 'elastic': an elastic joint needs a stiffness",
        ),
        (
            parse_joints,
            {"joints": {"actuated": {"foo": 1}}},
            "arm.toml: [joints]: unknown key(s) 'foo'; valid keys in [joints] actuated",
        ),
        (
            parse_joints,
            {"joints": {"j": {"foo": 1}}},
            "arm.toml: [joints.j]: unknown key(s) 'foo'; valid keys in [joints.j]: state,",
        ),
        (
            parse_joints,
            {"joints": {"j": {"state": "elastic"}}},
            "arm.toml: [joints.j]: an elastic joint needs a stiffness",
        ),
        (parse_masses, {"masses": 3}, "arm.toml: [[masses]]: masses must be an array of tables"),
        (parse_masses, {"masses": [3]}, "arm.toml: [[masses]] number 1: [[masses]] number 1 must"),
        (
            parse_masses,
            {"masses": [{"frame": "a", "mass": 1.0}, {"frame": "b"}]},
            "arm.toml: [[masses]] number 2: missing key(s) mass",
        ),
    ],
)
def test_each_parser_refuses_a_bad_table_naming_it(parse, data, message):
    with pytest.raises(SpecError) as err:
        parse(data, SRC)
    assert str(err.value).startswith(message), str(err.value)
    with pytest.raises(SpecError) as whole:  # the same message from the whole document
        spec_from_dict(data, source=SRC)
    assert str(whole.value) == str(err.value)


@pytest.mark.skipif(sys.version_info < (3, 11), reason="exception notes need Python 3.11")
def test_unknown_names_get_a_note_with_the_table():
    named = parse_materials({"materials": {"mine": STEEL}}, SRC)
    with pytest.raises(UnknownNameError, match="unknown material 'nope'.*mine") as err:
        parse_links({"links": {"a": {"material": "nope"}}}, named, LinkSpec(), SRC)
    assert err.value.__notes__ == ["in [links.a] of arm.toml"]


def test_joint_tables_take_the_joints_defaults():
    defaults = parse_joints_table({"default": "passive", "stiffness": 3e4})
    assert defaults.state == "passive" and defaults.stiffness == 3e4
    assert defaults.joint_default == JointSpec("passive")
    assert defaults.actuated == JointSpec("locked")
    assert parse_joint({}, defaults, "[joints.j]") == JointSpec("passive")
    assert parse_joint({"state": "elastic"}, defaults, "[joints.j]") == JointSpec("elastic", 3e4)
    assert parse_joint({"stiffness": 5.0}, defaults, "[joints.j]") == JointSpec("elastic", 5.0)
    actuated = parse_joints_table({"actuated": {"stiffness": 2.0, "mass": 1.0}}).actuated
    assert actuated == JointSpec("elastic", 2.0, mass=1.0)
    assert parse_joints_table({}).joint_default is None


def test_the_parsers_composed_are_spec_from_dict():
    data = {
        "materials": {"mine": STEEL},
        "defaults": {"material": "mine", "elements": 2},
        "links": {"a": {"tip": "t0"}, "b": {"flexible": False}},
        "joints": {"default": "elastic", "stiffness": 1e5, "j": {"state": "locked"}},
        "masses": [{"frame": "t0", "mass": 0.5}],
    }
    spec = spec_from_dict(data, source=SRC)
    named = parse_materials(data, SRC)
    defaults = parse_defaults(data, named, SRC)
    joint_defaults, joints = parse_joints(data, SRC)
    assert named["mine"] == spec.defaults.material and defaults == spec.defaults
    assert parse_links(data, named, defaults, SRC) == spec.links
    assert joint_defaults.joint_default == spec.joint_default == JointSpec("elastic", 1e5)
    assert joint_defaults.actuated == spec.actuated_default
    assert joints == spec.joints == {"j": JointSpec("locked")}
    assert parse_masses(data, SRC) == spec.masses == (PointMass("t0", 0.5),)


def test_toml_io_keeps_the_key_constants():
    for name in ("TOP_KEYS", "JOINTS_TABLE_KEYS", "JOINT_KEYS", "JOINT_MASS_KEYS", "MASS_KEYS"):
        assert getattr(toml_io, name) is getattr(toml_tables, name)
        assert name in toml_io.__all__
