"""Model updating (issue 13 item 4) against outside truth.

* Recovery: a model's parameters are perturbed by 10-20 %, its frequencies (and deflections)
  computed by the plain forward pipeline are the "measurements"; the fit starts from the
  unperturbed spec and must land on the perturbed values (within the bound below: ~1e-5).
* Noise: seeded relative noise of known standard deviation; the fitted values lie within 3
  reported standard deviations of the truth, and the z-scores over several seeds have an RMS
  near 1 (a standard deviation off by a factor 1.6 either way fails).
* The covariance is checked against one built from a central finite-difference Jacobian
  (spec rebuilt at p +- h), which also checks the scaling of tied paths.

Tolerances: a fit to the model's own frequencies (zero residual at the truth) lands within
``|noise| / sigma_min(J diag(p0))`` of it (the fixed point of Gauss-Newton, to first order;
plus the stop, xtol), the noise of a residual being the round-off bound of the measured and of
the computed value (tests/tolerances.py); finite differences within their truncation plus
round-off bound (:func:`central_fd`).
* Unidentifiable parameters (exactly equal effects: mirror-image legs of the symmetric 3T1R,
  two point masses at one frame) are refused, naming them.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest
from tolerances import EPS, roundoff, w2_roundoff
from ur5_frame import steel_frame_spec

import pkm_pin as pp
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.cli import main
from pkm_pin.design.updating import AT_BOUND_RTOL, LSQ_OPTIONS, fit_parameters
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import OptionError, UnidentifiableError
from pkm_pin.spec.elastic import PointMass
from pkm_pin.spec.params import parameter_value, with_parameter
from pkm_pin.spec.toml_io import dump_spec, load_spec

ROOT = Path(__file__).resolve().parents[1]
Q_UR5 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
UR5_PARAMS = [
    "links.upper_arm_link.section.outer_diameter",
    "links.forearm_link.section.outer_diameter",
    "joints.elbow_joint.stiffness",
]
UR5_FACTORS = [1.15, 0.88, 1.2]
LEGS = (1, 2, 3, 4)


@functools.cache
def ur5():
    """The UR5 steel frame (tubes 60 x 4 mm, 4 elements), an elastic elbow with a motor mass,
    a payload at tool0."""
    spec = steel_frame_spec()
    return pp.load_robot("ur5", geometry=False), spec


@functools.cache
def pkm():
    robot = pp.load_robot("schoenflies_3t1r", geometry=False)
    return robot, load_spec(ROOT / "urdf" / "schoenflies_3t1r.toml")


def perturbed(spec, params, factors):
    """The spec with each path (tied paths joined by commas) scaled by its factor."""
    for group, c in zip(params, factors):
        for path in group.split(","):
            spec = with_parameter(spec, path, c * parameter_value(spec, path))
    return spec


def frequencies(robot, spec, q=None, count=10):
    return compute_modes(build_model(pp.build_layout(robot, spec), q), count).frequencies_hz


def frequency_noise(robot, spec, q=None, count=10):
    """Relative round-off bound of the computed frequencies: half their eigenvalues'."""
    modes = compute_modes(build_model(pp.build_layout(robot, spec), q), count)
    return 0.5 * w2_roundoff(modes)


def assert_fit(r, truth, noise):
    """Fitted values within ``|noise| / sigma_min(J diag(p0)) + xtol`` (scaled x = p / p0) of
    the truth (module doc); ``noise`` (m + k,) bounds each residual's round-off at the truth."""
    s = np.linalg.svd(r.jacobian * r.initial, compute_uv=False)
    dx = np.linalg.norm(noise) / s[-1] + LSQ_OPTIONS["xtol"]
    err = np.abs(r.values / np.asarray(truth) - 1)
    bound = dx * r.initial / np.asarray(truth)
    assert np.all(err <= bound), (err, bound)


@functools.cache
def ur5_truth():
    robot, spec = ur5()
    true = perturbed(spec, UR5_PARAMS, UR5_FACTORS)
    values = np.array([parameter_value(true, p) for p in UR5_PARAMS])
    return true, values, frequencies(robot, true, Q_UR5)


