"""What the user gave is what is computed: only the robots this package ships carry a spec of
their own; a TOML of the same name beside a user's URDF is never read unasked (it may be named
in the note); ``spec="embedded"`` / ``--spec embedded`` selects the embedded defaults for any
robot. One rule (pkm_pin.spec.resolve.resolve_spec) for the API and the CLI."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.spec.resolve import EMBEDDED, same_named_spec, shipped_spec_path

DATA = Path(__file__).parent / "data"
OTHER_SPEC = """
[defaults]
material = { E = 1.0e9, nu = 0.3, rho = 1000.0 }
section = { shape = "circle", diameter = 0.01 }
[links.beam]
tip = "tip_frame"
"""


@pytest.fixture()
def my_arm(tmp_path):
    """A user's URDF (the cantilever) with a TOML of the same name beside it."""
    urdf = tmp_path / "my_arm.urdf"
    shutil.copy(DATA / "cantilever.urdf", urdf)
    (tmp_path / "my_arm.toml").write_text(OTHER_SPEC, encoding="utf-8")
    return urdf


def f_hz(capsys, *argv):
    assert main(["modes", *argv, "--count", "3", "--json"]) == 0
    out = capsys.readouterr()
    return np.array(json.loads(out.out)["frequencies_hz"]), out.err


def test_a_toml_beside_a_users_urdf_is_not_read(my_arm, capsys):
    robot = pp.load_robot(my_arm, geometry=False)
    assert shipped_spec_path(robot) is None and same_named_spec(robot) == my_arm.with_suffix(
        ".toml"
    )
    assert pp.resolve_spec(robot) == pp.default_spec(robot)
    f_none, err = f_hz(capsys, str(my_arm))
    assert "embedded default spec" in err and "my_arm.toml lies beside the URDF" in err
    f_embedded, err = f_hz(capsys, str(my_arm), "--spec", EMBEDDED)
    assert "--spec embedded: using the embedded default spec" in err
    f_given, _ = f_hz(capsys, str(my_arm), "--spec", str(my_arm.with_suffix(".toml")))
    np.testing.assert_array_equal(f_none, f_embedded)  # the same spec, the same code
    assert abs(f_given[0] / f_none[0] - 1) > 0.1  # the other material and section: another answer


def test_a_broken_toml_beside_a_users_urdf_breaks_nothing(my_arm, capsys):
    my_arm.with_suffix(".toml").write_text("[nonsense]\nkey = 1\n", encoding="utf-8")
    f, _ = f_hz(capsys, str(my_arm))
    assert f.size == 3
    f_limits, err = f_hz(capsys, str(my_arm), "--joints", "elastic-from-limits")
    assert f_limits.size == 3 and "effort" in err


def test_a_shipped_robot_keeps_its_own_spec_and_can_take_the_defaults():
    robot = pp.load_robot("five_bar", geometry=False)
    own = shipped_spec_path(robot)
    assert own is not None and own.name == "five_bar.toml"
    assert pp.resolve_spec(robot) == pp.load_spec(own)
    embedded = pp.resolve_spec(robot, EMBEDDED)
    assert embedded == pp.default_spec(robot) and embedded != pp.resolve_spec(robot)


def test_embedded_with_elastic_joints_is_allowed_and_a_spec_with_them_is_not():
    robot = pp.load_robot("five_bar", geometry=False)
    pp.resolve_spec(robot, EMBEDDED, joints="elastic-from-limits")
    with pytest.raises(pp.OptionError) as info:
        pp.resolve_spec(robot, joints="elastic-from-limits")
    assert info.value.argument == "joints" and "shipped spec" in str(info.value)
