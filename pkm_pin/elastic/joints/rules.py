"""Which JointSpec a joint of a robot gets, with the robot's context: the rule itself is
:meth:`pkm_pin.spec.elastic.ElasticSpec.joint` (a spec knows no robot); here the robot says
whether the joint is a free-flyer root (:func:`is_free_root`), an actuated joint or a loop
joint. Every part of the elastic model asks :func:`resolved_joint_spec`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.elastic.connections import ELASTIC
from pkm_pin.errors import SpecError
from pkm_pin.geometry import is_free_root
from pkm_pin.spec.elastic import ElasticSpec, JointSpec

__all__ = ["is_free_root", "joint_state", "resolved_joint_spec"]


def resolved_joint_spec(
    spec: ElasticSpec, model: pin.Model, name: str, *, actuated=(), loop: bool = False
) -> JointSpec:
    """The JointSpec joint ``name`` of a robot gets (:meth:`ElasticSpec.joint
    <pkm_pin.spec.elastic.ElasticSpec.joint>` with the robot's context).

    Args:
        spec: the elastic specification.
        model: the robot's pinocchio model (is ``name`` its free-flyer root joint?).
        name: a URDF joint, fixed-joint frame or loop joint name.
        actuated: the robot's declared actuated joints (names; empty for a serial arm).
        loop: ``name`` is a loop-closure joint.
    """
    free = not loop and model.existJointName(name) and is_free_root(model, model.getJointId(name))
    return spec.joint(name, free_root=free, actuated=actuated, loop=loop)


def joint_state(js: JointSpec, name: str, nv: int) -> tuple[str, np.ndarray | None]:
    """(state, stiffness) of a joint of ``nv`` degrees of freedom with JointSpec ``js``: the
    (nv,) spring rates (N m/rad or N/m, one value given applies to every DOF) of an elastic
    joint, else None.

    Raises:
        SpecError: An elastic joint given another number of stiffness values than ``nv``.
    """
    if js.state != ELASTIC:
        return js.state, None
    k = np.atleast_1d(np.asarray(js.stiffness, float))
    if k.size == 1:
        k = np.repeat(k, nv)
    if k.size != nv:
        raise SpecError(f"joint {name!r} has {nv} degrees of freedom but {k.size} stiffness values")
    return ELASTIC, k
