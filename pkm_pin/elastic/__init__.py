"""The elastic layer (seed §3-5): beams, layout (once per robot and spec), structure at q,
assembly of K and M, elimination of the joint constraints ``x = T z``, condensation, and the
:class:`ElasticModel` at one pose.

Data flow: :func:`build_layout` (topology, :mod:`~pkm_pin.elastic.layout`) ->
:func:`~pkm_pin.elastic.structure.place` (geometry at q) ->
:func:`~pkm_pin.elastic.assembly.raw_matrices` -> :func:`~pkm_pin.elastic.elimination.eliminate`
-> :func:`~pkm_pin.elastic.condensation.condense`, all run by :func:`build_model`; what every
pose of one layout shares is kept in :class:`~pkm_pin.elastic.plans.LayoutPlans`.
"""

from pkm_pin.elastic.layout import Body, Layout, build_layout
from pkm_pin.elastic.model import ElasticModel, build_model
from pkm_pin.elastic.model_options import ModelOptions
from pkm_pin.elastic.plans import LayoutPlans
from pkm_pin.elastic.structure import Structure, place

__all__ = [
    "Body",
    "ElasticModel",
    "Layout",
    "LayoutPlans",
    "ModelOptions",
    "Structure",
    "build_layout",
    "build_model",
    "place",
]
