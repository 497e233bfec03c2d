"""Tests of pkm_pin.spec.materials."""

import math

import pytest
from tolerances import EPS, FACTOR

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.materials import MATERIALS, Material, get_material, material_from_dict


def nu_approx(nu):
    """approx for nu = E / (2 G) - 1 from a G that was rounded (a few eps relative): the
    subtraction of 1 amplifies it by (1 + nu) / nu."""
    return pytest.approx(nu, rel=FACTOR * EPS * (1 + nu) / abs(nu), abs=0)


def test_nu_from_G_and_back():
    m = Material(E=2.1e11, G=2.1e11 / 2.6, rho=7850.0)
    assert m.nu == nu_approx(0.3)
    m2 = Material.from_nu(2.1e11, 0.3, 7850.0, name="s")
    assert m2.G == pytest.approx(2.1e11 / 2.6, rel=FACTOR * EPS, abs=0)  # a few roundings
    assert m2.name == "s"


def test_values_are_floats():
    m = Material(E=210_000_000_000, G=80_000_000_000, rho=7850)
    assert isinstance(m.E, float) and isinstance(m.rho, float)


def test_incompressible_limit_allowed():
    assert Material.from_nu(3e9, 0.5, 1000.0).nu == nu_approx(0.5)


def test_zero_density_allowed():
    assert Material(1e9, 4e8, 0.0).rho == 0.0


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(E=-1e9, G=4e8, rho=1.0), "E"),
        (dict(E=0.0, G=4e8, rho=1.0), "E"),
        (dict(E=1e9, G=0.0, rho=1.0), "G"),
        (dict(E=1e9, G=4e8, rho=-1.0), "rho"),
        (dict(E=math.nan, G=4e8, rho=1.0), "E"),
        (dict(E=math.inf, G=4e8, rho=1.0), "E"),
        (dict(E="1e9", G=4e8, rho=1.0), "E"),
        (dict(E=True, G=4e8, rho=1.0), "E"),
        (dict(E=1e9, G=1e8, rho=1.0), "nu"),  # nu = 4 > 0.5
    ],
)
def test_bad_values(kwargs, word):
    with pytest.raises(SpecError, match=word):
        Material(**kwargs)


@pytest.mark.parametrize("nu", [0.6, -1.0, -1.5, math.nan])
def test_from_nu_bad(nu):
    with pytest.raises(SpecError, match="nu"):
        Material.from_nu(7e10, nu, 2700.0)


def test_spec_error_is_value_error():
    with pytest.raises(ValueError):
        Material(E=-1.0, G=1.0, rho=1.0)


def test_presets():
    s = MATERIALS["steel"]
    assert (s.E, s.rho) == (2.1e11, 7850.0) and s.nu == nu_approx(0.3)
    a = get_material("aluminium")
    assert (a.E, a.rho) == (7.0e10, 2700.0) and a.nu == nu_approx(0.33)
    assert get_material("aluminum") is a
    assert get_material("Steel") is s
    for name in ("titanium", "cfrp", "stainless_steel"):
        m = get_material(name)
        assert -1.0 < m.nu <= 0.5 and m.rho > 0
    assert get_material("cfrp").G == 2.7e10


def test_unknown_preset_lists_names():
    with pytest.raises(UnknownNameError) as info:
        get_material("unobtainium")
    assert info.value.kind == "material"
    assert "steel" in str(info.value) and "aluminium" in str(info.value)
    assert isinstance(info.value, KeyError)


def test_material_from_dict_nu_and_G():
    table = {"E": 2.1e11, "nu": 0.3, "rho": 7850.0, "yield_strength": 2.35e8}
    m = material_from_dict(table, name="steel")
    assert m == MATERIALS["steel"]
    # without the preset's yield strength it is another material
    assert material_from_dict({**table, "yield_strength": 3e8}, name="steel") != m
    g = material_from_dict({"E": 2.0e11, "G": 8.0e10, "rho": 7800})
    assert g.G == 8.0e10 and g.nu == nu_approx(0.25) and g.name == ""


@pytest.mark.parametrize(
    "d, word",
    [
        ({"E": 2e11, "nu": 0.3, "G": 8e10, "rho": 1.0}, "exactly one"),
        ({"E": 2e11, "rho": 1.0}, "exactly one"),
        ({"nu": 0.3, "rho": 1.0}, "E"),
        ({"E": 2e11, "nu": 0.3}, "rho"),
        ({"E": 2e11, "nu": 0.3, "rho": 1.0, "density": 3}, "density"),
        ({"E": 2e11, "nu": 0.6, "rho": 1.0}, "nu"),
        ("steel", "table"),
    ],
)
def test_material_from_dict_errors(d, word):
    with pytest.raises(SpecError, match=word):
        material_from_dict(d)


def test_unknown_key_lists_valid_keys():
    with pytest.raises(SpecError, match="valid keys: E, G, nu, rho"):
        material_from_dict({"E": 2e11, "nu": 0.3, "rh": 1.0})


def test_frozen_and_hashable():
    m = MATERIALS["steel"]
    with pytest.raises(AttributeError):
        m.E = 1.0  # type: ignore[misc]
    assert len({m, Material.from_nu(2.1e11, 0.3, 7850.0, name="steel", yield_strength=2.35e8)}) == 1
