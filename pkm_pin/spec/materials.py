"""Linear elastic isotropic materials for the beam elements.

A :class:`Material` holds Young's modulus ``E`` (Pa), the shear modulus ``G`` (Pa) and the mass
density ``rho`` (kg/m^3). Poisson's ratio follows from isotropy, ``nu = E / (2 G) - 1``.
Named presets live in :data:`MATERIALS`; :func:`get_material` looks them up and
:func:`material_from_dict` builds a material from a TOML table. (``PRESETS``, their former
name, is a deprecated alias of :data:`MATERIALS`.)
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field

from pkm_pin.deprecation import module_aliases
from pkm_pin.errors import SpecError, UnknownNameError

_NU_TOL = 1e-12  # round-off allowance on nu <= 0.5 (from_nu(E, 0.5) may give 0.5000000000000001)


def _real(what: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise SpecError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SpecError(f"{what} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SpecError(f"{what} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class Material:
    """A linear elastic isotropic material.

    Poisson's ratio is derived from the isotropy relation ``G = E / (2 (1 + nu))``, i.e.
    ``nu = E / (2 G) - 1`` (dimensionless); it must lie in (-1, 0.5] (thermodynamic stability
    and incompressibility limit), so ``E/3 <= G < inf``.

    Args:
        E: Young's modulus (Pa), > 0.
        G: Shear modulus (Pa), > 0.
        rho: Mass density (kg/m^3), >= 0 (0 gives a massless beam).
        name: Free label, e.g. the preset name ("" if anonymous).
        yield_strength: Yield (or 0.2 % proof) strength (Pa), > 0, or None (not given; a
            brittle material such as a CFRP laminate has none): the stress reports'
            safety factor ``yield_strength / max von Mises``. Not a stiffness or mass property.
        nu_held: The material was given by Poisson's ratio (``from_nu``, a TOML table with
            ``nu``): a design change of ``E`` holds ``nu`` (G moves with E), as editing ``E``
            in its TOML does; otherwise (given by ``G``) it holds ``G``. Not compared.

    Raises:
        SpecError: For a non-finite, non-positive or inconsistent value (the message names it).
    """

    E: float
    G: float
    rho: float
    name: str = ""
    yield_strength: float | None = None
    nu_held: bool = field(default=False, compare=False)

    def __post_init__(self) -> None:
        label = f"material {self.name!r}: " if self.name else "material: "
        E = _real(label + "E (Pa)", self.E)
        G = _real(label + "G (Pa)", self.G)
        rho = _real(label + "rho (kg/m^3)", self.rho)
        if E <= 0.0:
            raise SpecError(f"{label}Young's modulus E must be > 0 Pa, got {E!r}")
        if G <= 0.0:
            raise SpecError(f"{label}shear modulus G must be > 0 Pa, got {G!r}")
        if rho < 0.0:
            raise SpecError(f"{label}density rho must be >= 0 kg/m^3, got {rho!r}")
        if not isinstance(self.name, str):
            raise SpecError(f"material name must be a string, got {self.name!r}")
        nu = E / (2.0 * G) - 1.0
        if nu > 0.5 + _NU_TOL:
            raise SpecError(
                f"{label}E={E!r} Pa and G={G!r} Pa give Poisson's ratio nu = E/(2G) - 1 = "
                f"{nu:.6g}, outside (-1, 0.5]; G must be >= E/3 = {E / 3.0:.6g} Pa"
            )
        if self.yield_strength is not None:
            sy = _real(label + "yield_strength (Pa)", self.yield_strength)
            if sy <= 0.0:
                raise SpecError(f"{label}yield_strength must be > 0 Pa, got {sy!r}")
            object.__setattr__(self, "yield_strength", sy)
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "rho", rho)

    @property
    def nu(self) -> float:
        """Poisson's ratio ``nu = E / (2 G) - 1`` (dimensionless)."""
        return self.E / (2.0 * self.G) - 1.0

    @classmethod
    def from_nu(
        cls, E: float, nu: float, rho: float, name: str = "", yield_strength: float | None = None
    ) -> Material:
        """Build a material from Young's modulus and Poisson's ratio.

        ``G = E / (2 (1 + nu))``.

        Args:
            E: Young's modulus (Pa), > 0.
            nu: Poisson's ratio (dimensionless), in (-1, 0.5].
            rho: Mass density (kg/m^3), >= 0.
            name: Free label.
            yield_strength: Yield strength (Pa) or None.

        Raises:
            SpecError: If a value is non-physical.
        """
        label = f"material {name!r}: " if name else "material: "
        nu = _real(label + "nu", nu)
        if not -1.0 < nu <= 0.5:
            raise SpecError(f"{label}Poisson's ratio nu must be in (-1, 0.5], got {nu!r}")
        E = _real(label + "E (Pa)", E)
        G = E / (2.0 * (1.0 + nu))
        return cls(E=E, G=G, rho=rho, name=name, yield_strength=yield_strength, nu_held=True)

    def as_dict(self) -> dict[str, float]:
        """The TOML table of this material: ``{"E": ..., "G": ..., "rho": ...}`` (exact floats),
        plus ``yield_strength`` when given."""
        out = {"E": self.E, "G": self.G, "rho": self.rho}
        if self.yield_strength is not None:
            out["yield_strength"] = self.yield_strength
        return out


