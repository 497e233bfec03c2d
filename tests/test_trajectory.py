"""Trajectories (``pkm_pin.kinematics.trajectory``) and the input errors of a response.

* ``quintic`` (UR5) and ``quintic_task`` (five-bar, 3T1R): v and a against central differences
  of the sampled q (``pin.difference``) and v, the error falling as dt^2 (measured ratios
  3.92-3.97 from dt = 2e-3 to 1e-3, errors 6e-5 (v) and 1.2e-4 (a) of the peak at 1e-3),
  within Taylor's remainder ``dt^2 / 6 max |q'''|`` (``q''''`` for a), which is sharp here
  (the errors are 0.96-0.99 of it: the largest derivative sits at the ends);
  loops closed along the path, the task on the quintic, rest at both ends;
* bad input: trajectory CSV with the wrong column count, non-monotone times, a move the IKP
  cannot follow (the error names the first sample out of reach), unknown frame, a trajectory of
  another robot, a zero time step -> ``pkm_pin.errors`` types with clear messages;
* a dt that does not resolve the first modes warns, naming how many it resolves.
"""

from __future__ import annotations

import functools
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest
from tolerances import EPS, FACTOR, ik_floor

import pkm_pin as pp
from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.analysis.linearity import SmallDisplacementWarning
from pkm_pin.errors import KinematicsError, OptionError, PkmPinError, UnknownNameError
from pkm_pin.kinematics import (
    closure_jacobian,
    closure_residual,
    task_jacobian,
    task_of,
    task_values,
)
from pkm_pin.kinematics.trajectory import from_samples, load_csv, quintic, quintic_task
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec
from pkm_pin.sweep.workspace import home_target

