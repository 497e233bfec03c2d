"""Design on top of the analyses: analytic sensitivities, optimisation and model updating.

:mod:`~pkm_pin.design.sensitivity` (derivatives of frequencies, deflections, compliance with
respect to spec parameters) -> :mod:`~pkm_pin.design.problem` (varied parameters, objective,
constraints) -> :mod:`~pkm_pin.design.optimize`; :mod:`~pkm_pin.design.updating` fits
parameters to measured frequencies, with the numerical choices of
:mod:`~pkm_pin.design.updating.options`, after the checks of
:mod:`~pkm_pin.design.updating.checks`, into the result of :mod:`~pkm_pin.design.updating.result`.
"""
