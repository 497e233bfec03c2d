"""The numerical choices of a model-updating fit (:func:`~pkm_pin.design.updating.fit_parameters`):
thresholds, default bounds, the least-squares tolerances and the evaluation budget, as one
frozen :class:`FitOptions`; and the deprecated keywords that set them one at a time.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

from pkm_pin.errors import OptionError
from pkm_pin.options import check_count, check_positive, check_ratio

__all__ = [
    "AT_BOUND_RTOL",
    "BOUND_FACTOR",
    "DEPRECATED_KEYWORDS",
    "LSQ_OPTIONS",
    "MAX_EVALUATIONS",
    "RANK_RTOL",
    "WARN_CONDITION",
    "FitOptions",
    "options_with_keywords",
]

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
#: the keywords of fit_parameters that FitOptions replaces (accepted, with a DeprecationWarning)
DEPRECATED_KEYWORDS = ("rank_rtol", "warn_condition", "max_evaluations")


@dataclass(frozen=True)
class FitOptions:
    """The numerical choices of a fit (defaults: the module constants).

    Attributes:
        rank_rtol: A singular value of the scaled start Jacobian at most this times the
            largest is a rank deficiency: the fit is refused (dimensionless, in [0, 1)).
        warn_condition: A condition number of the scaled Jacobian at the solution above this
            is a warning (dimensionless, > 0).
        max_evaluations: Budget of model evaluations of the least squares (>= 1).
        bound_factor: Default bounds ``[p0 / bound_factor, p0 * bound_factor]`` (> 0).
        at_bound_rtol: A fitted value within this relative distance of a bound sits on it
            (in [0, 1)).
        xtol, ftol, gtol: Tolerances of ``scipy.optimize.least_squares`` (trust-region
            reflective) on the scaled unknowns, the cost and the gradient (in [0, 1)).

    Raises:
        OptionError: For a value out of range (named ``FitOptions.<field>``).
    """

    rank_rtol: float = RANK_RTOL
    warn_condition: float = WARN_CONDITION
    max_evaluations: int = MAX_EVALUATIONS
    bound_factor: float = BOUND_FACTOR
    at_bound_rtol: float = AT_BOUND_RTOL
    xtol: float = LSQ_OPTIONS["xtol"]
    ftol: float = LSQ_OPTIONS["ftol"]
    gtol: float = LSQ_OPTIONS["gtol"]

    def __post_init__(self) -> None:
        checks = {"max_evaluations": check_count}
        checks.update(dict.fromkeys(("warn_condition", "bound_factor"), check_positive))
        for f in dataclasses.fields(self):
            check = checks.get(f.name, check_ratio)
            object.__setattr__(self, f.name, check(f"FitOptions.{f.name}", getattr(self, f.name)))

    def least_squares_options(self) -> dict:
        """The keyword arguments of ``scipy.optimize.least_squares``."""
        lsq = {"method": LSQ_OPTIONS["method"], "x_scale": LSQ_OPTIONS["x_scale"]}
        return {**lsq, "xtol": self.xtol, "ftol": self.ftol, "gtol": self.gtol}


def options_with_keywords(options: FitOptions | None, keywords: dict, function: str) -> FitOptions:
    """The options of a call: ``options`` (default :class:`FitOptions`) with the deprecated
    ``keywords`` (:data:`DEPRECATED_KEYWORDS`) set on it, with a DeprecationWarning.

    Raises:
        TypeError: For a keyword ``function`` does not take (as Python would).
        OptionError: For ``options`` that are not a FitOptions, or a value out of range.
    """
    unknown = [k for k in keywords if k not in DEPRECATED_KEYWORDS]
    if unknown:
        raise TypeError(f"{function}() got an unexpected keyword argument {unknown[0]!r}")
    if options is None:
        options = FitOptions()
    elif not isinstance(options, FitOptions):
        raise OptionError(f"options must be a FitOptions, got {options!r}")
    if keywords:
        given = ", ".join(f"{k}={v!r}" for k, v in keywords.items())
        warnings.warn(
            f"{function}: the keyword(s) {', '.join(keywords)} are deprecated: pass "
            f"options=FitOptions({given}) (pkm_pin.design.updating.options) instead",
            DeprecationWarning,
            stacklevel=3,
        )
        options = dataclasses.replace(options, **keywords)
    return options