T_MOVE = 0.3
MOVES = {
    "five_bar": np.array([0.04, -0.03]),
    "schoenflies_3t1r": np.array([0.03, -0.02, 0.04, 0.3]),
}
UR5_Q0 = np.array([0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
UR5_MOVE = np.array([0.4, -0.3, 0.5, 0.2, -0.6, 0.3])


@functools.cache
def robot(name):
    return pp.load_robot(name, geometry=False)


@functools.cache
def task_motion(name, dt):
    r = robot(name)
    x0 = home_target(r)
    return quintic_task(r, x0, x0 + MOVES[name], T_MOVE, dt=dt)


def s_of(t, T):
    tau = np.clip(t / T, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def difference_bounds(tr, q3, q4):
    """Bounds of :func:`difference_errors` from max |q'''| (q3) and max |q''''| (q4): Taylor's
    remainder ``dt^2 / 6 max |f'''|`` of a central difference of f, plus the rounding of the
    samples (``2 eps |f| / (2 dt)``), relative to the peaks of v and a."""
    q, v, a, dt = tr.q, tr.v, tr.a, tr.dt
    vmax, amax = np.abs(v).max(), np.abs(a).max()
    ev = (dt**2 / 6 * q3 + 2 * EPS * np.abs(q).max() / dt) / vmax
    ea = (dt**2 / 6 * q4 + 2 * EPS * vmax / dt) / amax
    return ev, ea


def difference_errors(model, tr):
    """Max errors of v vs the central difference of q and of a vs that of v, relative to the
    peaks of v and a, over the stencils that stay on one side of the stop."""
    q, v, a, dt = tr.q, tr.v, tr.a, tr.dt
    stop = int(np.flatnonzero(tr.moving)[-1])
    i = np.array([k for k in range(1, q.shape[0] - 1) if not (k - 1 < stop < k + 1)])
    vfd = np.array([pin.difference(model, q[k - 1], q[k + 1]) for k in i]) / (2 * dt)
    afd = (v[i + 1] - v[i - 1]) / (2 * dt)
    return (np.abs(vfd - v[i]).max() / np.abs(v).max(), np.abs(afd - a[i]).max() / np.abs(a).max())


# --------------------------------------------------------------------------- rates
def test_joint_quintic_rates_converge_as_dt_squared():
    r = robot("ur5")
    errs = []
    # q = q0 + s(t) dq: max |s'''| = 60 / T^3, max |s''''| = 360 / T^4 (at the ends)
    dq = np.abs(UR5_MOVE).max()
    for dt in (2e-3, 1e-3):
        tr = quintic(r, UR5_Q0, UR5_Q0 + UR5_MOVE, T_MOVE, dt=dt, settle=0.05)
        errs.append(difference_errors(r.model, tr))
        bound = difference_bounds(tr, 60 / T_MOVE**3 * dq, 360 / T_MOVE**4 * dq)
        assert np.all(np.array(errs[-1]) <= bound), (errs[-1], bound)
    ev, ea = np.array(errs).T
    # dt^2 (the next order, dt / T, moves the ratio by a few per cent)
    assert 3.5 <= ev[0] / ev[1] <= 4.5 and 3.5 <= ea[0] / ea[1] <= 4.5, errs
    # rest to rest, on the quintic in between
    stop = int(np.flatnonzero(tr.moving)[-1])
    assert tr.t_stop == T_MOVE and abs(tr.t[stop] - T_MOVE) <= 2 * EPS * T_MOVE  # k dt
    # q0 + s dq against its own sum: the quintic's two forms (31 eps |dq|) and the additions
    qtol = dict(rtol=0, atol=EPS * (4 * np.abs(tr.q).max() + 31 * dq))
    q_end = np.tile(UR5_Q0 + UR5_MOVE, (tr.t.size - stop, 1))
    np.testing.assert_allclose(tr.q[stop:], q_end, **qtol)
    # s' and s'' vanish at tau = 0, 1 (tau clipped there; a rounding of tau at the stop
    # leaves eps^2 in s', 60 eps / T^2 in s'' = 10.4 eps of its peak)
    vtol, atol = EPS * np.abs(tr.v).max(), 11 * EPS * np.abs(tr.a).max()
    np.testing.assert_allclose(tr.v[[0, stop, -1]], 0.0, rtol=0, atol=vtol)
    np.testing.assert_allclose(tr.a[[0, stop, -1]], 0.0, rtol=0, atol=atol)
    np.testing.assert_allclose(tr.q, UR5_Q0 + s_of(tr.t, T_MOVE)[:, None] * UR5_MOVE, **qtol)


@pytest.mark.parametrize("name", sorted(MOVES))
def test_task_quintic_rates_converge_as_dt_squared(name):
    model = robot(name).model
    errs = []
    for dt in (2e-3, 1e-3):
        tr = task_motion(name, dt)
        errs.append(difference_errors(model, tr))
        # q''' and q'''' from differences of the (exact) accelerations before the stop: their
        # sampling misses the largest by O(dt / T) (< 2 %): 10 % more
        a = tr.a[: int(np.flatnonzero(tr.moving)[-1]) + 1]
        q3 = 1.1 * np.abs(np.diff(a, axis=0)).max() / dt
        q4 = 1.1 * np.abs(np.diff(a, 2, axis=0)).max() / dt**2
        bound = difference_bounds(tr, q3, q4)
        assert np.all(np.array(errs[-1]) <= bound), (errs[-1], bound)
    ev, ea = np.array(errs).T
    assert 3.5 <= ev[0] / ev[1] <= 4.5 and 3.5 <= ea[0] / ea[1] <= 4.5, errs


@pytest.mark.parametrize("name", sorted(MOVES))
def test_task_quintic_closes_the_loops_and_follows_the_task(name):
    """Loops closed and the task on the quintic x0 + s(t) dx at every sample, to the IKP's
    round-off floor (tests/tolerances.ik_floor); the rates are exact: J_c v = 0 and
    J_t v = s'(t) dx, to a backward-stable solve's residual; rest at both ends."""
    r, tr = robot(name), task_motion(name, 1e-3)
    x0, dx = home_target(r), MOVES[name]
    tau = tr.t / T_MOVE
    x = x0 + s_of(tr.t, T_MOVE)[:, None] * dx
    xd = (30 * tau**2 * (1 - tau) ** 2 / T_MOVE)[:, None] * dx
    assert tr.dofs == tuple(task_of(r).dofs)
    # x0 + s dx two ways: the quintic's two forms (31 eps |dx|) and the sums
    xtol = EPS * (4 * np.abs(x).max() + 31 * np.abs(dx).max())
    np.testing.assert_allclose(tr.task, x, rtol=0, atol=xtol)
    for k in range(0, tr.t.size, 10):
        q, v = tr.q[k], tr.v[k]
        floor = ik_floor(r, q)
        assert np.abs(closure_residual(r, q)).max() <= floor
        np.testing.assert_allclose(task_values(r, q), x[k], rtol=0, atol=floor + xtol)
        # (J_c; J_t) v = (0; x'): the residual of a backward-stable solve, 10 n eps |J| |v|
        Jc, Jt = closure_jacobian(r, q), task_jacobian(r, q)
        n = Jc.shape[0] + Jt.shape[0]
        scale = max((np.abs(Jc) @ np.abs(v)).max(), (np.abs(Jt) @ np.abs(v)).max())
        tol = FACTOR * n * EPS * max(scale, np.abs(xd[k]).max())
        assert np.abs(Jc @ v).max() <= tol
        np.testing.assert_allclose(Jt @ v, xd[k], rtol=0, atol=tol)
    # at rest the rates solve for x' = x'' = 0 (tau = 0, 1 exactly): exactly zero
    np.testing.assert_array_equal(tr.v[[0, -1]], 0.0)
    np.testing.assert_array_equal(tr.a[[0, -1]], 0.0)


# --------------------------------------------------------------------------- bad input
def write(tmp_path, text, name="traj.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_with_the_wrong_column_count(tmp_path):
    fb = robot("five_bar")
    p = write(tmp_path, "t,x,y\n0,0,0.3\n0.5,0.01\n1,0.02,0.31\n")
    with pytest.raises(OptionError, match=r"row 2 has 2 columns, expected 3 \(t \+ x y\)"):
        load_csv(fb, p, dt=0.01)
    p = write(
        tmp_path, "# a comment\nt,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n1,0,0,0,0,0\n", "serial.csv"
    )
    with pytest.raises(OptionError, match=r"row 2 has 6 columns, expected 7 \(t \+ 6 q\)"):
        load_csv(robot("ur5"), p, dt=0.01)


def test_csv_with_non_monotone_times(tmp_path):
    p = write(tmp_path, "t,x,y\n0,0,0.3\n0.5,0,0.31\n0.4,0,0.32\n1,0,0.3\n")
    with pytest.raises(OptionError, match="strictly increasing.*sample 2"):
        load_csv(robot("five_bar"), p, dt=0.01)


def _reach_violation(r, x):
    """First index at which a task point (x, y) of the five-bar is out of reach of a leg."""
    model, data = r.model, r.model.createData()
    pin.framesForwardKinematics(model, data, r.q0)
    o = {
        n: data.oMf[model.getFrameId(n)].translation[:2]
        for n in ("left_base", "left_elbow", "tcp", "right_base", "right_elbow")
    }
    reach = np.linalg.norm(o["left_elbow"] - o["left_base"]) + np.linalg.norm(
        o["tcp"] - o["left_elbow"]
    )
    out = (
        np.maximum(
            np.linalg.norm(x - o["left_base"], axis=1), np.linalg.norm(x - o["right_base"], axis=1)
        )
        > reach
    )
    return int(np.argmax(out)) if out.any() else None


def _reported_time(exc):
    m = re.search(r"at t = ([0-9.eE+-]+) s", str(exc))
    assert m, str(exc)
    return float(m.group(1))


def test_a_move_the_ikp_cannot_follow_names_the_time():
    r = robot("five_bar")
    x0, dt = home_target(r), 1e-2
    x1 = x0 + np.array([0.0, 0.6])  # 0.3 -> 0.9 m: out of the 0.5 m reach of both legs
    with pytest.raises(KinematicsError) as info:
        quintic_task(r, x0, x1, T_MOVE, dt=dt)
    t = np.arange(int(round(T_MOVE / dt)) + 1) * dt
    first = _reach_violation(r, x0 + s_of(t, T_MOVE)[:, None] * (x1 - x0))
    assert first is not None
    # the IKP fails at the first sample out of reach (or just before it, at the singularity);
    # the time is k dt printed with 6 digits: exact for these multiples of dt, to an ulp
    slack = 4 * EPS * t[-1]
    assert t[first] - dt - slack <= _reported_time(info.value) <= t[first] + slack
    assert f"sample {int(round(_reported_time(info.value) / dt))}" in str(info.value)


def test_a_jump_in_csv_samples_the_ikp_cannot_follow(tmp_path):
    from scipy.interpolate import CubicSpline

    r = robot("five_bar")
    rows = [(0.0, 0.0, 0.3), (0.2, 0.0, 0.3), (0.21, 0.0, 0.9), (0.4, 0.0, 0.9)]
    p = write(tmp_path, "t,x,y\n" + "".join(f"{a},{b},{c}\n" for a, b, c in rows))
    dt = 1e-3
    with pytest.raises(KinematicsError) as info:
        load_csv(r, p, dt=dt)
    data = np.array(rows)
    ts = np.arange(int(round(data[-1, 0] / dt)) + 1) * dt
    x = CubicSpline(data[:, 0], data[:, 1:], bc_type="natural")(ts)
    first = _reach_violation(r, x)
    slack = 4 * EPS * ts[-1]  # k dt printed with 6 digits (as above)
    assert ts[first] - dt - slack <= _reported_time(info.value) <= ts[first] + slack


@functools.cache
def ur5_layout():
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joint_default=JointSpec("elastic", stiffness=1e4)
    )
    return pp.build_layout(robot("ur5"), spec)


def short_move(dt):
    return quintic(robot("ur5"), UR5_Q0, UR5_Q0 + 0.1 * UR5_MOVE, 0.05, dt=dt)


def test_unknown_frame():
    with pytest.raises(UnknownNameError, match="unknown frame 'tool9'.*tool0"):
        elastic_response(ur5_layout(), short_move(1e-2), frame="tool9")


def test_trajectory_of_another_robot():
    panda = robot("panda")
    tr = quintic(panda, panda.q0, panda.q0, 0.05, dt=1e-2)
    with pytest.raises(PkmPinError, match="9"):
        elastic_response(ur5_layout(), tr, frame="tool0")


@pytest.mark.parametrize("dt", [0.0, float("nan")])
def test_zero_or_nan_resampling_step(tmp_path, dt):
    p = write(tmp_path, "t,x,y\n0,0,0.3\n1,0.01,0.3\n")
    with pytest.raises(OptionError, match="dt"):
        load_csv(robot("five_bar"), p, dt=dt)
    with pytest.raises(OptionError, match="dt"):
        from_samples(robot("ur5"), [0.0, 1.0], np.zeros((2, 6)), dt=dt)


def test_zero_step_of_a_quintic():
    with pytest.raises(OptionError, match="dt must be a finite number > 0"):
        quintic(robot("ur5"), UR5_Q0, UR5_Q0, 0.1, dt=0.0)
    with pytest.raises(OptionError, match="closed loops"):
        quintic(robot("five_bar"), robot("five_bar").q0, robot("five_bar").q0, 0.1, dt=1e-2)


# --------------------------------------------------------------------------- dt vs modes
def first_frequencies():
    return pp.compute_modes(pp.build_model(ur5_layout(), UR5_Q0), 6).frequencies_hz


@pytest.mark.parametrize("dt", [2e-3, 2e-2])
def test_a_coarse_dt_warns_naming_the_modes_it_resolves(dt):
    f = first_frequencies()  # 8.9, 11.6, 21.9, 34.5, 40.9, 124.4 Hz
    resolved = int(np.sum(f <= 1.0 / (10 * dt)))  # 50 Hz, 5 Hz: far from every f
    assert resolved < f.size
    with pytest.warns(UserWarning) as rec:
        elastic_response(ur5_layout(), short_move(dt), frame="tool0")
    msg = "\n".join(str(w.message) for w in rec if "resolves" in str(w.message))
    if resolved:
        assert f"resolves the first {resolved} mode(s) only" in msg
    else:
        assert "resolves none of the modes" in msg
    # the frequency named is the highest that mode reaches along the motion (>= at the start)
    m = re.search(rf"mode {resolved + 1} is at ([0-9.]+) Hz: use dt <= ([0-9.e-]+) s", msg)
    assert m, msg
    f_named = float(m.group(1))
    # printed with 4 digits (off by 5e-4 at most), at least the start's (the small move
    # raises it by less than 5 %)
    assert f[resolved] * (1 - 5e-4) <= f_named <= 1.05 * f[resolved]
    # dt printed with 3 digits (5e-3) from the unrounded f (5e-4 from f_named)
    assert float(m.group(2)) == pytest.approx(1.0 / (10 * f_named), rel=5.5e-3, abs=0)
    # the warning points at the caller, not into the package
    assert any(w.filename == __file__ for w in rec if "resolves" in str(w.message))


def test_a_fine_dt_does_not_warn():
    f = first_frequencies()
    dt = 0.9 / (10 * f[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the time-step warning (the motion's size may warn)
        warnings.simplefilter("ignore", SmallDisplacementWarning)
        elastic_response(
            ur5_layout(), short_move(dt), frame="tool0", options=DynamicsOptions(damping_modes=6)
        )
