"""Beam cross-sections and their properties.

Local axes of a beam: x along the beam axis, y and z in the section plane. Every section gives

- ``A``: area (m^2),
- ``Iy = int z^2 dA``, ``Iz = int y^2 dA``: second moments of area about local y and z (m^4),
- ``J``: Saint-Venant torsion constant (m^4), torsional stiffness ``G J``,
- ``Ip = Iy + Iz``: polar moment of area (m^4), for the torsional inertia ``rho Ip``,
- ``outer_size``: the largest outer dimension (m),
- ``shear_coefficients(nu)``: Timoshenko shear coefficients ``(ky, kz)`` (dimensionless),
  shear area ``k A``, after Cowper (1966) (see :meth:`Section.shear_coefficients`).

Shapes: :class:`Circle`, :class:`Tube`, :class:`Rectangle`, :class:`RectTube`;
:func:`section_from_dict` builds one from a TOML inline table.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields

from pkm_pin.errors import SpecError, UnknownNameError


def _length(shape: str, what: str, value: object) -> float:
    """Return ``value`` as a finite positive float (m), or raise SpecError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SpecError(f"{shape} {what} must be a real number (m), got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise SpecError(f"{shape} {what} must be finite and > 0 m, got {value!r}")
    return value


class Section:
    """Base class of the cross-sections (a frozen dataclass in every subclass).

    Subclasses define ``shape`` (the TOML name) and the properties ``A``, ``Iy``, ``Iz``, ``J``
    and ``outer_size``.
    """

    shape: str = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _length(self.shape, f.name, getattr(self, f.name)))

    @property
    def A(self) -> float:
        """Area (m^2)."""
        raise NotImplementedError

    @property
    def Iy(self) -> float:
        """Second moment of area about local y, ``int z^2 dA`` (m^4)."""
        raise NotImplementedError

    @property
    def Iz(self) -> float:
        """Second moment of area about local z, ``int y^2 dA`` (m^4)."""
        raise NotImplementedError

    @property
    def J(self) -> float:
        """Saint-Venant torsion constant (m^4)."""
        raise NotImplementedError

    @property
    def outer_size(self) -> float:
        """Largest outer dimension (m)."""
        raise NotImplementedError

    @property
    def Ip(self) -> float:
        """Polar moment of area ``Ip = Iy + Iz`` (m^4), used for torsional inertia ``rho Ip``."""
        return self.Iy + self.Iz

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Timoshenko shear coefficients ``(ky, kz)`` for Poisson's ratio ``nu``.

        ``ky A`` is the shear area for a shear force along local y (bending in the x-y plane,
        with ``Iz``), ``kz A`` along local z (x-z plane, ``Iy``). Values from G. R. Cowper,
        "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33 (1966)
        335-340, Table 1 (given in each subclass).

        Args:
            nu: Poisson's ratio (dimensionless), in (-1, 0.5].

        Returns:
            (ky, kz), each in (0, 1).
        """
        raise NotImplementedError(f"{type(self).__name__} gives no shear coefficients")

    def as_dict(self) -> dict[str, object]:
        """The TOML inline table of this section, e.g. ``{"shape": "circle", "diameter": 0.05}``."""
        return {"shape": self.shape, **{f.name: getattr(self, f.name) for f in fields(self)}}


@dataclass(frozen=True)
class Circle(Section):
    """Solid circular section.

    ``A = pi d^2 / 4``, ``Iy = Iz = pi d^4 / 64``, ``J = 2 Iy = pi d^4 / 32`` (exact).

    Args:
        diameter: Diameter d (m), > 0.
    """

    diameter: float
    shape = "circle"

    @property
    def A(self) -> float:
        return math.pi * self.diameter**2 / 4.0

    @property
    def Iy(self) -> float:
        return math.pi * self.diameter**4 / 64.0

    @property
    def Iz(self) -> float:
        return self.Iy

    @property
    def J(self) -> float:
        return 2.0 * self.Iy

    @property
    def outer_size(self) -> float:
        return self.diameter

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's solid circle ``k = 6 (1 + nu) / (7 + 6 nu)`` (0.886 at nu = 0.3)."""
        k = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
        return k, k


