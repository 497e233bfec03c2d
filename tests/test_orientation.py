"""The orientation of a task pose is a named convention (``rpy``, the default, or ``rotvec``),
honoured by the API (solve_ik, quintic_task, load_csv) and the CLI (``--orientation`` of ik,
map, dynamics), and stated in the JSON output."""

import json

import numpy as np
import pinocchio as pin
import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.cli.pose_options import ORIENTATION_CHOICES
from pkm_pin.kinematics import Task
from pkm_pin.kinematics.task import ORIENTATIONS, from_task_orientation, to_task_orientation

TOOL = Task("tool0", ("x", "y", "z", "rx", "ry", "rz"))
RPY = np.array([0.4, 0.2, 0.3, 1.2, -0.4, 2.5])


def test_the_cli_choices_are_the_librarys():
    assert ORIENTATION_CHOICES == ORIENTATIONS


def test_conversions_are_inverse_and_exp3_of_the_rotation_vector():
    rotvec = from_task_orientation(TOOL, RPY, "rotvec")
    R = pin.rpy.rpyToMatrix(RPY[3:])
    # round-off of log3/exp3 of an O(1) rotation: a few eps
    np.testing.assert_allclose(pin.exp3(rotvec[3:]), R, rtol=0, atol=1e-14)
    np.testing.assert_allclose(to_task_orientation(TOOL, rotvec, "rotvec"), RPY, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(rotvec[:3], RPY[:3])  # positions untouched
    np.testing.assert_array_equal(to_task_orientation(TOOL, RPY, "rpy"), RPY)
    one = Task("tool0", ("x", "y", "z", "rz"))  # one rotation dof: the same angle in both
    np.testing.assert_array_equal(
        to_task_orientation(one, [0.1, 0, 0.3, 0.7], "rotvec"), [0.1, 0, 0.3, 0.7]
    )
    with pytest.raises(pp.OptionError, match="orientation"):
        to_task_orientation(Task("tool0", ("x", "rx", "ry")), [0, 0.1, 0.2], "rotvec")
    with pytest.raises(pp.OptionError, match="orientation"):
        to_task_orientation(TOOL, RPY, "euler")


def test_ik_takes_a_rotation_vector():
    """A pose given as pin.log3 converges to the same configuration as its roll-pitch-yaw."""
    ur5 = pp.load_robot("ur5", geometry=False)
    q_rpy = pp.solve_ik(ur5, RPY, task=TOOL).q
    rotvec = from_task_orientation(TOOL, RPY, "rotvec")
    q_rotvec = pp.solve_ik(ur5, rotvec, task=TOOL, orientation="rotvec").q
    # both solves stop at the IK's tolerance from the same start: the same root
    np.testing.assert_allclose(q_rotvec, q_rpy, rtol=0, atol=1e-9)
    # the rotation vector read as roll-pitch-yaw is another pose: another configuration
    assert np.abs(pp.solve_ik(ur5, rotvec, task=TOOL).q - q_rpy).max() > 1e-3


def test_cli_ik_states_and_honours_the_orientation(capsys):
    rotvec = from_task_orientation(TOOL, RPY, "rotvec")
    base = ["ik", "ur5", "--frame", "tool0", "--json"]
    assert main([*base, "--pose", " ".join(map(repr, RPY.tolist()))]) == 0
    d_rpy = json.loads(capsys.readouterr().out)
    assert d_rpy["orientation"] == "rpy"
    pose = " ".join(map(repr, rotvec.tolist()))
    assert main([*base, "--pose", pose, "--orientation", "rotvec"]) == 0
    d_rv = json.loads(capsys.readouterr().out)
    assert d_rv["orientation"] == "rotvec"
    np.testing.assert_allclose(d_rv["q"], d_rpy["q"], rtol=0, atol=1e-9)
