"""Section forces and stresses of the beam elements, and the most loaded section of each link.

Every element ``e`` (nodes 1, 2) is in equilibrium under its end forces and its own loads. The
end forces that the nodes apply to it are, in world axes,

    f_e = K_e x_e + M_e (a_e - g_e),

with ``x_e`` its 12 nodal displacements, ``K_e``, ``M_e`` its stiffness and mass (the model's
mass model), and ``a_e - g_e`` the nodal accelerations minus gravity that load its mass
consistently (:func:`~pkm_pin.elastic.loads.element_accelerations`: the rigid motion's; in a
motion, plus the elastic acceleration ``x''``). Turned into the element axes (x from node 1 to
node 2, y and z the section's), the section resultants ``[N Vy Vz T My Mz]`` (N, N m) are those
on the section's positive face (outward normal +x): ``-f_1`` at the start, ``+f_2`` at the end.
``N > 0`` is tension. For end loads and for the consistent loads of a uniform field they are
exact (the cubic element is exact there), so every cut of a serial arm carries exactly the
load applied beyond it.

Stresses (:meth:`~pkm_pin.spec.sections.Section.peak_stresses`): the largest normal stress
``|N| / A`` plus the bending at the extreme fibres, the largest torsional shear ``|T| / W_t``,
and the von Mises stress ``sqrt(sigma^2 + 3 tau^2)`` (Pa). It is exact for round sections
(the torsional shear is the same all around the rim) and an upper bound for rectangles and
boxes (their corners carry the largest bending stress and no torsional shear). Left out: the
transverse shear of ``Vy``, ``Vz`` (zero at the extreme fibres), stress concentrations at
joints, and extremes between nodes under distributed loads (refine the elements).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.elastic.assembly import element_matrices
from pkm_pin.elastic.loads import at_rest, element_accelerations, rigid_motion

__all__ = [
    "LinkStress",
    "SectionForces",
    "link_stresses",
    "section_forces",
    "static_section_forces",
    "von_mises",
]


@dataclass(frozen=True, eq=False)
class SectionForces:
    """The section resultants at both ends of every beam element (see the module doc).

    Attributes:
        model: the :class:`~pkm_pin.elastic.model.ElasticModel` they were computed on.
        start, end: (n_el, 6) ``[N Vy Vz T My Mz]`` (N, N m) in the element's own axes, on the
            section's positive face; ``N > 0`` is tension.
    """

    model: object
    start: np.ndarray
    end: np.ndarray

    @property
    def links(self) -> tuple[str, ...]:
        """The link of every element."""
        return element_links(self.model.layout)

    @property
    def points(self) -> np.ndarray:
        """(n_el, 2, 3) world positions of the elements' start and end (m)."""
        lay = self.model.layout
        return self.model.structure.nodes[lay.elements]

    def von_mises(self) -> np.ndarray:
        """(n_el, 2) the largest von Mises stress of the start and end sections (Pa)."""
        return von_mises(self.model.layout, np.stack([self.start, self.end], axis=1))

    def world(self) -> np.ndarray:
        """(n_el, 2, 6) the resultants ``[F; C]`` in world axes (N, N m)."""
        R = self.model.structure.el_R
        out = np.stack([self.start, self.end], axis=1).reshape(-1, 2, 2, 3)
        return np.einsum("eij,eskj->eski", R, out).reshape(-1, 2, 6)


@dataclass(frozen=True)
class LinkStress:
    """The most loaded section of one link.

    Attributes:
        link: the link's name.
        max_von_mises_pa: its largest von Mises stress (Pa).
        at: (3,) world position of that section (m).
        element: the element (index in the layout) and ``side`` (0 start, 1 end) it is at.
        yield_pa: the link material's yield strength (Pa), None if not given.
        safety_factor: ``yield_pa / max_von_mises_pa``; None without a yield strength, inf
            for an unloaded link.
        t_s: the time of the peak along a motion (s); None in statics.
    """

    link: str
    max_von_mises_pa: float
    at: tuple
    element: int
    side: int
    yield_pa: float | None
    safety_factor: float | None
    t_s: float | None = None

    def to_dict(self) -> dict:
        out = {
            "link": self.link,
            "max_von_mises_pa": self.max_von_mises_pa,
            "at": list(self.at),
            "yield_pa": self.yield_pa,
            "safety_factor": None if self.safety_factor == float("inf") else self.safety_factor,
        }
        if self.t_s is not None:
            out["t_s"] = self.t_s
        return out


def element_links(layout) -> tuple[str, ...]:
    """The link (body name) of every beam element of ``layout``."""
    return tuple(layout.bodies[b].name for b in layout.node_body[layout.elements[:, 0]])


