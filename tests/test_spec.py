"""Tests of pkm_pin.spec.elastic (Python objects) and pkm_pin.spec.toml_io (TOML form)."""

import re

import pytest

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import MATERIALS, Material
from pkm_pin.spec.sections import Circle, Rectangle, Tube
from pkm_pin.spec.toml_io import dump_spec, load_spec, spec_from_toml_string, spec_to_toml_string

EXAMPLE = """
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[defaults]
flexible = true
material = "steel"
section = { shape = "tube", outer_diameter = 0.06, thickness = 0.004 }
elements = 4
mass = "material"
rotary_inertia = false
[links.wrist_3_link]
tip = "tool0"
[links.base_link]
flexible = false
[joints]
default = "locked"
[joints.elbow_joint]
state = "elastic"
stiffness = 2.0e5
[[masses]]
frame = "tool0"
mass = 0.5
inertia = [1e-3, 1e-3, 1e-3]
"""


# ------------------------------------------------------------------------------ LinkSpec etc.
def test_link_defaults():
    ls = LinkSpec()
    assert ls.flexible and ls.elements == 4 and ls.mass == "material" and ls.tip is None
    assert ls.material == MATERIALS["aluminium"] and ls.section == Tube(0.05, 0.004)
    assert not ls.rotary_inertia


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(elements=0), "elements"),
        (dict(elements=2.0), "elements"),
        (dict(elements=True), "elements"),
        (dict(mass="cad"), "mass"),
        (dict(flexible="yes"), "flexible"),
        (dict(rotary_inertia=1), "rotary_inertia"),
        (dict(material="steel"), "material"),
        (dict(section={"shape": "circle"}), "section"),
        (dict(tip=""), "tip"),
    ],
)
def test_link_bad_values(kwargs, word):
    with pytest.raises(SpecError, match=word):
        LinkSpec(**kwargs)


def test_joint_spec():
    assert JointSpec().state == "locked" and JointSpec().stiffness is None
    assert JointSpec("passive").stiffness is None
    assert JointSpec("elastic", 2e5).stiffness == (2e5,)
    assert JointSpec("elastic", [1e5, 2e5, 3]).stiffness == (1e5, 2e5, 3.0)


@pytest.mark.parametrize(
    "args, word",
    [
        (("welded",), "locked, passive, elastic"),
        (("elastic",), "needs a stiffness"),
        (("elastic", 0.0), "> 0"),
        (("elastic", -1e5), "> 0"),
        (("elastic", []), "at least one"),
        (("elastic", "stiff"), "numbers"),
        (("locked", 1e5), "no stiffness"),
        (("passive", [1e5]), "no stiffness"),
    ],
)
def test_joint_bad(args, word):
    with pytest.raises(SpecError, match=word):
        JointSpec(*args)


def test_point_mass():
    pm = PointMass("tool0", 0.5, [1e-3, 2e-3, 1.5e-3])
    assert pm.inertia == (1e-3, 2e-3, 1.5e-3) and pm.mass == 0.5
    for kwargs in (
        dict(mass=0.0),
        dict(mass=-1.0),
        dict(inertia=(1.0, 1.0)),
        dict(inertia=(1.0, -1.0, 1.0)),
        dict(frame=""),
    ):
        with pytest.raises(SpecError):
            PointMass(**({"frame": "tool0", "mass": 1.0} | kwargs))


# ------------------------------------------------------------------------------ ElasticSpec
def test_partial_overrides_inherit_defaults():
    d = LinkSpec(material=MATERIALS["steel"], section=Circle(0.03), elements=6)
    spec = ElasticSpec(defaults=d, links={"l3": {"tip": "tool0"}, "base": {"flexible": False}})
    l3 = spec.link("l3")
    assert l3.tip == "tool0" and l3.elements == 6 and l3.section == Circle(0.03)
    assert l3.material == MATERIALS["steel"]
    assert spec.link("base").flexible is False and spec.link("base").elements == 6
    assert spec.link("other") == d
    assert dict(spec.overrides("l3")) == {"tip": "tool0"} and dict(spec.overrides("x")) == {}
    # a change of defaults propagates to every link that does not override the field
    spec2 = spec.replace_defaults(elements=2)
    assert spec2.link("l3").elements == 2 and spec2.link("l3").tip == "tool0"


def test_overrides_read_only_and_hashable():
    spec = ElasticSpec(links={"a": {"elements": 2}}, joints={"j": "passive"})
    with pytest.raises(TypeError):
        spec.links["b"] = {}  # type: ignore[index]
    with pytest.raises(TypeError):
        spec.links["a"]["elements"] = 3  # type: ignore[index]
    same = ElasticSpec(links={"a": {"elements": 2}}, joints={"j": JointSpec("passive")}, source="x")
    assert spec == same and hash(spec) == hash(same)  # source is not compared
    assert spec.joint("j") == JointSpec("passive") and spec.joint("k") == JointSpec()


