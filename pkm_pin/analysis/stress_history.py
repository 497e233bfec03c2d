"""Stresses along a motion: the von Mises stress of every element end at every sample.

At each sample of :func:`~pkm_pin.analysis.dynamics.elastic_response` the section forces are
those of :mod:`pkm_pin.analysis.stress` with the elements' loads of the motion,
``f_e = K_e x_e + M_e (a_e - g_e + x_e'')``: the rigid motion's d'Alembert loads and gravity
plus the elastic acceleration ``x''`` of the nodes. Left out: the damping forces (the modal
damping matrix does not split into elements; at 2 % damping they are ~4 % of the elastic
inertia's force at resonance, far less elsewhere).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.analysis.stress import (
    LinkStress,
    element_links,
    link_stresses,
    motion_accelerations,
    section_forces,
)
from pkm_pin.resources import check_memory

__all__ = ["StressHistory", "StressRecorder"]


@dataclass(frozen=True, eq=False)
class StressHistory:
    """Peak stresses of a motion, and the history of its most loaded section.

    Attributes:
        t: (n,) sample times (s).
        von_mises: (n, n_el, 2) von Mises stress of every element's start and end (Pa).
        links: the :class:`~pkm_pin.analysis.stress.LinkStress` of every flexible link: its
            peak over the motion, where (at that time) and when (``t_s``).
        element, side: the most loaded section of the whole robot (element index, 0 start
            or 1 end); ``link`` its link.
    """

    t: np.ndarray
    von_mises: np.ndarray
    links: tuple[LinkStress, ...]
    element: int
    side: int
    link: str

    @property
    def history(self) -> np.ndarray:
        """(n,) the von Mises stress of the most loaded section along the motion (Pa)."""
        return self.von_mises[:, self.element, self.side]

    def to_dict(self) -> dict:
        """JSON-ready: per link the peak and its time, and the most loaded section."""
        return {
            "links": [s.to_dict() for s in self.links],
            "section": {
                "link": self.link,
                "element": self.element,
                "side": "start" if self.side == 0 else "end",
                "max_von_mises_pa": float(self.history.max(initial=0.0)),
            },
        }


class StressRecorder:
    """The von Mises stresses of every sample of a motion (see the module doc).

    Args:
        layout: the elastic layout.
        trajectory: the rigid motion (``q, v, a`` per sample).
        gravity: (3,) gravity (m/s^2, world), zeros without.
    """

    def __init__(self, layout, trajectory, gravity):
        n, n_el = trajectory.t.size, len(layout.elements)
        check_memory(
            f"the stresses of {n} samples x {n_el} elements",
            8.0 * n * n_el * 8,
            "a larger dt, a shorter motion or no --stress",
        )
        self.layout, self.trajectory = layout, trajectory
        self.g = np.asarray(gravity, float)
        self.von_mises = np.empty((n, n_el, 2))
        self.points = np.empty((n, n_el, 2, 3))
        self._data = layout.robot.model.createData()

    def record(self, k: int, model, x, xdd) -> None:
        """Keep sample ``k``: its model and raw displacements ``x`` and accelerations ``xdd``."""
        tr = self.trajectory
        acc = motion_accelerations(model, self._data, tr.q[k], tr.v[k], tr.a[k], self.g, xdd)
        sf = section_forces(model, x, acc)
        self.von_mises[k] = sf.von_mises()
        self.points[k] = sf.points

    def history(self) -> StressHistory:
        """The :class:`StressHistory` of the recorded samples."""
        vm, t = self.von_mises, self.trajectory.t
        links = link_stresses(self.layout, vm, self.points, times=t)
        _, e, side = np.unravel_index(int(np.argmax(vm)), vm.shape) if vm.size else (0, 0, 0)
        vm.setflags(write=False)
        names = element_links(self.layout)
        return StressHistory(t, vm, links, int(e), int(side), names[e] if names else "")
