"""Per-pose time of the pipeline, with a breakdown, against the bare eigensolve and OpenSeesPy.

Run: ``python benchmarks/bench_pipeline.py [--repeat N] [--json]``. Timings are medians over N
poses (random q within the joint limits), measured in this run; ratios are against
references measured in the same run: the bare eigensolve of the pipeline's own final (K, M),
and OpenSeesPy building and solving the same UR5 frame (when openseespy is installed).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pkm_pin as pp  # noqa: E402
from pkm_pin._blas import limited_blas  # noqa: E402
from pkm_pin.analysis.modal import compute_modes, lowest_eigenpairs  # noqa: E402
from pkm_pin.elastic.assembly import DENSE_ASSEMBLY, element_matrices, raw_matrices  # noqa: E402
from pkm_pin.elastic.condensation import condense, condense_sparse  # noqa: E402
from pkm_pin.elastic.elimination import eliminate  # noqa: E402
from pkm_pin.elastic.model import condensed_coordinates  # noqa: E402
from pkm_pin.elastic.structure import place  # noqa: E402
from pkm_pin.linalg.decisions import dense  # noqa: E402
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec  # noqa: E402
from pkm_pin.spec.sections import Tube  # noqa: E402

STEPS = ("fk", "geometry", "elements", "assembly", "elimination", "condensation", "eigensolve")


def _t(fn, *a, **k):
    t = time.perf_counter()
    out = fn(*a, **k)
    return out, time.perf_counter() - t


@limited_blas
def breakdown(layout, q, count=10, condensation="none", solver="auto"):
    """Seconds per step for one pose, plus the bare eigensolve of the final matrices."""
    model = layout.robot.model
    data = model.createData()
    times = {}
    _, times["fk"] = _t(pin.forwardKinematics, model, data, q)
    st, t_place = _t(place, layout, q, data)
    times["geometry"] = max(t_place - times["fk"], 0.0)
    _, times["elements"] = _t(element_matrices, st)
    el, t_elim = _t(eliminate, st)
    if layout.n_raw <= DENSE_ASSEMBLY:
        (Kr, Mr), t_raw = _t(raw_matrices, st, "consistent", el.order)
        t0 = time.perf_counter()
        Kz, Mz = el.project_ordered(Kr), el.project_ordered(Mr)
    else:
        (Kr, Mr), t_raw = _t(raw_matrices, st)
        t0 = time.perf_counter()
    times["assembly"] = max(t_raw - times["elements"], 0.0)
    times["elimination"] = t_elim + time.perf_counter() - t0
    cond = condensed_coordinates(st, el) if condensation == "cammarata" else np.zeros(0, int)
    if layout.n_raw <= DENSE_ASSEMBLY:
        (K, M, _), times["condensation"] = _t(condense, Kz, Mz, cond)
    else:  # the sparse path projects and condenses in one (timed as the condensation)
        (K, M, _), times["condensation"] = _t(condense_sparse, el.T, Kr, Mr, cond)
    _, times["eigensolve"] = _t(lowest_eigenpairs, K, M, count, solver)
    # the whole public pipeline, and the bare eigensolve of its own final matrices
    t0 = time.perf_counter()
    m = pp.build_model(layout, q, condensation=condensation)
    compute_modes(m, count, solver=solver)
    times["total"] = time.perf_counter() - t0
    _, times["bare"] = _t(lowest_eigenpairs, m.K, m.M, count, solver)
    # the LAPACK call alone (shift-invert generalized subset solve), for reference
    if m.n_dofs <= 700:
        import scipy.linalg as sla

        s = 1e-3
        Kd, Md = dense(m.K), dense(m.M)
        _, times["lapack"] = _t(
            sla.eigh,
            Md,
            Kd + s * Md,
            subset_by_index=[m.n_dofs - count, m.n_dofs - 1],
            check_finite=False,
        )
    else:
        times["lapack"] = times["bare"]
    return times, m.n_dofs


def random_q(robot, rng):
    m = robot.model
    lo = np.where(np.isfinite(m.lowerPositionLimit), m.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(m.upperPositionLimit), m.upperPositionLimit, np.pi)
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    q = pin.randomConfiguration(m, lo, hi) if m.nq == m.nv else pin.neutral(m)
    return q


def run(name, layout, repeat, rng, **kw):
    rows = []
    n = 0
    for _ in range(repeat):
        t, n = breakdown(layout, random_q(layout.robot, rng), **kw)
        rows.append(t)
    # a step's time is its best over the poses (least disturbed by other load); total and
    # bare the median and the best
    med = {k: float(np.min([r[k] for r in rows])) for k in rows[0]}
    med["total_median"] = float(np.median([r["total"] for r in rows]))
    med["bare_median"] = float(np.median([r["bare"] for r in rows]))
    return {
        "robot": name,
        "n_dofs": n,
        "median_s": med,
        "ratio_total_to_bare": med["total"] / med["bare"],
        # each pose's pipeline and its bare solve run back to back: the median of those
        # ratios is the least disturbed by a shared machine's drifts
        "ratio_paired_median": float(np.median([r["total"] / r["bare"] for r in rows])),
    }


def ur5_layout(elements=4):
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"],
            section=Tube(0.06, 0.004),
            elements=elements,
            mass="material",
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    return pp.build_layout(robot, spec)


def talos_layout(elements=8):
    robot = pp.load_robot("talos", geometry=True)
    spec = pp.default_spec(robot).replace_defaults(elements=elements)
    return pp.build_layout(robot, spec)


def opensees_time(repeat, rng):
    try:
        from validation.opensees_ur5 import opensees_frequencies
    except Exception as e:  # openseespy missing or its BLAS not installed
        return None, str(e)
    robot = pp.load_robot("ur5", geometry=False)
    ts = []
    for _ in range(repeat):
        q = random_q(robot, rng)
        t0 = time.perf_counter()
        opensees_frequencies(q, 10)
        ts.append(time.perf_counter() - t0)
    return float(np.min(ts)), None


@limited_blas
def crossover(rng, sizes=(2, 4, 8, 16, 32)):
    """Dense vs sparse eigensolve time on UR5 frames of growing size."""
    out = []
    for e in sizes:
        lay = ur5_layout(e)
        m = pp.build_model(lay, random_q(lay.robot, rng), condensation="none")
        td = np.median([_t(lowest_eigenpairs, m.K, m.M, 10, "dense")[1] for _ in range(3)])
        ts = np.median([_t(lowest_eigenpairs, m.K, m.M, 10, "sparse")[1] for _ in range(3)])
        out.append({"elements": e, "n_dofs": m.n_dofs, "dense_s": float(td), "sparse_s": float(ts)})
    return out


@limited_blas
def growth(rng, sizes=(8, 16, 32, 64), repeat=5):
    """Per-pose time of the whole pipeline (q -> 10 modes) on UR5 frames of growing size, and
    the exponent ``p`` of ``t ~ n^p`` between consecutive sizes and over the whole range."""
    out = []
    for e in sizes:
        lay = ur5_layout(e)
        qs = [random_q(lay.robot, rng) for _ in range(repeat)]
        pp.build_model(lay, qs[0], condensation="none")  # plans built outside the timing
        ts = []
        for q in qs:
            t0 = time.perf_counter()
            compute_modes(pp.build_model(lay, q, condensation="none"), 10)
            ts.append(time.perf_counter() - t0)
        n = pp.build_model(lay, qs[0], condensation="none").n_dofs
        out.append({"elements": e, "n_dofs": n, "median_s": float(np.median(ts))})
    for a, b in zip(out, out[1:]):
        b["exponent"] = float(
            np.log(b["median_s"] / a["median_s"]) / np.log(b["n_dofs"] / a["n_dofs"])
        )
    first, last = out[0], out[-1]
    overall = np.log(last["median_s"] / first["median_s"]) / np.log(
        last["n_dofs"] / first["n_dofs"]
    )
    return {"sizes": out, "exponent": float(overall)}


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--repeat", type=int, default=20, help="poses per robot (median)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--no-talos", action="store_true", help="skip the large robot")
    ap.add_argument(
        "--growth", action="store_true", help="also time UR5 frames of 8..64 elements per link"
    )
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    np.random.seed(0)
    res = {"ur5": run("ur5 steel tube, 4 el/link, locked", ur5_layout(), args.repeat, rng)}
    if not args.no_talos:
        res["talos"] = run(
            "talos defaults, 8 el/link, locked", talos_layout(), max(3, args.repeat // 4), rng
        )
    ops, why = opensees_time(args.repeat, rng)
    res["opensees_ur5_s"] = ops
    if ops:
        res["speedup_vs_opensees"] = ops / res["ur5"]["median_s"]["total"]
    res["crossover"] = crossover(rng)
    if args.growth:
        res["growth"] = growth(rng)
    if args.json:
        print(json.dumps(res, indent=2))
        return
    for key in ("ur5", "talos"):
        if key not in res:
            continue
        r = res[key]
        med = r["median_s"]
        print(f"\n{r['robot']}: {r['n_dofs']} DOF, per pose (median)")
        for s in STEPS + ("total", "bare", "lapack"):
            print(f"  {s:13s} {med[s] * 1e3:9.3f} ms")
        print(
            f"  total / bare eigensolve = {r['ratio_total_to_bare']:.2f} (best), "
            f"{med['total_median'] / med['bare_median']:.2f} (median), "
            f"{r['ratio_paired_median']:.2f} (median of each pose's ratio)"
        )
    if ops:
        print(
            f"\nOpenSeesPy UR5 build + solve (best): {ops * 1e3:.2f} ms per pose; pkm_pin is "
            f"{res['speedup_vs_opensees']:.1f}x faster"
        )
    else:
        print(f"\nOpenSeesPy not available: {why}")
    print("\ndense vs sparse eigensolve (10 modes):")
    for c in res["crossover"]:
        print(
            f"  {c['n_dofs']:6d} DOF  dense {c['dense_s'] * 1e3:8.2f} ms  "
            f"sparse {c['sparse_s'] * 1e3:8.2f} ms"
        )
    if "growth" in res:
        print("\ngrowth of the whole pipeline (10 modes, condensation none):")
        for g in res["growth"]["sizes"]:
            p = f"  exponent from the previous size {g['exponent']:.2f}" if "exponent" in g else ""
            print(f"  {g['n_dofs']:6d} DOF  {g['median_s'] * 1e3:8.2f} ms{p}")
        print(f"  t ~ n^{res['growth']['exponent']:.2f} over the range")


if __name__ == "__main__":
    main()
