"""``pkm-pin modes``, ``static``, ``compliance``, ``robots`` and ``--help`` (pkm_pin.cli.elastic),
run in-process through ``main(argv)``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, roundoff

import pkm_pin as pp
from pkm_pin.cli import main

ROOT = Path(__file__).resolve().parent.parent
Q = "0 -1.2 1.5 0 0.7 0"
WRENCH = "0 0 -100 0 0 0"
SPEC = """
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[defaults]
flexible = true
material = "steel"
section = { shape = "tube", outer_diameter = 0.06, thickness = 0.004 }
elements = 4
mass = "material"
[links.wrist_3_link]
tip = "tool0"
[joints]
default = "locked"
[joints.elbow_joint]
state = "elastic"
stiffness = 2e5
"""
TIP_MASS = """
[[masses]]
frame = "tool0"
mass = 0.5
inertia = [1e-3, 1e-3, 1e-3]
"""


def run(capsys, *argv):
    """Run the CLI in-process; return (status, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.fixture(scope="module")
def spec_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("specs")
    plain, heavy = folder / "arm.toml", folder / "arm_tip_mass.toml"
    plain.write_text(SPEC)
    heavy.write_text(SPEC + TIP_MASS)
    return plain, heavy


@pytest.fixture(scope="module")
def api_model(spec_files):
    robot = pp.load_robot("ur5", geometry=False)
    layout = pp.build_layout(robot, pp.load_spec(spec_files[0]))
    return pp.build_model(layout, [float(v) for v in Q.split()])


# ------------------------------------------------------------------------------------ help
def test_help_subprocess():
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    r = subprocess.run(
        [sys.executable, "-m", "pkm_pin", "--help"],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    for word in ("modes", "static", "compliance", "robots", "Hz", "N m", "rad"):
        assert word in r.stdout


@pytest.mark.parametrize(
    "command, words",
    [
        ("modes", ["--count", "--spec", "--q", "--mass", "--condensation", "--json", "Hz"]),
        ("static", ["--frame", "--wrench", "N m", "rad", "world"]),
        ("compliance", ["--frame", "m/N", "rad/(N m)"]),
        ("robots", ["--json"]),
    ],
)
def test_subcommand_help(capsys, command, words):
    code, out, _ = run(capsys, command, "--help")
    assert code == 0
    for word in words:
        assert word in out


def test_usage_errors_exit_2(capsys):
    assert run(capsys)[0] == 2
    assert run(capsys, "modes")[0] == 2
    assert run(capsys, "fly", "ur5")[0] == 2
    code, _, err = run(capsys, "modes", "ur5", "--count", "0")
    assert code == 2 and "--count" in err
    code, _, err = run(capsys, "modes", "ur5", "--mass", "heavy")
    assert code == 2 and "consistent" in err


# ---------------------------------------------------------------------------------- robots
def test_robots(capsys):
    code, out, _ = run(capsys, "robots")
    rows = out.splitlines()[1:-1]  # a header, a row per robot, a closing line
    assert code == 0 and [r.split()[0] for r in rows] == pp.available_robots()
    ur5 = next(r.split() for r in rows if r.split()[0] == "ur5")
    assert ur5[1:] == ["6", "fixed", "no"]
    assert list(run_json(capsys, "robots")) == pp.available_robots()


# ----------------------------------------------------------------------------------- modes
def test_modes_default_spec_text(capsys):
    code, out, err = run(capsys, "modes", "ur5", "--count", "3")
    assert code == 0
    assert "embedded default" in err and "note" in err
    rows = [line.split() for line in out.splitlines()]
    rows = [r for r in rows if len(r) == 2 and r[0].isdigit()]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    # the printed values (4 decimals) are the API's frequencies (the same computation): off
    # by the print's rounding, half a unit of the 4th decimal (5e-5 Hz, plus the parse's ulp)
    robot = pp.load_robot("ur5", geometry=True)
    api = pp.compute_modes(pp.build_model(pp.build_layout(robot, pp.default_spec(robot))), 3)
    np.testing.assert_allclose(
        [float(r[1]) for r in rows], api.frequencies_hz, rtol=0, atol=5.01e-5
    )
    assert "Hz" in out and "ur5" in out


def test_modes_default_spec_json_equals_api(capsys):
    d = run_json(capsys, "modes", "ur5", "--count", "4")
    robot = pp.load_robot("ur5", geometry=True)
    model = pp.build_model(pp.build_layout(robot, pp.default_spec(robot)))
    api = pp.compute_modes(model, 4)
    assert d["spec"] == "embedded defaults" and d["robot"] == "ur5" and d["n_zero"] == api.n_zero
    assert d["q"] == list(robot.q0) and d["n_dofs"] == model.n_dofs
    # exact: JSON floats round-trip and the CLI runs the same calls on the same inputs in this
    # process (load_layout, build_model, compute_modes): bitwise the same numbers
    np.testing.assert_array_equal(d["frequencies_hz"], api.frequencies_hz)


def test_modes_spec_json_equals_api(capsys, spec_files, api_model):
    d = run_json(capsys, "modes", "ur5", "--spec", spec_files[0], "--q", Q, "--count", 10)
    for key in ("robot", "q", "n_dofs", "frequencies_hz", "n_zero", "mass", "condensation", "spec"):
        assert key in d
    assert d["q"] == [0, -1.2, 1.5, 0, 0.7, 0] and d["spec"] == str(spec_files[0])
    assert (d["mass"], d["condensation"]) == ("consistent", "cammarata")
    assert d["n_dofs"] == api_model.n_dofs and len(d["frequencies_hz"]) == 10
    # exact: the same calls on the same inputs (see test_modes_default_spec_json_equals_api)
    np.testing.assert_array_equal(
        d["frequencies_hz"], pp.compute_modes(api_model, 10).frequencies_hz
    )


def test_modes_spec_is_honoured(capsys, spec_files, tmp_path):
    plain = run_json(capsys, "modes", "ur5", "--spec", spec_files[0], "--count", 2)
    code, _, err = run(capsys, "modes", "ur5", "--spec", spec_files[0], "--count", 2, "--json")
    assert code == 0 and "embedded" not in err  # no note with a spec
    heavy = run_json(capsys, "modes", "ur5", "--spec", spec_files[1], "--count", 2)
    assert heavy["frequencies_hz"][0] < plain["frequencies_hz"][0]  # tip mass lowers f1
    stiff = tmp_path / "stiff.toml"
    stiff.write_text(SPEC.replace("stiffness = 2e5", "stiffness = 2e7"))
    stiffer = run_json(capsys, "modes", "ur5", "--spec", stiff, "--count", 2)
    assert stiffer["frequencies_hz"][0] > plain["frequencies_hz"][0]  # elastic elbow is used


def test_modes_mass_and_condensation(capsys, spec_files, api_model):
    d = run_json(
        capsys,
        "modes",
        "ur5",
        "--spec",
        spec_files[0],
        "--q",
        Q,
        "--count",
        3,
        "--mass",
        "lumped",
        "--condensation",
        "none",
    )
    assert (d["mass"], d["condensation"]) == ("lumped", "none")
    model = pp.build_model(api_model.layout, api_model.q, mass="lumped", condensation="none")
    assert d["n_dofs"] == model.n_dofs
    # exact: the same calls on the same inputs (see test_modes_default_spec_json_equals_api)
    np.testing.assert_array_equal(d["frequencies_hz"], pp.compute_modes(model, 3).frequencies_hz)


def test_q_separators(capsys, spec_files):
    ref = run_json(capsys, "modes", "ur5", "--spec", spec_files[0], "--q", Q, "--count", 2)
    commas = run_json(
        capsys, "modes", "ur5", "--spec", spec_files[0], "--q", Q.replace(" ", ","), "--count", 2
    )
    assert commas["frequencies_hz"] == ref["frequencies_hz"]
    neg = run_json(
        capsys, "modes", "ur5", "--spec", spec_files[0], "--q", "-1,0,0,0,0,0", "--count", 1
    )
    assert neg["q"] == [-1, 0, 0, 0, 0, 0]


# --------------------------------------------------------------------- static, compliance
def test_static_json_equals_api(capsys, spec_files, api_model):
    d = run_json(
        capsys,
        "static",
        "ur5",
        "--spec",
        spec_files[0],
        "--q",
        Q,
        "--frame",
        "tool0",
        "--wrench",
        WRENCH,
    )
    for key in ("robot", "q", "frame", "wrench", "displacement", "n_dofs"):
        assert key in d
    assert d["frame"] == "tool0" and d["wrench"] == [0, 0, -100, 0, 0, 0]
    w = np.array([0, 0, -100, 0, 0, 0], float)
    api = pp.static_deflection(api_model, [("tool0", w)])
    u = api.displacement("tool0")
    # exact: the same calls on the same inputs (see test_modes_default_spec_json_equals_api)
    np.testing.assert_array_equal(d["displacement"], u)
    assert d["displacement"][2] < 0  # pushed down, moves down
    # strain energy = work of the load / 2 (Clapeyron): f^T x / 2 (raw loads f = B^T w) against
    # w^T (B x) / 2, two orders of sums of 6 products each, within 7 eps |w|^T |B| |x|
    B = api_model.frame_map("tool0")
    scale = np.abs(w) @ np.asarray(abs(B) @ np.abs(api.x)).ravel()
    work = 0.5 * np.dot(w, u)
    assert d["energy_j"] == pytest.approx(work, rel=14 * EPS * scale / abs(2 * work), abs=0)


def test_static_text(capsys, spec_files, api_model):
    code, out, _ = run(
        capsys, "static", "ur5", "--spec", spec_files[0], "--frame", "tool0", "--wrench", WRENCH
    )
    assert code == 0
    # no --q: the robot's q0; the printed values (7 significant digits) are the API's (the same
    # computation): off by the print's rounding, half a unit of the 7th digit (5e-7 relative)
    model = pp.build_model(api_model.layout, api_model.layout.robot.q0)
    u = pp.static_deflection(model, [("tool0", [0, 0, -100, 0, 0, 0])]).displacement("tool0")
    printed = []
    for label, unit in zip(("ux", "uy", "uz", "rx", "ry", "rz"), (" m",) * 3 + (" rad",) * 3):
        line = next(x for x in out.splitlines() if x.split()[:1] == [label])
        assert line.endswith(unit), line
        printed.append(float(line.split()[1]))
    np.testing.assert_allclose(printed, u, rtol=5.01e-7, atol=0)
    energy = next(x for x in out.splitlines() if "strain energy" in x).split()[2]
    # W = F . u / 2: the print's rounding (the sums' round-off, ~1e-15, is far below)
    assert float(energy) == pytest.approx(0.5 * 100 * -u[2], rel=5.01e-7, abs=0)


def test_compliance(capsys, spec_files, api_model):
    d = run_json(capsys, "compliance", "ur5", "--spec", spec_files[0], "--q", Q, "--frame", "tool0")
    C = np.array(d["compliance"])
    assert C.shape == (6, 6) and d["frame"] == "tool0" and "units" in d
    assert np.array_equal(C, C.T)  # symmetrised (Maxwell-Betti): (C + C^T) / 2, exact
    assert np.all(np.linalg.eigvalsh(C) > 0)  # physics: lambda_min / lambda_max ~ 1e-2 here
    u = pp.static_deflection(api_model, [("tool0", [0, 0, -100, 0, 0, 0])]).displacement("tool0")
    # one column of C is the deflection under that load: the same factors of K, but C is the
    # symmetrised mean of solves, each within the solve's round-off 10 eps cond(K_s) (~4e-8)
    tol = roundoff(api_model.K) * np.abs(u).max()
    np.testing.assert_allclose(C @ [0, 0, -100, 0, 0, 0], u, rtol=0, atol=tol)
    code, out, _ = run(capsys, "compliance", "ur5", "--spec", spec_files[0], "--frame", "tool0")
    assert code == 0 and "m/N" in out
    # the printed table (5 significant digits, no --q: at q0) is the API's compliance (the same
    # computation): off by the print's rounding, half a unit of the 5th digit (5e-5 relative)
    labels = ["ux", "uy", "uz", "rx", "ry", "rz"]
    rows = [x.split() for x in out.splitlines() if x.split()[:1] and x.split()[0] in labels]
    assert [r[0] for r in rows] == labels
    model = pp.build_model(api_model.layout, api_model.layout.robot.q0)
    C0 = pp.cartesian_compliance(model, "tool0")
    np.testing.assert_allclose(np.array([r[1:] for r in rows], float), C0, rtol=5.01e-5, atol=0)


# ---------------------------------------------------------------------------------- errors
def _error(capsys, *argv):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and "Traceback" not in err
    return err


def test_unknown_robot(capsys):
    err = _error(capsys, "modes", "no_such_robot", "--json")
    assert err.startswith("pkm-pin: error:") and "no_such_robot" in err
    assert "ur5" in err and "panda" in err


@pytest.mark.parametrize("command", ["static", "compliance"])
def test_unknown_frame(capsys, spec_files, command):
    extra = ["--wrench", WRENCH] if command == "static" else []
    err = _error(capsys, command, "ur5", "--spec", spec_files[0], "--frame", "tool9", *extra)
    assert "pkm-pin: error:" in err and "tool9" in err and "tool0" in err and "wrist_3_link" in err


@pytest.mark.parametrize("q", ["0 0", "0 0 0 0 0 0 0"])
def test_wrong_q_length(capsys, spec_files, q):
    err = _error(capsys, "modes", "ur5", "--spec", spec_files[0], "--q", q, "--json")
    assert "pkm-pin: error:" in err and "6" in err


@pytest.mark.parametrize("q", ["a b c", "", "0 0 0 nan 0 0"])
def test_bad_q_numbers(capsys, q):
    err = _error(capsys, "modes", "ur5", "--q", q)
    assert "--q" in err


@pytest.mark.parametrize(
    "wrench", ["0 0 -100 0 0", "0 0 -100 0 0 0 0", "x 0 0 0 0 0", "0 0 inf 0 0 0"]
)
def test_bad_wrench(capsys, spec_files, wrench):
    err = _error(
        capsys,
        "static",
        "ur5",
        "--spec",
        spec_files[0],
        "--frame",
        "tool0",
        "--wrench",
        wrench,
        "--json",
    )
    assert "--wrench" in err


def test_missing_frame_or_wrench(capsys):
    assert "--frame" in _error(capsys, "static", "ur5", "--wrench", WRENCH)
    assert "--wrench" in _error(capsys, "static", "ur5", "--frame", "tool0")
    assert "--frame" in _error(capsys, "compliance", "ur5")


def test_bad_spec(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[defaults]\nthickness = 3\n")
    err = _error(capsys, "modes", "ur5", "--spec", bad)
    assert err.startswith("pkm-pin: error:") and "thickness" in err
    bad.write_text("[links.no_such_link]\nflexible = false\n")
    assert "no_such_link" in _error(capsys, "modes", "ur5", "--spec", bad)
    assert "cannot read" in _error(capsys, "modes", "ur5", "--spec", tmp_path / "missing.toml")


def test_mechanism(capsys, tmp_path):
    mech = tmp_path / "passive.toml"
    mech.write_text('[joints]\ndefault = "passive"\n')
    d = run_json(capsys, "modes", "ur5", "--spec", mech, "--count", 8)
    # far from the zero-mode threshold: the six zero w^2 <= 3e-5 of it, the 7th 2e5 above it;
    # zero modes are reported as exactly 0
    assert d["n_zero"] == 6 and d["frequencies_hz"][:6] == [0.0] * 6
    err = _error(capsys, "static", "ur5", "--spec", mech, "--frame", "tool0", "--wrench", WRENCH)
    assert "mechanism" in err
