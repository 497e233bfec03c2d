"""Elastic response of serial arms vs a nonlinear Pinocchio simulation (rigid links + springs).

UR5 and panda (example-robot-data), every link rigid, every joint elastic with stiffness ``k``:
the elastic model is then exactly the joint-space spring model

    M(q) q'' + h(q, q') = K (q_m - q) + C (q_m' - q'),     C = beta K,

with the motor angles ``q_m(t)`` a rest-to-rest quintic. The reference integrates it with
``pin.aba`` (gravity on) and DOP853 (rtol 1e-10, atol 1e-14) in the deflection
``theta = q - q_m`` (so the tolerance applies to the small quantity), from the static
equilibrium ``g(q) = K (q_m - q)`` at ``q_m(0)`` (Newton). Its tool deviation is
``p(q) - p(q_m)`` (translation, world axes), its spring torque ``K (q_m - q)``.

The package solves the linearisation about ``q_m(t)`` without the terms that couple the elastic
velocity with the rigid motion (docs: "Coriolis of u'") and without the geometric stiffness of
gravity and inertia, so it differs from the reference by a linearisation error that falls as the
stiffness rises. A second, independent reference integrates exactly the package's stated linear
model ``M(q_m) theta'' + K theta = -rnea(q_m, q_m', q_m'')`` (tool deviation ``J(q_m) theta``):
the package must converge to it as dt^2 (Newmark's average acceleration).

Measured (T = 0.5 s motion + 0.1 s settle, 0.3 rad on 6 / 7 joints):

* undamped, k = 1e4, dt = 1e-3: error / peak 1.09 % (UR5, peak 3.7 mm), 2.46 % (panda, peak
  2.7 mm). Nearly all of it is the left-out velocity coupling ``(d rnea / d v) theta'``: adding it
  to the linear model brings the linear-vs-nonlinear gap to 0.37 % (UR5) and 0.68 % (panda);
  the gravity stiffness ``(d g / d q) theta`` is worth ~0.1 %;
* package vs its own linear model, k = 1e4: UR5 0.154 % / 0.607 %, panda 0.286 % / 1.14 % of the
  peak at dt = 1e-3 / 2e-3 (ratios 3.94, 3.98: dt^2);
* damping zeta_1 = 5 % (Rayleigh ``beta = 2 zeta / w_1``, the same C in both), k = 1e4 / 1e5 /
  1e6 at dt = 1e-3 / 5e-4 / 2.5e-4 (0.05 s settle): UR5 0.354 %, 0.042 %, 0.017 %; panda
  0.96 %, 0.063 %, 0.051 % (at k = 1e6 Newmark's dt^2 error is about half of it);
* the spring torque of the elastic joints (``elastic_torque``) matches ``K (q_m - q)`` to
  1.27 % (UR5) and 2.11 % (panda) of its peak (49 N m, 39 N m) (it had the wrong sign: fixed).

Bounds: the left-out terms against the spring's, ``(|d rnea / dv| w1 + |dg/dq|) / k`` (2-norms,
the largest along the motion; theta' ~ w1 theta in the vibration), is the linearisation's
relative error to first order (:func:`linearisation_bound`: 2.2 % UR5, 5.1 % panda at k = 1e4),
plus :data:`NEWMARK_RTOL` for the package's own integration (its dt^2 convergence is checked).
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from tolerances import EPS, FACTOR

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.kinematics.trajectory import quintic
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec

T_MOVE, T_SETTLE = 0.5, 0.1
#: settle of the stiffness sweep (shorter: the small steps of the stiff cases cost time)
SWEEP_SETTLE = 0.05
#: robot -> (tool frame, motor displacement of the move (rad, prismatic fingers 0))
CASES = {
    "ur5": ("tool0", np.array([0.3, -0.3, 0.3, 0.3, 0.3, 0.3])),
    "panda": ("panda_hand", np.array([0.3, -0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.0, 0.0])),
}
UR5_START = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
ZETA = 0.05
#: stiffness (N m/rad) -> time step (s) of the stiffness sweep
SWEEP = {1e4: 1e-3, 1e5: 5e-4, 1e6: 2.5e-4}
#: the package against its own linear model at dt = 1e-3 (Newmark, average acceleration): the
#: accuracy required of it, whose dt^2 convergence test_package_converges_... checks
NEWMARK_RTOL = 5e-3


@functools.cache
def robot(name):
    return pp.load_robot(name, geometry=False)


def start(name):
    return UR5_START.copy() if name == "ur5" else robot(name).q0.copy()


@functools.cache
def layout(name, k):
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joint_default=JointSpec("elastic", stiffness=k)
    )
    return pp.build_layout(robot(name), spec)


def profile(t, T):
    """Quintic s(t), s', s'' (written here, not taken from the package)."""
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    return (
        tau**3 * (10 - 15 * tau + 6 * tau**2),
        30 * tau**2 * (1 - tau) ** 2 / T,
        60 * tau * (1 - tau) * (1 - 2 * tau) / T**2,
    )


