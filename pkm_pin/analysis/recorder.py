"""What an elastic response keeps of each sample, and its :class:`Response` at the end.

Per sample (:meth:`ResponseRecorder.record`): the deviation ``[u; r]`` of the frame from its
rigid motion (m, rad, world), the frame's rigid position, the elastic actuator torques and,
when asked, the elastic displacement of every node; per stage, the seconds spent. The rigid
torques come from pinocchio (:mod:`pkm_pin.kinematics.rigid_dynamics`) along the whole motion;
the elastic ones are rigid + the elastic inertia's reaction ``dx_a^T M x''`` for locked
actuators (``dx_a``: the nodal motion of a unit actuator rate, loops closed), the spring torque
``k theta`` for elastic ones. At the end (:meth:`ResponseRecorder.response`) the summary of
:mod:`pkm_pin.analysis.response`: peak and RMS deviation, the static deviation at the final
pose, residual vibration, settling time and the dominant mode.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin

from pkm_pin.analysis.linearity import (
    SmallDisplacementWarning,
    robot_size,
    small_displacement_issue,
)
from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.analysis.motion_terms import motion_terms
from pkm_pin.analysis.response import Response
from pkm_pin.analysis.second_order import second_order_translation
from pkm_pin.analysis.stress_history import StressRecorder
from pkm_pin.elastic.assembly import raw_matrices
from pkm_pin.elastic.loads import motion_loads
from pkm_pin.geometry import G_batch
from pkm_pin.kinematics.residuals import LWA, closure_rows, evaluate
from pkm_pin.kinematics.rigid_dynamics import actuated_joints, inverse_dynamics
from pkm_pin.linalg.decisions import dense
from pkm_pin.resources import check_memory

__all__ = ["STAGES", "ResponseRecorder"]

#: the stages of a sample that are timed, in their order
STAGES = ("model", "loads", "integration", "outputs")


class ResponseRecorder:
    """The series of an elastic response, sample by sample, and its :class:`Response`.

    Args:
        layout: The elastic layout.
        trajectory: The rigid motion (its samples fix the length of the series).
        frame: The frame whose deviation is recorded.
        options: The :class:`~pkm_pin.analysis.dynamics.DynamicsOptions` (``gravity`` for the
            rigid torques and the final static deviation, ``band`` for the settling time).
        nodal: Record the displacement of every node (for the viewer).
        stress: Record the von Mises stress of every element end
            (:class:`~pkm_pin.analysis.stress_history.StressRecorder`).

    Raises:
        KinematicsError: The rigid actuators cannot balance the motion at some sample.
    """

    def __init__(
        self, layout, trajectory, *, frame: str, options, nodal: bool = True, stress=False
    ):
        robot = layout.robot
        self.layout, self.trajectory, self.frame, self.options = layout, trajectory, frame, options
        self.rigid = inverse_dynamics(robot, trajectory, gravity=options.gravity)
        _, self._vi, self.joints = actuated_joints(robot)
        self._elastic = {c.name for c in layout.connections if c.stiffness is not None}
        self._data = robot.model.createData()
        n = trajectory.t.size
        per_sample = 6 + len(self.joints) + 3 + (6 * layout.n_nodes if nodal else 0)
        check_memory(
            f"the response of {n} samples", 8.0 * n * per_sample, "a larger dt or a shorter motion"
        )
        self.deviation = np.empty((n, 6))
        self.elastic_torque = np.empty((n, len(self.joints)))
        self.nodal = np.empty((n, layout.n_nodes, 6)) if nodal else None
        self.rigid_position = np.empty((n, 3))
        self.f1_hz = np.full(n, np.nan)
        self.timing = dict.fromkeys(STAGES, 0.0)
        g = robot.model.gravity.linear if options.gravity else np.zeros(3)
        self.stress = StressRecorder(layout, trajectory, g) if stress else None
        self.geometric = getattr(options, "model", "ked") == "ked-geometric"

    def record(self, k: int, state, f1_hz: float = float("nan")) -> None:
        """Keep sample ``k`` of the :class:`~pkm_pin.analysis.newmark.NewmarkState` ``state``
        (its model is the sample's) and its lowest elastic frequency ``f1_hz`` (Hz)."""
        self.f1_hz[k] = f1_hz
        model, frame = state.model, self.frame
        x, xdd = model.expand(np.column_stack([state.u, state.udd])).T
        self.deviation[k] = model.frame_displacement(frame, x)
        if self.geometric:  # the deviation to second order (foreshortening)
            self.deviation[k, :3] += second_order_translation(model, x, frame)
        if self.nodal is not None:
            self.nodal[k] = model.node_displacements(x)
        if self.stress is not None:
            self.stress.record(k, model, x, xdd)
        self.rigid_position[k] = model.structure.frame_point(frame)
        q = self.trajectory.q[k]
        dx = _actuator_motion(model, self._data, _mechanism_rates(self.layout.robot, q, self._vi))
        extra = dx.T @ (_raw_mass(model) @ xdd)
        springs = _spring_torques(model, x, self._elastic)
        rigid = self.rigid.torque[k]
        self.elastic_torque[k] = [
            springs.get(nm, rigid[i] + extra[i]) for i, nm in enumerate(self.joints)
        ]

    def store(self, k, deviation, rigid_position, torque, nodal=None) -> None:
        """Keep the samples ``k`` (an index or a slice) given their values: the frame's
        deviation (..., 6), its rigid position (..., 3), the elastic actuator torques
        (..., n_a) and, when recorded, the nodal displacements (..., 6 n_nodes) (what
        :meth:`record` computes from a full state)."""
        self.deviation[k] = deviation
        self.rigid_position[k] = rigid_position
        self.elastic_torque[k] = torque
        if self.nodal is not None:
            self.nodal[k] = np.reshape(nodal, self.nodal[k].shape)

    def torque_rows(self, model):
        """The elastic actuator torques of the model's pose as maps of the raw displacement
        ``x`` and acceleration ``x''``: ``tau = rigid_mask * tau_rigid + Ud x + Ua x''``.

        Returns:
            ``(Ud, Ua)`` (n_a, n_raw) and the (n_a,) mask of the actuators whose torque is
            the rigid one plus the elastic inertia's reaction (not a spring's).
        """
        q = model.q
        dx = _actuator_motion(model, self._data, _mechanism_rates(self.layout.robot, q, self._vi))
        Ua = np.asarray((_raw_mass(model).T @ dx).T)
        Ud = np.zeros_like(Ua)
        mask = np.ones(len(self.joints))
        springs = {
            c.name: c
            for c in model.layout.connections
            if c.stiffness is not None and c.kind == "joint" and c.name in self._elastic
        }
        for i, name in enumerate(self.joints):
            c = springs.get(name)
            if c is not None:
                Ua[i], mask[i] = 0.0, 0.0
                Ud[i, c.dof0] = -c.stiffness[0]
        return Ud, Ua, mask

    def add_times(self, marks) -> None:
        """Add the seconds between consecutive ``marks`` (one more than :data:`STAGES`) to the
        stages in their order."""
        for stage, t0, t1 in zip(STAGES, marks[:-1], marks[1:]):
            self.timing[stage] += t1 - t0

    def response(self, final) -> Response:
        """The :class:`Response` of the recorded series; ``final``: the last sample's
        :class:`~pkm_pin.analysis.newmark.NewmarkState` (the final pose, the residual motion)."""
        tr, frame, options, dev = self.trajectory, self.frame, self.options, self.deviation
        t, moving, model = tr.t, tr.moving, final.model
        u = np.linalg.norm(dev[:, :3], axis=1)
        peak = float(u[moving].max())
        rms = float(np.sqrt(np.mean(u[moving] ** 2)))
        rot = float(np.linalg.norm(dev[:, 3:], axis=1)[moving].max())
        y_static = _static_final(model, None if options.gravity else np.zeros(3), self.geometric)
        x_static = model.expand(y_static)
        static_dev = model.frame_map(frame) @ x_static
        if self.geometric:
            static_dev[:3] += second_order_translation(model, x_static, frame)
        after = ~moving
        residual = settling = None
        mode = freq = None
        if after.any():
            e = np.linalg.norm(dev[after, :3] - static_dev[:3], axis=1)
            residual = float(e.max())
            outside = np.flatnonzero(e > options.band * peak)
            if outside.size == 0:
                settling = 0.0
            elif outside[-1] < e.size - 1:
                settling = float(t[after][outside[-1] + 1] - tr.t_stop)
            mode, freq = _dominant(model, frame, final.u - y_static, final.ud)
        what = f"the dynamic deviation of {frame}"
        issue = small_displacement_issue(dev, robot_size(model.structure.nodes), what)
        if issue:
            warnings.warn(issue, SmallDisplacementWarning, stacklevel=3)
        for a in (dev, self.rigid_position, self.elastic_torque, static_dev, self.f1_hz):
            a.setflags(write=False)
        return Response(
            t,
            float(tr.t_stop),
            frame,
            dev,
            self.rigid_position,
            tuple(self.joints),
            self.rigid.torque,
            self.elastic_torque,
            peak,
            rms,
            rot,
            static_dev,
            residual,
            settling,
            mode,
            freq,
            tr.q,
            self.nodal,
            model.layout,
            options,
            f1_hz=self.f1_hz,
            stress=None if self.stress is None else self.stress.history(),
            timing=dict(self.timing),
        )


def _mechanism_rates(robot, q, vi) -> np.ndarray:
    """(nv, n_a) joint velocities of unit actuator rates with the loops closed."""
    nv = robot.model.nv
    S = np.eye(nv)[vi]
    if not getattr(robot, "loops", ()):
        return S.T
    Jc = closure_rows(robot, evaluate(robot, q))[1]
    A = np.vstack([Jc, S])
    rhs = np.vstack([np.zeros((Jc.shape[0], vi.size)), np.eye(vi.size)])
    return np.linalg.lstsq(A, rhs, rcond=None)[0]


def _actuator_motion(model, data, N) -> np.ndarray:
    """(n_raw, n_a) raw nodal motion of the actuator rates ``N`` (rigid bodies, closed loops)."""
    st, lay = model.structure, model.layout
    rm = lay.robot.model
    pin.computeJointJacobians(rm, data, st.q)
    JN = np.zeros((rm.njoints, 6, N.shape[1]))
    for j in np.unique(lay.node_joint):
        if j:  # (6, nv) even at nv = 1, where pinocchio returns a (6,) vector
            JN[j] = pin.getJointJacobian(rm, data, int(j), LWA).reshape(6, rm.nv) @ N
    j = lay.node_joint
    out = np.zeros((lay.n_raw, N.shape[1]))
    out[: 6 * lay.n_nodes] = (G_batch(st.nodes - st.joint_t[j]) @ JN[j]).reshape(-1, N.shape[1])
    for c in lay.connections:  # elastic joint springs of the tree move with their joints
        if c.stiffness is not None and c.kind == "joint":
            vi = [
                i
                for jj, keep in zip(c.chain, c.chain_cols)
                for i, kk in zip(
                    range(rm.joints[jj].idx_v, rm.joints[jj].idx_v + rm.joints[jj].nv), keep
                )
                if kk
            ]
            out[c.theta] = N[vi]
    return out


def _spring_torques(model, x, names) -> dict:
    """Joint torques ``-k theta`` of the elastic tree joints named in ``names``: what the
    spring, deflected by ``theta`` (the child side relative to the parent side), applies to the
    child, in the sign convention of the rigid (RNEA) torque."""
    out = {}
    for c in model.layout.connections:
        if c.stiffness is not None and c.kind == "joint" and c.name in names:
            out[c.name] = float(-c.stiffness[0] * x[c.dof0])
    return out


def _raw_mass(model):
    """The raw mass matrix of the model's pose (dense up to the assembly limit, else CSR)."""
    return raw_matrices(model.structure, model.mass)[1]


def _static_final(model, gravity, geometric: bool = False) -> np.ndarray:
    """Equilibrium (y coordinates) at the final pose at rest (``geometric``: with the
    geometric stiffness of the weight's axial forces)."""
    robot_model = model.layout.robot.model
    z = np.zeros(robot_model.nv)
    f_raw = motion_loads(model, model.q, z, z, gravity=gravity)
    f = model.condensation.reduce_load(model.elimination.restrict(f_raw))
    K = dense(model.K)
    if geometric:
        g = robot_model.gravity.linear if gravity is None else gravity
        data = robot_model.createData()
        K = (
            K
            + motion_terms(model, model.q, z, z, gravity=np.asarray(g, float), data=data).stiffness
        )
    return np.linalg.solve(K, f)


def _dominant(model, frame, du, dud, count: int = 10):
    """(1-based mode, Hz) of the final model's mode carrying most of the frame's vibration."""
    k = min(count, model.n_dofs)
    w2, V, _, _ = lowest_eigenpairs(model.K, model.M, k)
    w = np.sqrt(np.maximum(w2, 1e-300))
    MV = model.M @ V
    eta, etad = MV.T @ du, MV.T @ dud
    amp = np.hypot(eta, etad / w)
    reach = np.linalg.norm((model.frame_map(frame) @ model.expand(V))[:3], axis=0)
    i = int(np.argmax(amp * reach))
    return i + 1, float(w[i] / (2 * np.pi))
