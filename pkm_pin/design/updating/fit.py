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

Uncertainty, linearised at the solution: :mod:`~pkm_pin.design.updating.result`.

Identifiability: a singular value of ``W^1/2 J diag(p^0)`` at the start below ``rank_rtol``
times the largest is a combination of parameters that changes no residual (two mirror-image
legs of a symmetric machine): :class:`UnidentifiableError` names them, nothing is "fitted".
A condition number above ``warn_condition`` at the solution is a warning. These thresholds,
the default bounds, the tolerances and the evaluation budget are the fields of
:class:`~pkm_pin.design.updating.options.FitOptions` (``options=``); the keywords ``rank_rtol``,
``warn_condition`` and ``max_evaluations`` still set them, with a DeprecationWarning.
"""

from __future__ import annotations

import warnings

import numpy as np

from pkm_pin.design.sensitivity import deflection_sensitivity, frequency_sensitivity
from pkm_pin.design.updating.checks import (
    Measurements,
    check_bounds,
    check_identifiable,
    check_measurements,
    check_weights,
)
from pkm_pin.design.updating.options import (
    AT_BOUND_RTOL,
    BOUND_FACTOR,
    LSQ_OPTIONS,
    MAX_EVALUATIONS,
    RANK_RTOL,
    WARN_CONDITION,
    FitOptions,
    options_with_keywords,
)
from pkm_pin.design.updating.result import UpdateResult, at_bounds, linearised_spread
from pkm_pin.elastic.derivatives import resolved_joint
from pkm_pin.elastic.layout import Layout, build_layout
from pkm_pin.elastic.model import build_model, layout_loops
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.errors import OptionError, SpecError
from pkm_pin.spec.params import parameter_value, parse_path, with_parameter

__all__ = [
    "AT_BOUND_RTOL",
    "BOUND_FACTOR",
    "LSQ_OPTIONS",
    "MAX_EVALUATIONS",
    "RANK_RTOL",
    "WARN_CONDITION",
    "FitOptions",
    "UpdateResult",
    "fit_parameters",
]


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

    def __init__(self, robot, loops, spec, groups, data: Measurements, q, model_options):
        self.robot, self.loops, self.spec, self.groups = robot, loops, spec, groups
        self.measured, self.modes = data.frequencies_hz, data.modes
        self.deflections, self.q, self.model_options = data.deflections, q, model_options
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
        model = build_model(lay, self.q, options=self.model_options)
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
    mass: str | None = None,
    condensation: str | None = None,
    model_options: ModelOptions | None = None,
    options: FitOptions | None = None,
    **deprecated,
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
            ``[p0 / bound_factor, p0 * bound_factor]`` (``options``).
        modes: (m,) the elastic modes (1-based) the measurements are; default ``1 .. m``.
        sigma: standard deviation of unit weight of the relative residuals (e.g. 0.01 for
            1 % frequency errors with unit weights); default the a posteriori estimate.
        mass, condensation: shorthand for ``model_options`` (not with it).
        model_options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` of the
            models; default ``ModelOptions()``.
        options: the numerical choices (:class:`~pkm_pin.design.updating.options.FitOptions`:
            rank-deficiency and warning thresholds, default bounds, tolerances, budget of
            model evaluations); default ``FitOptions()``.
        **deprecated: ``rank_rtol``, ``warn_condition``, ``max_evaluations``: the FitOptions
            fields of those names (a DeprecationWarning; they override ``options``).

    Returns:
        The :class:`UpdateResult` (values in SI units of each parameter).

    Raises:
        UnidentifiableError: A rank-deficient Jacobian at the start (names the parameters).
        OptionError: Bad measurements, weights, bounds or tied paths. SpecError,
            UnknownNameError: For a parameter path (as the sensitivity module).
    """
    opts = options_with_keywords(options, deprecated, "fit_parameters")
    model_opts = resolve_model_options(model_options, mass=mass, condensation=condensation)
    loops = layout_loops(robot) if isinstance(robot, Layout) else None
    if isinstance(robot, Layout):
        robot, spec = robot.robot, robot.spec if spec is None else spec
    groups = _groups(params)
    names = tuple(",".join(g) for g in groups)
    data = check_measurements(measured_hz, modes, sigma, deflections)
    prob = _Problem(robot, loops, spec, groups, data, q, model_opts)
    p0, (lo, hi) = prob.p0, check_bounds(bounds, names, prob.p0, opts.bound_factor)
    f0, r0, J0 = prob.evaluate(p0)
    w = check_weights(weights, r0.size)
    sw = np.sqrt(w)
    check_identifiable(sw[:, None] * J0 * p0, names, opts.rank_rtol)
    sol = _least_squares(prob, sw, lo, hi, opts)
    p = sol.x * p0
    f, r, J = prob.evaluate(p)
    spread = linearised_spread(sw[:, None] * J * p, p, np.sum(w * r**2), r.size, sigma)
    _warn_condition(spread.condition, names, opts.warn_condition)
    atb = at_bounds(sol.active_mask, p, lo, hi, opts.at_bound_rtol)
    std = spread.std
    if any(atb):
        _warn_at_bounds(atb, names)
        std = np.where(atb, np.nan, std)
    m = data.frequencies_hz.size
    return UpdateResult(
        parameters=names,
        paths=tuple(groups),
        initial=p0.copy(),
        values=p,
        std=std,
        covariance=spread.covariance,
        correlation=spread.correlation,
        measured_hz=data.frequencies_hz.copy(),
        initial_hz=f0,
        model_hz=f,
        modes=data.modes,
        deflection_residuals=r[m:],
        jacobian=J,
        sigma=float(spread.sigma),
        condition=spread.condition,
        at_bound=atb,
        iterations=int(sol.njev or 0),
        evaluations=prob.evaluations,
        converged=sol.status > 0,
        message=str(sol.message),
        spec=prob.spec_at(p),
    )


def _least_squares(prob: _Problem, sw, lo, hi, opts: FitOptions):
    """scipy's trust-region reflective least squares on the weighted residuals ``sw r`` in the
    scaled unknowns ``x = p / p0`` within ``[lo, hi] / p0``; a trial the spec refuses is
    infinite residuals (the trust region shrinks)."""
    from scipy.optimize import least_squares

    p0 = prob.p0

    def fun(x):
        try:
            return sw * prob.evaluate(x * p0)[1]
        except SpecError:  # a trial step outside what the spec accepts: shrink the step
            return np.full(sw.size, np.inf)

    def jac(x):
        return sw[:, None] * prob.evaluate(x * p0)[2] * p0

    x0, bnd = np.ones(p0.size), (lo / p0, hi / p0)
    lsq = opts.least_squares_options()
    return least_squares(fun, x0, jac, bnd, max_nfev=opts.max_evaluations, **lsq)


def _warn_at_bounds(atb, names) -> None:
    on = [n for n, t in zip(names, atb) if t]
    warnings.warn(
        f"model updating: {', '.join(on)} ended on a bound: the fit is limited by the "
        "bounds there, not by the measurements (its standard deviation does not apply)",
        stacklevel=3,
    )


def _warn_condition(cond: float, names, warn_condition: float) -> None:
    if cond > warn_condition:
        warnings.warn(
            f"model updating: the Jacobian at the solution has condition number {cond:.2e}: "
            f"the fitted {', '.join(names)} are poorly determined (see the correlations)",
            stacklevel=3,
        )
