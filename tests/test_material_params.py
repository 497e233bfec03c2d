"""Material parameters are the spec's own TOML keys with the spec's semantics: a material given
by Poisson's ratio holds nu when E varies (G moves, as editing E in its TOML does), one given by
G holds G; ``materials.<name>.<E|G|nu|rho>`` varies a named material wherever it is used. The
UR5 frame's df1/dE differed by a factor ~2 between the path and an edit of the TOML before."""

import json

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.design.sensitivity import frequency_sensitivity
from pkm_pin.spec.toml_io import spec_from_toml_string

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
TOML = """
[materials.steel2]
E = {E!r}
{shear}
rho = 7850.0
[defaults]
material = "steel2"
section = {{ shape = "tube", outer_diameter = 0.06, thickness = 0.004 }}
elements = 4
[links.wrist_3_link]
tip = "tool0"
"""


def toml(E, by_nu):
    return TOML.format(E=E, shear="nu = 0.3" if by_nu else "G = 8.0e10")


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def f_of(robot, text, count=6):
    layout = pp.build_layout(robot, spec_from_toml_string(text))
    return pp.compute_modes(pp.build_model(layout, Q), count).frequencies_hz


@pytest.mark.parametrize("by_nu", [True, False])
def test_df_dE_is_the_derivative_of_an_edit_of_the_toml(ur5, by_nu):
    E0 = 2.1e11
    spec = spec_from_toml_string(toml(E0, by_nu))
    model = pp.build_model(pp.build_layout(ur5, spec), Q)
    paths = ["materials.steel2.E", "defaults.material.E"]
    s = frequency_sensitivity(model, paths, 6)
    d = s.d_frequencies_hz.T  # (paths, modes), Hz/Pa
    np.testing.assert_array_equal(d[0], d[1])  # the same material, the same rule
    # central difference of editing E in the TOML text (nu or G kept as written); f is smooth
    # in E: truncation h^2 |f'''| ~ (h/E)^2 f ~ 1e-6 relative at h = 1e-3 E
    h = 1e-3 * E0
    fd = (f_of(ur5, toml(E0 + h, by_nu)) - f_of(ur5, toml(E0 - h, by_nu))) / (2 * h)
    np.testing.assert_allclose(d[0], fd, rtol=1e-5, atol=0)


def test_nu_and_the_named_material_and_what_is_held(ur5, capsys, tmp_path):
    spec = spec_from_toml_string(toml(2.1e11, True))
    model = pp.build_model(pp.build_layout(ur5, spec), Q)
    s = frequency_sensitivity(model, ["materials.steel2.nu"], 6)
    h = 1e-4
    up = TOML.format(E=2.1e11, shear=f"nu = {0.3 + h!r}")
    down = TOML.format(E=2.1e11, shear=f"nu = {0.3 - h!r}")
    fd = (f_of(ur5, up) - f_of(ur5, down)) / (2 * h)
    # torsion-dominated modes move with G; the others barely: compare where it matters
    big = np.abs(fd) > 1e-3 * np.abs(fd).max()
    np.testing.assert_allclose(s.d_frequencies_hz[:, 0][big], fd[big], rtol=1e-5, atol=0)
    path = tmp_path / "arm.toml"
    path.write_text(toml(2.1e11, True), encoding="utf-8")
    argv = ["sensitivity", "ur5", "--spec", str(path), "--q", " ".join(map(str, Q)), "--json"]
    assert main([*argv, "--param", "materials.steel2.E", "--param", "defaults.material.rho"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["held"] == {"materials.steel2.E": "nu"}
    with pytest.raises(pp.SpecError, match="materials in use: steel2"):
        frequency_sensitivity(model, ["materials.steel9.E"], 3)
