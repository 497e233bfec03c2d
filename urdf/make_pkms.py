#!/usr/bin/env python
"""Generate the shipped parallel kinematic machines (PKMs) of ``urdf/``.

    python urdf/make_pkms.py            # writes urdf/<stem>.urdf and urdf/<stem>.toml
    python urdf/make_pkms.py --out DIR  # the same files into DIR (used by the tests)
    python urdf/make_pkms.py --check    # also sample the workspace and print conditioning
    python urdf/make_pkms.py --variants --out DIR  # also the non-shipped variants (into DIR)

Every robot is an ordinary URDF whose joints form a spanning tree of the mechanism, plus the
``pkm:`` extension of ``urdf/README.md`` (loop joints, actuated joints, task frame, named poses)
and a TOML elastic specification beside it with the same stem. Dimensions below are the single
source of truth: the URDF inertias are computed from the same tube/box dimensions and
materials that the TOML gives to the elastic model (``mass = "material"``: beam mass
``rho A L``), so an outside FE model rebuilt from URDF + TOML sees the same robot.

Uses pinocchio, numpy and the package itself: materials from ``pkm_pin.spec.materials``,
sections (``Tube``, ``Circle``, ``Rectangle``) from ``pkm_pin.spec.sections``, the pinocchio
model with its loop frames and task from ``pkm_pin.robot.load_robot``, ``perpendicular`` from
``pkm_pin.geometry``; the written TOML is read back with ``pkm_pin.spec``, the written URDF
with ``load_robot`` (its poses closed by ``pkm_pin.kinematics``), and ``--check`` analyses
them with ``pkm_pin.kinematics``. The output is deterministic (no random numbers, numbers
written with ``repr`` so they read back bit for bit) and the shipped files are compared byte
for byte with it, which fixes three choices (see ``solve`` and the solid builders):

- the closed configurations of the named poses are solved here with a Gauss-Newton on
  pinocchio frame placements and Jacobians (loop residuals: 3 position rows + 2 axis-alignment
  rows per revolute, 3 rows per spherical; task residuals on the ``tcp`` frame), starting from
  an analytic guess, to |r| < 1e-13 (``pkm_pin.kinematics.solve_ik`` reaches the same
  configurations within ~1e-14 rad, with other last digits);
- all link inertias, and the tube and disc masses, use their closed forms (checked against
  ``prism_inertia``, the package's section properties, to 1e-12; written from those, some
  last digits would differ);
- ``nu`` of a material is written as the nominal value its preset was built from.

Units: m, kg, kg m^2, rad, Pa, kg/m^3. World frame: z up, the base plane is z = 0 and the
moving platform hangs below it.

Conventions used by all three robots
------------------------------------
- Every flexible link is a straight tube along its own +x axis, from its joint origin
  (0, 0, 0) to (L, 0, 0), where its child joint or its loop joint sits; URDF inertia of a thin
  walled tube is exact for the tube (``m = rho pi (D^2 - d^2)/4 L``, axial
  ``m (ro^2 + ri^2)/2``, transverse ``m (3 (ro^2 + ri^2) + L^2)/12`` about the centre).
- Rigid links (short Pi links, platforms, universal-joint crosses, ball housings) are solid
  boxes, cylinders or spheres of a named material; their URDF inertia is the solid's.
- Revolute axes are always +x, +y or +z of the joint frame (pinocchio RX/RY/RZ joints, nq = 1);
  joint limits are +-pi (pinocchio does not enforce them; they only keep nq = 1).
- ``q`` of a ``<pkm:pose>`` is in pinocchio's order, which is the order of the movable
  ``<joint>`` elements in the file (the generator writes them depth first, siblings sorted by
  joint name, which is the order ``pin.buildModelFromUrdf`` uses, and checks it).
- Loop joint frames: ``link_a`` / ``link_b`` origins in the link frames; at every closed
  configuration the two frames coincide up to the joint's own motion (a rotation about the
  axis for a revolute, any rotation for a spherical).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError
from pkm_pin.geometry import perpendicular
from pkm_pin.kinematics import (
    TASK_DOFS,
    actuated_indices,
    closure_jacobian,
    closure_residual,
    mobility,
    solve_ik,
    task_jacobian,
    task_residual,
)
from pkm_pin.kinematics.residuals import LWA, evaluate, frame_id
from pkm_pin.robot import load_robot
from pkm_pin.spec import (
    Circle,
    Material,
    Rectangle,
    Section,
    Tube,
    get_material,
    section_from_dict,
    spec_from_toml_string,
)

HERE = Path(__file__).resolve().parent
PI = math.pi


# ------------------------------------------------------------------------------- materials
def density(material: str) -> float:
    """Mass density of a preset material.

    Args:
        material: Name of a ``pkm_pin.spec.materials.PRESETS`` entry ("steel", "aluminium").

    Returns:
        rho (kg/m^3).
    """
    return get_material(material).rho


def material_table(material: str) -> dict[str, float]:
    """The ``[materials.<name>]`` TOML table of a preset: E (Pa), nu, rho (kg/m^3).

    The presets are built from E, nu and rho with ``G = E / (2 (1 + nu))``; ``Material.nu``
    returns ``E / (2 G) - 1``, which misses the nominal nu in the last digit (0.2999999999999998
    for steel), so nu is rounded to 12 digits and checked to rebuild the preset exactly.

    Args:
        material: Preset name.

    Returns:
        ``{"E": ..., "nu": ..., "rho": ...}``.
    """
    m = get_material(material)
    nu = round(m.nu, 12)
    assert Material.from_nu(m.E, nu, m.rho, name=m.name) == m, material
    return {"E": m.E, "nu": nu, "rho": m.rho}


# ------------------------------------------------------------------------ small linear algebra
def Rx(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about x by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about y by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about z by ``a`` (rad); exact for multiples of 90 degrees (no
    6e-17 round-off)."""
    k = a / (PI / 2)
    if abs(k - round(k)) < 1e-15:
        c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(round(k)) % 4]
    else:
        c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], float)


def elbow(A, La: float, T, Lb: float, side: float | None = None) -> np.ndarray:
    """Planar elbow point E with |E - A| = La and |T - E| = Lb.

    Args:
        A, T: (2,) end points (m), e.g. (r, z) in a leg plane.
        La, Lb: Link lengths A-E and E-T (m).
        side: +1 or -1: the solution on the left or right of A -> T; None: the one with the
            larger first coordinate (the one farther out).

    Returns:
        E (2,) (m).

    Raises:
        ValueError: |T - A| out of reach of the two links.
    """
    D = float(np.linalg.norm(T - A))
    if not abs(La - Lb) < D < La + Lb:
        raise ValueError(f"unreachable: |T - A| = {D:.4f} with links {La}, {Lb}")
    u = (T - A) / D
    x = (La**2 - Lb**2 + D**2) / (2 * D)
    h = math.sqrt(La**2 - x**2)
    cands = [A + x * u + sg * h * np.array([-u[1], u[0]]) for sg in (1.0, -1.0)]
    if side is not None:
        return cands[0 if side > 0 else 1]
    return max(cands, key=lambda E: E[0])


