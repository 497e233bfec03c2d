"""Per-robot kinematic plans: what every evaluation of one robot shares, decided once.

A robot is immutable, so what its kinematics can decide from the model and the loop joints
alone is kept here, each under its own name:

========== ================================================== ==============================
field      what                                               built by
========== ================================================== ==============================
``loops``  the loop frames' ids, the closure plan and the      :mod:`~pkm_pin.kinematics.residuals`
           velocity columns that move each loop frame
``frames`` frame name -> index in ``model.frames`` (a BODY    :mod:`~pkm_pin.kinematics.residuals`
           frame wins a shared name)
========== ================================================== ==============================

Each field is built by its owner on first use, under a lock, so that threads evaluating one
robot share one plan. A ``pin.Data`` is scratch, not a plan: each thread gets its own
(:meth:`RobotPlans.data`). A :class:`~pkm_pin.robot.Robot` holds its plans (``Robot.plans``);
a pickled robot carries them empty and rebuilds them on first use (a process or Dask map).
The kinematics also works on duck-typed robots (``model``, ``loops``, ``name``, ``task``,
``actuated``, ``q0``): :func:`plans_of` keeps theirs in a module cache keyed weakly by the
pinocchio model.
"""

from __future__ import annotations

import threading
import weakref

from pkm_pin.plan_base import Plans

__all__ = ["RobotPlans", "model_plans", "plans_of"]


class RobotPlans(Plans):
    """The kinematic plans of one robot (see the module table); built once each, thread-safe.

    Attributes:
        loops: The loop-frame plan of :mod:`~pkm_pin.kinematics.residuals` (loop frame ids,
            closure plan, supports), or None until built.
        frames: Frame name -> index in ``model.frames``, or None until built.
    """

    __slots__ = ("loops", "frames")

    def __init__(self) -> None:
        super().__init__()
        self.loops = None
        self.frames: dict[str, int] | None = None

    def __reduce__(self):  # a lock and thread-local scratch do not pickle: rebuilt on use
        return RobotPlans, ()

    def __repr__(self) -> str:
        built = [n for n in ("loops", "frames") if getattr(self, n) is not None]
        return f"RobotPlans({', '.join(built) or 'nothing built yet'})"


_BY_MODEL: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # pin.Model -> RobotPlans
_BY_MODEL_LOCK = threading.Lock()


def model_plans(model) -> RobotPlans:
    """The plans kept for a robot-like object without its own, by its pinocchio ``model``
    (held weakly: dropped with the model), made on first use.

    The plans hold nothing that refers to the model, so that the entry can go with it.
    """
    plans = _BY_MODEL.get(model)
    if plans is None:
        with _BY_MODEL_LOCK:
            plans = _BY_MODEL.get(model)
            if plans is None:
                plans = _BY_MODEL[model] = RobotPlans()
    return plans


def plans_of(robot) -> RobotPlans:
    """The kinematic plans of ``robot``: its own ``plans`` (a :class:`~pkm_pin.robot.Robot`),
    else those :func:`model_plans` keeps for its ``model``."""
    plans = getattr(robot, "plans", None)
    return plans if isinstance(plans, RobotPlans) else model_plans(robot.model)
