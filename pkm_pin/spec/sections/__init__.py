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

from pkm_pin.spec.sections.base import Section
from pkm_pin.spec.sections.rectangular import Rectangle, RectTube
from pkm_pin.spec.sections.round import Circle, Tube
from pkm_pin.spec.sections.table import SHAPES, section_from_dict

__all__ = ["SHAPES", "Circle", "RectTube", "Rectangle", "Section", "Tube", "section_from_dict"]
