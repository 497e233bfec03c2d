"""Loop-closure joints through the general pipeline, on a four-bar built in code."""

import numpy as np
import pytest
from fourbar import fourbar_urdf, fourbar_urdf_cut_at_coupler
from tolerances import EPS, FACTOR, modes_roundoff, roundoff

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


def f_roundoff(m, modes):
    """Relative round-off bound of each computed frequency: half its eigenvalue's."""
    return 0.5 * modes_roundoff(m.K, m.M, modes.eigenvalues, modes.vectors)


def model(tmp_path, builder=fourbar_urdf, s=None, **kw):
    path, q, loop = builder(tmp_path / "fb.urdf")
    layout = pp.build_layout(pp.load_robot(path, geometry=False), s or spec(), loops=[loop])
    return pp.build_model(layout, q, **kw)


def test_loop_is_closed_at_q(tmp_path):
    m = model(tmp_path)
    i, c = [(i, c) for i, c in enumerate(m.layout.connections) if c.kind == "loop"][0]
    st = m.structure
    # the rocker's end node sits on the ground pivot (0.7, 0, 0): closed-form closing angles
    # (a well-conditioned circle intersection) and three SE3 products of links < 1 m, a few
    # eps each
    close = dict(rtol=0, atol=20 * EPS)
    np.testing.assert_allclose(st.nodes[c.node_a], [0.7, 0, 0], **close)
    np.testing.assert_allclose(st.conn_P[i], [0.7, 0, 0], **close)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_two_spanning_trees_give_the_same_structure(tmp_path, mass):
    m1 = model(tmp_path, fourbar_urdf, condensation="none", mass=mass)
    m2 = model(tmp_path, fourbar_urdf_cut_at_coupler, condensation="none", mass=mass)
    modes1, modes2 = pp.compute_modes(m1, 8), pp.compute_modes(m2, 8)
    f1, f2 = modes1.frequencies_hz, modes2.frequencies_hz
    # one structure in two sets of coordinates: each frequency within its round-off in both
    assert np.all(np.abs(f1 - f2) <= (f_roundoff(m1, modes1) + f_roundoff(m2, modes2)) * f2)


def test_cammarata_statics_exact_and_frequencies_upper_bounds(tmp_path):
    mn = model(tmp_path, condensation="none")
    mc = model(tmp_path, condensation="cammarata")
    assert mc.n_dofs < mn.n_dofs
    load = [("coupler", [0, 100, 50, 3, 0, 0])]
    dn = pp.static_deflection(mn, load).displacement("rocker")
    dc = pp.static_deflection(mc, load).displacement("rocker")
    # the load carried over exactly: two solves, each within 10 eps cond of the full K (the
    # condensed blocks are no worse conditioned than it)
    tol = 2 * roundoff(mn.K) * np.abs(dn).max()
    np.testing.assert_allclose(dc, dn, rtol=0, atol=tol)
    modes_n, modes_c = pp.compute_modes(mn, 8), pp.compute_modes(mc, 8)
    fn, fc = modes_n.frequencies_hz, modes_c.frequencies_hz
    # Guyan's subspace: upper bounds (7.7e-5 .. 1.8e-2 above here), to their round-off
    assert np.all(fc >= fn * (1 - f_roundoff(mn, modes_n) - f_roundoff(mc, modes_c)))
    assert fn[0] > 1.0


def test_matrices_symmetric_psd_pd(tmp_path):
    m = model(tmp_path, condensation="none")
    # rtol=0: np.allclose's default rtol=1e-5 let any asymmetry below 1e-5 through; the two
    # roundings of each entry of T^T K_raw T (sums of n terms): n eps |K| at most (measured
    # 2.7e-17 for K, 2.9e-17 for M)
    n = m.K.shape[0]
    assert np.allclose(m.K, m.K.T, rtol=0, atol=n * EPS * np.abs(m.K).max())
    assert np.allclose(m.M, m.M.T, rtol=0, atol=n * EPS * np.abs(m.M).max())
    # PSD to eigvalsh's error, 10 n eps |K|_2 (the smallest is 6.6e7 times n eps |K|_2 above 0)
    assert np.linalg.eigvalsh(m.K)[0] > -FACTOR * n * EPS * np.linalg.norm(m.K, 2)
    assert np.linalg.eigvalsh(m.M)[0] > 0  # 1.9e8 times n eps |M|_2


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
