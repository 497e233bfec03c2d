"""Row starts of a frequency map, by continuation over the plane of cells through home.

Each row of a map is solved on its own (:func:`~pkm_pin.sweep.workspace.solve_row`).
Reaching each row by its own straight path from the home pose costs one IKP per half grid
step of that path: on the 3T1R at 5 cm, ~10 points (~27 ms) per row, a fifth of the whole map.
Instead, every row gets a start at its cell in the plane through home (the cells whose
coordinate along the rows is home's), computed once before the rows are handed out by a
breadth-first continuation over that plane: home's own cell from home, every other one from
an already started neighbour one grid step away (in :data:`~pkm_pin.sweep.grid.PATH_SUBSTEPS`
points). The row is then solved outward from its start cell. The order is fixed by the grid,
so the row starts, and with them the map, do not depend on the executor.

A row start is only a starting point: each row still solves its cells to the map's tolerance.
It is used only where the IKP's solution is locally unique (then the start changes the
iterations, not the solution; a redundant task keeps the straight path from home, whose end
decides where on the self-motion the solution lies). A row start that no neighbour reaches
gets no start: that row keeps the straight path from home.

Only closed mechanisms get row starts. A serial arm's IKP has several branches (up to 8 for a 6R
arm: shoulder, elbow, wrist); continuation over the plane reaches cells on other branches than
the straight paths from home do (a UR5 map at 10 cm: 119 of 432 cells changed reachability and
the common cells' frequencies by up to 28 %), so serial arms keep the straight paths.

"""

from __future__ import annotations

from collections import deque

import numpy as np

from pkm_pin.errors import KinematicsError
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.sweep.grid import PATH_SUBSTEPS, home_target, path_start
from pkm_pin.sweep.workspace import PATH_TOL, unique_solution

__all__ = ["map_row_starts", "plane_row_starts"]


def map_row_starts(robot, axes: dict, targets, rows, q_home, step, tol, task) -> list:
    """Per row of a map, the configuration it starts from: a start at its cell in the plane
    through home (:func:`plane_row_starts`), or None (the home pose) for a row no neighbour reached
    and for every row of a redundant task.

    Args:
        axes: the swept coordinates (m) as the map's grid has them; targets: (N, dofs) cells;
        rows: cell indices of each row (along the last swept axis).
    """
    if not rows or not getattr(robot, "loops", ()) or not unique_solution(robot, q_home, task):
        return [None] * len(rows)  # serial arms: see the module docstring
    names = list(axes)
    home = home_target(robot, q_home, task)
    along = axes[names[-1]]
    k0 = int(np.argmin(np.abs(along - home[task.dofs.index(names[-1])])))
    shape = tuple(len(axes[d]) for d in names[:-1])
    starts = np.array([targets[r[k0]] for r in rows])
    return plane_row_starts(robot, starts, shape, q_home, step, tol, task, PATH_TOL)


def _segment(robot, q, a, b, tol, task):
    """Continuation from the solution ``q`` at target ``a`` to target ``b`` (loose points)."""
    for s in np.linspace(0, 1, PATH_SUBSTEPS + 1)[1:]:
        q = solve_ik(robot, a + s * (b - a), q0=q, task=task, tol=tol, polish=False).q
    return q


def plane_row_starts(
    robot, starts: np.ndarray, grid_shape: tuple, q_home, step, tol, task, path_tol
):
    """Row starts (configurations within ``path_tol`` of each row's start cell), or None.

    Args:
        robot: the robot; task: the map's task.
        starts: (n_rows, n_dofs) targets of the rows' start cells (one per row, all at the
            same coordinate along the rows), C-ordered over ``grid_shape`` (the swept axes but
            the last).
        q_home: home configuration; step: grid step (m); tol: the map's IKP tolerance.
        path_tol: tolerance of the starts' continuation points (m or rad).

    Returns:
        List of (nq,) read-only configurations or None (no neighbour reached that row start).
    """
    n = len(starts)
    out: list = [None] * n
    if n == 0:
        return out
    home = home_target(robot, q_home, task)
    first = int(np.argmin(np.abs(starts - home).max(axis=1)))
    try:
        out[first] = path_start(robot, starts[first], q_home, step, tol, task, path_tol=path_tol)
    except KinematicsError:
        return out
    index = np.arange(n).reshape(grid_shape)
    queue = deque([first])
    loose = max(path_tol, tol)
    while queue:
        r = queue.popleft()
        at = np.unravel_index(r, grid_shape)
        for axis in range(len(grid_shape)):
            for d in (-1, 1):
                nb = list(at)
                nb[axis] += d
                if not 0 <= nb[axis] < grid_shape[axis]:
                    continue
                j = int(index[tuple(nb)])
                if out[j] is not None:
                    continue
                try:
                    out[j] = _segment(robot, out[r], starts[r], starts[j], loose, task)
                except KinematicsError:
                    continue  # another neighbour may reach it later
                queue.append(j)
    return out