def rpy_of(R) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of R (R = Rz(yaw) Ry(pitch) Rx(roll)); zeros cleaned."""
    rpy = np.asarray(pin.rpy.matrixToRpy(np.asarray(R, float)), float)
    assert np.allclose(pin.rpy.rpyToMatrix(rpy), R, atol=1e-14)
    return tuple(0.0 if abs(v) < 1e-15 else float(v) for v in rpy)


def xyz_euler(R) -> tuple[float, float, float]:
    """Angles (a, b, c) (rad) with R = Rx(a) Ry(b) Rz(c)."""
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    assert np.allclose(Rx(a) @ Ry(b) @ Rz(c), R, atol=1e-12)
    return a, b, c


def clean(v) -> tuple[float, ...]:
    """Tuple of floats with |x| < 1e-15 set to 0 (written with repr: exact round trip)."""
    return tuple(0.0 if abs(float(x)) < 1e-15 else float(x) for x in np.ravel(v))


def fmt(v) -> str:
    """Space-separated ``repr`` of the cleaned values of ``v`` (a URDF vector attribute)."""
    return " ".join(repr(x) for x in clean(v))


def mm(section: Tube) -> str:
    """``"D x t"`` of a tube section in mm, e.g. ``"40 x 3"``."""
    return f"{section.outer_diameter * 1e3:g} x {section.thickness * 1e3:g}"


# ------------------------------------------------------------------------------ URDF objects
@dataclass
class Link:
    """A URDF link: inertial (mass (kg), CoM (m) and inertia about the CoM in the link frame
    (kg m^2)), one primitive shape used both as visual and collision, and its elastic role
    for the TOML (``toml``: the keys of its ``[links.<name>]`` table, ``"material"`` a preset
    name and ``"section"`` a :class:`~pkm_pin.spec.Section`)."""

    name: str
    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # ixx iyy izz ixy ixz iyz
    shape: str = ""  # XML of the geometry element, e.g. '<box size="..."/>'
    shape_xyz: tuple = (0.0, 0.0, 0.0)
    shape_rpy: tuple = (0.0, 0.0, 0.0)
    role: str = "frame"  # "flexible" | "rigid" | "ground" | "frame"
    toml: dict = field(default_factory=dict)  # [links.name] keys beyond flexible
    doc: str = ""


@dataclass
class Joint:
    """A URDF joint (origin xyz in m, rpy in rad; effort in N m, velocity in rad/s)."""

    name: str
    type: str  # revolute | fixed
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    effort: float = 1000.0
    velocity: float = 10.0
    doc: str = ""


@dataclass
class Loop:
    """A ``<pkm:loop_joint>``: joint frames on ``link_a`` and ``link_b`` (xyz in m, rpy in rad)."""

    name: str
    type: str  # revolute | spherical
    link_a: str
    xyz_a: tuple
    rpy_a: tuple
    link_b: str
    xyz_b: tuple
    rpy_b: tuple
    axis: tuple = (0.0, 0.0, 1.0)
    doc: str = ""


@dataclass
class Parts:
    """Links, joints, loop joints and home guesses (rad, by joint name) of a robot part."""

    links: list = field(default_factory=list)
    joints: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    guesses: dict = field(default_factory=dict)

    def add(self, *others: Parts) -> Parts:
        """Append the other parts (in order: links and loops are written in list order)."""
        for o in others:
            self.links += o.links
            self.joints += o.joints
            self.loops += o.loops
            self.guesses.update(o.guesses)
        return self


# ------------------------------------------------------------------------------- solid links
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
    return (m, rho * length * section.Ip, rho * length * section.Iy + m * length**2 / 12,
            rho * length * section.Iz + m * length**2 / 12)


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
    return Link(name, m, (L / 2, 0.0, 0.0), (ia, it, it, 0.0, 0.0, 0.0),
                f'<cylinder radius="{ro!r}" length="{L!r}"/>', (L / 2, 0.0, 0.0),
                (0.0, PI / 2, 0.0), "flexible", {k: keys[k] for k in toml},
                f"{material} tube {mm(section)} mm, L = {L!r} m, m = {m:.4f} kg")


def box(name: str, size, center, material: str, doc=None, role: str = "rigid",
        yaw: float = 0.0) -> Link:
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
    return Link(name, m, tuple(center),
                (Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]),
                f'<box size="{fmt(size)}"/>', tuple(center), (0.0, 0.0, yaw), role, {},
                doc(m) if callable(doc) else doc)


def disc(name: str, radius: float, thickness: float, center, material: str, doc=None,
         role: str = "rigid") -> Link:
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
        doc = (f"{material} disc r = {radius * 1e3:g} mm, h = {thickness * 1e3:g} mm, "
               f"m = {m:.4f} kg")
    return Link(name, m, tuple(center), (ixx, ixx, m * radius**2 / 2, 0.0, 0.0, 0.0),
                f'<cylinder radius="{radius!r}" length="{thickness!r}"/>', tuple(center),
                (0.0, 0.0, 0.0), role, {}, doc(m) if callable(doc) else doc)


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
    return Link(name, m, (0.0, 0.0, 0.0), (it, ia, it, 0.0, 0.0, 0.0),
                f'<cylinder radius="{radius!r}" length="{length!r}"/>', (0, 0, 0),
                (PI / 2, 0, 0), "rigid", {}, doc(m))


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
    return Link(name, m, (0.0, 0.0, 0.0), (i, i, i, 0.0, 0.0, 0.0),
                f'<sphere radius="{radius!r}"/>', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "rigid", {},
                doc(text) if callable(doc) else text if doc is None else doc)


def massless(link: Link, doc: str) -> Link:
    """The same link shape without mass or inertia (a kinematic intermediate, role "frame")."""
    return dataclasses.replace(link, mass=0.0, inertia=(0.0,) * 6, role="frame", doc=doc)


# ----------------------------------------------------------------------------------- a robot
@dataclass
class Mechanism:
    """A generated robot: its URDF parts, ``pkm:`` declarations and TOML data.

    Attributes:
        poses: Name -> (task target (m, rad), home guess (rad) by joint name or None:
            reached by continuation from the previous pose).
        toml_defaults: ``material`` (preset name), ``section`` (Tube), ``elements``.
        solved: Name -> closed q (rad, pinocchio order), filled by :func:`build`.
    """

    name: str
    doc: str
    links: list
    joints: list
    loops: list
    actuated: list
    task_frame: str
    task_dofs: str
    poses: dict
    toml_defaults: dict
    toml_doc: str = ""
    solved: dict = field(default_factory=dict)

    def ordered_joints(self) -> list[Joint]:
        """Depth first from the root, siblings sorted by joint name (pinocchio's URDF order)."""
        children = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append(j)
        childs = {j.child for j in self.joints}
        roots = [lk.name for lk in self.links if lk.name not in childs]
        assert len(roots) == 1, roots
        out = []

        def walk(link):
            """Append the joints below ``link``, depth first."""
            for j in sorted(children.get(link, []), key=lambda j: j.name):
                out.append(j)
                walk(j.child)

        walk(roots[0])
        assert len(out) == len(self.joints)
        return out

    def movable(self) -> list[str]:
        """Names of the movable joints, in file (= pinocchio) order."""
        return [j.name for j in self.ordered_joints() if j.type != "fixed"]


# ------------------------------------------------------------------------------ URDF writing
def _urdf_link(lk: Link) -> list[str]:
    """URDF lines of one link (comment, inertial, visual and collision)."""
    out = [f"  <!-- {lk.role}: {lk.doc} -->" if lk.doc else f"  <!-- {lk.role} -->",
           f'  <link name="{lk.name}">']
    if lk.mass > 0:
        ixx, iyy, izz, ixy, ixz, iyz = clean(lk.inertia)
        out += [f'    <inertial><origin xyz="{fmt(lk.com)}" rpy="0 0 0"/>'
                f'<mass value="{lk.mass!r}"/>',
                f'      <inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" ixy="{ixy!r}" '
                f'ixz="{ixz!r}" iyz="{iyz!r}"/></inertial>']
    if lk.shape:
        for tag in ("visual", "collision"):
            out.append(f'    <{tag}><origin xyz="{fmt(lk.shape_xyz)}" rpy="{fmt(lk.shape_rpy)}"/>'
                       f'<geometry>{lk.shape}</geometry></{tag}>')
    return out + ["  </link>"]


def _urdf_joint(j: Joint) -> list[str]:
    """URDF lines of one joint (comment, origin, axis and limits of a revolute)."""
    out = [f"  <!-- {j.doc} -->"] if j.doc else []
    out += [f'  <joint name="{j.name}" type="{j.type}"><parent link="{j.parent}"/>'
            f'<child link="{j.child}"/>',
            f'    <origin xyz="{fmt(j.xyz)}" rpy="{fmt(j.rpy)}"/>']
    if j.type != "fixed":
        out.append(f'    <axis xyz="{fmt(j.axis)}"/><limit lower="{-PI!r}" upper="{PI!r}" '
                   f'effort="{j.effort!r}" velocity="{j.velocity!r}"/>')
    return out + ["  </joint>"]


def _urdf_loop(c: Loop) -> list[str]:
    """Lines of one ``<pkm:loop_joint>``."""
    out = [f"  <!-- {c.doc} -->"] if c.doc else []
    out += [f'  <pkm:loop_joint name="{c.name}" type="{c.type}">',
            f'    <pkm:link_a link="{c.link_a}"><origin xyz="{fmt(c.xyz_a)}" '
            f'rpy="{fmt(c.rpy_a)}"/></pkm:link_a>',
            f'    <pkm:link_b link="{c.link_b}"><origin xyz="{fmt(c.xyz_b)}" '
            f'rpy="{fmt(c.rpy_b)}"/></pkm:link_b>']
    if c.type == "revolute":
        out.append(f'    <axis xyz="{fmt(c.axis)}"/>')
    return out + ["  </pkm:loop_joint>"]


def _urdf_poses(mech: Mechanism) -> list[str]:
    """Lines of the solved ``<pkm:pose>`` elements, each after a comment with q by name."""
    names, out = mech.movable(), []
    for pname, (task, _) in mech.poses.items():
        q = mech.solved[pname]
        values = ", ".join(f"{n} = {v:.6f}" for n, v in zip(names, q))
        out += [f"  <!-- pose {pname}: {values} -->",
                f'  <pkm:pose name="{pname}" q="{fmt(q)}" task="{fmt(task)}"/>']
    return out


def urdf_text(mech: Mechanism, with_poses: bool = True) -> str:
    """The URDF file of a mechanism (with its ``pkm:`` extension; poses once solved)."""
    doc = ("  " + s if s else "" for s in mech.doc.strip("\n").splitlines())
    lines = ['<?xml version="1.0"?>',
             f"<!-- {mech.name}: generated by urdf/make_pkms.py; do not edit by hand, "
             f"edit the script. -->",
             "<!--", *doc, "-->", f'<robot name="{mech.name}" xmlns:pkm="urn:pkm_pin">']
    for lk in mech.links:
        lines += _urdf_link(lk)
    for j in mech.ordered_joints():
        lines += _urdf_joint(j)
    lines.append("  <!-- ===== pkm: extension (urdf/README.md): loop joints, actuation, task, "
                 "poses ===== -->")
    for c in mech.loops:
        lines += _urdf_loop(c)
    lines += [f'  <pkm:actuated joints="{" ".join(mech.actuated)}"/>',
              f'  <pkm:task frame="{mech.task_frame}" dofs="{mech.task_dofs}"/>']
    if with_poses:
        lines += _urdf_poses(mech)
    lines.append("</robot>")
    text = "\n".join(lines) + "\n"
    assert all("--" not in c for c in re.findall(r"<!--(.*?)-->", text, re.S)), "'--' in a comment"
    return text


# ------------------------------------------------------------------------------ TOML writing
def _inline(section: Section) -> str:
    """TOML inline table of a section, from its ``as_dict`` (lengths in m)."""
    items = (f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}"
             for k, v in section.as_dict().items())
    return "{ " + ", ".join(items) + " }"


