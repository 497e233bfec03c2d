"""Each URDF link's own inertia, recovered from pinocchio's merged joint inertias."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = [
    "INERTIA_RTOL",
    "MASSLESS_KG",
    "inertia_problem",
    "is_massless",
    "link_inertias",
    "nearest_physical",
]

#: relative tolerance of the physical checks of a rotational inertia (round-off of URDF data)
INERTIA_RTOL = 1e-6
#: a link of at most this mass (kg) is a frame, not a body (URDFs write 0 or 1e-9 kg for tool
#: flanges and mounts that some tools refuse without an ``<inertial>``); the one rule of the
#: default spec and the layout
MASSLESS_KG = 1e-9


#: a link lighter than this fraction of the robot's mass is negligible: an unphysical URDF
#: inertia there is corrected with a warning (elastic layout) or let pass (rigid dynamics)
#: instead of refused
NEGLIGIBLE_MASS = 1e-4


def is_massless(inertia: pin.Inertia) -> bool:
    """Whether a link's inertia makes it a frame rather than a body (mass <= MASSLESS_KG)."""
    return inertia.mass <= MASSLESS_KG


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


def inertia_problem(inertia, mass: float = 0.0) -> str | None:
    """What is unphysical about a rotational inertia about the centre of mass (kg m^2), or None.

    A physical inertia is symmetric positive semi-definite (a point mass has zero inertia) and
    its principal moments obey the triangle inequality ``I1 + I2 >= I3`` for every
    permutation, both within :data:`INERTIA_RTOL` of its scale: its trace, or the inertia of
    its ``mass`` (kg) at 1 cm when that is larger (round-off of a near point mass).
    """
    I = np.asarray(inertia, float)
    if I.shape == (3,):
        I = np.diag(I)
    if not np.all(np.isfinite(I)):
        return "it is not finite"
    scale = max(float(np.trace(np.abs(I))), float(mass) * 1e-4, 1e-300)
    if np.abs(I - I.T).max() > INERTIA_RTOL * scale:
        return "it is not symmetric"
    w = np.linalg.eigvalsh(0.5 * (I + I.T))
    if w[0] < -INERTIA_RTOL * scale:
        return f"it is not positive semi-definite (principal moments {np.round(w, 12).tolist()})"
    if w[0] + w[1] < w[2] - INERTIA_RTOL * scale:
        return (
            f"its principal moments {np.round(w, 12).tolist()} violate the triangle "
            "inequality I1 + I2 >= I3"
        )
    return None


def nearest_physical(inertia) -> np.ndarray:
    """The physical inertia nearest to ``inertia`` in its principal axes: negative moments set
    to zero, and the largest lowered to the sum of the other two where it exceeds it."""
    I = np.asarray(inertia, float)
    w, V = np.linalg.eigh(0.5 * (I + I.T))
    w = np.maximum(w, 0.0)
    w[2] = min(w[2], w[0] + w[1])
    return (V * w) @ V.T
