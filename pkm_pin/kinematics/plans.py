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
from collections.abc import Callable
from typing import Any

__all__ = ["RobotPlans", "model_plans", "plans_of"]


class RobotPlans:
    """The kinematic plans of one robot (see the module table); built once each, thread-safe.

    Attributes:
        loops: The loop-frame plan of :mod:`~pkm_pin.kinematics.residuals` (loop frame ids,
            closure plan, supports), or None until built.
        frames: Frame name -> index in ``model.frames``, or None until built.
    """

    __slots__ = ("loops", "frames", "_lock", "_local")

    def __init__(self) -> None:
        self.loops = None
        self.frames: dict[str, int] | None = None
        self._lock = threading.Lock()
        self._local = threading.local()

    def __reduce__(self):  # a lock and thread-local scratch do not pickle: rebuilt on use
        return RobotPlans, ()

    def once(self, name: str, build: Callable[[], Any]) -> Any:
        """The plan ``name`` (a field of this object), built by ``build()`` the first time."""
        value = getattr(self, name)
        if value is None:
            with self._lock:
                value = getattr(self, name)
                if value is None:
                    value = build()
                    setattr(self, name, value)
        return value

    def data(self, model):
        """This thread's scratch ``pin.Data`` of ``model`` (the model of the robot these plans
        are for), overwritten by each evaluation."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = model.createData()
        return data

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
