"""Joint matrices ``H`` of every connection at a pose, in one batch (their joint points ``P``
are placed with the nodes, :func:`~pkm_pin.elastic.structure.place`).

``H = [R S_v; R S_w]`` (seed eq. 1-3) stacks the world twists of a connection's coordinates:
for a tree joint, the kept columns of the motion subspace ``S`` of each pinocchio joint ``k``
of its chain, rotated by ``R_k`` and carried to the joint point, ``G(P - t_k) [R S_v; R S_w]``;
for a loop joint, its local columns rotated by the frame that carries them. Every column is
one entry of a per-layout :class:`TwistPlan`; a pose rotates and carries all of them at once.
Motion subspaces that do not depend on ``q`` (revolute, prismatic, spherical, translation and
free-flyer joints) are read once; the others from ``pin.Data`` at every pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkm_pin.geometry import cross

__all__ = ["TwistPlan", "joint_twists", "twist_plan"]

#: pinocchio joints whose motion subspace ``S`` (in the joint frame) does not depend on q
CONSTANT_S = frozenset(
    "JointModel" + n
    for n in (
        "RX RY RZ PX PY PZ RUBX RUBY RUBZ RevoluteUnaligned RevoluteUnboundedUnaligned "
        "PrismaticUnaligned Spherical Translation FreeFlyer"
    ).split()
)


@dataclass(frozen=True)
class TwistPlan:
    """Where each column of every connection's ``H`` comes from (per layout).

    Attributes:
        n_conn: number of connections (their points: :func:`~pkm_pin.elastic.structure.place`).
        conn: (n_e,) connection of each column; frame: (n_e,) joint whose rotation turns it.
        carried: indices of the columns carried from the joint origin to the connection point.
        S: (n_e, 6) the local twist (columns read from ``pin.Data`` are refreshed per pose).
        dynamic: (joint, column, entry) of the columns whose ``S`` depends on q.
        bounds: (0, ..., n_e) column offsets of the connections in the stacked ``H``.
    """

    n_conn: int
    conn: np.ndarray
    frame: np.ndarray
    carried: np.ndarray
    S: np.ndarray
    dynamic: tuple
    bounds: tuple


def twist_plan(layout, data) -> TwistPlan:
    """The :class:`TwistPlan` of a layout (``data``: any pin.Data after forward kinematics)."""
    model = layout.robot.model
    conn, frame, carry, S, dynamic, counts = [], [], [], [], [], []
    for i, c in enumerate(layout.connections):
        n0 = len(conn)
        if c.ndof and c.kind == "joint":
            for k, keep in zip(c.chain, c.chain_cols):
                Sk = np.asarray(data.joints[k].S).reshape(6, -1)
                const = model.joints[k].shortname() in CONSTANT_S
                for j in np.flatnonzero(np.asarray(keep, dtype=bool)):  # a mask of S columns
                    if not const:
                        dynamic.append((k, int(j), len(conn)))
                    conn.append(i)
                    frame.append(k)
                    carry.append(k != c.point_joint)
                    S.append(Sk[:, j])
        elif c.ndof:
            sides = [(c.point_joint, c.H_local)]
            if c.H_local_b is not None:
                sides.append((c.joint_b, c.H_local_b))
            for k, H in sides:
                for col in np.asarray(H, float).reshape(6, -1).T:
                    conn.append(i)
                    frame.append(k)
                    carry.append(False)
                    S.append(col)
        counts.append(len(conn) - n0)
    plan = TwistPlan(
        len(layout.connections),
        np.array(conn, dtype=int),
        np.array(frame, dtype=int),
        np.flatnonzero(carry),
        np.array(S, dtype=float).reshape(-1, 6),
        tuple(dynamic),
        (0, *np.cumsum(counts).tolist()),
    )
    for a in (plan.conn, plan.frame, plan.carried, plan.S):
        a.setflags(write=False)
    return plan


def joint_twists(plan: TwistPlan, R, t, P, data) -> tuple:
    """H: tuple of (6, ndof) per connection, at the joint points ``P`` (n_conn, 3) of the pose
    of ``R``, ``t`` and ``data``."""
    n = plan.n_conn
    if not plan.conn.size:  # no joint coordinate at all (every joint locked or fixed)
        return (_NO_TWIST,) * n
    S = plan.S
    if plan.dynamic:
        S = S.copy()
        for k, j, e in plan.dynamic:
            S[e] = np.asarray(data.joints[k].S).reshape(6, -1)[:, j]
    vw = np.einsum("nij,nkj->nki", R[plan.frame], S.reshape(-1, 2, 3))  # [R S_v, R S_w]
    c = plan.carried
    if c.size:  # G(d) [v; w] = [v - d x w; w]
        vw[c, 0] -= cross(P[plan.conn[c]] - t[plan.frame[c]], vw[c, 1])
    H = vw.reshape(-1, 6).T
    b = plan.bounds
    return tuple(H[:, i:j] for i, j in zip(b, b[1:]))


#: the (6, 0) twist block of a connection without coordinates (read-only, shared)
_NO_TWIST = np.zeros((6, 0))
_NO_TWIST.setflags(write=False)
