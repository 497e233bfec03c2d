"""Derivatives of the raw stiffness and mass w.r.t. a design parameter.

The Euler-Bernoulli element matrices (:mod:`pkm_pin.elastic.beam`) are linear in the section
rigidities and inertias::

    K_e = EA B_EA + GJ B_GJ + EIy B_EIy + EIz B_EIz
    M_e = rhoA B_rhoA + rhoIp B_rhoIp + rhoIy B_rhoIy + rhoIz B_rhoIz

with bases ``B`` that depend on the element length only (``B_rhoIy``, ``B_rhoIz`` are zero
without rotary inertia). So ``dK_e/dp = sum_c d(c)/dp B_c`` exactly, with ``d(EA)/dp = E dA/dp``
(section keys, :func:`pkm_pin.spec.params.section_derivative`) or ``A`` (``E``), and likewise
for the others. Joint springs add ``dk/dp = 1`` on their coordinates; point and joint masses add
``G(d)^T diag(1, 1, 1, 0, 0, 0) G(d)`` (their inertia held). The raw derivatives go through the
same elimination and condensation as K and M (:mod:`pkm_pin.design.sensitivity`). Nothing here
depends on the pose but the rotation of the elements and the offsets of the point masses; the
per-pose products with displacements are in :mod:`pkm_pin.elastic.derivative_forms`.

Left out (refused, named): Timoshenko elements (their matrices are not linear in the
rigidities) and section keys of ``urdf-exact`` links (their URDF inertia correction follows the
section). A ``urdf`` link's density ``rho = m_urdf / (A L_total)`` follows its area:
``d(rho)/dp = -rho (dA/dp) / A`` (its beam mass held), and its ``rho`` key has no effect.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pkm_pin.elastic.joints.rules import resolved_joint_spec
from pkm_pin.elastic.layout import Layout, build_layout
from pkm_pin.elastic.layout_records import NodeMass
from pkm_pin.elastic.model import layout_loops
from pkm_pin.errors import SpecError, UnknownNameError
from pkm_pin.spec.elastic import JointSpec
from pkm_pin.spec.params import (
    MATERIAL_PARAMS,
    parameter_value,
    parse_path,
    section_derivative,
)

#: element stiffness and mass bases (the rigidities the element matrices are linear in)
K_BASES = ("EA", "GJ", "EIy", "EIz")
M_BASES = ("rhoA", "rhoIp", "rhoIy", "rhoIz")
#: link mass modes whose section keys are parameters (``urdf``: ``rho = m_urdf / (A L)``)
SECTION_MASS_MODES = ("material", "urdf")


@dataclass(frozen=True)
class RawDerivative:
    """``dK_raw/dp`` and ``dM_raw/dp`` of one parameter, element by element.

    Attributes:
        path: the parameter path; value: its value (SI).
        dk: (n_el, 4) derivatives of ``EA, GJ, EIy, EIz`` per unit of p (N, N m^2).
        dm: (n_el, 4) derivatives of ``rhoA, rhoIp, rhoIy, rhoIz`` (kg/m, kg m).
        springs: raw DOFs whose spring rate grows by 1 per unit of p.
        masses: point masses (:class:`~pkm_pin.elastic.layout_records.NodeMass`, their mass
            and inertia per unit of p).
    """

    path: str
    value: float
    dk: np.ndarray
    dm: np.ndarray
    springs: np.ndarray
    masses: tuple = ()

    @property
    def has_stiffness(self) -> bool:
        return bool(np.any(self.dk) or self.springs.size)


def _inertias(dIy, dIz, Iy, Iz):
    """(derivative, value) pairs of ``Ip = Iy + Iz``, ``Iy``, ``Iz``."""
    return ((dIy + dIz, Iy + Iz), (dIy, Iy), (dIz, Iz))


def element_link(layout: Layout) -> np.ndarray:
    """(n_el,) body index of each element."""
    return layout.node_body[layout.elements[:, 1]] if len(layout.elements) else np.zeros(0, int)


def resolved_joint(layout: Layout, name: str) -> JointSpec:
    """The JointSpec joint ``name`` of a layout gets (its table, else the spec's rules:
    :func:`~pkm_pin.elastic.joints.rules.resolved_joint_spec`)."""
    robot = layout.robot
    loop = any(c.kind == "loop" and c.name == name for c in layout.connections)
    actuated = getattr(robot, "actuated", ())
    return resolved_joint_spec(layout.spec, robot.model, name, actuated=actuated, loop=loop)


def _joint_dofs(layout: Layout, name: str):
    """Raw DOFs of the spring of joint ``name`` (a connection or one joint of a composite
    chain), or None."""
    for c in layout.connections:
        if c.stiffness is not None and name in c.joints:
            return c.joint_dofs(name)
    return None


def spring_joints(layout: Layout) -> list[str]:
    """Names of the elastic joints (those with a stiffness parameter)."""
    out = []
    for c in layout.connections:
        for part in c.joints:
            dofs = _joint_dofs(layout, part)
            if dofs is not None and np.all(c.stiffness[dofs - c.dof0] > 0):
                out.append(part)
    return out


def _flexible(layout: Layout) -> dict[str, int]:
    return {b.name: i for i, b in enumerate(layout.bodies) if b.kind == "flexible"}


def parameter_paths(layout: Layout) -> list[str]:
    """Every parameter path of a layout (section and material keys of each flexible link and
    of ``[defaults]``, elastic joint stiffnesses, joint and point masses)."""
    spec = layout.spec
    out = []
    keys = lambda ls: [f.name for f in dataclasses.fields(ls.section)]  # noqa: E731
    for name in _flexible(layout):
        ls = spec.link(name)
        out += [f"links.{name}.section.{k}" for k in keys(ls)]
        out += [f"links.{name}.material.{k}" for k in MATERIAL_PARAMS]
    out += [f"defaults.section.{k}" for k in keys(spec.defaults)]
    out += [f"defaults.material.{k}" for k in MATERIAL_PARAMS]
    named = sorted({layout.bodies[i].spec.material.name for i in _flexible(layout).values()})
    out += [f"materials.{m}.{k}" for m in named if m for k in MATERIAL_PARAMS]
    out += [f"joints.{j}.stiffness" for j in spring_joints(layout)]
    out += [f"joints.{j}.mass" for j in _joint_names(layout)]
    out += [f"masses.{i}.mass" for i in range(len(spec.masses))]
    return out


def _joint_names(layout: Layout) -> list[str]:
    model = layout.robot.model
    names = [model.names[j] for j in range(1, model.njoints)]
    names += [c.name for c in layout.connections if c.kind in ("loop", "fixed")]
    return list(dict.fromkeys(names))


def _check_link(layout: Layout, body, path: str) -> None:
    ls = body.spec
    if ls.beam == "timoshenko":
        raise SpecError(
            f"parameter {path!r}: link {body.name!r} is a Timoshenko beam; sensitivities "
            "cover Euler-Bernoulli links only"
        )


def raw_derivative(layout: Layout, path: str) -> RawDerivative:
    """The element-level derivative of one parameter (module docstring), computed once per
    layout and path (read-only arrays).

    Args:
        layout: the layout (its spec holds the parameter's value).
        path: a parameter path (:mod:`pkm_pin.spec.params`).

    Raises:
        UnknownNameError: For a link that is not a flexible body, a joint without a spring or
            mass, listing the valid paths.
        SpecError: For a malformed path, a Timoshenko link, a section of a ``urdf-exact`` link.
    """
    return layout.plans.once_keyed("derivatives", path, lambda: _frozen(_derivative(layout, path)))


def _frozen(d: RawDerivative) -> RawDerivative:
    """``d`` with its arrays read-only (shared by every pose of the layout)."""
    for a in (d.dk, d.dm, d.springs):
        a.setflags(write=False)
    return d


def _derivative(layout: Layout, path: str) -> RawDerivative:
    p = parse_path(path)
    spec, n_el = layout.spec, len(layout.elements)
    dk, dm = np.zeros((n_el, 4)), np.zeros((n_el, 4))
    none = np.zeros(0, int)
    if p.table in ("links", "defaults", "materials"):
        flex = _flexible(layout)
        if p.table == "links":
            if p.name not in flex:
                raise UnknownNameError("parameter", path, parameter_paths(layout))
            bodies = [flex[p.name]]
        elif p.table == "materials":  # every flexible link of that material
            bodies = [i for i in flex.values() if layout.bodies[i].spec.material.name == p.name]
        else:
            bodies = [i for n, i in flex.items() if p.group not in spec.overrides(n)]
        value = parameter_value(spec, path)
        owner = element_link(layout)
        pr = layout.el_props
        for b in bodies:
            body = layout.bodies[b]
            _check_link(layout, body, path)
            e = owner == b
            E, Gm, rho = pr.E[e], pr.G[e], pr.rho[e]
            A, Iy, Iz, J = pr.A[e], pr.Iy[e], pr.Iz[e], pr.J[e]
            if p.group == "section":
                if body.spec.mass not in SECTION_MASS_MODES:
                    raise SpecError(
                        f"parameter {path!r}: link {body.name!r} has mass = "
                        f"{body.spec.mass!r} (its URDF inertia correction follows the "
                        f"section); section sensitivities need mass = "
                        f"{' or '.join(SECTION_MASS_MODES)}"
                    )
                dA, dIy, dIz, dJ = section_derivative(body.spec.section, p.key)
                # urdf: rho = m / (A L_total), so d(rho)/dp = -rho dA / A (rho A held)
                drho = -rho * dA / A if body.spec.mass == "urdf" else 0.0 * rho
                dk[e] = np.stack([E * dA, Gm * dJ, E * dIy, E * dIz], axis=1)
                dm[e] = np.stack(
                    [
                        rho * dA + drho * A,
                        *(rho * d + drho * X for d, X in _inertias(dIy, dIz, Iy, Iz)),
                    ],
                    axis=1,
                )
            elif p.key == "E":  # nu held: G = E / (2 (1 + nu)) moves, dG/dE = G / E
                dGJ = J * Gm / E if body.spec.material.nu_held else 0 * J
                dk[e] = np.stack([A, dGJ, Iy, Iz], axis=1)
            elif p.key == "G":
                dk[e, 1] = J
            elif p.key == "nu":  # E held: dG/dnu = -E / (2 (1 + nu)^2) = -2 G^2 / E
                dk[e, 1] = -2.0 * J * Gm * Gm / E
            elif body.spec.mass == "material":  # rho; a urdf link's density is the URDF's (0)
                dm[e] = np.stack([A, Iy + Iz, Iy, Iz], axis=1)
        return RawDerivative(path, value, dk, dm, none)
    if p.table == "masses":
        value = parameter_value(spec, path)
        i = int(p.name)
        pm = layout.point_masses[i]
        unit = NodeMass(pm.node, pm.joint, pm.position, 1.0, np.zeros((3, 3)))
        return RawDerivative(path, value, dk, dm, none, (unit,))
    if p.name not in _joint_names(layout):
        raise UnknownNameError("parameter", path, parameter_paths(layout))
    js = resolved_joint(layout, p.name)
    value = parameter_value(spec, path, js)
    if p.key == "stiffness":
        dofs = _joint_dofs(layout, p.name)
        if dofs is None:
            raise UnknownNameError("parameter", path, parameter_paths(layout))
        return RawDerivative(path, value, dk, dm, np.asarray(dofs, int))
    return RawDerivative(path, value, dk, dm, none, _unit_joint_masses(layout, p.name, js))


def _unit_joint_masses(layout: Layout, name: str, js: JointSpec) -> tuple:
    """The point masses of a unit mass of joint ``name`` (no inertia), where the layout puts
    them (a layout of the same robot with only that mass, :mod:`pkm_pin.elastic.joints.masses`)."""
    spec = layout.spec
    bare = lambda s: None if s is None else dataclasses.replace(s, mass=0.0, inertia=(0, 0, 0))  # noqa: E731
    joints = {n: bare(s) for n, s in spec.joints.items()}
    joints[name] = dataclasses.replace(js, mass=1.0, inertia=(0.0, 0.0, 0.0))
    unit = dataclasses.replace(
        spec,
        joints=joints,
        masses=(),
        joint_default=bare(spec.joint_default),
        actuated_default=bare(spec.actuated_default),
    )
    lay = build_layout(layout.robot, unit, loops=layout_loops(layout))
    if lay.n_nodes != layout.n_nodes:  # pragma: no cover - joint masses do not move nodes
        raise SpecError(f"joint {name!r}: its mass changes the layout's nodes")
    return tuple(lay.point_masses)
