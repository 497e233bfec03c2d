"""The sparse loop-closure projection ``TL^T K TL`` against the dense one it replaced.

Above :data:`~pkm_pin.elastic.elimination.SPARSE_TS` tree coordinates the loop map ``TL`` is
applied as a sparse matrix. Both products are the same sums in a different order: the projected
matrices must agree to round-off and the frequencies to the eigensolver's round-off (the speed
issue's bound, 1e-9 relative), at several poses of every shipped PKM.
"""

from __future__ import annotations

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.elastic import elimination
from pkm_pin.spec.resolve import resolve_spec


def _models(name, monkeypatch, dense):
    if dense:
        monkeypatch.setattr(elimination, "SPARSE_TS", 10**9)
    robot = pp.load_robot(name, geometry=False)
    layout = pp.build_layout(robot, resolve_spec(robot))
    return [pp.build_model(layout, q) for q in robot.poses.values()]


@pytest.mark.parametrize("name", ["schoenflies_3t1r", "delta", "five_bar"])
def test_sparse_loop_projection_equals_the_dense_one(name, monkeypatch):
    sparse = _models(name, monkeypatch, dense=False)
    with monkeypatch.context() as mp:
        dense = _models(name, mp, dense=True)
    used_sparse = any(
        m.elimination.TL is not None and m.elimination.TL.shape[0] > 300 for m in sparse
    )
    if name == "schoenflies_3t1r":
        assert used_sparse  # the 3T1R (412 tree coordinates) exercises the sparse branch
    for m in sparse:
        e = m.elimination
        if e.TL is not None:
            np.testing.assert_array_equal(e.TL_sparse.toarray(), e.TL)
    for a, b in zip(sparse, dense):
        for A, B in ((a.K, b.K), (a.M, b.M)):
            assert A.shape == B.shape
            assert np.abs(A - B).max() <= 1e-13 * np.abs(B).max()
        fa = pp.compute_modes(a, 6).frequencies_hz
        fb = pp.compute_modes(b, 6).frequencies_hz
        np.testing.assert_allclose(fa, fb, rtol=1e-9)
