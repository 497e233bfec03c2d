"""Rigid motions of a robot sampled in time: q(t), v(t), a(t) with exact derivatives.

* :func:`quintic` -- rest-to-rest in joint space between two configurations (serial arms):
  ``q(t) = q0 (+) s(t) (q1 (-) q0)`` with the quintic ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``,
  ``tau = t / T`` (zero velocity and acceleration at both ends), so ``v = s' Delta`` and
  ``a = s'' Delta`` exactly (``(+)``, ``(-)``: ``pin.integrate`` / ``pin.difference``);
* :func:`quintic_task` -- rest-to-rest of the task coordinates (PKMs): ``x(t)`` quintic, ``q(t)``
  from the closed-loop IKP by continuation, and ``v``, ``a`` from the loop and task Jacobians,
  ``[J_c; J_t] v = [0; x']``, ``[J_c; J_t] a = [-Jdot_c v; x'' - Jdot_t v]`` (never finite
  differences of IK solutions; the drifts ``Jdot v`` are central differences of the analytic
  Jacobians along ``v``, second-order accurate, ~1e-10 relative);
* :func:`from_samples` / :func:`load_csv` -- a C2 cubic spline through given samples (joint
  values, or task values for a PKM), derivatives from the spline.

Times in s, joint values in rad or m, task values in m and rad.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError, OptionError
from pkm_pin.files import read_input
from pkm_pin.kinematics.residuals import closure_rows, evaluate, frame_id, task_rows
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.kinematics.task import Task, task_of, to_task_orientation
from pkm_pin.options import check_configuration, check_positive
from pkm_pin.resources import check_memory

__all__ = ["Trajectory", "from_samples", "load_csv", "quintic", "quintic_profile", "quintic_task"]

#: relative step of the central differences of the Jacobians along v (drift terms Jdot v)
DRIFT_STEP = 1e-5


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A rigid motion sampled at times ``t``.

    Attributes:
        t: (n,) sample times (s), increasing, ``t[0] = 0``.
        q: (n, nq) configurations.
        v: (n, nv) joint velocities (pinocchio tangent space: rad/s, m/s).
        a: (n, nv) joint accelerations.
        t_stop: end of the motion (s); after it the robot rests (the settling phase).
        task: (n, len(dofs)) task values of a task-space motion, else None.
        dofs: task coordinate names of ``task`` (empty for a joint-space motion).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    t_stop: float
    task: np.ndarray | None = None
    dofs: tuple = ()

    def __post_init__(self):
        for name in ("t", "q", "v", "a") + (("task",) if self.task is not None else ()):
            arr = np.array(getattr(self, name), float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def dt(self) -> float:
        """Sample step (s)."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0

    @property
    def moving(self) -> np.ndarray:
        """(n,) True for the samples of the motion phase (``t <= t_stop``)."""
        return self.t <= self.t_stop + 1e-12