def _toml_link(lk: Link) -> list[str]:
    """The ``[links.<name>]`` table of a rigid or ground link, or of a flexible link that
    overrides the defaults; nothing for the others."""
    if lk.role in ("rigid", "ground"):
        return [f"[links.{lk.name}]           # {lk.role}: {lk.doc}", "flexible = false", ""]
    if lk.role != "flexible" or not lk.toml:
        return []
    out = [f"[links.{lk.name}]           # {lk.doc}"]
    if "material" in lk.toml:
        out.append(f'material = "{lk.toml["material"]}"')
    if "section" in lk.toml:
        out.append(f"section = {_inline(lk.toml['section'])}")
    if "elements" in lk.toml:
        out.append(f'elements = {lk.toml["elements"]!r}')
    return out + [""]


def toml_text(mech: Mechanism) -> str:
    """The TOML elastic specification of a mechanism (materials, defaults, links, joints)."""
    d = mech.toml_defaults
    out = [f"# Elastic specification of {mech.name} (urdf/{mech.name}.urdf), generated by",
           "# urdf/make_pkms.py: edit the script, not this file. Units: Pa, kg/m^3, m.",
           *("# " + s if s else "#" for s in mech.toml_doc.strip("\n").splitlines()), ""]
    used = sorted({d["material"]} | {lk.toml["material"] for lk in mech.links
                                     if "material" in lk.toml})
    for m in used:
        out += [f"[materials.{m}]", *(f"{k} = {v!r}" for k, v in material_table(m).items()), ""]
    out += ["[defaults]                 # every flexible link without its own [links.X] table",
            "flexible = true", f'material = "{d["material"]}"',
            f"section = {_inline(d['section'])}", f'elements = {d["elements"]!r}',
            'mass = "material"', ""]
    for lk in mech.links:
        out += _toml_link(lk)
    out += ["[joints]", 'default = "passive"        # every tree and loop joint not listed below',
            ""]
    for a in mech.actuated:
        out += [f"[joints.{a}]", 'state = "locked"           # actuated (locked for the modal '
                'analysis)', ""]
    return "\n".join(out)


def check_toml(mech: Mechanism, text: str) -> None:
    """Read the TOML back with ``pkm_pin.spec`` and check it gives the URDF's materials,
    sections and rigid links (AssertionError if not)."""
    spec = spec_from_toml_string(text, source=f"{mech.name}.toml")
    d = mech.toml_defaults
    assert spec.defaults.material == get_material(d["material"])
    assert spec.defaults.section == section_from_dict(d["section"].as_dict()) == d["section"]
    for lk in mech.links:
        over = spec.links.get(lk.name, {})
        if lk.role in ("rigid", "ground"):
            assert over == {"flexible": False}, lk.name
        for key, value in lk.toml.items():
            want = get_material(value) if key == "material" else value
            assert over[key] == want, (lk.name, key)


# ---------------------------------------------------------------------------- kinematics (GN)
class PoseSolver:
    """Gauss-Newton on the closure and task of a mechanism, on the pinocchio model that
    ``pkm_pin.robot.load_robot`` builds from its URDF (loop frames ``<loop>__a/b``, task)."""

    def __init__(self, mech: Mechanism):
        """Load the mechanism's URDF (without poses) with the package and check the joint
        order."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{mech.name}.urdf"
            path.write_text(urdf_text(mech, with_poses=False), encoding="utf-8")
            self.robot = load_robot(path, geometry=False)
        model, names = self.robot.model, mech.movable()
        assert list(model.names)[1:] == names, "pinocchio joint order != file order"
        assert model.nq == model.nv == len(names)
        self.names = names
        self.loops = [(lj, *(frame_id(self.robot, f) for f in lj.frame_names))
                      for lj in self.robot.loops]
        self.task = frame_id(self.robot, self.robot.task.frame)
        self.dofs = self.robot.task.dofs
        self.rows = [TASK_DOFS.index(d) for d in self.dofs]

    def q_of(self, by_name: dict) -> np.ndarray:
        """Configuration (rad, pinocchio order) from joint values by name (missing: 0)."""
        return np.array([by_name.get(n, 0.0) for n in self.names], float)

    def J(self, data, fid: int) -> np.ndarray:
        """(6, nv) LOCAL_WORLD_ALIGNED Jacobian ``[v; w]`` of frame ``fid`` in ``data``."""
        return pin.getFrameJacobian(self.robot.model, data, fid, LWA)

    def closure(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Stacked loop residual (m; cosines) and Jacobian in evaluated ``data``.

        Rows per loop joint: ``p_A - p_B`` (3), and for a revolute with axis e the cosines
        ``(R_A n_i) . (R_B e)`` of ``n1, n2 = perpendicular(e)`` (2).
        """
        rs, Js = [], []
        for lj, fa, fb in self.loops:
            Ma, Mb = data.oMf[fa], data.oMf[fb]
            Ja, Jb = self.J(data, fa), self.J(data, fb)
            rs.append(Ma.translation - Mb.translation)
            Js.append(Ja[:3] - Jb[:3])
            if lj.type == "revolute":
                e = np.array(lj.axis, float) / np.linalg.norm(lj.axis)
                eb = Mb.rotation @ e
                for w in perpendicular(e):
                    wa = Ma.rotation @ w
                    rs.append([wa @ eb])
                    Js.append(np.cross(wa, eb) @ (Ja[3:] - Jb[3:]))
        return np.concatenate(rs), np.vstack(Js)

    def task_rows(self, data, target) -> tuple[np.ndarray, np.ndarray]:
        """Task residual ``x - target`` (m, rad; angles wrapped to [-pi, pi)) and its rows of
        the frame Jacobian (``w`` for the angles)."""
        M = data.oMf[self.task]
        value = np.concatenate([M.translation, pin.rpy.matrixToRpy(M.rotation)])[self.rows]
        t = value - np.asarray(target, float)
        t = np.array([(a + PI) % (2 * PI) - PI if d.startswith("r") else a
                      for a, d in zip(t, self.dofs)])
        return t, self.J(data, self.task)[self.rows]

    def solve(self, q, target, tol: float = 1e-13, iters: int = 60) -> np.ndarray:
        """Gauss-Newton (minimum-norm steps, at most 0.2 rad per joint) on closure + task.

        Not ``pkm_pin.kinematics.solve_ik``: its Levenberg-Marquardt reaches the same
        configuration with other last digits (up to ~1e-14 rad here), and the shipped files
        are compared byte for byte with this generator's output.

        Args:
            q: Initial configuration (rad, pinocchio order).
            target: Task values (m, rad) in task dofs order.
            tol: Bound on |r| (m, cosines, rad).
            iters: Maximum number of steps.

        Returns:
            The closed configuration (rad), angles in [-pi, pi).

        Raises:
            RuntimeError: No convergence.
        """
        q = np.array(q, float)
        for _ in range(iters):
            data = evaluate(self.robot, q)
            rc, Jc = self.closure(data)
            rt, Jt = self.task_rows(data, target)
            r, J = np.concatenate([rc, rt]), np.vstack([Jc, Jt])
            if np.linalg.norm(r) < tol:
                return q
            dq = np.linalg.lstsq(J, r, rcond=1e-10)[0]
            q = q - dq * min(1.0, 0.2 / np.abs(dq).max())
            q = (q + PI) % (2 * PI) - PI
        raise RuntimeError(f"{self.robot.name}: Gauss-Newton did not converge "
                           f"(|r| = {np.linalg.norm(r):.3e})")


