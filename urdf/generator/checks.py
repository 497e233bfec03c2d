"""``--check``: closure, mobility and conditioning at the poses and along straight task
paths to the workspace corners, with ``pkm_pin.kinematics``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pkm_pin.errors import KinematicsError
from pkm_pin.kinematics import (
    actuated_indices,
    closure_jacobian,
    closure_residual,
    mobility,
    solve_ik,
    task_jacobian,
)
from pkm_pin.robot import load_robot

from .model import Mechanism


def conditioning(robot, q) -> tuple[int, float, float, float]:
    """Conditioning of a closed configuration, with ``pkm_pin.kinematics``.

    Returns:
        (mobility with the actuators locked, smallest and largest singular values of the task
        Jacobian d task / d actuated (m/rad, 1), smallest singular value of the locked
        closure Jacobian). Away from singularities: 0, smallest > 0 (no serial
        singularity), largest finite (no parallel singularity).
    """
    J = closure_jacobian(robot, q)
    vi = actuated_indices(robot)[1]
    free = np.setdiff1d(np.arange(robot.model.nv), vi)
    s_locked = np.linalg.svd(J[:, free], compute_uv=False)
    locked = len(free) - int(np.sum(s_locked > 1e-9 * s_locked[0]))
    _, s, Vt = np.linalg.svd(J)
    N = Vt[int(np.sum(s > 1e-9 * s[0])) :].T  # null space of the closure Jacobian
    A, T = N[vi], task_jacobian(robot, q) @ N
    if locked or np.linalg.matrix_rank(A) < len(vi):
        return locked, 0.0, np.inf, float(s_locked[-1])
    s = np.linalg.svd(T @ np.linalg.inv(A), compute_uv=False)
    return locked, float(s[-1]), float(s[0]), float(s_locked[-1])


def check(path: Path, mech: Mechanism, samples) -> None:
    """Print closure, mobility and conditioning at the poses, and along straight task paths
    from home to each workspace sample (ten ``solve_ik`` steps, conditioning at each)."""
    robot = load_robot(path, geometry=False)
    for name, q in mech.solved.items():
        lock, smin, smax, low = conditioning(robot, q)
        print(
            f"  {name:8s} |closure| = {np.linalg.norm(closure_residual(robot, q)):.1e}  "
            f"mobility {mobility(robot, q)}  locked mobility {lock}  sv of d task/d actuated "
            f"in [{smin:.3f}, {smax:.3f}]  smallest locked sv {low:.4g}"
        )
    home = np.array(mech.poses["home"][0])
    lo, hi, low = np.inf, 0.0, np.inf
    for t in samples:
        qs = mech.solved["home"]
        try:
            for k in range(1, 11):
                qs = solve_ik(robot, home + (np.asarray(t) - home) * k / 10, q0=qs).q
                lock, smin, smax, sv = conditioning(robot, qs)
                lo, hi, low = min(lo, smin if lock == 0 else 0.0), max(hi, smax), min(low, sv)
        except KinematicsError:
            print(f"  task {t}: NOT reached")
            lo = low = 0.0
    print(
        f"  {len(samples)} straight paths home -> workspace corners: sv of d task/d actuated "
        f"in [{lo:.3f}, {hi:.3f}], smallest locked sv {low:.4g}"
    )
