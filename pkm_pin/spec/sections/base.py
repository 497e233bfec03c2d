"""The base of the beam cross-sections: what every shape gives (:class:`Section`)."""

from __future__ import annotations

import math
import numbers
from dataclasses import fields

from pkm_pin.errors import SpecError

__all__ = ["Section", "positive_length"]


def positive_length(shape: str, what: str, value: object) -> float:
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
            object.__setattr__(
                self, f.name, positive_length(self.shape, f.name, getattr(self, f.name))
            )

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

    def peak_stresses(self, N, T, My, Mz):
        """Peak normal and torsional shear stresses of section resultants (arrays broadcast).

        The normal stress ``sigma = N / A + My z / Iy - Mz y / Iz`` at the extreme fibres
        (:meth:`bending_peak`) and the largest Saint-Venant shear ``tau = |T| / W_t`` of the
        torsion (:attr:`torsion_modulus`). Left out: the transverse shear of ``Vy``, ``Vz``
        (zero at the fibres of largest bending stress).

        Args:
            N: axial force (N), tension positive.
            T: torque (N m).
            My, Mz: bending moments about the section's y and z axes (N m).

        Returns:
            ``(sigma, tau)`` (Pa): the largest ``|sigma|`` over the section and ``tau``.
        """
        sigma = abs(N) / self.A + self.bending_peak(My, Mz)
        return sigma, abs(T) / self.torsion_modulus

    def bending_peak(self, My, Mz):
        """Largest ``|My z / Iy - Mz y / Iz|`` over the section (Pa); a rectangle's corner."""
        raise NotImplementedError(f"{type(self).__name__} gives no stresses")

    @property
    def torsion_modulus(self) -> float:
        """``W_t`` (m^3) of the largest torsional shear stress ``tau = T / W_t``."""
        raise NotImplementedError(f"{type(self).__name__} gives no stresses")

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

    def derivative(self, key: str) -> tuple[float, float, float, float]:
        """Exact derivatives ``(dA, dIy, dIz, dJ)`` of the properties w.r.t. the dimension
        ``key`` (one of the dataclass fields), in m, m^3, m^3, m^3 (per m of the dimension).

        Raises:
            NotImplementedError: A shape that gives no derivatives (a new one must).
        """
        raise NotImplementedError(f"{type(self).__name__} gives no property derivatives")

    def as_dict(self) -> dict[str, object]:
        """The TOML inline table of this section, e.g. ``{"shape": "circle", "diameter": 0.05}``."""
        return {"shape": self.shape, **{f.name: getattr(self, f.name) for f in fields(self)}}