def test_default_factories_not_shared():
    a, b = ElasticSpec(), ElasticSpec()
    assert a == b and a.links == {} and a.masses == ()
    assert a.replace_link("x", elements=2).links is not b.links and b.links == {}


def test_bad_override_field_and_value():
    with pytest.raises(SpecError, match="elemnts.*valid fields"):
        ElasticSpec(links={"l1": {"elemnts": 3}})
    with pytest.raises(SpecError, match="'l1'.*elements"):
        ElasticSpec(links={"l1": {"elements": 0}})
    with pytest.raises(SpecError, match="'j1'.*state"):
        ElasticSpec(joints={"j1": "rigid"})


def test_replace_helpers():
    spec = ElasticSpec().replace_link("l1", elements=8).replace_link("l1", tip="tcp")
    assert dict(spec.overrides("l1")) == {"elements": 8, "tip": "tcp"}
    assert spec.reset_link("l1").links == {}
    spec = spec.replace_joint("j1", state="elastic", stiffness=1e4)
    assert spec.joint("j1").stiffness == (1e4,)
    assert spec.replace_joint("j1", state="passive").joint("j1") == JointSpec("passive")
    assert spec.replace_joint("j2", "passive").joint("j2").state == "passive"
    pm = PointMass("tcp", 1.0)
    assert spec.add_masses(pm).masses == (pm,)


def test_check_names_lists_valid_names():
    spec = ElasticSpec(
        links={"l1": {"tip": "tool0"}},
        joints={"j1": JointSpec("passive")},
        masses=(PointMass("flange", 1.0),),
    )
    spec.check_names(links=["l1", "l2"], joints=["j1"], frames=["tool0", "flange"])
    with pytest.raises(UnknownNameError, match="valid link names: base, l2") as info:
        spec.check_names(links=["base", "l2"], joints=["j1"], frames=["tool0", "flange"])
    assert info.value.name == "l1"
    with pytest.raises(UnknownNameError, match="unknown joint 'j1'.*j2, j3"):
        spec.check_names(links=["l1"], joints=["j3", "j2"], frames=["tool0", "flange"])
    with pytest.raises(UnknownNameError, match="unknown frame 'flange'"):
        spec.check_names(links=["l1"], joints=["j1"], frames=["tool0"])
    with pytest.raises(UnknownNameError, match="unknown frame 'tool0'.*flange"):
        spec.check_names(links=["l1"], joints=["j1"], frames=["flange"])


# ------------------------------------------------------------------------------ TOML
def test_toml_example(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(EXAMPLE)
    spec = load_spec(path)
    assert spec.source == str(path)
    steel = Material.from_nu(2.1e11, 0.3, 7850.0, name="steel")
    expected = ElasticSpec(
        defaults=LinkSpec(flexible=True, material=steel, section=Tube(0.06, 0.004), elements=4),
        links={"wrist_3_link": {"tip": "tool0"}, "base_link": {"flexible": False}},
        joint_default=JointSpec("locked"),
        joints={"elbow_joint": JointSpec("elastic", (2.0e5,))},
        masses=(PointMass("tool0", 0.5, (1e-3, 1e-3, 1e-3)),),
    )
    assert spec == expected
    w3 = spec.link("wrist_3_link")
    assert w3.tip == "tool0" and w3.section == Tube(0.06, 0.004) and w3.material.name == "steel"
    assert dict(spec.overrides("wrist_3_link")) == {"tip": "tool0"}
    assert spec.joint("shoulder_pan_joint").state == "locked"
    # write and read back
    out = tmp_path / "again.toml"
    dump_spec(spec, out)
    assert load_spec(out) == spec


def test_toml_round_trip_rich():
    mine = Material(E=5e10, G=2e10, rho=2000.0, name="mine")
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=mine,
            section=Rectangle(0.02, 0.04),
            elements=3,
            mass="urdf",
            rotary_inertia=True,
        ),
        links={
            "a": {"material": Material(1e11, 4e10, 1.0)},
            "b": {"material": MATERIALS["cfrp"]},
            "odd name": {},
        },
        joint_default=JointSpec("elastic", (1e5,)),
        joints={"j1": JointSpec("passive"), "j2": JointSpec("elastic", (1.0, 2.0, 3.0))},
    )
    text = spec_to_toml_string(spec)
    assert spec_from_toml_string(text) == spec