# ====================================================================== 1. Schoenflies 3T1R
# Dimensions (m). Leg i sits at psi_i = (i-1) 90 deg; its leg frame has x radial outward
# (r_i), y tangent to the base circle (e_i, the axis of the actuated and Pi joints), z up.
# Design notes (checked with --check and with pkm_pin's elastic model while choosing them):
# - the distal link absorbs the platform motion tangent to its leg by swinging about the two
#   vertical axes; it must be long compared with the platform offset p_plat[1] plus the
#   workspace half width (0.35 m against 0.10 + 0.20 m), else a leg reaches a serial
#   singularity (distal link tangent to the base circle) a few cm from home;
# - the couplers are inclined ~45 deg at home: with steep couplers the legs push the platform
#   almost vertically and the horizontal stiffness collapses (0.45 m couplers at 74 deg gave
#   1.3 mm/N along x, these give 0.055 mm/N);
# - legs 2 and 4 are mirror images of legs 1 and 3 (platform axes symmetric about both base
#   diagonals, symmetry group C2v). Four identical legs in 4-fold symmetry (C4, a "pinwheel":
#   arrangement="pinwheel", the non-shipped variant schoenflies_3t1r_pinwheel) are singular at
#   every pose on the central axis (x = y = 0, any z and rz, so at home), whatever the platform
#   offset: with its actuator locked a leg transmits one wrench within the 3T1R space (a force
#   on a line meeting the swivel and platform axes; its constraint couple about the radial axis
#   has no fz and no mz). A rotation about z keeps fz and the moment mz about the central axis,
#   so the four legs' wrenches have the same (fz, mz) and span one direction of that plane: the
#   screw about the central axis with vz fz + wz mz = 0 (pitch -mz/fz; pure rz when the distal
#   links point at the centre) is free. In group terms the four actuators carry the regular
#   representation A + B + E of C4, the 3T1R twists E (x, y) + 2 A (z, rz): one A is missing.
#   The mirror flips mz of legs 2 and 4 and keeps fz, so the (fz, mz) plane is spanned (C2v:
#   actuators A1 + A2 + B1 + B2 = twists vz + wz + (vx + vy) + (vx - vy)) and the locked robot
#   is rigid; the price is that C2v has only 1-D representations (no degenerate frequencies).
S3 = dict(
    base_side=0.90,      # square base plate, side (ground)
    R_base=0.40,         # actuated pivots A_i at R_base r_i, z = 0
    L_prox=0.35,         # proximal link (actuated arm), pivot A_i to elbow B_i
    prox=(Tube(0.040, 0.003), "steel"),      # tube D x t, material
    s_pi=0.08,           # Pi joint: hinge spacing on the input link I and the output link O
    L_coupler=0.50,      # Pi joint: coupler length (hinge to hinge)
    coupler=(Tube(0.025, 0.002), "aluminium"),
    pi_block=(0.03, 0.05, 0.10),  # I block: radial x along the hinge axes x along s (m)
    h_swivel=0.03,       # O: vertical swivel this far below O's lower Pi hinge
    L_dist=0.35,         # distal link, swivel axis on O to platform axis (horizontal)
    dist=(Tube(0.040, 0.003), "aluminium"),
    p_plat=(0.06, 0.10),  # platform axis of leg 1 in the platform frame (radial, tangential)
    plat=(0.28, 0.12, 0.012, "aluminium"),  # plate along the x = y diagonal: length, width, thick
    plat_c4=(0.22, 0.22, 0.012, "aluminium"),  # pinwheel variant: square plate (4-fold inertia)
    z_home=-0.50,        # platform (tcp) height at home
    gamma0=PI / 3,       # coupler inclination below the horizontal at q = 0 (zero configuration)
)


def s3_home(d: dict) -> dict:
    """Analytic home of a Schoenflies leg in its leg plane (refined by Gauss-Newton).

    The swivel point S_i lies on the leg plane, the distal link is horizontal from S_i to the
    platform axis P_i; the elbow B is the outer solution of |B - A| = L_prox and
    |top - (B + s/2 z)| = L_coupler, top being O's upper Pi hinge.

    Returns:
        ``sx`` radial coordinate of the swivel axis (m), ``alpha`` arm angle below the
        horizontal (rad), ``gamma`` coupler inclination below the horizontal, inward (rad).
    """
    s, h, L3 = d["s_pi"], d["h_swivel"], d["L_dist"]
    px, py = d["p_plat"]
    ty = py / L3
    sx = px + L3 * math.sqrt(1 - ty**2)
    top = np.array([sx, d["z_home"] + h + s])
    B = elbow(np.array([d["R_base"], 0.0]), d["L_prox"], top - [0, s / 2], d["L_coupler"])
    cvec = top - (B + [0, s / 2])
    return dict(sx=sx, alpha=math.atan2(-B[1], B[0] - d["R_base"]),
                gamma=math.atan2(-cvec[1], -cvec[0]))


def s3_sign(i: int, c4: bool) -> float:
    """+1, or -1 for the mirrored legs 2 and 4 of the C2v arrangement."""
    return 1.0 if i % 2 or c4 else -1.0


def s3_theta(i: int, d: dict, home: dict, c4: bool) -> float:
    """Home angle (rad) of leg i's distal link, direction (-cos th, -sin th) = (P - S)/L3."""
    px, py = d["p_plat"]
    return math.atan2(-s3_sign(i, c4) * py, home["sx"] - px)


def s3_base(d: dict) -> Link:
    """The square base plate above the actuated pivots (the clamped ground)."""
    side = d["base_side"]
    return box("base", (side, side, 0.03), (0, 0, 0.04), "aluminium", role="ground",
               doc=f"square aluminium base plate {side} x {side} x 0.03 m above the pivots "
                   f"(the clamped ground)")


def s3_arm(n: str, i: int, psi: float, d: dict, alpha: float) -> Parts:
    """Leg i's actuated revolute, proximal tube and passive elbow to the Pi input link I.

    Args:
        n: Leg name ("leg1"...).
        i: Leg number (1..4).
        psi: Leg angle about z (rad).
        d: Dimensions (``S3``).
        alpha: Home arm angle below the horizontal (rad).
    """
    sec, mat = d["prox"]
    return Parts(
        [tube(f"{n}_proximal", d["L_prox"], sec, mat, toml=("material", "section"))],
        [Joint(f"{n}_actuated", "revolute", "base", f"{n}_proximal",
               clean(Rz(psi) @ [d["R_base"], 0, 0]), (0.0, 0.0, psi), (0, 1, 0), 200.0, 10.0,
               doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent "
                   f"e_{i} (leg frame y); q > 0 lowers the arm"),
         Joint(f"{n}_elbow", "revolute", f"{n}_proximal", f"{n}_pi_in", (d["L_prox"], 0, 0),
               (0, 0, 0), (0, 1, 0),
               doc=f"{n}: passive revolute // e_{i} between the arm and the Pi input link I")],
        guesses={f"{n}_actuated": alpha, f"{n}_elbow": -alpha})


def s3_pi_links(n: str, d: dict) -> list[Link]:
    """The Pi joint's rigid blocks I and O and its two flexible couplers (in file order)."""
    s, h = d["s_pi"], d["h_swivel"]
    a, b, c = d["pi_block"]
    o_h = s + h + 0.02  # O block height: 10 mm above the upper hinge to 10 mm below the swivel
    sec, mat = d["coupler"]
    return [
        box(f"{n}_pi_in", (a, b, c), (0, 0, 0), "aluminium",
            doc=lambda m: f"Pi input link I: hinges at z = +-{s / 2!r} m, elbow at its centre; "
                          f"aluminium block 30 x 50 x 100 mm, m = {m:.4f} kg"),
        tube(f"{n}_coupler_top", d["L_coupler"], sec, mat),
        tube(f"{n}_coupler_bottom", d["L_coupler"], sec, mat),
        box(f"{n}_pi_out", (a, b, o_h), (0, 0, 0.01 - o_h / 2), "aluminium",
            doc=lambda m: f"Pi output link O: upper hinge at its origin, lower hinge at z = "
                          f"-{s!r}, swivel at z = -{s + h!r}; aluminium block 30 x 50 x "
                          f"{o_h * 1e3:g} mm, m = {m:.4f} kg"),
    ]


