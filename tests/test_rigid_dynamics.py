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
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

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


def admissible_rates(r, data, vi):
    """(nv, n_a) joint velocities of unit actuator rates that keep every loop closed."""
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
    assert np.abs(A @ N - rhs).max() < 1e-9  # consistent: the closed mechanism has dof n_a
    return N


def virtual_work_torques(r, q, v, a):
    """Actuator torques by virtual work of the Newton-Euler body wrenches (see module doc)."""
    model = r.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, a)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    vi = np.array([model.joints[model.getJointId(n)].idx_v for n in r.actuated])
    N = admissible_rates(r, data, vi)
    g = model.gravity.linear
    tau = np.zeros(vi.size)
    for j in range(1, model.njoints):
        Y, vj, aj = model.inertias[j], data.v[j], data.a[j]
        weight = Y * pin.Motion(data.oMi[j].rotation.T @ g, np.zeros(3))  # [m g; c x m g]
        f = Y * aj + vj.cross(Y * vj) - weight  # wrench the joints must apply (local axes)
        tau += (pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL) @ N).T @ f.vector
    return tau


def fd4(y, dt):
    """4th-order central difference of samples y (n,) at the interior samples 2..n-3."""
    return (y[:-4] - 8 * y[1:-3] + 8 * y[3:-1] - y[4:]) / (12 * dt)


# --------------------------------------------------------------------------- PKMs
@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_power_balance(name, gravity):
    tr, rd = motion(name), dynamics(name, gravity)
    scale = np.abs(rd.power).max()
    assert scale > 1e-3
    assert np.abs(rd.power - rd.energy_rate).max() <= 1e-6 * scale
    # independent energies from pinocchio, then a 4th-order difference along the samples
    model = robot(name, gravity).model
    data = model.createData()
    T = np.array([pin.computeKineticEnergy(model, data, q, v) for q, v in zip(tr.q, tr.v)])
    V = np.array([pin.computePotentialEnergy(model, data, q) for q in tr.q])
    np.testing.assert_allclose(rd.kinetic, T, rtol=0, atol=1e-12 * np.abs(T).max())
    np.testing.assert_allclose(rd.potential, V, rtol=0, atol=1e-12 * max(np.abs(V).max(), 1))
    inner = slice(2, tr.t.size - 2)
    assert np.abs(fd4(T + V, tr.dt) - rd.power[inner]).max() <= 1e-6 * scale


def test_gravity_in_the_plane_changes_the_five_bar_torques():
    """The in-plane case exercises gravity (the default -z does no work on the planar
    five-bar: its torques are those without gravity)."""
    tr = motion("five_bar")
    flat = inverse_dynamics(robot("five_bar"), tr, gravity=False).torque
    np.testing.assert_allclose(dynamics("five_bar").torque, flat, atol=1e-12)
    assert np.abs(dynamics("five_bar", (0.0, -9.81, 0.0)).torque - flat).max() > 0.1


@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_actuated_torques_equal_virtual_work(name, gravity):
    tr, rd = motion(name), dynamics(name, gravity)
    r = robot(name, gravity)
    assert rd.joints == tuple(r.actuated)
    idx = range(0, tr.t.size, 15)
    ref = np.array([virtual_work_torques(r, tr.q[k], tr.v[k], tr.a[k]) for k in idx])
    scale = np.abs(ref).max()
    assert scale > 1e-3
    assert np.abs(rd.torque[list(idx)] - ref).max() <= 1e-9 * scale


@pytest.mark.parametrize(("name", "gravity"), CASES, ids=IDS)
def test_loop_reactions_balance_the_tree(name, gravity):
    """rnea of the tree = S_a^T tau_a + J_c^T lambda at every sample."""
    from pkm_pin.kinematics import closure_jacobian

    tr, rd, r = motion(name), dynamics(name, gravity), robot(name, gravity)
    vi = np.array([r.model.joints[r.model.getJointId(n)].idx_v for n in r.actuated])
    data = r.model.createData()
    for k in range(0, tr.t.size, 30):
        gen = pin.rnea(r.model, data, tr.q[k], tr.v[k], tr.a[k])
        np.testing.assert_allclose(rd.generalized[k], gen, atol=1e-12 * np.abs(gen).max())
        bal = (
            np.eye(r.model.nv)[vi].T @ rd.torque[k]
            + closure_jacobian(r, tr.q[k]).T @ rd.reactions[k]
        )
        assert np.abs(bal - gen).max() <= 1e-9 * np.abs(gen).max()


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
    np.testing.assert_allclose(rd.torque, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert rd.joints == tuple(r.model.names[1:])
    assert rd.reactions.shape == (tr.t.size, 0)
    # the jerk jumps at the stop: keep the stencils on one side of it
    stop = int(np.flatnonzero(tr.moving)[-1])
    E = (rd.kinetic + rd.potential)[: stop + 1]
    err = fd4(E, tr.dt) - rd.power[2 : stop - 1]
    assert np.abs(err).max() <= 1e-6 * np.abs(rd.power).max()
    # at rest after the stop: the torque is the holding torque g(q)
    g = pin.computeGeneralizedGravity(model, data, tr.q[-1])
    np.testing.assert_allclose(rd.torque[-1], g, atol=1e-12 * max(np.abs(g).max(), 1.0))
