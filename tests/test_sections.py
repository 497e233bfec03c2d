"""Tests of pkm_pin.spec.sections: closed-form properties and validation."""

import math

import pytest
from tolerances import EPS, FACTOR

from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.sections import SHAPES, Circle, Rectangle, RectTube, Tube, section_from_dict


def same(x, *terms):
    """approx for the same closed form evaluated in another order: a few roundings (FACTOR eps),
    times the cancellation sum |terms| / |x| when x is a difference of them."""
    cancel = sum(abs(t) for t in terms) / abs(x) if terms else 1.0
    return pytest.approx(x, rel=FACTOR * EPS * cancel, abs=0)


def test_circle():
    d = 0.05
    c = Circle(d)
    assert c.A == same(math.pi * d**2 / 4)
    assert c.Iy == c.Iz == same(math.pi * d**4 / 64)
    assert c.J == same(math.pi * d**4 / 32)  # polar moment: exact for a circle
    assert c.Ip == same(math.pi * d**4 / 32)
    assert c.outer_size == d


def test_tube():
    D, t = 0.06, 0.004
    s = Tube(D, t)
    di = D - 2 * t
    assert s.inner_diameter == same(0.052, D, 2 * t)
    # differences of nearly equal squares and fourth powers: the cancellation factors
    assert s.A == same(math.pi / 4 * (D**2 - di**2), math.pi / 4 * D**2, math.pi / 4 * di**2)
    assert s.A == same(math.pi * (D - t) * t, math.pi / 4 * D**2, math.pi / 4 * di**2)  # exact
    I4 = (math.pi / 64 * D**4, math.pi / 64 * di**4)
    assert s.Iy == s.Iz == same(math.pi / 64 * (D**4 - di**4), *I4)
    assert s.J == same(math.pi / 32 * (D**4 - di**4), *I4)  # polar moment, exact
    assert s.Ip == same(math.pi / 32 * (D**4 - di**4), *I4)
    assert s.outer_size == D
    # thin-wall limit: I ~ pi r^3 t with the mean radius r; exactly (D = 2r + t, d = 2r - t)
    # I = pi r^3 t (1 + t^2 / (4 r^2)), to the round-off of D^4 - d^4 (cancellation ~ 1 / (8 t))
    thin = Tube(1.0, 1e-4)
    r, t = (1.0 - 1e-4) / 2, 1e-4
    exact = math.pi * r**3 * t * (1 + t**2 / (4 * r**2))
    assert thin.Iy == same(exact, math.pi / 64, math.pi / 64 * (1 - 2 * t) ** 4)


def test_rectangle():
    w, h = 0.02, 0.06
    r = Rectangle(w, h)
    assert r.A == same(w * h)
    assert r.Iy == same(w * h**3 / 12)
    assert r.Iz == same(h * w**3 / 12)
    assert r.Iy > r.Iz  # tall section is stiffer about y (bending in the x-z plane)
    # Saint-Venant torsion of a 3:1 rectangle: the exact series, to the accuracy of Roark's
    # approximate formula (< 0.5 %, pkm_pin.spec.sections; measured 3.4e-4 here)
    assert r.J == pytest.approx(saint_venant_J(w, h), rel=ROARK, abs=0)
    assert Rectangle(h, w).J == same(r.J)  # symmetric in w, h
    assert r.outer_size == h


#: the stated accuracy of Roark's torsion formula (pkm_pin.spec.sections: "error below ~0.5 %")
ROARK = 5e-3
#: sum over odd n of 1 / n^5, (1 - 2^-5) zeta(5): the thin-strip limit of the series
ODD_ZETA5 = 31 / 32 * 1.0369277551433699


def saint_venant_J(w, h, terms=200):
    """Exact torsion constant of a solid a x b rectangle (a >= b), Timoshenko & Goodier:
    J = a b^3 / 3 (1 - 192 b / (pi^5 a) sum_{n odd} tanh(n pi a / 2b) / n^5)."""
    a, b = max(w, h), min(w, h)
    s = sum(math.tanh(n * math.pi * a / (2 * b)) / n**5 for n in range(1, 2 * terms, 2))
    return a * b**3 / 3 * (1 - 192 / math.pi**5 * (b / a) * s)


