"""Small rigid-body geometry shared by every layer (one home per formula).

* :func:`G` / :func:`G_batch`: the rigid offset ``G(d) = [[I, -[d]x], [0, I]]`` (seed eq. 7),
  which carries a nodal array ``[u; r]`` from a point to a point offset by ``d``:
  ``u_P = G(P - x) u_x`` (``G(d)^-1 = G(-d)``);
* :func:`skew`: the cross-product matrix ``[a]x`` (``[a]x b = a x b``);
* :func:`rotate_twists`: columns ``[v; w]`` expressed in a frame turned to world axes,
  ``[R v; R w]`` (seed eq. 1-3: ``H = [R S_v; R S_w]``);
* :func:`perpendicular` and :func:`orthonormal_frame`: unit vectors across an axis;
* :func:`joint_placements`, :func:`to_world`: pinocchio's joint placements ``oMi`` as arrays,
  and points given in joint frames placed in the world;
* :func:`frame_index`: a frame's index by name, with the package's error for unknown names;
  :func:`frame_indices` all of them in one pass;
* :func:`cross`, :func:`dot`: row-wise products of (..., 3) batches.

Lengths in m, rotations as 3x3 matrices whose columns are the frame's axes in world.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.errors import UnknownNameError

__all__ = [
    "G",
    "G_batch",
    "cross",
    "dot",
    "frame_index",
    "frame_indices",
    "is_free_root",
    "joint_placements",
    "orthonormal_frame",
    "perpendicular",
    "rotate_twists",
    "skew",
    "to_world",
]


def G(d) -> np.ndarray:
    """Rigid offset map ``G(d) = [[I, -[d]x], [0, I]]`` (6x6) of one offset ``d`` (m).

    ``[u_P; r_P] = G(P - x) [u_x; r_x]``: the translation of a point ``P`` of a rigid body
    whose reference point ``x`` moves by ``u_x`` and turns by the small rotation ``r_x``.
    Its transpose moves a wrench from ``P`` to ``x``.
    """
    x, y, z = d
    return np.array(
        [
            [1.0, 0, 0, 0, z, -y],
            [0, 1.0, 0, -z, 0, x],
            [0, 0, 1.0, y, -x, 0],
            [0, 0, 0, 1.0, 0, 0],
            [0, 0, 0, 0, 1.0, 0],
            [0, 0, 0, 0, 0, 1.0],
        ]
    )


def G_batch(d) -> np.ndarray:
    """:func:`G` of every row of an (n, 3) array of offsets (m): (n, 6, 6)."""
    d = np.atleast_2d(d)
    n = d.shape[0]
    out = np.zeros((n, 6, 6))
    idx = np.arange(6)
    out[:, idx, idx] = 1.0
    out[:, 0, 4], out[:, 0, 5] = d[:, 2], -d[:, 1]
    out[:, 1, 3], out[:, 1, 5] = -d[:, 2], d[:, 0]
    out[:, 2, 3], out[:, 2, 4] = d[:, 1], -d[:, 0]
    return out


#: ``skew(a)`` = ``a[..., _SKEW_IDX] * _SKEW_SIGN`` flattened row-major
_SKEW_IDX = np.array([0, 2, 1, 2, 0, 0, 1, 0, 0])
_SKEW_SIGN = np.array([0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0])


def skew(a) -> np.ndarray:
    """Cross-product matrix ``[a]x`` of (3,) or (..., 3) vectors: (3, 3) or (..., 3, 3)."""
    a = np.asarray(a, float)
    return (a[..., _SKEW_IDX] * _SKEW_SIGN).reshape(a.shape[:-1] + (3, 3))


def rotate_twists(R, S) -> np.ndarray:
    """Twist columns ``S = [v; w]`` (6, m) given in a frame with axes ``R`` -> ``[R v; R w]``."""
    S = np.asarray(S, float).reshape(6, -1)
    return np.vstack([R @ S[:3], R @ S[3:]])


def cross(a, b) -> np.ndarray:
    """Row-wise cross product ``a x b`` of (..., 3) arrays (as ``np.cross``, the same
    arithmetic, without its axis handling: a few microseconds instead of ~40 on a pose's
    batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def dot(a, b) -> np.ndarray:
    """Row-wise dot product of (..., 3) arrays."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def perpendicular(e) -> tuple[np.ndarray, np.ndarray]:
    """Unit ``n1, n2`` with ``(n1, n2, e)`` right-handed orthonormal, ``e`` a unit vector.

    ``n1 = e x a / |e x a|`` with ``a`` the world x axis, or the y axis when ``|e_x| >= 0.9``;
    ``n2 = e x n1``: a deterministic choice, smooth away from the switch.
    """
    e = np.asarray(e, float)
    n1 = np.cross(e, (1.0, 0.0, 0.0) if abs(e[0]) < 0.9 else (0.0, 1.0, 0.0))
    n1 /= np.linalg.norm(n1)
    return n1, np.cross(e, n1)


def orthonormal_frame(a, ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal ``(x, y, z)`` of (n, 3) batches: ``x`` along ``a``, ``y`` the part of ``ref``
    across ``x`` (Gram-Schmidt), ``z = x x y``.

    Args:
        a: (n, 3) directions (any length > 0).
        ref: (n, 3) reference vectors, not parallel to ``a`` (any length).

    Returns:
        (x, y, z), each (n, 3) unit vectors.
    """
    a = np.asarray(a, float)
    x = a / np.linalg.norm(a, axis=-1)[..., None]
    ref = np.asarray(ref, float)
    y = ref - np.sum(ref * x, axis=-1)[..., None] * x
    y /= np.linalg.norm(y, axis=-1)[..., None]
    return x, y, cross(x, y)


def joint_placements(data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (njoints, 3, 3) and origins (njoints, 3) of every joint, from
    ``data.oMi`` after ``pin.forwardKinematics`` (joint 0 is the world)."""
    H = np.array(data.oMi.tolist())  # (njoints, 4, 4) through SE3's array interface: half
    # the time of reading each joint's .homogeneous
    return H[:, :3, :3], H[:, :3, 3]


def to_world(R, t, joints, local) -> np.ndarray:
    """World positions ``R_j p + t_j`` (m) of points ``local`` (n, 3) given in the frames of
    ``joints`` (n,), from :func:`joint_placements` ``(R, t)``."""
    j = np.asarray(joints)
    return np.einsum("nij,nj->ni", R[j], np.asarray(local, float)) + t[j]


def frame_indices(model: pin.Model) -> dict[str, int]:
    """Every frame name's index in ``model.frames`` by the rule of :func:`frame_index`, in one
    pass (reading ``model.frames`` copies each frame out of C++: ~30 us per lookup by scan)."""
    first, body = {}, {}
    for i, f in enumerate(model.frames):
        first.setdefault(f.name, i)
        if f.type == pin.FrameType.BODY:
            body.setdefault(f.name, i)
    return {n: body.get(n, i) for n, i in first.items()}


def frame_index(model: pin.Model, name: str, table: dict | None = None) -> int:
    """Index of the frame ``name`` in ``model.frames``; a BODY frame wins when several frames
    share the name (pinocchio gives a link and its joint the same name in some URDFs).

    Args:
        model: the pinocchio model; table: its :func:`frame_indices`, when kept (lookups
            without a pass over the frames).

    Raises:
        UnknownNameError: No frame has that name (the message lists the frame names).
    """
    ids = frame_indices(model) if table is None else table
    fid = ids.get(name)
    if fid is None:
        raise UnknownNameError("frame", name, set(ids))
    return fid


def is_free_root(model, joint: int) -> bool:
    """Whether pinocchio joint ``joint`` of ``model`` is a floating base's root (a free flyer:
    the joint a ``free_flyer`` load adds, or a URDF ``floating`` joint). The one test of it."""
    return model.joints[joint].shortname() == "JointModelFreeFlyer"
