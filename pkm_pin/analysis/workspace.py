"""Maps of the first natural frequency over the constant-orientation workspace (seed §6, §7.2.3).

The positional task coordinates (``x y z`` of the robot's task frame) are sampled on a grid of
cubes of side ``step`` (the seed uses 5 cm); orientation coordinates stay at fixed values. At
each cell centre the closed-loop IKP gives the configuration, the elastic model gives the
lowest modes; unreachable cells are left out and marked, near-singular ones flagged
(``f1 -> 0``, with the platform's motion in mode 1). The global index is seed eq. 51,
``Omega_1 = sum(W_i f1_i) / sum(W_i)`` over the reachable cells (equal cubes: the mean).

A sweep is cut into *rows* (cells sharing every coordinate but the last swept one). Each row is
solved on its own, by continuation along the row from a canonical seed (a straight path from the
home pose), so a row's result does not depend on which process or Dask worker computed it: the
serial, multi-process and Dask sweeps give bitwise the same map (:mod:`pkm_pin.analysis.sweep`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from pkm_pin.analysis.modal import compute_modes
from pkm_pin.elastic.assembly import MASS_MODELS
from pkm_pin.elastic.condensation import CONDENSATIONS
from pkm_pin.elastic.layout import Layout
from pkm_pin.elastic.model import build_model
from pkm_pin.errors import KinematicsError, OptionError, PkmPinError
from pkm_pin.kinematics.solver import solve_ik
from pkm_pin.kinematics.task import task_of, task_values
from pkm_pin.options import check_choice, check_count, check_positive, check_ratio
from pkm_pin.resources import check_memory

POSITION_DOFS = ("x", "y", "z")
#: a pose is flagged near-singular when f1 < SINGULAR_RATIO * median(f1) of the map
SINGULAR_RATIO = 0.05
#: substeps per grid step on the canonical path from the home pose to a row's first cell
PATH_SUBSTEPS = 2


@dataclass(frozen=True)
class MapOptions:
    """Numerical choices of a frequency map.

    Attributes:
        count: modes computed per pose.
        mass: beam mass model (``consistent`` or ``lumped``).
        condensation: ``cammarata`` or ``none``.
        singular_ratio: near-singular flag threshold, relative to the median f1.
        ik_tol: IKP convergence tolerance (loop and task residuals).
    """

    count: int = 3
    mass: str = "consistent"
    condensation: str = "cammarata"
    singular_ratio: float = SINGULAR_RATIO
    ik_tol: float = 1e-12

    def __post_init__(self):
        check_count("count", self.count)
        check_choice("mass", self.mass, MASS_MODELS)
        check_choice("condensation", self.condensation, CONDENSATIONS)
        check_ratio("singular_ratio", self.singular_ratio)
        check_positive("ik_tol", self.ik_tol, "m or rad")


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
        np.savez(
            path,
            dofs=np.array(self.dofs),
            **arrays,
            computed=self.computed,
            partial=self.partial,
            interrupted=np.array(self.interrupted or ""),
            **{f"axis_{k}": v for k, v in self.axes.items()},
        )


def home_target(robot, q=None) -> np.ndarray:
    """Task values of the robot at ``q`` (default its home pose)."""
    return task_values(robot, robot.q0 if q is None else q)


def near_singular(
    layout,
    f1: float,
    *,
    mass: str = "consistent",
    condensation: str = "cammarata",
    ratio: float = SINGULAR_RATIO,
):
    """Whether a pose of a closed mechanism is near-singular, by the map's own criterion:
    its first frequency ``f1`` (Hz) below ``ratio`` times the first frequency at the home pose.

    Returns:
        (flag, f1 at home in Hz); (False, None) for robots without loops (no singularity of
        the closed mechanism to flag).
    """
    if not getattr(layout.robot, "loops", ()):
        return False, None
    home = compute_modes(build_model(layout, mass=mass, condensation=condensation), 1)
    f_home = float(home.frequencies_hz[0])
    return bool(f1 < ratio * f_home), f_home


def check_step(step) -> float:
    """A grid step must be a finite length > 0 (m)."""
    return check_positive("step", step, "m")


def make_grid(robot, step: float, bounds: dict, fixed: dict | None = None):
    """Cell centres of a grid of cubes of side ``step`` inside ``bounds``.

    Args:
        robot: a robot with a declared task.
        step: cube side (m), > 0.
        bounds: position coordinate -> (low, high) (m); coordinates not given stay fixed.
        fixed: values of the other task coordinates (default: the home pose's).

    Returns:
        (axes dict, fixed dict, targets (N, n_dofs)).
    """
    check_step(step)
    task = task_of(robot)
    home = home_target(robot)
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
    axes = {}
    for i, d in enumerate(task.dofs):
        if d in bounds:
            lo, hi = (float(v) for v in bounds[d])
            if not (np.isfinite(lo) and np.isfinite(hi) and hi - lo >= step * (1 - 1e-9)):
                raise OptionError(
                    f"bounds of {d} must be finite with high - low >= step ({step} m), "
                    f"got ({lo}, {hi})"
                )
            n = max(int(np.floor((hi - lo) / step + 1e-9)), 1)
            axes[d] = lo + step * (np.arange(n) + 0.5)
        else:
            fixed.setdefault(d, float(home[i]))
    cells = int(np.prod([len(a) for a in axes.values()]))
    check_memory(
        f"a map of {cells} cells ({' x '.join(str(len(a)) for a in axes.values())})",
        cells * 8.0 * (len(task.dofs) + 16),
        "use a larger step or smaller bounds",
    )
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    targets = np.zeros((mesh[0].size, len(task.dofs)))
    for i, d in enumerate(task.dofs):
        targets[:, i] = mesh[list(axes).index(d)].ravel() if d in axes else fixed[d]
    return axes, fixed, targets


def estimate_bounds(
    robot, step: float, max_cells: int = 200, q_home=None, tol: float = 1e-12
) -> dict:
    """Box around the home pose reaching as far as the IKP converges along each position axis.

    Marches from home along +/- each swept axis in steps of ``step`` (continuation) until the
    IKP fails or ``max_cells`` steps; the box is then centred on home's cell grid. A direction
    still reachable after ``max_cells`` steps is cut there, with a warning naming it (give
    ``bounds`` or a larger step to map further).
    """
    task = task_of(robot)
    q_home = robot.q0 if q_home is None else q_home
    home = home_target(robot, q_home)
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
                    q = solve_ik(robot, t, q0=q, tol=tol).q
                    reach = k * step
                except KinematicsError:
                    break
            else:
                warnings.warn(
                    f"the map's box along {'+' if sgn > 0 else '-'}{d} is cut at {max_cells} "
                    f"cells ({max_cells * step:g} m from home) although the IKP still converges "
                    "there: give bounds (--bounds) or a larger step to map further",
                    stacklevel=3,
                )
            ext.append(reach)
        out[d] = (home[i] - ext[0] - step / 2, home[i] + ext[1] + step / 2)
    return out


def _path_seed(robot, target, q_home, step, tol):
    """IKP at ``target`` by continuation along the straight task path from the home pose."""
    home = home_target(robot, q_home)
    n = max(int(np.ceil(np.abs(target - home).max() / step * PATH_SUBSTEPS)), 1)
    q = q_home
    for s in np.linspace(0, 1, n + 1)[1:]:
        q = solve_ik(robot, home + s * (target - home), q0=q, tol=tol).q
    return q


def solve_row(layout: Layout, targets: np.ndarray, q_home, step: float, options: MapOptions):
    """Solve one row of cells (continuation along the row); deterministic given its inputs.

    Returns:
        dict of arrays for the row: reachable, frequencies, platform_mode, loop/task residuals.
    """
    robot = layout.robot
    n, k = len(targets), options.count
    out = {
        "reachable": np.zeros(n, bool),
        "frequencies": np.full((n, k), np.nan),
        "platform_mode": np.full((n, 6), np.nan),
        "loop_residual": np.full(n, np.nan),
        "task_residual": np.full(n, np.nan),
    }
    q_prev = None
    frame = task_of(robot).frame
    for i, t in enumerate(targets):
        try:
            if q_prev is None:
                seed = _path_seed(robot, t, q_home, step, options.ik_tol)
            else:
                seed = q_prev
            ik = solve_ik(robot, t, q0=seed, tol=options.ik_tol)
        except KinematicsError:
            q_prev = None
            continue
        try:  # only an IKP failure makes a cell unreachable; any other error is an error
            model = build_model(layout, ik.q, mass=options.mass, condensation=options.condensation)
            modes = compute_modes(model, k)
        except PkmPinError as exc:
            if hasattr(exc, "add_note"):  # Python >= 3.11
                exc.add_note(f"at the map cell {dict(zip(task_of(robot).dofs, t.tolist()))}")
            raise
        q_prev = ik.q
        out["reachable"][i] = True
        out["frequencies"][i, : modes.count] = modes.frequencies_hz
        out["platform_mode"][i] = modes.frame_shape(frame)[0]
        out["loop_residual"][i] = ik.closure_residual
        out["task_residual"][i] = ik.task_residual
    return out


def rows_of(targets: np.ndarray, shape: tuple):
    """Split C-ordered cell indices into rows along the LAST swept axis."""
    idx = np.arange(len(targets)).reshape(shape)
    return [r.ravel() for r in idx.reshape(-1, shape[-1])]


def assemble_map(
    robot, axes, fixed, targets, rows, results, step, options, interrupted=None
) -> FrequencyMap:
    """Gather row results (None: a row not computed) into a :class:`FrequencyMap`, flag
    near-singular cells."""
    N = len(targets)
    computed = np.zeros(N, bool)
    arrays = {
        "reachable": np.zeros(N, bool),
        "frequencies": np.full((N, options.count), np.nan),
        "platform_mode": np.full((N, 6), np.nan),
        "loop_residual": np.full(N, np.nan),
        "task_residual": np.full(N, np.nan),
    }
    for idx, res in zip(rows, results):
        if res is None:
            continue
        computed[idx] = True
        for key, a in arrays.items():
            a[idx] = res[key]
    f1 = arrays["frequencies"][:, 0]
    ok = arrays["reachable"]
    singular = np.zeros(N, bool)
    if ok.any():
        singular[ok] = f1[ok] < options.singular_ratio * np.median(f1[ok])
    return FrequencyMap(
        tuple(task_of(robot).dofs),
        axes,
        fixed,
        targets,
        ok,
        arrays["frequencies"],
        arrays["platform_mode"],
        singular,
        arrays["loop_residual"],
        arrays["task_residual"],
        float(step),
        options,
        computed,
        interrupted,
    )
