"""``Elimination.apply`` / ``restrict`` / ``project_ordered`` do not depend on what was read
before: the lazily evaluated parts (the slave rows ``Ts``, the dense loop map ``TL``, the sparse
``T``) are per-pose caches, and which arithmetic runs (the split rows, or the sparse ``T`` above
``DENSE_ASSEMBLY`` raw DOFs) is fixed when the elimination is made. Each robot is eliminated
twice at the same pose and called in both orders: the results must agree bit for bit, and with
the model's own elimination (the default pipeline's path)."""

from __future__ import annotations

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.elastic.assembly import DENSE_ASSEMBLY
from pkm_pin.elastic.elimination import eliminate

#: a serial arm (every slave row folds), two dense loops and the sparse 3T1R (568 raw DOFs)
ROBOTS = ["ur5", "five_bar", "delta", "schoenflies_3t1r"]


def _model(name):
    robot = pp.load_robot(name, geometry=False)
    return pp.build_model(pp.build_layout(robot, pp.resolve_spec(robot)))


def _calls(el, rng_seed=3):
    """apply, restrict and (dense models) project_ordered on fixed random inputs."""
    rng = np.random.default_rng(rng_seed)
    z, f = rng.standard_normal((el.n, 3)), rng.standard_normal((el.n_raw, 3))
    out = [el.apply(z), el.apply(z[:, 0]), el.restrict(f), el.restrict(f[:, 0])]
    if not el.sparse:
        m = int(el.order.max()) + 1
        A = rng.standard_normal((m, m))
        out.append(el.project_ordered(A + A.T))
    return out


def _touch(el):
    """Read every lazily evaluated part."""
    return el.Ts, el.TL, el.T


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.shape == y.shape
        np.testing.assert_array_equal(x, y, strict=True)


@pytest.mark.parametrize("name", ROBOTS)
def test_calls_give_the_same_bits_in_either_order(name):
    model = _model(name)
    st = model.structure
    first = eliminate(st)  # calls first, then every cache read
    calls_first = _calls(first)
    _touch(first)
    _same(calls_first, _calls(first))
    later = eliminate(st)  # every cache read first, then the calls
    _touch(later)
    _same(calls_first, _calls(later))
    # the model's elimination (its assembly read what it needed) takes the same path
    _same(calls_first, _calls(model.elimination))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_path_is_the_assemblys(name):
    """Sparse exactly when the model is assembled sparse (above DENSE_ASSEMBLY raw DOFs)."""
    model = _model(name)
    el = model.elimination
    assert (
        el.sparse == (model.layout.n_raw > DENSE_ASSEMBLY) == (not isinstance(model.K, np.ndarray))
    )
    assert eliminate(model.structure).sparse == el.sparse
