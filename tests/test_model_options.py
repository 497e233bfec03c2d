"""One vocabulary for the model's numerical choices and the public names (issue 27 item 6):
:class:`~pkm_pin.elastic.model_options.ModelOptions` is checked, carried by the model and
accepted wherever a model is built, bitwise the same model as the ``mass=``/``condensation=``
keywords; the deprecated names (``ElasticModel.method``, ``PRESETS``, ``analysis.compliance``)
warn at the caller's line and give the same object."""

import warnings

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions
from pkm_pin.analysis.energy import compliance_sources
from pkm_pin.design.problem import evaluate
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.linalg.decisions import dense
from pkm_pin.sweep.workspace import MapOptions, near_singular

Q = [0, -1.2, 1.5, 0, 0.7, 0]
CHOICES = [(m, c) for m in ("consistent", "lumped") for c in ("cammarata", "none")]


def layout_of(name):
    return pp.elastic_model(name).layout  # the one call's layout: its robot and spec


@pytest.fixture(scope="module")
def ur5():
    return layout_of("ur5")


@pytest.fixture(scope="module")
def five_bar():
    return layout_of("five_bar")


def assert_same_model(a, b):
    for A, B in ((a.K, b.K), (a.M, b.M)):
        np.testing.assert_array_equal(dense(A), dense(B))
    np.testing.assert_array_equal(a.condensation.keep, b.condensation.keep)
    np.testing.assert_array_equal(a.expand(np.eye(a.n_dofs)), b.expand(np.eye(b.n_dofs)))
    assert a.options == b.options


def test_options_are_checked_frozen_and_default():
    assert ModelOptions() == ModelOptions("consistent", "cammarata")
    assert pp.ModelOptions is ModelOptions is pp.elastic.ModelOptions
    with pytest.raises(pp.OptionError, match="mass must be one of consistent, lumped"):
        ModelOptions(mass="heavy")
    with pytest.raises(pp.OptionError, match="condensation must be one of cammarata, none"):
        ModelOptions(condensation="guyan")
    with pytest.raises(AttributeError):
        ModelOptions().mass = "lumped"
    assert resolve_model_options() == ModelOptions()
    assert resolve_model_options(mass="lumped") == ModelOptions("lumped")


def test_options_and_keywords_not_both():
    with pytest.raises(pp.OptionError, match=r"options and mass='lumped' both given") as info:
        resolve_model_options(ModelOptions(), mass="lumped", argument="options")
    assert info.value.argument == "options"
    with pytest.raises(pp.OptionError, match="model_options must be a ModelOptions, got 'lumped'"):
        resolve_model_options("lumped")


@pytest.mark.parametrize("mass, condensation", CHOICES)
def test_options_equal_to_keywords_give_bitwise_equal_models(ur5, mass, condensation):
    by_keywords = pp.build_model(ur5, Q, mass=mass, condensation=condensation)
    options = ModelOptions(mass=mass, condensation=condensation)
    by_options = pp.build_model(ur5, Q, options=options)
    assert_same_model(by_keywords, by_options)
    assert by_options.options is options and by_options.mass == mass
    one_call = pp.elastic_model("ur5", q=Q, mass=mass, condensation=condensation)
    assert_same_model(one_call, by_options)


def test_build_model_refuses_options_and_a_keyword(ur5):
    with pytest.raises(pp.OptionError, match="options and condensation='none' both given"):
        pp.build_model(ur5, Q, options=ModelOptions(), condensation="none")


def test_method_is_deprecated_for_options_condensation(ur5):
    model = pp.build_model(ur5, Q, condensation="none")
    with pytest.warns(DeprecationWarning, match=r"ElasticModel.options.condensation") as rec:
        assert model.method == "none" == model.options.condensation
    assert [w.filename for w in rec] == [__file__]


def test_records_that_build_models_give_their_model_options():
    assert MapOptions(mass="lumped").model_options == ModelOptions("lumped")
    assert DynamicsOptions(condensation="none").model_options == ModelOptions(condensation="none")
    with pytest.raises(pp.OptionError, match="mass must be one of"):
        MapOptions(mass="heavy")
    with pytest.raises(pp.OptionError, match="condensation must be one of"):
        DynamicsOptions(condensation="guyan")


def test_model_options_keyword_equals_the_shorthand(five_bar, ur5):
    lumped = ModelOptions(mass="lumped", condensation="none")
    kw = {"mass": "lumped", "condensation": "none"}
    a = near_singular(five_bar, 1.0, model_options=lumped)
    assert a == near_singular(five_bar, 1.0, **kw) and a[1] is not None
    with pytest.raises(pp.OptionError, match="model_options and mass='lumped' both given"):
        near_singular(five_bar, 1.0, model_options=lumped, mass="lumped")
    a, b = compliance_sources(ur5, Q, 3, model_options=lumped), compliance_sources(ur5, Q, 3, **kw)
    np.testing.assert_array_equal(a.frequencies_hz, b.frequencies_hz)
    path = ["links.forearm_link.section.outer_diameter"]
    a = evaluate(ur5, path, [0.06], [Q], count=2, model_options=lumped)
    b = evaluate(ur5, path, [0.06], [Q], count=2, **kw)
    np.testing.assert_array_equal(a.frequencies_hz, b.frequencies_hz)
    np.testing.assert_array_equal(a.d_frequencies_hz, b.d_frequencies_hz)


def test_materials_is_the_one_name_presets_deprecated():
    from pkm_pin.spec import materials

    assert pp.MATERIALS is materials.MATERIALS is pp.spec.MATERIALS
    assert "MATERIALS" in pp.spec.__all__ and "PRESETS" not in pp.spec.__all__
    for module in (materials, pp.spec):
        with pytest.warns(DeprecationWarning, match=f"{module.__name__}.MATERIALS") as rec:
            assert module.PRESETS is pp.MATERIALS
        assert [w.filename for w in rec] == [__file__]
    with pytest.raises(AttributeError):
        materials.NO_SUCH_NAME  # noqa: B018


def test_cartesian_compliance_is_the_one_object_level_name(ur5):
    from pkm_pin.analysis import statics

    assert (
        pp.cartesian_compliance is statics.cartesian_compliance is pp.analysis.cartesian_compliance
    )
    assert "compliance" not in pp.analysis.__all__
    for module in (statics, pp.analysis):
        with pytest.warns(DeprecationWarning, match="cartesian_compliance") as rec:
            assert module.compliance is pp.cartesian_compliance
        assert [w.filename for w in rec] == [__file__]
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert pp.analysis.MapOptions is MapOptions  # the lazy names still resolve, silently
    model = pp.build_model(ur5, Q)
    np.testing.assert_array_equal(
        pp.compliance("ur5", "tool0", q=Q), pp.cartesian_compliance(model, "tool0")
    )
