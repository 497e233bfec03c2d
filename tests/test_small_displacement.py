"""Linear answers far outside small displacements say so (pkm_pin.analysis.linearity): a
static deflection, a shape shown at a user's amplitude, a dynamic deviation; the warning names
the small-displacement range, and --json outputs list it under "warnings"."""

import json
import warnings

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.analysis.linearity import (
    MAX_ROTATION_RAD,
    MAX_TRANSLATION_FRACTION,
    SmallDisplacementWarning,
    small_displacement_issue,
)
from pkm_pin.cli import main
from pkm_pin.viewer.amplitude import choose_factor


def test_the_criterion():
    inside = np.zeros((3, 6))
    inside[0, 3] = 0.99 * MAX_ROTATION_RAD
    inside[1, 0] = 0.99 * MAX_TRANSLATION_FRACTION * 2.0
    assert small_displacement_issue(inside, 2.0, "x") is None
    turned, moved = inside.copy(), inside.copy()
    turned[0, 3] = 1.01 * MAX_ROTATION_RAD
    moved[1, 0] = 1.01 * MAX_TRANSLATION_FRACTION * 2.0
    for nodal in (turned, moved):
        text = small_displacement_issue(nodal, 2.0, "the thing")
        assert text.startswith("the thing leaves the small-displacement range")


def test_the_readme_load_on_the_3t1r_warns_and_a_small_one_does_not():
    with pytest.warns(SmallDisplacementWarning, match="small-displacement"):
        pp.deflection("schoenflies_3t1r", "tcp", [1000.0, 0, 0, 0, 0, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", SmallDisplacementWarning)
        pp.deflection("schoenflies_3t1r", "tcp", [10.0, 0, 0, 0, 0, 0])


def test_json_lists_the_warning(capsys):
    argv = ["static", "schoenflies_3t1r", "--frame", "tcp", "--wrench", "1000 0 0 0 0 0"]
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr()
    d = json.loads(out.out)
    assert any("small-displacement" in w for w in d["warnings"])
    assert "warning: the deflection leaves the small-displacement range" in out.err


def test_a_users_amplitude_warns_the_automatic_one_does_not():
    shape = np.zeros((2, 6))
    shape[1] = [1.0, 0, 0, 0, 0, 2.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", SmallDisplacementWarning)
        choose_factor(shape, 1.0)  # automatic: a magnification for the eye
        choose_factor(shape, 1.0, amplitude=0.001)  # 1 mm, 2 mrad: inside
    with pytest.warns(SmallDisplacementWarning, match="the shape as shown"):
        choose_factor(shape, 1.0, amplitude=0.1)  # 10 % of the size, 0.2 rad


def test_a_dynamic_deviation_outside_the_range_warns():
    """The UR5 frame of a rubber-like material (E = 2e7 Pa) swung by 0.5 rad in 0.2 s."""
    robot = pp.load_robot("ur5", geometry=False)
    soft = pp.ElasticSpec(
        defaults=pp.LinkSpec(
            material=pp.Material.from_nu(2e7, 0.45, 1100.0),
            section=pp.Tube(0.06, 0.004),
            elements=2,
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    layout = pp.build_layout(robot, soft)
    traj = pp.quintic(robot, robot.q0, robot.q0 + 0.5, 0.2, dt=0.002, settle=0.0)
    with pytest.warns(SmallDisplacementWarning, match="dynamic deviation of tool0"):
        pp.elastic_response(layout, traj, frame="tool0")