def central_fd(fn, v, noise, rel=2e-2):
    """Richardson-extrapolated central differences of fn (vector) at the scalar v and a bound
    of their error: steps ``h, h/2, h/4`` (h = 2 % of v), extrapolated twice (truncation ~
    h^6); bound: the h^4 level's distance to it plus the values' round-off, ``noise`` each,
    amplified by ``(64 * 4 + 20 * 2 + 1) / 45 / h``."""
    D = []
    for s in (1, 2, 4):
        h = rel * abs(v) / s
        D.append((fn(v + h) - fn(v - h)) / (2 * h))
    D1 = [(4 * D[1] - D[0]) / 3, (4 * D[2] - D[1]) / 3]
    ref = (16 * D1[1] - D1[0]) / 15
    return ref, np.abs(ref - D1[1]) + 297 / 45 * np.asarray(noise) / (rel * abs(v))


def test_recovers_perturbed_ur5_parameters():
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    r = fit_parameters(robot, spec, UR5_PARAMS, measured, q=Q_UR5)
    assert np.abs(r.initial_hz / measured - 1).max() > 0.05  # the start is far off
    # each residual: the measured and the fitted frequency, half an eigenvalue's round-off each
    noise = 2 * frequency_noise(robot, ur5_truth()[0], Q_UR5)
    assert_fit(r, values, noise)
    # the least-squares fit leaves at most the residual norm at the truth
    assert r.converged and np.abs(r.residuals_percent / 100).max() <= np.linalg.norm(noise)
    np.testing.assert_array_equal(r.residuals_hz, r.model_hz - measured)  # that difference
    np.testing.assert_array_equal(r.modes, np.arange(1, 11))
    for p, v in zip(UR5_PARAMS, r.values):
        assert parameter_value(r.spec, p) == v
    json.dumps(r.to_dict())


def test_noisy_measurements_lie_within_reported_std():
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    noise = 2e-3
    z = []
    for seed in range(8):
        rng = np.random.default_rng(seed)
        meas = measured * (1 + noise * rng.standard_normal(measured.size))
        r = fit_parameters(robot, spec, UR5_PARAMS, meas, q=Q_UR5, sigma=noise)
        assert r.converged
        z.append((r.values - values) / r.std)
    z = np.array(z)
    # statistics of 24 seeded draws (the noise, 2e-3, dwarfs the round-off: z are fixed)
    assert np.abs(z).max() < 3.0, z
    assert 1 / 1.6 < np.sqrt(np.mean(z**2)) < 1.6, z
    # the a posteriori sigma (default) estimates the noise level
    r = fit_parameters(robot, spec, UR5_PARAMS, meas, q=Q_UR5)
    assert 0.4 * noise < r.sigma < 2.5 * noise
    assert np.all(np.abs(r.values - values) < 3 * r.std)


def test_covariance_matches_finite_difference_jacobian():
    """Cov = sigma^2 (J^T J)^-1 with J from central differences of the forward pipeline at
    the fitted point, for a tied E,G group (Poisson's ratio held) and a section."""
    robot, spec = ur5()
    params = ["defaults.material.E,defaults.material.G", UR5_PARAMS[0]]
    true = perturbed(spec, params, [0.9, 1.1])
    meas = frequencies(robot, true, Q_UR5) * (1 + 1e-3 * np.sin(np.arange(10)))
    r = fit_parameters(robot, spec, params, meas, q=Q_UR5)
    G_over_E = spec.defaults.material.G / spec.defaults.material.E
    fitted = r.spec
    # G = G0 (E / E0) against (G0 / E0) E: a few roundings
    assert fitted.defaults.material.G == pytest.approx(G_over_E * r.values[0], rel=4 * EPS, abs=0)

    def ratios(j, x):
        s = with_parameter(fitted, params[1], x) if j == 1 else fitted
        if j == 0:
            s = with_parameter(s, "defaults.material.E", x)
            s = with_parameter(s, "defaults.material.G", G_over_E * x)
        return frequencies(robot, s, Q_UR5) / meas

    noise = frequency_noise(robot, fitted, Q_UR5) * r.model_hz / meas
    J, bound = np.array(
        [central_fd(lambda x, j=j: ratios(j, x), v, noise) for j, v in enumerate(r.values)]
    ).transpose(1, 2, 0)
    assert np.all(np.abs(r.jacobian - J) <= bound)
    res = r.model_hz / meas - 1
    sigma = np.sqrt(res @ res / (10 - 2))
    C = np.linalg.inv(J.T @ J)
    cov = sigma**2 * C
    # first order: (J^T J)^-1 moves by C (dJ^T J + J^T dJ) C, |dJ| <= bound
    dcov = sigma**2 * np.abs(C) @ (bound.T @ np.abs(J) + np.abs(J).T @ bound) @ np.abs(C)
    assert np.all(np.abs(r.covariance - cov) <= dcov)
    dstd = 0.5 * np.sqrt(np.diag(cov)) * np.diag(dcov) / np.diag(cov)
    assert np.all(np.abs(r.std - np.sqrt(np.diag(cov))) <= dstd)
    rho = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    drho = abs(rho) * (dcov[0, 1] / abs(cov[0, 1]) + dstd[0] / r.std[0] + dstd[1] / r.std[1])
    assert r.correlation[0, 1] == pytest.approx(rho, rel=0, abs=drho)


