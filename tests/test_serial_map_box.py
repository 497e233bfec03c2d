"""A serial arm's default map box is its reach (pkm_pin.sweep.reach), not how far the IKP
follows straight lines from home: the UR5's y swept 3 cells of a 0.85 m reach before. Cells
outside the reach sphere are unreachable by the triangle inequality; the output says which IK
branch the map follows."""

import json

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.kinematics import Task
from pkm_pin.kinematics.task import TASK_DOFS
from pkm_pin.sweep.reach import chain_reach, outside_reach

TOOL = Task("tool0", TASK_DOFS)


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def test_the_reach_sphere_bounds_every_configuration(ur5):
    centre, radius = chain_reach(ur5, TOOL)
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, ur5.model.nq)
        x = pp.kinematics.task_values(ur5, q, TOOL)[:3]
        assert np.linalg.norm(x - centre) <= radius
    assert (
        chain_reach(pp.load_robot("five_bar", geometry=False), pp.load_robot("five_bar").task)
        is None
    )


def test_the_default_box_covers_the_reach_and_skips_what_is_beyond(ur5, capsys):
    argv = ["map", "ur5", "--frame", "tool0", "--step", "0.3", "--no-progress", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    centre, radius = chain_reach(ur5, TOOL)
    for k, axis in enumerate(("x", "y", "z")):
        lo, hi = (
            d["bounds"][axis] if "bounds" in d else (min(d["axes"][axis]), max(d["axes"][axis]))
        )
        assert lo <= centre[k] - radius + 0.3 and hi >= centre[k] + radius - 0.3
    targets = np.asarray(d["targets"])
    assert not np.asarray(d["reachable"])[outside_reach(ur5, TOOL, targets)].any()
    assert sum(d["reachable"]) > 20 and "IK branch: the home posture's" in d["branch"]
