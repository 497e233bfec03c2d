"""The elastic response along a motion on a pose-dependent reduced basis
(``DynamicsOptions(reduction="modal")``, :func:`~pkm_pin.analysis.dynamics.elastic_response`).

* :mod:`~pkm_pin.analysis.reduced.basis`: Ritz bases, their transport between poses, one pose's
  operators on a basis, the motion's geometric path;
* :mod:`~pkm_pin.analysis.reduced.run`: the state of one run (the motion's fields, the window
  ends' models, bases and operators);
* :mod:`~pkm_pin.analysis.reduced.windows`: integrating window by window, and the coarse run of
  the error estimate;
* :mod:`~pkm_pin.analysis.reduced.response`: the driver (window ends, the estimate).
"""

from pkm_pin.analysis.reduced.response import ALIGN_COS, RICHARDSON, reduced_response

__all__ = ["ALIGN_COS", "RICHARDSON", "reduced_response"]
