"""The result of a model-updating fit (:func:`~pkm_pin.design.updating.fit_parameters`): the
:class:`UpdateResult` record, the linearised uncertainty at the solution and which fitted values
sit on their bounds.

Uncertainty, linearised at the solution (independent errors of variances ``sigma^2 / w_i``)::

    Cov(p) = sigma^2 (J^T W J)^-1,   sigma^2 = r^T W r / (m - n)  (a posteriori, or given)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Spread", "UpdateResult", "at_bounds", "linearised_spread"]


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


@dataclass(frozen=True, eq=False)
class Spread:
    """The linearised uncertainty of a fit (:mod:`pkm_pin.design.updating`).

    Attributes:
        sigma: The standard deviation of unit weight (dimensionless; NaN: not estimable).
        condition: Condition number of the scaled Jacobian ``W^1/2 J diag(p)``.
        covariance: (n, n) Cov(p) (SI units of the parameters, squared).
        std: (n,) standard deviations; correlation: (n, n) (dimensionless).
    """

    sigma: float
    condition: float
    covariance: np.ndarray
    std: np.ndarray
    correlation: np.ndarray


def linearised_spread(Js, p, weighted_sq: float, rows: int, sigma) -> Spread:
    """From ``Js = W^1/2 J diag(p)`` at the solution ``p`` and ``r^T W r`` of ``rows``
    residuals; ``sigma`` None: a posteriori, from ``rows - n`` degrees of freedom."""
    s, V = np.linalg.svd(Js, full_matrices=False)[1:]
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    if sigma is None:  # a posteriori, from r.size - p.size degrees of freedom
        sigma = np.sqrt(weighted_sq / (rows - p.size)) if rows > p.size else np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        cov = (V.T / s**2) @ V * sigma**2 * np.outer(p, p)  # diag(p) Cov(p / p_fit) diag(p)
        std = np.sqrt(np.diag(cov))
        corr = cov / np.outer(std, std)
    return Spread(sigma, cond, cov, std, corr)


def at_bounds(active, p, lo, hi, rtol: float) -> tuple:
    """Whether each fitted value sits on a bound: scipy's active_mask misses it (trf stays
    strictly inside), so compare within ``rtol``."""
    return tuple(
        bool(a != 0 or np.isclose(v, l, rtol=rtol) or np.isclose(v, h, rtol=rtol))
        for a, v, l, h in zip(active, p, lo, hi)
    )
