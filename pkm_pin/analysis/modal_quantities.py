"""Modal quantities of a set of modes: modal masses, participation factors, effective masses
and the body (or joint) that dominates each mode.

The base excitation is a small rigid motion of the base ``e = [tx ty tz rx ry rz]`` (m, rad)
about a point ``o`` (the base origin, default the world origin): every node moves rigidly,
``[u; r]_node = G(x_node - o) e`` (:func:`~pkm_pin.geometry.G_batch`), the joint coordinates
do not move. Its influence vectors ``r`` (n, 6) in the model's independent coordinates ``y``
are these nodal components sampled at :attr:`~pkm_pin.elastic.model.ElasticModel.coordinate_dofs`
(each coordinate is one raw DOF). With ``L = Phi^T M r`` and modal masses
``m_i = phi_i^T M phi_i`` (1 for the M-normalised shapes of :class:`~pkm_pin.analysis.modal.Modes`):

* participation factor ``Gamma_ij = L_ij / m_i``;
* effective mass ``M_eff_ij = L_ij^2 / m_i`` (kg for translations, kg m^2 for rotations).

Checked identity: with *all* ``n`` modes, ``sum_i M_eff_ij = r_j^T M r_j`` (since
``Phi Phi^T = M^-1``), the mass (or moment of inertia about ``o``) carried rigidly by the base
motion: the mass that moves with it, the clamped ground excluded. With fewer modes the sums
(:attr:`ModalQuantities.effective_sum`) say which share of that mass the modes capture.

Energy shares: the kinetic energy ``phi^T M phi`` (and the strain energy ``phi^T K phi``) of a
mode expanded to the raw DOFs ``x = T T_s phi`` splits into per-body parts ``x_b^T M_b x_b``
(the raw matrices are block-diagonal by body) and per-joint parts (joint springs, on the joint
coordinates); the largest share names the dominant body or joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.analysis.modal import Modes
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.errors import require
from pkm_pin.geometry import G_batch

#: base directions: translations along and rotations about the world axes at the base origin
DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
#: units of the effective masses per direction
EFFECTIVE_UNITS = ("kg", "kg", "kg", "kg m^2", "kg m^2", "kg m^2")


@dataclass(frozen=True)
class ModalQuantities:
    """Modal masses, participation and energy shares of a set of modes.

    Attributes:
        frequencies_hz: (k,) natural frequencies (Hz).
        modal_mass: (k,) ``phi^T M phi`` (1 for M-normalised shapes; kg for shapes in m).
        influence: (n, 6) influence vectors ``r`` of the rigid base motion (module doc), in the
            model's coordinates (m per m or m per rad; rad per rad).
        participation: (k, 6) participation factors ``Gamma = Phi^T M r / m``.
        effective_mass: (k, 6) effective masses ``(Phi^T M r)^2 / m`` (kg; kg m^2 for the
            rotations about the base origin).
        rigid_mass: (6,) ``r^T M r`` (kg; kg m^2): what all modes together sum to.
        groups: names of the bodies and joints the energies are split over.
        kinetic_share: (k, n_groups) share of each mode's kinetic energy per group (sums to 1).
        strain_share: (k, n_groups) share of the strain energy per group (zeros for a zero
            mode without strain).
        origin: (3,) the base origin of the rotations (m, world).
    """

    frequencies_hz: np.ndarray
    modal_mass: np.ndarray
    influence: np.ndarray
    participation: np.ndarray
    effective_mass: np.ndarray
    rigid_mass: np.ndarray
    groups: tuple[str, ...]
    kinetic_share: np.ndarray
    strain_share: np.ndarray
    origin: np.ndarray

    @property
    def effective_sum(self) -> np.ndarray:
        """(6,) sum of the effective masses over the modes (kg; kg m^2)."""
        return self.effective_mass.sum(axis=0)

    @property
    def effective_ratio(self) -> np.ndarray:
        """(6,) ``effective_sum / rigid_mass`` (1 with all modes; 0 where nothing moves)."""
        rm = self.rigid_mass
        return np.where(rm > 0, self.effective_sum / np.where(rm > 0, rm, 1.0), 0.0)

    def dominant(self, energy: str = "kinetic") -> list[str]:
        """Name of the body or joint with the largest share of each mode's energy.

        Args:
            energy: ``"kinetic"`` or ``"strain"``.
        """
        share = self.kinetic_share if energy == "kinetic" else self.strain_share
        return [self.groups[int(i)] for i in np.argmax(share, axis=1)]

    def to_dict(self) -> dict:
        """JSON-ready fields (lists of floats; units in ``units``)."""
        rows = []
        dk, ds = self.dominant("kinetic"), self.dominant("strain")
        for i, f in enumerate(self.frequencies_hz):
            rows.append(
                {
                    "mode": i + 1,
                    "frequency_hz": float(f),
                    "modal_mass": float(self.modal_mass[i]),
                    "participation": dict(zip(DIRECTIONS, map(float, self.participation[i]))),
                    "effective_mass": dict(zip(DIRECTIONS, map(float, self.effective_mass[i]))),
                    "dominant_kinetic": dk[i],
                    "dominant_strain": ds[i],
                }
            )
        return {
            "modes": rows,
            "effective_sum": dict(zip(DIRECTIONS, map(float, self.effective_sum))),
            "rigid_mass": dict(zip(DIRECTIONS, map(float, self.rigid_mass))),
            "effective_ratio": dict(zip(DIRECTIONS, map(float, self.effective_ratio))),
            "origin": [float(v) for v in self.origin],
            "units": {
                "effective_mass": dict(zip(DIRECTIONS, EFFECTIVE_UNITS)),
                "participation": "effective_mass units ** 0.5 (shapes M-normalised)",
                "origin": "m, world",
            },
        }

    def to_frame(self):
        """A pandas DataFrame, one row per mode (needs the optional ``pandas``)."""
        pd = require("pandas", "pandas", "to_frame")
        data = {"frequency_hz": self.frequencies_hz, "modal_mass": self.modal_mass}
        for j, d in enumerate(DIRECTIONS):
            data[f"gamma_{d}"] = self.participation[:, j]
        for j, d in enumerate(DIRECTIONS):
            data[f"meff_{d}"] = self.effective_mass[:, j]
        data["dominant_kinetic"] = self.dominant("kinetic")
        data["dominant_strain"] = self.dominant("strain")
        frame = pd.DataFrame(data, index=pd.RangeIndex(1, self.frequencies_hz.size + 1))
        frame.index.name = "mode"
        return frame


def influence_vectors(model, origin=None) -> np.ndarray:
    """(n, 6) influence vectors of a rigid base motion in the model's coordinates.

    Args:
        model: an :class:`~pkm_pin.elastic.model.ElasticModel`.
        origin: (3,) point the rotations are about (m, world); default the world origin.

    Returns:
        Column ``j`` holds, for each independent coordinate, its value when the base moves by a
        unit motion along direction ``j`` of :data:`DIRECTIONS` (joint coordinates: 0).
    """
    o = np.zeros(3) if origin is None else np.asarray(origin, float).reshape(3)
    lay, st = model.layout, model.structure
    raw = np.zeros((lay.n_raw, 6))
    raw[: 6 * lay.n_nodes] = G_batch(st.nodes - o).reshape(-1, 6)
    return raw[model.coordinate_dofs]


def group_names(layout) -> tuple[list[str], np.ndarray]:
    """(names, (n_raw,) group of each raw DOF): a body per node DOF, a joint per coordinate."""
    names = [b.name for b in layout.bodies]
    group = np.empty(layout.n_raw, dtype=int)
    group[: 6 * layout.n_nodes] = np.repeat(np.asarray(layout.node_body, int), 6)
    for c in layout.connections:
        if len(c.theta):
            group[c.theta] = len(names)
            names.append(f"joint {c.name}")
    return names, group


def _shares(A, X, group, n_groups) -> np.ndarray:
    """(k, n_groups) shares of ``x^T A x`` of the columns of X (n_raw, k), per DOF group."""
    e = X * np.asarray(A @ X)
    parts = np.zeros((n_groups, X.shape[1]))
    np.add.at(parts, group, e)
    total = parts.sum(axis=0)
    return (parts / np.where(np.abs(total) > 0, total, 1.0)).T


def modal_quantities(modes: Modes, origin=None) -> ModalQuantities:
    """Modal masses, participation factors, effective masses and energy shares of modes.

    Args:
        modes: from :func:`~pkm_pin.analysis.modal.compute_modes`.
        origin: (3,) base origin of the rotations (m, world); default the world origin.

    Returns:
        The :class:`ModalQuantities` (module doc for the definitions and the checked sum).
    """
    model = modes.model
    Phi, M = modes.shapes, model.M
    r = influence_vectors(model, origin)
    MPhi = M @ Phi
    m = np.einsum("ik,ik->k", Phi, MPhi)
    L = MPhi.T @ r
    names, group = group_names(model.layout)
    Kr, Mr = raw_matrices(model.structure, model.mass)
    X = np.asarray(model.expand(Phi))
    kin = _shares(Mr, X, group, len(names))
    strain = _shares(Kr, X, group, len(names))
    o = np.zeros(3) if origin is None else np.asarray(origin, float).reshape(3)
    return ModalQuantities(
        frequencies_hz=np.asarray(modes.frequencies_hz),
        modal_mass=m,
        influence=r,
        participation=L / m[:, None],
        effective_mass=L**2 / m[:, None],
        rigid_mass=np.einsum("ij,ij->j", r, M @ r),
        groups=tuple(names),
        kinetic_share=kin,
        strain_share=strain,
        origin=o,
    )
