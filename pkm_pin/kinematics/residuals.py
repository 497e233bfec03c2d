"""Loop-closure and task residuals with their Jacobians, evaluated on pinocchio.

Residuals are built from pinocchio frame placements; their Jacobians (n_rows, nv) from the
``LOCAL_WORLD_ALIGNED`` frame Jacobians ``[v; w]`` of the loop frames ``<loop>__a/b`` (see
:func:`pkm_pin.robot.loops.add_loop_frames`) and of the task frame, so that for any joint type
``r(q (+) dq) = r(q) + J dq + O(dq^2)`` with ``(+)`` = ``pin.integrate``. Lengths in m,
angles in rad; position rows in m, rotation rows in rad (the universal row: a difference of
cosines, dimensionless). Rows per loop-joint type: :mod:`pkm_pin.kinematics.closure`.

Per robot (robots are immutable) the loop frame ids, the closure plan, the loop frames'
supports and the frame ids by name are planned once, in the robot's
:class:`~pkm_pin.kinematics.plans.RobotPlans`; each thread evaluates on its own scratch
``pin.Data`` of those plans. The loop frames'
Jacobians come from the world joint Jacobians ``data.J`` in one batched product (as
``getFrameJacobian``, which they equal to round-off). The IKP evaluates in two stages:
:func:`closure_state` (frame placements only: enough to reject a trial step) and
:func:`closure_state_jacobian` (joint Jacobians, reusing the residual's intermediates).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.errors import UrdfError
from pkm_pin.geometry import frame_index, frame_indices, skew
from pkm_pin.kinematics.closure import ClosurePlan
from pkm_pin.kinematics.plans import model_plans, plans_of
from pkm_pin.kinematics.task import Task, task_of

__all__ = [
    "LWA",
    "closure_jacobian",
    "closure_residual",
    "closure_rows",
    "closure_size",
    "closure_state",
    "closure_state_jacobian",
    "evaluate",
    "frame_id",
    "frame_jacobian",
    "scratch_data",
    "task_jacobian",
    "task_residual",
    "task_rows",
]

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _loop_frame_ids(robot) -> list[tuple[int, int]]:
    ids = []
    for lj in robot.loops:
        for name in lj.frame_names:
            if not robot.model.existFrame(name):
                raise UrdfError(
                    f"the model has no frame {name!r} of loop joint {lj.name!r}: "
                    "load the robot with load_robot or add "
                    "pkm_pin.robot.loops.add_loop_frames"
                )
        ids.append(tuple(int(robot.model.getFrameId(n)) for n in lj.frame_names))
    return ids


class _Loops:
    """The loop-frame plan of a robot (``RobotPlans.loops``): the loop frame ids, the
    :class:`~pkm_pin.kinematics.closure.ClosurePlan` and the support of each loop frame (the
    velocity columns of the joints that move it). Holds the loops it was built from (not the
    model: the plans of a duck-typed robot are kept weakly by its model)."""

    __slots__ = ("loops", "frames", "n", "plan", "support")

    def __init__(self, robot):
        self.loops = robot.loops
        ids = _loop_frame_ids(robot)
        self.n = len(ids)
        self.frames = [fa for fa, _ in ids] + [fb for _, fb in ids]  # all A frames, then B
        self.plan = ClosurePlan(robot.loops)
        self.support = np.array([_support(robot.model, f) for f in self.frames]).reshape(
            len(self.frames), 1, robot.model.nv
        )

    def jacobians(self, data, p: np.ndarray) -> np.ndarray:
        """(2n, 6, nv) LOCAL_WORLD_ALIGNED Jacobians ``[v; w]`` of the loop frames at origins
        ``p`` (2n, 3) (m), from the world joint Jacobians ``data.J`` (pinocchio's
        ``getFrameJacobian``, vectorised): ``[J_v - [p]x J_w; J_w]`` on the frame's support."""
        J0 = data.J.reshape(6, -1)  # pinocchio squeezes it to (6,) when nv = 1
        out = np.empty((len(p), 6, J0.shape[1]))
        np.matmul(skew(p), J0[3:], out=out[:, :3])
        np.subtract(J0[:3], out[:, :3], out=out[:, :3])
        out[:, 3:] = J0[3:]
        out *= self.support
        return out


def _support(model, fid: int) -> np.ndarray:
    """(nv,) 1 on the velocity columns of the joints that move frame ``fid``, else 0."""
    mask = np.zeros(model.nv)
    for j in model.supports[model.frames[fid].parentJoint][1:]:  # [0] is the universe
        joint = model.joints[j]
        mask[joint.idx_v : joint.idx_v + joint.nv] = 1.0
    return mask


def frame_id(robot, name: str) -> int:
    """:func:`~pkm_pin.geometry.frame_index` in the robot's frame table (built once per robot).

    Raises:
        UnknownNameError: No frame has that name (the message lists the frame names).
    """
    table = plans_of(robot).once("frames", lambda: frame_indices(robot.model))
    return frame_index(robot.model, name, table)


def _loops_of(robot) -> _Loops:
    """The robot's loop-frame plan, built on first use (rebuilt for a duck-typed robot whose
    ``loops`` changed: its plans are kept by model)."""
    plans = plans_of(robot)
    loops = plans.once("loops", lambda: _Loops(robot))
    if loops.loops is not robot.loops:
        loops = plans.loops = _Loops(robot)
    return loops


