"""The inverse kinematic problem the solver (:mod:`pkm_pin.kinematics.solver`) drives to zero:
the stacked residual [closure; task] of a configuration (m, rad) and its Jacobian (per rad or m
of the configuration's tangent), on this thread's scratch pinocchio Data.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.errors import OptionError
from pkm_pin.kinematics.plans import plans_of
from pkm_pin.kinematics.residuals import (
    closure_size,
    closure_state,
    closure_state_jacobian,
    frame_id,
    frame_jacobian,
)
from pkm_pin.kinematics.task import task_of

__all__ = ["IKProblem"]


class IKProblem:
    """Residual and Jacobian of the IKP (target None: closure only) on this thread's scratch
    Data: :meth:`residual` at q (frame placements only), :meth:`jacobian` at the q of the
    last residual (joint Jacobians then, the closure state of the residual reused).

    Args:
        robot: A Robot (loops, task).
        target: Task values of ``task`` (see :func:`~pkm_pin.kinematics.task_residual`); None:
            the closure only.
        task: Overrides ``robot.task``.

    Attributes:
        n_closure: Number of closure rows (the first rows of the residual).
        target: The task values (float array), None for the closure only.

    Raises:
        OptionError: A target that is not finite numbers for the task's dofs.
    """

    def __init__(self, robot, target, task):
        self.robot, self.model = robot, robot.model
        self.data = plans_of(robot).data(self.model)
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
