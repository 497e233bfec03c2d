"""Speed of the 3T1R workspace map: serial against another tree, or serial against parallel.

Run: ``python benchmarks/bench_map.py [--step 0.05] [--repeat 2] [--against DIR] [--json]``.
Each run is a fresh process pinned to one core with one BLAS thread that maps the shipped
``schoenflies_3t1r`` (shipped spec, 3 modes per cell) serially. With ``--against DIR`` (a
checkout of an older commit, e.g. ``git worktree add /tmp/old <commit>``) the two trees run
alternately (in reversed order on odd repetitions: :func:`in_turn`) and the report gives the
median cells per second of each, their ratio, and how far the two maps differ: reachable and
singular flags, and the largest relative frequency difference on the cells not flagged
near-singular.

Parallel sweeps: ``python benchmarks/bench_map.py --workers 2 --executor processes [dask]``
runs, alternately in one session (in turn, as above), the serial map and the map on ``N`` local
worker processes
(``process``/``processes``: a process pool; ``dask``: a local Dask cluster of processes with one
thread each), each a fresh process on cores ``0..N-1``. No BLAS thread variable is set for these
runs: the package gives every worker process one BLAS thread by itself. The report gives, per
executor, the median wall time and CPU time (the process and all its workers, start-up
included), cells per wall second, CPU ms per cell, the speed-up over serial (wall) and the CPU
ratio to serial, and whether the map is bitwise the serial one; with both executors, Dask's
CPU over the pool's (ratio of the medians, and the median of each repetition's ratio).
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
import contextlib, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import pkm_pin as pp
from pkm_pin.spec.resolve import resolve_spec
executor, workers = (sys.argv[4], int(sys.argv[5])) if len(sys.argv) > 4 else ("serial", None)


def cpu():
    import resource  # the process and its workers (waited for when the pool closes)

    a, b = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    t = a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime
    try:  # processes still alive (a fork server) and the workers they waited for
        import psutil
    except ImportError:
        return t
    for p in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            c = p.cpu_times()
            t += c.user + c.system + c.children_user + c.children_system
    return t


if __name__ == "__main__":  # not in spawned workers, which import this file again
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    layout = pp.build_layout(robot, resolve_spec(robot))
    c, t = cpu(), time.perf_counter()
    fm = pp.frequency_map(layout, step=float(sys.argv[2]), executor=executor, workers=workers)
    dt, dc = time.perf_counter() - t, cpu() - c
    np.savez(sys.argv[3], seconds=dt, cpu=dc, frequencies=fm.frequencies,
             reachable=fm.reachable, singular=fm.singular, computed=fm.computed)
"""
#: the core a serial run is pinned to (``--cpu``)
SERIAL_CPU = 0
EXECUTOR_NAMES = {"process": "processes", "processes": "processes", "dask": "dask"}


def run(tree: Path, step: float, out: Path, executor="serial", workers=None) -> dict:
    """One map in a fresh process (``executor`` with ``workers``: on cores 0..workers-1, the
    BLAS thread counts left to the package; serial: core 0, one BLAS thread)."""
    blas = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    env = {k: v for k, v in os.environ.items() if not (workers and k in blas)}
    env |= {} if workers else dict.fromkeys(blas, "1")
    env["TQDM_DISABLE"] = "1"
    script = Path(out).with_suffix(".py")  # a file: spawned workers re-import the main module
    script.write_text(_CHILD)
    cmd = [sys.executable, str(script), str(tree), str(step), str(out)]
    cmd += [executor, str(workers)] if workers else []
    if hasattr(os, "sched_setaffinity"):
        cmd = ["taskset", "-c", f"0-{workers - 1}" if workers else str(SERIAL_CPU), *cmd]
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    with np.load(out) as d:
        return {k: d[k] for k in d.files}


def in_turn(items: list, i: int) -> list:
    """The runs of repetition ``i``: in order, reversed on odd repetitions (ABBA), so that no
    tree or executor is always the one run first after another's (a tree timed against an
    identical copy of itself, always first, measured 0.97x)."""
    return items if i % 2 == 0 else items[::-1]


