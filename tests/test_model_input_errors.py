"""Bad input to the elastic model (robot, spec, layout, model, loads) gives a clear error deriving
from PkmPinError, never a silent wrong number."""

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.sections import Tube


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def spec(**kw):
    return ElasticSpec(defaults=LinkSpec(section=Tube(0.05, 0.004)), **kw)


def test_unknown_link_lists_valid_links(ur5):
    with pytest.raises(pp.UnknownNameError) as e:
        pp.build_layout(ur5, spec(links={"forearm": {"flexible": False}}))
    assert "forearm_link" in str(e.value) and isinstance(e.value, pp.PkmPinError)


def test_unknown_joint_lists_valid_joints(ur5):
    with pytest.raises(pp.UnknownNameError) as e:
        pp.build_layout(ur5, spec(joints={"elbow": JointSpec("passive")}))
    assert "elbow_joint" in str(e.value)


def test_unknown_point_mass_frame(ur5):
    with pytest.raises(pp.UnknownNameError) as e:
        pp.build_layout(ur5, spec(masses=(PointMass("tool", 1.0),)))
    assert "tool0" in str(e.value)


def test_unknown_frame_for_a_load(ur5):
    m = pp.build_model(pp.build_layout(ur5, spec()))
    with pytest.raises(pp.UnknownNameError) as e:
        pp.static_deflection(m, [("tool", [0, 0, 1, 0, 0, 0])])
    assert "tool0" in str(e.value)


def test_unknown_robot():
    with pytest.raises(pp.UnknownNameError) as e:
        pp.load_robot("ur55")
    assert "ur5" in str(e.value)


def test_zero_length_flexible_link_is_an_error():
    panda = pp.load_robot("panda", geometry=False)
    # panda_joint2 sits at the origin of panda_link1: a beam along it has zero length
    with pytest.raises(pp.GeometryError) as e:
        pp.build_layout(panda, spec(links={"panda_link1": {"flexible": True}}))
    assert "panda_link1" in str(e.value)


def test_terminal_flexible_link_needs_a_tip(ur5):
    with pytest.raises(pp.SpecError) as e:
        pp.build_layout(ur5, spec(links={"wrist_3_link": {"flexible": True}}))
    assert "tip" in str(e.value)


def test_wrong_q_length(ur5):
    lay = pp.build_layout(ur5, spec())
    with pytest.raises(pp.OptionError):
        pp.build_model(lay, np.zeros(5))
    with pytest.raises(pp.OptionError):
        pp.build_model(lay, [0, 0, np.nan, 0, 0, 0])


def test_bad_options(ur5):
    lay = pp.build_layout(ur5, spec())
    with pytest.raises(pp.OptionError):
        pp.build_model(lay, mass="distributed")
    with pytest.raises(pp.OptionError):
        pp.build_model(lay, condensation="guyan")
    m = pp.build_model(lay)
    with pytest.raises(pp.OptionError):
        pp.compute_modes(m, 0)
    with pytest.raises(pp.OptionError):
        pp.static_deflection(m, [("tool0", [0, 0, 1])])


def test_non_physical_values():
    with pytest.raises(pp.SpecError):
        pp.Material.from_nu(-1.0, 0.3, 7850)
    with pytest.raises(pp.SpecError):
        Tube(0.05, 0.03)
    with pytest.raises(pp.SpecError):
        LinkSpec(elements=0)
    with pytest.raises(pp.SpecError):
        JointSpec("elastic")


def test_elastic_stiffness_count_must_match(ur5):
    s = spec(joints={"elbow_joint": JointSpec("elastic", (1e5, 2e5))})
    with pytest.raises(pp.SpecError):
        pp.build_layout(ur5, s)


def test_fixed_to_world_link_cannot_be_flexible(ur5):
    with pytest.raises(pp.SpecError):
        pp.build_layout(ur5, spec(links={"base_link": {"flexible": True}}))