def motor(name, t):
    """q_m, v_m, a_m of the motors at time t."""
    s, ds, dds = profile(t, T_MOVE)
    dq = CASES[name][1]
    return start(name) + s * dq, ds * dq, dds * dq


def equilibrium(model, data, qm, K):
    """Deflection theta with g(qm + theta) = -K theta (Newton)."""
    th = np.zeros(model.nv)
    for _ in range(50):
        F = pin.computeGeneralizedGravity(model, data, qm + th) + K * th
        J = pin.computeGeneralizedGravityDerivatives(model, data, qm + th) + np.diag(K)
        step = np.linalg.solve(J, -F)
        th += step
        if np.abs(step).max() < 1e-16:
            break
    # Newton converges quadratically to the rounding of the residual's terms (g ~ K theta)
    g = pin.computeGeneralizedGravity(model, data, qm + th)
    tol = FACTOR * model.nv * EPS * np.abs(g).max()
    assert np.abs(g + K * th).max() <= tol
    return th


def integrate(rhs, y0, t_end, t=None):
    """DOP853, rtol 1e-10, atol 1e-14: the states at ``t`` (or the dense solution)."""
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        y0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-14,
        t_eval=t,
        dense_output=t is None,
    )
    assert sol.success
    return sol.y if t is not None else sol.sol


@functools.cache
def nonlinear(name, k, beta, dt, settle=T_SETTLE):
    """Reference: tool deviation (n, 3) and spring torque K (q_m - q) (n, nv) at the samples."""
    model = robot(name).model
    data = model.createData()
    nv, K = model.nv, np.full(model.nv, k)
    t = trajectory(name, dt, settle).t

    def rhs(ti, y):
        th, thd = y[:nv], y[nv:]
        qm, vm, am = motor(name, ti)
        tau = -K * th - beta * K * thd  # K (q_m - q) + beta K (q_m' - q')
        return np.concatenate([thd, pin.aba(model, data, qm + th, vm + thd, tau) - am])

    th0 = equilibrium(model, data, motor(name, 0.0)[0], K)
    theta = integrate(rhs, np.concatenate([th0, np.zeros(nv)]), t[-1], t)[:nv].T
    fid = model.getFrameId(CASES[name][0])
    dev = np.empty((t.size, 3))
    for i, ti in enumerate(t):
        qm = motor(name, ti)[0]
        pin.framesForwardKinematics(model, data, qm + theta[i])
        p = data.oMf[fid].translation.copy()
        pin.framesForwardKinematics(model, data, qm)
        dev[i] = p - data.oMf[fid].translation
    return dev, -K * theta


@functools.cache
def linear_solution(name, k, beta):
    """The package's stated linear model, integrated tightly: dense theta(t)."""
    model = robot(name).model
    data = model.createData()
    nv, K = model.nv, np.full(model.nv, k)

    def rhs(ti, y):
        th, thd = y[:nv], y[nv:]
        qm, vm, am = motor(name, ti)
        M = pin.crba(model, data, qm)
        M = np.triu(M) + np.triu(M, 1).T
        f = -pin.rnea(model, data, qm, vm, am) - K * th - beta * K * thd
        return np.concatenate([thd, np.linalg.solve(M, f)])

    th0 = -pin.computeGeneralizedGravity(model, data, motor(name, 0.0)[0]) / K
    return integrate(rhs, np.concatenate([th0, np.zeros(nv)]), T_MOVE + T_SETTLE)


