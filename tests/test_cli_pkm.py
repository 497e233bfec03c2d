"""``pkm-pin ik`` and ``pkm-pin map`` (pkm_pin.cli.pkm) and the PKMs through ``modes``/``static``
(in-process)."""

import json

import numpy as np
from tolerances import ik_floor

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.kinematics.residuals import closure_residual, task_residual
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.sweep.run import frequency_map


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
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    q = np.array(d["q"])
    # the IKP ends at round-off (tol 1e-12 plus a polishing step): tolerances.ik_floor, 6.5e-14
    # here (measured <= 3.3e-16)
    floor = ik_floor(robot, q)
    assert d["closure_residual"] <= floor and d["task_residual"] <= floor
    assert set(d["task"]["dofs"]) == {"x", "y", "z", "rz"} and len(d["q"]) > 4
    # the printed q itself (JSON floats round-trip) closes the loops and puts the platform on
    # the pose
    assert np.abs(closure_residual(robot, q)).max() <= floor
    assert np.abs(task_residual(robot, q, [0.05, -0.02, -0.55, 0.3])).max() <= floor
    assert [d["joints"][n] for n in robot.model.names[1:]] == d["q"]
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
    # the API at home with the shipped spec gives the same numbers: exact, the CLI makes the
    # same calls on the same inputs in this process (and JSON floats round-trip)
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    model = pp.build_model(pp.build_layout(robot, resolve_spec(robot)), robot.q0)
    np.testing.assert_array_equal(d["frequencies_hz"], pp.compute_modes(model, 10).frequencies_hz)
    code, out, _ = run(
        capsys,
        "static",
        "schoenflies_3t1r",
        "--frame",
        "platform",
        "--wrench",
        "1000 0 0 0 0 0",
        "--json",
    )
    u = json.loads(out)["displacement"]
    assert code == 0 and len(u) == 6 and u[0] > 0
    ref = pp.static_deflection(model, [("platform", [1000.0, 0, 0, 0, 0, 0])])
    ref = ref.displacement("platform")
    np.testing.assert_array_equal(u, ref)  # exact: the same calls on the same inputs


def test_map_writes_plot_and_json(capsys, tmp_path):
    png, npz = tmp_path / "f1.png", tmp_path / "f1.npz"
    code, out, _ = run(
        capsys,
        "map",
        "five_bar",
        "--step",
        "0.05",
        "--bounds",
        "-0.1 0.1 0.2 0.35",
        "--out",
        str(png),
        "--npz",
        str(npz),
        "--json",
        "--no-progress",
    )
    assert code == 0
    d = json.loads(out)
    assert d["n_cells"] == 12 and d["n_reachable"] > 0 and d["omega1_hz"] > 0
    assert png.stat().st_size > 5000 and np.load(npz)["frequencies"].shape[0] == 12
    # the same sweep through the API: the same map
    robot = pp.load_robot("five_bar", geometry=False)
    ref = frequency_map(
        pp.build_layout(robot, resolve_spec(robot)),
        step=0.05,
        bounds={"x": (-0.1, 0.1), "y": (0.2, 0.35)},
        progress=False,
    )
    # exact: the CLI runs this same serial sweep on the same inputs in this process
    assert d["n_reachable"] == int(ref.reachable.sum())
    assert d["omega1_hz"] == ref.omega1
    np.testing.assert_array_equal(np.load(npz)["frequencies"], ref.frequencies)
