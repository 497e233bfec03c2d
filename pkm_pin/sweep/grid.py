"""Grids of a frequency map: cell centres, the default box, the straight path to a row's first cell.

The positional task coordinates (``x y z`` of the task frame) are sampled on a grid of cubes of
side ``step``; the other task coordinates stay fixed (default: the home pose's). The task is the
robot's declared one (a PKM), or one given (``task=``: a serial arm, e.g.
``Task("tool0", ("x", "y", "z", "rx", "ry", "rz"))``, swept in position at fixed orientation).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from pkm_pin.errors import KinematicsError, OptionError
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.kinematics.task import Task, task_of, task_values
from pkm_pin.options import check_positive
from pkm_pin.resources import check_memory

POSITION_DOFS = ("x", "y", "z")
#: substeps per grid step on the canonical path from the home pose to a row's first cell
PATH_SUBSTEPS = 2


def home_target(robot, q=None, task: Task | None = None) -> np.ndarray:
    """Task values of the robot at ``q`` (default its home pose); ``task`` overrides its own."""
    return task_values(robot, robot.q0 if q is None else q, task)


def check_step(step) -> float:
    """A grid step must be a finite length > 0 (m)."""
    return check_positive("step", step, "m")


def make_grid(
    robot,
    step: float,
    bounds: dict,
    fixed: dict | None = None,
    task: Task | None = None,
    cell_bytes: float = 0.0,
):
    """Cell centres of a grid of cubes of side ``step`` inside ``bounds``.

    Args:
        robot: a robot with a declared task, or any robot with ``task``.
        step: cube side (m), > 0.
        bounds: position coordinate -> (low, high) (m); coordinates not given stay fixed.
        fixed: values of the other task coordinates (default: the home pose's).
        task: overrides the robot's task.
        cell_bytes: what the caller keeps per cell besides the targets (bytes): part of the
            memory estimate made before any array of the grid is.

    Returns:
        (axes dict, fixed dict, targets (N, n_dofs)).
    """
    check_step(step)
    task = task_of(robot, task)
    home = home_target(robot, task=task)
    bad = set(bounds) - set(d for d in task.dofs if d in POSITION_DOFS)
    if bad:
        raise OptionError(
            f"bounds given for {sorted(bad)}: only the task's position coordinates "
            f"{[d for d in task.dofs if d in POSITION_DOFS]} are swept"
        )
    fixed = dict(fixed or {})
    wrong = set(fixed) - set(task.dofs) | (set(fixed) & set(bounds))
    if wrong:
        raise OptionError(
            f"fixed values given for {sorted(wrong)}: only task coordinates that are "
            f"not swept can be fixed ({[d for d in task.dofs if d not in bounds]})"
        )
    sizes = {}
    for d in task.dofs:
        if d in bounds:
            lo, hi = (float(v) for v in bounds[d])
            if not (np.isfinite(lo) and np.isfinite(hi) and hi - lo >= step * (1 - 1e-9)):
                raise OptionError(
                    f"bounds of {d} must be finite with high - low >= step ({step} m), "
                    f"got ({lo}, {hi})"
                )
            sizes[d] = (lo, max(int(np.floor((hi - lo) / step + 1e-9)), 1))
    cells = math.prod(n for _, n in sizes.values())  # exact: no int64 overflow
    check_memory(
        f"a map of {cells} cells ({' x '.join(str(n) for _, n in sizes.values())})",
        cells * (8.0 * (len(task.dofs) + 16) + cell_bytes),
        "use a larger step or smaller bounds",
    )
    axes = {}
    for i, d in enumerate(task.dofs):
        if d in sizes:
            lo, n = sizes[d]
            axes[d] = lo + step * (np.arange(n) + 0.5)
        else:
            fixed.setdefault(d, float(home[i]))
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    targets = np.zeros((mesh[0].size, len(task.dofs)))
    for i, d in enumerate(task.dofs):
        targets[:, i] = mesh[list(axes).index(d)].ravel() if d in axes else fixed[d]
    return axes, fixed, targets


def estimate_bounds(
    robot,
    step: float,
    max_cells: int = 200,
    q_home=None,
    tol: float = 1e-12,
    task: Task | None = None,
) -> dict:
    """Box around the home pose reaching as far as the IKP converges along each position axis.

    Marches from home along +/- each swept axis in steps of ``step`` (continuation) until the
    IKP fails or ``max_cells`` steps; the box is then centred on home's cell grid. A direction
    still reachable after ``max_cells`` steps is cut there, with a warning naming it (give
    ``bounds`` or a larger step to map further). ``task`` overrides the robot's task.
    """
    task = task_of(robot, task)
    q_home = robot.q0 if q_home is None else q_home
    home = home_target(robot, q_home, task)
    out = {}
    for i, d in enumerate(task.dofs):
        if d not in POSITION_DOFS:
            continue
        ext = []
        for sgn in (-1.0, 1.0):
            q, reach = q_home, 0.0
            for k in range(1, max_cells + 1):
                t = home.copy()
                t[i] += sgn * k * step
                try:
                    q = solve_ik(robot, t, q0=q, task=task, tol=tol).q
                    reach = k * step
                except KinematicsError:
                    break
            else:
                warnings.warn(
                    f"the map's box along {'+' if sgn > 0 else '-'}{d} is cut at {max_cells} "
                    f"cells ({max_cells * step:g} m from home) although the IKP still converges "
                    "there: give the map's bounds or a larger step to map further",
                    stacklevel=3,
                )
            ext.append(reach)
        out[d] = (home[i] - ext[0] - step / 2, home[i] + ext[1] + step / 2)
    return out


def path_start(
    robot, target, q_home, step, tol, task: Task | None = None, *, path_tol: float | None = None
):
    """IKP at ``target`` by continuation along the straight task path from the home pose.

    Args:
        path_tol: Tolerance (m or rad) of the intermediate points, solved without the polishing
            step; None solves every point to ``tol``. Only for tasks whose solution is locally
            unique (no redundancy): then where the path passes does not change the solution
            the caller polishes at ``target``, only the work to reach it.

    Returns:
        The configuration at ``target`` (within ``tol``, or within ``path_tol`` when given:
        the caller solves it to ``tol`` from there).
    """
    home = home_target(robot, q_home, task)
    # (a ratio that is a whole number up to round-off must not gain a point from it)
    n = max(int(np.ceil(np.abs(target - home).max() / step * PATH_SUBSTEPS - 1e-9)), 1)
    q = q_home
    loose = path_tol is not None
    for s in np.linspace(0, 1, n + 1)[1:]:
        point = home + s * (target - home)
        q = solve_ik(
            robot,
            point,
            q0=q,
            task=task,
            tol=max(path_tol, tol) if loose else tol,
            polish=not loose,
        ).q
    return q


def rows_of(targets: np.ndarray, shape: tuple):
    """Split C-ordered cell indices into rows along the LAST swept axis."""
    idx = np.arange(len(targets)).reshape(shape)
    return [r.ravel() for r in idx.reshape(-1, shape[-1])]
