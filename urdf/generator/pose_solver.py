"""Closed configurations of the named poses: Gauss-Newton on the pinocchio model of the
URDF (``PoseSolver``) and ``build``, which solves and checks every pose of a mechanism."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

from pkm_pin.geometry import perpendicular
from pkm_pin.kinematics import TASK_DOFS, closure_residual, task_residual
from pkm_pin.kinematics.residuals import LWA, evaluate, frame_id
from pkm_pin.robot import load_robot

from .linalg import PI
from .model import Mechanism
from .urdf_writer import urdf_text


class PoseSolver:
    """Gauss-Newton on the closure and task of a mechanism, on the pinocchio model that
    ``pkm_pin.robot.load_robot`` builds from its URDF (loop frames ``<loop>__a/b``, task)."""

    def __init__(self, mech: Mechanism):
        """Load the mechanism's URDF (without poses) with the package and check the joint
        order."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{mech.name}.urdf"
            path.write_text(urdf_text(mech, with_poses=False), encoding="utf-8")
            self.robot = load_robot(path, geometry=False)
        model, names = self.robot.model, mech.movable()
        assert list(model.names)[1:] == names, "pinocchio joint order != file order"
        assert model.nq == model.nv == len(names)
        self.names = names
        self.loops = [
            (lj, *(frame_id(self.robot, f) for f in lj.frame_names)) for lj in self.robot.loops
        ]
        self.task = frame_id(self.robot, self.robot.task.frame)
        self.dofs = self.robot.task.dofs
        self.rows = [TASK_DOFS.index(d) for d in self.dofs]

    def q_of(self, by_name: dict) -> np.ndarray:
        """Configuration (rad, pinocchio order) from joint values by name (missing: 0)."""
        return np.array([by_name.get(n, 0.0) for n in self.names], float)

    def J(self, data, fid: int) -> np.ndarray:
        """(6, nv) LOCAL_WORLD_ALIGNED Jacobian ``[v; w]`` of frame ``fid`` in ``data``."""
        return pin.getFrameJacobian(self.robot.model, data, fid, LWA)

    def closure(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Stacked loop residual (m; cosines) and Jacobian in evaluated ``data``.

        Rows per loop joint: ``p_A - p_B`` (3), and for a revolute with axis e the cosines
        ``(R_A n_i) . (R_B e)`` of ``n1, n2 = perpendicular(e)`` (2).
        """
        rs, Js = [], []
        for lj, fa, fb in self.loops:
            Ma, Mb = data.oMf[fa], data.oMf[fb]
            Ja, Jb = self.J(data, fa), self.J(data, fb)
            rs.append(Ma.translation - Mb.translation)
            Js.append(Ja[:3] - Jb[:3])
            if lj.type == "revolute":
                e = np.array(lj.axis, float) / np.linalg.norm(lj.axis)
                eb = Mb.rotation @ e
                for w in perpendicular(e):
                    wa = Ma.rotation @ w
                    rs.append([wa @ eb])
                    Js.append(np.cross(wa, eb) @ (Ja[3:] - Jb[3:]))
        return np.concatenate(rs), np.vstack(Js)

    def task_rows(self, data, target) -> tuple[np.ndarray, np.ndarray]:
        """Task residual ``x - target`` (m, rad; angles wrapped to [-pi, pi)) and its rows of
        the frame Jacobian (``w`` for the angles)."""
        M = data.oMf[self.task]
        value = np.concatenate([M.translation, pin.rpy.matrixToRpy(M.rotation)])[self.rows]
        t = value - np.asarray(target, float)
        t = np.array(
            [(a + PI) % (2 * PI) - PI if d.startswith("r") else a for a, d in zip(t, self.dofs)]
        )
        return t, self.J(data, self.task)[self.rows]

    def solve(self, q, target, tol: float = 1e-13, iters: int = 60) -> np.ndarray:
        """Gauss-Newton (minimum-norm steps, at most 0.2 rad per joint) on closure + task.

        Not ``pkm_pin.kinematics.solve_ik``: its Levenberg-Marquardt reaches the same
        configuration with other last digits (up to ~1e-14 rad here), and the shipped files
        are compared byte for byte with this generator's output.

        Args:
            q: Initial configuration (rad, pinocchio order).
            target: Task values (m, rad) in task dofs order.
            tol: Bound on |r| (m, cosines, rad).
            iters: Maximum number of steps.

        Returns:
            The closed configuration (rad), angles in [-pi, pi).

        Raises:
            RuntimeError: No convergence.
        """
        q = np.array(q, float)
        for _ in range(iters):
            data = evaluate(self.robot, q)
            rc, Jc = self.closure(data)
            rt, Jt = self.task_rows(data, target)
            r, J = np.concatenate([rc, rt]), np.vstack([Jc, Jt])
            if np.linalg.norm(r) < tol:
                return q
            dq = np.linalg.lstsq(J, r, rcond=1e-10)[0]
            q = q - dq * min(1.0, 0.2 / np.abs(dq).max())
            q = (q + PI) % (2 * PI) - PI
        raise RuntimeError(
            f"{self.robot.name}: Gauss-Newton did not converge (|r| = {np.linalg.norm(r):.3e})"
        )


def build(mech: Mechanism) -> Mechanism:
    """Solve the named poses on the pinocchio model of the URDF (without poses).

    A pose with a guess starts from it (the analytic home); a pose without one is reached from
    the previous pose by continuation (ten equal steps of the task target). Each solution is
    checked with ``pkm_pin.kinematics`` (closure and task residuals below 1e-12 m, rad).
    """
    solver = PoseSolver(mech)
    q = prev = None
    for name, (task, guess) in mech.poses.items():
        if guess is not None:
            q = solver.solve(solver.q_of(guess), task)
        else:
            for k in range(1, 11):
                step = np.asarray(prev) + (np.asarray(task) - np.asarray(prev)) * k / 10
                q = solver.solve(q, step)
        assert np.abs(closure_residual(solver.robot, q)).max() < 1e-12, (mech.name, name)
        assert np.abs(task_residual(solver.robot, q, task)).max() < 1e-12, (mech.name, name)
        mech.solved[name], prev = q, task
    return mech