def s3_parallelogram(n: str, i: int, d: dict, gamma: float) -> Parts:
    """Leg i's Pi joint: I, two couplers and O, the lower coupler closing on O (loop joint).

    Args:
        n: Leg name.
        i: Leg number.
        d: Dimensions (``S3``).
        gamma: Home coupler inclination below the horizontal (rad).
    """
    s, L2 = d["s_pi"], d["L_coupler"]
    Rc = Rz(PI) @ Ry(d["gamma0"])  # coupler frame in the Pi input frame at q = 0
    joints = [
        Joint(f"{n}_pi_in_top", "revolute", f"{n}_pi_in", f"{n}_coupler_top", (0, 0, s / 2),
              rpy_of(Rc), (0, 1, 0), doc=f"{n}: Pi hinge I-upper coupler (axis // e_{i})"),
        Joint(f"{n}_pi_in_bottom", "revolute", f"{n}_pi_in", f"{n}_coupler_bottom",
              (0, 0, -s / 2), rpy_of(Rc), (0, 1, 0),
              doc=f"{n}: Pi hinge I-lower coupler (axis // e_{i})"),
        Joint(f"{n}_pi_out_top", "revolute", f"{n}_coupler_top", f"{n}_pi_out", (L2, 0, 0),
              rpy_of(Rc.T), (0, 1, 0), doc=f"{n}: Pi hinge upper coupler-O (axis // e_{i})"),
    ]
    loop = Loop(f"{n}_pi_out_bottom", "revolute", f"{n}_coupler_bottom", (L2, 0, 0),
                rpy_of(Rc.T), f"{n}_pi_out", (0, 0, -s), (0, 0, 0), (0, 1, 0),
                doc=f"{n}: Pi hinge lower coupler-O, closing the parallelogram (axis // e_{i})")
    swing = gamma - d["gamma0"]
    return Parts(s3_pi_links(n, d), joints, [loop],
                 {f"{n}_{k}": swing for k in ("pi_in_top", "pi_in_bottom", "pi_out_top")})


def s3_distal(n: str, i: int, psi: float, d: dict, sg: float, theta: float) -> Parts:
    """Leg i's swivel, distal tube and vertical revolute to the platform (a tree joint for
    leg 1, a loop joint for the others).

    Args:
        n: Leg name.
        i: Leg number.
        psi: Leg angle about z (rad).
        d: Dimensions (``S3``).
        sg: +1, or -1 for a mirrored leg.
        theta: Home swivel angle (rad).
    """
    s, h, L3 = d["s_pi"], d["h_swivel"], d["L_dist"]
    px, py = d["p_plat"]
    sec, mat = d["dist"]
    parts = Parts(
        [tube(f"{n}_distal", L3, sec, mat, toml=("material", "section"))],
        [Joint(f"{n}_swivel", "revolute", f"{n}_pi_out", f"{n}_distal", (0, 0, -(s + h)),
               (0, 0, PI), (0, 0, 1), doc=f"{n}: vertical revolute O-distal link")],
        guesses={f"{n}_swivel": theta})
    if i == 1:
        parts.joints.append(Joint("leg1_platform", "revolute", "leg1_distal", "platform",
                                  (L3, 0, 0), (0, 0, PI), (0, 0, 1),
                                  doc="leg1: vertical revolute distal link-platform (the tree "
                                      "reaches the platform through leg 1)"))
        parts.guesses["leg1_platform"] = -theta
    else:
        P = Rz(psi) @ [px, sg * py, 0] - np.array([px, py, 0])  # leg i's axis, platform frame
        parts.loops.append(Loop(f"{n}_platform", "revolute", f"{n}_distal", (L3, 0, 0),
                                (0, 0, PI), "platform", clean(P), (0, 0, psi), (0, 0, 1),
                                doc=f"{n}: vertical revolute distal link-platform, closing "
                                    f"leg {i} on the platform"))
    return parts


def s3_leg(i: int, d: dict, home: dict, c4: bool) -> Parts:
    """Leg i (1..4) at psi = (i-1) 90 deg: arm, Pi joint, distal link (see :func:`s3_arm`)."""
    psi = (i - 1) * PI / 2
    n = f"leg{i}"
    return Parts().add(s3_arm(n, i, psi, d, home["alpha"]),
                       s3_parallelogram(n, i, d, home["gamma"]),
                       s3_distal(n, i, psi, d, s3_sign(i, c4), s3_theta(i, d, home, c4)))


def s3_platform(d: dict, c4: bool) -> Parts:
    """The moving platform plate (its frame on leg 1's platform axis) and the tcp frame at its
    centre; a square plate for the pinwheel variant."""
    px, py = d["p_plat"]
    pl, pw, tp, pm = d["plat_c4" if c4 else "plat"]
    how = "square, sides along x and y" if c4 else "along the x = y diagonal"
    plate = box("platform", (pl, pw, tp), (-px, -py, 0), pm, yaw=0.0 if c4 else PI / 4,
                doc=lambda m: f"moving platform: {pm} plate {pl * 1e3:g} x {pw * 1e3:g} x "
                              f"{tp * 1e3:g} mm {how}, m = {m:.4f} kg; its frame is on leg 1's "
                              f"platform axis, ({px!r}, {py!r}) m from the centre")
    return Parts([plate, Link("tcp", doc="massless task frame at the platform centre")],
                 [Joint("tcp_joint", "fixed", "platform", "tcp", (-px, -py, 0), (0, 0, 0))])


def s3_platform_doc(d: dict, c4: bool) -> tuple[str, str]:
    """(platform paragraph, variant paragraph) of the Schoenflies URDF comment."""
    px, py = d["p_plat"]
    pl, pw, tp, pm = d["plat_c4" if c4 else "plat"]
    if not c4:
        return (f"platform: axis of leg i at Rz(psi_i) ({px}, +-{py}) m from the centre, + for "
                f"legs 1 and 3,\n"
                f"      - for legs 2 and 4 (mirror images): the platform axes are ({px}, {py}), "
                f"({py}, {px}),\n"
                f"      (-{px}, -{py}), (-{py}, -{px}) m, symmetric about both diagonals of the "
                f"base; rigid\n"
                f"      {pm} plate {pl} x {pw} x {tp} m along the x = y diagonal; tcp at its "
                f"centre, mid plane"), ""
    plat = (f"platform: axis of leg i at Rz(psi_i) ({px}, {py}) m from the centre (all four "
            f"legs alike,\n"
            f"      a pinwheel: the distal links are offset tangentially in the same sense); "
            f"rigid {pm}\n"
            f"      square plate {pl} x {pw} x {tp} m, sides along x and y; tcp at its centre, "
            f"mid plane")
    sym = f"""
NOT SHIPPED (make_pkms.py option "variants"): the 4-fold (C4) variant of schoenflies_3t1r. It is
singular at every pose on the central axis (x = y = 0, any z and rz, so at home), for any
platform offset: locked, the four legs' wrenches have the same fz and mz, and the screw
about the central axis with vz fz + wz mz = 0 is free (its elastic model has one zero mode
there). Away from the axis it is regular; at home its spectrum has C4's degenerate pairs.
Poses: home, offset, and "axis" (tcp at (0, 0, {d['z_home'] + 0.05:g}) m, rz = 0.2), again on \
the axis."""
    return plat, sym


