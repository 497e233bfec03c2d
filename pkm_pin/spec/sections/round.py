"""Round sections: the solid :class:`Circle` and the :class:`Tube`."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pkm_pin.errors import SpecError
from pkm_pin.spec.sections.base import Section

__all__ = ["Circle", "Tube"]

#: pi as the derivatives have always written it (the same bits as math.pi)
PI = 3.141592653589793


class _Round(Section):
    """A section with circular symmetry: ``Iz = Iy`` and ``J = 2 Iy = Ip`` (exact)."""

    @property
    def Iz(self) -> float:
        return self.Iy

    @property
    def J(self) -> float:
        return 2.0 * self.Iy

    def bending_peak(self, My, Mz):
        """``hypot(My, Mz) c / I`` at the outer radius ``c`` (the bending axis turns with the
        moment)."""
        return (My * My + Mz * Mz) ** 0.5 * (0.5 * self.outer_size) / self.Iy

    @property
    def torsion_modulus(self) -> float:
        """``J / c``: the shear ``T c / J`` at the outer radius ``c`` (exact)."""
        return self.J / (0.5 * self.outer_size)


@dataclass(frozen=True)
class Circle(_Round):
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
    def outer_size(self) -> float:
        return self.diameter

    def shear_coefficients(self, nu: float) -> tuple[float, float]:
        """Cowper's solid circle ``k = 6 (1 + nu) / (7 + 6 nu)`` (0.886 at nu = 0.3)."""
        k = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
        return k, k

    def derivative(self, key: str) -> tuple[float, float, float, float]:
        """``dA/dd = pi d / 2``, ``dI/dd = pi d^3 / 16``, ``dJ = 2 dI``."""
        d = self.diameter
        dI = PI * d**3 / 16.0
        return PI * d / 2.0, dI, dI, 2.0 * dI


@dataclass(frozen=True)
class Tube(_Round):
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

    def derivative(self, key: str) -> tuple[float, float, float, float]:
        """With ``d = D - 2 t``: ``dA/dD = pi (D - d) / 2``, ``dA/dt = pi d``,
        ``dI/dD = pi (D^3 - d^3) / 16``, ``dI/dt = pi d^3 / 8``, ``dJ = 2 dI``."""
        D, d = self.outer_diameter, self.inner_diameter
        if key == "outer_diameter":
            dA, dI = PI * (D - d) / 2.0, PI * (D**3 - d**3) / 16.0
        else:
            dA, dI = PI * d, PI * d**3 / 8.0
        return dA, dI, dI, 2.0 * dI
