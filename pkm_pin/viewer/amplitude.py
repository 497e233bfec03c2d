"""How much the viewer magnifies a shape: the factor ``a`` of ``x = a phi``.

By default (:func:`auto_factor`) ``a`` makes the largest nodal translation
:data:`AUTO_FRACTION` (8 %) of the robot's size (the diagonal of the bounding box of its nodes
and meshes), lowered if needed to keep the largest nodal rotation below :data:`MAX_ROTATION`
(0.35 rad); an ``amplitude`` sets that largest translation in metres instead
(:func:`factor_for_amplitude`), a ``factor`` sets ``a`` itself (:func:`choose_factor`).
"""

from __future__ import annotations

import warnings

import numpy as np

from pkm_pin.analysis.linearity import SmallDisplacementWarning, small_displacement_issue
from pkm_pin.errors import OptionError

#: default largest nodal translation of a view, as a fraction of the robot's size
AUTO_FRACTION = 0.08
#: the automatic factor also keeps the largest nodal rotation below this (rad)
MAX_ROTATION = 0.35


def shape_extent(shape: np.ndarray) -> tuple[float, float]:
    """Largest nodal translation norm (m per unit) and rotation norm (rad per unit) of a shape."""
    shape = np.asarray(shape, float)
    return (
        float(np.linalg.norm(shape[:, :3], axis=1).max(initial=0.0)),
        float(np.linalg.norm(shape[:, 3:], axis=1).max(initial=0.0)),
    )


def auto_factor(
    shape: np.ndarray,
    size: float,
    fraction: float = AUTO_FRACTION,
    max_rotation: float = MAX_ROTATION,
) -> float:
    """Factor ``a`` of ``x = a phi`` whose largest nodal translation is ``fraction * size``.

    The factor is lowered if needed so that the largest nodal rotation stays below
    ``max_rotation`` (rad); a shape without any translation is scaled by its rotations only.
    """
    umax, rmax = shape_extent(shape)
    cands = []
    if umax > 0:
        cands.append(fraction * size / umax)
    if rmax > 0:
        cands.append(max_rotation / rmax)
    return float(min(cands)) if cands else 0.0


def factor_for_amplitude(shape: np.ndarray, amplitude: float) -> float:
    """Factor ``a`` whose largest nodal translation ``a max|u_k|`` is ``amplitude`` (m)."""
    umax, _ = shape_extent(shape)
    return float(amplitude) / umax if umax > 0 else 0.0


def choose_factor(
    shape: np.ndarray, size: float, amplitude: float | None = None, factor: float | None = None
) -> float:
    """The factor ``a`` of a view: ``factor`` if given, else from ``amplitude`` (m), else automatic.

    Args:
        shape: (n_nodes, 6) nodal shape.
        size: the robot's size (m), for the automatic factor.
        amplitude: largest nodal translation shown (m), > 0.
        factor: the factor itself (overrides ``amplitude``).

    An amplitude or a factor the user gave is a physical motion: a
    :class:`~pkm_pin.analysis.linearity.SmallDisplacementWarning` says when it leaves the
    linear model's range. The automatic factor is a magnification for the eye: no warning.

    Raises:
        OptionError: ``amplitude`` is not > 0.
    """
    if factor is None and amplitude is None:
        return auto_factor(shape, size)
    if factor is None:
        if not amplitude > 0:
            raise OptionError(f"amplitude must be > 0 m, got {amplitude}")
        factor = factor_for_amplitude(shape, amplitude)
    factor = float(factor)
    issue = small_displacement_issue(factor * np.asarray(shape), size, "the shape as shown")
    if issue:
        warnings.warn(issue, SmallDisplacementWarning, stacklevel=3)
    return factor
