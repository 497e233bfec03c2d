"""Rectangular sections: the solid :class:`Rectangle` and the box :class:`RectTube`."""

from __future__ import annotations

from dataclasses import dataclass

from pkm_pin.errors import SpecError
from pkm_pin.spec.sections.base import Section

__all__ = ["RectTube", "Rectangle"]


def _rect_torsion(a: float, b: float) -> float:
    """Saint-Venant constant of a solid a x b rectangle (m^4), Roark's approximation.

    ``J = a b^3 (1/3 - 0.21 (b/a) (1 - b^4 / (12 a^4)))`` with ``a >= b``; error < ~0.5 %
    against the exact series (square: 0.1408 a^4 vs exact 0.1406 a^4; thin strip: a b^3/3).
    """
    a, b = max(a, b), min(a, b)
    return a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - b**4 / (12.0 * a**4)))


@dataclass(frozen=True)
class _Rectangular(Section):
    """A section of width along local y and height along local z: its corners carry the
    largest bending stress ``|My| (h/2) / Iy + |Mz| (w/2) / Iz``."""

    def bending_peak(self, My, Mz):
        return abs(My) * (0.5 * self.height) / self.Iy + abs(Mz) * (0.5 * self.width) / self.Iz


@dataclass(frozen=True)
class Rectangle(_Rectangular):
    """Solid rectangular section, width along local y, height along local z.

    ``A = w h``, ``Iy = w h^3 / 12``, ``Iz = h w^3 / 12``; torsion constant by Roark's
    approximation of the Saint-Venant series, with ``a = max(w, h)``, ``b = min(w, h)``:
    ``J = a b^3 (1/3 - 0.21 (b/a) (1 - b^4 / (12 a^4)))`` (error below ~0.5 %).

    Args:
        width: Side w along local y (m), > 0.
        height: Side h along local z (m), > 0.
    """

    width: float
    height: float
    shape = "rectangle"

    @property
    def A(self) -> float:
        return self.width * self.height

    @property
    def Iy(self) -> float:
        return self.width * self.height**3 / 12.0

    @property
    def Iz(self) -> float:
        return self.height * self.width**3 / 12.0

    @property
    def J(self) -> float:
        return _rect_torsion(self.width, self.height)

    @property
    def outer_size(self) -> float:
        return max(self.width, self.height)

    @property
    def torsion_modulus(self) -> float:
        """Roark's ``W_t = a^2 b^2 / (3 a + 1.8 b)`` (``a >= b`` the sides): the largest shear,
        at the middle of the long sides (Young & Budynas, *Roark's Formulas for Stress and
        Strain*, 7th ed., Table 10.7 case 4; a thin strip gives ``T / W_t = 3 T / (a b^2)``)."""
        a, b = max(self.width, self.height), min(self.width, self.height)
        return a * a * b * b / (3.0 * a + 1.8 * b)

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's rectangle ``k = 10 (1 + nu) / (12 + 11 nu)`` (0.850 at nu = 0.3), both
        directions (Cowper's value does not depend on the aspect ratio)."""
        k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
        return k, k

    def derivative(self, key: str) -> tuple[float, float, float, float]:
        """``A = w h``, ``Iy = w h^3 / 12``, ``Iz = h w^3 / 12`` and Roark's
        ``J = a b^3 / 3 - 0.21 b^4 + 0.0175 b^8 / a^4`` (``a = max(w, h)``, ``b = min``; at
        ``w = h`` the key being raised is taken as ``a``: the derivative for an increase)."""
        w, h = self.width, self.height
        if key == "width":
            dA, dIy, dIz = h, h**3 / 12.0, h * w**2 / 4.0
        else:
            dA, dIy, dIz = w, w * h**2 / 4.0, w**3 / 12.0
        mine, other = (w, h) if key == "width" else (h, w)
        if mine >= other:  # this key is the long side a
            a, b = mine, other
            dJ = b**3 / 3.0 - 0.07 * b**8 / a**5
        else:
            a, b = other, mine
            dJ = a * b**2 - 0.84 * b**3 + 0.14 * b**7 / a**4
        return dA, dIy, dIz, dJ


@dataclass(frozen=True)
class RectTube(_Rectangular):
    """Hollow rectangular section (box) of uniform wall thickness, width along y, height along z.

    ``A``, ``Iy``, ``Iz`` are exact, as the outer minus the inner rectangle
    (inner sides ``wi = w - 2 t``, ``hi = h - 2 t``): ``A = w h - wi hi``,
    ``Iy = (w h^3 - wi hi^3) / 12``, ``Iz = (h w^3 - hi wi^3) / 12``.
    ``J`` by Bredt's thin-wall formula on the median line:
    ``J = 4 Am^2 t / pm``, ``Am = (w - t)(h - t)`` (enclosed median area),
    ``pm = 2 ((w - t) + (h - t))`` (median perimeter); accurate for ``t`` well below the sides.

    Args:
        width: Outer side w along local y (m), > 0.
        height: Outer side h along local z (m), > 0.
        thickness: Wall thickness t (m), 0 < t < min(w, h)/2.
    """

    width: float
    height: float
    thickness: float
    shape = "rect_tube"

    def __post_init__(self) -> None:
        super().__post_init__()
        limit = min(self.width, self.height) / 2.0
        if self.thickness >= limit:
            raise SpecError(
                f"rect_tube thickness {self.thickness!r} m must be < min(width, height)/2 = "
                f"{limit!r} m (use a rectangle section for a solid bar)"
            )

    @property
    def A(self) -> float:
        wi, hi = self.width - 2.0 * self.thickness, self.height - 2.0 * self.thickness
        return self.width * self.height - wi * hi

    @property
    def Iy(self) -> float:
        wi, hi = self.width - 2.0 * self.thickness, self.height - 2.0 * self.thickness
        return (self.width * self.height**3 - wi * hi**3) / 12.0

    @property
    def Iz(self) -> float:
        wi, hi = self.width - 2.0 * self.thickness, self.height - 2.0 * self.thickness
        return (self.height * self.width**3 - hi * wi**3) / 12.0

    @property
    def J(self) -> float:
        t = self.thickness
        wm, hm = self.width - t, self.height - t
        return 4.0 * (wm * hm) ** 2 * t / (2.0 * (wm + hm))

    @property
    def outer_size(self) -> float:
        return max(self.width, self.height)

    @property
    def torsion_modulus(self) -> float:
        """Bredt's ``W_t = 2 Am t`` (``Am = (w - t)(h - t)``, the median area): the shear flow
        ``T / (2 Am)`` over the wall thickness (thin wall)."""
        t = self.thickness
        return 2.0 * (self.width - t) * (self.height - t) * t

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's thin-walled box, on the median lines (``wm = w - t``, ``hm = h - t``).

        For a shear force parallel to the webs of depth ``hw`` (flanges of width ``bf``, one
        thickness): ``m = n = bf / hw`` and
        ``k = 10 (1 + nu) (1 + 3 m)^2 / ((12 + 72 m + 150 m^2 + 90 m^3)
        + nu (11 + 66 m + 135 m^2 + 90 m^3) + 10 n^2 ((3 + nu) m + 3 m^2))``;
        ``kz`` has ``m = wm / hm``, ``ky`` ``m = hm / wm``. A square tube gives
        ``20 (1 + nu) / (48 + 39 nu)`` (0.436 at nu = 0.3); a thin-wall formula.
        """
        wm, hm = self.width - self.thickness, self.height - self.thickness
        return _box_k(nu, hm / wm), _box_k(nu, wm / hm)

    def derivative(self, key: str) -> tuple[float, float, float, float]:
        """The inner rectangle ``(w - 2 t) x (h - 2 t)`` subtracted, and Bredt's
        ``J = 2 (wm hm)^2 t / (wm + hm)``, ``wm = w - t``, ``hm = h - t``."""
        w, h, t = self.width, self.height, self.thickness
        wi, hi = w - 2.0 * t, h - 2.0 * t
        wm, hm = w - t, h - t
        P, S = wm * hm, wm + hm
        dJ_dwm = 2.0 * t * (2.0 * P * hm * S - P * P) / S**2
        dJ_dhm = 2.0 * t * (2.0 * P * wm * S - P * P) / S**2
        if key == "width":
            return h - hi, (h**3 - hi**3) / 12.0, (h * w**2 - hi * wi**2) / 4.0, dJ_dwm
        if key == "height":
            return w - wi, (w * h**2 - wi * hi**2) / 4.0, (w**3 - wi**3) / 12.0, dJ_dhm
        dA = 2.0 * (wi + hi)
        dIy = (2.0 * hi**3 + 6.0 * wi * hi**2) / 12.0
        dIz = (2.0 * wi**3 + 6.0 * hi * wi**2) / 12.0
        return dA, dIy, dIz, 2.0 * P * P / S - dJ_dwm - dJ_dhm


def _box_k(nu: float, m: float) -> float:
    """Cowper's thin-walled box, uniform wall (``m = n = flange width / web depth``)."""
    num = 10.0 * (1.0 + nu) * (1.0 + 3.0 * m) ** 2
    den = (12.0 + 72.0 * m + 150.0 * m**2 + 90.0 * m**3) + nu * (
        11.0 + 66.0 * m + 135.0 * m**2 + 90.0 * m**3
    )
    return num / (den + 10.0 * m**2 * ((3.0 + nu) * m + 3.0 * m**2))