def s3_doc(d: dict, c4: bool, home: dict) -> str:
    """The URDF comment of the Schoenflies machine (architecture, dimensions, home)."""
    plat, sym = s3_platform_doc(d, c4)
    (prox, pm), (cpl, cm), (dist, dm) = d["prox"], d["coupler"], d["dist"]
    alpha = home["alpha"]
    arms = f"{math.degrees(abs(alpha)):.3f} deg {'below' if alpha > 0 else 'above'}"
    mirror = "" if c4 else " up to the mirror"
    zero = f"{math.degrees(d['gamma0']):g}"
    couplers = f"{math.degrees(home['gamma']):.3f}"
    distal = f"{math.degrees(abs(s3_theta(4, d, home, c4))):.3f}"
    return f"""
Schoenflies-motion (3T1R) PKM of the chapter's case study (seed section 7): four legs at
psi = 0, 90, 180, 270 deg on a square base; per leg

  base -R(e)- proximal -R(e)- I =Pi(e)= O -R(z)- distal -R(z)- platform
  (actuated)  (flexible)      (rigid, 2 flexible couplers)  (flexible)      (rigid)

e = tangent to the base circle (leg frame y). R(e) R(e) Pi(e) R(z) R(z): each leg's twist
system has rank 5 and exerts one constraint couple about its radial axis; legs at 0/180 and
90/270 together forbid rx and ry: the platform has 3 translations and rz.
Spanning tree: leg 1 reaches the platform; legs 2-4 close on it with revolute loop joints
leg{{2,3,4}}_platform. In each Pi the lower coupler is a child of I and closes on O with the
revolute loop joint leg{{i}}_pi_out_bottom.

Dimensions (the chapter publishes none; a plausible pick-and-place machine):
  base: square {d['base_side']} m; actuated axes at {d['R_base']} m from the centre, z = 0
  proximal: {d['L_prox']} m, {pm} tube {mm(prox)} mm (flexible)
  Pi: hinge spacing {d['s_pi']} m on I and O (rigid aluminium blocks), couplers {d['L_coupler']} m,
      {cm} tube {mm(cpl)} mm (flexible)
  O: vertical swivel {d['h_swivel']} m below the lower Pi hinge
  distal: {d['L_dist']} m, {dm} tube {mm(dist)} mm (flexible), horizontal
  {plat}
Home: tcp at (0, 0, {d['z_home']}) m, rz = 0, all legs alike{mirror} (arms
{arms} the horizontal, couplers {couplers} deg below the
horizontal, distal links {distal} deg off the inward radial direction).
Zero configuration q = 0: arms horizontal, I and O upright, couplers {zero} deg
below the horizontal, distal links pointing at the base axis, platform turned by 180 deg
relative to leg 1's distal link.{sym}
"""


def schoenflies(arrangement: str = "mirror") -> Mechanism:
    """The shipped 3T1R machine (``arrangement="mirror"``: legs 2 and 4 mirror images of legs 1
    and 3, C2v) or its non-shipped C4 variant (``"pinwheel"``: four identical legs turned by
    90 deg, square platform plate), which is singular on the whole central axis (see the notes
    above ``S3``); its elastic model has one zero mode there and degenerate pairs.

    Raises:
        ValueError: Unknown arrangement.
    """
    if arrangement not in ("mirror", "pinwheel"):
        raise ValueError(f"arrangement must be 'mirror' or 'pinwheel', got {arrangement!r}")
    c4 = arrangement == "pinwheel"
    d, zh = S3, S3["z_home"]
    home = s3_home(d)
    parts = Parts([s3_base(d)]).add(*(s3_leg(i, d, home, c4) for i in range(1, 5)),
                                    s3_platform(d, c4))
    tdoc = """\
Flexible: proximal (steel), Pi couplers (aluminium, [defaults]), distal (aluminium) links.
Rigid: base (ground), Pi input/output links, platform. All joints passive except the four
actuated base revolutes (locked). Loop joints (leg*_pi_out_bottom, leg*_platform) are passive."""
    poses = {"home": ((0.0, 0.0, zh, 0.0), parts.guesses),
             "offset": ((0.05, -0.02, zh - 0.03, 0.3), None)}
    if c4:  # a second pose on the (singular) central axis
        poses["axis"] = ((0.0, 0.0, zh + 0.05, 0.2), None)
    return Mechanism("schoenflies_3t1r_pinwheel" if c4 else "schoenflies_3t1r",
                     s3_doc(d, c4, home), parts.links, parts.joints, parts.loops,
                     [f"leg{i}_actuated" for i in range(1, 5)], "tcp", "x y z rz", poses,
                     dict(material=d["coupler"][1], section=d["coupler"][0], elements=4), tdoc)


# ============================================================================== 2. five-bar
F5 = dict(
    a=0.10,              # base pivots at (+-a, 0, 0)
    L_prox=0.20,         # proximal links
    L_dist=0.30,         # distal links
    tube_prox=(Tube(0.025, 0.002), "aluminium"),
    tube_dist=(Tube(0.020, 0.002), "aluminium"),
    home=(0.0, 0.30),    # tip (tcp) at home
    offset=(0.05, 0.33),
)


def f5_arm(side: str, sx: float, d: dict) -> Parts:
    """One arm of the five-bar: actuated base revolute, proximal tube, elbow, distal tube.

    Args:
        side: "left" or "right".
        sx: -1 (left) or +1 (right): side of the base pivot and of the elbow (outward).
        d: Dimensions (``F5``).
    """
    a, L1, L2 = d["a"], d["L_prox"], d["L_dist"]
    A, T = np.array([sx * a, 0.0]), np.array(d["home"])
    E = elbow(A, L1, T, L2, side=-sx)  # elbows outward (left elbow to the left)
    th1 = math.atan2(E[1] - A[1], E[0] - A[0])
    th2 = math.atan2(T[1] - E[1], T[0] - E[0]) - th1
    (sp, mp), (sd, md) = d["tube_prox"], d["tube_dist"]
    return Parts(
        [tube(f"{side}_proximal", L1, sp, mp), tube(f"{side}_distal", L2, sd, md,
                                                    toml=("section",))],
        [Joint(f"{side}_base", "revolute", "base", f"{side}_proximal", (sx * a, 0, 0), (0, 0, 0),
               (0, 0, 1), 50.0, 10.0,
               doc=f"{side} actuated base revolute, axis z, at x = {sx * a:+g} m"),
         Joint(f"{side}_elbow", "revolute", f"{side}_proximal", f"{side}_distal", (L1, 0, 0),
               (0, 0, 0), (0, 0, 1), doc=f"{side} passive elbow")],
        guesses={f"{side}_base": th1, f"{side}_elbow": (th2 + PI) % (2 * PI) - PI})


def five_bar() -> Mechanism:
    """The planar five-bar (2 dof): two arms closed by the tip revolute (a loop joint)."""
    d = F5
    a, L1, L2 = d["a"], d["L_prox"], d["L_dist"]
    base = box("base", (0.40, 0.08, 0.02), (0, 0, -0.03), "aluminium", role="ground",
               doc="base bar 0.40 x 0.08 x 0.02 m under the pivots (the clamped ground)")
    parts = Parts([base]).add(f5_arm("left", -1.0, d), f5_arm("right", 1.0, d))
    parts.links.append(Link("tcp", doc="massless task frame at the tip axis"))
    parts.joints.append(Joint("tcp_joint", "fixed", "left_distal", "tcp", (L2, 0, 0), (0, 0, 0)))
    parts.loops.append(Loop("tip_joint", "revolute", "left_distal", (L2, 0, 0), (0, 0, 0),
                            "right_distal", (L2, 0, 0), (0, 0, 0), (0, 0, 1),
                            doc="tip revolute closing the two arms (loop joint)"))
    (sp, mp), (sd, md) = d["tube_prox"], d["tube_dist"]
    doc = f"""
Planar five-bar (2 dof, x-y plane, all axes z): base pivots at (+-{a}, 0, 0) m (actuated),
proximal links {L1} m ({mp} tube {mm(sp)} mm),
distal links {L2} m ({md} tube {mm(sd)} mm), all flexible.
Tree: base -> left_base -> left_proximal -> left_elbow -> left_distal (-> tcp) and
      base -> right_base -> right_proximal -> right_elbow -> right_distal;
the tip revolute tip_joint (loop joint) joins the two distal ends. Working mode: elbows outward.
Home: tip at {d['home']} m; pose "offset": tip at {d['offset']} m.
"""
    return Mechanism("five_bar", doc, parts.links, parts.joints, parts.loops,
                     ["left_base", "right_base"], "tcp", "x y",
                     {"home": (d["home"], parts.guesses), "offset": (d["offset"], None)},
                     dict(material=mp, section=sp, elements=4),
                     "All four links are flexible aluminium tubes; the base bar is the ground.")


# ================================================================================ 3. Delta
DL = dict(
    R_base=0.20,         # actuated axes at R_base r_i, z = 0 (legs at 0, 120, 240 deg)
    L_arm=0.35,          # upper arm, actuated axis to the elbow bar axis
    arm=(Tube(0.050, 0.004), "aluminium"),
    w=0.10,              # parallelogram width: rod spacing along e (elbow bar and platform)
    bar=(0.015, 0.12, "aluminium"),  # elbow bar: solid shaft radius, length (along e)
    L_rod=0.80,          # forearm rods, joint centre to joint centre
    rod=(Tube(0.020, 0.002), "aluminium"),
    r_plat=0.06,         # rod lower ends at r_plat r_i +- w/2 e_i from the platform centre
    plat=(0.10, 0.012, "aluminium"),  # platform disc radius, thickness
    cross=(0.012, "steel"),   # universal-joint cross / ball housing: steel sphere radius
    z_home=-0.70,        # platform (tcp) height at home
    gamma0=PI / 3,       # rod inclination below the horizontal at q = 0
)


