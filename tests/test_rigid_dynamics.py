"""Rigid inverse dynamics along trajectories (``pkm_pin.kinematics.rigid_dynamics``).

* power balance ``tau_a . v_a = d(T + V)/dt`` on the five-bar and the 3T1R along task-space
  quintics: against the exported ``energy_rate`` and against an independent 4th-order central
  difference of ``T + V`` (pinocchio's kinetic and potential energy of the samples);
* the actuated torques equal an independent virtual-work computation: Newton-Euler wrenches of
  every body from pinocchio inertias and ``forwardKinematics(q, v, a)``, projected on the
  admissible motions of unit actuator rates, these computed here from the loop frames'
  Jacobians (position rows, relative rotation normal to each revolute loop axis) -- not from
  the package's closure rows or ``inverse_dynamics``;
* serial robots: the torque is ``pin.rnea``.

The five-bar lies in the x-y plane, so the default gravity (-z) does no work on it: it is also
run with gravity in its plane. Measured (dt = 1e-3): power vs energy_rate ~2e-15 of the peak
power; vs the finite difference 1.3e-7 (five-bar), 3.6e-8 (five-bar, gravity in the plane),
3.7e-8 (3T1R) -- the difference's dt^4 truncation (2.0e-6, 1.3e-7, 8.5e-9 at dt = 2e-3, 1e-3,
5e-4 on the five-bar); virtual work ~1e-15 of the peak torque.

Tolerances: two evaluations of one dynamics (sums of nv products) agree to ``10 nv eps`` of
their scale; a solve for admissible rates to ``10 eps cond``; the finite difference to three
times its Richardson estimate (:func:`fd4_bound`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, FACTOR

import pkm_pin as pp
from pkm_pin.kinematics.rigid_dynamics import inverse_dynamics
from pkm_pin.kinematics.trajectory import quintic, quintic_task
from pkm_pin.sweep.workspace import home_target

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
DT, T_MOVE = 1e-3, 0.3
#: robot -> task displacement of the move (m, rad)
MOVES = {
    "five_bar": np.array([0.04, -0.03]),
    "schoenflies_3t1r": np.array([0.03, -0.02, 0.04, 0.3]),
}


@functools.cache
def robot(name, gravity=None):
    r = pp.load_robot(name, geometry=False)
    if gravity is None:
        return r
    model = pin.Model(r.model)
    model.gravity = pin.Motion(np.asarray(gravity, float), np.zeros(3))
    return dataclasses.replace(r, model=model)


@functools.cache
def motion(name):
    r = robot(name)
    x0 = home_target(r)
    return quintic_task(r, x0, x0 + MOVES[name], T_MOVE, dt=DT)


CASES = [("five_bar", None), ("five_bar", (0.0, -9.81, 0.0)), ("schoenflies_3t1r", None)]
IDS = ["five_bar", "five_bar-gravity-in-plane", "3t1r"]


@functools.cache
def dynamics(name, gravity=None):
    return inverse_dynamics(robot(name, gravity), motion(name))


def sums_tol(model, scale):
    """Round-off of two evaluations of one rigid-body quantity of magnitude ``scale``: sums of
    nv products, a few eps each."""
    return FACTOR * model.nv * EPS * scale


def weight_scale(model, q):
    """Magnitude of the gravity terms (N m, J): total mass x |g| x the farthest joint origin."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    R = max(float(np.linalg.norm(M.translation)) for M in data.oMi)
    return sum(Y.mass for Y in model.inertias) * float(np.linalg.norm(model.gravity.linear)) * R


def fd4_bound(y, dt):
    """Bound of :func:`fd4`'s error: its truncation ``dt^4 / 30 y^(5)`` estimated by Richardson
    from the same stencil at 2 dt (``|D_2dt - D_dt| / 15``; 0.94 of the error here, the
    dt^6 terms), three times, plus the samples' rounding (``10 eps |y|`` each, over dt)."""
    d1 = fd4(y, dt)
    d2 = (y[:-8] - 8 * y[2:-6] + 8 * y[6:-2] - y[8:]) / (24 * dt)
    est = np.abs(d2 - d1[2:-2]).max() / 15
    return 3 * est + 3 * FACTOR * EPS * np.abs(y).max() / dt


