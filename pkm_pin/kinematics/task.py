"""The task of a robot: which coordinates of which frame the inverse problem prescribes.

Task coordinates (:data:`TASK_DOFS`): the frame origin in world (m), then roll, pitch, yaw
(rad) with ``R = Rz(rz) Ry(ry) Rx(rx)``. A PKM declares its task in its URDF
(``<pkm:task frame="platform" dofs="x y z rz"/>``); any robot can be given one in Python.
The residual rows are ``x(q) - x*`` (angles wrapped to (-pi, pi]); their Jacobian rows are
the linear rows of the LOCAL_WORLD_ALIGNED frame Jacobian and ``E(rpy)^-1 w`` for the angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pkm_pin.errors import OptionError
from pkm_pin.geometry import frame_index

__all__ = [
    "ORIENTATIONS",
    "TASK_DOFS",
    "Task",
    "from_task_orientation",
    "task_of",
    "task_values",
    "to_task_orientation",
]

#: conventions of the rotation values of a pose: roll-pitch-yaw (the task's own, R = Rz Ry Rx)
#: or the rotation vector (``pin.log3``: axis times angle, rad)
ORIENTATIONS = ("rpy", "rotvec")

#: Task coordinates: frame origin in world (m), then roll, pitch, yaw (rad), R = Rz Ry Rx.
TASK_DOFS = ("x", "y", "z", "rx", "ry", "rz")
_INDEX: dict[tuple, tuple] = {}  # Task._index per dofs


@dataclass(frozen=True)
class Task:
    """The task of a PKM: which coordinates of which frame the inverse problem prescribes.

    Attributes:
        frame: Name of a frame of the model (a link, a joint or an operational frame).
        dofs: Subset of :data:`TASK_DOFS`, in the order of the target vector.
    """

    frame: str
    dofs: tuple[str, ...]

    def __post_init__(self):
        bad = [d for d in self.dofs if d not in TASK_DOFS]
        if bad or not self.dofs or len(set(self.dofs)) != len(self.dofs):
            raise OptionError(
                f"task dofs must be distinct names among {' '.join(TASK_DOFS)}, "
                f"got {' '.join(self.dofs) or '(none)'!r}"
            )

    def values(self, target) -> np.ndarray:
        """Target values in dofs order from an array (m, rad), a {dof: value} dict or a
        pin.SE3 (its translation and roll, pitch, yaw)."""
        if isinstance(target, pin.SE3):
            full = np.concatenate([target.translation, pin.rpy.matrixToRpy(target.rotation)])
            return np.array([full[TASK_DOFS.index(d)] for d in self.dofs])
        if isinstance(target, dict):
            if set(target) != set(self.dofs):
                raise OptionError(f"target keys {sorted(target)} must be the task dofs {self.dofs}")
            return np.array([float(target[d]) for d in self.dofs])
        t = np.asarray(target, float).reshape(-1)
        if t.size != len(self.dofs):
            raise OptionError(
                f"target has {t.size} values, the task has dofs {' '.join(self.dofs)}"
            )
        return t

    @property
    def _index(self) -> tuple[np.ndarray, np.ndarray, bool]:
        """Indices of the dofs in :data:`TASK_DOFS`, the mask of the angle rows, any angle
        (cached per dofs, outside the instance: a Task pickles as its two fields)."""
        hit = _INDEX.get(self.dofs)
        if hit is None:
            k = np.array([TASK_DOFS.index(d) for d in self.dofs])
            hit = _INDEX[self.dofs] = (k, k >= 3, bool((k >= 3).any()))
        return hit

    def residual(self, M: pin.SE3, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Task residual ``x(M) - t`` (angles wrapped to (-pi, pi], rad; positions m) and the
        roll, pitch, yaw of ``M`` (rad, for :meth:`jacobian`)."""
        k, ang, angles = self._index
        rpy = pin.rpy.matrixToRpy(M.rotation)
        r = np.concatenate([M.translation, rpy])[k] - t
        if angles:
            r[ang] = np.pi - np.mod(np.pi - r[ang], 2 * np.pi)
        return r, rpy

    def jacobian(self, rpy: np.ndarray, J6: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`residual`: rows of the (6, nv) LOCAL_WORLD_ALIGNED frame Jacobian
        ``J6 = [v; w]``, ``E(rpy)^-1 w`` for the angles (``pin.rpy`` WORLD Jacobian)."""
        k, _, angles = self._index
        if not angles:
            return J6[k]
        E_inv = pin.rpy.computeRpyJacobianInverse(rpy, pin.ReferenceFrame.WORLD)
        out = np.empty(J6.shape)
        out[:3] = J6[:3]
        np.matmul(E_inv, J6[3:], out=out[3:])
        return out[k]

    def rows(self, M: pin.SE3, J6: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Task residual ``x(M) - t`` (angles wrapped to (-pi, pi]) and its Jacobian.

        Args:
            M: World placement of the task frame (m).
            J6: Its (6, nv) LOCAL_WORLD_ALIGNED frame Jacobian ``[v; w]``.
            t: Target values in dofs order (m, rad).

        Returns:
            (r, J): position rows ``p - p*`` with rows of v; angle rows ``rpy - rpy*`` with
            rows of ``E(rpy)^-1 w``, ``w = E(rpy) d(rpy)/dt`` (``pin.rpy`` WORLD Jacobian).
        """
        r, rpy = self.residual(M, t)
        return r, self.jacobian(rpy, J6)


def task_of(robot, task: Task | None = None) -> Task:
    """``task`` if given, else the robot's declared task.

    Raises:
        OptionError: Neither is there (a robot needs ``<pkm:task>`` in its URDF, or
            ``task=`` in Python).
    """
    task = task if task is not None else getattr(robot, "task", None)
    if task is None:
        raise OptionError(
            f"robot {robot.name!r} declares no task frame and none was given: "
            "declare <pkm:task frame=... dofs=...> in its URDF or pass task="
        )
    return task


def task_values(robot, q, task: Task | None = None) -> np.ndarray:
    """Task coordinates of the task frame at ``q``: ``x y z`` (m, world) and ``rx ry rz``
    (rad, roll-pitch-yaw ``R = Rz Ry Rx``), in the order of the task dofs.

    Args:
        robot: A robot (its model, and its task unless ``task`` is given).
        q: Configuration (nq,).
        task: Overrides the robot's task.
    """
    task = task_of(robot, task)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, float))
    M = data.oMf[frame_index(model, task.frame)]
    full = np.concatenate([M.translation, pin.rpy.matrixToRpy(M.rotation)])
    return np.array([full[TASK_DOFS.index(d)] for d in task.dofs])


