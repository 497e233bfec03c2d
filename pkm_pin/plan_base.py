"""What every owner of per-object plans shares: fields built once on first use, under a lock,
and one scratch ``pin.Data`` per thread (:class:`~pkm_pin.scratch.ScratchData`).

A robot's kinematic plans (:class:`~pkm_pin.kinematics.plans.RobotPlans`) and a layout's
numerical plans (:class:`~pkm_pin.elastic.plans.LayoutPlans`) are :class:`Plans`: each names
its fields in ``__slots__`` (None, or an empty dict for keyed plans, until built).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from pkm_pin.scratch import ScratchData

__all__ = ["Plans"]


class Plans:
    """Base of the per-object plans: :meth:`once`, :meth:`once_keyed`, :meth:`data`."""

    __slots__ = ("_lock", "_scratch")

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._scratch = ScratchData()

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

    def once_keyed(self, name: str, key, build: Callable[[], Any]) -> Any:
        """Entry ``key`` of the dict plan ``name``, built by ``build()`` the first time."""
        table = getattr(self, name)
        value = table.get(key)
        if value is None:
            with self._lock:
                value = table.get(key)
                if value is None:
                    value = table[key] = build()
        return value

    def data(self, model):
        """This thread's scratch ``pin.Data`` of ``model``, this owner's own (overwritten by
        each evaluation; never the Data of another owner)."""
        return self._scratch.get(model)
