"""Model updating: fit spec parameters to measured natural frequencies (and static deflections).

Parameters are spec keys named by their TOML paths (:mod:`pkm_pin.spec.params`); an entry
``"a,b"`` ties paths a and b: one factor scales both from their start values (the parameter's
value is a's, b keeps its ratio to it: equal legs stay equal, E and G tied hold Poisson's
ratio; Jacobian column ``dr/da + (b0/a0) dr/db``). The fit minimises relative residuals::

    r_i(p) = (f_i(p) - f_i^meas) / f_i^meas,        min_p  sum_i w_i r_i^2

by scipy's trust-region reflective least squares (Levenberg-Marquardt-like steps inside the
bounds) with the analytic Jacobian ``J_ij = (df_i/dp_j) / f_i^meas``
(:func:`~pkm_pin.design.sensitivity.frequency_sensitivity`), in the scaled unknowns
``x_j = p_j / p_j^0``. Each evaluation rebuilds layout and model (element count held); a trial
step the spec refuses (a tube thicker than its radius, nu out of range, a beam turned into a
rigid offset) counts as infinite residuals (the trust region shrinks).

Mode pairing by frequency order: the i-th measured frequency goes with the i-th lowest elastic
(non-zero) mode, or elastic mode ``modes[i]`` (1-based), re-made at every evaluation (modes
crossing during the fit swap shapes, not pairs). Pairing by shapes (MAC) is not implemented.

Static deflections (optional): ``(frame, loads, measured)``, ``measured`` the frame's
``[ux uy uz rx ry rz]`` (m, rad; NaN where not measured) under ``loads`` (as
:func:`~pkm_pin.analysis.statics.static_deflection`); a component's residual is
``(u - u^meas) / s``, ``s`` the norm of that entry's measured translations (or rotations).

Uncertainty, linearised at the solution (independent errors of variances ``sigma^2 / w_i``)::

    Cov(p) = sigma^2 (J^T W J)^-1,   sigma^2 = r^T W r / (m - n)  (a posteriori, or given)

Identifiability: a singular value of ``W^1/2 J diag(p^0)`` at the start below ``rank_rtol``
times the largest is a combination of parameters that changes no residual (two mirror-image
legs of a symmetric machine): :class:`UnidentifiableError` names them, nothing is "fitted".
A condition number above ``warn_condition`` at the solution is a warning.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from pkm_pin.design.fit_checks import check_bounds, check_identifiable
from pkm_pin.design.sensitivity import deflection_sensitivity, frequency_sensitivity
from pkm_pin.elastic.derivatives import resolved_joint
from pkm_pin.elastic.layout import Layout, build_layout
from pkm_pin.elastic.model import build_model, layout_loops
from pkm_pin.errors import OptionError, SpecError
from pkm_pin.spec.params import parameter_value, parse_path, with_parameter

#: relative singular value below which the Jacobian is rank deficient (refused)
RANK_RTOL = 1e-8
#: condition number of the scaled Jacobian at the solution above which a warning is given
WARN_CONDITION = 1e6
#: a fitted value within this relative distance of a bound sits on it
AT_BOUND_RTOL = 1e-6
#: default bounds: each parameter within [p0 / BOUND_FACTOR, p0 * BOUND_FACTOR]
BOUND_FACTOR = 10.0
#: the options of scipy.optimize.least_squares (tolerances) and the evaluation budget
LSQ_OPTIONS = {"method": "trf", "x_scale": 1.0, "xtol": 1e-12, "ftol": 1e-14, "gtol": 1e-14}
MAX_EVALUATIONS = 100


@dataclass(frozen=True)
class UpdateResult:
    """A fit of spec parameters to measured frequencies.

    Attributes:
        parameters: the parameter names (tied paths joined by commas); paths: their paths.
        initial, values: (n,) start and fitted values (SI units of each parameter).
        std: (n,) their standard deviations (NaN if ``m <= n`` without ``sigma``);
        covariance: (n, n); correlation: (n, n) (dimensionless).
        measured_hz, initial_hz, model_hz: (m,) measured, start and fitted frequencies (Hz).
        modes: (m,) the elastic mode (1-based) each measurement is paired with.
        deflection_residuals: (k,) relative residuals of the measured deflection components.
        jacobian: (m + k, n) ``dr/dp`` at the solution (per unit of each parameter).
        sigma: the standard deviation of unit weight used for the covariance (dimensionless).
        condition: condition number of ``W^1/2 J diag(p)`` at the solution.
        at_bound: (n,) whether each fitted value sits on one of its bounds.
        iterations: Jacobian evaluations; evaluations: model evaluations; converged: a
        tolerance met (scipy's status > 0); message: scipy's; spec: the fitted ElasticSpec.
    """

    parameters: tuple
    paths: tuple
    initial: np.ndarray
    values: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    measured_hz: np.ndarray
    initial_hz: np.ndarray
    model_hz: np.ndarray
    modes: np.ndarray
    deflection_residuals: np.ndarray
    jacobian: np.ndarray
    sigma: float
    condition: float
    at_bound: tuple
    iterations: int
    evaluations: int
    converged: bool
    message: str
    spec: object

    @property
    def residuals_hz(self) -> np.ndarray:
        """(m,) ``f - f^meas`` (Hz)."""
        return self.model_hz - self.measured_hz

    @property
    def residuals_percent(self) -> np.ndarray:
        """(m,) ``100 (f - f^meas) / f^meas`` (per cent)."""
        return 100.0 * (self.model_hz - self.measured_hz) / self.measured_hz

    @property
    def rms_percent(self) -> float:
        """RMS of the frequency residuals (per cent)."""
        return float(np.sqrt(np.mean(self.residuals_percent**2)))

    def to_dict(self) -> dict:
        """JSON-ready fields (arrays as lists, NaN as null), the fitted spec left out."""
        out = {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__ if k != "spec"}
        out.update(
            paths=[list(p) for p in self.paths],
            residuals_hz=self.residuals_hz.tolist(),
            residuals_percent=self.residuals_percent.tolist(),
            rms_percent=self.rms_percent,
        )
        return out


def _plain(v):
    if isinstance(v, np.ndarray):
        return np.where(np.isfinite(v), v, None).tolist() if v.dtype.kind == "f" else v.tolist()
    return list(v) if isinstance(v, tuple) else v


def _groups(params) -> list[tuple[str, ...]]:
    if isinstance(params, str):
        params = [params]
    groups = []
    for p in params:
        parts = tuple(s.strip() for s in p.split(",")) if isinstance(p, str) else tuple(p)
        if not parts or not all(parts):
            raise OptionError(f"empty parameter path in {p!r}")
        groups.append(parts)
    flat = [s for g in groups for s in g]
    if not flat or len(set(flat)) != len(flat):
        raise OptionError(f"give parameter paths to fit, none given twice: {flat}")
    return groups


def _topology(lay):
    return lay.n_nodes, len(lay.elements), lay.n_raw, tuple(b.kind for b in lay.bodies)


class _Problem:
    """The model evaluations of one fit (cached at the last point)."""

    def __init__(self, robot, loops, spec, groups, measured, modes, q, mass, cond, deflections):
        self.robot, self.loops, self.spec, self.groups = robot, loops, spec, groups
        self.measured, self.modes, self.q = measured, modes, q
        self.mass, self.cond, self.deflections = mass, cond, deflections
        self.flat = [s for g in groups for s in g]
        lay = build_layout(robot, spec, loops=loops)
        self.topology, paths = _topology(lay), {s: parse_path(s) for s in self.flat}
        joints = {s: p.name for s, p in paths.items() if p.table == "joints"}
        self.joints = {s: resolved_joint(lay, name) for s, name in joints.items()}
        self.ratios = [self._start(g) for g in groups]
        self.p0 = np.array([r[0] for r in self.ratios])
        self.ratios = [np.asarray(r) / r[0] for r in self.ratios]
        self.n_zero, self.key, self.evaluations = 0, None, 0

    def layout(self, spec) -> Layout:
        """The layout of a trial spec; SpecError if its beams differ from the start's."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the start's warnings were given
            lay = build_layout(self.robot, spec, loops=self.loops)
        if _topology(lay) != self.topology:
            raise SpecError("the trial parameters change the layout's beams")
        return lay

    def _start(self, g) -> list[float]:
        vals = [parameter_value(self.spec, s, self.joints.get(s)) for s in g]
        if not all(v > 0 for v in vals):
            raise OptionError(f"parameters {', '.join(g)} start at {vals}: they must be > 0")
        return vals

    def spec_at(self, values):
        spec = self.spec
        for g, v, ratio in zip(self.groups, values, self.ratios):
            for s, c in zip(g, ratio):
                spec = with_parameter(spec, s, float(v * c), self.joints.get(s))
        return spec

    def evaluate(self, values):
        """(paired frequencies (m,) in Hz, residuals (rows,), Jacobian dr/dp (rows, n))."""
        key = np.asarray(values, float).tobytes()
        if key == self.key:
            return self.last
        self.evaluations += 1
        lay = self.layout(self.spec_at(values))
        model = build_model(lay, self.q, mass=self.mass, condensation=self.cond)
        s = frequency_sensitivity(model, self.flat, int(max(self.modes)) + self.n_zero)
        if s.modes.n_zero != self.n_zero:
            self.n_zero = s.modes.n_zero
            s = frequency_sensitivity(model, self.flat, int(max(self.modes)) + self.n_zero)
        idx = self.n_zero + np.asarray(self.modes) - 1
        if idx.max() >= s.frequencies_hz.size:
            raise OptionError(f"the model has only {s.frequencies_hz.size} modes")
        f = s.frequencies_hz[idx]
        df = self._tie(s.d_frequencies_hz[idx])
        parts = [((f - self.measured) / self.measured, df / self.measured[:, None])]
        parts += self._deflections(model)
        r, J = np.concatenate([a for a, _ in parts]), np.vstack([b for _, b in parts])
        self.key, self.last = key, (f, r, J)
        return self.last

    def _tie(self, cols):
        out, j = np.zeros((cols.shape[0], len(self.groups))), 0
        for i, g in enumerate(self.groups):
            out[:, i] = cols[:, j : j + len(g)] @ self.ratios[i]
            j += len(g)
        return out

    def _deflections(self, model) -> list:
        out = []
        for frame, loads, meas, scale in self.deflections:
            ds = deflection_sensitivity(model, loads, self.flat)
            u = ds.deflection.displacement(frame)
            du = self._tie(ds.displacement(frame).T)
            ok = np.isfinite(meas)
            out.append((((u - meas) / scale)[ok], (du / scale[:, None])[ok]))
        return out


def _deflection_data(deflections):
    out = []
    for frame, loads, measured in deflections or ():
        meas = np.asarray(measured, float).reshape(6)
        scale = np.ones(6)
        for part in (slice(0, 3), slice(3, 6)):
            seen = meas[part][np.isfinite(meas[part])]
            scale[part] = np.linalg.norm(seen) if seen.size else 1.0
        if not np.isfinite(meas).any() or np.any(scale == 0):
            raise OptionError(f"deflection at {frame!r}: no measured component, or all zero")
        out.append((frame, loads, meas, scale))
    return out


def fit_parameters(
    robot,
    spec,
    params,
    measured_hz,
    *,
    q=None,
    weights=None,
    deflections=None,
    bounds=None,
    modes=None,
    sigma=None,
    mass: str = "consistent",
    condensation: str = "cammarata",
    rank_rtol: float = RANK_RTOL,
    warn_condition: float = WARN_CONDITION,
    max_evaluations: int = MAX_EVALUATIONS,
) -> UpdateResult:
    """Fit spec parameters to measured natural frequencies (module docstring).

    Args:
        robot: a loaded robot, or a Layout (its robot and loop joints are used).
        spec: the start spec (ElasticSpec); None with a Layout: the layout's.
        params: parameter paths (:mod:`pkm_pin.spec.params`); an entry with commas (or a
            tuple of paths) ties those paths to one value.
        measured_hz: (m,) measured frequencies (Hz, > 0), paired by frequency order.
        q: the configuration of the measurements (default the reference posture).
        weights: (m + k,) weights ``w_i`` of the residuals (default 1): frequencies first,
            then the measured deflection components in order.
        deflections: ``[(frame, loads, measured (6,)), ...]`` static deflections (m, rad; NaN
            where not measured) under loads ``[(frame, wrench), ...]`` (N, N m).
        bounds: ``[(lo, hi), ...]`` per parameter or ``{name: (lo, hi)}`` (SI units); default
            ``[p0 / BOUND_FACTOR, p0 * BOUND_FACTOR]``.
        modes: (m,) the elastic modes (1-based) the measurements are; default ``1 .. m``.
        sigma: standard deviation of unit weight of the relative residuals (e.g. 0.01 for
            1 % frequency errors with unit weights); default the a posteriori estimate.
        mass, condensation: the model options (:func:`~pkm_pin.elastic.model.build_model`).
        rank_rtol, warn_condition: rank-deficiency and warning thresholds (module docstring).
        max_evaluations: budget of model evaluations.

    Returns:
        The :class:`UpdateResult` (values in SI units of each parameter).

    Raises:
        UnidentifiableError: A rank-deficient Jacobian at the start (names the parameters).
        OptionError: Bad measurements, weights, bounds or tied paths. SpecError,
            UnknownNameError: For a parameter path (as the sensitivity module).
    """
    from scipy.optimize import least_squares

    loops = layout_loops(robot) if isinstance(robot, Layout) else None
    if isinstance(robot, Layout):
        robot, spec = robot.robot, robot.spec if spec is None else spec
    groups = _groups(params)
    names = tuple(",".join(g) for g in groups)
    try:
        meas = np.asarray(measured_hz, float).ravel()
    except (TypeError, ValueError):
        raise OptionError(
            f"measured frequencies must be numbers (Hz), got {measured_hz!r}"
        ) from None
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise OptionError(f"sigma must be a finite number > 0, got {sigma!r}")
    if meas.size == 0 or not np.all(np.isfinite(meas)) or np.any(meas <= 0):
        raise OptionError(f"measured frequencies must be finite and > 0 Hz, got {meas.tolist()}")
    modes = np.arange(1, meas.size + 1) if modes is None else np.asarray(modes, int).ravel()
    if modes.size != meas.size or np.any(modes < 1):
        raise OptionError(f"modes must be {meas.size} elastic mode numbers >= 1, got {modes}")
    defl = _deflection_data(deflections)
    prob = _Problem(robot, loops, spec, groups, meas, modes, q, mass, condensation, defl)
    p0, (lo, hi) = prob.p0, check_bounds(bounds, names, prob.p0, BOUND_FACTOR)
    f0, r0, J0 = prob.evaluate(p0)
    w = np.ones(r0.size) if weights is None else np.asarray(weights, float).ravel()
    if w.size != r0.size or np.any(~(w > 0)) or not np.all(np.isfinite(w)):
        raise OptionError(f"weights must be {r0.size} finite numbers > 0, got {w.tolist()}")
    sw = np.sqrt(w)
    check_identifiable(sw[:, None] * J0 * p0, names, rank_rtol)

    def fun(x):
        try:
            return sw * prob.evaluate(x * p0)[1]
        except SpecError:  # a trial step outside what the spec accepts: shrink the step
            return np.full(sw.size, np.inf)

    def jac(x):
        return sw[:, None] * prob.evaluate(x * p0)[2] * p0

    bnd = (lo / p0, hi / p0)
    sol = least_squares(fun, np.ones(p0.size), jac, bnd, max_nfev=max_evaluations, **LSQ_OPTIONS)
    p = sol.x * p0
    f, r, J = prob.evaluate(p)
    Js = sw[:, None] * J * p
    s, V = np.linalg.svd(Js, full_matrices=False)[1:]
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    if cond > warn_condition:
        warnings.warn(
            f"model updating: the Jacobian at the solution has condition number {cond:.2e}: "
            f"the fitted {', '.join(names)} are poorly determined (see the correlations)",
            stacklevel=2,
        )
    if sigma is None:  # a posteriori, from r.size - p.size degrees of freedom
        sigma = np.sqrt(np.sum(w * r**2) / (r.size - p.size)) if r.size > p.size else np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        cov = (V.T / s**2) @ V * sigma**2 * np.outer(p, p)  # diag(p) Cov(p / p_fit) diag(p)
        std = np.sqrt(np.diag(cov))
        corr = cov / np.outer(std, std)
    # on a bound: scipy's active_mask misses it (trf stays strictly inside), so compare
    atb = tuple(
        bool(a != 0 or np.isclose(v, l, rtol=AT_BOUND_RTOL) or np.isclose(v, h, rtol=AT_BOUND_RTOL))
        for a, v, l, h in zip(sol.active_mask, p, lo, hi)
    )
    if any(atb):
        on = [n for n, t in zip(names, atb) if t]
        warnings.warn(
            f"model updating: {', '.join(on)} ended on a bound: the fit is limited by the "
            "bounds there, not by the measurements (its standard deviation does not apply)",
            stacklevel=2,
        )
        std = np.where(atb, np.nan, std)
    m = meas.size
    a = (names, tuple(groups), p0.copy(), p, std, cov, corr, meas.copy(), f0, f, modes, r[m:])
    b = (J, float(sigma), cond, atb, int(sol.njev or 0), prob.evaluations, sol.status > 0)
    return UpdateResult(*a, *b, str(sol.message), prob.spec_at(p))
