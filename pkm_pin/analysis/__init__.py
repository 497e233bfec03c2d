"""What comes out of an elastic model: modes, static deflections and compliance, frequency
responses, the elastic response along a motion, maps of the first frequency over the workspace
(serial, multi-process or Dask sweeps), and plots."""

from pkm_pin.analysis.dynamics import DynamicsOptions, elastic_response
from pkm_pin.analysis.frf import FRF, cross_compliance, frf
from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.response import Response
from pkm_pin.analysis.statics import Deflection, compliance, static_deflection
from pkm_pin.analysis.sweep import frequency_map
from pkm_pin.analysis.workspace import FrequencyMap, MapOptions

__all__ = [
    "FRF",
    "Deflection",
    "DynamicsOptions",
    "FrequencyMap",
    "MapOptions",
    "Modes",
    "Response",
    "compliance",
    "compute_modes",
    "cross_compliance",
    "elastic_response",
    "frequency_map",
    "frf",
    "static_deflection",
]
