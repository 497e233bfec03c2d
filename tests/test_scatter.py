"""Assembly by one bincount (elastic/scatter.py) against a plain element-by-element assembly,
and the 3 x 3 block rotation of the element matrices against the 12 x 12 one."""

from __future__ import annotations

import numpy as np
import pytest
from tolerances import EPS

import pkm_pin as pp
from pkm_pin.elastic.assembly import element_matrices, point_mass_dyads, raw_matrices, rigid_dyads
from pkm_pin.elastic.beam import rotate_stacked, stack_local, to_world
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.sections import Tube


def rotation_roundoff(R, L) -> np.ndarray:
    """Elementwise round-off of ``T L T^T`` (T = diag(R, R, R, R), (..., 12, 12)): two products
    whose sums have 3 non-zero terms each (T is block diagonal), ``2 gamma_3 |T| |L| |T|^T``."""
    T = np.zeros((*R.shape[:-2], 12, 12))
    for k in range(4):
        T[..., 3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = R
    return 2 * 3 * EPS * (np.abs(T) @ np.abs(L) @ np.abs(T).swapaxes(-1, -2))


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
    # the same products summed in another grouping: both within rotation_roundoff
    assert np.all(np.abs(got[2] - T @ KM[2] @ T.T) <= 2 * rotation_roundoff(R[2], KM[2]))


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


def _reference(st, mass="consistent", fn=lambda a: a):
    """K_raw and M_raw assembled one element, spring, dyad and point mass at a time (of
    ``fn`` of each value: ``np.abs`` gives the sums of magnitudes, for the round-off)."""
    lay = st.layout
    n = lay.n_raw
    K, M = np.zeros((n, n)), np.zeros((n, n))
    Ke, Me = element_matrices(st, mass)
    for e, (a, b) in enumerate(lay.elements):
        d = np.r_[6 * a : 6 * a + 6, 6 * b : 6 * b + 6]
        K[np.ix_(d, d)] += fn(Ke[e])
        M[np.ix_(d, d)] += fn(Me[e])
    for c in lay.connections:
        if c.stiffness is not None:
            for dof, k in zip(c.theta, c.stiffness):
                K[dof, dof] += fn(np.float64(k))
    for node, D in zip(lay.rigid_nodes, rigid_dyads(st)):
        d = np.r_[6 * node : 6 * node + 6]
        M[np.ix_(d, d)] += fn(D)
    for node, D in point_mass_dyads(st):
        d = np.r_[6 * node : 6 * node + 6]
        M[np.ix_(d, d)] += fn(D)
    return K, M


def _sum_roundoff(st) -> tuple[np.ndarray, np.ndarray]:
    """Elementwise bound on the difference of two summation orders of the same terms:
    ``2 gamma_m sum |terms|``, m the most terms an entry of K or M sums."""
    absK, absM = _reference(st, fn=np.abs)
    cK, cM = _reference(st, fn=lambda a: (np.asarray(a) != 0).astype(float))
    return 2 * cK.max() * EPS * absK, 2 * cM.max() * EPS * absM


def test_scatter_is_the_element_by_element_assembly(ur5_mixed):
    st = ur5_mixed
    lay = st.layout
    assert len(lay.rigid_nodes) and lay.point_masses  # every kind of value is there
    assert any(c.stiffness is not None for c in lay.connections)
    K_ref, M_ref = _reference(st)
    K, M = raw_matrices(st, dense=True)
    Ks, Ms = raw_matrices(st, dense=False)
    # the same terms summed in another order (a bincount against +=)
    for A, A_ref, tol in zip((K, M), (K_ref, M_ref), _sum_roundoff(st)):
        assert np.all(np.abs(A - A_ref) <= tol)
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
    # the same terms summed in another order: each side within gamma_m of the magnitudes,
    # P^T |K_raw| P summing the folded entries (m: the terms of K_raw's entries times the
    # most raw entries a numbered one folds)
    fold = np.bincount(order[order >= 0]).max() ** 2
    tols = [P.T @ (fold * t) @ P for t in _sum_roundoff(st)]
    for dense in (True, False):
        K, M = raw_matrices(st, order=order, dense=dense)
        K, M = (A.toarray() if hasattr(A, "toarray") else A for A in (K, M))
        for A, A_raw, tol in zip((K, M), (K_raw, M_raw), tols):
            ref = P.T @ A_raw @ P
            assert np.all(np.abs(A - ref) <= 2 * tol)


def test_element_matrices_are_symmetric_world_blocks(ur5_mixed):
    Ke, Me = element_matrices(ur5_mixed)
    assert Ke.shape == Me.shape == (len(ur5_mixed.layout.elements), 12, 12)
    R = ur5_mixed.el_R
    for A in (Ke, Me):
        # the local matrices are symmetric: T L T^T is, up to its round-off on either side
        T = np.zeros((len(R), 12, 12))
        for k in range(4):
            T[:, 3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = R
        L = T.transpose(0, 2, 1) @ A @ T  # back to local axes (round-off far below |L|)
        tol = 2 * rotation_roundoff(R, L)
        assert np.all(np.abs(A - A.transpose(0, 2, 1)) <= tol)
