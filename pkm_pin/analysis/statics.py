"""Static deflection under wrenches at frames and Cartesian compliance (seed eq. 50, statics).

``K y = f``. A wrench ``w = [F; C]`` (N, N m, world axes) at a frame's origin acts on its node
as ``G(d)^T w`` (``d`` from node to frame), then on the independent coordinates as
``T^T G^T w``. With condensation the load on the condensed coordinates is carried over exactly
(``f_c = f_m - K_ms K_ss^-1 f_s``) and the condensed coordinates are recovered, so
``cammarata`` and ``none`` give the same deflection.

The compliance is :func:`cartesian_compliance` (``pkm_pin.cartesian_compliance``; its former
name here, ``compliance``, is a deprecated alias: ``pkm_pin.compliance`` is the one call on a
robot name).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.linearity import (
    SmallDisplacementWarning,
    robot_size,
    small_displacement_issue,
)
from pkm_pin.analysis.stress import static_section_forces
from pkm_pin.deprecation import module_aliases
from pkm_pin.elastic.loads import gravity_loads
from pkm_pin.elastic.model import ElasticModel
from pkm_pin.errors import MechanismError, OptionError, require
from pkm_pin.linalg.decisions import dense, stiffness_null_space, zero_stiffness


@dataclass(frozen=True)
class Deflection:
    """Static deflection of the model under a set of wrenches.

    Attributes:
        loads: tuple of (frame, 6-array wrench) applied.
        x: (n_raw,) raw displacements (every node, every joint coordinate).
        nodal: (n_nodes, 6) node displacements ``[ux uy uz rx ry rz]`` (m, rad), world axes.
        model: the model it was computed on.
        forces: (n_raw,) the nodal loads applied (wrenches and gravity).
        gravity: (3,) the gravity applied (m/s^2, world), None without self-weight.
    """

    loads: tuple
    x: np.ndarray
    nodal: np.ndarray
    model: ElasticModel
    forces: np.ndarray | None = None
    gravity: np.ndarray | None = None

    def section_forces(self):
        """The section resultants of every beam element
        (:class:`~pkm_pin.analysis.stress.SectionForces`: ``[N Vy Vz T My Mz]`` at both ends,
        element axes; their von Mises stresses by ``.von_mises()``)."""
        return static_section_forces(self)

    def displacement(self, frame: str) -> np.ndarray:
        """Displacement ``[ux uy uz rx ry rz]`` (m, rad) of a frame's origin, world axes."""
        return np.asarray(self.model.frame_map(frame) @ self.x).ravel()

    def to_frame(self):
        """Node displacements as a pandas DataFrame: node, body, ux uy uz (m), rx ry rz (rad),
        world axes (pandas is optional: ``pip install "pkm_pin[pandas]"``)."""
        pd = require("pandas", "pandas", "Deflection.to_frame")
        lay = self.model.layout
        frame = pd.DataFrame(self.nodal, columns=["ux", "uy", "uz", "rx", "ry", "rz"])
        frame.insert(0, "body", [lay.bodies[b].name for b in lay.node_body])
        frame.insert(0, "node", np.arange(len(self.nodal)))
        return frame

    def energy(self) -> float:
        """Strain energy ``1/2 f^T x`` (J)."""
        if self.forces is not None:
            return 0.5 * float(self.forces @ self.x)
        return 0.5 * float(sum(np.dot(w, self.displacement(f)) for f, w in self.loads))


def _wrench(w):
    w = np.asarray(w, float).ravel()
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise OptionError(f"a wrench is 6 finite numbers [Fx Fy Fz Cx Cy Cz] (N, N m), got {w}")
    return w


def _solve(model: ElasticModel, fz):
    """Solve ``K_z z = f_z`` through the condensed system; raises MechanismError if singular."""
    model.require_dofs("nothing deflects")
    c = model.condensation
    cf = factor_stiffness(model)
    return c.recover(sla.cho_solve(cf, c.reduce_load(fz)), fz)


