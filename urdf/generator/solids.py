"""Solid links of the generator: flexible tubes and rigid boxes, discs, shafts and spheres,
with closed-form masses and inertias checked against the package's section properties."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pkm_pin.spec import Circle, Rectangle, Section, Tube, get_material

from .linalg import PI, Rz, fmt
from .model import Link


def density(material: str) -> float:
    """Mass density of a preset material.

    Args:
        material: Name of a ``pkm_pin.spec.materials.MATERIALS`` entry ("steel", "aluminium").

    Returns:
        rho (kg/m^3).
    """
    return get_material(material).rho


def mm(section: Tube) -> str:
    """``"D x t"`` of a tube section in mm, e.g. ``"40 x 3"``."""
    return f"{section.outer_diameter * 1e3:g} x {section.thickness * 1e3:g}"


def prism_inertia(section: Section, length: float, rho: float) -> tuple[float, ...]:
    """Mass and inertia of a straight prism of a package section (the package's formulas).

    Args:
        section: Cross-section (local y, z across the prism axis).
        length: Prism length along its axis (m).
        rho: Density (kg/m^3).

    Returns:
        (m, axial, about local y, about local z): kg and kg m^2 about the centre of mass;
        ``m = rho A L``, axial ``rho L Ip``, transverse ``rho L Iy + m L^2 / 12``.
    """
    m = rho * section.A * length
    return (
        m,
        rho * length * section.Ip,
        rho * length * section.Iy + m * length**2 / 12,
        rho * length * section.Iz + m * length**2 / 12,
    )


def _agrees(values, section: Section, length: float, rho: float) -> bool:
    """True if closed-form (m, axial, about y, about z) match :func:`prism_inertia` to 1e-12."""
    ref = prism_inertia(section, length, rho)
    return all(math.isclose(a, b, rel_tol=1e-12) for a, b in zip(values, ref))


def tube(name: str, L: float, section: Tube, material: str, toml: tuple = ()) -> Link:
    """A flexible tube along +x from the link origin.

    Closed-form mass and inertia (``rho pi (ro^2 - ri^2) L``; ``prism_inertia`` gives the
    same to 1e-12 but other last digits than the shipped files).

    Args:
        name: Link name.
        L: Length (m).
        section: Tube section (outer diameter D, wall t, m).
        material: Preset name.
        toml: Keys written in its ``[links.<name>]`` table: "material" and/or "section"
            (empty: the link takes the ``[defaults]``).

    Returns:
        The link (role "flexible").
    """
    ro, ri = section.outer_diameter / 2, section.inner_diameter / 2
    rho = density(material)
    m = rho * PI * (ro**2 - ri**2) * L
    ia = m * (ro**2 + ri**2) / 2
    it = m * (3 * (ro**2 + ri**2) + L**2) / 12
    assert _agrees((m, ia, it, it), section, L, rho), name
    keys = {"material": material, "section": section}
    return Link(
        name,
        m,
        (L / 2, 0.0, 0.0),
        (ia, it, it, 0.0, 0.0, 0.0),
        f'<cylinder radius="{ro!r}" length="{L!r}"/>',
        (L / 2, 0.0, 0.0),
        (0.0, PI / 2, 0.0),
        "flexible",
        {k: keys[k] for k in toml},
        f"{material} tube {mm(section)} mm, L = {L!r} m, m = {m:.4f} kg",
    )


def box(
    name: str, size, center, material: str, doc=None, role: str = "rigid", yaw: float = 0.0
) -> Link:
    """A solid box, sides ``size`` along the link axes turned by ``yaw`` about z.

    Mass from the package (``Rectangle(a, b).A c rho``); inertia in closed form
    (``m (b^2 + c^2) / 12``, ...), checked against ``prism_inertia``.

    Args:
        name: Link name.
        size: Sides (a, b, c) (m).
        center: Box centre in the link frame (m).
        material: Preset name.
        doc: Comment, or a function of the mass (kg) giving it; None: a generic one.
        role: "rigid" or "ground".
        yaw: Turn of the box about the link z axis (rad).
    """
    a, b, c = size
    rho = density(material)
    m = prism_inertia(Rectangle(a, b), c, rho)[0]
    diag = [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]
    assert _agrees((m, diag[2], diag[0], diag[1]), Rectangle(a, b), c, rho), name
    R = Rz(yaw)
    Ic = R @ np.diag(diag) @ R.T
    if doc is None:
        doc = f"{material} box {a * 1e3:g} x {b * 1e3:g} x {c * 1e3:g} mm, m = {m:.4f} kg"
    return Link(
        name,
        m,
        tuple(center),
        (Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]),
        f'<box size="{fmt(size)}"/>',
        tuple(center),
        (0.0, 0.0, yaw),
        role,
        {},
        doc(m) if callable(doc) else doc,
    )


def disc(
    name: str, radius: float, thickness: float, center, material: str, doc=None, role: str = "rigid"
) -> Link:
    """A solid cylinder with its axis along the link z axis.

    Closed-form mass and inertia, checked against ``prism_inertia`` of ``Circle``.

    Args:
        name: Link name.
        radius, thickness: Radius and length along z (m).
        center: Centre in the link frame (m).
        material: Preset name.
        doc: Comment, or a function of the mass (kg) giving it; None: a generic one.
        role: "rigid" or "ground".
    """
    rho = density(material)
    m = rho * PI * radius**2 * thickness
    ixx = m * (3 * radius**2 + thickness**2) / 12
    assert _agrees((m, m * radius**2 / 2, ixx, ixx), Circle(2 * radius), thickness, rho), name
    if doc is None:
        doc = f"{material} disc r = {radius * 1e3:g} mm, h = {thickness * 1e3:g} mm, m = {m:.4f} kg"
    return Link(
        name,
        m,
        tuple(center),
        (ixx, ixx, m * radius**2 / 2, 0.0, 0.0, 0.0),
        f'<cylinder radius="{radius!r}" length="{thickness!r}"/>',
        tuple(center),
        (0.0, 0.0, 0.0),
        role,
        {},
        doc(m) if callable(doc) else doc,
    )


def shaft_y(name: str, radius: float, length: float, material: str, doc) -> Link:
    """A rigid solid shaft along the link y axis, centred at the link origin.

    Mass from the package (``Circle(2 r).A length rho``); inertia in closed form, checked
    against ``prism_inertia``.

    Args:
        name: Link name.
        radius, length: Shaft radius and length (m).
        material: Preset name.
        doc: A function of the mass (kg) giving the comment.
    """
    rho = density(material)
    m = prism_inertia(Circle(2 * radius), length, rho)[0]
    it = m * (3 * radius * radius + length**2) / 12
    ia = m * radius * radius / 2
    assert _agrees((m, ia, it, it), Circle(2 * radius), length, rho), name
    return Link(
        name,
        m,
        (0.0, 0.0, 0.0),
        (it, ia, it, 0.0, 0.0, 0.0),
        f'<cylinder radius="{radius!r}" length="{length!r}"/>',
        (0, 0, 0),
        (PI / 2, 0, 0),
        "rigid",
        {},
        doc(m),
    )


def sphere(name: str, radius: float, material: str, doc=None) -> Link:
    """A rigid solid sphere centred at the link origin (``m = rho 4/3 pi r^3``, ``2/5 m r^2``).

    Args:
        name: Link name.
        radius: Radius (m).
        material: Preset name.
        doc: Comment, or a function of the generic comment giving it; None: the generic one.
    """
    m = density(material) * 4 / 3 * PI * radius**3
    i = 2 / 5 * m * radius**2
    text = f"{material} sphere r = {radius * 1e3:g} mm, m = {m:.4f} kg"
    return Link(
        name,
        m,
        (0.0, 0.0, 0.0),
        (i, i, i, 0.0, 0.0, 0.0),
        f'<sphere radius="{radius!r}"/>',
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        "rigid",
        {},
        doc(text) if callable(doc) else text if doc is None else doc,
    )


def massless(link: Link, doc: str) -> Link:
    """The same link shape without mass or inertia (a kinematic intermediate, role "frame")."""
    return dataclasses.replace(link, mass=0.0, inertia=(0.0,) * 6, role="frame", doc=doc)