def _rotation_columns(task: Task, orientation: str) -> list[int]:
    """Columns of the task's rotation dofs; a rotation vector needs all three or one."""
    if orientation not in ORIENTATIONS:
        raise OptionError(
            f"must be one of {', '.join(ORIENTATIONS)}, got {orientation!r}", argument="orientation"
        )
    cols = [i for i, d in enumerate(task.dofs) if d in ("rx", "ry", "rz")]
    if orientation == "rotvec" and len(cols) == 2:
        raise OptionError(
            f"'rotvec' needs all three rotation dofs or one, the task has "
            f"{' '.join(task.dofs[i] for i in cols)}",
            argument="orientation",
        )
    return cols


def _convert(task: Task, values, orientation: str, forward: bool) -> np.ndarray:
    """The rotation columns of ``values`` from rotation vector to roll-pitch-yaw (``forward``)
    or back; everything else unchanged."""
    cols = _rotation_columns(task, orientation)
    values = np.array(values, dtype=float)
    if orientation == "rpy" or len(cols) != 3:
        return values
    axes = [("rx", "ry", "rz").index(task.dofs[i]) for i in cols]  # x y z slot of each column
    flat = values.reshape(-1, len(task.dofs))
    for row in flat:
        given = np.zeros(3)
        given[axes] = row[cols]
        if forward:
            row[cols] = pin.rpy.matrixToRpy(pin.exp3(given))[axes]
        else:
            row[cols] = pin.log3(pin.rpy.rpyToMatrix(given))[axes]
    return flat.reshape(values.shape)


def to_task_orientation(task: Task, values, orientation: str = "rpy") -> np.ndarray:
    """Pose values (rows: poses, columns in ``task.dofs`` order) given in ``orientation``, in
    the task's own convention (roll, pitch, yaw, rad). A rotation vector ``r`` of three rotation
    dofs is ``R = exp3(r)``, then its roll, pitch, yaw; with one rotation dof both conventions
    give the same angle. Positions (m) pass unchanged.

    Raises:
        OptionError: An unknown ``orientation``; a rotation vector for two rotation dofs.
    """
    return _convert(task, values, orientation, forward=True)


def from_task_orientation(task: Task, values, orientation: str = "rpy") -> np.ndarray:
    """The inverse of :func:`to_task_orientation`: task values (roll, pitch, yaw) as pose values
    in ``orientation`` (a rotation vector: ``log3`` of ``R = Rz Ry Rx``)."""
    return _convert(task, values, orientation, forward=False)
