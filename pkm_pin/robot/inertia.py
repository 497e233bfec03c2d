"""Each URDF link's own inertia, recovered from pinocchio's merged joint inertias."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["link_inertias"]


def _from_parameters(params: np.ndarray, tol: float) -> pin.Inertia:
    """Inertia from pinocchio's 10 dynamic parameters; zero if the mass is below ``tol``."""
    return pin.Inertia.FromDynamicParameters(params) if params[0] > tol else pin.Inertia.Zero()


def link_inertias(model: pin.Model) -> dict[str, pin.Inertia]:
    """Each URDF link's own inertia, expressed in that link's frame (its BODY frame).

    Pinocchio merges a link and the links fixed to it (URDF ``fixed`` joints) into
    ``model.inertias[j]`` of their common joint j (joint 0 for links fixed to the world); the
    ``FIXED_JOINT`` frame above each fixed child keeps the child's own inertia, in the child's
    frame. The link on joint j itself is what remains of ``model.inertias[j]`` once its fixed
    descendants are removed (subtraction done on the dynamic parameters, which are linear).

    Args:
        model: A pinocchio model built from a URDF.

    Returns:
        Link (BODY frame) name -> inertia in the link frame: mass (kg), CoM ``lever`` (m) and
        rotational inertia about the CoM (kg m^2), in link axes; a massless link gives
        ``Inertia.Zero()``. Summed over links the masses equal
        ``pin.computeTotalMass(model) + model.inertias[0].mass``.
    """
    frames = model.frames
    fixed_type, body_type = pin.FrameType.FIXED_JOINT, pin.FrameType.BODY
    rest = [model.inertias[j].toDynamicParameters() for j in range(model.njoints)]
    subtracted = set()  # joints whose inertia lost fixed children (round-off to clean up)
    for f in list(frames)[1:]:  # frame 0 is "universe"
        if f.type == fixed_type:
            rest[f.parentJoint] -= f.placement.act(f.inertia).toDynamicParameters()
            subtracted.add(f.parentJoint)
    out: dict[str, pin.Inertia] = {}
    for f in frames:
        if f.type != body_type:
            continue
        parent = frames[f.parentFrame]
        if f.parentFrame != 0 and parent.type == fixed_type:
            in_joint = parent.placement.act(parent.inertia)
        else:
            j = f.parentJoint
            if j in subtracted:  # what remains of a subtraction: round-off counts as zero
                in_joint = _from_parameters(rest[j], 1e-12 * max(1.0, model.inertias[j].mass))
            else:  # the link's own inertia, exactly (a tiny mass is a mass)
                in_joint = model.inertias[j]
        out[f.name] = f.placement.actInv(in_joint)
    return out
