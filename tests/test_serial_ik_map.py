"""Serial-arm IK and f1 maps: ``pkm-pin ik/map ur5 --frame tool0`` and ``frequency_map(task=)``."""

import json

import numpy as np
import pytest
from test_kinematics import assert_same_root
from tolerances import EPS, ik_floor, w2_roundoff

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.kinematics.residuals import task_residual
from pkm_pin.kinematics.task import TASK_DOFS, Task, task_values
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.sweep.grid import path_start
from pkm_pin.sweep.run import frequency_map
from pkm_pin.sweep.workspace import MapOptions

TOOL = Task("tool0", TASK_DOFS)
Q = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.2])
BOUNDS = "0.2 0.8 -0.4 0.4 -0.2 0.4"
BOX = {"x": (0.2, 0.8), "y": (-0.4, 0.4), "z": (-0.2, 0.4)}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


@pytest.fixture(scope="module")
def layout(ur5):
    """The embedded defaults as the CLI builds them: tubes sized from the collision geometry."""
    return pp.build_layout(ur5, resolve_spec(pp.load_robot("ur5")))


def _pose(values) -> str:
    return " ".join(repr(float(v)) for v in values)


@pytest.mark.parametrize("dofs", [TASK_DOFS, TASK_DOFS[:3]])
def test_ik_of_the_fk_of_a_known_q_reaches_it(capsys, ur5, dofs):
    task = Task("tool0", dofs)
    pose = task_values(ur5, Q, task)
    code, out, _ = run(capsys, "ik", "ur5", "--frame", "tool0", "--pose", _pose(pose), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["task"] == {"frame": "tool0", "dofs": list(dofs)}
    # polished to the IKP's round-off floor (tolerances.ik_floor), not just within tol = 1e-12
    r = ik_floor(ur5, d["q"])
    assert d["task_residual"] <= r and d["closure_residual"] == 0.0
    assert d["iterations"] >= 1 and len(d["q"]) == 6
    # the printed q itself puts tool0 on the pose (JSON floats round-trip: the same residual)
    assert np.abs(task_residual(ur5, d["q"], pose, task=task)).max() == d["task_residual"]
    if len(dofs) == 6:  # 6 dofs from this start: the known q itself
        assert_same_root(ur5, np.array(d["q"]), Q, pose, task)
    code, out, _ = run(capsys, "ik", "ur5", "--frame", "tool0", "--pose", _pose(pose))
    assert code == 0 and "no loops, task to" in out and "iterations" in out


def test_ik_errors(capsys):
    code, _, err = run(capsys, "ik", "ur5", "--frame", "tool0", "--pose", "2 0 0")
    assert code == 2 and "no convergence" in err and "task residual" in err
    code, _, err = run(capsys, "ik", "ur5", "--frame", "tool0", "--pose", "0.4 0 0.3 1")
    assert code == 2 and "3 values (x y z) or 6" in err
    code, _, err = run(capsys, "ik", "ur5", "--frame", "nope", "--pose", "0.4 0 0.3")
    assert code == 2 and "unknown frame 'nope'" in err and "tool0" in err
    code, _, err = run(capsys, "ik", "ur5", "--pose", "0.4 0 0.3")
    assert code == 2 and "--frame" in err


def test_frame_overrides_the_task_of_a_pkm(capsys):
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    ref = pp.solve_ik(robot, [0.05, -0.02, -0.55, 0.3])
    pose = task_values(robot, ref.q, Task("platform", TASK_DOFS[:3]))
    argv = ("ik", "schoenflies_3t1r", "--frame", "platform", "--pose", _pose(pose), "--json")
    code, out, _ = run(capsys, *argv)
    d = json.loads(out)
    assert code == 0 and d["task"] == {"frame": "platform", "dofs": ["x", "y", "z"]}
    r = ik_floor(robot, d["q"])  # polished to the IKP's round-off floor
    assert d["closure_residual"] <= r and d["task_residual"] <= r


def test_map_cells_are_the_modes_at_the_ik_solution(capsys, tmp_path, ur5, layout):
    npz = tmp_path / "m.npz"
    argv = ("map", "ur5", "--frame", "tool0", "--step", "0.2", "--bounds", BOUNDS)
    code, out, _ = run(capsys, *argv, "--npz", str(npz), "--json", "--no-progress")
    assert code == 0
    d = json.loads(out)
    assert d["task"]["frame"] == "tool0" and d["dofs"] == list(TASK_DOFS)
    assert d["shape"] == [3, 4, 3] and 0 < d["n_reachable"] < d["n_cells"]
    home = task_values(ur5, ur5.q0, TOOL)
    assert d["fixed"] == {k: float(v) for k, v in zip(("rx", "ry", "rz"), home[3:])}
    z = np.load(npz)
    targets, f = z["targets"], z["frequencies"]
    assert np.all(targets[:, 3:] == home[3:])  # constant orientation: the home pose's
    reach = np.flatnonzero(z["reachable"])
    for i in reach:  # each cell: IKP from home along the straight path, model, modes
        q = path_start(ur5, targets[i], ur5.q0, 0.2, 1e-12, TOOL)
        ik = pp.solve_ik(ur5, targets[i], q0=q, task=TOOL)
        # both polished to the IKP's round-off floor (the same solve, its last bits aside)
        r = ik_floor(ur5, ik.q)
        assert z["task_residual"][i] <= r and ik.task_residual <= r
        md = pp.compute_modes(pp.build_model(layout, ik.q), 3)
        # the same cell solved again: the eigen round-off of both (half w2_roundoff each)
        b = w2_roundoff(md) * md.frequencies_hz
        np.testing.assert_array_less(np.abs(f[i] - md.frequencies_hz), b)
    # the mean of the same numbers in another order: <= n eps relative (positive terms)
    rel = reach.size * EPS
    assert d["omega1_hz"] == pytest.approx(np.mean(f[reach, 0]), rel=rel, abs=0)
    code, out, _ = run(capsys, *argv, "--no-progress")
    assert code == 0 and "map of tool0" in out and "Omega_1" in out


def test_map_needs_a_task(capsys):
    code, _, err = run(capsys, "map", "ur5", "--step", "0.2", "--no-progress")
    assert code == 2 and "--frame" in err


@pytest.fixture(scope="module")
def serial_map(layout):
    return frequency_map(layout, step=0.2, bounds=BOX, task=TOOL, progress=False)


def _same(a, b):
    for k in ("frequencies", "platform_mode", "loop_residual", "task_residual", "targets"):
        assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k
    assert np.array_equal(a.reachable, b.reachable) and a.fixed == b.fixed


def test_api_serial_process_and_dask_maps_are_bitwise_equal(layout, serial_map):
    assert serial_map.options.task == TOOL and 0 < serial_map.reachable.sum()
    procs = frequency_map(
        layout, step=0.2, bounds=BOX, task=TOOL, progress=False, executor="processes", workers=2
    )
    _same(procs, serial_map)
    pytest.importorskip("dask.distributed")
    dask = frequency_map(
        layout, step=0.2, bounds=BOX, task=TOOL, progress=False, executor="dask", workers=2
    )
    _same(dask, serial_map)


def test_task_in_the_options(layout, serial_map):
    opts = MapOptions(task=TOOL)
    _same(frequency_map(layout, step=0.2, bounds=BOX, options=opts, progress=False), serial_map)
    with pytest.raises(pp.OptionError, match="differs"):
        frequency_map(
            layout, step=0.2, bounds=BOX, options=opts, task=Task("wrist_3_link", TASK_DOFS)
        )
    with pytest.raises(pp.OptionError, match="Task"):
        MapOptions(task="tool0")
    with pytest.raises(pp.OptionError, match="no task"):
        frequency_map(layout, step=0.2, bounds=BOX, progress=False)


def test_default_box_of_a_serial_arm(layout):
    fmap = frequency_map(layout, step=0.3, task=TOOL, progress=False)
    assert set(fmap.axes) == {"x", "y", "z"} and fmap.reachable.sum() > 1


def test_serial_arm_rows_keep_the_straight_paths_from_home():
    """A 6R arm's IKP has several branches: continuation over the plane through home would
    reach cells on other branches than the straight paths do, so serial arms get no row seeds
    (every row starts from home) while a closed mechanism does."""
    from pkm_pin.sweep.grid import make_grid, rows_of
    from pkm_pin.sweep.row_starts import map_row_starts

    ur5 = pp.load_robot("ur5", geometry=False)
    bounds = {"x": (0.2, 0.8), "y": (-0.4, 0.4), "z": (-0.2, 0.4)}
    axes, _, targets = make_grid(ur5, 0.2, bounds, task=TOOL)
    rows = rows_of(targets, tuple(len(a) for a in axes.values()))
    assert map_row_starts(ur5, axes, targets, rows, ur5.q0, 0.2, 1e-12, TOOL) == [None] * len(rows)
    pkm = pp.load_robot("five_bar", geometry=False)
    axes, _, targets = make_grid(pkm, 0.05, {"x": (-0.1, 0.1), "y": (0.15, 0.35)})
    rows = rows_of(targets, tuple(len(a) for a in axes.values()))
    task = pkm.task
    starts = map_row_starts(pkm, axes, targets, rows, pkm.q0, 0.05, 1e-12, task)
    assert any(s is not None for s in starts)


def test_map_and_modes_use_the_same_embedded_defaults(capsys):
    """Without --spec, `map` builds the same model as `modes` (tubes sized from the collision
    geometry, said on stderr): the cell at the home pose has the home pose's frequencies. (The
    map used to load the robot without geometry: L/8 tubes, f1 3.7 Hz instead of 56.) The
    UR5's home q = 0 is a wrist singularity: the IKP's solution at the home cell is another
    point of the self-motion there, 5e-5 away in f1; hence 1e-3, against a factor 15."""
    ur5 = pp.load_robot("ur5", geometry=False)
    home = task_values(ur5, ur5.q0, TOOL)
    b = " ".join(f"{home[i] - 0.15:.6f} {home[i] + 0.15:.6f}" for i in range(3))
    argv = ("map", "ur5", "--frame", "tool0", "--step", "0.1", "--bounds", b)
    code, out, err = run(capsys, *argv, "--json", "--no-progress")
    assert code == 0 and "embedded default spec" in err
    d = json.loads(out)
    t = np.array(d["targets"])
    i = int(np.argmin(np.abs(t[:, :3] - home[:3]).max(axis=1)))
    # the grid's centre is home, to the 6 decimals the bounds are written with (5e-7 m)
    assert np.abs(t[i, :3] - home[:3]).max() <= 5e-7
    code, out, _ = run(capsys, "modes", "ur5", "--count", "1", "--json")
    f_home = json.loads(out)["frequencies_hz"][0]
    assert f_home > 50  # the mesh-sized tubes (56.2 Hz), not the L/8 fallback
    # a threshold between the self-motion's 5e-5 and the factor 15 of the wrong model
    assert d["f1_hz"][i] == pytest.approx(f_home, rel=1e-3, abs=0)
