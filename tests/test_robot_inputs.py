"""Robot inputs (issue 11): xacro files, ``--package-dir`` and missing meshes, named ``--q``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, FACTOR

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.errors import MissingDependency, OptionError, UnknownNameError, UrdfError
from pkm_pin.robot.loading import joint_values, named_configuration
from pkm_pin.spec.resolve import MissingMeshWarning

DATA = Path(__file__).parent / "data" / "xacro"
XACRO = DATA / "two_link.urdf.xacro"
MESH_ARM = DATA / "mesh_arm.urdf"
PKGS = DATA / "pkgs"

needs_xacro = pytest.mark.skipif(
    __import__("importlib").util.find_spec("xacro") is None, reason="xacro not installed"
)


def _json(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr()
    return json.loads(out.out), out.err


# ---- xacro -----------------------------------------------------------------------------------


@needs_xacro
def test_xacro_argument_changes_the_link_length():
    short = pp.load_robot(XACRO, xacro_args={"upper": "0.5"}, geometry=False)
    long = pp.load_robot(XACRO, xacro_args={"upper": "0.9"}, geometry=False)
    assert short.name == long.name == "two_link"
    assert short.xacro_path == XACRO.resolve() and short.xacro_args == {"upper": "0.5"}
    elbow = short.joint_id("elbow_joint")
    # the xacro argument's decimal string, parsed: exact
    assert short.model.jointPlacements[elbow].translation[2] == 0.5
    assert long.model.jointPlacements[elbow].translation[2] == 0.9
    # the generated URDF is a temporary file, not beside the xacro, and reloads (sweeps do)
    assert short.urdf_path.suffix == ".urdf" and short.urdf_path.is_file()
    assert DATA not in short.urdf_path.parents
    again = pp.load_robot(short.urdf_path, geometry=False)
    assert again.name == "two_link" and again.model.nq == 2
    # same file and arguments: expanded once
    assert pp.load_robot(XACRO, xacro_args={"upper": "0.5"}).urdf_path == short.urdf_path


@needs_xacro
def test_xacro_modes_differ_with_the_argument(capsys):
    a, err = _json(capsys, ["modes", str(XACRO), "--xacro-arg", "upper:=0.5", "--json"])
    b, _ = _json(capsys, ["modes", str(XACRO), "--xacro-arg", "upper:=0.9", "--json"])
    assert a["robot"] == "two_link" and "embedded default spec" in err
    # an upper arm 0.5 vs 0.9 m long: frequencies apart by tens of % (f ~ 1 / L^2 per link)
    assert not np.allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-3, atol=0)
    api = pp.load_robot(XACRO, xacro_args={"upper": "0.9"})
    model = pp.build_model(pp.build_layout(api, pp.default_spec(api)))
    ref = pp.compute_modes(model, len(b["frequencies_hz"]))
    # the same model built and solved by the same code (JSON floats round-trip): bitwise
    np.testing.assert_array_equal(b["frequencies_hz"], ref.frequencies_hz)


@needs_xacro
def test_xacro_errors(capsys):
    with pytest.raises(UrdfError, match="xacro cannot process"):
        pp.load_robot(XACRO, xacro_args={"upper": "abc"})
    with pytest.raises(OptionError, match="not a .xacro"):
        pp.load_robot(MESH_ARM, xacro_args={"upper": "1"})
    assert main(["modes", str(XACRO), "--xacro-arg", "upper=1"]) == 2
    assert "KEY:=VALUE" in capsys.readouterr().err


def test_missing_xacro_names_the_extra(monkeypatch):
    import pkm_pin.robot.registry as registry

    monkeypatch.setattr(registry, "_XACRO_CACHE", {})
    monkeypatch.setitem(__import__("sys").modules, "xacro", None)  # import fails
    with pytest.raises(MissingDependency, match=r"pkm_pin\[xacro\]"):
        pp.load_robot(XACRO)


# ---- package dirs and missing meshes ----------------------------------------------------------


def test_missing_meshes_fall_back_to_inertia_sizing(capsys):
    with pytest.raises(pp.errors.RobotFileError, match="could not be found"):
        pp.load_robot(MESH_ARM)
    data, err = _json(capsys, ["modes", str(MESH_ARM), "--json"])
    # a warning of its own: which meshes, what was used instead, how to point at them
    warning = next(line for line in err.splitlines() if line.startswith("pkm-pin: warning:"))
    assert "meshes of mesh_arm were not found" in warning and "link.stl" in warning
    assert "URDF inertias" in warning and "--package-dir" in warning
    assert any("meshes of mesh_arm" in w for w in data["warnings"])
    assert err.count("note:") == 1
    assert len(data["frequencies_hz"]) > 0 and data["frequencies_hz"][0] > 0
    with pytest.warns(MissingMeshWarning, match="package_dirs="):  # the API says it too
        api = pp.modes(MESH_ARM, count=len(data["frequencies_hz"]))
    np.testing.assert_array_equal(api.frequencies_hz, data["frequencies_hz"])
    robot = pp.load_robot(MESH_ARM, geometry=False)
    spec = pp.default_spec(robot, from_inertia=True)
    # izz = 0.0024 kg m^2, m = 2 kg: D = 2 sqrt(izz / m / 0.82)
    D = spec.links["upper_arm"]["section"].outer_diameter
    same = lambda x: pytest.approx(x, rel=FACTOR * EPS, abs=0)  # noqa: E731  a few roundings
    assert D == same(2 * np.sqrt(0.0024 / 2.0 / 0.82))
    assert pp.default_spec(robot).links["upper_arm"]["section"].outer_diameter == same(0.4 / 8)


def test_a_package_dir_that_does_not_exist_is_an_error(capsys, tmp_path):
    missing = tmp_path / "no_such_folder"
    with pytest.raises(pp.errors.RobotFileError, match="no_such_folder"):
        pp.load_robot(MESH_ARM, package_dirs=(str(missing),))
    assert main(["modes", str(MESH_ARM), "--package-dir", str(missing)]) == 2
    assert capsys.readouterr().err.strip().endswith(str(missing))


def test_package_dir_loads_the_meshes(capsys):
    robot = pp.load_robot(MESH_ARM, package_dirs=(str(PKGS),))
    assert robot.collision_model.ngeoms == 2
    data, err = _json(capsys, ["modes", str(MESH_ARM), "--package-dir", str(PKGS), "--json"])
    assert "missing" not in err and "collision geometry" in err
    spec = pp.default_spec(robot)  # 80% of the 60 mm box
    diameter = spec.links["upper_arm"]["section"].outer_diameter
    # the box's vertices are single precision (the extent of two float32 coordinates at
    # +-0.03 m: within 2^-23 relative; measured 2.2e-8)
    assert diameter == pytest.approx(0.048, rel=float(np.finfo(np.float32).eps), abs=0)
    model = pp.build_model(pp.build_layout(robot, spec))
    ref = pp.compute_modes(model, len(data["frequencies_hz"]))
    # the same model built and solved by the same code (JSON floats round-trip): bitwise
    np.testing.assert_array_equal(data["frequencies_hz"], ref.frequencies_hz)


# ---- configurations by name -------------------------------------------------------------------


def test_named_configurations_api():
    ur5 = pp.load_robot("ur5", geometry=False)
    q = named_configuration(ur5, "shoulder_lift_joint=-1.2 elbow_joint=1.5")
    expected = np.array(ur5.q0)
    expected[[1, 2]] = -1.2, 1.5
    np.testing.assert_array_equal(q, expected)  # the parsed numbers, placed: exact
    assert joint_values(ur5, q)["elbow_joint"] == 1.5
    with pytest.raises(UnknownNameError, match="shoulder_lift_joint"):
        named_configuration(ur5, "knee=1")
    with pytest.raises(OptionError, match="finite number"):
        named_configuration(ur5, "elbow_joint=inf")
    talos = pp.load_robot("talos", geometry=False)
    np.testing.assert_array_equal(
        named_configuration(talos, "half_sitting"), talos.reference_configurations["half_sitting"]
    )
    five = pp.load_robot("five_bar", geometry=False)
    np.testing.assert_array_equal(named_configuration(five, "offset"), five.poses["offset"])
    with pytest.raises(UnknownNameError, match="home, offset"):
        named_configuration(five, "nowhere")


def test_q_by_joint_names_cli(capsys):
    by_name, _ = _json(
        capsys, ["modes", "ur5", "--q", "shoulder_lift_joint=-1.2 elbow_joint=1.5", "--json"]
    )
    q = by_name["q"]
    by_numbers, _ = _json(capsys, ["modes", "ur5", "--q", " ".join(map(str, q)), "--json"])
    assert by_name["frequencies_hz"] == by_numbers["frequencies_hz"]
    assert by_name["joints"]["shoulder_lift_joint"] == -1.2
    assert by_name["joints"]["elbow_joint"] == 1.5
    assert list(by_name["joints"]) == pp.load_robot("ur5", geometry=False).movable_joint_names()


def test_q_by_pose_name_cli(capsys):
    data, _ = _json(capsys, ["modes", "five_bar", "--q", "offset", "--json"])
    five = pp.load_robot("five_bar", geometry=False)
    np.testing.assert_array_equal(data["q"], five.poses["offset"])  # JSON round-trip: exact
    assert set(data["joints"]) == set(five.movable_joint_names())


def test_q_unknown_names_list_the_valid_ones(capsys):
    assert main(["modes", "five_bar", "--q", "nowhere"]) == 2
    assert "valid configuration names: home, offset" in capsys.readouterr().err
    assert main(["modes", "ur5", "--q", "knee=1"]) == 2
    assert "valid joint names: elbow_joint" in capsys.readouterr().err
    assert main(["modes", "ur5", "--q", "1 2 x"]) == 2
    assert "configuration name" in capsys.readouterr().err


def test_joints_field_in_static_and_compliance(capsys):
    argv = ["static", "ur5", "--q", "elbow_joint=1", "--frame", "tool0", "--gravity", "--json"]
    s, _ = _json(capsys, argv)
    c, _ = _json(capsys, ["compliance", "ur5", "--frame", "tool0", "--json"])
    assert s["joints"]["elbow_joint"] == 1.0
    assert set(c["joints"]) == set(s["joints"])


def test_a_xacro_robot_is_named_after_its_robot_element(tmp_path, capsys):
    other = tmp_path / "renamed_copy.urdf.xacro"
    other.write_text(XACRO.read_text(encoding="utf-8"), encoding="utf-8")
    assert pp.load_robot(other, geometry=False).name == "two_link"  # <robot name="two_link">
    data, _ = _json(capsys, ["modes", str(other), "--json"])
    assert data["robot"] == "two_link"


def test_an_undeclared_xacro_argument_is_an_error_listing_the_declared(capsys):
    with pytest.raises(pp.OptionError, match=r"lower not declared .* xacro:arg: upper"):
        pp.load_robot(XACRO, geometry=False, xacro_args={"lower": "1"})
    assert main(["modes", str(XACRO), "--xacro-arg", "lower:=1"]) == 2
    assert "error: --xacro-arg lower not declared" in capsys.readouterr().err