def bitwise(a: dict, b: dict) -> bool:
    """The two maps are bitwise equal (frequencies, flags, computed cells)."""
    keys = ("frequencies", "reachable", "singular", "computed")
    return all(np.array_equal(a[k], b[k], equal_nan=True) for k in keys)


def parallel(args) -> dict:
    """Serial and each executor alternately, ``args.repeat`` times; medians and ratios."""
    modes = ["serial", *dict.fromkeys(EXECUTOR_NAMES[e] for e in args.executor)]
    wall: dict[str, list[float]] = {m: [] for m in modes}
    cpu: dict[str, list[float]] = {m: [] for m in modes}
    last: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for m in in_turn(modes, i):
                # serial on the same cores as the parallel runs: one process, one BLAS thread
                ex, w = ("serial", args.workers) if m == "serial" else (m, args.workers)
                last[m] = run(HERE, args.step, Path(tmp) / f"{m}{i}.npz", ex, w)
                wall[m].append(float(last[m]["seconds"]))
                cpu[m].append(float(last[m]["cpu"]))
    cells = int(last["serial"]["computed"].sum())
    med = {m: (statistics.median(wall[m]), statistics.median(cpu[m])) for m in modes}
    return {
        "cells": cells,
        "step": args.step,
        "workers": args.workers,
        "wall_s": wall,
        "cpu_s": cpu,
        "cells_per_s": {m: cells / med[m][0] for m in modes},
        "cpu_ms_per_cell": {m: 1000 * med[m][1] / cells for m in modes},
        "speedup_wall": {m: med["serial"][0] / med[m][0] for m in modes[1:]},
        "cpu_ratio": {m: med[m][1] / med["serial"][1] for m in modes[1:]},
        "bitwise_equal_serial": {m: bitwise(last[m], last["serial"]) for m in modes[1:]},
    } | (dask_against_pool(cpu) if {"processes", "dask"} <= set(modes) else {})


def dask_against_pool(cpu: dict) -> dict:
    """Dask's CPU over the process pool's: ratio of the medians, and the median of each
    repetition's ratio (the two run back to back: least moved by the host's slow periods)."""
    paired = [d / p for d, p in zip(cpu["dask"], cpu["processes"])]
    return {
        "dask_cpu_over_pool": statistics.median(cpu["dask"]) / statistics.median(cpu["processes"]),
        "dask_cpu_over_pool_paired": statistics.median(paired),
    }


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
    ap.add_argument("--workers", type=int, help="parallel mode: serial against N workers")
    ap.add_argument(
        "--executor",
        nargs="+",
        choices=sorted(EXECUTOR_NAMES),
        default=["processes"],
        help="with --workers: process (pool) and/or dask (local cluster)",
    )
    ap.add_argument("--cpu", type=int, default=0, help="core of the serial runs (default 0)")
    args = ap.parse_args(argv)
    global SERIAL_CPU
    SERIAL_CPU = args.cpu
    if args.workers:
        report = parallel(args)
        if args.json:
            print(json.dumps(report, indent=2))
            return
        print(f"{report['cells']} cells, step {args.step} m, {args.workers} workers")
        for m in report["cells_per_s"]:
            runs = ", ".join(
                f"{w:.1f}/{c:.1f}" for w, c in zip(report["wall_s"][m], report["cpu_s"][m])
            )
            line = f"{m:10s} {report['cells_per_s'][m]:6.1f} cells/s, "
            line += f"{report['cpu_ms_per_cell'][m]:5.1f} CPU ms/cell (wall/CPU s: {runs})"
            if m != "serial":
                line += (
                    f"; x{report['speedup_wall'][m]:.2f} wall, CPU x{report['cpu_ratio'][m]:.2f}"
                    f" of serial, bitwise equal: {report['bitwise_equal_serial'][m]}"
                )
            print(line)
        if "dask_cpu_over_pool" in report:
            print(
                f"dask CPU over the pool's: x{report['dask_cpu_over_pool']:.3f} (medians), "
                f"x{report['dask_cpu_over_pool_paired']:.3f} (median of each repetition's ratio)"
            )
        return
    trees = {"this": HERE} | ({"against": args.against.resolve()} if args.against else {})
    times: dict[str, list[float]] = {k: [] for k in trees}
    last: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for name, tree in in_turn(list(trees.items()), i):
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
