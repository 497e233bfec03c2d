"""Per-thread scratch ``pin.Data``: the one idiom of the package.

A pinocchio ``Data`` is the workspace every algorithm overwrites (placements, Jacobians): it is
scratch, not a plan. Creating one costs more than a small pose's placement, so a caller that
evaluates pose after pose reuses one; and since every evaluation overwrites it, one Data is
never shared between threads, nor between two owners (an elastic model built after an IK
solve leaves the IK's Data, and what it holds, alone).

So every owner that reuses Data (a layout's :class:`~pkm_pin.elastic.plans.LayoutPlans`, a
robot's kinematics plan) holds one :class:`ScratchData` and asks it for this thread's Data of
its model. Callers that need a Data once create their own (``model.createData()``).
"""

from __future__ import annotations

import threading
import weakref
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["ScratchData"]


class ScratchData:
    """One owner's scratch ``pin.Data``, one per thread, created on first use and reused.

    Asked for another model than before, a thread's Data is replaced by one of that model (an
    owner serves one model; nothing of the old one is kept alive).

    Example:
        >>> import threading
        >>> import pinocchio as pin
        >>> from pkm_pin.scratch import ScratchData
        >>> model = pin.buildSampleModelManipulator()
        >>> scratch = ScratchData()
        >>> data = scratch.get(model)
        >>> scratch.get(model) is data  # reused call after call on this thread
        True
        >>> other = []
        >>> t = threading.Thread(target=lambda: other.append(scratch.get(model)))
        >>> t.start(); t.join()
        >>> other[0] is data  # another thread, another Data
        False
        >>> ScratchData().get(model) is data  # another owner, another Data
        False
    """

    __slots__ = ("_local",)

    def __init__(self) -> None:
        self._local = threading.local()

    def get(self, model) -> pin.Data:
        """This thread's Data of ``model`` (overwritten by each evaluation)."""
        local = self._local
        data = getattr(local, "data", None)
        if data is None or local.model() is not model:
            data = local.data = model.createData()
            local.model = weakref.ref(model)  # the Data does not keep its model alive
        return data

    def __repr__(self) -> str:
        return "ScratchData()"
