"""Model updating (issue 13 item 4) against outside truth.

* Recovery: a model's parameters are perturbed by 10-20 %, its frequencies (and deflections)
  computed by the plain forward pipeline are the "measurements"; the fit starts from the
  unperturbed spec and must land on the perturbed values to 1e-6 relative.
* Noise: seeded relative noise of known standard deviation; the fitted values lie within 3
  reported standard deviations of the truth, and the z-scores over several seeds have an RMS
  near 1 (a standard deviation off by a factor 1.6 either way fails).
* The covariance is checked against one built from a central finite-difference Jacobian
  (spec rebuilt at p +- h), which also checks the scaling of tied paths.
* Unidentifiable parameters (exactly equal effects: mirror-image legs of the symmetric 3T1R,
  two point masses at one frame) are refused, naming them.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest
from ur5_frame import steel_frame_spec

import pkm_pin as pp
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.cli import main
from pkm_pin.design.updating import fit_parameters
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


@functools.cache
def ur5_truth():
    robot, spec = ur5()
    true = perturbed(spec, UR5_PARAMS, UR5_FACTORS)
    values = np.array([parameter_value(true, p) for p in UR5_PARAMS])
    return true, values, frequencies(robot, true, Q_UR5)


def test_recovers_perturbed_ur5_parameters():
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    r = fit_parameters(robot, spec, UR5_PARAMS, measured, q=Q_UR5)
    assert np.abs(r.initial_hz / measured - 1).max() > 0.05  # the start is far off
    np.testing.assert_allclose(r.values, values, rtol=1e-6)
    assert r.converged and np.abs(r.residuals_percent).max() < 1e-6
    np.testing.assert_allclose(r.residuals_hz, r.model_hz - measured)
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
    assert fitted.defaults.material.G == pytest.approx(G_over_E * r.values[0], rel=1e-14)
    cols = []
    for j, v in enumerate(r.values):
        h = 1e-4 * v
        f = []
        for x in (v + h, v - h):
            s = with_parameter(fitted, params[1], x) if j == 1 else fitted
            if j == 0:
                s = with_parameter(s, "defaults.material.E", x)
                s = with_parameter(s, "defaults.material.G", G_over_E * x)
            f.append(frequencies(robot, s, Q_UR5) / meas)
        cols.append((f[0] - f[1]) / (2 * h))
    J = np.array(cols).T
    np.testing.assert_allclose(r.jacobian, J, rtol=1e-5, atol=1e-7 * np.abs(J).max())
    res = r.model_hz / meas - 1
    sigma = np.sqrt(res @ res / (10 - 2))
    cov = sigma**2 * np.linalg.inv(J.T @ J)
    np.testing.assert_allclose(r.covariance, cov, rtol=1e-4)
    np.testing.assert_allclose(r.std, np.sqrt(np.diag(cov)), rtol=1e-4)
    assert r.correlation[0, 1] == pytest.approx(cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]))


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
    np.testing.assert_allclose(r.values, expect, rtol=1e-6)
    assert r.deflection_residuals.shape == (3,) and np.abs(r.deflection_residuals).max() < 1e-8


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
    np.testing.assert_allclose(r.values, [0.044, 0.0225], rtol=1e-6)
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
    assert r.values[0] == pytest.approx(1.05 * start, rel=1e-6)


def test_exactly_determined_fit_has_no_std():
    """One frequency, one parameter: recovered, but no degrees of freedom for sigma (NaN,
    null in JSON) unless sigma is given."""
    robot, spec = ur5()
    _, values, measured = ur5_truth()
    true = with_parameter(spec, UR5_PARAMS[0], values[0])
    f1 = frequencies(robot, true, Q_UR5, 1)
    r = fit_parameters(robot, spec, UR5_PARAMS[:1], f1, q=Q_UR5)
    assert r.values[0] == pytest.approx(values[0], rel=1e-9) and np.isnan(r.std[0])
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
    np.testing.assert_allclose(info["values"], values, rtol=1e-6)
    assert info["parameters"] == UR5_PARAMS and info["converged"] and info["out"] == str(out)
    fitted = load_spec(out)
    np.testing.assert_allclose([parameter_value(fitted, p) for p in UR5_PARAMS], values, rtol=1e-6)
    assert main(argv) == 0
    assert "rms" in capsys.readouterr().out
    # an upper bound below the truth: the fit stops on it and says so
    cap = f"{UR5_PARAMS[0]}=0.05..0.065"
    assert main(argv + ["--bound", cap, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["at_bound"] == [True, False, False]
    assert info["values"][0] == pytest.approx(0.065, rel=1e-12)
    assert main(argv + ["--bound", "x=2..1"]) == 2
    bad = ["update", "ur5", "--spec", str(path), "--measured", "40 50"]
    assert main(bad + ["--param", "masses.0.mass,x.y"]) == 2
    assert "pkm-pin: error:" in capsys.readouterr().err
