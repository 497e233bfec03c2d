"""The numerical choices of an elastic model, as one frozen :class:`ModelOptions`: the beams'
mass model and the condensation (seed §4).

One vocabulary for them across the API:

* a model carries its choices as ``model.options`` (:class:`ModelOptions`), and
  :func:`~pkm_pin.elastic.model.build_model` takes them as ``options=``;
* a function with options of its own (a fit's ``options=FitOptions``) or that is not about
  one model (an optimisation, the energy sources, the near-singular test) takes them as
  ``model_options=``;
* an options record that builds models (:class:`~pkm_pin.sweep.workspace.MapOptions`,
  :class:`~pkm_pin.analysis.dynamics.DynamicsOptions`) holds the same two fields, ``mass``
  and ``condensation``, and gives them as ``.model_options`` (:class:`ModelChoices`);
* the one-call functions (``pkm_pin.modes``, ``deflection``, ``compliance``,
  ``elastic_model``) take the two keywords ``mass=`` and ``condensation=``; every object-level
  function that takes ``options=``/``model_options=`` accepts them too, as a shorthand for
  ``ModelOptions(mass=..., condensation=...)`` (:func:`resolve_model_options`: one of the two,
  not both).
"""

from __future__ import annotations

from dataclasses import dataclass

from pkm_pin.elastic.assembly import MASS_MODELS
from pkm_pin.elastic.condensation import CONDENSATIONS
from pkm_pin.errors import OptionError
from pkm_pin.options import check_choice

__all__ = ["ModelChoices", "ModelOptions", "resolve_model_options"]


@dataclass(frozen=True)
class ModelOptions:
    """The numerical choices of an elastic model.

    Attributes:
        mass: beam mass model: ``"consistent"`` (distributed beam mass) or ``"lumped"``
            (:data:`~pkm_pin.elastic.assembly.MASS_MODELS`).
        condensation: ``"cammarata"`` (condense joint coordinates and joint nodes, as the
            seed's cases a-c) or ``"none"`` (plain finite elements)
            (:data:`~pkm_pin.elastic.condensation.CONDENSATIONS`).

    Raises:
        OptionError: For a choice not in those lists (named ``mass`` or ``condensation``).
    """

    mass: str = "consistent"
    condensation: str = "cammarata"

    def __post_init__(self) -> None:
        check_choice("mass", self.mass, MASS_MODELS)
        check_choice("condensation", self.condensation, CONDENSATIONS)


class ModelChoices:
    """Base of an options record holding the fields ``mass`` and ``condensation`` (those of
    :class:`ModelOptions`): their checks and their :class:`ModelOptions`."""

    mass: str
    condensation: str

    @property
    def model_options(self) -> ModelOptions:
        """The record's :class:`ModelOptions` (checks its ``mass`` and ``condensation``).

        Raises:
            OptionError: For a choice out of its list.
        """
        return ModelOptions(self.mass, self.condensation)


#: the default choices (a ModelOptions is immutable: one instance serves every call)
DEFAULT_OPTIONS = ModelOptions()


def resolve_model_options(
    options: ModelOptions | None = None,
    *,
    mass: str | None = None,
    condensation: str | None = None,
    argument: str = "model_options",
) -> ModelOptions:
    """The model options of a call: ``options``, or those the keywords make (each keyword
    left None takes the :class:`ModelOptions` default).

    Args:
        options: the call's :class:`ModelOptions`, or None.
        mass, condensation: the shorthand keywords (None: not given).
        argument: the call's name of ``options`` in messages (``"options"`` in
            :func:`~pkm_pin.elastic.model.build_model`).

    Raises:
        OptionError: ``options`` that are not a ModelOptions, ``options`` and a keyword both
            given, or a choice out of its list.
    """
    keywords = {k: v for k, v in (("mass", mass), ("condensation", condensation)) if v is not None}
    if options is None:
        return ModelOptions(**keywords) if keywords else DEFAULT_OPTIONS
    if not isinstance(options, ModelOptions):
        raise OptionError(f"must be a ModelOptions, got {options!r}", argument=argument)
    if keywords:
        given = ", ".join(f"{k}={v!r}" for k, v in keywords.items())
        raise OptionError(
            f"and {given} both given: pass ModelOptions({given}) or the keywords, not both",
            argument=argument,
        )
    return options
