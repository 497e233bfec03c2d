"""Rigid-body inverse dynamics along a trajectory, serial or closed-loop (the "rigid" side).

Serial robots: ``tau = rnea(q, v, a)`` (pinocchio; gravity from ``model.gravity``, or none).
Closed loops (docs/architecture.md §11): with the closure residual ``c(q) = 0``,
its Jacobian ``J_c`` and the actuated selection ``S_a``, the tree's inverse dynamics is balanced by
the actuators and the loop-closure constraint forces,

    rnea(q, v, a) = S_a^T tau_a + J_c^T lambda,

solved for the actuated torques/forces ``tau_a`` and the loop reactions ``lambda`` (least
squares; ``lambda`` minimum-norm where over-constrained loops make it indeterminate). Energy:
kinetic ``T = v^T M(q) v / 2`` (pinocchio CRBA of the tree, exact for velocities that close the
loops) and potential ``V`` (``pin.computePotentialEnergy``); power balance
``tau_a . v_a = d(T + V)/dt``.

Units: N m (revolute) or N (prismatic); lambda in N (position rows) and N m (rotation rows).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pkm_pin.errors import KinematicsError, UrdfError
from pkm_pin.geometry import is_free_root
from pkm_pin.kinematics.residuals import closure_rows, evaluate
from pkm_pin.kinematics.solver import actuated_indices
from pkm_pin.robot.inertia import NEGLIGIBLE_MASS, inertia_problem, link_inertias

__all__ = ["RigidDynamics", "actuated_joints", "inverse_dynamics", "without_gravity"]

#: relative residual above which the actuators cannot balance the dynamics (a singular pose)
BALANCE_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class RigidDynamics:
    """Rigid inverse dynamics sampled along a trajectory.

    Attributes:
        t: (n,) times (s).
        joints: names of the actuated joints (columns of ``torque``).
        torque: (n, n_a) actuated joint torques / forces (N m, N).
        generalized: (n, nv) ``rnea(q, v, a)`` of the tree (N m, N; a free-flyer base first).
        reactions: (n, n_rows) loop-closure constraint forces ``lambda`` (empty without loops).
        kinetic, potential: (n,) energies (J).
        power: (n,) actuator power ``tau_a . v_a`` (W).
        energy_rate: (n,) ``d(T + V)/dt = v^T (M a + C v + g)`` from pinocchio's CRBA,
            Coriolis matrix and generalized gravity (W): equals ``power`` when the torques
            balance the motion (the power check).
        gravity: whether gravity was included.
    """

    t: np.ndarray
    joints: tuple
    torque: np.ndarray
    generalized: np.ndarray
    reactions: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    power: np.ndarray
    energy_rate: np.ndarray
    gravity: bool


def actuated_joints(robot) -> tuple[np.ndarray, np.ndarray, tuple]:
    """(q indices, v indices, names) of the actuated joints: the declared ones of a PKM, else
    every movable joint but a free-flyer root."""
    model = robot.model
    names = tuple(getattr(robot, "actuated", ()))
    if not names:
        names = tuple(
            model.names[j]
            for j in range(1, model.njoints)
            if model.joints[j].nv > 0 and not is_free_root(model, j)
        )
        vi = [
            i
            for j in range(1, model.njoints)
            if model.names[j] in names
            for i in range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv)
        ]
        qi = [
            i
            for j in range(1, model.njoints)
            if model.names[j] in names
            for i in range(model.joints[j].idx_q, model.joints[j].idx_q + model.joints[j].nq)
        ]
        return np.array(qi, int), np.array(vi, int), names
    qi, vi = actuated_indices(robot)
    return qi, vi, names


def without_gravity(model: pin.Model) -> pin.Model:
    """A copy of ``model`` with zero gravity (the model itself is not modified)."""
    out = pin.Model(model)
    out.gravity = pin.Motion.Zero()
    return out


def _check_inertias(robot) -> None:
    """Refuse rigid dynamics on a URDF inertia that is not positive semi-definite (or not
    finite) of a link that is not negligible (:data:`NEGLIGIBLE_MASS` of the robot): its
    torques would be wrong numbers. One that only breaks the triangle inequality (five
    example-robot-data robots have such sensor and finger links) is used with a warning.

    Raises:
        UrdfError: Naming the link and what is wrong with its inertia.
    """
    inertias = link_inertias(robot.model)
    total = sum(i.mass for i in inertias.values())
    for link, i in inertias.items():
        if i.mass >= NEGLIGIBLE_MASS * total and i.mass > 0:
            problem = inertia_problem(i.inertia, i.mass)
            if problem and "triangle" in problem:  # no body has it, yet its energy is >= 0
                warnings.warn(
                    f"link {link!r}: its URDF inertia is not physical: {problem}; the rigid "
                    "torques use it as it is",
                    stacklevel=3,
                )
            elif problem:
                raise UrdfError(
                    f"link {link!r}: its URDF inertia is not physical: {problem}; the rigid "
                    "torques would be wrong: correct the URDF"
                )


def inverse_dynamics(robot, trajectory, *, gravity: bool = True) -> RigidDynamics:
    """Actuated torques (and loop reactions) of the rigid robot along a trajectory.

    Args:
        robot: The robot (pinocchio ``model``; ``loops`` and ``actuated`` for a PKM).
        trajectory: A :class:`~pkm_pin.kinematics.trajectory.Trajectory` (q, v, a).
        gravity: Include gravity (``model.gravity``, -9.81 m/s^2 along z by default).

    Returns:
        The :class:`RigidDynamics`.

    Raises:
        KinematicsError: The actuators cannot balance the dynamics at some sample (a singular
            pose of the closed mechanism); the message names the time.
        UrdfError: A link's URDF inertia is not physical (named).
    """
    _check_inertias(robot)
    model = robot.model if gravity else without_gravity(robot.model)
    data = model.createData()
    _, vi, names = actuated_joints(robot)
    loops = bool(getattr(robot, "loops", ()))
    n = trajectory.t.size
    gen = np.empty((n, model.nv))
    tau = np.empty((n, vi.size))
    lam, kin, pot, rate = [], np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        gen[k] = pin.rnea(model, data, q, v, a)
        M = pin.crba(model, data, q)
        kin[k] = 0.5 * v @ M @ v
        pot[k] = pin.computePotentialEnergy(model, data, q)
        C = pin.computeCoriolisMatrix(model, data, q, v)
        rate[k] = v @ (M @ a + C @ v + pin.computeGeneralizedGravity(model, data, q))
        if not loops:
            tau[k] = gen[k, vi]
            continue
        Jc = closure_rows(robot, evaluate(robot, q))[1]
        A = np.hstack([np.eye(model.nv)[:, vi], Jc.T])  # [S_a^T, J_c^T]
        x = np.linalg.lstsq(A, gen[k], rcond=None)[0]
        res = np.linalg.norm(A @ x - gen[k])
        if res > BALANCE_RTOL * max(np.linalg.norm(gen[k]), 1e-12):
            raise KinematicsError(
                f"the actuators cannot balance the rigid dynamics at t = "
                f"{trajectory.t[k]:.6g} s (residual {res:.3e} N m): a singular "
                "pose of the closed mechanism"
            )
        tau[k] = x[: vi.size]
        lam.append(x[vi.size :])
    power = np.einsum("ij,ij->i", tau, trajectory.v[:, vi])
    reactions = np.array(lam) if loops else np.zeros((n, 0))
    for arr in (gen, tau, reactions, kin, pot, power, rate):
        arr.setflags(write=False)
    return RigidDynamics(
        trajectory.t, names, tau, gen, reactions, kin, pot, power, rate, bool(gravity)
    )
