"""Design optimisation of an elastic spec with the analytic gradients.

The problem (texts of :mod:`pkm_pin.design.problem`)::

    minimise   s_o * J(p) / |J(p0)|                 J = mass, -fK or a compliance entry
    subject to g_c,i(p) = +-(r_c(p, q_i) - b_c) / |b_c| >= 0    every constraint c, pose q_i
               p = lo + x (hi - lo),  0 <= x <= 1                the --vary ranges

The optimiser works on the scaled ``x`` (every parameter in [0, 1]) with the objective scaled
to 1 at the start and each constraint to its bound, so that one tolerance suits them all.
Gradients are analytic (:mod:`pkm_pin.design.sensitivity`, the mass's from
:func:`~pkm_pin.design.problem.mass_gradient`) through ``dJ/dx = dJ/dp (hi - lo)``. Each new
design rebuilds the layout (its sections change), one model per pose.

Methods: scipy's ``SLSQP`` (default; active constraints hold to round-off at its optimum) or
``trust-constr`` (BFGS Hessians; its interior-point stop can come early when as many
constraints are active as parameters are varied: a one-parameter problem with an active
bound ends ~1e-4 relative inside it, measured on the tube cantilever). At the end the KKT
residual is measured in the scaled problem: ``|grad J - sum_a lambda_a grad g_a|`` over the
active constraints and bounds (margin below :data:`ACTIVE_TOL`), with ``lambda >= 0`` from a
non-negative least-squares fit; it is small (relative to ``|grad J| ~ 1``) at a local optimum.
A design whose worst margin is below ``-FEASIBILITY_TOL`` is infeasible: the result says so
and names the constraints it violates.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from pkm_pin.design.problem import (
    Progress,
    check_parameters,
    evaluate,
    initial_values,
    parse_constraint,
    parse_objective,
    parse_vary,
)
from pkm_pin.design.verdict import KKT_TOL, design_verdict
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.errors import OptionError
from pkm_pin.options import check_choice, check_count, check_positive, configurations

METHODS = ("SLSQP", "trust-constr")
#: scaled margin (fraction of the bound) below which a constraint counts as violated
FEASIBILITY_TOL = 1e-6
#: scaled margin (or distance of x to a bound) below which a constraint counts as active
ACTIVE_TOL = 1e-5


@dataclass(frozen=True)
class OptimizationResult:
    """The optimised design.

    Attributes:
        parameters: the varied paths; lower, upper: (P,) their bounds; initial, values: (P,)
            their start and optimised values (SI units of each parameter).
        objective: its text (``mass``, ``-f1`` ...); objective_value, initial_objective: the
            quantity (kg, Hz, m/N ...; for ``-fK`` the frequency itself); objective_gradient:
            (P,) its derivatives (unit per unit of each parameter).
        constraints: the constraint texts; constraint_values: (n_c, n_poses) their quantities
            at the optimum (Hz, m/N, kg); margins: (n_c, n_poses) scaled margins (>= 0: holds);
            constraint_gradients: (n_c, n_poses, P) the quantities' derivatives.
        frequencies_hz: (n_poses, k) the lowest frequencies at the optimum; mass: its mass (kg).
        kkt_residual: the scaled problem's KKT residual (module docstring).
        feasible: all constraints hold (margins >= -FEASIBILITY_TOL).
        success: the final design is an optimum: feasible, KKT residual <= :data:`KKT_TOL`
            (whatever the optimiser's own message says).
        verdict: that one verdict in words (optimum, not an optimum, or infeasible: why).
        message: the optimiser's own message, or the violated constraints.
        method, iterations, evaluations: scipy method, its iterations, designs built.
        spec: the optimised ElasticSpec.
        history: one dict per iteration (0: the start): ``iteration``, ``values`` (SI),
            ``objective`` (its unit), ``constraints`` (n_c x n_poses values), ``margins``,
            ``max_violation``, ``objective_gradient_norm`` and ``constraint_gradient_norms``
            (of the scaled problem), ``evaluations`` (designs built so far).
    """

    parameters: tuple
    lower: np.ndarray
    upper: np.ndarray
    initial: np.ndarray
    values: np.ndarray
    objective: str
    objective_value: float
    initial_objective: float
    objective_gradient: np.ndarray
    constraints: tuple
    constraint_values: np.ndarray
    margins: np.ndarray
    constraint_gradients: np.ndarray
    frequencies_hz: np.ndarray
    mass: float
    kkt_residual: float
    feasible: bool
    success: bool
    verdict: str
    message: str
    method: str
    iterations: int
    evaluations: int
    spec: object
    history: tuple

    def to_dict(self) -> dict:
        """JSON-ready fields (arrays as lists; the spec left out: write it with dump_spec)."""
        out = {}
        for k, v in self.__dict__.items():
            if k == "spec":
                continue
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        out["parameters"], out["constraints"] = list(self.parameters), list(self.constraints)
        out["history"] = list(self.history)
        return out


class _Problem:
    """The scaled problem: objective, constraints and their Jacobians at x, one design
    evaluation per distinct x (cached)."""

    def __init__(self, layout, vary, objective, constraints, poses, options):
        self.layout, self.vary, self.poses, self.options = layout, vary, poses, options
        self.paths = [v.path for v in vary]
        self.lo = np.array([v.lower for v in vary])
        self.span = np.array([v.upper for v in vary]) - self.lo
        self.obj, self.sign = objective
        self.cons = constraints
        qs = [self.obj] + [c.quantity for c in constraints]
        self.count = max([q.mode for q in qs if q.kind == "frequency"], default=0)
        self.frames = tuple(dict.fromkeys(q.frame for q in qs if q.kind == "compliance"))
        self.cache: dict = {}
        self.scale = 1.0

    def point(self, x):
        key = tuple(np.asarray(x, float).round(15))
        d = self.cache.get(key)
        if d is None:
            p = self.lo + np.clip(np.asarray(x, float), 0.0, 1.0) * self.span
            extra = 2 if self.count else 0  # two more frequencies reported, for context
            d = evaluate(
                self.layout,
                self.paths,
                p,
                self.poses,
                count=self.count + extra,
                frames=self.frames,
                model_options=self.options,
            )
            if d.frequencies_hz.shape[1] < self.count:
                raise OptionError(
                    f"the model has {d.frequencies_hz.shape[1]} modes; the problem needs "
                    f"f{self.count}"
                )
            self.cache[key] = d
        return d

    def fun(self, x) -> float:
        return self.sign * self.point(x).value(self.obj) / self.scale

    def jac(self, x) -> np.ndarray:
        return self.sign * self.point(x).gradient(self.obj) * self.span / self.scale

    def g(self, x) -> np.ndarray:
        d = self.point(x)
        n = len(self.poses)
        return np.array([c.margin(d.value(c.quantity, i)) for c in self.cons for i in range(n)])

    def gjac(self, x) -> np.ndarray:
        d = self.point(x)
        rows = [
            c.margin_gradient(d.gradient(c.quantity, i)) * self.span
            for c in self.cons
            for i in range(len(self.poses))
        ]
        return np.array(rows).reshape(-1, len(self.paths))

    def kkt(self, x) -> float:
        """KKT residual of the scaled problem at x (module docstring)."""
        from scipy.optimize import nnls

        grad = self.jac(x)
        cols = []
        if self.cons:
            g, A = self.g(x), self.gjac(x)
            cols += [A[i] for i in np.flatnonzero(g <= ACTIVE_TOL)]
        eye = np.eye(len(x))
        cols += [eye[j] for j in np.flatnonzero(x <= ACTIVE_TOL)]
        cols += [-eye[j] for j in np.flatnonzero(x >= 1 - ACTIVE_TOL)]
        if not cols:
            return float(np.linalg.norm(grad))
        return float(nnls(np.array(cols).T, grad)[1])

    def record(self, k, x) -> dict:
        d = self.point(x)
        entry = {
            "iteration": k,
            "values": d.values.tolist(),
            "objective": d.value(self.obj),
            "objective_gradient_norm": float(np.linalg.norm(self.jac(x))),
            "evaluations": len(self.cache),
        }
        if self.cons:
            n = len(self.poses)
            g, A = self.g(x), self.gjac(x)
            entry["constraints"] = [[d.value(c.quantity, i) for i in range(n)] for c in self.cons]
            entry["margins"] = g.reshape(len(self.cons), n).tolist()
            entry["max_violation"] = float(max(0.0, -g.min()))
            entry["constraint_gradient_norms"] = np.linalg.norm(A, axis=1).tolist()
        return entry


def optimize(
    layout,
    vary,
    *,
    minimize: str = "mass",
    subject_to=(),
    poses=None,
    method: str = "SLSQP",
    model_options: ModelOptions | None = None,
    mass: str | None = None,
    condensation: str | None = None,
    maxiter: int = 200,
    tol: float = 1e-10,
    progress: bool = False,
) -> OptimizationResult:
    """Optimise spec parameters within their ranges (module docstring).

    Args:
        layout: the starting design (robot and spec, :func:`~pkm_pin.build_layout`); the
            start point is each parameter's spec value, clipped into its range.
        vary: ``"PATH=LOW..HIGH"`` texts, :class:`~pkm_pin.design.problem.Vary` or
            ``(path, low, high)`` (SI units of each parameter).
        minimize: ``"mass"`` (kg), ``"-fK"`` (maximise the K-th frequency, Hz) or
            ``"compliance(FRAME).C"`` (one pose only for the last two).
        subject_to: constraint texts (``"f1>=30"``, ``"compliance(tool0).z<=1e-6"``,
            ``"mass<=12"``), each imposed at every pose.
        poses: None (reference posture), one configuration or several (pinocchio ``nq``).
        method: ``"SLSQP"`` or ``"trust-constr"``.
        model_options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` of the
            design's models; default ``ModelOptions()``.
        mass, condensation: shorthand for ``model_options`` (not with it).
        maxiter: iteration limit. tol: the optimiser's tolerance (``ftol`` of SLSQP,
            ``gtol``/``xtol`` of trust-constr) in the scaled problem.
        progress: show a progress bar (tqdm if installed, else a line per iteration).

    Returns:
        The :class:`OptimizationResult` (``feasible`` False, with the violated constraints
        in ``message``, when no design in the ranges meets them).

    Raises:
        UnknownNameError: A parameter path of no parameter of the layout (valid ones listed).
        OptionError: An unparseable range, objective or constraint; an empty or inverted
            range; a pose-dependent objective with several poses.
        SpecError: A range end the spec refuses (a tube thickness beyond half its diameter).
    """
    from scipy.optimize import BFGS, Bounds, NonlinearConstraint
    from scipy.optimize import minimize as scipy_minimize

    check_choice("method", method, METHODS)
    check_count("maxiter", maxiter)
    check_positive("tol", tol)
    vary = [parse_vary(v) for v in ([vary] if isinstance(vary, str) else vary)]
    objective = parse_objective(minimize)
    cons = [
        parse_constraint(c) for c in ([subject_to] if isinstance(subject_to, str) else subject_to)
    ]
    poses = configurations(poses)
    if objective[0].kind != "mass" and len(poses) > 1:
        raise OptionError(
            f"{minimize}: a frequency or compliance objective takes one pose; with "
            "several poses minimise mass subject to constraints at every pose",
            argument="minimize",
        )
    check_parameters(layout, vary)
    opts = resolve_model_options(model_options, mass=mass, condensation=condensation)
    prob = _Problem(layout, vary, objective, cons, poses, opts)
    p0 = np.clip(initial_values(layout, vary), prob.lo, prob.lo + prob.span)
    x0 = (p0 - prob.lo) / prob.span
    start = prob.point(x0)
    if objective[0].kind == "mass" and not np.any(start.gradient(prob.obj)):
        raise OptionError(
            f"mass: the mass does not depend on {[v.path for v in vary]} (a "
            'stiffness never changes it; links with mass = "urdf" keep their URDF mass '
            'whatever their section): vary sections of links with mass = "material", or '
            "minimise something else",
            argument="minimize",
        )
    j0 = start.value(prob.obj)
    prob.scale = abs(j0) if j0 != 0 else 1.0
    history = [prob.record(0, x0)]
    bar = Progress(progress, maxiter)
    bar.update(history[0], minimize)

    def callback(*args):
        x = getattr(args[0], "x", args[0])
        history.append(prob.record(len(history), np.asarray(x, float)))
        bar.update(history[-1], minimize)

    try:
        with warnings.catch_warnings():
            if method == "SLSQP":
                constraints = [{"type": "ineq", "fun": prob.g, "jac": prob.gjac}] if cons else []
                res = scipy_minimize(
                    prob.fun,
                    x0,
                    jac=prob.jac,
                    method="SLSQP",
                    bounds=Bounds(0.0, 1.0),
                    constraints=constraints,
                    callback=callback,
                    options={"maxiter": maxiter, "ftol": tol},
                )
            else:  # BFGS says when a step leaves a (linear) constraint's gradient unchanged
                warnings.filterwarnings("ignore", "delta_grad == 0.0", UserWarning)
                nl = [NonlinearConstraint(prob.g, 0.0, np.inf, jac=prob.gjac, hess=BFGS())]
                res = scipy_minimize(
                    prob.fun,
                    x0,
                    jac=prob.jac,
                    hess=BFGS(),
                    method="trust-constr",
                    bounds=Bounds(0.0, 1.0),
                    constraints=nl if cons else [],
                    callback=callback,
                    options={"maxiter": maxiter, "gtol": tol, "xtol": tol, "barrier_tol": tol},
                )
    finally:
        bar.close()
    x = np.clip(np.asarray(res.x, float), 0.0, 1.0)
    return _result(prob, x, res, start, history, method, minimize)


def _result(prob, x, res, start, history, method, minimize) -> OptimizationResult:
    d = prob.point(x)
    n = len(prob.poses)
    g = prob.g(x) if prob.cons else np.zeros(0)
    feasible = bool(g.size == 0 or g.min() >= -FEASIBILITY_TOL)
    message = str(res.message)
    if not feasible:
        bad = []
        for ci, c in enumerate(prob.cons):
            for i in range(n):
                if g[ci * n + i] < -FEASIBILITY_TOL:
                    at = f" at pose {i + 1}" if n > 1 else ""
                    bad.append(f"{c.text}{at} is {d.value(c.quantity, i):.6g} {c.quantity.unit}")
        message = (
            "no feasible design found in the varied ranges: "
            + "; ".join(bad)
            + f" at the final design ({method}: {res.message})"
        )
    kkt = prob.kkt(x)
    optimum, verdict = design_verdict(feasible, kkt, KKT_TOL)
    texts = tuple(c.text for c in prob.cons)
    values = np.array([[d.value(c.quantity, i) for i in range(n)] for c in prob.cons])
    out = OptimizationResult(
        parameters=tuple(prob.paths),
        lower=prob.lo.copy(),
        upper=prob.lo + prob.span,
        initial=start.values.copy(),
        values=d.values.copy(),
        objective=minimize,
        objective_value=d.value(prob.obj),
        initial_objective=start.value(prob.obj),
        objective_gradient=np.asarray(d.gradient(prob.obj), float).copy(),
        constraints=texts,
        constraint_values=values.reshape(len(texts), n),
        margins=g.reshape(len(texts), n),
        constraint_gradients=np.array(
            [[d.gradient(c.quantity, i) for i in range(n)] for c in prob.cons]
        ).reshape(len(texts), n, len(prob.paths)),
        frequencies_hz=d.frequencies_hz.copy(),
        mass=d.mass,
        kkt_residual=kkt,
        feasible=feasible,
        success=optimum,
        verdict=verdict,
        message=message,
        method=method,
        iterations=int(getattr(res, "nit", len(history) - 1)),
        evaluations=len(prob.cache),
        spec=d.spec,
        history=tuple(history),
    )
    for v in out.__dict__.values():
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    return out
