"""What the user gave is what is computed, along motions: ``--settle`` is honoured after the
last sample of a ``--trajectory`` CSV (it was dropped), and the text output never prints
Python's None."""

import json

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.kinematics.trajectory import from_samples, load_csv


def _csv(tmp_path, robot):
    q0 = robot.q0
    rows = ["t," + ",".join(f"q{i}" for i in range(robot.model.nq))]
    for t, s in ((0.0, 0.0), (0.1, 0.3), (0.2, 1.0), (0.3, 1.0)):
        rows.append(",".join([f"{t}", *(f"{v}" for v in q0 + 0.2 * s)]))
    path = tmp_path / "motion.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


def test_samples_then_rest(tmp_path):
    robot = pp.load_robot("ur5", geometry=False)
    path = _csv(tmp_path, robot)
    moving = load_csv(robot, path, dt=0.01)
    rested = load_csv(robot, path, dt=0.01, settle=0.25)
    n = moving.t.size
    assert moving.t_stop == rested.t_stop == pytest.approx(0.3, rel=0, abs=1e-15)
    assert rested.t.size == n + 25 and rested.t[-1] - rested.t_stop == pytest.approx(
        0.25, rel=0, abs=1e-12
    )
    # the motion itself is unchanged bit for bit; the rest holds the last sample
    for a, b in ((moving.q, rested.q), (moving.v, rested.v), (moving.a, rested.a)):
        np.testing.assert_array_equal(a, b[:n])
    np.testing.assert_array_equal(rested.q[n:], np.repeat(moving.q[-1:], 25, axis=0))
    assert not rested.v[n:].any() and not rested.a[n:].any()
    with pytest.raises(pp.OptionError, match="settle"):
        from_samples(robot, [0, 1], np.tile(robot.q0, (2, 1)), dt=0.1, settle=-1.0)


def test_cli_trajectory_honours_settle_and_prints_no_none(tmp_path, capsys):
    robot = pp.load_robot("ur5", geometry=False)
    path = _csv(tmp_path, robot)
    argv = ["dynamics", "ur5", "--trajectory", str(path), "--frame", "tool0", "--dt", "0.005"]
    assert main([*argv, "--settle", "0.1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    t = np.asarray(d["t"])
    assert t[-1] == pytest.approx(0.4, rel=0, abs=1e-12)  # 0.3 s of samples + 0.1 s at rest
    assert main([*argv, "--settle", "0"]) == 0
    out = capsys.readouterr().out
    assert "None" not in out and "settle 0 s" in out
