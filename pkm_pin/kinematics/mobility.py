"""Mobility of a closed mechanism at a configuration: screw-rank analysis on pinocchio.

The instantaneous degrees of freedom are ``nv - rank(J_closure)``; the platform's allowed twists
are the range of ``J_frame N`` with ``N`` a null-space basis of the closure Jacobian (used to show
that a Schoenflies machine moves in x, y, z, rz only).
"""

from __future__ import annotations

import numpy as np

from pkm_pin.geometry import frame_index
from pkm_pin.kinematics.residuals import closure_jacobian, closure_rows, evaluate, frame_jacobian
from pkm_pin.kinematics.task import task_of


def _null_space(J: np.ndarray, nv: int, tol: float) -> np.ndarray:
    if J.shape[0] == 0:
        return np.eye(nv)
    _, s, Vt = np.linalg.svd(J)
    rank = int(np.sum(s > tol * max(1.0, s[0]))) if s.size else 0
    return Vt[rank:].T


def mobility(robot, q, *, tol: float = 1e-9) -> int:
    """Instantaneous degrees of freedom of the closed mechanism: nv - rank(closure Jacobian).

    Args:
        q: Configuration (nq,), normally closed.
        tol: Singular values below ``tol * max(1, s_max)`` count as zero.
    """
    return int(_null_space(closure_jacobian(robot, q), robot.model.nv, tol).shape[1])


def platform_twist_basis(robot, q, *, frame: str | None = None, tol: float = 1e-9) -> np.ndarray:
    """Basis of the twists of a frame that the closed mechanism allows at q.

    Twists ``[v; w]`` are LOCAL_WORLD_ALIGNED at the frame (m/s, rad/s per unit joint rate):
    the range of ``J_frame N``, N a null-space basis of the closure Jacobian.

    Args:
        frame: Frame name; default the task frame.
        tol: Relative rank tolerance.

    Returns:
        (6, k) orthonormal columns, k the rank (4 for a Schoenflies x y z rz platform, whose
        rows rx, ry are then zero).
    """
    frame = frame if frame is not None else task_of(robot).frame
    model, data = robot.model, evaluate(robot, q)
    N = _null_space(closure_rows(robot, data)[1], model.nv, tol)
    T = frame_jacobian(model, data, frame_index(model, frame)) @ N
    if T.shape[1] == 0:
        return np.zeros((6, 0))
    U, s, _ = np.linalg.svd(T, full_matrices=False)
    return U[:, : int(np.sum(s > tol * max(1.0, s[0])))]
