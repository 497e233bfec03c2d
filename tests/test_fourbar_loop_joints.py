"""Loop-closure joints through the general pipeline, on a four-bar built in code."""

import numpy as np
import pytest
from fourbar import fourbar_urdf, fourbar_urdf_cut_at_coupler

import pkm_pin as pp
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.spec.sections import Tube

PASSIVE = {n: JointSpec("passive") for n in ("j2", "j3", "j4")}


def spec(flexible=True, **joints):
    return ElasticSpec(
        defaults=LinkSpec(
            flexible=flexible,
            material=pp.MATERIALS["steel"],
            section=Tube(0.03, 0.003),
            elements=4,
            mass="material",
        ),
        joints={**PASSIVE, **joints},
    )


def model(tmp_path, builder=fourbar_urdf, s=None, **kw):
    path, q, loop = builder(tmp_path / "fb.urdf")
    layout = pp.build_layout(pp.load_robot(path, geometry=False), s or spec(), loops=[loop])
    return pp.build_model(layout, q, **kw)


def test_loop_is_closed_at_q(tmp_path):
    m = model(tmp_path)
    i, c = [(i, c) for i, c in enumerate(m.layout.connections) if c.kind == "loop"][0]
    st = m.structure
    # the rocker's end node sits on the ground pivot (0.7, 0, 0)
    np.testing.assert_allclose(st.nodes[c.node_a], [0.7, 0, 0], atol=1e-12)
    np.testing.assert_allclose(st.conn_P[i], [0.7, 0, 0], atol=1e-12)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_two_spanning_trees_give_the_same_structure(tmp_path, mass):
    f1 = pp.compute_modes(
        model(tmp_path, fourbar_urdf, condensation="none", mass=mass), 8
    ).frequencies_hz
    f2 = pp.compute_modes(
        model(tmp_path, fourbar_urdf_cut_at_coupler, condensation="none", mass=mass), 8
    ).frequencies_hz
    np.testing.assert_allclose(f1, f2, rtol=1e-9)


def test_cammarata_statics_exact_and_frequencies_upper_bounds(tmp_path):
    mn = model(tmp_path, condensation="none")
    mc = model(tmp_path, condensation="cammarata")
    assert mc.n_dofs < mn.n_dofs
    load = [("coupler", [0, 100, 50, 3, 0, 0])]
    dn = pp.static_deflection(mn, load).displacement("rocker")
    dc = pp.static_deflection(mc, load).displacement("rocker")
    np.testing.assert_allclose(dc, dn, rtol=1e-9, atol=1e-9 * np.abs(dn).max())
    fn = pp.compute_modes(mn, 8).frequencies_hz
    fc = pp.compute_modes(mc, 8).frequencies_hz
    assert np.all(fc >= fn * (1 - 1e-12))
    assert fn[0] > 1.0


def test_matrices_symmetric_psd_pd(tmp_path):
    m = model(tmp_path, condensation="none")
    # rtol=0: np.allclose's default rtol=1e-5 let any asymmetry below 1e-5 through
    # (measured 2.7e-17 for K, 2.9e-17 for M)
    assert np.allclose(m.K, m.K.T, rtol=0, atol=1e-12 * np.abs(m.K).max())
    assert np.allclose(m.M, m.M.T, rtol=0, atol=1e-12 * np.abs(m.M).max())
    assert np.linalg.eigvalsh(m.K)[0] > -1e-9 * np.abs(m.K).max()
    assert np.linalg.eigvalsh(m.M)[0] > 0


def test_rigid_fourbar_is_a_one_dof_mechanism_with_redundant_rows(tmp_path):
    s = spec(flexible=False, j1=JointSpec("passive"))
    m = model(tmp_path, s=s, condensation="none")
    # planar four-bar of rigid bodies in 3D: 3 rows of the loop are redundant, mobility 1
    assert m.elimination.n_redundant == 3
    assert m.n_dofs == 1
    modes = pp.compute_modes(m, 1)
    assert modes.n_zero == 1
    with pytest.raises(pp.MechanismError):
        pp.static_deflection(m, [("coupler", [1, 0, 0, 0, 0, 0])])


def test_locked_crank_makes_the_rigid_fourbar_immobile(tmp_path):
    s = spec(flexible=False)
    m = model(tmp_path, s=s, condensation="none")
    assert m.n_dofs == 0
