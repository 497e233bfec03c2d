"""Elastic response along a rigid motion: linear kineto-elastodynamics (docs §11).

About the rigid motion ``q_r(t)`` of a :class:`~pkm_pin.kinematics.trajectory.Trajectory` the
elastic coordinates ``u`` obey

    M(q_r) u'' + C u' + K(q_r) u = f(t),

with ``K``, ``M`` and the constraint elimination rebuilt at every sample (nothing stale), and
``f`` the d'Alembert loads of the rigid motion and gravity on every beam, rigid body and point
mass (:mod:`pkm_pin.elastic.loads`). Integration: Newmark's average acceleration (``beta = 1/4``,
``gamma = 1/2``, unconditionally stable, no numerical damping) with the matrices of the new
sample,

    (K + 4/dt^2 M + 2/dt C) u1 = f1 + M (4/dt^2 u0 + 4/dt u0' + u0'') + C (2/dt u0 + u0'),

from the static equilibrium under ``f(0)``. Between samples the state rides with the bodies: the
nodal arrays of ``(u, u', u'')`` are turned by each node's joint rotation increment, then read in
the new sample's coordinates. Damping: modal, ``C = M Phi diag(2 zeta w) Phi^T M`` over the lowest
``damping_modes`` modes of each sample, or Rayleigh ``C = alpha M + beta K``. ``quasi_static``
drops the elastic inertia (``K u = f``). Left out, as in the design: the terms that couple the
elastic velocity with the rigid motion (Coriolis of ``u'``, centrifugal stiffening).

The deviation of a frame is its displacement ``[u; r]`` from the rigid motion (m, rad, world).
Actuator torques: rigid from pinocchio (:mod:`pkm_pin.kinematics.rigid_dynamics`); elastic = rigid
+ the elastic inertia's reaction ``dx_a^T M x''`` for locked actuators (``dx_a``: the nodal
motion of a unit actuator rate, loops closed), the spring torque ``k theta`` for elastic ones.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from pkm_pin._blas import limited_blas
from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.analysis.response import Response, summarize
from pkm_pin.elastic.assembly import MASS_MODELS, raw_matrices
from pkm_pin.elastic.condensation import CONDENSATIONS
from pkm_pin.elastic.loads import motion_loads
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import MechanismError, OptionError
from pkm_pin.geometry import G_batch
from pkm_pin.kinematics.residuals import LWA, closure_rows, evaluate
from pkm_pin.kinematics.rigid_dynamics import actuated_joints, inverse_dynamics
from pkm_pin.linalg.decisions import dense, m_normalise
from pkm_pin.options import check_choice, check_count, check_ratio

__all__ = ["DynamicsOptions", "elastic_response"]

#: a mode is resolved by the time step when its period spans at least this many steps
STEPS_PER_PERIOD = 10


@dataclass(frozen=True)
class DynamicsOptions:
    """Numerical choices of an elastic response.

    Attributes:
        damping: modal damping ratio zeta of every computed mode (default 0.02).
        rayleigh: ``(alpha, beta)`` of Rayleigh damping ``C = alpha M + beta K`` (1/s, s);
            replaces the modal damping when given.
        damping_modes: modes that carry the modal damping.
        modes_every: the damping modes are solved every this many samples and carried with
            the bodies in between (M-normalised at each sample's M); 1 solves them at every
            sample. K, M and the elimination are rebuilt at every sample regardless.
        gravity: include gravity (the robot model's, -9.81 m/s^2 along z by default).
        quasi_static: drop the elastic inertia (``K u = f`` at every sample).
        mass: beam mass model (``consistent`` or ``lumped``).
        condensation: ``cammarata`` or ``none``.
        band: settling band, relative to the peak dynamic deviation.
    """

    damping: float = 0.02
    rayleigh: tuple | None = None
    damping_modes: int = 10
    modes_every: int = 10
    gravity: bool = True
    quasi_static: bool = False
    mass: str = "consistent"
    condensation: str = "cammarata"
    band: float = 0.05

    def __post_init__(self):
        check_ratio("damping", self.damping)
        check_count("damping_modes", self.damping_modes)
        check_count("modes_every", self.modes_every)
        check_choice("mass", self.mass, MASS_MODELS)
        check_choice("condensation", self.condensation, CONDENSATIONS)
        check_ratio("band", self.band)
        if self.rayleigh is not None:
            r = tuple(float(v) for v in self.rayleigh)
            if len(r) != 2 or not all(np.isfinite(r)) or min(r) < 0:
                raise OptionError(f"rayleigh must be (alpha >= 0, beta >= 0), got {self.rayleigh}")
            object.__setattr__(self, "rayleigh", r)


@dataclass
class _State:
    """Newmark state in one sample's coordinates, and that sample's raw expansion."""

    u: np.ndarray
    ud: np.ndarray
    udd: np.ndarray
    model: object = None
    R: np.ndarray = field(default=None)


def _damping(K, M, V, w2, options: DynamicsOptions):
    """Damping matrix of one sample: Rayleigh, or modal over the (M-normalised) shapes V."""
    if options.rayleigh is not None:
        a, b = options.rayleigh
        return a * M + b * K
    MV = M @ V
    return (MV * (2.0 * options.damping * np.sqrt(np.maximum(w2, 0.0)))) @ MV.T


def _carry(old_model, R_old, Y, model, R_new) -> np.ndarray:
    """Columns ``Y`` (n_old, c) of ``old_model``'s coordinates, their nodal arrays turned with
    their bodies (``R_new R_old^T`` of each node's joint), read in ``model``'s coordinates."""
    X = old_model.expand(Y)
    lay = old_model.layout
    nn = lay.n_nodes
    Rn = (R_new @ R_old.transpose(0, 2, 1))[lay.node_joint]  # (nn, 3, 3)
    nodal = X[: 6 * nn].reshape(nn, 2, 3, -1)  # node, (u | r), xyz, column
    X[: 6 * nn] = np.einsum("nij,nkjc->nkic", Rn, nodal).reshape(6 * nn, -1)
    return X[model.coordinate_dofs]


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
        if j:
            JN[j] = pin.getJointJacobian(rm, data, int(j), LWA) @ N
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


@limited_blas
def elastic_response(
    layout, trajectory, *, frame: str, options: DynamicsOptions | None = None, progress=None
) -> Response:
    """Elastic response of a robot along a rigid motion, and its tool deviation.

    Args:
        layout: The elastic :class:`~pkm_pin.elastic.layout.Layout` of the robot.
        trajectory: The rigid motion (:mod:`pkm_pin.kinematics.trajectory`).
        frame: Frame whose deviation is reported (a tool or platform frame).
        options: :class:`DynamicsOptions`.
        progress: Optional callable ``progress(k, n)`` after each sample.

    Returns:
        The :class:`~pkm_pin.analysis.response.Response`.

    Raises:
        MechanismError: The structure is a mechanism at the first pose (no static start).
    """
    options = options or DynamicsOptions()
    robot = layout.robot
    layout.robot.frame_id(frame)  # unknown frames fail before the work
    nq, nv = robot.model.nq, robot.model.nv
    if trajectory.q.shape[1:] != (nq,) or trajectory.v.shape[1:] != (nv,):
        raise OptionError(
            f"the trajectory has {trajectory.q.shape[1]} joint values per sample, "
            f"robot {robot.name!r} has nq = {nq} (a motion of another robot?)"
        )
    rigid = inverse_dynamics(robot, trajectory, gravity=options.gravity)
    g = None if options.gravity else np.zeros(3)
    _, vi, names = actuated_joints(robot)
    elastic_names = {c.name for c in layout.connections if c.stiffness is not None}
    data = robot.model.createData()
    t = trajectory.t
    n, dt = t.size, trajectory.dt
    dev, tau_el = np.empty((n, 6)), np.empty((n, len(names)))
    nodal = np.empty((n, layout.n_nodes, 6))
    rigid_pos = np.empty((n, 3))
    timing = {"model": 0.0, "loads": 0.0, "integration": 0.0, "outputs": 0.0}
    state, first_w2, w2 = None, None, None
    for k in range(n):
        t0 = time.perf_counter()
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        model = build_model(layout, q, mass=options.mass, condensation=options.condensation)
        K, M = dense(model.K), dense(model.M)
        t1 = time.perf_counter()
        f_raw = motion_loads(model, q, v, a, gravity=g, data=data)
        f = model.condensation.reduce_load(model.elimination.restrict(f_raw))
        t2 = time.perf_counter()
        R = model.structure.joint_R
        if not options.quasi_static:
            if k % options.modes_every == 0:
                w2, V, _, _ = lowest_eigenpairs(K, M, min(options.damping_modes, K.shape[0]))
            else:
                V = m_normalise(_carry(state.model, state.R, V, model, R), M)
            C = _damping(K, M, V, w2, options)
        if w2 is not None:  # the highest frequencies met along the motion, mode by mode
            first_w2 = (
                w2 if first_w2 is None else np.maximum(first_w2[: w2.size], w2[: first_w2.size])
            )
        if state is None or options.quasi_static:
            u = _static(K, f, t[k])
            ud = udd = np.zeros_like(u)
        else:
            u0, ud0, udd0 = _carry(
                state.model, state.R, np.column_stack([state.u, state.ud, state.udd]), model, R
            ).T
            c2, c1 = 4.0 / dt**2, 2.0 / dt
            Keff = K + c2 * M + c1 * C
            rhs = f + M @ (c2 * u0 + 2.0 * c1 * ud0 + udd0) + C @ (c1 * u0 + ud0)
            u = sla.cho_solve(sla.cho_factor(Keff, check_finite=False), rhs, check_finite=False)
            udd = c2 * (u - u0) - 2.0 * c1 * ud0 - udd0
            ud = ud0 + 0.5 * dt * (udd0 + udd)
        state = _State(u, ud, udd, model, R)
        t3 = time.perf_counter()
        x, xdd = model.expand(np.column_stack([u, udd])).T
        dev[k] = model.frame_displacement(frame, x)
        nodal[k] = model.node_displacements(x)
        rigid_pos[k] = model.structure.frame_point(frame)
        dx = _actuator_motion(model, data, _mechanism_rates(robot, q, vi))
        extra = dx.T @ (_raw_mass(model) @ xdd)
        springs = _spring_torques(model, x, elastic_names)
        tau_el[k] = [springs.get(nm, rigid.torque[k, i] + extra[i]) for i, nm in enumerate(names)]
        timing["model"] += t1 - t0
        timing["loads"] += t2 - t1
        timing["integration"] += t3 - t2
        timing["outputs"] += time.perf_counter() - t3
        if progress is not None:
            progress(k + 1, n)
    _warn_resolution(first_w2, dt)
    return summarize(
        trajectory,
        frame,
        dev,
        rigid_pos,
        rigid,
        tau_el,
        names,
        options,
        timing,
        final_model=state.model,
        final_state=(state.u, state.ud),
        nodal=nodal,
    )


def _raw_mass(model):
    """The raw mass matrix of the model's pose (dense up to the assembly limit, else CSR)."""
    return raw_matrices(model.structure, model.mass)[1]


def _static(K, f, t):
    try:
        cf = sla.cho_factor(K, check_finite=False)
    except np.linalg.LinAlgError:
        raise MechanismError(
            f"the structure is a mechanism at t = {t:.6g} s: no static "
            "equilibrium to start from (lock or stiffen a joint)"
        ) from None
    return sla.cho_solve(cf, f, check_finite=False)


def _warn_resolution(w2, dt) -> None:
    """Warn when ``dt`` does not resolve the first modes (period < STEPS_PER_PERIOD dt)."""
    if w2 is None or not np.size(w2):
        return
    f = np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
    ok = f * dt * STEPS_PER_PERIOD <= 1.0
    if not ok.all():
        last = int(np.argmin(ok))  # the first unresolved mode
        which = f"the first {last} mode(s) only" if last else "none of the modes"
        warnings.warn(
            f"dt = {dt:g} s resolves {which} (f <= "
            f"{1.0 / (STEPS_PER_PERIOD * dt):.4g} Hz, {STEPS_PER_PERIOD} steps per "
            f"period); mode {last + 1} is at {f[last]:.4g} Hz: use dt <= "
            f"{1.0 / (STEPS_PER_PERIOD * f[last]):.3g} s to resolve it",
            stacklevel=4,
        )
