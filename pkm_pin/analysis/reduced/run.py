"""The state of one reduced response: the motion's fields, the window ends' models, bases
and operators (:mod:`pkm_pin.analysis.reduced.response`).

Up front, pinocchio's forward kinematics of every sample gives the joint rotations, origins
and the load field parameters ``p`` (:func:`~pkm_pin.elastic.load_matrix.field_parameters`),
the principal load directions of the whole motion
(:func:`~pkm_pin.analysis.reduced.basis.load_directions`) and the geometric path ``s``. At a
window end, :class:`BasisPose` holds the full model and its Cholesky factor;
:meth:`ReducedRun.ritz` builds the Ritz basis there, :meth:`ReducedRun.maps` its operators
(with modal or Rayleigh damping), :meth:`ReducedRun.estimate` the residual part of the error
estimate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from pkm_pin.analysis.linearity import robot_size
from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.analysis.reduced.basis import load_directions, path_parameter, pose_maps, ritz_basis
from pkm_pin.elastic.load_matrix import field_parameters, load_matrix
from pkm_pin.elastic.loads import RigidMotion, rigid_motion
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import MechanismError
from pkm_pin.geometry import joint_placements
from pkm_pin.linalg.decisions import dense

__all__ = ["LOOP_MODES", "TREE_MODES", "BasisPose", "ReducedRun"]

#: the lowest modes of the basis when ``basis_modes`` is not given: a tree robot's (serial
#: arm's) response lies in its lowest few; a closed loop's soft couplers spread it further up
#: (the shipped 3T1R against the full model, default windows: 2.7e-3 of the peak with 10,
#: 1.2e-3 with 20)
TREE_MODES, LOOP_MODES = 10, 20


@dataclass(frozen=True, eq=False)
class BasisPose:
    """One window end: the model, its dense matrices, Cholesky factor and load matrix."""

    model: object
    K: np.ndarray
    M: np.ndarray
    cho: tuple
    loads: object
    k: int

    def solve(self, b):
        return sla.cho_solve(self.cho, b, check_finite=False)

    def reduce(self, f_raw):
        """Loads of the coordinates ``y`` (n, ...) from raw loads (n_raw, ...)."""
        m = self.model
        return m.condensation.reduce_load(m.elimination.restrict(f_raw))


class ReducedRun:
    """The state of one reduced response (see the module doc)."""

    def __init__(self, layout, trajectory, frame, options, recorder):
        self.layout, self.tr, self.frame, self.o, self.rec = (
            layout,
            trajectory,
            frame,
            options,
            recorder,
        )
        robot = layout.robot
        rm = robot.model
        self.g = np.array(rm.gravity.linear if options.gravity else np.zeros(3), float)
        data = rm.createData()
        n, nj = trajectory.t.size, rm.njoints
        self.R = np.empty((n, nj, 3, 3))
        fields = np.empty((4, n, nj, 3))  # origin, omega, alpha, acc of every sample
        for k in range(n):
            motion = rigid_motion(rm, data, trajectory.q[k], trajectory.v[k], trajectory.a[k])
            fields[:, k] = motion.origin, motion.omega, motion.alpha, motion.acc
            self.R[k] = joint_placements(data)[0]
        self.O = fields[0]
        self.p = field_parameters(RigidMotion(*fields), self.g)
        fj = rm.frames[robot.frame_id(frame)].parentJoint
        local = layout.frames[frame][1]
        self.rigid_position = np.einsum("nij,j->ni", self.R[:, fj], local) + self.O[:, fj]
        self.nodal_rows = 6 * layout.n_nodes if recorder.nodal is not None else None
        self.m = options.damping_modes
        loops = bool(getattr(layout.robot, "loops", ()))
        modes = options.basis_modes or (LOOP_MODES if loops else TREE_MODES)
        self.basis_modes = max(modes, options.damping_modes)
        self.directions = load_directions(self.p)
        self.first = self.pose(0)  # the first window end; the robot's size from its nodes
        self.size = robot_size(self.first.model.structure.nodes) or 1.0
        self.s = path_parameter(self.R, self.O, self.size)
        self.errors, self.highest = [], None

    def pose(self, k) -> BasisPose:
        model = build_model(self.layout, self.tr.q[k], options=self.o.model_options)
        K, M = dense(model.K), dense(model.M)
        try:
            cho = sla.cho_factor(K, check_finite=False)
        except np.linalg.LinAlgError:
            what = (
                "no static equilibrium to start from (lock or stiffen a joint)"
                if k == 0  # as the full model says it
                else "its stiffness is singular there (lock or stiffen a joint, or use "
                "reduction 'none': the full model steps through it)"
            )
            raise MechanismError(
                f"the structure is a mechanism at t = {self.tr.t[k]:.6g} s: {what}"
            ) from None
        return BasisPose(model, K, M, cho, load_matrix(model), k)

    def ritz(self, pose, modes=None):
        """Ritz pairs at ``pose`` on the lowest modes (exact: the first pose) or on one step
        of subspace iteration ``K^-1 M`` from the last end's lowest Ritz vectors ``modes``
        (carried), and the static corrections of the load directions."""
        if modes is None:
            start = lowest_eigenpairs(pose.K, pose.M, min(self.basis_modes, pose.K.shape[0]))[1]
        else:
            start = pose.solve(pose.M @ modes)
        cols = [start]
        if self.directions.shape[1]:  # no loads at all (at rest, no gravity): none
            cols.append(pose.solve(pose.reduce(pose.loads.apply(self.directions))))
        return ritz_basis(pose.K, pose.M, np.column_stack(cols))

    def track(self, w2) -> None:
        """Keep the highest of the lowest ``m`` Ritz values met, mode by mode (the time
        step's resolution warning)."""
        m, top = min(self.m, w2.size), self.highest
        self.highest = w2[:m] if top is None else np.maximum(top[:m], w2[: top.size][:m])

    def maps(self, pose, Phi):
        """The Ritz values of the basis ``Phi`` at ``pose`` and its
        :class:`~pkm_pin.analysis.reduced.basis.PoseMaps` (modal damping: the lowest
        ``damping_modes`` Ritz pairs, ``C = M Phi_m diag(2 zeta w) Phi_m^T M``)."""
        model, o = pose.model, self.o
        Ud, Ua, self.mask = self.rec.torque_rows(model)
        maps = pose_maps(
            pose.K,
            pose.M,
            Phi,
            model.expand(Phi),
            pose.loads,
            model.frame_offset(self.frame),
            (Ud, Ua),
            self.nodal_rows,
            None,
        )
        w2, Y = sla.eigh(maps.K, maps.M, check_finite=False)  # Ritz pairs, coordinates Y
        if o.rayleigh is None:
            m = min(self.m, w2.size)
            S = maps.M @ Y[:, :m]
            C = (S * (2.0 * o.damping * np.sqrt(np.maximum(w2[:m], 0.0)))) @ S.T
        else:
            a, b = o.rayleigh
            C = a * maps.M + b * maps.K
        return w2, replace(maps, C=C)

    def estimate(self, pose, Phi, state, maps):
        """The frame translation of ``K^-1 r``, ``r`` the full residual at a window end (the
        damping force ``M Phi M_r^-1 C_r eta'``: the full space's whose projection is
        ``C_r eta'``)."""
        y, yd, ydd = (Phi @ s for s in state)
        f = pose.reduce(pose.loads.apply(self.p[pose.k])[:, 0])
        damping = pose.M @ (Phi @ np.linalg.solve(maps.M, maps.C @ state[1]))
        r = f - pose.K @ y - pose.M @ ydd - damping
        e = pose.model.expand(pose.solve(r))
        dev = pose.model.frame_displacement(self.frame, e)
        self.errors.append(float(np.linalg.norm(dev[:3])))
