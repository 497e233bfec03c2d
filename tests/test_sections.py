"""Tests of pkm_pin.spec.sections: closed-form properties and validation."""

import math

import pytest

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.sections import SHAPES, Circle, Rectangle, RectTube, Tube, section_from_dict


def test_circle():
    d = 0.05
    c = Circle(d)
    assert c.A == pytest.approx(math.pi * d**2 / 4, rel=1e-15)
    assert c.Iy == c.Iz == pytest.approx(math.pi * d**4 / 64, rel=1e-15)
    assert c.J == pytest.approx(math.pi * d**4 / 32, rel=1e-15)  # polar moment: exact for a circle
    assert c.Ip == pytest.approx(math.pi * d**4 / 32, rel=1e-15)
    assert c.outer_size == d


def test_tube():
    D, t = 0.06, 0.004
    s = Tube(D, t)
    di = D - 2 * t
    assert s.inner_diameter == pytest.approx(0.052)
    assert s.A == pytest.approx(math.pi / 4 * (D**2 - di**2), rel=1e-14)
    assert s.A == pytest.approx(math.pi * (D - t) * t, rel=1e-14)  # exact identity
    assert s.Iy == s.Iz == pytest.approx(math.pi / 64 * (D**4 - di**4), rel=1e-14)
    assert s.J == pytest.approx(math.pi / 32 * (D**4 - di**4), rel=1e-14)  # polar moment, exact
    assert s.Ip == pytest.approx(math.pi / 32 * (D**4 - di**4), rel=1e-14)
    assert s.outer_size == D
    # thin-wall limit: I ~ pi r^3 t with the mean radius
    thin = Tube(1.0, 1e-4)
    r = (1.0 - 1e-4) / 2
    assert thin.Iy == pytest.approx(math.pi * r**3 * 1e-4, rel=1e-6)


def test_rectangle():
    w, h = 0.02, 0.06
    r = Rectangle(w, h)
    assert r.A == pytest.approx(w * h)
    assert r.Iy == pytest.approx(w * h**3 / 12, rel=1e-15)
    assert r.Iz == pytest.approx(h * w**3 / 12, rel=1e-15)
    assert r.Iy > r.Iz  # tall section is stiffer about y (bending in the x-z plane)
    # Saint-Venant torsion of a 3:1 rectangle: the exact series, to the accuracy of the
    # approximate formula (measured 3.4e-4 here)
    assert r.J == pytest.approx(saint_venant_J(w, h), rel=1e-3)
    assert Rectangle(h, w).J == pytest.approx(r.J, rel=1e-15)  # symmetric in w, h
    assert r.outer_size == h


def saint_venant_J(w, h, terms=200):
    """Exact torsion constant of a solid a x b rectangle (a >= b), Timoshenko & Goodier:
    J = a b^3 / 3 (1 - 192 b / (pi^5 a) sum_{n odd} tanh(n pi a / 2b) / n^5)."""
    a, b = max(w, h), min(w, h)
    s = sum(math.tanh(n * math.pi * a / (2 * b)) / n**5 for n in range(1, 2 * terms, 2))
    return a * b**3 / 3 * (1 - 192 / math.pi**5 * (b / a) * s)


def test_rectangle_torsion_against_exact_series():
    # tabulated: square k = 0.1406 a^4; a/b = 2: k = 0.229 a b^3 (Timoshenko & Goodier)
    assert saint_venant_J(1.0, 1.0) == pytest.approx(0.1406, rel=5e-4)
    assert saint_venant_J(2.0, 1.0) == pytest.approx(0.229 * 2.0, rel=2.5e-3)  # 3-digit table
    assert Rectangle(1.0, 1.0).J == pytest.approx(0.1406, rel=3e-3)
    assert Rectangle(2.0, 1.0).J == pytest.approx(0.229 * 2.0, rel=3e-3)
    assert Rectangle(100.0, 1.0).J == pytest.approx(100.0 / 3, rel=1e-2)  # thin strip
    # the approximate formula against the series at every aspect ratio (measured: at most
    # 1.82e-3, for the square; 2.5e-6 at 100:1)
    for ratio in (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 100.0):
        assert Rectangle(ratio, 1.0).J == pytest.approx(saint_venant_J(ratio, 1.0), rel=2e-3), ratio
    assert Rectangle(100.0, 1.0).J == pytest.approx(saint_venant_J(100.0, 1.0), rel=1e-5)


