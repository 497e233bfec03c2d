"""Elastic responses of this tree against another checkout's, in turn, in the same run.

Run: ``python benchmarks/bench_dynamics_against.py --against DIR [--repeat 5] [--json]``.
Each repetition times, for each tree in turn (the order reversed on odd repetitions, so that
neither always runs first), in a fresh process with one BLAS thread:

* the response of the two cases of ``bench_dynamics.py`` (each tree's own copy of the script:
  the same cases, its own defaults), per sample;
* the whole command ``pkm-pin dynamics`` on the same cases (process start, imports, the
  trajectory, the response and the printed summary), wall time.

Medians over the repetitions, and this tree's speed-up (the other's time over this one's).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

UR5_SPEC = """[defaults]
material = "steel"
section = { shape = "tube", outer_diameter = 0.06, thickness = 0.004 }
elements = 4
[links.wrist_3_link]
tip = "tool0"
[links.base_link]
flexible = false
"""


def commands(spec: Path, pose: str, to: str) -> dict:
    """The two ``pkm-pin dynamics`` commands (arguments after ``python -m pkm_pin``)."""
    return {
        "ur5": ["dynamics", "ur5", "--spec", str(spec), "--from", "0 -1.2 1.5 0 0.7 0",
                "--to", "1.2 -0.8 1.1 0 0.7 0", "--duration", "0.6", "--settle", "0.4",
                "--frame", "tool0"],
        "schoenflies_3t1r": ["dynamics", "schoenflies_3t1r", "--from-pose", pose,
                             "--to-pose", to, "--duration", "0.3", "--settle", "0",
                             "--frame", "platform"],
    }  # fmt: skip


def env_for(tree: Path) -> dict:
    return os.environ | {"PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
                         "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}  # fmt: skip


def response_times(tree: Path) -> dict:
    """Per-sample response time (ms) of each case, from the tree's own bench_dynamics.py."""
    out = subprocess.run(
        [sys.executable, str(tree / "benchmarks" / "bench_dynamics.py"), "--json",
         "--repeat", "1"],
        env=env_for(tree), capture_output=True, text=True, check=True,
    )  # fmt: skip
    rows = json.loads(out.stdout)
    return {r["case"].split(",")[0].split()[0]: r["median_s"]["per_sample_ms"] for r in rows}


def command_time(tree: Path, argv: list) -> float:
    t0 = time.perf_counter()
    # run in the tree: ``python -m`` puts the working folder first on the path
    subprocess.run([sys.executable, "-m", "pkm_pin", *argv], env=env_for(tree), cwd=tree,
                   capture_output=True, check=True)  # fmt: skip
    return time.perf_counter() - t0


def home_poses() -> tuple[str, str]:
    sys.path.insert(0, str(HERE))
    import pkm_pin as pp
    from pkm_pin.sweep.workspace import home_target

    x0 = home_target(pp.load_robot("schoenflies_3t1r", geometry=False))
    x1 = x0 + np.array([0.15, 0.1, 0.05, 0.4])
    return " ".join(f"{v:.12g}" for v in x0), " ".join(f"{v:.12g}" for v in x1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, required=True, help="the other checkout")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    trees = {"this": HERE, "against": args.against.resolve()}
    pose, to = home_poses()
    samples = {"this": [], "against": []}
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "ur5_frame.toml"
        spec.write_text(UR5_SPEC)
        cmds = commands(spec, pose, to)
        for rep in range(args.repeat):
            order = list(trees) if rep % 2 == 0 else list(trees)[::-1]
            for name in order:
                row = {f"response_ms_per_sample/{k}": v
                       for k, v in response_times(trees[name]).items()}  # fmt: skip
                row |= {f"command_s/{k}": command_time(trees[name], c) for k, c in cmds.items()}
                samples[name].append(row)
    med = {
        name: {k: float(np.median([r[k] for r in rows])) for k in rows[0]}
        for name, rows in samples.items()
    }
    ratio = {k: med["against"][k] / med["this"][k] for k in med["this"]}
    out = {"against": str(trees["against"]), "repeat": args.repeat, "median": med,
           "speedup": ratio}  # fmt: skip
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for k in med["this"]:
        print(f"{k}: this {med['this'][k]:.3f}, against {med['against'][k]:.3f} -> "
              f"{ratio[k]:.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