def test_deflections_add_what_three_frequencies_cannot_identify():
    robot, spec = ur5()
    true, _, measured = ur5_truth()
    params = [*UR5_PARAMS, "defaults.material.E"]
    loads = [("tool0", [0.0, 0.0, -100.0, 0.0, 0.0, 0.0])]
    u = pp.static_deflection(build_model(pp.build_layout(robot, true), Q_UR5), loads)
    u = u.displacement("tool0")
    u[3:] = np.nan  # rotations not measured
    with pytest.raises(UnidentifiableError, match="3 residuals cannot identify 4"):
        fit_parameters(robot, spec, params, measured[:3], q=Q_UR5)
    r = fit_parameters(
        robot, spec, params, measured[:3], q=Q_UR5, deflections=[("tool0", loads, u)]
    )
    expect = [parameter_value(true, p) for p in params]
    # residual noise: frequencies as above; a deflection component (u - u_meas) / s, each u
    # off by roundoff(K) |u| (a solve with K), s = |u| of the translations
    model = build_model(pp.build_layout(robot, true), Q_UR5)
    defl = 2 * roundoff(model.K) * np.abs(u[:3]).max() / np.linalg.norm(u[:3]) * np.ones(3)
    noise = np.concatenate([2 * frequency_noise(robot, true, Q_UR5, 3), defl])
    assert_fit(r, expect, noise)
    assert r.deflection_residuals.shape == (3,)
    assert np.abs(r.deflection_residuals).max() <= np.linalg.norm(noise)


def test_mirror_legs_are_refused_and_tied_legs_recovered():
    robot, spec = pkm()
    legs = [f"links.leg{i}_proximal.section.outer_diameter" for i in LEGS]
    with pytest.raises(UnidentifiableError) as err:
        fit_parameters(robot, spec, legs[:2], [9.0, 12.0, 31.0, 34.0])
    assert set(err.value.parameters) == set(legs[:2])
    assert all(p in str(err.value) for p in legs[:2])
    params = [",".join(legs), "defaults.section.outer_diameter"]
    true = perturbed(spec, params, [1.1, 0.9])
    f = frequencies(robot, true)
    keep = [0, 2, 3, 4, 5, 6]  # mode 2 not measured: paired by --modes
    r = fit_parameters(robot, spec, params, f[keep], modes=np.array(keep) + 1)
    assert_fit(r, [0.044, 0.0225], 2 * frequency_noise(robot, true)[keep])
    assert {parameter_value(r.spec, p) for p in legs} == {r.values[0]}


def test_equal_point_masses_are_refused():
    robot, spec = ur5()
    two = spec.__class__(**{**spec.__dict__, "masses": (*spec.masses, PointMass("tool0", 0.3))})
    with pytest.raises(UnidentifiableError, match="masses.0.mass, masses.1.mass|masses.1.mass, "):
        fit_parameters(robot, two, ["masses.0.mass", "masses.1.mass"], ur5_truth()[2], q=Q_UR5)