def admissible_rates(r, data, vi):
    """(nv, n_a) joint velocities of unit actuator rates that keep every loop closed, and the
    effective condition number of the system solved (its non-zero singular values)."""
    model = r.model
    rows = []
    for lj in r.loops:
        assert lj.type == "revolute"
        fa, fb = (model.getFrameId(n) for n in lj.frame_names)
        J = pin.getFrameJacobian(model, data, fa, LWA) - pin.getFrameJacobian(model, data, fb, LWA)
        axis = data.oMf[fa].rotation @ np.asarray(lj.axis, float)
        normal = np.linalg.svd(axis[None])[2][1:]  # two unit vectors normal to the axis
        rows += [J[:3], normal @ J[3:]]
    A = np.vstack(rows + [np.eye(model.nv)[vi]])
    rhs = np.vstack([np.zeros((A.shape[0] - vi.size, vi.size)), np.eye(vi.size)])
    N, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    # consistent (the closed mechanism has dof n_a): the residual of a backward-stable least
    # squares, m n eps |A| |N| (10 times)
    tol = FACTOR * A.size * EPS * (np.abs(A) @ np.abs(N)).max()
    assert np.abs(A @ N - rhs).max() <= tol
    s = np.linalg.svd(A, compute_uv=False)
    s = s[s > s[0] * EPS * max(A.shape)]  # lstsq's cut: the redundant loop rows
    return N, float(s[0] / s[-1])


def virtual_work_torques(r, q, v, a):
    """Actuator torques by virtual work of the Newton-Euler body wrenches (see module doc)."""
    model = r.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, a)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    vi = np.array([model.joints[model.getJointId(n)].idx_v for n in r.actuated])
    N, cond = admissible_rates(r, data, vi)
    g = model.gravity.linear
    tau = np.zeros(vi.size)
    for j in range(1, model.njoints):
        Y, vj, aj = model.inertias[j], data.v[j], data.a[j]
        weight = Y * pin.Motion(data.oMi[j].rotation.T @ g, np.zeros(3))  # [m g; c x m g]
        f = Y * aj + vj.cross(Y * vj) - weight  # wrench the joints must apply (local axes)
        tau += (pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL) @ N).T @ f.vector
    return tau, cond


def fd4(y, dt):
    """4th-order central difference of samples y (n,) at the interior samples 2..n-3."""
    return (y[:-4] - 8 * y[1:-3] + 8 * y[3:-1] - y[4:]) / (12 * dt)


