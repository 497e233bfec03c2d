"""Checks of numerical options and arguments, written once (each raises :class:`OptionError`).

Every public function that takes a named choice (mass model, condensation, solver, executor)
or a count, a tolerance or a length checks it here, so that the same mistake gets the same
message everywhere.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection

from pkm_pin.errors import OptionError

__all__ = ["check_choice", "check_configuration", "check_count", "check_positive", "check_ratio"]


def check_choice(what: str, value, choices: Collection[str]) -> str:
    """``value`` if it is one of ``choices``.

    Raises:
        OptionError: Naming ``what``, the value and the valid choices.
    """
    if not isinstance(value, str) or value not in choices:
        raise OptionError(f"{what} must be one of {', '.join(choices)}, got {value!r}")
    return value


def check_count(what: str, value, minimum: int = 1) -> int:
    """``value`` as an int if it is an integer >= ``minimum`` (bools are refused).

    Raises:
        OptionError: Otherwise.
    """
    if type(value) is int and value >= minimum:  # the common case, without the ABC check
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise OptionError(f"{what} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_positive(what: str, value, unit: str = "") -> float:
    """``value`` as a float if it is a finite real number > 0.

    Raises:
        OptionError: Otherwise (the message gives the unit).
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and value > 0):
        suffix = f" ({unit})" if unit else ""
        raise OptionError(f"{what} must be a finite number > 0{suffix}, got {value!r}")
    return float(value)


def check_ratio(what: str, value) -> float:
    """``value`` as a float if it is a finite number in [0, 1).

    Raises:
        OptionError: Otherwise.
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and 0 <= value < 1):
        raise OptionError(f"{what} must be in [0, 1), got {value!r}")
    return float(value)


def check_configuration(what: str, q, model, robot: str | None = None):
    """``q`` as a float (nq,) array if it is ``model.nq`` finite numbers (rad, m).

    Args:
        what: the argument's name in the message (``"q"``, ``"q0"``, ``"the start pose"``).
        q: the configuration, any array-like.
        model: the robot's pinocchio model (``nq``, the joint ``names``).
        robot: the robot's name, for the message.

    Raises:
        OptionError: Naming ``what``, the robot, its joints and the size given.
    """
    import numpy as np

    q = np.array(q, dtype=float).ravel()
    if q.shape != (model.nq,) or not math.isfinite(q.sum()):  # a nan or an inf sums to one
        joints = ", ".join(list(model.names)[1:])
        of = f" for {robot}" if robot else ""
        raise OptionError(
            f"{what} must be {model.nq} finite numbers{of} (joints: {joints}), got {q.size}"
        )
    return q


#: the most configurations a design problem takes
MAX_POSES = 1000


def configurations(poses) -> list:
    """A list of configurations from None, one vector or several (at most :data:`MAX_POSES`).

    Raises:
        OptionError: None given, or more than :data:`MAX_POSES`.
    """
    import numpy as np  # imported when used (the command line's parser loads no numpy)

    if poses is None:
        return [None]
    flat = isinstance(poses, np.ndarray) and poses.ndim == 1
    if flat or (len(poses) and all(np.isscalar(v) for v in poses)):
        return [np.asarray(poses, float)]
    if len(poses) > MAX_POSES:  # before any array of them is made
        raise OptionError(
            f"poses: {len(poses)} configurations, at most {MAX_POSES} (each costs a model and "
            "its sensitivities at every iteration): give the poses that bound the design"
        )
    out = [None if q is None else np.asarray(q, float) for q in poses]
    if not out:
        raise OptionError("poses: give at least one configuration (or None)")
    return out