def element_end_forces(model, x, accelerations) -> np.ndarray:
    """(n_el, 12) end forces ``K_e x_e + M_e (a_e - g_e)`` the nodes apply to the elements
    (N, N m, world axes).

    Args:
        model: the elastic model.
        x: (n_raw,) raw displacements (m, rad).
        accelerations: (n_el, 12) nodal accelerations minus gravity of the elements' mass
            (m/s^2, rad/s^2, world).
    """
    lay = model.layout
    Ke, Me = element_matrices(model.structure, model.mass)
    dofs = (6 * lay.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
    xe = np.asarray(x, float)[dofs]
    return np.einsum("nij,nj->ni", Ke, xe) + np.einsum("nij,nj->ni", Me, accelerations)


def section_forces(model, x, accelerations) -> SectionForces:
    """The :class:`SectionForces` of displacements ``x`` with the elements' own loads.

    Args:
        model: the elastic model.
        x: (n_raw,) raw displacements (m, rad), e.g. ``Deflection.x``.
        accelerations: (n_el, 12) as :func:`element_end_forces`.
    """
    f = element_end_forces(model, x, accelerations).reshape(-1, 4, 3)
    local = np.einsum("eji,ekj->eki", model.structure.el_R, f).reshape(-1, 12)
    start, end = -local[:, :6], local[:, 6:]
    start.setflags(write=False)
    end.setflags(write=False)
    return SectionForces(model, start, end)


def static_section_forces(deflection) -> SectionForces:
    """The :class:`SectionForces` of a static :class:`~pkm_pin.analysis.statics.Deflection`
    (its wrenches at frames and, if it had them, the elements' weight)."""
    model = deflection.model
    st = model.structure
    g = np.zeros(3) if deflection.gravity is None else np.asarray(deflection.gravity, float)
    motion = at_rest(len(st.joint_t), st.joint_t)
    return section_forces(model, deflection.x, element_accelerations(st, motion, g))


def motion_accelerations(model, data, q, v, a, g, xdd) -> np.ndarray:
    """(n_el, 12) the elements' nodal accelerations minus gravity in a motion: the rigid
    motion's ``(q, v, a)`` plus the elastic ``xdd`` (n_raw,) (m/s^2, rad/s^2, world)."""
    lay = model.layout
    motion = rigid_motion(lay.robot.model, data, q, v, a)
    dofs = (6 * lay.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
    return element_accelerations(model.structure, motion, g) + np.asarray(xdd, float)[dofs]


def von_mises(layout, resultants) -> np.ndarray:
    """The largest von Mises stress ``sqrt(sigma^2 + 3 tau^2)`` (Pa) of section resultants.

    Args:
        layout: the elastic layout (each element's link section).
        resultants: (n_el, ..., 6) ``[N Vy Vz T My Mz]`` of every element (N, N m).

    Returns:
        (n_el, ...) stresses (Pa).
    """
    r = np.asarray(resultants, float)
    out = np.zeros(r.shape[:-1])
    bodies = layout.node_body[layout.elements[:, 0]]
    for b in np.unique(bodies):
        rows = bodies == b
        sec = layout.bodies[b].spec.section
        x = r[rows]
        sigma, tau = sec.peak_stresses(x[..., 0], x[..., 3], x[..., 4], x[..., 5])
        out[rows] = np.sqrt(sigma * sigma + 3.0 * tau * tau)
    return out


def link_stresses(layout, stress, points, times=None) -> tuple[LinkStress, ...]:
    """The most loaded section of every flexible link.

    Args:
        layout: the elastic layout.
        stress: (n_el, 2) von Mises stresses of the element ends (Pa), or (n_t, n_el, 2) along
            a motion (then the peak over time).
        points: (n_el, 2, 3) the sections' world positions (m), or (n_t, n_el, 2, 3).
        times: (n_t,) the sample times (s) along a motion.

    Returns:
        One :class:`LinkStress` per flexible link, in the layout's order.
    """
    s = np.asarray(stress, float)
    p = np.asarray(points, float)
    if times is None:
        s, p = s[None], p[None]
    links = np.array(element_links(layout))
    out = []
    for body in layout.bodies:
        rows = np.flatnonzero(links == body.name)
        if body.spec is None or not rows.size:
            continue
        k, e, side = np.unravel_index(int(np.argmax(s[:, rows])), s[:, rows].shape)
        peak = float(s[k, rows[e], side])
        sy = body.spec.material.yield_strength
        factor = None if sy is None else (sy / peak if peak > 0 else float("inf"))
        out.append(
            LinkStress(
                body.name,
                peak,
                tuple(float(v) for v in p[k, rows[e], side]),
                int(rows[e]),
                int(side),
                sy,
                factor,
                None if times is None else float(times[k]),
            )
        )
    return tuple(out)