def linear(name, k, beta, dt):
    """Tool deviation J(q_m) theta (n, 3) of the linear model at the samples."""
    model = robot(name).model
    data = model.createData()
    t = trajectory(name, dt).t
    theta = linear_solution(name, k, beta)(t)[: model.nv].T
    fid = model.getFrameId(CASES[name][0])
    dev = np.empty((t.size, 3))
    for i, ti in enumerate(t):
        J = pin.computeFrameJacobian(model, data, motor(name, ti)[0], fid, pin.LOCAL_WORLD_ALIGNED)
        dev[i] = J[:3] @ theta[i]
    return dev


@functools.cache
def trajectory(name, dt, settle=T_SETTLE):
    q0 = start(name)
    return quintic(robot(name), q0, q0 + CASES[name][1], T_MOVE, dt=dt, settle=settle)


def beta_of(name, k, zeta):
    """Rayleigh beta giving the first mode (at the start pose) the damping ratio zeta."""
    if zeta == 0.0:
        return 0.0
    w1 = (
        2
        * np.pi
        * pp.compute_modes(pp.build_model(layout(name, k), start(name)), 1).frequencies_hz[0]
    )
    return 2.0 * zeta / w1


@functools.cache
def package(name, k, zeta, dt, settle=T_SETTLE):
    beta = beta_of(name, k, zeta)
    options = DynamicsOptions(rayleigh=(0.0, beta)) if beta else DynamicsOptions(damping=0.0)
    with warnings.catch_warnings():  # the highest modes of the stiff cases are not resolved
        warnings.simplefilter("ignore", UserWarning)  # (they are damped or not excited)
        return elastic_response(
            layout(name, k), trajectory(name, dt, settle), frame=CASES[name][0], options=options
        ), beta


@functools.cache
def linearisation_bound(name, k):
    """First-order relative error of the package's linearisation (module doc)."""
    model = robot(name).model
    data = model.createData()
    w1 = (
        2
        * np.pi
        * pp.compute_modes(pp.build_model(layout(name, k), start(name)), 1).frequencies_hz[0]
    )
    worst = 0.0
    for t in np.linspace(0.0, T_MOVE, 26):
        qm, vm, am = motor(name, t)
        dv = pin.computeRNEADerivatives(model, data, qm, vm, am)[1]
        dg = pin.computeGeneralizedGravityDerivatives(model, data, qm)
        worst = max(worst, np.linalg.norm(dv, 2) * w1 + np.linalg.norm(dg, 2))
    return worst / k


def relative_error(a, b):
    """max |a - b| / max |b| over the samples (Euclidean norm of the translation rows)."""
    return float(np.linalg.norm(a - b, axis=1).max() / np.linalg.norm(b, axis=1).max())