def scratch_data(model) -> pin.Data:
    """A scratch pin.Data of a bare model for this thread (overwritten by each evaluation);
    a robot's is ``plans_of(robot).data(robot.model)``."""
    return model_plans(model).data(model)


def update(model, data, q) -> None:
    """Joint placements and Jacobians, then frame placements, of ``data`` at ``q``."""
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)


def evaluate(robot, q) -> pin.Data:
    """This thread's scratch Data of the robot, updated at ``q`` (see :func:`update`)."""
    data = plans_of(robot).data(robot.model)
    update(robot.model, data, np.asarray(q, float))
    return data


def closure_rows(robot, data) -> tuple[np.ndarray, np.ndarray]:
    """Stacked closure residual and Jacobian of every loop joint in ``data`` evaluated by
    :func:`update` (frame placements and joint Jacobians)."""
    r, state = closure_state(robot, data)
    return r, closure_state_jacobian(robot, data, state)


def closure_size(robot) -> int:
    """Number of closure residual rows of the robot's loop joints."""
    return _loops_of(robot).plan.n_rows


def closure_state(robot, data) -> tuple[np.ndarray, object]:
    """Stacked closure residual in ``data`` with frame placements (``pin.framesForwardKinematics``
    is enough), and the state :func:`closure_state_jacobian` reuses at the same q."""
    loops = _loops_of(robot)
    if loops.n == 0:
        return np.zeros(0), None
    oMf = data.oMf
    H = np.array([oMf[f].homogeneous for f in loops.frames])  # (2n, 4, 4): A frames, B frames
    n = loops.n
    r, state = loops.plan.residual(H[:n, :3, :3], H[:n, :3, 3], H[n:, :3, :3], H[n:, :3, 3])
    return r, (state, H[:, :3, 3])


def closure_state_jacobian(robot, data, state) -> np.ndarray:
    """(n_rows, nv) closure Jacobian at the q of ``state`` (:func:`closure_state`); ``data``
    holds the joint Jacobians at that q (``pin.computeJointJacobians``)."""
    loops = _loops_of(robot)
    if loops.n == 0:
        return np.zeros((0, robot.model.nv))
    rows, p = state
    J = loops.jacobians(data, p)
    return loops.plan.jacobian(rows, J[: loops.n], J[loops.n :])


def closure_residual(robot, q) -> np.ndarray:
    """Stacked loop-closure residual at q; rows per joint type in the module table.

    Args:
        robot: A :class:`~pkm_pin.robot.Robot` (its ``loops`` and loop frames).
        q: Configuration (nq,).

    Returns:
        (sum of rows,) in m (position rows) and rad (rotation rows); zero when closed.
    """
    data = plans_of(robot).data(robot.model)  # placements only: no joint Jacobians for a residual
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, float))
    return closure_state(robot, data)[0]


def closure_jacobian(robot, q) -> np.ndarray:
    """(n_rows, nv) derivative of :func:`closure_residual` along ``pin.integrate``."""
    return closure_rows(robot, evaluate(robot, q))[1]


def frame_jacobian(model, data, fid: int) -> np.ndarray:
    """(6, nv) LOCAL_WORLD_ALIGNED Jacobian ``[v; w]`` of frame ``fid`` in evaluated ``data``
    (pinocchio 4.1 returns a (6,) array when nv = 1: reshaped here, once for every caller)."""
    return pin.getFrameJacobian(model, data, fid, LWA).reshape(6, model.nv)


def task_rows(robot, data, fid, task: Task, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Task residual and Jacobian (:meth:`~pkm_pin.kinematics.task.Task.rows`) of frame
    ``fid`` in evaluated ``data``, for target values ``t`` (m, rad)."""
    return task.rows(data.oMf[fid], frame_jacobian(robot.model, data, fid), t)


def task_residual(robot, q, target, *, task: Task | None = None) -> np.ndarray:
    """Task residual ``x(q) - x*`` over the task dofs (angles wrapped to (-pi, pi]).

    Args:
        robot: A Robot with a task (or pass ``task``).
        q: Configuration (nq,).
        target: Task values in the order of ``task.dofs`` (m, rad), a {dof: value} dict, or a
            pin.SE3 (its xyz and roll/pitch/yaw, ``R = Rz(rz) Ry(ry) Rx(rx)``).
        task: Overrides ``robot.task``.

    Returns:
        (len(dofs),) in m and rad.
    """
    task = task_of(robot, task)
    fid = frame_id(robot, task.frame)
    return task_rows(robot, evaluate(robot, q), fid, task, task.values(target))[0]


def task_jacobian(robot, q, *, task: Task | None = None) -> np.ndarray:
    """(len(dofs), nv) derivative of :func:`task_residual`: linear rows of the LWA frame
    Jacobian, and ``d rpy / dt = E(rpy)^-1 w`` (``pin.rpy.computeRpyJacobianInverse``)."""
    task = task_of(robot, task)
    fid = frame_id(robot, task.frame)
    return task_rows(robot, evaluate(robot, q), fid, task, np.zeros(len(task.dofs)))[1]
