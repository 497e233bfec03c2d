"""Cost of the analytic design sensitivities against one modes solve.

Run: ``python benchmarks/bench_sensitivity.py [--repeat N] [--json]`` (best under
``taskset -c 0`` with ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1``). For the UR5 steel frame
and the shipped 3T1R, 20 parameters each (section dimensions, E, rho, a joint stiffness), the
derivatives of the 10 lowest frequencies (:func:`pkm_pin.design.sensitivity.
frequency_sensitivity` given the modes) are timed alternately with one modes solve at the same
pose (``build_model`` + ``compute_modes(10)``, what ``pkm-pin modes`` does per pose) and with
the eigensolve alone; medians over N rounds, ratios from this run. Target: derivatives <= 3x
one modes solve.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pkm_pin as pp  # noqa: E402
from pkm_pin.analysis.modal import compute_modes  # noqa: E402
from pkm_pin.design.sensitivity import frequency_sensitivity  # noqa: E402
from pkm_pin.elastic.model import build_model  # noqa: E402
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec  # noqa: E402
from pkm_pin.spec.sections import Tube  # noqa: E402
from pkm_pin.spec.toml_io import load_spec  # noqa: E402

TARGET = 3.0


def ur5_case():
    """UR5 steel tubes 60 x 4 mm, 4 el/link, elastic elbow; 20 parameters."""
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=4, mass="material"
        ),
        links={"wrist_3_link": {"tip": "tool0"}},
        joints={"elbow_joint": JointSpec("elastic", 2e5)},
    )
    lay = pp.build_layout(pp.load_robot("ur5", geometry=False), spec)
    flex = [b.name for b in lay.bodies if b.kind == "flexible"]
    params = [f"links.{n}.section.{k}" for n in flex for k in ("outer_diameter", "thickness")]
    params += [f"links.{n}.material.E" for n in flex]
    params += ["defaults.material.rho", "joints.elbow_joint.stiffness"]
    return lay, np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2]), params[:20]


def pkm_case():
    """The shipped 3T1R at home, one elbow elastic; 20 parameters."""
    spec = load_spec(ROOT / "urdf" / "schoenflies_3t1r.toml").replace_joint(
        "leg2_elbow", JointSpec("elastic", 3e3)
    )
    lay = pp.build_layout(pp.load_robot("schoenflies_3t1r", geometry=False), spec)
    flex = [b.name for b in lay.bodies if b.kind == "flexible"]
    params = [f"links.{n}.section.{k}" for n in flex[:8] for k in ("outer_diameter", "thickness")]
    params += ["defaults.material.E", "defaults.material.rho", "links.leg1_proximal.material.E"]
    params += ["joints.leg2_elbow.stiffness"]
    return lay, lay.robot.q0, params


def _time(fn, *args, **kw):
    t = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t


def run(lay, q, params, repeat: int) -> dict:
    """Alternating timings (module docstring); seconds."""
    times = {"modes_solve": [], "eigensolve": [], "sensitivities": []}
    for _ in range(repeat):
        m, t_build = _time(build_model, lay, q)
        md, t_eig = _time(compute_modes, m, 10)
        times["modes_solve"].append(t_build + t_eig)
        times["eigensolve"].append(_time(compute_modes, m, 10)[1])
        s, t_sens = _time(frequency_sensitivity, m, params, modes=md)
        times["sensitivities"].append(t_sens)
    med = {k: float(np.median(v)) for k, v in times.items()}
    return {
        "n_dofs": int(m.n_dofs),
        "n_condensed": int(m.condensation.cond.size),
        "parameters": len(params),
        "modes": int(s.frequencies_hz.size),
        "median_s": med,
        "ratio_to_modes_solve": med["sensitivities"] / med["modes_solve"],
        "ratio_to_eigensolve": med["sensitivities"] / med["eigensolve"],
        "target": TARGET,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--repeat", type=int, default=40, help="alternating rounds (median)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args(argv)
    res = {}
    for name, case in (("ur5", ur5_case), ("schoenflies_3t1r", pkm_case)):
        lay, q, params = case()
        m = build_model(lay, q)
        md = compute_modes(m, 10)
        # the first call also resolves the paths and the element bases (once per layout)
        first = _time(frequency_sensitivity, m, params, modes=md)[1]
        res[name] = run(lay, q, params, args.repeat)
        res[name]["first_call_s"] = first
    if args.json:
        print(json.dumps(res, indent=2))
        return
    for name, r in res.items():
        med = r["median_s"]
        print(
            f"{name}: {r['n_dofs']} DOF ({r['n_condensed']} condensed), "
            f"{r['modes']} modes x {r['parameters']} parameters, medians of {args.repeat}"
        )
        print(f"  modes solve (build + eigensolve) {med['modes_solve'] * 1e3:8.3f} ms")
        print(f"  eigensolve alone                 {med['eigensolve'] * 1e3:8.3f} ms")
        print(f"  all derivatives                  {med['sensitivities'] * 1e3:8.3f} ms")
        print(f"  first call (per-layout setup)    {r['first_call_s'] * 1e3:8.3f} ms")
        ok = "met" if r["ratio_to_modes_solve"] <= TARGET else "NOT met"
        print(
            f"  derivatives / modes solve = {r['ratio_to_modes_solve']:.2f} (target <= "
            f"{TARGET:g}: {ok}); / eigensolve = {r['ratio_to_eigensolve']:.2f}"
        )


if __name__ == "__main__":
    main()
