"""Inverse and direct kinematics of closed-loop (and serial) robots: a damped Gauss-Newton
(Levenberg-Marquardt) on the residuals of :mod:`pkm_pin.kinematics.residuals`, stepping on
the configuration manifold with ``pin.integrate``. Lengths in m, angles in rad.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError, OptionError, UnknownNameError
from pkm_pin.kinematics.damped_step import DampedStep
from pkm_pin.kinematics.ik_problem import IKProblem
from pkm_pin.kinematics.task import Task, task_of, to_task_orientation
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


@dataclass(eq=False)
class _LMState:
    """The state of one Levenberg-Marquardt solve (:func:`_lm`).

    Attributes:
        q, r: The current iterate (nq,) and its stacked residual (m, rad).
        mu: The damping, relative to s_max^2 of the Jacobian.
        it: Trial steps taken.
        polished: The polishing step (one more once within tol) has begun.
        step_of: The damped step function at ``q`` (None: not built yet).
        last: The step function of the previous kept iterate (its Jacobian: the chord
            polishing step).
        v: Top eigenvector of ``J^T J`` of the last Jacobian (the next one starts from it).
        costs: |r|^2 of every iterate visited (the stall test).
        ratios: |r|^2 ratios of the kept plain steps (a lengthened one keeps the last).
    """

    q: np.ndarray
    r: np.ndarray
    mu: float
    it: int = 0
    polished: bool = False
    step_of: DampedStep | None = None
    last: DampedStep | None = None
    v: np.ndarray | None = None
    costs: list = field(default_factory=list)
    ratios: list = field(default_factory=list)

    def errors(self, n_closure: int) -> tuple[float, float, float]:
        """(max |closure residual|, max |task residual|, |r|^2) at q, its |r|^2 recorded."""
        r = self.r
        ec, et = _maxabs(r[:n_closure]), _maxabs(r[n_closure:])
        cost = float(r @ r)
        self.costs.append(cost)
        return ec, et, cost

    def stalled(self) -> bool:
        """10 iterations lowered |r|^2 by less than 1e-4 of it (a local minimum of |r| > 0)."""
        costs = self.costs
        return len(costs) > 10 and costs[-11] - costs[-1] < 1e-4 * costs[-11]

    def step_function(self, problem, cols) -> DampedStep:
        """The damped step function at q: the last Jacobian's for the polishing step (a chord
        step), else the Jacobian at q (evaluated once per iterate)."""
        if self.step_of is None and self.polished and self.last is not None:
            self.step_of = self.last.with_residual(self.r)
        elif self.step_of is None:
            J = problem.jacobian()
            self.step_of = DampedStep(J if cols is None else J[:, cols], self.r, self.v)
            self.v = self.step_of.v  # deterministic within the solve: the next one starts from it
        return self.step_of

    def on_double_root(self) -> bool:
        """The last two kept plain steps both had |r|^2 ratios in :data:`LINEAR_RATIOS`."""
        lo, hi = LINEAR_RATIOS
        ratios = self.ratios
        return len(ratios) > 1 and lo < ratios[-1] < hi and lo < ratios[-2] < hi

    def update(self, qn: np.ndarray, rn: np.ndarray, cost_new: float, cost: float) -> None:
        """Keep the trial iterate if it lowers |r|^2 (mu / 10, / 100 in the quadratic regime),
        else raise mu x 10."""
        if cost_new < cost:
            self.q, self.r, self.last, self.step_of = qn, rn, self.step_of, None
            divisor = 100.0 if cost_new < QUADRATIC_DECREASE * cost else 10.0
            self.mu = max(self.mu / divisor, MU_MIN)
        else:
            self.mu *= 10.0


def _lm(
    problem,
    q0,
    *,
    cols=None,
    tol: float,
    max_iter: int,
    what: str | None = None,
    polish: bool = True,
    mu0: float = MU_START,
) -> IKResult:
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
    model = problem.model
    q = check_configuration(
        f"{_name(what, problem)}: the initial configuration",
        q0,
        model,
        getattr(problem.robot, "name", None),
    )
    q = pin.normalize(model, q)
    s = _LMState(q, problem.residual(q), mu0)
    while True:
        ec, et, cost = s.errors(problem.n_closure)
        if ec <= tol and et <= tol:
            done = s.polished or not polish or cost == 0.0 or s.it >= max_iter
            if done or max(ec, et) <= ROUND_OFF:
                s.q.setflags(write=False)
                return IKResult(s.q, ec, et, s.it)
            s.polished = True  # one more step, kept if it lowers |r|: ends near round-off
        elif s.it >= max_iter or s.mu > 1e8 or s.stalled():
            raise KinematicsError(
                f"{_name(what, problem)}: no convergence after {s.it} iterations (out of "
                f"reach or singular): closure residual {ec:.3e}, task residual {et:.3e} "
                "(max abs, m or rad)"
            )
        s.it += 1
        dq, big = _damped_step(s, problem, cols)
        s.update(*_trial(s, problem, dq, big, max_iter), cost)


def _damped_step(s: _LMState, problem, cols) -> tuple[np.ndarray, float]:
    """(dq (nv,) at mu, at most 0.5 per coordinate; max |dq| before that limit)."""
    step = s.step_function(problem, cols)(s.mu)
    if cols is None:
        dq = step
    else:
        dq = np.zeros(problem.model.nv)
        dq[cols] = step
    big = _maxabs(dq)
    if big > 0.5:  # at most 0.5 rad (or m) per joint and step: stay in the working mode
        dq *= 0.5 / big
    return dq, big


def _trial(s: _LMState, problem, dq, big: float, max_iter: int):
    """(q, r, |r|^2) of the trial step from the iterate whose |r|^2 was recorded last: on a
    double root the lengthened step first (kept if it lowers |r|^2 by more than the last plain
    step did), else the plain step."""
    model, cost = problem.model, s.costs[-1]
    if s.on_double_root() and s.it < max_iter and LINEAR_FACTOR * big <= 0.5:
        qn = pin.integrate(model, s.q, LINEAR_FACTOR * dq)
        rn = problem.residual(qn)
        cost_new = float(rn @ rn)
        if cost_new < s.ratios[-1] * cost:
            del s.ratios[:-1]  # one plain step more in the range lengthens again
            return qn, rn, cost_new
        s.it += 1  # the plain step is one more trial
    qn = pin.integrate(model, s.q, dq)
    rn = problem.residual(qn)
    cost_new = float(rn @ rn)
    if cost_new < cost:
        s.ratios.append(cost_new / cost)
    return qn, rn, cost_new


def _name(what: str | None, problem) -> str:
    """The solve's name in messages; None: solve_ik's, with its target (built on failure only)."""
    if what is not None:
        return what
    if problem.target is None:
        return "solve_ik (loops only)"
    return f"solve_ik(target={np.round(problem.target, 9).tolist()})"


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
    orientation: str = "rpy",
) -> IKResult:
    """Inverse kinematics: loops closed and the task frame at ``target``.

    Args:
        robot: A Robot (loops and task; a serial robot works too with ``task=``).
        target: Task values (see :func:`task_residual`), an array in the task dofs' order, a
            {dof: value} dict or a pin.SE3; None closes the loops only.
        q0: Initial configuration (nq,), it selects the working mode; default ``robot.q0``.
        task: Overrides ``robot.task``.
        tol: Convergence bound on max |residual| for the closure and the task (m, rad).
        max_iter: Maximum number of trial steps.
        polish: Take one more step once within ``tol`` (it ends near round-off); False stops
            at the first iterate within ``tol`` (intermediate points of a continuation).
        mu0: Initial damping, relative to the largest squared singular value of the Jacobian
            (:data:`MU_START` for a far start; smaller from a close one, e.g. the converged
            neighbour of a continuation: fewer damped steps).
        orientation: The convention of an array target's rotation values: ``"rpy"`` (roll,
            pitch, yaw, R = Rz Ry Rx: the task's own) or ``"rotvec"`` (``pin.log3``).

    Returns:
        The :class:`IKResult`.

    Raises:
        KinematicsError: No convergence (out of reach or singular); gives the residuals and
            the iteration count.
    """
    q0 = robot.q0 if q0 is None else q0
    mu0 = check_positive("mu0", mu0)
    if orientation != "rpy" and target is not None and not isinstance(target, (dict, pin.SE3)):
        target = to_task_orientation(task_of(robot, task), target, orientation)
    problem = IKProblem(robot, target, task)
    return _lm(problem, q0, tol=tol, max_iter=max_iter, polish=polish, mu0=mu0)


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
    problem = IKProblem(robot, None, None)
    return _lm(problem, q, cols=free, tol=tol, max_iter=max_iter, what="solve_dk")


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