# --------------------------------------------------------------------------- tests
def test_model_is_the_joint_spring_model():
    """Rigid links + elastic joints: the elastic coordinates are the joint deflections, the
    mass the CRBA mass of the arm, the stiffness diag(k) (what the reference assumes)."""
    for name in CASES:
        q = start(name)
        m = pp.build_model(layout(name, 1e4), q)
        model = robot(name).model
        assert m.n_dofs == model.nv
        assert m.labels() == [f"joint {model.names[j]} theta[0]" for j in range(1, model.njoints)]
        Mp = pin.crba(model, model.createData(), q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        # the rigid bodies' dyads summed through T^T M_raw T (n_raw terms) against crba
        n = m.layout.n_raw
        assert np.abs(m.M - Mp).max() <= FACTOR * n * EPS * np.abs(Mp).max()
        np.testing.assert_allclose(m.K, 1e4 * np.eye(model.nv), rtol=0, atol=n * EPS * 1e4)


@pytest.mark.parametrize("name", sorted(CASES))
def test_undamped_deviation_matches_nonlinear_simulation(name):
    """k = 1e4, no damping: tool deviation within the linearisation bound plus NEWMARK_RTOL
    (2.7 % UR5, 5.6 % panda; measured 1.09 %, 2.46 %), through the motion and the free
    vibration after the stop (peak-to-peak after the stop 19 % (UR5), 59 % (panda) of the
    peak)."""
    resp, _ = package(name, 1e4, 0.0, 1e-3)
    ref, _ = nonlinear(name, 1e4, 0.0, 1e-3)
    assert np.linalg.norm(ref, axis=1).max() > 1e-3  # a millimetre-scale deviation
    bound = linearisation_bound(name, 1e4) + NEWMARK_RTOL
    assert relative_error(resp.deviation[:, :3], ref) <= bound
    # the vibration after the stop is part of it (not only the quasi-static sag)
    after = ~resp.moving
    swing = np.ptp(ref[after], axis=0).max()
    assert swing > 0.1 * np.linalg.norm(ref, axis=1).max()


@pytest.mark.parametrize("name", sorted(CASES))
def test_package_converges_to_its_linear_model_as_dt_squared(name):
    """Against the package's own linear model (independently integrated): error <=
    NEWMARK_RTOL of the peak at dt = 1e-3 (measured 0.15 % UR5, 0.29 % panda), 4x larger at
    2 dt (measured ratios 3.94, 3.98: Newmark's dt^2; the reference's rtol 1e-10 is far
    below)."""
    errs = []
    for dt in (1e-3, 2e-3):
        resp, _ = package(name, 1e4, 0.0, dt)
        errs.append(relative_error(resp.deviation[:, :3], linear(name, 1e4, 0.0, dt)))
    assert errs[0] <= NEWMARK_RTOL
    assert 3.0 <= errs[1] / errs[0] <= 5.0, errs


@pytest.mark.parametrize("name", sorted(CASES))
def test_error_falls_as_stiffness_rises(name):
    """zeta_1 = 5 % Rayleigh damping in both: the linearisation error falls with k.

    Measured error / peak (k = 1e4, 1e5, 1e6): UR5 0.354 %, 0.042 %, 0.017 %;
    panda 0.96 %, 0.063 %, 0.051 %. The damped response follows the motion (theta' ~ theta /
    T, not w1 theta): the left-out terms fall as 1/k, the error by 8.4 and 15 per decade
    from 1e4 (asserted: 5); at 1e6 Newmark's dt^2 error is about half of it (asserted: it
    still falls). Errors of 1e-4 .. 1e-2: no round-off near these comparisons.
    """
    errs = {}
    for k, dt in SWEEP.items():
        resp, beta = package(name, k, ZETA, dt, SWEEP_SETTLE)
        ref, _ = nonlinear(name, k, beta, dt, SWEEP_SETTLE)
        errs[k] = relative_error(resp.deviation[:, :3], ref)
    assert errs[1e4] <= linearisation_bound(name, 1e4) + NEWMARK_RTOL, errs
    assert errs[1e5] <= errs[1e4] / 5, errs
    assert errs[1e6] < errs[1e5], errs


@pytest.mark.parametrize("name", sorted(CASES))
def test_elastic_joint_torque_is_the_spring_torque(name):
    """Elastic torque of an elastic joint = the spring torque the motor delivers, K (q_m - q),
    within the deviation's bound (the torque is K theta); it must also stay close to the
    rigid torque (same sign). Measured: 1.27 % (UR5), 2.11 % (panda) of the peak (200 % when
    the sign was wrong)."""
    resp, _ = package(name, 1e4, 0.0, 1e-3)
    _, ref = nonlinear(name, 1e4, 0.0, 1e-3)
    err = np.abs(resp.elastic_torque - ref).max() / np.abs(ref).max()
    assert err <= linearisation_bound(name, 1e4) + NEWMARK_RTOL
    # at rest (t = 0) the spring holds gravity: the package's static start (no gravity
    # stiffness) solves K theta = -g(q_m(0)), K = k I: elastic = rigid to the rounding
    g0 = np.abs(resp.rigid_torque[0]).max()
    tol = FACTOR * robot(name).model.nv * EPS * g0
    np.testing.assert_allclose(resp.elastic_torque[0], resp.rigid_torque[0], rtol=0, atol=tol)
