"""Zero modes are mechanisms or free bodies, never real modes of a stiff, finely meshed model.

The norm bound of ``decisions.zero_modes`` alone (``w2 < 1e3 eps K_max |v|^2``) grows with the
spread of the stiffnesses: a UR5 whose links have 100 elements each (``E A / h`` ~1e15 N/m
against the bending of the arm) put its 55, 57 and 195 Hz modes under it and reported them
as zero. A zero mode must also sit far below the lowest elastic mode (``ZERO_GAP``).
"""

from __future__ import annotations

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Tube


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


def spec(elements):
    al = Material.from_nu(70e9, 0.33, 2700.0)
    return ElasticSpec(
        defaults=LinkSpec(
            material=al, section=Tube(0.08, 0.004), elements=elements, mass="material"
        )
    )


@pytest.mark.parametrize("count", [3, 5])
def test_a_finely_meshed_arm_has_no_zero_modes(ur5, count):
    fine = pp.compute_modes(pp.build_model(pp.build_layout(ur5, spec(100))), count)
    coarse = pp.compute_modes(pp.build_model(pp.build_layout(ur5, spec(8))), count)
    assert fine.n_zero == 0 and np.all(fine.frequencies_hz > 50)
    # refinement from 8 to 100 elements moves the bending modes by the h^4 error of 8
    # elements (below 1e-4 of them at these lengths: 2.1e-6 for a cantilever's f1)
    np.testing.assert_allclose(fine.frequencies_hz, coarse.frequencies_hz, rtol=1e-4, atol=0)


def test_free_bodies_keep_their_six_zero_modes():
    modes = pp.compute_modes(pp.elastic_model("talos"), 8)
    assert modes.n_zero == 6 and modes.frequencies_hz[6] > 50
    for count in (1, 6):  # all zero: more modes are solved until an elastic one tells the gap
        assert pp.compute_modes(pp.elastic_model("talos"), count).n_zero == count
