"""Static deflection under wrenches at frames and Cartesian compliance (seed eq. 50, statics).

``K y = f``. A wrench ``w = [F; C]`` (N, N m, world axes) at a frame's origin acts on its node
as ``G(d)^T w`` (``d`` from node to frame), then on the independent coordinates as
``T^T G^T w``. With condensation the load on the condensed coordinates is carried over exactly
(``f_c = f_m - K_ms K_ss^-1 f_s``) and the condensed coordinates are recovered, so
``cammarata`` and ``none`` give the same deflection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from pkm_pin.errors import MechanismError, OptionError
from pkm_pin.elastic.model import ElasticModel
from pkm_pin.linalg import stiffness_null_space, zero_stiffness
from pkm_pin._blas import limited_blas


@dataclass(frozen=True)
class Deflection:
    """Static deflection of the model under a set of wrenches.

    Attributes:
        loads: tuple of (frame, 6-array wrench) applied.
        x: (n_raw,) raw displacements (every node, every joint coordinate).
        nodal: (n_nodes, 6) node displacements ``[ux uy uz rx ry rz]`` (m, rad), world axes.
        model: the model it was computed on.
    """

    loads: tuple
    x: np.ndarray
    nodal: np.ndarray
    model: ElasticModel

    def displacement(self, frame: str) -> np.ndarray:
        """Displacement ``[ux uy uz rx ry rz]`` (m, rad) of a frame's origin, world axes."""
        return np.asarray(self.model.frame_map(frame) @ self.x).ravel()

    def energy(self) -> float:
        """Strain energy ``1/2 f^T x`` (J)."""
        return 0.5 * float(sum(np.dot(w, self.displacement(f)) for f, w in self.loads))


def _wrench(w):
    w = np.asarray(w, float).ravel()
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise OptionError(f"a wrench is 6 finite numbers [Fx Fy Fz Cx Cy Cz] (N, N m), got {w}")
    return w


def _solve(model: ElasticModel, fz):
    """Solve ``K_z z = f_z`` through the condensed system; raises MechanismError if singular."""
    c = model.condensation
    fc = c.reduce_load(fz)
    K = model.K
    try:  # Cholesky first; a (near-)zero pivot means a mechanism: find its shapes then
        cf = sla.cho_factor(K)
        pivots = np.abs(np.diag(cf[0])) ** 2
        ok = not zero_stiffness(np.r_[pivots.min(), np.diag(K).max()]).any()
    except np.linalg.LinAlgError:
        ok = False
    if not ok:
        _, null = stiffness_null_space(K)
        if null.shape[1]:
            raise MechanismError(f"the structure is a mechanism at this pose ({null.shape[1]} "
                                 f"zero-stiffness mode(s)): lock or stiffen a joint",
                                 model.expand(null))
        cf = sla.cho_factor(K)
    return c.recover(sla.cho_solve(cf, fc), fz)


def load_vector(model: ElasticModel, loads) -> np.ndarray:
    """(n_z,) generalized load of wrenches ``[(frame, wrench), ...]``."""
    f = np.zeros(model.layout.n_raw)
    for frame, w in loads:
        f += model.frame_map(frame).T @ _wrench(w)
    return model.elimination.restrict(f)


@limited_blas
def static_deflection(model: ElasticModel, loads) -> Deflection:
    """Deflection under wrenches at frames.

    Args:
        model: the elastic model.
        loads: ``[(frame, [Fx Fy Fz Cx Cy Cz]), ...]`` (N, N m, world axes, at the frame origin),
            or a dict frame -> wrench.

    Returns:
        The :class:`Deflection`.
    """
    loads = tuple((f, _wrench(w)) for f, w in (loads.items() if isinstance(loads, dict) else loads))
    z = _solve(model, load_vector(model, loads))
    x = model.elimination.apply(z)
    x.setflags(write=False)
    return Deflection(loads, x, x[: 6 * model.layout.n_nodes].reshape(-1, 6), model)


@limited_blas
def compliance(model: ElasticModel, frame: str) -> np.ndarray:
    """6x6 Cartesian compliance at a frame's origin: ``[u; r] = C [F; C]`` (world axes).

    Units: m/N, m/(N m) = rad/N, rad/(N m).
    """
    B = model.frame_map(frame)
    F = model.elimination.restrict(B.T.toarray())
    Z = _solve(model, F)
    C = np.asarray(B @ model.elimination.apply(Z))
    return 0.5 * (C + C.T)
