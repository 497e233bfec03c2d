"""Records of a :class:`~pkm_pin.elastic.layout.Layout` beyond its bodies and connections:
the properties of its beam elements (:class:`ElementProps`) and its point masses on nodes
(:class:`NodeMass`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["ElementProps", "NodeMass"]

#: the per-element real values of :class:`ElementProps`
_REALS = ("E", "G", "rho", "A", "Iy", "Iz", "J", "Ip", "ky", "kz")
#: its per-element flags
_FLAGS = ("rotary", "timoshenko")


class NodeMass(NamedTuple):
    """A rigid mass lumped on a node: a spec's point mass or one side of a joint's own mass.

    A named tuple: ``node, joint, position, mass, inertia = pm`` unpacks it.

    Attributes:
        node: the node it moves with.
        joint: pinocchio joint whose frame ``position`` and ``inertia`` are given in.
        position: (3,) its centre in that frame (m).
        mass: its mass (kg).
        inertia: (3, 3) its rotational inertia about its centre, in that frame (kg m^2).
    """

    node: int
    joint: int
    position: np.ndarray
    mass: float
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class ElementProps:
    """Section and material of every beam element, one array per property (n_el rows).

    Also read by key, as a mapping: ``props["E"]`` is ``props.E``.

    Attributes:
        E, G: (n_el,) Young's and shear moduli (Pa).
        rho: (n_el,) density (kg/m^3).
        A: (n_el,) section area (m^2).
        Iy, Iz, J, Ip: (n_el,) second moments about the section axes, torsion constant and
            polar moment (m^4).
        ref: (n_el, 3) section y axis reference, in the element's joint frame.
        rotary: (n_el,) bool, the rotary inertia terms are in the consistent mass.
        timoshenko: (n_el,) bool, a Timoshenko element.
        ky, kz: (n_el,) shear coefficients (NaN for Euler-Bernoulli elements).
    """

    E: np.ndarray
    G: np.ndarray
    rho: np.ndarray
    A: np.ndarray
    Iy: np.ndarray
    Iz: np.ndarray
    J: np.ndarray
    Ip: np.ndarray
    ref: np.ndarray
    rotary: np.ndarray
    timoshenko: np.ndarray
    ky: np.ndarray
    kz: np.ndarray

    @classmethod
    def stack(cls, rows: Sequence[Mapping[str, object]]) -> ElementProps:
        """The properties of elements given one mapping per element (every field a key)."""
        cols = {k: np.array([r[k] for r in rows], float) for k in _REALS}
        cols.update({k: np.array([bool(r[k]) for r in rows], bool) for k in _FLAGS})
        cols["ref"] = np.array([r["ref"] for r in rows], float).reshape(-1, 3)
        return cls(**cols)

    def keys(self) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(self))

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)
