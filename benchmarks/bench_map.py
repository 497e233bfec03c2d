"""Serial speed of the 3T1R workspace map, against another tree of the code in the same run.

Run: ``python benchmarks/bench_map.py [--step 0.05] [--repeat 2] [--against DIR] [--json]``.
Each run is a fresh process pinned to one core with one BLAS thread that maps the shipped
``schoenflies_3t1r`` (shipped spec, 3 modes per cell) serially. With ``--against DIR`` (a
checkout of an older commit, e.g. ``git worktree add /tmp/old <commit>``) the two trees run
alternately and the report gives the median cells per second of each, their ratio, and how far
the two maps differ: reachable and singular flags, and the largest relative frequency difference
on the cells not flagged near-singular.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

_CHILD = """
import sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import pkm_pin as pp
from pkm_pin.spec.resolve import resolve_spec
robot = pp.load_robot("schoenflies_3t1r", geometry=False)
layout = pp.build_layout(robot, resolve_spec(robot))
t = time.perf_counter()
fm = pp.frequency_map(layout, step=float(sys.argv[2]))
dt = time.perf_counter() - t
np.savez(sys.argv[3], seconds=dt, frequencies=fm.frequencies, reachable=fm.reachable,
         singular=fm.singular, computed=fm.computed)
"""


def run(tree: Path, step: float, out: Path) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env["TQDM_DISABLE"] = "1"
    cmd = [sys.executable, "-c", _CHILD, str(tree), str(step), str(out)]
    if hasattr(os, "sched_setaffinity"):
        cmd = ["taskset", "-c", "0", *cmd]
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    with np.load(out) as d:
        return {k: d[k] for k in d.files}


def compare(a: dict, b: dict) -> dict:
    fa, fb = a["frequencies"], b["frequencies"]
    ok = np.isfinite(fa) & np.isfinite(fb) & ~a["singular"][:, None]
    rel = np.abs(fa - fb)[ok] / np.abs(fa)[ok]
    return {
        "same_reachable": bool(np.array_equal(a["reachable"], b["reachable"])),
        "same_singular": bool(np.array_equal(a["singular"], b["singular"])),
        "max_rel_frequency_nonsingular": float(rel.max()) if rel.size else 0.0,
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--against", type=Path, help="another checkout to time alternately")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    trees = {"this": HERE} | ({"against": args.against.resolve()} if args.against else {})
    times: dict[str, list[float]] = {k: [] for k in trees}
    last: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for name, tree in trees.items():
                last[name] = run(tree, args.step, Path(tmp) / f"{name}{i}.npz")
                times[name].append(float(last[name]["seconds"]))
    cells = int(last["this"]["computed"].sum())
    report = {
        "cells": cells,
        "step": args.step,
        "seconds": times,
        "cells_per_s": {k: cells / statistics.median(v) for k, v in times.items()},
    }
    if args.against:
        report["speedup"] = statistics.median(times["against"]) / statistics.median(times["this"])
        report["agreement"] = compare(last["against"], last["this"])
    if args.json:
        print(json.dumps(report, indent=2))
        return
    for k, v in report["cells_per_s"].items():
        runs = ", ".join(f"{t:.1f}" for t in times[k])
        print(f"{k:8s} {cells} cells: {v:6.1f} cells/s (runs {runs} s)")
    if args.against:
        print(f"speed-up {report['speedup']:.2f}x; agreement {report['agreement']}")


if __name__ == "__main__":
    main()
