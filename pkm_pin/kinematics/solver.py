"""Inverse and direct kinematics of closed-loop (and serial) robots: a damped Gauss-Newton
(Levenberg-Marquardt) on the residuals of :mod:`pkm_pin.kinematics.residuals`, stepping on
the configuration manifold with ``pin.integrate``. Lengths in m, angles in rad.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError, OptionError, UnknownNameError
from pkm_pin.kinematics.damped_step import DampedStep
from pkm_pin.kinematics.residuals import (
    closure_size,
    closure_state,
    closure_state_jacobian,
    frame_id,
    frame_jacobian,
    scratch_data,
)
from pkm_pin.kinematics.task import Task, task_of
from pkm_pin.options import check_configuration, check_positive

__all__ = [
    "MU_NEIGHBOUR",
    "MU_START",
    "IKResult",
    "actuated_indices",
    "actuated_values",
    "continuation",
    "solve_dk",
    "solve_ik",
]


@dataclass(frozen=True, eq=False)
class IKResult:
    """A converged kinematic solution.

    Attributes:
        q: Configuration (nq,), read-only.
        closure_residual: max |closure residual| at q (m or rad).
        task_residual: max |task residual| at q (m or rad); 0 for the direct problem.
        iterations: Number of trial steps taken (each one residual evaluation, and one
            Jacobian evaluation when the step is kept).
    """

    q: np.ndarray
    closure_residual: float
    task_residual: float
    iterations: int


def _maxabs(x: np.ndarray) -> float:
    return float(np.abs(x).max()) if x.size else 0.0


#: initial damping ``mu`` of :func:`solve_ik` (relative to s_max^2): a far start
MU_START = 1e-4
#: initial damping from the converged neighbour of a continuation (workspace rows). On the
#: 3T1R map at step 0.05 1e-7 already sends some cells to another branch; 1e-5 keeps a margin
MU_NEIGHBOUR = 1e-5
#: a kept step that lowers |r|^2 below this fraction of it is in Newton's quadratic regime:
#: ``mu`` is divided by 100 after it (by 10 after any other kept step)
QUADRATIC_DECREASE = 0.05
#: the smallest damping ``mu``
MU_MIN = 1e-14
#: a residual within ``tol`` and at most this (max abs, m or rad) is at round-off already: no
#: polishing step (it could not lower it)
ROUND_OFF = 1e-15
#: Newton on a double root (a target on the reach boundary, a singular pose) halves the error
#: per step: |r|^2 falls by ~1/16 per kept step. After two kept plain steps in a row with
#: |r|^2 ratios in this range (a lengthened step between them does not count) the next trial
#: step is lengthened by :data:`LINEAR_FACTOR`, kept if it lowers |r|^2 by more than the last
#: plain step did, else the plain step is tried
LINEAR_RATIOS = (0.04, 0.1)
#: the lengthened step: on a double root the error u becomes ~ (1 - LINEAR_FACTOR / 2) u. Below
#: 2 (the series' sum) so that near a fold (two roots 2h apart) it stays on the side of its
#: root, u -> (1 - f/2) u + (f/2) h^2 / u > 0: 2 was measured to cross to the other working
#: mode on the five-bar 1e-9 m inside its reach
LINEAR_FACTOR = 1.8


def _lm(robot, q0, problem, cols, tol, max_iter, what, polish=True, mu0=MU_START) -> IKResult:
    """Levenberg-Marquardt on the stacked residual with pin.integrate steps.

    Step: dq = -(J^T J + lam I)^+ J^T r over the free columns (:class:`DampedStep`: minimum
    norm, singular values below 1e-12 s_max dropped), lam = mu s_max^2, mu from ``mu0``,
    / 10 after a step that lowers |r|^2 (/ 100 when by more than :data:`QUADRATIC_DECREASE`)
    and x 10 after one that does not; |dq| <= 0.5 per coordinate. On Newton's linear
    convergence to a double root (:data:`LINEAR_RATIOS`) the trial step is lengthened first. A
    trial step evaluates the residual only; the Jacobian is evaluated when a step is needed
    from a new iterate. Fails when mu > 1e8, when 10 iterations lowered |r|^2 by less than
    1e-4 of it (a local minimum of |r| > 0: out of reach), or at max_iter. ``cols`` None: all
    columns. Once within ``tol``, one more step is taken (kept if it lowers |r|; on the last
    iterate's Jacobian, a chord step, when there is one) unless ``polish`` is False or the
    residual is at :data:`ROUND_OFF`. ``what`` names the solve in
    messages (None: :func:`solve_ik` with its target).
    """
    model = robot.model
    q = check_configuration(
        f"{_name(what, problem)}: the initial configuration",
        q0,
        model,
        getattr(robot, "name", None),
    )
    q = pin.normalize(model, q)
    nc = problem.n_closure
    r = problem.residual(q)
    mu, it, step_of, polished, costs, v, last = mu0, 0, None, False, [], None, None
    ratios = []  # |r|^2 ratios of the kept plain steps (a lengthened one keeps the last)
    lo, hi = LINEAR_RATIOS
    while True:
        ec, et = _maxabs(r[:nc]), _maxabs(r[nc:])
        cost = float(r @ r)
        costs.append(cost)
        stalled = len(costs) > 10 and costs[-11] - cost < 1e-4 * costs[-11]
        if ec <= tol and et <= tol:
            done = polished or not polish or cost == 0.0 or it >= max_iter
            if done or max(ec, et) <= ROUND_OFF:
                q.setflags(write=False)
                return IKResult(q, ec, et, it)
            polished = True  # one more step, kept if it lowers |r|: ends near round-off
        elif it >= max_iter or mu > 1e8 or stalled:
            raise KinematicsError(
                f"{_name(what, problem)}: no convergence after {it} iterations (out of "
                f"reach or singular): closure residual {ec:.3e}, task residual {et:.3e} "
                "(max abs, m or rad)"
            )
        it += 1
        if step_of is None and polished and last is not None:
            step_of = last.with_residual(r)  # the polishing step on the last Jacobian
        elif step_of is None:
            J = problem.jacobian()
            step_of = DampedStep(J if cols is None else J[:, cols], r, v)
            v = step_of.v  # deterministic within the solve: the next iterate starts from it
        step = step_of(mu)
        if cols is None:
            dq = step
        else:
            dq = np.zeros(model.nv)
            dq[cols] = step
        big = _maxabs(dq)
        if big > 0.5:  # at most 0.5 rad (or m) per joint and step: stay in the working mode
            dq *= 0.5 / big
        rn = None
        linear = len(ratios) > 1 and lo < ratios[-1] < hi and lo < ratios[-2] < hi
        if linear and it < max_iter and LINEAR_FACTOR * big <= 0.5:
            qn = pin.integrate(model, q, LINEAR_FACTOR * dq)
            rn = problem.residual(qn)
            cost_new = float(rn @ rn)
            if cost_new < ratios[-1] * cost:
                del ratios[:-1]  # one plain step more in the range lengthens again
            else:
                rn, it = None, it + 1  # the plain step is one more trial
        if rn is None:
            qn = pin.integrate(model, q, dq)
            rn = problem.residual(qn)
            cost_new = float(rn @ rn)
            if cost_new < cost:
                ratios.append(cost_new / cost)
        if cost_new < cost:
            q, r, last, step_of = qn, rn, step_of, None
            mu = max(mu / (100.0 if cost_new < QUADRATIC_DECREASE * cost else 10.0), MU_MIN)
        else:
            mu *= 10.0


def _name(what: str | None, problem) -> str:
    """The solve's name in messages; None: solve_ik's, with its target (built on failure only)."""
    if what is not None:
        return what
    if problem.target is None:
        return "solve_ik (loops only)"
    return f"solve_ik(target={np.round(problem.target, 9).tolist()})"


class _Problem:
    """Residual and Jacobian of the IKP (target None: closure only) on this thread's scratch
    Data: :meth:`residual` at q (frame placements only), :meth:`jacobian` at the q of the
    last residual (joint Jacobians then, the closure state of the residual reused)."""

    def __init__(self, robot, target, task):
        self.robot, self.model = robot, robot.model
        self.data = scratch_data(self.model)
        self.target = None
        if target is not None:
            self.task = task = task_of(robot, task)
            try:
                t = np.asarray(task.values(target), dtype=float)
            except (TypeError, ValueError) as e:
                raise OptionError(
                    f"bad target {target!r} for the task dofs {task.dofs}: {e}"
                ) from None
            if not np.all(np.isfinite(t)):
                raise OptionError(
                    f"the target must be finite numbers for {task.dofs}, got {t.tolist()}"
                )
            self.target, self.fid = t, frame_id(robot, task.frame)
        self.n_closure = closure_size(robot)
        self.q = self.state = self.rpy = None

    def residual(self, q: np.ndarray) -> np.ndarray:
        """Stacked residual [closure; task] at q (m, rad)."""
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, q)
        rc, self.state = closure_state(self.robot, data)
        self.q = q
        if self.target is None:
            return rc
        rt, self.rpy = self.task.residual(data.oMf[self.fid], self.target)
        return np.concatenate([rc, rt])

    def jacobian(self) -> np.ndarray:
        """(rows, nv) Jacobian at the q of the last :meth:`residual`."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self.q)
        Jc = closure_state_jacobian(self.robot, data, self.state)
        if self.target is None:
            return Jc
        J6 = frame_jacobian(model, data, self.fid)
        return np.concatenate((Jc, self.task.jacobian(self.rpy, J6)))


def solve_ik(
    robot,
    target,
    *,
    q0=None,
    task: Task | None = None,
    tol: float = 1e-12,
    max_iter: int = 100,
    polish: bool = True,
    mu0: float = MU_START,
) -> IKResult:
    """Inverse kinematics: loops closed and the task frame at ``target``.

    Args:
        robot: A Robot (loops and task; a serial robot works too with ``task=``).
        target: Task values (see :func:`task_residual`); None closes the loops only.
        q0: Initial configuration (nq,), it selects the working mode; default ``robot.q0``.
        task: Overrides ``robot.task``.
        tol: Convergence bound on max |residual| for the closure and the task (m, rad).
        max_iter: Maximum number of trial steps.
        polish: Take one more step once within ``tol`` (it ends near round-off); False stops
            at the first iterate within ``tol`` (intermediate points of a continuation).
        mu0: Initial damping, relative to the largest squared singular value of the Jacobian
            (:data:`MU_START` for a far start; smaller from a close one, e.g. the converged
            neighbour of a continuation: fewer damped steps).

    Returns:
        The :class:`IKResult`.

    Raises:
        KinematicsError: No convergence (out of reach or singular); gives the residuals and
            the iteration count.
    """
    q0 = robot.q0 if q0 is None else q0
    mu0 = check_positive("mu0", mu0)
    problem = _Problem(robot, target, task)
    return _lm(robot, q0, problem, None, tol, max_iter, None, polish, mu0)


def actuated_indices(robot) -> tuple[np.ndarray, np.ndarray]:
    """(q indices, v indices) of the actuated joints, in ``robot.actuated`` order."""
    m = robot.model
    qi, vi = [], []
    for name in robot.actuated:
        j = m.joints[m.getJointId(name)]
        qi.extend(range(j.idx_q, j.idx_q + j.nq))
        vi.extend(range(j.idx_v, j.idx_v + j.nv))
    return np.array(qi, dtype=int), np.array(vi, dtype=int)


def actuated_values(robot, q) -> np.ndarray:
    """The actuated joints' entries of q (pinocchio q layout, rad or m)."""
    return np.asarray(q, float)[actuated_indices(robot)[0]].copy()


def solve_dk(
    robot, actuated_values, *, q0=None, tol: float = 1e-12, max_iter: int = 100
) -> IKResult:
    """Direct kinematics: actuated joints held at given values, loops closed.

    Args:
        robot: A Robot with ``actuated`` joints.
        actuated_values: Their q entries in ``robot.actuated`` order (pinocchio q layout:
            rad, m; (cos, sin) for continuous joints), or a {joint name: value(s)} dict.
        q0: Initial guess of the passive joints (nq,), it selects the assembly mode;
            default ``robot.q0``.
        tol, max_iter: As in :func:`solve_ik`.

    Returns:
        The :class:`IKResult` (``task_residual`` 0).

    Raises:
        OptionError: Wrong number of values or unknown joint names.
        KinematicsError: The loops cannot be closed from q0.
    """
    qi, vi = actuated_indices(robot)
    if isinstance(actuated_values, dict):
        bad = set(actuated_values) - set(robot.actuated)
        if bad:
            raise UnknownNameError("actuated joint", sorted(bad)[0], robot.actuated)
        actuated_values = np.concatenate(
            [np.atleast_1d(actuated_values[n]) for n in robot.actuated]
        )
    vals = np.asarray(actuated_values, float).reshape(-1)
    if vals.size != qi.size:
        raise OptionError(
            f"{vals.size} actuated values for {qi.size} q entries of {robot.actuated}"
        )
    q = np.array(robot.q0 if q0 is None else q0, float)
    q[qi] = vals
    free = np.setdiff1d(np.arange(robot.model.nv), vi)
    return _lm(robot, q, _Problem(robot, None, None), free, tol, max_iter, "solve_dk")


def continuation(
    robot, targets: Iterable, q0=None, *, task: Task | None = None, **kw
) -> Iterator[IKResult | KinematicsError]:
    """Solve a sequence of targets, each from the previous good solution (workspace sweeps).

    Args:
        robot, task: As in :func:`solve_ik`.
        targets: Iterable of targets.
        q0: Start configuration (default ``robot.q0``).
        **kw: ``tol``, ``max_iter`` of :func:`solve_ik`.

    Yields:
        An :class:`IKResult` per reached target, the :class:`KinematicsError` (not raised)
        per unreachable one; the next target restarts from the last good solution.
    """
    q = robot.q0 if q0 is None else q0
    for target in targets:
        try:
            res = solve_ik(robot, target, q0=q, task=task, **kw)
        except KinematicsError as exc:
            yield exc
            continue
        q = res.q
        yield res