def test_toml_elastic_default_stiffness():
    spec = spec_from_toml_string(
        '[joints]\ndefault = "elastic"\nstiffness = 1e5\n'
        '[joints.j1]\nstiffness = [1, 2]\n[joints.j2]\nstate = "elastic"\n'
        '[joints.j3]\nstate = "locked"\n'
    )
    assert spec.joint_default == JointSpec("elastic", (1e5,))
    assert spec.joint("j1") == JointSpec("elastic", (1.0, 2.0))  # a stiffness implies elastic
    assert spec.joint("j2").stiffness == (1e5,)  # inherits the default stiffness
    assert spec.joint("j3") == JointSpec("locked")
    with pytest.raises(SpecError, match=r"\[joints\].*stiffness"):
        spec_from_toml_string('[joints]\ndefault = "elastic"\n')
    with pytest.raises(SpecError, match=r"\[joints.j\].*needs a stiffness"):
        spec_from_toml_string('[joints.j]\nstate = "elastic"\n')


def test_toml_inline_material_and_link_sections():
    spec = spec_from_toml_string(
        "[defaults]\nmaterial = { E = 2e11, G = 8e10, rho = 7800 }\n"
        '[links.l1]\nmaterial = "titanium"\nsection = { shape = "circle", diameter = 0.02 }\n'
    )
    assert spec.defaults.material == Material(2e11, 8e10, 7800.0)
    assert spec.link("l1").material == MATERIALS["titanium"]
    assert spec.link("l1").section == Circle(0.02) and spec.link("l1").elements == 4


def test_toml_material_table_overrides_preset():
    spec = spec_from_toml_string(
        '[materials.steel]\nE = 2e11\nG = 7.7e10\nrho = 7900\n[defaults]\nmaterial = "steel"\n'
    )
    assert spec.defaults.material.E == 2e11 and spec.defaults.material.name == "steel"


@pytest.mark.parametrize(
    "text, exc, words",
    [
        ("[defaults]\nelemnts = 3\n", SpecError, ["'elemnts'", r"\[defaults\]", "elements"]),
        ("[links.l1]\nsectoin = 1\n", SpecError, ["'sectoin'", r"\[links.l1\]", "section"]),
        (
            '[joints.j1]\nstate = "elastic"\nstifness = 1\n',
            SpecError,
            ["'stifness'", r"\[joints.j1\]"],
        ),
        ('[joints]\ndefualt = "locked"\n', SpecError, ["'defualt'", r"\[joints\]", "default"]),
        (
            '[[masses]]\nframe = "t"\nmass = 1\ninertial = [0, 0, 0]\n',
            SpecError,
            ["'inertial'", "masses"],
        ),
        (
            '[materials.x]\nE = 1e9\nnu = 0.3\nrho = 1\nname = "x"\n',
            SpecError,
            ["'name'", "materials.x"],
        ),
        ("[default]\nelements = 3\n", SpecError, ["'default'", "top level", "defaults"]),
        ("[defaults]\nelements = 0\n", SpecError, [r"\[defaults\]", "elements"]),
        ("[defaults]\nmaterial = { E = -1, nu = 0.3, rho = 1 }\n", SpecError, ["E"]),
        ('[joints.j1]\nstate = "rigid"\n', SpecError, ["rigid", "locked, passive, elastic"]),
        ('[joints.j1]\nstate = "locked"\nstiffness = 1e3\n', SpecError, ["no stiffness"]),
        ("[[masses]]\nmass = 1\n", SpecError, ["frame"]),
        ('[defaults]\nmaterial = "unobtainium"\n', UnknownNameError, ["unobtainium", "steel"]),
        (
            '[defaults]\nsection = { shape = "hexagon" }\n',
            UnknownNameError,
            ["section shape", "rect_tube"],
        ),
        (
            '[defaults]\nsection = { shape = "tube", outer_diameter = 0.05, thickness = 0.03 }\n',
            SpecError,
            ["thickness"],
        ),
    ],
)
def test_toml_errors(text, exc, words):
    with pytest.raises(exc) as info:
        spec_from_toml_string(text, source="spec.toml")
    for w in words:
        assert re.search(w, str(info.value)), (w, str(info.value))
    if exc is SpecError:
        assert "spec.toml" in str(info.value)


def test_toml_material_names_from_file_listed():
    with pytest.raises(UnknownNameError) as info:
        spec_from_toml_string(
            '[materials.mine]\nE = 1e9\nnu = 0.3\nrho = 1\n[defaults]\nmaterial = "min"\n'
        )
    assert "mine" in info.value.valid and "steel" in info.value.valid


def test_toml_syntax_error_has_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[defaults]\nelements = 4\nflexible = tru\n")
    with pytest.raises(SpecError, match=r"bad\.toml.*line 3"):
        load_spec(path)


def test_missing_file():
    with pytest.raises(SpecError, match="cannot read"):
        load_spec("/nonexistent/spec.toml")
