"""The sparse pipeline (CSR assembly, sparse ``T``, sparse condensation) against the dense one.

Above :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs a model is assembled, projected
(``T^T K T``) and condensed as sparse matrices; below, as dense blocks in the elimination's
numbering. Both are the same sums in a different order. Each robot here is built both ways
(the threshold moved to 0 and to infinity): the matrices must agree to round-off and the
frequencies to the eigensolver's round-off (the speed issue's bound, 1e-9 relative), at every
named pose of the shipped PKMs and for a UR5 frame that passes the threshold by itself.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import pkm_pin as pp
from pkm_pin.elastic import assembly, model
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
        for A, B in ((a.K, b.K), (a.M, b.M)):
            A = dense(A)
            assert A.shape == B.shape
            assert np.abs(A - B).max() <= 1e-13 * np.abs(B).max()
        fa = pp.compute_modes(a, 6).frequencies_hz
        fb = pp.compute_modes(b, 6).frequencies_hz
        np.testing.assert_allclose(fa, fb, rtol=1e-9)


def test_the_default_threshold_sends_big_models_sparse():
    """The 3T1R (568 raw DOFs) and the 16-element UR5 frame take the sparse path, the
    five-bar (129) the dense one."""
    for name, expect in (("schoenflies_3t1r", True), ("ur5", True), ("five_bar", False)):
        layout, poses = _layout_and_poses(name)
        assert (layout.n_raw > assembly.DENSE_ASSEMBLY) == expect
        assert sp.issparse(pp.build_model(layout, poses[0]).K) == expect
