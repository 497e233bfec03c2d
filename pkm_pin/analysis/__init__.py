"""Analyses of one elastic model: modes, static deflections and compliance, frequency
responses, the elastic response along a motion, and where the energy lives.

Maps over the workspace are :mod:`pkm_pin.sweep`, design sensitivities, optimisation and
model updating :mod:`pkm_pin.design`, plots and exports :mod:`pkm_pin.output`; their public
names stay reachable here too."""

import importlib

# eager: what every model command uses
from pkm_pin.analysis.frequency_response import FRF, cross_compliance, frf
from pkm_pin.analysis.modal import Modes, compute_modes
from pkm_pin.analysis.statics import Deflection, cartesian_compliance, static_deflection
from pkm_pin.deprecation import module_aliases

#: the other public names -> their module, imported on first access (PEP 562): the sweep
#: machinery (processes, Dask), the dynamics and the sensitivities load only where they are used
_LAZY = {
    "DynamicsOptions": "pkm_pin.analysis.dynamics",
    "elastic_response": "pkm_pin.analysis.dynamics",
    "Response": "pkm_pin.analysis.response",
    "compliance_sensitivity": "pkm_pin.design.sensitivity",
    "deflection_sensitivity": "pkm_pin.design.sensitivity",
    "frequency_sensitivity": "pkm_pin.design.sensitivity",
    "compliance_sources": "pkm_pin.analysis.energy",
    "deflection_energy": "pkm_pin.analysis.energy",
    "mode_energy": "pkm_pin.analysis.energy",
    "frequency_map": "pkm_pin.sweep.run",
    "FrequencyMap": "pkm_pin.sweep.workspace",
    "MapOptions": "pkm_pin.sweep.workspace",
}


def _lazy(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


#: the lazy names, and the deprecated ones (``compliance``: :func:`cartesian_compliance`)
__getattr__ = module_aliases(__name__, {"compliance": "cartesian_compliance"}, fallback=_lazy)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "FRF",
    "Deflection",
    "DynamicsOptions",
    "FrequencyMap",
    "MapOptions",
    "Modes",
    "Response",
    "cartesian_compliance",
    "compliance_sensitivity",
    "compliance_sources",
    "compute_modes",
    "cross_compliance",
    "deflection_energy",
    "deflection_sensitivity",
    "elastic_response",
    "frequency_map",
    "frequency_sensitivity",
    "frf",
    "mode_energy",
    "static_deflection",
]