def test_rectangle_torsion_against_exact_series():
    # tabulated: square k = 0.1406 a^4; a/b = 2: k = 0.229 a b^3 (Timoshenko & Goodier), to
    # half a unit of their last digit (the series' 200 terms: truncation ~ 1e-11)
    assert saint_venant_J(1.0, 1.0) == pytest.approx(0.1406, rel=0, abs=0.00005)
    assert saint_venant_J(2.0, 1.0) == pytest.approx(0.229 * 2.0, rel=0, abs=0.0005 * 2.0)
    # Roark's formula: its accuracy plus the table's rounding
    assert Rectangle(1.0, 1.0).J == pytest.approx(0.1406, rel=ROARK, abs=0.00005)
    assert Rectangle(2.0, 1.0).J == pytest.approx(0.229 * 2.0, rel=ROARK, abs=0.0005 * 2.0)
    # thin strip: between a b^3 / 3 and a b^3 / 3 (1 - 3 c b / a), the bounds of the series
    # (0 < tanh <= 1), c = 192 ODD_ZETA5 / (3 pi^5) = 0.210083
    c = 192 * ODD_ZETA5 / (3 * math.pi**5)
    assert 100.0 / 3 * (1 - 3 * c / 100) < Rectangle(100.0, 1.0).J < 100.0 / 3
    # the approximate formula against the series at every aspect ratio (measured: at most
    # 1.82e-3, for the square)
    for ratio in (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 100.0):
        assert Rectangle(ratio, 1.0).J == pytest.approx(
            saint_venant_J(ratio, 1.0), rel=ROARK, abs=0
        )
    # at 100:1 (tanh(n pi a / 2b) = 1 to 1e-68) the error is the coefficient's: 0.21 against the
    # series' 192 ODD_ZETA5 / (3 pi^5) = 0.210083, relative (c - 0.21) (b/a) / (1/3 - 0.21 b/a);
    # next terms: Roark's b^4 / (12 a^4) (4e-12 of it) and the 200-term truncation (~1e-11 /
    # 2.5e-6)
    lead = (c - 0.21) * 0.01 / (1 / 3 - 0.21 * 0.01)
    J = Rectangle(100.0, 1.0).J
    assert J / saint_venant_J(100.0, 1.0) - 1 == pytest.approx(lead, rel=1e-4, abs=0)


def test_square_tube_bredt_by_hand():
    # 50 x 50 x 5 mm: median side 45 mm, Am = 2025 mm^2, pm = 180 mm,
    # J = 4 * 2025^2 * 5 / 180 = 455 625 mm^4
    s = RectTube(0.05, 0.05, 0.005)
    assert s.J == same(455625e-12)
    # A = 50^2 - 40^2 = 900 mm^2; I = (50^4 - 40^4)/12 = 307 500 mm^4 (cancellations)
    assert s.A == same(900e-6, 2500e-6, 1600e-6)
    assert s.Iy == s.Iz == same(307500e-12, 6250000e-12 / 12, 2560000e-12 / 12)
    assert s.Ip == same(615000e-12, 6250000e-12 / 6, 2560000e-12 / 6)
    assert s.outer_size == 0.05


def test_rect_tube_difference_of_rectangles():
    w, h, t = 0.04, 0.08, 0.003
    s = RectTube(w, h, t)
    outer, inner = Rectangle(w, h), Rectangle(w - 2 * t, h - 2 * t)
    assert s.A == same(outer.A - inner.A, outer.A, inner.A)
    assert s.Iy == same(outer.Iy - inner.Iy, outer.Iy, inner.Iy)
    assert s.Iz == same(outer.Iz - inner.Iz, outer.Iz, inner.Iz)
    # Bredt: J = 4 Am^2 t / pm, Am and pm the area enclosed by and the length of the median line
    Am, pm = (w - t) * (h - t), 2 * ((w - t) + (h - t))
    assert s.J == same(4 * Am**2 * t / pm)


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