#: Named materials. Nominal handbook values; give your own for a real design. Yield strengths
#: are typical minimum values of one common grade (sources in docs/modelling.md).
#:
#: - ``steel``: structural carbon steel, E = 210 GPa, nu = 0.30, rho = 7850 kg/m^3, yield
#:   235 MPa (S235, EN 10025-2).
#: - ``stainless_steel``: AISI 304, E = 193 GPa, nu = 0.29, rho = 8000 kg/m^3, yield 205 MPa
#:   (0.2 % proof, ASTM A240).
#: - ``aluminium`` (alias ``aluminum``): wrought alloy (6061/7075 class), E = 70 GPa,
#:   nu = 0.33, rho = 2700 kg/m^3, yield 240 MPa (6061-T6 extrusions, ASTM B221 minimum).
#: - ``titanium``: Ti-6Al-4V, E = 114 GPa, nu = 0.34, rho = 4430 kg/m^3, yield 828 MPa
#:   (grade 5 annealed, ASTM B348 minimum).
#: - ``cfrp``: quasi-isotropic [0/+-45/90]s carbon/epoxy laminate tube, in-plane
#:   E = 70 GPa, G = 27 GPa (so nu ~ 0.30), rho = 1600 kg/m^3. Real tubes vary widely
#:   (axial E from ~50 GPa to over 150 GPa for fibre-dominated lay-ups): prefer measured values.
#:   No yield strength: a laminate fails by ply criteria, not by von Mises yield.
MATERIALS: dict[str, Material] = {
    "steel": Material.from_nu(2.1e11, 0.30, 7850.0, name="steel", yield_strength=2.35e8),
    "stainless_steel": Material.from_nu(
        1.93e11, 0.29, 8000.0, name="stainless_steel", yield_strength=2.05e8
    ),
    "aluminium": Material.from_nu(7.0e10, 0.33, 2700.0, name="aluminium", yield_strength=2.4e8),
    "titanium": Material.from_nu(1.14e11, 0.34, 4430.0, name="titanium", yield_strength=8.28e8),
    "cfrp": Material(E=7.0e10, G=2.7e10, rho=1600.0, name="cfrp"),
}
MATERIALS["aluminum"] = MATERIALS["aluminium"]

#: the deprecated names of this module (``PRESETS``: :data:`MATERIALS`)
__getattr__ = module_aliases(__name__, {"PRESETS": "MATERIALS"})


def get_material(name: str) -> Material:
    """Return the preset material called ``name`` (case-insensitive).

    Args:
        name: A key of :data:`MATERIALS` ("steel", "aluminium", "aluminum", "titanium",
            "cfrp", ...).

    Raises:
        UnknownNameError: If there is no such preset (the message lists the presets).
    """
    key = name.strip().lower() if isinstance(name, str) else name
    try:
        return MATERIALS[key]
    except (KeyError, TypeError):
        raise UnknownNameError("material", str(name), MATERIALS) from None


MATERIAL_KEYS = ("E", "G", "nu", "rho", "yield_strength")


def material_from_dict(d: Mapping[str, object], name: str = "") -> Material:
    """Build a material from a TOML table ``{E = ..., nu = ... (or G = ...), rho = ...}``.

    Args:
        d: Mapping with ``E`` (Pa), exactly one of ``nu`` (dimensionless) or ``G`` (Pa),
            ``rho`` (kg/m^3) and optionally ``yield_strength`` (Pa).
        name: Label of the material (the TOML table name), "" for an inline table.

    Raises:
        SpecError: For an unknown or missing key, both or neither of ``nu``/``G``, or a
            non-physical value.
    """
    label = f"material {name!r}" if name else "material table"
    if not isinstance(d, Mapping):
        raise SpecError(f"{label} must be a table {{E=..., nu=... or G=..., rho=...}}, got {d!r}")
    unknown = sorted(set(d) - set(MATERIAL_KEYS))
    if unknown:
        raise SpecError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in {label}; "
            f"valid keys: {', '.join(MATERIAL_KEYS)}"
        )
    missing = [k for k in ("E", "rho") if k not in d]
    if missing:
        raise SpecError(f"{label} misses key(s) {', '.join(missing)} (needs E, nu or G, rho)")
    if ("nu" in d) == ("G" in d):
        raise SpecError(
            f"{label} needs exactly one of 'nu' or 'G', got {'both' if 'nu' in d else 'neither'}"
        )
    sy = d.get("yield_strength")
    if "nu" in d:
        return Material.from_nu(d["E"], d["nu"], d["rho"], name=name, yield_strength=sy)
    return Material(E=d["E"], G=d["G"], rho=d["rho"], name=name, yield_strength=sy)
