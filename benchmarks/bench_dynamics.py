"""Time of an elastic response along a motion, with a per-stage breakdown.

Run: ``python benchmarks/bench_dynamics.py [--repeat N] [--json]``. Cases (the
speed work's targets): the UR5 steel frame (tubes 60 x 4 mm, 4 elements per link, joints
locked), a 0.6 s joint-space quintic plus 0.4 s of settling at dt = 1 ms (target <= 3 s on one
core), and the shipped Schoenflies 3T1R, a 0.3 s task-space quintic at dt = 1 ms (target <= 15
s). Times are
medians over N runs, with one BLAS thread; the breakdown is the response's own timing (model
rebuild, loads, integration with the damping modes, outputs) plus the trajectory (IKP) and the
rigid inverse dynamics.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pkm_pin as pp  # noqa: E402
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec  # noqa: E402
from pkm_pin.spec.materials import MATERIALS  # noqa: E402
from pkm_pin.spec.resolve import resolve_spec  # noqa: E402
from pkm_pin.spec.sections import Tube  # noqa: E402
from pkm_pin.sweep.workspace import home_target  # noqa: E402


def ur5_case():
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(material=MATERIALS["steel"], section=Tube(0.06, 0.004), elements=4),
        links={"wrist_3_link": {"tip": "tool0"}, "base_link": {"flexible": False}},
    )
    layout = pp.build_layout(robot, spec)
    q0, q1 = [0, -1.2, 1.5, 0, 0.7, 0], [1.2, -0.8, 1.1, 0, 0.7, 0]

    def motion():
        return pp.quintic(robot, q0, q1, 0.6, dt=1e-3, settle=0.4)

    return "ur5 steel frame, 0.6 s + 0.4 s settle, dt 1 ms", layout, motion, "tool0"


def pkm_case():
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    layout = pp.build_layout(robot, resolve_spec(robot))
    x0 = home_target(robot)
    x1 = x0 + np.array([0.15, 0.1, 0.05, 0.4])

    def motion():
        return pp.quintic_task(robot, x0, x1, 0.3, dt=1e-3)

    return "schoenflies_3t1r, 0.3 s task-space quintic, dt 1 ms", layout, motion, "platform"


def run(case, repeat):
    name, layout, motion, frame = case
    rows = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        traj = motion()
        t1 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            resp = pp.elastic_response(layout, traj, frame=frame)
        t2 = time.perf_counter()
        rows.append(
            {
                "trajectory": t1 - t0,
                "response": t2 - t1,
                **resp.timing,
                "total": t2 - t0,
                "samples": traj.t.size,
            }
        )
    med = {k: float(np.median([r[k] for r in rows])) for k in rows[0]}
    med["per_sample_ms"] = 1e3 * med["response"] / med["samples"]
    return {"case": name, "median_s": med}


def run_cases(run, doc, argv=None, repeat=3):
    """Parse ``--repeat N --json``, run ``run(case, N)`` on both cases; the results, or None
    when they were printed as JSON."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=repeat)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = [run(c(), args.repeat) for c in (ur5_case, pkm_case)]
    if args.json:
        print(json.dumps(out, indent=2))
        return None
    return out


def main(argv=None):
    out = run_cases(run, __doc__, argv)
    for r in out or ():
        m = r["median_s"]
        print(
            f"{r['case']}: {m['total']:.2f} s in all (trajectory {m['trajectory']:.2f} s, "
            f"response {m['response']:.2f} s = {m['per_sample_ms']:.2f} ms per sample: model "
            f"{m['model']:.2f}, loads {m['loads']:.2f}, integration {m['integration']:.2f}, "
            f"outputs {m['outputs']:.2f} s)"
        )


if __name__ == "__main__":
    main()
