"""The numerical choices of model updating as one FitOptions (pkm_pin.design.updating.options): its
defaults are the former keyword defaults, the deprecated keywords still work (a
DeprecationWarning at the caller's line, the same result as the options), the command line
uses none of them; and the pieces the fit was split into (checks, spread, at-bound test)."""

from __future__ import annotations

import dataclasses
import functools
import json
import warnings

import numpy as np
import pytest
from ur5_frame import steel_frame_spec

import pkm_pin as pp
from pkm_pin.analysis.modal import compute_modes
from pkm_pin.cli import main
from pkm_pin.design import updating
from pkm_pin.design.updating.checks import check_measurements, check_weights
from pkm_pin.design.updating.options import (
    DEPRECATED_KEYWORDS,
    FitOptions,
    options_with_keywords,
)
from pkm_pin.design.updating.result import at_bounds, linearised_spread
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import OptionError
from pkm_pin.spec.params import parameter_value, with_parameter
from pkm_pin.spec.toml_io import dump_spec

Q = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
PARAMS = ["links.upper_arm_link.section.outer_diameter", "joints.elbow_joint.stiffness"]


@functools.cache
def case():
    """The UR5 steel frame, and the first four frequencies of it with both parameters +10 %."""
    robot, spec = pp.load_robot("ur5", geometry=False), steel_frame_spec()
    true = spec
    for p in PARAMS:
        true = with_parameter(true, p, 1.1 * parameter_value(true, p))
    f = compute_modes(build_model(pp.build_layout(robot, true), Q), 4).frequencies_hz
    return robot, spec, f


def same(a, b) -> bool:
    return json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True)


def test_defaults_are_the_former_keyword_defaults():
    o = FitOptions()
    assert (o.rank_rtol, o.warn_condition, o.max_evaluations) == (1e-8, 1e6, 100)
    assert (o.bound_factor, o.at_bound_rtol) == (10.0, 1e-6)
    assert (o.xtol, o.ftol, o.gtol) == (1e-12, 1e-14, 1e-14)
    assert o.least_squares_options() == updating.LSQ_OPTIONS
    assert (updating.RANK_RTOL, updating.WARN_CONDITION, updating.MAX_EVALUATIONS) == (
        1e-8,
        1e6,
        100,
    )
    assert (updating.BOUND_FACTOR, updating.AT_BOUND_RTOL) == (10.0, 1e-6)
    assert DEPRECATED_KEYWORDS == ("rank_rtol", "warn_condition", "max_evaluations")
    assert updating.FitOptions is FitOptions


@pytest.mark.parametrize(
    "field, value",
    [
        ("max_evaluations", 0),
        ("max_evaluations", 2.5),
        ("warn_condition", -1.0),
        ("bound_factor", 0.0),
        ("rank_rtol", 1.0),
        ("at_bound_rtol", float("nan")),
        ("xtol", -1e-9),
    ],
)
def test_options_refuse_values_out_of_range(field, value):
    with pytest.raises(OptionError, match=f"FitOptions.{field} must"):
        FitOptions(**{field: value})


def test_options_are_frozen_and_take_ints_as_floats():
    o = FitOptions(warn_condition=10)
    assert type(o.warn_condition) is float and o.warn_condition == 10.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.rank_rtol = 0.1


def test_options_with_keywords():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no keywords: no warning
        assert options_with_keywords(None, {}, "f") == FitOptions()
        given = FitOptions(max_evaluations=7)
        assert options_with_keywords(given, {}, "f") is given
    with pytest.raises(TypeError, match=r"f\(\) got an unexpected keyword argument 'tol'"):
        options_with_keywords(None, {"tol": 1.0}, "f")
    with pytest.raises(OptionError, match="options must be a FitOptions"):
        options_with_keywords({"rank_rtol": 1e-3}, {}, "f")
    with pytest.warns(DeprecationWarning, match=r"options=FitOptions\(rank_rtol=0.001\)"):
        o = options_with_keywords(FitOptions(max_evaluations=7), {"rank_rtol": 1e-3}, "f")
    assert o == FitOptions(rank_rtol=1e-3, max_evaluations=7)  # the keyword overrides


