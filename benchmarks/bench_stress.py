"""Cost of issue 24's outputs along a motion: section stresses (``stress=True``) and f1 at
every sample, against the plain linear KED response, on the cases of ``bench_dynamics.py``.

Run: ``python benchmarks/bench_stress.py [--repeat N] [--json]``. Three variants run in turn
(alternating repetitions, medians, one BLAS thread as every response runs): ``ked`` (f1 only
at the samples whose damping modes are solved: the Ritz step between them switched off, as
before issue 24), ``f1`` (today's default: f1 at every sample), ``f1+stress`` and
``geometric`` (``model="ked-geometric"``, with f1). Reported per sample (ms) with the ratio
to ``ked`` measured in the same run.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pkm_pin as pp  # noqa: E402
import pkm_pin.analysis.newmark as newmark  # noqa: E402
from benchmarks.bench_dynamics import run_cases  # noqa: E402

RITZ = newmark._lowest_ritz_value


def _variant(name, layout, traj, frame):
    newmark._lowest_ritz_value = RITZ if name != "ked" else (lambda K, M, V: float("nan"))
    model = "ked-geometric" if name == "geometric" else "ked"
    try:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pp.elastic_response(
                layout,
                traj,
                frame=frame,
                stress=name == "f1+stress",
                options=pp.DynamicsOptions(model=model),
            )
        return time.perf_counter() - t0
    finally:
        newmark._lowest_ritz_value = RITZ


def run(case, repeat):
    name, layout, motion, frame = case
    traj = motion()
    names = ("ked", "f1", "f1+stress", "geometric")
    times = {v: [] for v in names}
    for k in range(repeat):
        for v in names if k % 2 == 0 else names[::-1]:  # alternate the order
            times[v].append(_variant(v, layout, traj, frame))
    n = traj.t.size
    med = {v: 1e3 * float(np.median(t)) / n for v, t in times.items()}
    return {
        "case": name,
        "samples": n,
        "per_sample_ms": med,
        "ratio_to_ked": {v: med[v] / med["ked"] for v in names},
    }


def main(argv=None):
    for r in run_cases(run, __doc__, argv, repeat=5) or ():
        m, q = r["per_sample_ms"], r["ratio_to_ked"]
        print(
            f"{r['case']} ({r['samples']} samples), ms per sample: "
            + ", ".join(f"{v} {m[v]:.3f} ({q[v]:.2f}x)" for v in m)
        )


if __name__ == "__main__":
    main()
