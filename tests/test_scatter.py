"""Assembly by one bincount (elastic/scatter.py) against a plain element-by-element assembly,
and the 3 x 3 block rotation of the element matrices against the 12 x 12 one."""

from __future__ import annotations

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.elastic.assembly import element_matrices, point_mass_dyads, raw_matrices, rigid_dyads
from pkm_pin.elastic.beam import rotate_stacked, stack_local, to_world
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.sections import Tube


def test_block_rotation_is_the_12x12_rotation_bit_for_bit():
    rng = np.random.default_rng(3)
    n = 7
    KM = rng.standard_normal((2 * n, 12, 12))
    KM = KM + KM.transpose(0, 2, 1)
    R = np.linalg.qr(rng.standard_normal((n, 3, 3)))[0]
    Y = rotate_stacked(stack_local(KM), R)  # (e, i, j, s, a, b)
    got = Y.transpose(3, 0, 4, 1, 5, 2).reshape(2 * n, 12, 12)
    ref = to_world(KM, np.concatenate([R, R]))
    assert np.array_equal(got, ref)
    # and it is T K T^T written out with T = diag(R, R, R, R)
    T = np.kron(np.eye(4), R[2])
    np.testing.assert_allclose(got[2], T @ KM[2] @ T.T, rtol=0, atol=1e-13)


@pytest.fixture(scope="module")
def ur5_mixed():
    """A UR5 with flexible and rigid links, elastic joints and a point mass: every kind of
    value a pose scatters (element blocks, springs, rigid dyads, point masses)."""
    robot = pp.load_robot("ur5", geometry=False)
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=2, mass="material"
        ),
        links={"wrist_1_link": {"flexible": False}, "wrist_3_link": {"tip": "tool0"}},
        joint_default=JointSpec("elastic", (2e5,)),
    ).add_masses(PointMass("tool0", 1.5, (1e-3, 2e-3, 3e-3)))
    lay = pp.build_layout(robot, spec)
    q = np.array([0.3, -1.1, 1.4, -0.5, 0.8, 0.2])
    return pp.build_model(lay, q, condensation="none").structure


def _reference(st, mass="consistent"):
    """K_raw and M_raw assembled one element, spring, dyad and point mass at a time."""
    lay = st.layout
    n = lay.n_raw
    K, M = np.zeros((n, n)), np.zeros((n, n))
    Ke, Me = element_matrices(st, mass)
    for e, (a, b) in enumerate(lay.elements):
        d = np.r_[6 * a : 6 * a + 6, 6 * b : 6 * b + 6]
        K[np.ix_(d, d)] += Ke[e]
        M[np.ix_(d, d)] += Me[e]
    for c in lay.connections:
        if c.stiffness is not None:
            for dof, k in zip(c.theta, c.stiffness):
                K[dof, dof] += k
    for node, D in zip(lay.rigid_nodes, rigid_dyads(st)):
        d = np.r_[6 * node : 6 * node + 6]
        M[np.ix_(d, d)] += D
    for node, D in point_mass_dyads(st):
        d = np.r_[6 * node : 6 * node + 6]
        M[np.ix_(d, d)] += D
    return K, M


def test_scatter_is_the_element_by_element_assembly(ur5_mixed):
    st = ur5_mixed
    lay = st.layout
    assert len(lay.rigid_nodes) and lay.point_masses  # every kind of value is there
    assert any(c.stiffness is not None for c in lay.connections)
    K_ref, M_ref = _reference(st)
    K, M = raw_matrices(st, dense=True)
    Ks, Ms = raw_matrices(st, dense=False)
    for A, A_ref in ((K, K_ref), (M, M_ref)):
        scale = np.abs(A_ref).max()
        np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-14 * scale)
    # dense and sparse take the same values in the same order: the same sums
    assert np.array_equal(Ks.toarray(), K) and np.array_equal(Ms.toarray(), M)


@pytest.fixture(scope="module")
def ur5_locked():
    """A UR5 with its joints locked: the slave nodes fold into their masters."""
    robot = pp.load_robot("ur5", geometry=False)
    lay = pp.build_layout(robot, pp.default_spec(robot))
    return pp.build_model(lay, np.array([0.3, -1.1, 1.4, -0.5, 0.8, 0.2])).structure


@pytest.mark.parametrize("which", ["ur5_mixed", "ur5_locked"])
def test_a_numbering_drops_and_merges_dofs_like_its_projection(which, request):
    """With the elimination's numbering (clamped DOFs -1, folded ones sharing a number) the
    scattered matrices are P^T K_raw P, P the 0/1 map of the numbering; the dropped values
    land in the spare slots, not in K or M."""
    st = request.getfixturevalue(which)
    order = pp.build_model(st.layout, st.q, condensation="none").elimination.order
    assert (order < 0).any()  # the clamped base node is dropped
    if which == "ur5_locked":  # the locked joints' nodes share their masters' numbers
        assert np.bincount(order[order >= 0]).max() > 1
    n = int(order.max()) + 1
    P = np.zeros((st.layout.n_raw, n))
    kept = np.flatnonzero(order >= 0)
    P[kept, order[kept]] = 1.0
    K_raw, M_raw = raw_matrices(st, dense=True)
    for dense in (True, False):
        K, M = raw_matrices(st, order=order, dense=dense)
        K, M = (A.toarray() if hasattr(A, "toarray") else A for A in (K, M))
        for A, A_raw in ((K, K_raw), (M, M_raw)):
            ref = P.T @ A_raw @ P
            np.testing.assert_allclose(A, ref, rtol=0, atol=1e-14 * np.abs(ref).max())


def test_element_matrices_are_symmetric_world_blocks(ur5_mixed):
    Ke, Me = element_matrices(ur5_mixed)
    assert Ke.shape == Me.shape == (len(ur5_mixed.layout.elements), 12, 12)
    for A in (Ke, Me):
        np.testing.assert_allclose(A, A.transpose(0, 2, 1), rtol=0, atol=1e-12 * np.abs(A).max())
