"""Capture the package's results bit for bit, to show that a restructuring changed none.

Run before a change ``python tools/capture_results.py --out before.npz`` and after it
``python tools/capture_results.py --compare before.npz``: every array (default specs as TOML
text, K and M, frequencies, mode shapes, deflections, compliances, two workspace maps, the
elastic response along a UR5 and a 3T1R motion) must be the same to the last bit on the same
machine. Exits 1 and names the arrays that differ. Not a test: the numbers of another CPU differ
in their last bits (docs/architecture.md 8.1).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

import pkm_pin as pp
from pkm_pin.spec.toml_io import spec_to_toml_string
from pkm_pin.sweep.grid import home_target

ROOT = Path(__file__).resolve().parents[1]
#: robots captured with their default spec: serial arms of example-robot-data and the PKMs
ROBOTS = ("ur5", "panda", "kinova", "talos", "schoenflies_3t1r", "five_bar", "delta")


def _model_results(out: dict, name: str) -> None:
    robot = pp.load_robot(name)
    spec = pp.resolve_spec(robot)
    # the text names the file it came from: the same in every checkout
    out[f"{name}/spec"] = np.array(spec_to_toml_string(spec).replace(str(ROOT), "<repository>"))
    layout = pp.build_layout(robot, spec)
    for mass in ("consistent", "lumped"):
        for cond in ("cammarata", "none"):
            m = pp.build_model(layout, mass=mass, condensation=cond)
            key = f"{name}/{mass}/{cond}"
            out[f"{key}/K"] = pp.linalg.dense(m.K)
            out[f"{key}/M"] = pp.linalg.dense(m.M)
            md = pp.compute_modes(m, 6)
            out[f"{key}/f"] = md.frequencies_hz
            out[f"{key}/nodal"] = md.nodal
    m = pp.build_model(layout)
    if pp.compute_modes(m, 1).n_zero:  # a free-floating robot: no statics
        return
    frame = robot.task.frame if getattr(robot, "task", None) else robot.model.frames[-1].name
    out[f"{name}/compliance"] = pp.cartesian_compliance(m, frame)
    d = pp.static_deflection(m, [(frame, [10.0, -20.0, 30.0, 1.0, -2.0, 3.0])])
    out[f"{name}/deflection"] = d.nodal


def _maps(out: dict) -> None:
    for name, bounds in (
        ("five_bar", {"x": (-0.2, 0.2), "y": (0.1, 0.45)}),
        ("schoenflies_3t1r", {"x": (-0.1, 0.1), "y": (-0.1, 0.1), "z": (-0.55, -0.45)}),
    ):
        robot = pp.load_robot(name, geometry=False)
        layout = pp.build_layout(robot, pp.resolve_spec(robot))
        fm = pp.frequency_map(layout, step=0.05, bounds=bounds, progress=False)
        out[f"map/{name}/frequencies"] = fm.frequencies
        out[f"map/{name}/platform_mode"] = fm.platform_mode
        out[f"map/{name}/reachable"] = fm.reachable
        out[f"map/{name}/singular"] = fm.singular


def _dynamics(out: dict) -> None:
    ur5 = pp.load_robot("ur5")
    layout = pp.build_layout(ur5, pp.resolve_spec(ur5))
    q0 = ur5.q0
    traj = pp.quintic(ur5, q0, q0 + 0.5, 0.2, dt=0.002, settle=0.05)
    r = pp.elastic_response(layout, traj, frame="tool0")
    out["dyn/ur5/deviation"] = r.deviation
    out["dyn/ur5/tau"] = r.elastic_torque
    pkm = pp.load_robot("schoenflies_3t1r", geometry=False)
    layout = pp.build_layout(pkm, pp.resolve_spec(pkm))
    x0 = home_target(pkm)
    x1 = x0.copy()
    x1[0] += 0.05
    traj = pp.quintic_task(pkm, x0, x1, 0.1, dt=0.002, settle=0.02)
    r = pp.elastic_response(layout, traj, frame=pkm.task.frame)
    out["dyn/3t1r/deviation"] = r.deviation
    out["dyn/3t1r/tau"] = r.elastic_torque


def capture() -> dict:
    """Every captured array by name."""
    out: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in ROBOTS:
            _model_results(out, name)
        _maps(out)
        _dynamics(out)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="write the captured arrays to this .npz")
    group.add_argument("--compare", help="compare with a capture written by --out")
    args = parser.parse_args(argv)
    now = capture()
    if args.out:
        np.savez_compressed(args.out, **now)
        print(f"{len(now)} arrays written to {args.out}")
        return 0
    with np.load(args.compare) as before:
        keys = set(before.files) | set(now)
        bad = sorted(
            k
            for k in keys
            if k not in now
            or k not in before.files
            or before[k].shape != np.shape(now[k])
            or not np.array_equal(before[k], now[k], equal_nan=before[k].dtype.kind in "fc")
        )
    print(
        "\n".join([*(f"differs: {k}" for k in bad), f"{len(keys) - len(bad)} of {len(keys)} same"])
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
