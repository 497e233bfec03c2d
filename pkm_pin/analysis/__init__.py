"""What comes out of an elastic model: modes, static deflections and compliance, maps of the
first frequency over the workspace (serial, multi-process or Dask sweeps), and plots."""

from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.statics import Deflection, compliance, static_deflection
from pkm_pin.analysis.sweep import frequency_map
from pkm_pin.analysis.workspace import FrequencyMap, MapOptions

__all__ = [
    "Deflection",
    "FrequencyMap",
    "MapOptions",
    "Modes",
    "compliance",
    "compute_modes",
    "frequency_map",
    "static_deflection",
]
