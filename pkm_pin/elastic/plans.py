"""Per-layout numerical plans: what every pose of one layout shares, decided once.

A :class:`~pkm_pin.elastic.layout.Layout` is topology; a pose (``Structure(q)``) only changes
numbers. What the per-pose pipeline can decide from the topology alone is kept here, each
under its own name:

================== ============================================ ===============================
field              what                                         built by
================== ============================================ ===============================
``local_geometry`` element axes and lengths in their joint      :mod:`~pkm_pin.elastic.structure`
                   frames, and those joints (per layout)
``local_matrices`` local element K and M per mass model          :mod:`~pkm_pin.elastic.assembly`
``scatter``        the slot in K or M of every value of a pose,  :mod:`~pkm_pin.elastic.scatter`
                   per DOF numbering (dense or sparse)
``columns``        column of ``z`` of each raw DOF of the tree   :mod:`~pkm_pin.elastic.elimination`
``split``          which slave rows fold, vanish or stay         :mod:`~pkm_pin.elastic.elimination`
``twists``         where each column of the joint matrices H     ``elastic/joints/twists.py``
                   comes from
``condensed``      raw DOFs the cammarata condensation takes     :mod:`~pkm_pin.elastic.model`
``derivatives``    ``dK/dp``, ``dM/dp`` element by element, per  :mod:`~pkm_pin.elastic.derivatives`
                   parameter path
``bases``          local element bases of the derivative forms,  ``elastic/derivative_forms.py``
                   per mass model
``paths``          the path of pieces from a clamped node to a   ``analysis/second_order.py``
                   frame's node, per node
================== ============================================ ===============================

Each field is built by its owner on first use, under a lock, so that several threads
building models of one layout share one plan. A ``pin.Data`` is scratch, not a plan: each
thread gets its own (:meth:`LayoutPlans.data`, through the package's one idiom for scratch
Data, :class:`~pkm_pin.scratch.ScratchData`), never the kinematics' one.
"""

from __future__ import annotations

from typing import Any

from pkm_pin.plan_base import Plans

__all__ = ["LayoutPlans"]


class LayoutPlans(Plans):
    """The plans of one layout (see the module table); built once each, thread-safe.

    Attributes:
        local_geometry: the :class:`~pkm_pin.elastic.structure.LocalGeometry` (element axes
            and lengths in their joint frames, and those joints), or None until built.
        local_matrices: mass model -> (n_el, 3, 96) local K and M arranged for
            :func:`~pkm_pin.elastic.beam.rotate_stacked`, read-only.
        scatter: (dense, DOF numbering) -> :class:`~pkm_pin.elastic.scatter.ScatterPlan`.
        columns: ``(z_of_raw, n_z)`` of the tree elimination, or None until built.
        split: the :class:`~pkm_pin.elastic.elimination.SplitPlan`, or None until built.
        twists: the :class:`~pkm_pin.elastic.joints.twists.TwistPlan`, or None until built.
        condensed: raw DOFs of the coordinates the cammarata condensation takes, or None.
        derivatives: parameter path -> :class:`~pkm_pin.elastic.derivatives.RawDerivative`.
        bases: mass model -> local ``(BK, BM)`` bases of the derivative forms.
        paths: node -> the steps from a clamped node to it (second-order deviations).
    """

    __slots__ = (
        "local_geometry",
        "local_matrices",
        "scatter",
        "columns",
        "split",
        "twists",
        "condensed",
        "derivatives",
        "bases",
        "paths",
    )

    def __init__(self) -> None:
        super().__init__()
        self.local_geometry = None
        self.local_matrices: dict[str, Any] = {}
        self.scatter: dict[Any, Any] = {}
        self.columns = None
        self.split = None
        self.twists = None
        self.condensed = None
        self.derivatives: dict[str, Any] = {}
        self.bases: dict[str, Any] = {}
        self.paths: dict[int, Any] = {}

    def __repr__(self) -> str:
        names = ("local_geometry", "columns", "split", "twists", "condensed")
        built = [n for n in names if getattr(self, n) is not None]
        built += [f"local_matrices[{k}]" for k in self.local_matrices]
        built += [f"scatter x{len(self.scatter)}"] if self.scatter else []
        built += [f"derivatives x{len(self.derivatives)}"] if self.derivatives else []
        built += [f"bases[{k}]" for k in self.bases]
        return f"LayoutPlans({', '.join(built) or 'nothing built yet'})"