def test_square_tube_bredt_by_hand():
    # 50 x 50 x 5 mm: median side 45 mm, Am = 2025 mm^2, pm = 180 mm,
    # J = 4 * 2025^2 * 5 / 180 = 455 625 mm^4
    s = RectTube(0.05, 0.05, 0.005)
    assert s.J == pytest.approx(455625e-12, rel=1e-12)
    # A = 50^2 - 40^2 = 900 mm^2; I = (50^4 - 40^4)/12 = 307 500 mm^4
    assert s.A == pytest.approx(900e-6, rel=1e-12)
    assert s.Iy == s.Iz == pytest.approx(307500e-12, rel=1e-12)
    assert s.Ip == pytest.approx(615000e-12, rel=1e-12)
    assert s.outer_size == 0.05


def test_rect_tube_difference_of_rectangles():
    w, h, t = 0.04, 0.08, 0.003
    s = RectTube(w, h, t)
    outer, inner = Rectangle(w, h), Rectangle(w - 2 * t, h - 2 * t)
    assert s.A == pytest.approx(outer.A - inner.A, rel=1e-13)
    assert s.Iy == pytest.approx(outer.Iy - inner.Iy, rel=1e-13)
    assert s.Iz == pytest.approx(outer.Iz - inner.Iz, rel=1e-13)
    # Bredt: J = 4 Am^2 t / pm, Am and pm the area enclosed by and the length of the median line
    Am, pm = (w - t) * (h - t), 2 * ((w - t) + (h - t))
    assert s.J == pytest.approx(4 * Am**2 * t / pm, rel=1e-12)


@pytest.mark.parametrize(
    "make, word",
    [
        (lambda: Circle(0.0), "diameter"),
        (lambda: Circle(-0.01), "diameter"),
        (lambda: Circle(math.nan), "diameter"),
        (lambda: Circle("5cm"), "diameter"),
        (lambda: Tube(0.05, 0.0), "thickness"),
        (lambda: Tube(0.05, 0.025), "thickness"),  # = D/2: solid, use Circle
        (lambda: Tube(0.05, 0.03), "thickness"),
        (lambda: Rectangle(0.02, -0.01), "height"),
        (lambda: RectTube(0.02, 0.06, 0.01), "thickness"),  # = min/2
        (lambda: RectTube(0.02, 0.06, 0.0), "thickness"),
        (lambda: RectTube(-0.02, 0.06, 0.001), "width"),
    ],
)
def test_bad_values(make, word):
    with pytest.raises(SpecError, match=word):
        make()


def test_from_dict_all_shapes():
    assert section_from_dict({"shape": "circle", "diameter": 0.05}) == Circle(0.05)
    assert section_from_dict({"shape": "tube", "outer_diameter": 0.06, "thickness": 0.004}) == Tube(
        0.06, 0.004
    )
    assert section_from_dict({"shape": "rectangle", "width": 0.02, "height": 0.04}) == Rectangle(
        0.02, 0.04
    )
    assert section_from_dict(
        {"shape": "rect_tube", "width": 0.04, "height": 0.06, "thickness": 0.003}
    ) == RectTube(0.04, 0.06, 0.003)
    assert set(SHAPES) == {"circle", "tube", "rectangle", "rect_tube"}


def test_as_dict_round_trip():
    for s in (Circle(0.05), Tube(0.06, 0.004), Rectangle(0.02, 0.04), RectTube(0.04, 0.06, 0.003)):
        assert section_from_dict(s.as_dict()) == s


def test_from_dict_unknown_shape():
    with pytest.raises(UnknownNameError) as info:
        section_from_dict({"shape": "hexagon", "side": 0.01})
    assert info.value.kind == "section shape"
    assert "rect_tube" in str(info.value) and "tube" in info.value.valid


def test_from_dict_missing_and_extra_keys():
    with pytest.raises(SpecError, match="missing key.*thickness"):
        section_from_dict({"shape": "tube", "outer_diameter": 0.06})
    with pytest.raises(SpecError, match="unknown key.*diameter"):
        section_from_dict(
            {"shape": "tube", "outer_diameter": 0.06, "thickness": 0.004, "diameter": 1}
        )
    with pytest.raises(SpecError, match="shape"):
        section_from_dict({"diameter": 0.05})
    with pytest.raises(SpecError, match="table"):
        section_from_dict("auto")


def test_frozen_and_hashable():
    c = Circle(0.05)
    with pytest.raises(AttributeError):
        c.diameter = 1.0  # type: ignore[misc]
    assert hash(c) == hash(Circle(0.05)) and Circle(0.05) != Tube(0.05, 0.001)
