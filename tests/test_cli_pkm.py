"""``pkm-pin ik`` and ``pkm-pin map`` (in-process)."""

import json

import numpy as np

from pkm_pin.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_lists_the_shipped_pkms(capsys):
    code, out, _ = run(capsys, "robots", "--json")
    names = json.loads(out)
    assert code == 0 and {"schoenflies_3t1r", "five_bar", "delta"} <= set(names)


def test_ik_closes_the_loops_and_reaches_the_pose(capsys):
    code, out, _ = run(capsys, "ik", "schoenflies_3t1r", "--pose", "0.05 -0.02 -0.55 0.3", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["closure_residual"] <= 1e-10 and d["task_residual"] <= 1e-10
    assert set(d["task"]["dofs"]) == {"x", "y", "z", "rz"} and len(d["q"]) > 4
    code, out, _ = run(capsys, "ik", "schoenflies_3t1r", "--pose", "0.05 -0.02 -0.55 0.3")
    assert code == 0 and "loops closed" in out


def test_ik_errors(capsys):
    code, _, err = run(capsys, "ik", "schoenflies_3t1r", "--pose", "0.05 -0.02")
    assert code == 2 and "4 values" in err
    code, _, err = run(capsys, "ik", "schoenflies_3t1r", "--pose", "3 0 -0.5 0")
    assert code == 2 and "residual" in err
    code, _, err = run(capsys, "ik", "ur5", "--pose", "0 0 0")
    assert code == 2 and "task" in err


def test_modes_and_static_of_the_pkm(capsys):
    code, out, err = run(capsys, "modes", "schoenflies_3t1r", "--count", "10", "--json")
    d = json.loads(out)
    assert code == 0 and len(d["frequencies_hz"]) == 10 and d["n_zero"] == 0
    assert d["spec"].endswith("schoenflies_3t1r.toml")
    code, out, _ = run(capsys, "static", "schoenflies_3t1r", "--frame", "platform", "--wrench",
                       "1000 0 0 0 0 0", "--json")
    u = json.loads(out)["displacement"]
    assert code == 0 and len(u) == 6 and u[0] > 0


def test_map_writes_plot_and_json(capsys, tmp_path):
    png, npz = tmp_path / "f1.png", tmp_path / "f1.npz"
    code, out, _ = run(capsys, "map", "five_bar", "--step", "0.05", "--bounds", "-0.1 0.1 0.2 0.35",
                       "--out", str(png), "--npz", str(npz), "--json", "--no-progress")
    assert code == 0
    d = json.loads(out)
    assert d["n_cells"] == 12 and d["n_reachable"] > 0 and d["omega1_hz"] > 0
    assert png.stat().st_size > 5000 and np.load(npz)["frequencies"].shape[0] == 12