def quintic_profile(t, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest quintic ``s(t)`` from 0 to 1 over ``duration`` (s), and ``s'``, ``s''``.

    ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau = clip(t / T, 0, 1)``; constant after T.
    """
    T = float(duration)
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / T
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / T**2
    return s, ds, dds


def _times(duration: float, settle: float, dt: float) -> np.ndarray:
    check_positive("duration", duration, "s")
    check_positive("dt", dt, "s")
    if not (np.isfinite(settle) and settle >= 0):
        raise OptionError(f"settle must be a finite duration >= 0 s, got {settle!r}")
    n = int(round((duration + settle) / dt))
    if n < 2:
        raise OptionError(f"dt = {dt} s leaves fewer than 2 steps in {duration + settle} s")
    return sample_times(n, dt)


def sample_times(n: int, dt: float) -> np.ndarray:
    """``n + 1`` times ``0, dt, ..., n dt`` (s), refused before the allocation when a motion of
    that many samples (its q, v, a and task values, ~32 numbers a sample) would not fit."""
    check_memory(
        f"a motion of {n + 1} samples ({(n + 1) * dt:g} s at dt = {dt:g} s)",
        8.0 * 32 * (n + 1),
        "a larger dt or a shorter motion",
    )
    return np.arange(n + 1) * dt


def _configuration(robot, q, what: str) -> np.ndarray:
    return pin.normalize(robot.model, check_configuration(what, q, robot.model, robot.name))


def quintic(robot, q_from, q_to, duration: float, *, dt: float, settle: float = 0.0) -> Trajectory:
    """Rest-to-rest joint-space quintic from ``q_from`` to ``q_to`` (serial robots).

    Args:
        robot: A robot (its pinocchio ``model``); loops, if any, are not closed here: use
            :func:`quintic_task` for a PKM.
        q_from, q_to: Configurations (nq,) (rad, m).
        duration: Motion time T (s), > 0.
        dt: Sample step (s), > 0.
        settle: Rest time after the motion (s), >= 0.

    Returns:
        The :class:`Trajectory`.
    """
    model = robot.model
    if getattr(robot, "loops", ()):
        raise OptionError(
            f"robot {robot.name!r} has closed loops: a joint-space quintic would "
            "open them; give task poses (quintic_task, --from-pose/--to-pose)"
        )
    q0 = _configuration(robot, q_from, "q_from")
    q1 = _configuration(robot, q_to, "q_to")
    t = _times(duration, settle, dt)
    s, ds, dds = quintic_profile(t, duration)
    delta = pin.difference(model, q0, q1)
    q = np.array([pin.integrate(model, q0, si * delta) for si in s])
    return Trajectory(t, q, ds[:, None] * delta, dds[:, None] * delta, float(duration))


def _drift(fun, robot, q, v) -> np.ndarray:
    """``Jdot v`` of ``fun(q) -> J`` by a central difference along ``v`` (zero if v = 0)."""
    nv = float(np.linalg.norm(v))
    if nv == 0.0:
        return np.zeros(fun(q).shape[0])
    h = DRIFT_STEP / nv
    Jp = fun(pin.integrate(robot.model, q, h * v))
    Jm = fun(pin.integrate(robot.model, q, -h * v))
    return (Jp - Jm) @ v / (2.0 * h)


def _rates(robot, task: Task, q, xd, xdd) -> tuple[np.ndarray, np.ndarray]:
    """Joint velocity and acceleration of a closed mechanism whose task moves at (x', x'')."""
    fid = frame_id(robot, task.frame)
    zero = np.zeros(len(task.dofs))

    def jac(qq):
        data = evaluate(robot, qq)
        return np.vstack([closure_rows(robot, data)[1], task_rows(robot, data, fid, task, zero)[1]])

    J = jac(q)
    nc = J.shape[0] - len(task.dofs)
    v = np.linalg.lstsq(J, np.concatenate([np.zeros(nc), xd]), rcond=None)[0]
    rhs = np.concatenate([np.zeros(nc), xdd]) - _drift(jac, robot, q, v)
    return v, np.linalg.lstsq(J, rhs, rcond=None)[0]


def _task_motion(robot, task: Task, t, x, xd, xdd, t_stop, q0) -> Trajectory:
    """IKP by continuation at every sample, then the exact rates."""
    q_prev = robot.q0 if q0 is None else q0
    qs, vs, as_ = [], [], []
    for i, ti in enumerate(t):
        try:
            q = solve_ik(robot, x[i], q0=q_prev, task=task).q
        except KinematicsError as exc:
            raise KinematicsError(
                f"the IKP cannot follow the motion at t = {ti:.6g} s (sample {i}, task "
                f"{dict(zip(task.dofs, np.round(x[i], 9).tolist()))}): {exc}"
            ) from None
        v, a = _rates(robot, task, q, xd[i], xdd[i])
        qs.append(q), vs.append(v), as_.append(a)
        q_prev = q
    return Trajectory(
        t, np.array(qs), np.array(vs), np.array(as_), float(t_stop), x, tuple(task.dofs)
    )


def quintic_task(
    robot,
    x_from,
    x_to,
    duration: float,
    *,
    dt: float,
    settle: float = 0.0,
    task: Task | None = None,
    q0=None,
    orientation: str = "rpy",
) -> Trajectory:
    """Rest-to-rest quintic of the task coordinates (PKMs), joints from the closed-loop IKP.

    Args:
        robot: A robot with a task (a PKM), or any robot with ``task=``.
        x_from, x_to: Task values (m, rad) in the order of the task dofs.
        duration, dt, settle: As in :func:`quintic` (s).
        task: Overrides the robot's task.
        q0: Initial guess of the first IKP (default the home pose); it selects the working mode.
        orientation: The convention of the rotation values of ``x_from``, ``x_to`` (``"rpy"``,
            the task's own, or ``"rotvec"``); the motion is a quintic of roll, pitch, yaw.

    Returns:
        The :class:`Trajectory` (``task`` holds x(t)).

    Raises:
        KinematicsError: The IKP cannot follow the motion (the message says at which time).
    """
    task = task_of(robot, task)
    x0, x1 = (np.asarray(task.values(x), float) for x in (x_from, x_to))
    x0, x1 = (to_task_orientation(task, x, orientation) for x in (x0, x1))
    t = _times(duration, settle, dt)
    s, ds, dds = quintic_profile(t, duration)
    dx = x1 - x0
    x = x0 + s[:, None] * dx
    return _task_motion(robot, task, t, x, ds[:, None] * dx, dds[:, None] * dx, duration, q0)


def from_samples(
    robot,
    t,
    values,
    *,
    dt: float,
    settle: float = 0.0,
    space: str = "joints",
    task: Task | None = None,
    q0=None,
    orientation: str = "rpy",
) -> Trajectory:
    """A C2 cubic spline through samples, resampled every ``dt`` (velocities, accelerations
    from the spline; zero end velocities are not imposed: give repeated samples to rest),
    then ``settle`` seconds at rest at the last sample (velocity and acceleration 0: a jump if
    the samples do not end at rest).

    Args:
        robot: The robot.
        t: (m,) sample times (s), strictly increasing, m >= 2.
        values: (m, nq) joint values (``space="joints"``, robots whose nq == nv), or
            (m, len(dofs)) task values (``space="task"``, PKMs through the IKP).
        dt: Resampling step (s).
        settle: Rest time after the last sample (s), >= 0.
        space: ``"joints"`` or ``"task"``.
        task, q0, orientation: As in :func:`quintic_task` (task space only; the spline runs
            through roll, pitch, yaw).

    Raises:
        OptionError: Non-monotone times, wrong column count, non-finite values.
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, float).ravel()
    values = np.atleast_2d(np.asarray(values, float))
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        bad = int(np.argmax(np.diff(t) <= 0)) + 1 if t.size >= 2 else 0
        raise OptionError(
            f"sample times must be finite and strictly increasing (>= 2 samples); "
            f"sample {bad} breaks it"
        )
    width = robot.model.nq if space == "joints" else len(task_of(robot, task).dofs)
    if values.shape != (t.size, width) or not np.all(np.isfinite(values)):
        raise OptionError(
            f"samples must be {t.size} rows of {width} finite "
            f"{'joint' if space == 'joints' else 'task'} values, got shape "
            f"{values.shape}"
        )
    dt = check_positive("dt", dt, "s")
    if space == "task":
        values = to_task_orientation(task_of(robot, task), values, orientation)
    spline = CubicSpline(t - t[0], values, bc_type="natural")
    moving = int(round((t[-1] - t[0]) / dt))
    ts = _times(moving * dt, settle, dt) if settle else sample_times(moving, dt)
    x, xd, xdd = spline(ts[: moving + 1]), spline(ts[: moving + 1], 1), spline(ts[: moving + 1], 2)
    rest = ts.size - moving - 1  # samples held at the last one
    x = np.vstack([x, np.repeat(x[-1:], rest, axis=0)])
    xd, xdd = (np.vstack([a, np.zeros((rest, a.shape[1]))]) for a in (xd, xdd))
    t_stop = float(ts[moving])
    if space == "task":
        return _task_motion(robot, task_of(robot, task), ts, x, xd, xdd, t_stop, q0)
    if space != "joints":
        raise OptionError(f"space must be 'joints' or 'task', got {space!r}")
    if robot.model.nq != robot.model.nv or getattr(robot, "loops", ()):
        raise OptionError(
            f"robot {robot.name!r}: joint samples need nq == nv and no loops "
            "(a spline of quaternion or (cos, sin) entries, or of a closed "
            "mechanism, is not a motion); give task samples"
        )
    return Trajectory(ts, x, xd, xdd, t_stop)


def load_csv(
    robot,
    path,
    *,
    dt: float,
    settle: float = 0.0,
    task: bool | None = None,
    q0=None,
    orientation: str = "rpy",
) -> Trajectory:
    """A trajectory from a CSV file: a header line, then columns ``t`` and the nq joint values
    (serial robots) or ``t`` and the task values (robots with a task, i.e. PKMs).

    Args:
        robot: The robot.
        path: CSV file (comma separated; lines starting with ``#`` are comments).
        dt: Resampling step (s).
        settle: Rest time after the last sample (s), >= 0 (:func:`from_samples`).
        orientation: The convention of task samples' rotation values (``"rpy"``, ``"rotvec"``).
        task: Task-space samples; default: when the robot declares a task.
        q0: Initial IKP guess (task space).

    Raises:
        OptionError: Unreadable file, wrong column count (named), non-numbers, bad times.
    """
    path = Path(path)
    task_space = getattr(robot, "task", None) is not None if task is None else bool(task)
    try:
        rows = [
            r
            for r in csv.reader(read_input(path, OptionError, "trajectory file").splitlines())
            if r and not r[0].lstrip().startswith("#")
        ]
    except OSError as exc:
        raise OptionError(f"cannot read trajectory file {path}: {exc}") from None
    want = 1 + (len(task_of(robot).dofs) if task_space else robot.model.nq)
    body = rows[1:] if rows and not _numeric(rows[0]) else rows
    for k, r in enumerate(body):
        if len(r) != want:
            what = f"t + {' '.join(task_of(robot).dofs)}" if task_space else f"t + {want - 1} q"
            raise OptionError(f"{path}: row {k + 1} has {len(r)} columns, expected {want} ({what})")
        if not _numeric(r):
            raise OptionError(f"{path}: row {k + 1} holds a non-number: {r}")
    data = np.array([[float(v) for v in r] for r in body]).reshape(-1, want)
    space = "task" if task_space else "joints"
    return from_samples(
        robot,
        data[:, 0],
        data[:, 1:],
        dt=dt,
        settle=settle,
        space=space,
        q0=q0,
        orientation=orientation,
    )


def _numeric(row) -> bool:
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True