# --------------------------------------------------------------------------- PKMs
@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_power_balance(name, gravity):
    tr, rd = motion(name), dynamics(name, gravity)
    scale = np.abs(rd.power).max()
    assert scale > 1e-3
    model = robot(name, gravity).model
    assert np.abs(rd.power - rd.energy_rate).max() <= sums_tol(model, scale)
    # independent energies from pinocchio, then a 4th-order difference along the samples
    data = model.createData()
    T = np.array([pin.computeKineticEnergy(model, data, q, v) for q, v in zip(tr.q, tr.v)])
    V = np.array([pin.computePotentialEnergy(model, data, q) for q in tr.q])
    np.testing.assert_allclose(rd.kinetic, T, rtol=0, atol=sums_tol(model, np.abs(T).max()))
    vtol = sums_tol(model, max(weight_scale(model, q) for q in tr.q[:: tr.t.size // 4]))
    np.testing.assert_allclose(rd.potential, V, rtol=0, atol=vtol)
    inner = slice(2, tr.t.size - 2)
    assert np.abs(fd4(T + V, tr.dt) - rd.power[inner]).max() <= fd4_bound(T + V, tr.dt)


def test_gravity_in_the_plane_changes_the_five_bar_torques():
    """The in-plane case exercises gravity (the default -z does no work on the planar
    five-bar: its torques are those without gravity)."""
    tr = motion("five_bar")
    flat = inverse_dynamics(robot("five_bar"), tr, gravity=False).torque
    # -z gravity: moments about the z axes vanish but for the rounding of the weight terms
    model = robot("five_bar").model
    tol = sums_tol(model, max(weight_scale(model, q) for q in tr.q[:: tr.t.size // 4]))
    np.testing.assert_allclose(dynamics("five_bar").torque, flat, rtol=0, atol=tol)
    assert np.abs(dynamics("five_bar", (0.0, -9.81, 0.0)).torque - flat).max() > 0.1


@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_actuated_torques_equal_virtual_work(name, gravity):
    tr, rd = motion(name), dynamics(name, gravity)
    r = robot(name, gravity)
    assert rd.joints == tuple(r.actuated)
    idx = range(0, tr.t.size, 15)
    out = [virtual_work_torques(r, tr.q[k], tr.v[k], tr.a[k]) for k in idx]
    ref, cond = np.array([o[0] for o in out]), max(o[1] for o in out)
    scale = np.abs(ref).max()
    assert scale > 1e-3
    # both solve for the loops' admissible motions (10 eps cond each; cond 5.4 five-bar, 164
    # 3T1R) and sum the bodies' wrenches
    tol = 2 * FACTOR * EPS * cond * scale + sums_tol(r.model, scale)
    assert np.abs(rd.torque[list(idx)] - ref).max() <= tol


@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_loop_reactions_balance_the_tree(name, gravity):
    """rnea of the tree = S_a^T tau_a + J_c^T lambda at every sample."""
    from pkm_pin.kinematics import closure_jacobian

    tr, rd, r = motion(name), dynamics(name, gravity), robot(name, gravity)
    vi = np.array([r.model.joints[r.model.getJointId(n)].idx_v for n in r.actuated])
    data = r.model.createData()
    for k in range(0, tr.t.size, 30):
        gen = pin.rnea(r.model, data, tr.q[k], tr.v[k], tr.a[k])
        tol = sums_tol(r.model, np.abs(gen).max())
        np.testing.assert_allclose(rd.generalized[k], gen, rtol=0, atol=tol)
        Jc = closure_jacobian(r, tr.q[k])
        S = np.eye(r.model.nv)[vi].T
        bal = S @ rd.torque[k] + Jc.T @ rd.reactions[k]
        # the residual of a backward-stable solve for (tau, lambda): the rounding of the
        # products, n eps of their magnitude (the loop rows are redundant: no cond here)
        mag = np.abs(S) @ np.abs(rd.torque[k]) + np.abs(Jc.T) @ np.abs(rd.reactions[k])
        n = vi.size + Jc.shape[0]
        assert np.abs(bal - gen).max() <= FACTOR * n * EPS * max(mag.max(), np.abs(gen).max())


# --------------------------------------------------------------------------- serial
@pytest.mark.parametrize("gravity", [True, False])
def test_serial_torque_is_rnea(gravity):
    r = pp.load_robot("ur5", geometry=False)
    q0 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    tr = quintic(r, q0, q0 + 0.4, 0.4, dt=DT, settle=0.04)
    rd = inverse_dynamics(r, tr, gravity=gravity)
    model = pin.Model(r.model)
    if not gravity:
        model.gravity = pin.Motion.Zero()
    data = model.createData()
    ref = np.array([pin.rnea(model, data, q, v, a) for q, v, a in zip(tr.q, tr.v, tr.a)])
    np.testing.assert_allclose(rd.torque, ref, rtol=0, atol=sums_tol(model, np.abs(ref).max()))
    assert rd.joints == tuple(r.model.names[1:])
    assert rd.reactions.shape == (tr.t.size, 0)
    # the jerk jumps at the stop: keep the stencils on one side of it
    stop = int(np.flatnonzero(tr.moving)[-1])
    E = (rd.kinetic + rd.potential)[: stop + 1]
    err = fd4(E, tr.dt) - rd.power[2 : stop - 1]
    assert np.abs(err).max() <= fd4_bound(E, tr.dt)
    # at rest after the stop: the torque is the holding torque g(q)
    g = pin.computeGeneralizedGravity(model, data, tr.q[-1])
    gtol = sums_tol(model, weight_scale(r.model, tr.q[-1]))
    np.testing.assert_allclose(rd.torque[-1], g, rtol=0, atol=gtol)


def test_an_unphysical_inertia_is_refused_before_the_torques(tmp_path):
    """A link whose URDF inertia has a negative principal moment gives wrong rigid torques:
    refused, naming the link; one that only breaks the triangle inequality is used, with a
    warning (pr2, anymal_c, allegro hands ship such links)."""
    import warnings

    from pkm_pin.kinematics.rigid_dynamics import inverse_dynamics

    urdf = """<robot name="npd"><link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>"""
    for ixx, outcome in (("-0.5", "refused"), ("0.5", "warned")):
        path = tmp_path / f"r{ixx}.urdf"
        path.write_text(urdf.format(ixx=ixx))
        robot = pp.load_robot(path, geometry=False)
        traj = pp.quintic(robot, [0.0], [0.5], 0.1, dt=0.01)
        if outcome == "refused":
            with pytest.raises(pp.UrdfError, match="link 'l1'.*not positive semi-definite"):
                inverse_dynamics(robot, traj)
        else:
            with warnings.catch_warnings(record=True) as said:
                warnings.simplefilter("always")
                inverse_dynamics(robot, traj)
            assert any("triangle" in str(w.message) for w in said)