def factor_stiffness(model: ElasticModel, consequence: str = ""):
    """Cholesky factors of the condensed ``K``, or MechanismError with the free joints named.

    A (near-)zero pivot relative to the largest diagonal entry means a mechanism: its
    zero-stiffness shapes are found and carried by the error (nodal arrays, see
    :meth:`ElasticModel.expand`).

    Args:
        model: the elastic model.
        consequence: what the mechanism makes impossible, added to the message
            (e.g. ``"its receptance is unbounded"``).

    Returns:
        The factors, as ``scipy.linalg.cho_factor`` gives them.
    """
    K = dense(model.K)
    try:
        cf = sla.cho_factor(K)
        pivots = np.abs(np.diag(cf[0])) ** 2
        ok = not zero_stiffness(np.r_[pivots.min(), np.diag(K).max()]).any()
    except np.linalg.LinAlgError:
        ok = False
    if ok:
        return cf
    _, null = stiffness_null_space(K)
    if not null.shape[1]:  # a small pivot but no null space: K is only ill-conditioned
        return sla.cho_factor(K)
    joints = model.moving_joints(null)
    robot = model.layout.robot
    floating = [robot.model.names[1]] if getattr(robot, "free_flyer", False) else []
    free = (
        f"free at joint(s) {', '.join(joints)}: lock them or make them elastic"
        if joints
        else "a free body (no joint holds it): clamp its base"
    )
    if floating and floating[0] in joints:
        free += (
            f" ({floating[0]} is the floating base of {robot.name}: load the robot with "
            "base='fixed', on the command line --base fixed, to clamp its root link)"
        )
    why = f"; {consequence}" if consequence else ""
    raise MechanismError(
        f"the structure is a mechanism at this pose ({null.shape[1]} "
        f"zero-stiffness mode(s)), {free}{why}",
        model.expand(null),
    )


def raw_loads(model: ElasticModel, loads, gravity=False) -> np.ndarray:
    """(n_raw,) nodal loads of wrenches ``[(frame, wrench), ...]`` and optionally gravity.

    Args:
        model: The elastic model.
        loads: ``[(frame, [Fx Fy Fz Cx Cy Cz]), ...]`` (N, N m, world, at the frame origin).
        gravity: False, True (the robot model's gravity, consistent beam loads, see
            :mod:`pkm_pin.elastic.loads`) or a (3,) gravity vector (m/s^2, world).
    """
    f = np.zeros(model.layout.n_raw)
    for frame, w in loads:
        f += model.frame_map(frame).T @ _wrench(w)
    if gravity is not False and gravity is not None:
        f += gravity_loads(model, None if gravity is True else np.asarray(gravity, float))
    return f


def load_vector(model: ElasticModel, loads, gravity=False) -> np.ndarray:
    """(n_z,) generalized load ``T^T f`` of wrenches at frames (and gravity, see
    :func:`raw_loads`)."""
    return model.elimination.restrict(raw_loads(model, loads, gravity))


@limited_blas
def static_deflection(model: ElasticModel, loads=(), *, gravity=False) -> Deflection:
    """Deflection under wrenches at frames and, optionally, the self-weight.

    ``K y = T_s^T T^T f``: exact in statics with either condensation.

    Args:
        model: the elastic model.
        loads: ``[(frame, [Fx Fy Fz Cx Cy Cz]), ...]`` (N, N m, world axes, at the frame origin),
            or a dict frame -> wrench; may be empty with ``gravity``.
        gravity: False, True (the robot's gravity, -9.81 m/s^2 along z unless its model says
            otherwise: the sag under self-weight with consistent beam loads, rigid bodies and
            point masses at their centres) or a (3,) gravity vector (m/s^2).

    Returns:
        The :class:`Deflection`.
    """
    loads = tuple((f, _wrench(w)) for f, w in (loads.items() if isinstance(loads, dict) else loads))
    f = raw_loads(model, loads, gravity)
    z = _solve(model, model.elimination.restrict(f))
    x = model.elimination.apply(z)
    x.setflags(write=False)
    f.setflags(write=False)
    nodal = x[: 6 * model.layout.n_nodes].reshape(-1, 6)
    issue = small_displacement_issue(nodal, robot_size(model.structure.nodes), "the deflection")
    if issue:
        warnings.warn(issue, SmallDisplacementWarning, stacklevel=2)
    g = _gravity_vector(model, gravity)
    return Deflection(loads, x, nodal, model, f, g)


def _gravity_vector(model, gravity):
    """The (3,) gravity that ``gravity`` (False, True, a vector) applies, or None."""
    if gravity is False or gravity is None:
        return None
    if gravity is True:
        g = np.array(model.layout.robot.model.gravity.linear, float)
    else:
        g = np.asarray(gravity, float).copy()
    g.setflags(write=False)
    return g


@limited_blas
def cartesian_compliance(model: ElasticModel, frame: str) -> np.ndarray:
    """6x6 Cartesian compliance at a frame's origin: ``[u; r] = C [F; C]`` (world axes).

    Units: m/N, m/(N m) = rad/N, rad/(N m).
    """
    B = model.frame_map(frame)
    F = model.elimination.restrict(B.T.toarray())
    Z = _solve(model, F)
    C = np.asarray(B @ model.elimination.apply(Z))
    return 0.5 * (C + C.T)


#: the deprecated names of this module (``compliance``: :func:`cartesian_compliance`)
__getattr__ = module_aliases(__name__, {"compliance": "cartesian_compliance"})