def test_deprecated_keywords_warn_at_the_caller_and_give_the_options_result():
    robot, spec, f = case()
    with pytest.warns(DeprecationWarning, match="max_evaluations") as record:
        old = updating.fit_parameters(robot, spec, PARAMS, f, q=Q, max_evaluations=2)
    assert [w.filename for w in record if w.category is DeprecationWarning] == [__file__]
    new = updating.fit_parameters(
        robot, spec, PARAMS, f, q=Q, options=FitOptions(max_evaluations=2)
    )
    assert same(old, new) and not new.converged and new.evaluations <= 3
    with pytest.warns(UserWarning, match="condition number") as record:
        updating.fit_parameters(robot, spec, PARAMS, f, q=Q, options=FitOptions(warn_condition=1.0))
    assert record[0].filename == __file__  # the warnings of the fit point at its caller too
    with pytest.raises(TypeError, match="unexpected keyword argument 'warn_conditions'"):
        updating.fit_parameters(robot, spec, PARAMS, f, q=Q, warn_conditions=1.0)


def test_default_fit_warns_nothing_and_options_set_the_default_bounds():
    robot, spec, f = case()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = updating.fit_parameters(robot, spec, PARAMS, f, q=Q)
    assert r.converged and np.allclose(r.values / r.initial, 1.1, rtol=1e-6)
    near = FitOptions(bound_factor=1.05)
    with pytest.warns(UserWarning, match="ended on a bound") as record:
        tight = updating.fit_parameters(robot, spec, PARAMS, f, q=Q, options=near)
    assert {w.filename for w in record} == {__file__}
    assert tight.at_bound == (True, True)
    np.testing.assert_allclose(tight.values, 1.05 * tight.initial, rtol=1e-6)


def test_cli_update_passes_no_deprecated_keyword(tmp_path, capsys):
    robot, spec, f = case()
    path = tmp_path / "arm.toml"
    dump_spec(spec, path)
    argv = ["update", "ur5", "--spec", str(path), "--q", " ".join(map(str, Q)), "--json"]
    argv += [a for p in PARAMS for a in ("--param", p)]
    argv += ["--measured", " ".join(f"{v:.17g}" for v in f)]
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        assert main(argv) == 0
    assert not [w for w in record if "FitOptions" in str(w.message)]
    assert json.loads(capsys.readouterr().out)["converged"]


def test_measurement_and_weight_checks():
    data = check_measurements([10.0, 20.0], None, None, None)
    np.testing.assert_array_equal(data.modes, [1, 2])
    assert data.deflections == []
    translation_only = [1e-3, 0, 0, np.nan, np.nan, np.nan]
    data = check_measurements([10.0], [3], 0.01, [("tool0", [], translation_only)])
    frame, _, meas, scale = data.deflections[0]
    assert frame == "tool0" and scale.tolist() == [1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0]
    with pytest.raises(OptionError, match="sigma must be"):
        check_measurements([10.0], None, 0.0, None)
    with pytest.raises(OptionError, match="must be numbers"):
        check_measurements(["x"], None, None, None)
    with pytest.raises(OptionError, match="modes must be 2 elastic mode numbers"):
        check_measurements([10.0, 20.0], [1], None, None)
    with pytest.raises(OptionError, match="no measured component"):
        check_measurements([10.0], None, None, [("tool0", [], [np.nan] * 6)])
    assert check_weights(None, 3).tolist() == [1.0, 1.0, 1.0]
    with pytest.raises(OptionError, match="weights must be 3 finite numbers > 0"):
        check_weights([1.0, 0.0, 1.0], 3)


def test_spread_and_at_bounds():
    """Cov(p) = sigma^2 (Js^T Js)^-1 scaled by diag(p); sigma a posteriori from m - n."""
    Js = np.array([[2.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    p = np.array([3.0, 0.5])
    s = linearised_spread(Js, p, 0.02, 3, None)
    assert s.sigma == pytest.approx(np.sqrt(0.02))
    cov = 0.02 * np.linalg.inv(Js.T @ Js) * np.outer(p, p)
    np.testing.assert_allclose(s.covariance, cov, rtol=1e-12)
    np.testing.assert_allclose(s.std, np.sqrt(np.diag(cov)), rtol=1e-12)
    assert s.correlation[0, 0] == pytest.approx(1.0)
    assert s.condition == pytest.approx(np.linalg.cond(Js))
    assert np.isnan(linearised_spread(Js, p, 0.02, 2, None).sigma)  # no degrees of freedom
    assert linearised_spread(Js, p, 0.02, 2, 0.1).sigma == 0.1
    lo, hi = np.array([1.0, 1.0, 1.0]), np.array([2.0, 2.0, 2.0])
    assert at_bounds([0, 0, 1], np.array([1.0 + 1e-9, 1.5, 1.5]), lo, hi, 1e-6) == (
        True,
        False,
        True,
    )
