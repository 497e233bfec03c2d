"""Elastic response along a motion on a pose-dependent reduced basis (``reduction="modal"``).

The equations are those of :mod:`pkm_pin.analysis.dynamics`, ``M u'' + C u' + K u = f``,
sought in a basis ``Phi`` of Ritz vectors (:mod:`pkm_pin.analysis.reduced_basis`: the lowest
modes, warm-started from the last window end by one step of subspace iteration, and the
static corrections of the motion's principal load directions), rebuilt at the ends of
windows (:func:`_ends`: the path turns by at most ``basis_rotation`` within one, and the basis
by at most :data:`ALIGN_COS`). Each end's basis is rotated onto the last one's (orthogonal
Procrustes, :func:`~pkm_pin.analysis.reduced_basis.transported`), so the reduced coordinates keep
their meaning and the state passes from window to window unchanged; within a window the
reduced operators are interpolated linearly between its ends. The loads are exact at every
sample of that interpolation, ``f_r = (X^T B) p(t)``, with the field parameters ``p`` of
pinocchio's forward kinematics (:mod:`pkm_pin.elastic.load_matrix`). The reduced equations are stepped by the same
Newmark update as the full ones (:func:`~pkm_pin.analysis.newmark.newmark_update`); damping is
modal over the lowest ``damping_modes`` Ritz vectors or Rayleigh on the reduced matrices.

Error estimate: at every window end the full model's residual ``r = f - K y - C y' - M y''``
of the reduced state is turned into the static correction it misses, ``e = K^-1 r``; its
largest frame translation over the ends is ``Response.reduction["error_estimate_m"]`` (the
quasi-static part of what the basis leaves out, which dominates when the loads' content lies
below the modes left out). f1 along the motion: the lowest Ritz value at each end (an upper
bound), linear in the path between.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from pkm_pin.analysis.linearity import robot_size
from pkm_pin.analysis.modal import lowest_eigenpairs
from pkm_pin.analysis.newmark import NewmarkState, carry, newmark_update, warn_resolution
from pkm_pin.analysis.reduced_basis import (
    load_directions,
    pose_maps,
    ritz_basis,
    transported,
    path_parameter,
)
from pkm_pin.elastic.load_matrix import field_parameters, load_matrix
from pkm_pin.elastic.loads import RigidMotion, rigid_motion
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import MechanismError
from pkm_pin.geometry import joint_placements
from pkm_pin.linalg.decisions import dense

__all__ = ["reduced_response"]


@dataclass(frozen=True, eq=False)
class _Pose:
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


class _Run:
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

    def pose(self, k) -> _Pose:
        model = build_model(self.layout, self.tr.q[k], options=self.o.model_options)
        K, M = dense(model.K), dense(model.M)
        try:
            cho = sla.cho_factor(K, check_finite=False)
        except np.linalg.LinAlgError:
            raise MechanismError(
                f"the structure is a mechanism at t = {self.tr.t[k]:.6g} s: its stiffness "
                "is singular (lock or stiffen a joint, or use reduction 'none')"
            ) from None
        return _Pose(model, K, M, cho, load_matrix(model), k)

    def ritz(self, pose, modes=None):
        """Ritz pairs at ``pose`` on the lowest modes (exact: the first pose) or on one step
        of subspace iteration ``K^-1 M`` from the last end's lowest Ritz vectors ``modes``
        (carried), and the static corrections of the load directions."""
        if modes is None:
            start = lowest_eigenpairs(pose.K, pose.M, min(self.basis_modes, pose.K.shape[0]))[1]
        else:
            start = pose.solve(pose.M @ modes)
        static = pose.solve(pose.reduce(pose.loads.apply(self.directions)))
        return ritz_basis(pose.K, pose.M, np.column_stack([start, static]))

    def track(self, w2) -> None:
        """Keep the highest of the lowest ``m`` Ritz values met, mode by mode (the time
        step's resolution warning)."""
        m, top = min(self.m, w2.size), self.highest
        self.highest = w2[:m] if top is None else np.maximum(top[:m], w2[: top.size][:m])

    def maps(self, pose, Phi):
        """The Ritz values of the basis ``Phi`` at ``pose`` and its
        :class:`~pkm_pin.analysis.reduced_basis.PoseMaps` (modal damping: the lowest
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


@dataclass(eq=False)
class _End:
    """One window end: its sample, aligned basis, maps and Ritz values (``pose`` kept until
    the integration has passed it, for the residual)."""

    k: int
    t: float
    Phi: np.ndarray
    maps: object
    w2: np.ndarray
    pose: object


#: the lowest modes of the basis when ``basis_modes`` is not given: a tree robot's (serial
#: arm's) response lies in its lowest few; a closed loop's soft couplers spread it further up
#: (the shipped 3T1R against the full model: 1.5e-3 of the peak with 10, 1.2e-3 with 20)
TREE_MODES, LOOP_MODES = 10, 20

#: the error of the run on every window end is at most this times its difference from the run
#: on every other end when the error falls at least as (window length)^0.58 (1 / (2^p - 1) <= 2):
#: measured on seven serial arms, the error was 0.1 to 1.3 times the difference
RICHARDSON = 2.0

#: a window end whose basis turns by more than this (the cosine of the largest principal
#: angle between its basis and the last one's, carried) halves its window
ALIGN_COS = 0.998
#: the next window is sized for this fraction of the turn the last one allows (fewer halvings)
GROW = 0.6


def _ends(run):
    """The :class:`_End` records in order (a generator: each end built from the last).

    A window spans at most ``basis_samples`` samples and ``basis_rotation`` of the path
    ``s``; its length follows how fast the basis turns: a window whose span turns by more
    than :data:`ALIGN_COS` allows is halved, and the next one is sized for the same turn
    (``1 - cos`` grows as the square of the path).
    """
    o, s, n = run.o, run.s, run.tr.t.size
    a = run.first
    ritz_a = Phi = run.ritz(a)[1]
    w2, maps = run.maps(a, Phi)
    run.track(w2)
    yield _End(0, float(run.tr.t[0]), Phi, maps, w2, a)
    k0, span, most = 0, o.basis_rotation, o.basis_samples
    while k0 < n - 1:
        k1 = min(k0 + most, n - 1, int(np.searchsorted(s, s[k0] + span, "right")))
        k1 = max(k1, k0 + 1)
        b = run.pose(k1)
        Ra, Rb = run.R[k0], run.R[k1]
        w2, ritz = run.ritz(b, carry(a.model, Ra, ritz_a[:, : run.basis_modes], b.model, Rb))
        carried = carry(a.model, Ra, Phi, b.model, Rb)
        if ritz.shape[1] < Phi.shape[1]:  # a direction fell out: its smoothed carried one
            w2, ritz = ritz_basis(b.K, b.M, np.column_stack([ritz, b.solve(b.M @ carried)]))
        # the r lowest Ritz vectors: the basis keeps its size and its lowest modes
        moved, cos = transported(ritz[:, : Phi.shape[1]], b.M, carried)
        moved_by = s[k1] - s[k0]
        if cos < ALIGN_COS and k1 - k0 > 1:  # halved, in samples and in path
            span, most = 0.5 * moved_by, max((k1 - k0) // 2, 1)
            continue
        most = o.basis_samples
        if moved_by > 0:
            grow = np.sqrt((1.0 - ALIGN_COS) / max(1.0 - cos, 1e-16))
            span = min(o.basis_rotation, GROW * grow * moved_by)
        Phi = moved
        w2a, maps = run.maps(b, Phi)
        run.track(w2a)
        yield _End(k1, float(run.tr.t[k1]), Phi, maps, w2a, b)
        a, k0, ritz_a = b, k1, ritz


def _weights(x, nodes) -> np.ndarray:
    """(len(x), len(nodes)) Lagrange weights of the polynomial through ``nodes`` at ``x``."""
    x, nodes = np.asarray(x, float)[:, None], np.asarray(nodes, float)
    w = np.ones((x.shape[0], nodes.size))
    for i in range(nodes.size):
        for j in range(nodes.size):
            if i != j:
                w[:, i] *= (x[:, 0] - nodes[j]) / (nodes[i] - nodes[j])
    return w


def _window_weights(run, records, w):
    """The window's interpolation nodes (records) and the weights of its samples: the cubic
    in the path parameter ``s`` through the window's ends and the neighbours that lie apart
    from them (by at least a tenth of the window's span); linear in time where the window
    does not move."""
    k0, k1 = records[w].k, records[w + 1].k
    s, ks = run.s, np.arange(k0 + 1, k1 + 1)
    span = s[k1] - s[k0]
    if not span > 1e-12 * (1.0 + abs(s[k1])):
        lam = (run.tr.t[ks] - run.tr.t[k0]) / (run.tr.t[k1] - run.tr.t[k0])
        return records[w : w + 2], np.column_stack([1.0 - lam, lam])
    nodes = [records[w], records[w + 1]]
    if w > 0 and s[k0] - s[records[w - 1].k] > 0.1 * span:
        nodes.insert(0, records[w - 1])
    if w + 2 < len(records) and s[records[w + 2].k] - s[k1] > 0.1 * span:
        nodes.append(records[w + 2])
    return nodes, _weights(s[ks], [s[r.k] for r in nodes])


def _window(run, records, w, state):
    """Integrate the samples of window ``w`` (records ``w`` to ``w + 1``), the operators
    interpolated by the cubic of :func:`_window_weights`. Returns the state at its end, the
    window's nodes and weights, and the (m, r) reduced displacements and accelerations of
    its samples."""
    o, dt = run.o, run.tr.dt
    nodes, c = _window_weights(run, records, w)
    stack = lambda name: np.stack([getattr(r.maps, name) for r in nodes])  # noqa: E731
    K, M, C, P = (stack(nm) for nm in ("K", "M", "C", "P"))
    k0, k1 = records[w].k, records[w + 1].k
    mix = lambda A: np.einsum("kn,nab->kab", c, A)  # noqa: E731 (the sample's operators)
    f = np.einsum("kn,nrj,kj->kr", c, P, run.p[k0 + 1 : k1 + 1])
    if o.quasi_static:
        eta = np.linalg.solve(mix(K), f[:, :, None])[:, :, 0]
        return (eta[-1], np.zeros_like(eta[-1]), np.zeros_like(eta[-1])), nodes, c, eta, 0 * eta
    Ms, Cs = mix(M), mix(C)
    inverse = np.linalg.inv(mix(K) + (4.0 / dt**2) * Ms + (2.0 / dt) * Cs)
    eta, etadd = np.empty_like(f), np.empty_like(f)
    for i in range(f.shape[0]):
        state = newmark_update(None, Ms[i], Cs[i], f[i], state, dt, np.dot, inverse[i])
        eta[i], etadd[i] = state[0], state[2]
    return state, nodes, c, eta, etadd


def _outputs(run, nodes, c, eta, etadd, ks) -> None:
    """Record the samples ``ks`` of a window from their reduced states through the window's
    interpolated maps (deviation, actuator torques, nodal displacements)."""
    out = lambda name, x: np.einsum(  # noqa: E731
        "kn,nar,kr->ka", c, np.stack([getattr(r.maps, name) for r in nodes]), x
    )
    torque = run.mask * run.rec.rigid.torque[ks] + out("Td", eta) + out("Ta", etadd)
    nodal = out("N", eta) if run.nodal_rows is not None else None
    run.rec.store(ks, out("D", eta), run.rigid_position[ks], torque, nodal)


def reduced_response(layout, trajectory, *, frame, options, recorder, progress=None):
    """The :class:`~pkm_pin.analysis.response.Response` of the module doc.

    Args:
        layout, trajectory, frame, options: as
            :func:`~pkm_pin.analysis.dynamics.elastic_response`.
        recorder: the :class:`~pkm_pin.analysis.recorder.ResponseRecorder` of the response.
        progress: optional ``progress(k, n)`` after each sample.

    Raises:
        MechanismError: The stiffness is singular at a window end.
    """
    o, tr, timing = options, trajectory, recorder.timing
    t0 = time.perf_counter()
    run = _Run(layout, tr, frame, o, recorder)
    n = tr.t.size
    timing["loads"] += time.perf_counter() - t0
    records, state = [], None
    built = _ends(run)

    def integrate(w):  # window w, once its cubic's last end exists
        nonlocal state
        t1 = time.perf_counter()
        state, nodes, c, eta, etadd = _window(run, records, w, state)
        t2 = time.perf_counter()
        start, end = records[w], records[w + 1]
        ks = slice(start.k + 1, end.k + 1)
        _outputs(run, nodes, c, eta, etadd, ks)
        run.estimate(end.pose, end.Phi, state, end.maps)
        path = run.s if run.s[end.k] > run.s[start.k] else tr.t  # along the path, or in time
        recorder.f1_hz[ks] = np.interp(
            path[ks], path[[start.k, end.k]], [_hz(start.w2[0]), _hz(end.w2[0])]
        )
        start.pose = None
        if w:  # no window's cubic reads it any more
            records[w - 1].maps = replace(records[w - 1].maps, N=None)
        timing["integration"] += t2 - t1
        timing["outputs"] += time.perf_counter() - t2
        if progress is not None:
            progress(end.k + 1, n)

    t1 = time.perf_counter()
    for j, end in enumerate(built):  # the generator builds the end: the model stage
        records.append(end)
        if j == 0:
            state = _static_start(run, end)
            _outputs(run, [end], np.ones((1, 1)), state[0][None], state[2][None], slice(0, 1))
            recorder.f1_hz[0] = _hz(end.w2[0])
        timing["model"] += time.perf_counter() - t1
        if j >= 2:
            integrate(j - 2)
        t1 = time.perf_counter()
    for w in range(max(len(records) - 2, 0), len(records) - 1):
        integrate(w)
    if not o.quasi_static:
        warn_resolution(run.highest, tr.dt, stacklevel=5)  # the caller of elastic_response
    last = records[-1]
    final = NewmarkState(*(last.Phi @ s for s in state), last.pose.model, last.pose.model.structure.joint_R)
    resp = recorder.response(final)
    t1 = time.perf_counter()
    coarse = _coarse_deviation(run, records)
    timing["integration"] += time.perf_counter() - t1
    peak = resp.peak_deviation_m
    interp = RICHARDSON * float(np.linalg.norm(coarse[:, :3] - resp.deviation[:, :3], axis=1).max())
    est = max(run.errors, default=0.0) + interp
    return resp.with_reduction(
        {
            "method": "modal",
            "basis_updates": len(records),
            "basis_size": int(last.Phi.shape[1]),
            "error_estimate_m": est,
            "residual_m": max(run.errors, default=0.0),
            "interpolation_m": interp,
            "error_estimate_relative": est / peak if peak > 0 else 0.0,
        }
    )


def _static_start(run, end):
    """The reduced state at rest under the first sample's loads (``K_r eta = P p``)."""
    eta = np.linalg.solve(end.maps.K, end.maps.P @ run.p[0])
    return eta, np.zeros_like(eta), np.zeros_like(eta)


def _coarse_deviation(run, records) -> np.ndarray:
    """(n, 6) the frame deviation of the same reduced run on every other window end (the
    last kept): its difference from the run on every end bounds the interpolation's error
    while that error falls as the windows shrink."""
    picked = records[::2] if (len(records) - 1) % 2 == 0 else records[::2] + [records[-1]]
    state = _static_start(run, picked[0])
    out = np.empty((run.tr.t.size, 6))
    out[0] = picked[0].maps.D @ state[0]
    for w in range(len(picked) - 1):
        state, nodes, c, eta, _ = _window(run, picked, w, state)
        D = np.stack([r.maps.D for r in nodes])
        out[picked[w].k + 1 : picked[w + 1].k + 1] = np.einsum("kn,nar,kr->ka", c, D, eta)
    return out


def _hz(w2) -> float:
    return float(np.sqrt(max(w2, 0.0)) / (2 * np.pi))