def test_bad_inputs():
    robot, spec = ur5()
    f = ur5_truth()[2]
    with pytest.raises(OptionError, match="> 0 Hz"):
        fit_parameters(robot, spec, UR5_PARAMS, -f, q=Q_UR5)
    with pytest.raises(OptionError, match="0 <= lo < start < hi"):
        fit_parameters(robot, spec, UR5_PARAMS[:1], f, q=Q_UR5, bounds=[(0.07, 0.08)])
    with pytest.raises(OptionError, match="weights"):
        fit_parameters(robot, spec, UR5_PARAMS[:1], f, q=Q_UR5, weights=[1.0])
    with pytest.raises(OptionError, match="given twice"):
        fit_parameters(robot, spec, [UR5_PARAMS[0]] * 2, f, q=Q_UR5)
    with pytest.warns(UserWarning, match="condition number"):
        fit_parameters(robot, spec, UR5_PARAMS[:2], f, q=Q_UR5, warn_condition=1.0)
    with pytest.raises(OptionError, match="one .lo, hi. pair"):
        fit_parameters(robot, spec, UR5_PARAMS[:1], f, q=Q_UR5, bounds=[(1, 2, 3)])
    with pytest.raises(OptionError, match="must be numbers"):
        fit_parameters(robot, spec, UR5_PARAMS[:1], ["a"], q=Q_UR5)
    with pytest.raises(OptionError, match="sigma"):
        fit_parameters(robot, spec, UR5_PARAMS[:1], f, q=Q_UR5, sigma=-1.0)


def test_a_fit_stopped_by_its_bound_says_so():
    """The truth lies outside the bounds: the fit ends on the bound, flagged, warned, and
    without a standard deviation (the bound, not the data, decides the value)."""
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    true = with_parameter(spec, UR5_PARAMS[0], values[0])  # 15 % above the start
    f = frequencies(robot, true, Q_UR5, 3)
    start = parameter_value(spec, UR5_PARAMS[0])
    with pytest.warns(UserWarning, match="ended on a bound"):
        r = fit_parameters(
            robot, spec, UR5_PARAMS[:1], f, q=Q_UR5, bounds=[(0.5 * start, 1.05 * start)]
        )
    assert r.at_bound == (True,) and np.isnan(r.std[0])
    # on the bound as the package decides it
    assert r.values[0] == pytest.approx(1.05 * start, rel=AT_BOUND_RTOL, abs=0)


def test_exactly_determined_fit_has_no_std():
    """One frequency, one parameter: recovered, but no degrees of freedom for sigma (NaN,
    null in JSON) unless sigma is given."""
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    true = with_parameter(spec, UR5_PARAMS[0], values[0])
    f1 = frequencies(robot, true, Q_UR5, 1)
    r = fit_parameters(robot, spec, UR5_PARAMS[:1], f1, q=Q_UR5)
    assert_fit(r, values[:1], 2 * frequency_noise(robot, true, Q_UR5, 1))
    assert np.isnan(r.std[0])
    assert json.loads(json.dumps(r.to_dict()))["std"] == [None]
    assert np.isfinite(fit_parameters(robot, spec, UR5_PARAMS[:1], f1, q=Q_UR5, sigma=0.01).std[0])


def test_cli_update_json_and_fitted_spec(tmp_path, capsys):
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    path, out = tmp_path / "arm.toml", tmp_path / "fitted.toml"
    dump_spec(spec, path)
    argv = ["update", "ur5", "--spec", str(path), "--q", " ".join(map(str, Q_UR5))]
    argv += [a for p in UR5_PARAMS for a in ("--param", p)]
    argv += ["--measured", " ".join(f"{v:.17g}" for v in measured), "--out", str(out)]
    assert main(argv + ["--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    # the fit of test_recovers_perturbed_ur5_parameters (the measurements printed exactly)
    r = fit_parameters(robot, spec, UR5_PARAMS, measured, q=Q_UR5)
    np.testing.assert_array_equal(info["values"], r.values)
    assert_fit(r, values, 2 * frequency_noise(robot, ur5_truth()[0], Q_UR5))
    assert info["parameters"] == UR5_PARAMS and info["converged"] and info["out"] == str(out)
    fitted = load_spec(out)
    np.testing.assert_array_equal([parameter_value(fitted, p) for p in UR5_PARAMS], r.values)
    assert main(argv) == 0
    assert "rms" in capsys.readouterr().out
    # an upper bound below the truth: the fit stops on it and says so
    cap = f"{UR5_PARAMS[0]}=0.05..0.065"
    assert main(argv + ["--bound", cap, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["at_bound"] == [True, False, False]
    assert info["values"][0] == pytest.approx(0.065, rel=AT_BOUND_RTOL, abs=0)
    assert main(argv + ["--bound", "x=2..1"]) == 2
    bad = ["update", "ur5", "--spec", str(path), "--measured", "40 50"]
    assert main(bad + ["--param", "masses.0.mass,x.y"]) == 2
    assert "pkm-pin: error:" in capsys.readouterr().err
