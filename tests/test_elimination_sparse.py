"""The sparse pipeline (CSR assembly, sparse ``T``, sparse condensation) against the dense one.

Above :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs a model is assembled, projected
(``T^T K T``) and condensed as sparse matrices; below, as dense blocks in the elimination's
numbering. Both are the same sums in a different order. Each robot here is built both ways
(the threshold moved to 0 and to infinity): the matrices must agree to round-off and the
frequencies to the eigensolver's round-off, at every named pose of the shipped PKMs and for a
UR5 frame that passes the threshold by itself.

Round-off (tests/tolerances.py): the projection sums the same terms in another order, within
``2 gamma_n |T|^T |A_raw| |T|``; the condensation solves with ``K_ss`` (the coordinates it
condenses), within 10 eps cond(K_ss) of the largest entry. Both pipelines are backward stable,
so each frequency is within half w2_roundoff of the exact one of the stored pencil.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from tolerances import EPS, roundoff, w2_roundoff

import pkm_pin as pp
from pkm_pin.elastic import assembly, model
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.linalg.decisions import dense
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.resolve import resolve_spec
from pkm_pin.spec.sections import Tube


def _layout_and_poses(name):
    robot = pp.load_robot(name, geometry=False)
    if name == "ur5":  # 16 elements per link: 618 raw DOFs
        tube = LinkSpec(
            material=pp.MATERIALS["steel"], section=Tube(0.06, 0.004), elements=16, mass="material"
        )
        spec = ElasticSpec(defaults=tube, links={"wrist_3_link": {"tip": "tool0"}})
        return pp.build_layout(robot, spec), [robot.q0, np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])]
    return pp.build_layout(robot, resolve_spec(robot)), list(robot.poses.values())


def _matrix_roundoff(b) -> tuple[float, float]:
    """Bounds on max |A_sparse - A_dense| for K and M of model b (module doc)."""
    m0 = pp.build_model(b.layout, b.q, condensation="none")
    T = np.asarray(m0.elimination.apply(np.eye(m0.n_dofs)))
    out = []
    for A_raw in raw_matrices(m0.structure):
        out.append(2 * len(T) * EPS * (np.abs(T).T @ np.asarray(abs(A_raw) @ np.abs(T))).max())
    cnd = b.condensation.cond
    if len(cnd):
        s = np.ix_(cnd, cnd)
        c = roundoff(dense(m0.K)[s])
        out = [p + c * np.abs(dense(A)).max() for p, A in zip(out, (m0.K, m0.M))]
    return out[0], out[1]


def _models(layout, poses, monkeypatch, limit):
    monkeypatch.setattr(model, "DENSE_ASSEMBLY", limit)  # the model decides, once
    return [pp.build_model(layout, q) for q in poses]


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta", "five_bar", "ur5"])
def test_sparse_pipeline_equals_the_dense_one(name, monkeypatch):
    layout, poses = _layout_and_poses(name)
    with monkeypatch.context() as mp:
        sparse = _models(layout, poses, mp, 0)
    with monkeypatch.context() as mp:
        dense_ = _models(layout, poses, mp, 10**9)
    assert all(sp.issparse(m.K) for m in sparse) and not any(sp.issparse(m.K) for m in dense_)
    for m in sparse:
        e = m.elimination
        if e.TL is not None:
            np.testing.assert_array_equal(e.TL_sparse.toarray(), e.TL)
    for a, b in zip(sparse, dense_):
        for A, B, tol in zip((a.K, a.M), (b.K, b.M), _matrix_roundoff(b)):
            A = dense(A)
            assert A.shape == B.shape
            assert np.abs(A - B).max() <= tol
        fa = pp.compute_modes(a, 6).frequencies_hz
        mb = pp.compute_modes(b, 6)
        # both within half w2_roundoff (<= 3.5e-8 on the 3T1R, 2.3e-4 on the 16-element
        # UR5, cond(K_s) 4.5e9; measured <= 1e-11 and 0)
        tol = w2_roundoff(mb)
        assert np.all(np.abs(fa - mb.frequencies_hz) <= tol * mb.frequencies_hz)


def test_the_default_threshold_sends_big_models_sparse():
    """The 3T1R (568 raw DOFs) and the 16-element UR5 frame take the sparse path, the
    five-bar (129) the dense one."""
    for name, expect in (("schoenflies_3t1r", True), ("ur5", True), ("five_bar", False)):
        layout, poses = _layout_and_poses(name)
        assert (layout.n_raw > assembly.DENSE_ASSEMBLY) == expect
        assert sp.issparse(pp.build_model(layout, poses[0]).K) == expect
