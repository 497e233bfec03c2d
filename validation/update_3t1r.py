"""Model updating demo: the shipped 3T1R fitted to the chapter's Table 2.

Fits free section and material parameters of ``urdf/schoenflies_3t1r.toml`` to the ten natural
frequencies of the chapter's Table 2 (its algorithm's column; the Ansys column is shown for
scale) with :func:`pkm_pin.design.updating.fit_parameters`, at the home pose, and writes
``validation/report/update_3t1r.md``. The chapter does not publish its robot's geometry, so
the fitted sections and materials absorb geometry differences: they are not estimates of the
chapter's sections or materials.

The four legs are tied (one factor for the four proximal links, one for the four distal ones):
the shipped machine's legs are mirror images, their parameters have equal effects on every
frequency and cannot be fitted one by one (the fit refuses them, shown below). E and G of one
material are tied (Poisson's ratio held).

The report has no timings, a fixed order and rounded numbers: a rerun is byte-identical.
Run: ``python validation/update_3t1r.py`` (about 10 s).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pkm_pin as pp  # noqa: E402
from pkm_pin.design.sensitivity import frequency_sensitivity  # noqa: E402
from pkm_pin.design.updating import fit_parameters  # noqa: E402
from pkm_pin.errors import UnidentifiableError  # noqa: E402
from pkm_pin.spec.toml_io import load_spec  # noqa: E402

OUT = ROOT / "validation" / "report" / "update_3t1r.md"
#: the chapter's Table 2 (Hz): its algorithm and Ansys
CHAPTER_T2 = [2.920, 7.062, 11.275, 20.834, 25.480, 25.545, 26.028, 28.306, 30.368, 31.060]
ANSYS_T2 = [3.019, 7.204, 11.487, 21.554, 25.722, 25.804, 26.181, 28.830, 31.295, 32.286]
LEGS = (1, 2, 3, 4)


def legs(fmt: str) -> str:
    return ",".join(fmt.format(i) for i in LEGS)


#: the parameters, by short name: tied paths (one factor), what they stand for
PARAMS = {
    "E_al": (
        "defaults.material.E,defaults.material.G,"
        + legs("links.leg{}_distal.material.E")
        + ","
        + legs("links.leg{}_distal.material.G"),
        "aluminium E and G (couplers and distal links; nu held)",
    ),
    "rho_al": (
        "defaults.material.rho," + legs("links.leg{}_distal.material.rho"),
        "aluminium density (couplers and distal links)",
    ),
    "E_st": (
        legs("links.leg{}_proximal.material.E") + "," + legs("links.leg{}_proximal.material.G"),
        "steel E and G (proximal links; nu held)",
    ),
    "D_c": ("defaults.section.outer_diameter", "outer diameter of the Pi couplers"),
    "D_p": (legs("links.leg{}_proximal.section.outer_diameter"), "proximal outer diameter"),
    "D_d": (legs("links.leg{}_distal.section.outer_diameter"), "distal outer diameter"),
    "t_c": ("defaults.section.thickness", "wall thickness of the Pi couplers"),
}
#: the fits: name, parameters, bounds factor around the start
FITS = (
    ("A: materials", ("E_al", "E_st", "rho_al"), 100.0),
    ("B: sections", ("D_c", "D_p", "D_d", "t_c"), 2.0),
    ("C: sections and materials", ("D_c", "D_p", "D_d", "E_al", "E_st", "rho_al"), 100.0),
)


def g(x: float, n: int = 4) -> str:
    """``x`` to ``n`` significant digits (no '-0')."""
    s = f"{x:.{n}g}"
    return "0" if s in ("-0", "0") else s


def fit(robot, spec, keys, factor):
    paths = [PARAMS[k][0] for k in keys]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = [p.split(",")[0] for p in paths]
        s0 = frequency_sensitivity(pp.build_model(pp.build_layout(robot, spec)), first, 1)
        bounds = [(v / factor, v * factor) for v in s0.values]
        r = fit_parameters(robot, spec, paths, CHAPTER_T2, bounds=bounds)
    return r, [str(w.message) for w in caught]


def fit_section(robot, spec, name, keys, factor) -> tuple[list[str], object]:
    r, notes = fit(robot, spec, keys, factor)
    lines = [
        f"### Fit {name}",
        "",
        f"{len(keys)} parameters, bounds a factor {g(factor)} around the start; "
        f"{'converged' if r.converged else 'NOT converged'} after {r.iterations} iterations; "
        f"rms residual {r.rms_percent:.2f} % (start {start_rms(r):.2f} %); condition number "
        f"of the scaled Jacobian {g(r.condition, 2)}.",
        "",
        "| parameter | stands for | start | fitted | fitted / start | std [%] | at bound |",
        "|---|---|---|---|---|---|---|",
    ]
    for j, k in enumerate(keys):
        rel = 100 * r.std[j] / r.values[j]
        lines.append(
            f"| {k} | {PARAMS[k][1]} | {g(r.initial[j])} | {g(r.values[j])} | "
            f"{r.values[j] / r.initial[j]:.3f} | {g(rel, 2)} | {'yes' if r.at_bound[j] else ''} |"
        )
    lines += ["", "| mode | chapter [Hz] | start [Hz] | fitted [Hz] | residual [%] |"]
    lines.append("|---|---|---|---|---|")
    for i in range(10):
        lines.append(
            f"| {i + 1} | {CHAPTER_T2[i]:.3f} | {r.initial_hz[i]:.3f} | {r.model_hz[i]:.3f} | "
            f"{r.residuals_percent[i]:.2f} |"
        )
    corr = np.abs(r.correlation[np.triu_indices(len(keys), 1)])
    lines += ["", f"Largest |correlation| between fitted parameters: {corr.max():.2f}."]
    lines += [f"Warning: {n}" for n in notes] + [""]
    return lines, r


def summary(results) -> list[str]:
    """How close the fits get, in one paragraph."""
    best_name, best = min(results, key=lambda nr: nr[1].rms_percent)
    worst = max(abs(1 - c / a) for a, c in zip(ANSYS_T2, CHAPTER_T2))  # the chapter's err%
    spread = ", ".join(f"{n.split(':')[0]} {r.rms_percent:.1f} %" for n, r in results)
    return [
        "## How close it gets",
        "",
        f"From an rms residual of {start_rms(best):.0f} % at the start (the shipped machine's "
        f"frequencies are on average {np.mean(np.array(best.initial_hz) / CHAPTER_T2):.1f} "
        f"times the chapter's), the fits reach {spread} rms; the best "
        f"({best_name.split(':')[0]}) leaves residuals from "
        f"{best.residuals_percent.min():.0f} % to "
        f"{best.residuals_percent.max():.0f} %. The chapter's algorithm and Ansys agree to "
        f"{100 * worst:.1f} %: no fit of sections and materials of this geometry comes near "
        "that. The fits move the frequency level, not the spacing of the spectrum "
        "(section 'What the fit cannot change'): a different geometry is needed, and the "
        "fitted values are stand-ins for it.",
        "",
    ]


def start_rms(r) -> float:
    return float(np.sqrt(np.mean((100 * (r.initial_hz / r.measured_hz - 1)) ** 2)))


def ratio_section(robot, spec) -> list[str]:
    """Why f2/f1 cannot be matched: d ln(f2/f1) / d ln p over every parameter of the fits."""
    keys = list(PARAMS)
    flat = [s for k in keys for s in PARAMS[k][0].split(",")]
    s = frequency_sensitivity(pp.build_model(pp.build_layout(robot, spec)), flat, 10)
    rel, j, worst = s.relative(), 0, 0.0
    for k in keys:
        n = len(PARAMS[k][0].split(","))
        d = rel[:, j : j + n].sum(axis=1)
        worst, j = max(worst, abs(d[1] - d[0])), j + n
    f = s.frequencies_hz
    return [
        "## What the fit cannot change",
        "",
        f"The chapter's f2/f1 is {CHAPTER_T2[1] / CHAPTER_T2[0]:.2f}, the shipped model's "
        f"{f[1] / f[0]:.2f}. At the start, the logarithmic derivative d ln(f2/f1) / d ln p is "
        f"at most {worst:.3f} in magnitude over all {len(keys)} parameters above: modes 1 "
        "and 2 depend on the sections and materials in nearly the same proportions, so no "
        "such fit separates them. The spacing of the spectrum is set by the geometry and the "
        "rigid bodies (platform, Pi links: URDF inertias), which the chapter does not publish.",
        "",
    ]


def refused_section(robot, spec) -> list[str]:
    paths = [f"links.leg{i}_proximal.section.outer_diameter" for i in (1, 2)]
    try:
        fit_parameters(robot, spec, paths, CHAPTER_T2)
        msg = "not refused (unexpected)"
    except UnidentifiableError as exc:
        msg = f"refused: `{exc}`"
    return [
        "## Untied legs are refused",
        "",
        f"Fitting the proximal outer diameters of legs 1 and 2 separately: {msg}",
        "",
    ]


INTRO = [
    "# Model updating: the shipped 3T1R fitted to the chapter's Table 2",
    "",
    "Generated by `validation/update_3t1r.py` (`pkm_pin.design.updating.fit_parameters`: "
    "least squares on the relative frequency residuals (f - f_chapter) / f_chapter with the "
    "analytic Jacobian, measurements paired with the modes by frequency order, home pose, "
    "4 elements per beam, consistent mass, cammarata condensation). Target: the ten "
    "frequencies of the chapter's algorithm (its Table 2); its Ansys model differs from them "
    "by 0.6 to 3.8 %, a scale for 'close'.",
    "",
    "**Read this honestly.** The chapter does not publish its robot's dimensions, sections "
    "or materials; `urdf/schoenflies_3t1r.urdf` is a plausible machine of the same "
    "architecture, not the chapter's. The fitted values absorb every difference of geometry "
    "and of the rigid bodies' masses: they are not estimates of the chapter's sections or "
    "materials (several fall outside the range of real aluminium and steel), and the "
    "standard deviations (from the misfit, sigma^2 (J^T J)^-1) describe the spread of a "
    "model that does not fit, not measurement errors.",
    "",
]


def main() -> None:
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    spec = load_spec(ROOT / "urdf" / "schoenflies_3t1r.toml")
    body, results = [], []
    for name, keys, factor in FITS:
        part, r = fit_section(robot, spec, name, keys, factor)
        body, results = body + part, results + [(name, r)]
    lines = INTRO + summary(results) + ["## Fits", ""] + body
    lines += ratio_section(robot, spec) + refused_section(robot, spec)
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