def dl_home(d: dict) -> dict:
    """Analytic home of a Delta leg in its leg plane (refined by Gauss-Newton).

    Returns:
        ``alpha`` arm angle below the horizontal and ``gamma`` rod angle below the
        horizontal (rad), with the tcp at (0, 0, z_home).
    """
    end = np.array([d["r_plat"], d["z_home"]])
    E = elbow(np.array([d["R_base"], 0.0]), d["L_arm"], end, d["L_rod"])
    rv = end - E
    return dict(alpha=math.atan2(-E[1], E[0] - d["R_base"]), gamma=math.atan2(-rv[1], -rv[0]))


def dl_rod_frame(d: dict) -> np.ndarray:
    """Rod frame (3, 3) in the elbow bar frame at q = 0 (x along the rod)."""
    return Rz(PI) @ Ry(d["gamma0"])


def dl_rod_end(psi: float, sy: float, d: dict) -> np.ndarray:
    """Lower end (3,) (m) of a rod of the leg at ``psi``, from the platform centre."""
    return Rz(psi) @ [d["r_plat"], sy * d["w"] / 2, 0]


def dl_arm(n: str, i: int, psi: float, d: dict, alpha: float) -> Parts:
    """Leg i's actuated revolute, upper arm tube and the elbow bar welded to its end.

    Args:
        n: Leg name ("leg1"...).
        i: Leg number (1..3).
        psi: Leg angle about z (rad).
        d: Dimensions (``DL``).
        alpha: Home arm angle below the horizontal (rad).
    """
    La = d["L_arm"]
    sec, mat = d["arm"]
    br, bl, bm = d["bar"]
    bar = shaft_y(f"{n}_elbow_bar", br, bl, bm,
                  lambda m: f"elbow bar: {bm} shaft r = {br * 1e3:g} mm along e, {bl} m long, "
                            f"m = {m:.4f} kg, carries the two rod universal joints")
    return Parts(
        [tube(f"{n}_upper_arm", La, sec, mat, toml=("section",)), bar],
        [Joint(f"{n}_actuated", "revolute", "base", f"{n}_upper_arm",
               clean(Rz(psi) @ [d["R_base"], 0, 0]), (0.0, 0.0, psi), (0, 1, 0), 200.0, 10.0,
               doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent "
                   f"e_{i}; q > 0 lowers the arm"),
         Joint(f"{n}_elbow_fix", "fixed", f"{n}_upper_arm", f"{n}_elbow_bar", (La, 0, 0),
               (0, 0, 0), doc=f"{n}: elbow bar welded to the arm end")],
        guesses={f"{n}_actuated": alpha})


def dl_rod(n: str, i: int, r: str, sy: float, d: dict, home: dict) -> Parts:
    """A forearm rod with its upper universal joint (two revolutes through a rigid cross).

    Args:
        n: Leg name.
        i: Leg number.
        r: Rod name ("leg1_rod1"...).
        sy: +1 or -1: side of the rod along e.
        d: Dimensions (``DL``).
        home: :func:`dl_home`.
    """
    cr, cm = d["cross"]
    sec, mat = d["rod"]
    return Parts(
        [sphere(f"{r}_cross", cr, cm, doc=lambda text: f"universal-joint cross: {text}"),
         tube(r, d["L_rod"], sec, mat)],
        [Joint(f"{r}_u1", "revolute", f"{n}_elbow_bar", f"{r}_cross", (0, sy * d["w"] / 2, 0),
               rpy_of(dl_rod_frame(d)), (0, 1, 0),
               doc=f"{r}: universal joint, first axis // e_{i}"),
         Joint(f"{r}_u2", "revolute", f"{r}_cross", r, (0, 0, 0), (0, 0, 0), (0, 0, 1),
               doc=f"{r}: universal joint, second axis normal to e_{i} and to the rod")],
        guesses={f"{r}_u1": home["gamma"] + home["alpha"] - d["gamma0"]})


def dl_tree_sphere(r: str, psi: float, d: dict, home: dict) -> Parts:
    """The spherical joint of rod ``r`` to the platform in the tree: three revolutes x, y, z
    through one point, with two massless intermediate balls.

    Massless: the other rods' spherical joints are loop joints without intermediate bodies,
    so masses here would break the three-fold symmetry of the machine.

    Args:
        r: Rod name (of leg 1).
        psi: Leg angle (rad).
        d: Dimensions (``DL``).
        home: :func:`dl_home`.
    """
    cr, cm = d["cross"]
    Rc = dl_rod_frame(d)
    R0 = (Rz(psi) @ Rc).T   # s-frame world aligned at q = 0 with the arm at 0 (nominal)
    what = "massless intermediate of the tree's spherical joint"
    links = [massless(sphere(f"{r}_ball1", cr, cm), f"{what} (first of three revolutes)"),
             massless(sphere(f"{r}_ball2", cr, cm), f"{what} (second of three revolutes)")]
    joints = [Joint(f"{r}_s1", "revolute", r, f"{r}_ball1", (d["L_rod"], 0, 0), rpy_of(R0),
                    (1, 0, 0), doc=f"{r}: spherical joint to the platform as three revolutes (x)"),
              Joint(f"{r}_s2", "revolute", f"{r}_ball1", f"{r}_ball2", (0, 0, 0), (0, 0, 0),
                    (0, 1, 0), doc=f"{r}: spherical joint, second revolute (y)"),
              Joint(f"{r}_s3", "revolute", f"{r}_ball2", "platform", (0, 0, 0), (0, 0, 0),
                    (0, 0, 1), doc=f"{r}: spherical joint, third revolute (z) to the platform")]
    # nominal (arm at 0, rod at gamma0) -> home: the rod turned by (gamma - gamma0)
    # about its u1 axis and the arm by alpha; platform world aligned at home
    alpha, gamma = home["alpha"], home["gamma"]
    Rrod = Rz(psi) @ Ry(alpha) @ Rc @ Ry(gamma + alpha - d["gamma0"])
    rel = (Rrod @ R0).T  # platform (world aligned) in the s-frame
    angles = xyz_euler(rel)
    return Parts(links, joints, guesses={f"{r}_s{k}": a for k, a in zip((1, 2, 3), angles)})


def dl_leg(i: int, d: dict, home: dict, first: np.ndarray) -> Parts:
    """Leg i (1..3) at psi = (i-1) 120 deg: arm, elbow bar and the two-rod parallelogram;
    leg 1's first rod reaches the platform in the tree, the others close with spherical
    loop joints (``first``: that rod's lower end from the platform centre, m)."""
    psi = (i - 1) * 2 * PI / 3
    n = f"leg{i}"
    parts = dl_arm(n, i, psi, d, home["alpha"])
    for j, sy in ((1, 1.0), (2, -1.0)):
        r = f"{n}_rod{j}"
        parts.add(dl_rod(n, i, r, sy, d, home))
        if (i, j) == (1, 1):
            parts.add(dl_tree_sphere(r, psi, d, home))
        else:
            parts.loops.append(Loop(f"{r}_s", "spherical", r, (d["L_rod"], 0, 0), (0, 0, 0),
                                    "platform", clean(dl_rod_end(psi, sy, d) - first), (0, 0, 0),
                                    doc=f"{r}: spherical joint rod-platform (loop joint)"))
    return parts


def dl_platform(d: dict, first: np.ndarray) -> Parts:
    """The platform disc (its frame at the lower joint of leg1_rod1, ``first`` from its
    centre, m) and the tcp frame at its centre."""
    pr, pt, pm = d["plat"]
    disk = disc("platform", pr, pt, clean(-first), pm,
                doc=lambda m: f"moving platform: aluminium disc r = {pr * 1e3:g} mm, "
                              f"{pt * 1e3:g} mm thick, m = {m:.4f} kg; its frame is at the lower "
                              f"joint of leg1_rod1")
    return Parts([disk, Link("tcp", doc="massless task frame at the platform centre")],
                 [Joint("tcp_joint", "fixed", "platform", "tcp", clean(-first), (0, 0, 0))])


