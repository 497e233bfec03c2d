"""Model updating: fit spec parameters to measured natural frequencies (and static
deflections).

:mod:`~pkm_pin.design.updating.fit` (:func:`fit_parameters`, re-exported here) checks its
inputs with :mod:`~pkm_pin.design.updating.checks`, takes its numerical choices as a
:class:`~pkm_pin.design.updating.options.FitOptions` and returns an
:class:`~pkm_pin.design.updating.result.UpdateResult`.
"""

from pkm_pin.design.updating.fit import *  # noqa: F403  (the fit, re-exported)
from pkm_pin.design.updating.fit import __all__  # noqa: F401
