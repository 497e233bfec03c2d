"""Maps of the first natural frequency over the constant-orientation workspace (seed §6, §7.2.3).

The positional task coordinates (``x y z`` of the robot's task frame) are sampled on a grid of
cubes of side ``step`` (the seed uses 5 cm); orientation coordinates stay at fixed values. At
each cell centre the closed-loop IKP gives the configuration, the elastic model gives the
lowest modes; unreachable cells are left out and marked, near-singular ones flagged
(``f1 -> 0``, with the platform's motion in mode 1). The global index is seed eq. 51,
``Omega_1 = sum(W_i f1_i) / sum(W_i)`` over the reachable cells (equal cubes: the mean).

A sweep is cut into *rows* (cells sharing every coordinate but the last swept one). Each row is
solved on its own, by continuation along the row from its *row start* (a configuration at one
of its cells, reached by continuation over the plane of cells through home, or the home pose:
:mod:`pkm_pin.sweep.row_starts`), so a row's result does not depend on which process or Dask
worker computed it: the serial, multi-process and Dask sweeps give bitwise the same map
(:mod:`pkm_pin.sweep.run`).

The task is the robot's declared one (a PKM), or ``MapOptions.task`` (a serial arm: e.g. the
6-dof task of ``tool0``, swept in position at the home orientation); it travels with the
options of every row, so the process and Dask workers solve the same task. Grids:
:mod:`pkm_pin.sweep.grid` (re-exported here).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from pkm_pin.analysis.modal import compute_modes
from pkm_pin.elastic.layout import Layout
from pkm_pin.elastic.model import CLOSURE_TOL, build_model
from pkm_pin.elastic.model_options import ModelChoices, ModelOptions, resolve_model_options
from pkm_pin.errors import KinematicsError, OptionError, PkmPinError
from pkm_pin.files import atomic_write
from pkm_pin.kinematics.mobility import mobility
from pkm_pin.kinematics.solver import MU_NEIGHBOUR, solve_ik
from pkm_pin.kinematics.task import Task, task_of
from pkm_pin.options import check_count, check_positive, check_ratio
from pkm_pin.sweep.grid import (
    PATH_SUBSTEPS,
    POSITION_DOFS,
    check_step,
    estimate_bounds,
    home_target,
    make_grid,
    path_start,
    rows_of,
)
from pkm_pin.sweep.reach import outside_reach
from pkm_pin.sweep.row_result import RowResult

__all__ = [
    "PATH_SUBSTEPS",
    "POSITION_DOFS",
    "SINGULAR_RATIO",
    "FrequencyMap",
    "MapOptions",
    "assemble_map",
    "check_step",
    "estimate_bounds",
    "home_target",
    "make_grid",
    "near_singular",
    "rows_of",
    "solve_row",
]

#: a pose is flagged near-singular when f1 < SINGULAR_RATIO * median(f1) of the map
SINGULAR_RATIO = 0.05


@dataclass(frozen=True)
class MapOptions(ModelChoices):
    """Numerical choices of a frequency map (``model_options``: the cells' model options).

    Attributes:
        count: modes computed per pose.
        mass: beam mass model (``consistent`` or ``lumped``), as
            :class:`~pkm_pin.elastic.model_options.ModelOptions`.
        condensation: ``cammarata`` or ``none``, as ``ModelOptions``.
        singular_ratio: near-singular flag threshold, relative to the median f1.
        ik_tol: IKP convergence tolerance (loop and task residuals).
        task: the map's task, overriding the robot's (None: the robot's declared task).
    """

    count: int = 3
    mass: str = "consistent"
    condensation: str = "cammarata"
    singular_ratio: float = SINGULAR_RATIO
    ik_tol: float = 1e-12
    task: Task | None = None

    def __post_init__(self):
        check_count("count", self.count)
        self.model_options  # noqa: B018 (checks mass and condensation)
        check_ratio("singular_ratio", self.singular_ratio)
        check_positive("ik_tol", self.ik_tol, "m or rad")
        if self.task is not None and not isinstance(self.task, Task):
            raise OptionError(f"task must be a pkm_pin Task or None, got {self.task!r}")

    def with_task(self, task: Task | None) -> MapOptions:
        """These options carrying ``task`` (None: as they are); a different task is refused."""
        if task is None or self.task == task:
            return self
        if self.task is not None:
            raise OptionError(f"task={task!r} differs from the options' task {self.task!r}")
        return replace(self, task=task)


@dataclass(frozen=True)
class FrequencyMap:
    """First natural frequency over a grid of the constant-orientation workspace.

    Attributes:
        dofs: task coordinate names of a target (e.g. ``("x", "y", "z", "rz")``).
        axes: grid axes, name -> (n,) cell centres (m), for the swept position coordinates.
        fixed: the coordinates held fixed (name -> value).
        targets: (N, len(dofs)) task values of the cells (C order over the axes).
        reachable: (N,) False where the IKP failed (out of reach or singular).
        frequencies: (N, count) natural frequencies (Hz), NaN where unreachable.
        platform_mode: (N, 6) task-frame displacement ``[u; r]`` in mode 1 (M-normalised).
        singular: (N,) near-singular flags.
        loop_residual, task_residual: (N,) IKP residuals reached (max abs).
        step: grid step (m).
        computed: (N,) False where the cell's row was not solved (a stopped map): such a cell
            is unreachable and NaN; ``singular`` and ``omega1`` are over the computed cells.
        interrupted: ``"SIGINT"`` or ``"SIGTERM"`` when a signal stopped the map, else None.
    """

    dofs: tuple
    axes: dict
    fixed: dict
    targets: np.ndarray
    reachable: np.ndarray
    frequencies: np.ndarray
    platform_mode: np.ndarray
    singular: np.ndarray
    loop_residual: np.ndarray
    task_residual: np.ndarray
    step: float
    options: MapOptions = field(default_factory=MapOptions)
    computed: np.ndarray | None = None
    interrupted: str | None = None

    def __post_init__(self):  # a map given no computed flags is complete
        if self.computed is None:
            object.__setattr__(self, "computed", np.ones(len(self.reachable), bool))

    @property
    def partial(self) -> bool:
        """True when some cells were not computed (a stopped map, or rows lost)."""
        return not bool(self.computed.all())

    @property
    def f1(self) -> np.ndarray:
        """(N,) first natural frequency (Hz), NaN where unreachable."""
        return self.frequencies[:, 0]

    @property
    def shape(self) -> tuple:
        return tuple(len(a) for a in self.axes.values())

    @property
    def omega1(self) -> float:
        """Global index ``Omega_1`` (Hz), seed eq. 51, over the reachable cells."""
        f = self.f1[self.reachable]
        return float(np.mean(f)) if f.size else float("nan")

    def to_dict(self) -> dict:
        """JSON-ready summary (lists; NaN as None)."""

        def clean(a):
            a = np.asarray(a, float)
            return [None if not np.isfinite(v) else float(v) for v in a.ravel()]

        return {
            "dofs": list(self.dofs),
            "axes": {k: [float(v) for v in a] for k, a in self.axes.items()},
            "fixed": {k: float(v) for k, v in self.fixed.items()},
            "step": self.step,
            "shape": list(self.shape),
            "n_cells": int(self.reachable.size),
            "partial": self.partial,
            "n_computed": int(self.computed.sum()),
            "interrupted": self.interrupted,
            "n_reachable": int(self.reachable.sum()),
            "n_singular": int(self.singular.sum()),
            "omega1_hz": self.omega1 if np.isfinite(self.omega1) else None,
            "f1_hz": clean(self.f1),
            "f1_min_hz": float(np.nanmin(self.f1)) if self.reachable.any() else None,
            "f1_max_hz": float(np.nanmax(self.f1)) if self.reachable.any() else None,
            "targets": np.asarray(self.targets).tolist(),
            "computed": self.computed.tolist(),
            "reachable": self.reachable.tolist(),
            "singular": self.singular.tolist(),
            "options": {k: getattr(self.options, k) for k in ("count", "mass", "condensation")},
        }

    def save_npz(self, path) -> None:
        """Write every array to an ``.npz`` file (``partial``, ``computed`` included)."""
        keys = "targets reachable frequencies platform_mode singular loop_residual task_residual"
        arrays = {k: getattr(self, k) for k in (*keys.split(), "step")}
        arrays.update(
            dofs=np.array(self.dofs),
            computed=self.computed,
            partial=self.partial,
            interrupted=np.array(self.interrupted or ""),
            **{f"axis_{k}": v for k, v in self.axes.items()},
        )
        atomic_write(path, lambda p: np.savez(p, **arrays))


def near_singular(
    layout,
    f1: float,
    *,
    model_options: ModelOptions | None = None,
    mass: str | None = None,
    condensation: str | None = None,
    ratio: float = SINGULAR_RATIO,
):
    """Whether a pose of a closed mechanism is near-singular: its first frequency ``f1`` (Hz)
    below ``ratio`` times the first frequency at the home pose (a map compares with its cells'
    median instead, :class:`MapOptions`).

    Args:
        layout: the layout of the robot and spec.
        f1: the pose's first frequency (Hz).
        model_options: the home model's :class:`~pkm_pin.elastic.model_options.ModelOptions`
            (those of the pose's model); default ``ModelOptions()``.
        mass, condensation: shorthand for ``model_options`` (not with it).
        ratio: the threshold, relative to f1 at home.

    Returns:
        (flag, f1 at home in Hz); (False, None) for robots without loops (no singularity of
        the closed mechanism to flag).
    """
    options = resolve_model_options(model_options, mass=mass, condensation=condensation)
    if not getattr(layout.robot, "loops", ()):
        return False, None
    home = compute_modes(build_model(layout, options=options), 1)
    f_home = float(home.frequencies_hz[0])
    return bool(f1 < ratio * f_home), f_home


#: tolerance (m or rad) of the intermediate points of a row start's path (unique solutions only)
PATH_TOL = 1e-6


def unique_solution(robot, q, task: Task) -> bool:
    """Whether the IKP of ``task`` has locally unique solutions near ``q``: the mechanism's
    mobility (``nv - rank`` of the closure Jacobian) does not exceed the task's dimension. Then
    the start only decides how fast the IKP converges, not where (no self-motion to drift along).
    """
    return mobility(robot, q) <= len(task.dofs)


def _sweeps(robot, targets, q_home, step, task) -> list:
    """Orders in which a row's cells are solved: outward from the cell at the start
    configuration's own target when the row has one (a row start, or home's row), else from
    the first cell."""
    n = len(targets)
    d = np.abs(targets - home_target(robot, q_home, task)).max(axis=1)
    m = int(np.argmin(d)) if n else 0
    if n == 0 or d[m] > START_RTOL * step:
        return [range(n)]
    return [range(m, n), range(m - 1, -1, -1)]


#: a row cell within this fraction of a step of the start configuration's target is its start
START_RTOL = 1e-3


def solve_row(layout: Layout, targets: np.ndarray, q_home, step: float, options: MapOptions):
    """Solve one row of cells (continuation along the row); deterministic given its inputs.

    ``q_home`` is the configuration the row starts from: the home pose, or a row start
    (:mod:`~pkm_pin.sweep.row_starts`) at one of the row's cells. When a cell's target is
    ``q_home``'s own, the row is solved outward from that cell in both directions, else from
    its first cell. Each cell's IKP starts from the previous cell's solution and its sparse
    eigensolver from the previous cell's shapes (frequencies as from a cold start to the
    solver's tolerance: within 2.5e-13 on the 3T1R map); a cell after an
    unreachable one (or the first) from a straight path from ``q_home``. When the task's
    solutions are locally unique (:func:`unique_solution`) that path's points are solved only
    to :data:`PATH_TOL`: it changes the iterations, not the solution (every cell is solved to
    ``options.ik_tol``). (A linear predictor from the two previous cells was tried and
    dropped: on the 3T1R it switched some cells to another solution branch.)

    Returns:
        The row's :class:`RowResult`.
    """
    robot = layout.robot
    n, k, model_options = len(targets), options.count, options.model_options
    out = RowResult.empty(n, k)
    task = task_of(robot, options.task)
    path_tol = PATH_TOL if unique_solution(robot, q_home, task) else None
    # outward from a start cell: closed mechanisms only (row starts; a serial arm's branches)
    loops = bool(getattr(robot, "loops", ()))
    sweeps = _sweeps(robot, targets, q_home, step, task) if loops else [range(n)]
    beyond = outside_reach(robot, task, targets)  # a serial chain's cells it cannot reach
    q_start = v_start = None
    for cells in sweeps:
        q_prev, v_prev = q_start, v_start  # a cell's IKP and eigensolver start from its
        for i in cells:  # neighbour's solution and shapes
            t = targets[i]
            if beyond[i]:  # unreachable without an IKP (triangle inequality)
                q_prev = v_prev = None
                continue
            try:
                if q_prev is None:
                    start = path_start(
                        robot, t, q_home, step, options.ik_tol, task, path_tol=path_tol
                    )
                else:
                    start = q_prev
                ik = solve_ik(robot, t, q0=start, task=task, tol=options.ik_tol, mu0=MU_NEIGHBOUR)
            except KinematicsError:
                q_prev = v_prev = None
                continue
            try:  # only an IKP failure makes a cell unreachable; any other error is an error
                model = build_model(  # loops the IKP closed need no second check
                    layout,
                    ik.q,
                    options=model_options,
                    check_closure=ik.closure_residual > CLOSURE_TOL,
                )
                modes = compute_modes(model, k, start=v_prev)
            except PkmPinError as exc:
                if hasattr(exc, "add_note"):  # Python >= 3.11
                    exc.add_note(f"at the map cell {dict(zip(task.dofs, t.tolist()))}")
                raise
            q_prev, v_prev = ik.q, modes.vectors
            if cells is sweeps[0] and i == cells[0]:
                q_start, v_start = q_prev, v_prev  # both outward sweeps start from the start cell
            out.reachable[i] = True
            out.frequencies[i, : modes.count] = modes.frequencies_hz
            out.platform_mode[i] = modes.frame_shape(task.frame)[0]
            out.loop_residual[i] = ik.closure_residual
            out.task_residual[i] = ik.task_residual
    return out


def assemble_map(
    robot, axes, fixed, targets, rows, results, step, options, interrupted=None
) -> FrequencyMap:
    """Gather row results (None: a row not computed) into a :class:`FrequencyMap`, flag
    near-singular cells."""
    N = len(targets)
    computed = np.zeros(N, bool)
    cells = RowResult.empty(N, options.count)  # every cell of the map, in grid order
    for idx, res in zip(rows, results):
        if res is None:
            continue
        computed[idx] = True
        for whole, part in zip(cells.values(), res.values()):
            whole[idx] = part
    f1 = cells.frequencies[:, 0]
    ok = cells.reachable
    singular = np.zeros(N, bool)
    if ok.any():
        singular[ok] = f1[ok] < options.singular_ratio * np.median(f1[ok])
    return FrequencyMap(
        tuple(task_of(robot, options.task).dofs),
        axes,
        fixed,
        targets,
        ok,
        cells.frequencies,
        cells.platform_mode,
        singular,
        cells.loop_residual,
        cells.task_residual,
        float(step),
        options,
        computed,
        interrupted,
    )