def dl_doc(d: dict, home: dict) -> str:
    """The URDF comment of the Delta robot (architecture, dimensions, home)."""
    (arm, am), (rod, rm) = d["arm"], d["rod"]
    return f"""
Delta robot (3 translations): three legs at psi = 0, 120, 240 deg. Per leg: actuated revolute
(axis e tangent to the base circle) -> upper arm {d['L_arm']} m ({am} tube
{mm(arm)} mm, flexible) -> elbow bar (rigid, welded) -> forearm:
spatial parallelogram of two rods {d['L_rod']} m ({rm} tube {mm(rod)} mm,
flexible) {d['w']} m apart along e.
Rod joints: upper end a universal joint (two revolutes in the tree, first axis // e, second
normal to e and the rod, through a small rigid cross), lower end a spherical joint. U-S rods
have no idle spin about their axis (an S-S rod would, and its elastic model a zero mode);
each rod still transmits only a force along its line, as in the S-S Delta.
Spanning tree: leg1_rod1 reaches the platform through a spherical joint written as three
revolutes x, y, z through one point with two small rigid intermediate bodies (ball housing,
ball); the other five rods close on the platform with spherical loop joints leg*_rod*_s.
Dimensions: base axes at {d['R_base']} m from the centre (z = 0); rod lower ends at
{d['r_plat']} r_i +- {d['w'] / 2} e_i m from the platform centre; platform disc r = \
{d['plat'][0]} m; U/S bodies:
steel spheres r = {d['cross'][0]} m.
Home: tcp at (0, 0, {d['z_home']}) m, arms {math.degrees(home['alpha']):.3f} deg below the \
horizontal,
rods {math.degrees(home['gamma']):.3f} deg below the horizontal.
"""


def delta() -> Mechanism:
    """The Delta robot (3 translations): three legs with U-S rod parallelograms."""
    d = DL
    home = dl_home(d)
    first = dl_rod_end(0.0, 1.0, d)  # leg1_rod1's lower end from the platform centre
    base = disc("base", 0.30, 0.03, (0, 0, 0.04), "aluminium", role="ground",
                doc="base plate r = 0.30 m, 0.03 m thick above the actuated axes (the clamped "
                    "ground)")
    parts = Parts([base]).add(*(dl_leg(i, d, home, first) for i in range(1, 4)),
                              dl_platform(d, first))
    sec, mat = d["rod"]
    return Mechanism("delta", dl_doc(d, home), parts.links, parts.joints, parts.loops,
                     [f"leg{i}_actuated" for i in range(1, 4)], "tcp", "x y z",
                     {"home": ((0.0, 0.0, d["z_home"]), parts.guesses),
                      "offset": ((0.08, -0.05, d["z_home"] - 0.05), None)},
                     dict(material=mat, section=sec, elements=4),
                     "Flexible: upper arms and rods (aluminium). Rigid: base (ground), elbow "
                     "bars, U crosses,\nball bodies, platform. All joints passive except the "
                     "three actuated base revolutes.")


# =================================================================================== driver
def build(mech: Mechanism) -> Mechanism:
    """Solve the named poses on the pinocchio model of the URDF (without poses).

    A pose with a guess starts from it (the analytic home); a pose without one is reached from
    the previous pose by continuation (ten equal steps of the task target). Each solution is
    checked with ``pkm_pin.kinematics`` (closure and task residuals below 1e-12 m, rad).
    """
    solver = PoseSolver(mech)
    q = prev = None
    for name, (task, guess) in mech.poses.items():
        if guess is not None:
            q = solver.solve(solver.q_of(guess), task)
        else:
            for k in range(1, 11):
                step = np.asarray(prev) + (np.asarray(task) - np.asarray(prev)) * k / 10
                q = solver.solve(q, step)
        assert np.abs(closure_residual(solver.robot, q)).max() < 1e-12, (mech.name, name)
        assert np.abs(task_residual(solver.robot, q, task)).max() < 1e-12, (mech.name, name)
        mech.solved[name], prev = q, task
    return mech


def write(mech: Mechanism, out: Path) -> Path:
    """Write ``<out>/<name>.urdf`` and ``.toml``, then read them back with the package: the TOML
    with ``pkm_pin.spec``, the URDF with ``load_robot``, whose closed poses must match.

    Returns:
        The URDF path.
    """
    path, text = out / f"{mech.name}.urdf", toml_text(mech)
    path.write_text(urdf_text(mech), encoding="utf-8")
    check_toml(mech, text)
    path.with_suffix(".toml").write_text(text, encoding="utf-8")
    robot = load_robot(path, geometry=False)
    for name, q in mech.solved.items():
        assert np.allclose(robot.poses[name], q, rtol=0.0, atol=1e-9), (mech.name, name)
    return path


def conditioning(robot, q) -> tuple[int, float, float, float]:
    """Conditioning of a closed configuration, with ``pkm_pin.kinematics``.

    Returns:
        (mobility with the actuators locked, smallest and largest singular values of the task
        Jacobian d task / d actuated (m/rad, 1), smallest singular value of the locked
        closure Jacobian). Away from singularities: 0, smallest > 0 (no serial
        singularity), largest finite (no parallel singularity).
    """
    J = closure_jacobian(robot, q)
    vi = actuated_indices(robot)[1]
    free = np.setdiff1d(np.arange(robot.model.nv), vi)
    s_locked = np.linalg.svd(J[:, free], compute_uv=False)
    locked = len(free) - int(np.sum(s_locked > 1e-9 * s_locked[0]))
    _, s, Vt = np.linalg.svd(J)
    N = Vt[int(np.sum(s > 1e-9 * s[0])):].T  # null space of the closure Jacobian
    A, T = N[vi], task_jacobian(robot, q) @ N
    if locked or np.linalg.matrix_rank(A) < len(vi):
        return locked, 0.0, np.inf, float(s_locked[-1])
    s = np.linalg.svd(T @ np.linalg.inv(A), compute_uv=False)
    return locked, float(s[-1]), float(s[0]), float(s_locked[-1])


def check(path: Path, mech: Mechanism, samples) -> None:
    """Print closure, mobility and conditioning at the poses, and along straight task paths
    from home to each workspace sample (ten ``solve_ik`` steps, conditioning at each)."""
    robot = load_robot(path, geometry=False)
    for name, q in mech.solved.items():
        lock, smin, smax, low = conditioning(robot, q)
        print(f"  {name:8s} |closure| = {np.linalg.norm(closure_residual(robot, q)):.1e}  "
              f"mobility {mobility(robot, q)}  locked mobility {lock}  sv of d task/d actuated "
              f"in [{smin:.3f}, {smax:.3f}]  smallest locked sv {low:.4g}")
    home = np.array(mech.poses["home"][0])
    lo, hi, low = np.inf, 0.0, np.inf
    for t in samples:
        qs = mech.solved["home"]
        try:
            for k in range(1, 11):
                qs = solve_ik(robot, home + (np.asarray(t) - home) * k / 10, q0=qs).q
                lock, smin, smax, sv = conditioning(robot, qs)
                lo, hi, low = min(lo, smin if lock == 0 else 0.0), max(hi, smax), min(low, sv)
        except KinematicsError:
            print(f"  task {t}: NOT reached")
            lo = low = 0.0
    print(f"  {len(samples)} straight paths home -> workspace corners: sv of d task/d actuated "
          f"in [{lo:.3f}, {hi:.3f}], smallest locked sv {low:.4g}")


def main(argv=None) -> None:
    """Command line: write the robots (and with ``--variants`` the variants) into ``--out``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=HERE, help="output folder (default: urdf/)")
    ap.add_argument("--check", action="store_true", help="print closure and workspace checks")
    ap.add_argument("--variants", action="store_true",
                    help="also write the non-shipped variants (schoenflies_3t1r_pinwheel); use "
                         "with --out")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    corners = [(x, y, z, c) for x in (-0.2, 0.2) for y in (-0.2, 0.2) for z in (-0.4, -0.6)
               for c in (-0.5, 0.5)]
    samples = {
        "schoenflies_3t1r": corners, "schoenflies_3t1r_pinwheel": corners,
        "five_bar": [(x, y) for x in (-0.15, 0.15) for y in (0.2, 0.4)],
        "delta": [(x, y, z) for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (-0.6, -0.8)],
    }
    makers = [schoenflies, five_bar, delta]
    if args.variants:
        makers.append(lambda: schoenflies("pinwheel"))
    for make in makers:
        mech = build(make())
        path = write(mech, args.out)
        print(f"wrote {args.out / mech.name}.urdf/.toml: {len(mech.movable())} tree joints, "
              f"{len(mech.loops)} loop joints")
        if args.check:
            check(path, mech, samples[mech.name])


if __name__ == "__main__":
    main()
