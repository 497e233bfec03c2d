"""Per-type knowledge stays with its type: every section shape gives its own property
derivatives and every loop-joint type its own motion subspace; a new type without them fails
loudly instead of taking another type's branch."""

from dataclasses import dataclass

import numpy as np
import pytest

from pkm_pin.kinematics.closure import CLOSURE_TYPES, ClosureType
from pkm_pin.robot.loops import LoopJoint
from pkm_pin.spec.params import section_derivative
from pkm_pin.spec.sections import SHAPES, Circle, Rectangle, RectTube, Section, Tube

SAMPLES = {
    "circle": Circle(0.05),
    "tube": Tube(0.06, 0.004),
    "rectangle": Rectangle(0.05, 0.03),
    "rect_tube": RectTube(0.06, 0.04, 0.003),
}


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_each_shape_derives_its_own_properties(shape):
    """Central differences of A, Iy, Iz, J agree with the shape's derivative: truncation
    ~h^2 |f'''| (h = 1e-6 of the dimension) plus round-off eps |f| / h: < 1e-6 relative."""
    sec = SAMPLES[shape]
    dims = {k: v for k, v in sec.as_dict().items() if k != "shape"}

    def props(key, v):
        s = type(sec)(**{**dims, key: v})
        return np.array([s.A, s.Iy, s.Iz, s.J])

    for key, x in dims.items():
        h = 1e-6 * x
        fd = (props(key, x + h) - props(key, x - h)) / (2 * h)
        d = np.array(section_derivative(sec, key))
        assert np.allclose(d, fd, rtol=1e-6, atol=0), (shape, key, d, fd)


def test_a_new_shape_without_derivatives_says_so():
    @dataclass(frozen=True)
    class Hexagon(Section):
        side: float
        shape = "hexagon"

    with pytest.raises(NotImplementedError, match="Hexagon gives no property derivatives"):
        Hexagon(0.02).derivative("side")


@pytest.mark.parametrize("kind", sorted(CLOSURE_TYPES))
def test_each_loop_type_gives_its_motion_subspace(kind):
    """H has 6 - n_rows columns: rows and columns are one type's two sides of one fact."""
    axis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] if kind == "universal" else (0.0, 0.0, 1.0)
    lj = LoopJoint("l", "a", "b", type=kind, axis=axis)
    H = lj.motion_subspace()
    assert H.shape == (6, 6 - CLOSURE_TYPES[kind].n_rows)
    assert lj.side_b_columns == (1 if kind == "universal" else 0)


def test_a_new_loop_type_without_a_subspace_says_so():
    class Planar(ClosureType):
        name, n_rows = "planar", 3

    with pytest.raises(NotImplementedError, match="Planar gives no motion subspace"):
        Planar().motion_subspace(None)