@dataclass(frozen=True)
class Tube(Section):
    """Hollow circular section (any wall thickness).

    With inner diameter ``d = D - 2 t``: ``A = pi (D^2 - d^2) / 4``,
    ``Iy = Iz = pi (D^4 - d^4) / 64``, ``J = 2 Iy`` (exact for circular sections).

    Args:
        outer_diameter: Outer diameter D (m), > 0.
        thickness: Wall thickness t (m), 0 < t < D/2 (use :class:`Circle` for a solid bar).
    """

    outer_diameter: float
    thickness: float
    shape = "tube"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.thickness >= self.outer_diameter / 2.0:
            raise SpecError(
                f"tube thickness {self.thickness!r} m must be < outer_diameter/2 = "
                f"{self.outer_diameter / 2.0!r} m (use a circle section for a solid bar)"
            )

    @property
    def inner_diameter(self) -> float:
        """Inner diameter ``D - 2 t`` (m)."""
        return self.outer_diameter - 2.0 * self.thickness

    @property
    def A(self) -> float:
        return math.pi * (self.outer_diameter**2 - self.inner_diameter**2) / 4.0

    @property
    def Iy(self) -> float:
        return math.pi * (self.outer_diameter**4 - self.inner_diameter**4) / 64.0

    @property
    def Iz(self) -> float:
        return self.Iy

    @property
    def J(self) -> float:
        return 2.0 * self.Iy

    @property
    def outer_size(self) -> float:
        return self.outer_diameter

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's hollow circle, ``m = d / D`` (inner over outer diameter):
        ``k = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2 + (20 + 12 nu) m^2)``;
        the solid circle at ``m = 0``, the thin tube ``2 (1 + nu) / (4 + 3 nu)`` as ``m -> 1``.
        """
        m2 = (self.inner_diameter / self.outer_diameter) ** 2
        k = 6.0 * (1.0 + nu) * (1.0 + m2) ** 2
        k /= (7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2
        return k, k


def _rect_torsion(a: float, b: float) -> float:
    """Saint-Venant constant of a solid a x b rectangle (m^4), Roark's approximation.

    ``J = a b^3 (1/3 - 0.21 (b/a) (1 - b^4 / (12 a^4)))`` with ``a >= b``; error < ~0.5 %
    against the exact series (square: 0.1408 a^4 vs exact 0.1406 a^4; thin strip: a b^3/3).
    """
    a, b = max(a, b), min(a, b)
    return a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - b**4 / (12.0 * a**4)))


@dataclass(frozen=True)
class Rectangle(Section):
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

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's rectangle ``k = 10 (1 + nu) / (12 + 11 nu)`` (0.850 at nu = 0.3), both
        directions (Cowper's value does not depend on the aspect ratio)."""
        k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
        return k, k


@dataclass(frozen=True)
class RectTube(Section):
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


def _box_k(nu: float, m: float) -> float:
    """Cowper's thin-walled box, uniform wall (``m = n = flange width / web depth``)."""
    num = 10.0 * (1.0 + nu) * (1.0 + 3.0 * m) ** 2
    den = (12.0 + 72.0 * m + 150.0 * m**2 + 90.0 * m**3) + nu * (
        11.0 + 66.0 * m + 135.0 * m**2 + 90.0 * m**3
    )
    return num / (den + 10.0 * m**2 * ((3.0 + nu) * m + 3.0 * m**2))


#: TOML shape name -> section class.
SHAPES: dict[str, type[Section]] = {c.shape: c for c in (Circle, Tube, Rectangle, RectTube)}


def section_from_dict(d: Mapping[str, object]) -> Section:
    """Build a section from a TOML inline table such as
    ``{ shape = "tube", outer_diameter = 0.06, thickness = 0.004 }`` (lengths in m).

    Shapes and keys: ``circle`` (diameter), ``tube`` (outer_diameter, thickness),
    ``rectangle`` (width, height), ``rect_tube`` (width, height, thickness).

    Raises:
        UnknownNameError: For an unknown ``shape`` (kind "section shape").
        SpecError: For a missing ``shape``, missing or extra keys (named), or a bad value.
    """
    if not isinstance(d, Mapping):
        raise SpecError(f"a section must be a table {{shape = ..., ...}}, got {d!r}")
    if "shape" not in d:
        raise SpecError(
            f"section table {dict(d)!r} misses the key 'shape' (one of {', '.join(SHAPES)})"
        )
    shape = d["shape"]
    if shape not in SHAPES:
        raise UnknownNameError("section shape", str(shape), SHAPES)
    cls = SHAPES[shape]
    names = [f.name for f in fields(cls)]
    given = set(d) - {"shape"}
    missing = [n for n in names if n not in given]
    extra = sorted(given - set(names))
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"missing key(s) {', '.join(missing)}")
        if extra:
            parts.append(f"unknown key(s) {', '.join(extra)}")
        raise SpecError(
            f"{shape} section: {'; '.join(parts)}; a {shape} takes shape, {', '.join(names)}"
        )
    return cls(**{n: d[n] for n in names})
